//! `heterosph status DIR`: done / failed / pending counts, from the result files alone.

use super::Outcome;
use crate::campaign::results::status_of;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory.
    dir: PathBuf,
}

pub fn run(args: Args) -> Result<Outcome> {
    let plan = crate::campaign::results::read_plan(&args.dir)?;
    let s = status_of(&args.dir, &plan);
    println!("{}: {}", plan.campaign, plan.description);
    println!("done {}  failed {}  pending {}  total {}", s.done, s.failed, s.pending, s.total);
    for corrupt in &s.corrupt {
        println!("corrupt (pending; resume runs it again): {corrupt}");
    }
    Ok(Outcome::of_jobs(s.failed, s.pending))
}
