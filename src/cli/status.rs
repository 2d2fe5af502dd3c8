//! `heterosph status DIR`: done / failed / pending counts, from the result files alone.

use super::Outcome;
use crate::campaign::Plan;
use crate::campaign::store::status_of;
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
    let s = status_of(&args.dir, &plan);
    println!("{}: {}", plan.campaign, plan.description);
    println!("done {}  failed {}  pending {}  total {}", s.done, s.failed, s.pending, s.total);
    Ok(if s.failed > 0 || s.pending > 0 { Outcome::Failed } else { Outcome::Ok })
}
