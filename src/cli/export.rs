//! `heterosph export DIR`: summary.csv and stats.csv from the committed result files of all shards.

use super::Outcome;
use crate::campaign::Plan;
use crate::campaign::store::write_atomically;
use crate::export::summary;
use anyhow::{Context, Result};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory.
    dir: PathBuf,
}

pub fn run(args: Args) -> Result<Outcome> {
    let plan_path = args.dir.join("plan.json");
    let text = std::fs::read_to_string(&plan_path).with_context(|| format!("cannot read {}", plan_path.display()))?;
    let plan: Plan = serde_json::from_str(&text).with_context(|| format!("{} does not parse", plan_path.display()))?;
    let rows = summary::rows(&args.dir, &plan);
    write_atomically(&args.dir.join("summary.csv"), summary::summary_csv(&rows).as_bytes())?;
    let stats = summary::statistics(&rows);
    write_atomically(&args.dir.join("stats.csv"), summary::stats_csv(&stats).as_bytes())?;
    eprintln!(
        "{}: {} of {} jobs exported ({} failed); {} statistics rows; wrote summary.csv and stats.csv in {}",
        plan.campaign,
        rows.len(),
        plan.jobs.len(),
        rows.iter().filter(|r| r.status != "ok").count(),
        stats.len(),
        args.dir.display()
    );
    Ok(if rows.len() == plan.jobs.len() { Outcome::Ok } else { Outcome::Failed })
}
