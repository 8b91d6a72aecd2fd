//! The suite's results as a text table, CSV and JSON.

use super::CaseReport;
use illume::Result;
use std::path::Path;

/// A number for humans: integers as integers, otherwise 4 significant digits (scientific when small
/// or large).
pub fn number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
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
            rows.push([
                r.id.to_string(),
                m.method.clone(),
                m.quantity.clone(),
                number(m.value),
                m.bound.to_string(),
                if m.ok { "ok".into() } else { "FAIL".into() },
            ]);
        }
    }
    rows
}

const HEADER: [&str; 6] = ["case", "method", "quantity", "value", "bound", "ok"];

/// A fixed-width table, each case's rows under a line with its number and title.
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
            let pad = " ".repeat(w - c.chars().count());
            // Numbers right-aligned, text left-aligned.
            if i == 0 || i == 3 {
                s += &pad;
                s += c;
            } else {
                s += c;
                s += &pad;
            }
            s += "  ";
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(HEADER);
    let rule: Vec<String> = width.iter().map(|&w| "-".repeat(w)).collect();
    out += &line([&rule[0], &rule[1], &rule[2], &rule[3], &rule[4], &rule[5]]);
    let mut rows = rows.iter();
    for r in reports {
        out += &format!("== case {}: {} ({})\n", r.id, r.name, if r.ok() { "ok" } else { "FAILED" });
        for row in rows.by_ref().take(r.measurements.len()) {
            out += &line([&row[0], &row[1], &row[2], &row[3], &row[4], &row[5]]);
        }
    }
    out
}

/// One line of stability.csv.
#[derive(serde::Serialize)]
struct CsvRow<'a> {
    case_id: u32,
    case: &'a str,
    method: &'a str,
    quantity: &'a str,
    /// Full precision, in Rust's `{:e}` notation.
    value: String,
    bound: String,
    ok: bool,
}

/// Writes the CSV: case_id, case, method, quantity, value (full precision), bound, ok.
pub fn write_csv(path: &Path, reports: &[CaseReport], policy: &illume::output::Policy<'_>) -> Result<()> {
    let rows = reports.iter().flat_map(|r| {
        r.measurements.iter().map(|m| CsvRow {
            case_id: r.id,
            case: &r.name,
            method: &m.method,
            quantity: &m.quantity,
            value: format!("{:e}", m.value),
            bound: m.bound.to_string(),
            ok: m.ok,
        })
    });
    crate::csv_file::write(path, rows, policy)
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
