//! `illume stability`: runs the stability suite (crates/lab/src/stability/), prints the table, writes
//! stability.csv and stability.json, and exits non-zero if any measurement is outside its bound.

use super::{DeviceArgs, ForceArg};
use anyhow::Context as _;
use illume_lab::stability::{self, report};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Directory for stability.csv and stability.json (created if missing)
    #[arg(long, default_value = "stability")]
    out_dir: PathBuf,
    /// Print the JSON report on stdout instead of the table
    #[arg(long)]
    json: bool,
    /// Run only these cases (1-13; repeatable or comma-separated)
    #[arg(long, value_delimiter = ',')]
    case: Vec<u32>,
    #[command(flatten)]
    force: ForceArg,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    if let Some(bad) = a.case.iter().find(|&&id| stability::case(id).is_none()) {
        anyhow::bail!("there is no case {bad} (cases are 1-{})", stability::CASES.len());
    }
    std::fs::create_dir_all(&a.out_dir).with_context(|| format!("creating {}", a.out_dir.display()))?;
    let (csv, json) = (a.out_dir.join("stability.csv"), a.out_dir.join("stability.json"));
    let policy = illume::output::Policy { replace: a.force.replace(), ..Default::default() };
    // Before the cases run: a file that may not be replaced costs nothing.
    for path in [&csv, &json] {
        illume::output::check_path(path, &policy)?;
    }
    let ctx = a.device.context()?;
    let mut reports = Vec::new();
    let mut validation = Vec::new();
    for case in stability::CASES.iter().filter(|c| a.case.is_empty() || a.case.contains(&c.id)) {
        let t = Instant::now();
        let r = (case.run)(&ctx).with_context(|| format!("case {} ({})", case.id, case.name))?;
        for m in ctx.take_validation_messages() {
            validation.push(format!("case {}: {m}", case.id));
        }
        eprintln!(
            "illume: case {:2} {} — {} in {:.1} s",
            case.id,
            case.name,
            if r.ok() { "ok" } else { "FAILED" },
            t.elapsed().as_secs_f64()
        );
        reports.push(r);
    }
    report::write_csv(&csv, &reports, &policy)?;
    illume_lab::out_file::write(&json, report::json(&reports).as_bytes(), &policy)?;
    if a.json {
        println!("{}", report::json(&reports));
    } else {
        print!("{}", report::table(&reports));
        for r in &reports {
            for note in &r.notes {
                println!("case {:2}: {note}", r.id);
            }
        }
    }
    eprintln!(
        "illume: {} on {} in {:.1} s; wrote {} and {}",
        report::summary(&reports),
        ctx.device.info.name,
        start.elapsed().as_secs_f64(),
        illume::error::shown(&csv),
        illume::error::shown(&json)
    );
    if !validation.is_empty() {
        anyhow::bail!("{} validation messages, first: {}", validation.len(), validation[0]);
    }
    let failed: Vec<String> = reports
        .iter()
        .flat_map(|r| {
            r.failures().into_iter().map(move |m| {
                format!("case {} {} '{}' = {} (bound {})", r.id, m.method, m.quantity, report::number(m.value), m.bound)
            })
        })
        .collect();
    if !failed.is_empty() {
        anyhow::bail!("{} measurements outside their bounds, first: {}", failed.len(), failed[0]);
    }
    Ok(())
}
