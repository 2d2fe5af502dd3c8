//! `heterosph plan CAMPAIGN.toml`: the expansion as a product and the job ids; runs nothing.

use super::Outcome;
use crate::campaign::{Campaign, plan};
use anyhow::{Result, anyhow};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign file (TOML).
    campaign: PathBuf,
}

pub fn run(args: Args) -> Result<Outcome> {
    let campaign = Campaign::load(&args.campaign)?;
    let plan = plan::expand(&campaign).map_err(|e| anyhow!("{}: {e}", args.campaign.display()))?;
    println!("{}: {}", campaign.name, plan.description);
    println!("plan hash {}", plan.hash);
    for job in &plan.jobs {
        let cell: Vec<String> = job.cell.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!(
            "{:>5} {} {} replicate {} seed {:016x} {}",
            job.index,
            job.id,
            job.field,
            job.replicate,
            job.seed,
            cell.join(" ")
        );
    }
    Ok(Outcome::Ok)
}
