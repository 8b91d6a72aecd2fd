//! The suite's results as a text table, CSV and JSON.

use super::CaseReport;

/// A number for humans: integers as integers, otherwise 4 significant digits (scientific when small
/// or large).
pub fn number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x == x.trunc() && x.abs() < 1e9 {
        format!("{x:.0}")
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        format!("{:.4}", x).trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.3e}")
    }
}

/// One row per measurement: case, method, quantity, value, bound, ok.
pub fn rows(reports: &[CaseReport]) -> Vec<[String; 6]> {
    let mut rows = Vec::new();
    for r in reports {
        for m in &r.measurements {
            rows.push([format!("{:>2} {}", r.id, r.name), m.method.clone(), m.quantity.clone(), number(m.value), m.bound.to_string(), if m.ok { "ok".into() } else { "FAIL".into() }]);
        }
    }
    rows
}

const HEADER: [&str; 6] = ["case", "method", "quantity", "value", "bound", "ok"];

/// A fixed-width table; the case title is printed once per case.
pub fn table(reports: &[CaseReport]) -> String {
    let rows = rows(reports);
    let mut width = HEADER.map(str::len);
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: [&str; 6]| {
        let mut s = String::new();
        for (i, (c, w)) in cells.iter().zip(width).enumerate() {
            let pad = w - c.chars().count();
            if i == 3 {
                s.push_str(&" ".repeat(pad));
                s.push_str(c);
            } else {
                s.push_str(c);
                if i < 5 {
                    s.push_str(&" ".repeat(pad));
                }
            }
            if i < 5 {
                s.push_str("  ");
            }
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(HEADER);
    out.push_str(&line(width.map(|w| "-".repeat(w)).each_ref().map(|s| s.as_str())));
    let mut last = String::new();
    for r in &rows {
        let case = if r[0] == last { "" } else { r[0].as_str() };
        out.push_str(&line([case, &r[1], &r[2], &r[3], &r[4], &r[5]]));
        last = r[0].clone();
    }
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV with a header: case_id, case, method, quantity, value (full precision), bound, ok.
pub fn csv(reports: &[CaseReport]) -> String {
    let mut out = String::from("case_id,case,method,quantity,value,bound,ok\n");
    for r in reports {
        for m in &r.measurements {
            let fields = [r.id.to_string(), r.name.clone(), m.method.clone(), m.quantity.clone(), format!("{:e}", m.value), m.bound.to_string(), m.ok.to_string()];
            out.push_str(&fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
            out.push('\n');
        }
    }
    out
}

/// The reports as pretty JSON (non-finite values become null).
pub fn json(reports: &[CaseReport]) -> String {
    serde_json::to_string_pretty(reports).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// "N measurements, M failed" over all reports.
pub fn summary(reports: &[CaseReport]) -> String {
    let total: usize = reports.iter().map(|r| r.measurements.len()).sum();
    let failed: usize = reports.iter().map(|r| r.failures().len()).sum();
    format!("{} cases, {total} measurements, {failed} outside their bounds", reports.len())
}
