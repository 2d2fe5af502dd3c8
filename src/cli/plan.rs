//! `heterosph plan CAMPAIGN.toml`: the expansion as a product and the job ids; runs nothing.

use super::Outcome;
use crate::campaign::{Campaign, plan};
use crate::run::memory;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign file (TOML).
    campaign: PathBuf,
}

pub fn run(args: Args) -> Result<Outcome> {
    let campaign = Campaign::load(&args.campaign)?;
    let plan = plan::expand(&campaign)?;
    let mut estimates = Vec::with_capacity(plan.jobs.len());
    for job in &plan.jobs {
        let scene = crate::run::job::job_scene(job, &args.campaign).with_context(|| format!("job {}", job.id))?;
        estimates.push(memory::estimate(&scene));
    }
    let budget = memory::budget(None);
    let mut out = std::io::stdout().lock();
    let mut print = || -> std::io::Result<()> {
        writeln!(out, "{}: {}", campaign.name, plan.description)?;
        writeln!(out, "plan hash {}", plan.hash)?;
        if let Some(largest) = estimates.iter().max_by(|a, b| a.bytes.total_cmp(&b.bytes)) {
            let fits = match &budget {
                Some(b) if largest.bytes > b.bytes => {
                    format!("more than the {} that {} allows: submit refuses it", memory::human(b.bytes), b.source)
                }
                Some(b) => format!("{} allows {}", b.source, memory::human(b.bytes)),
                None => "the machine's memory is not known".into(),
            };
            writeln!(out, "memory: the largest job needs {largest}; {fits}")?;
        }
        for (job, estimate) in plan.jobs.iter().zip(&estimates) {
            let mut cell: Vec<String> = job.cell.iter().map(|(k, v)| format!("{k}={v}")).collect();
            if let Some(point) = job.sample_point {
                cell.push(format!("point {point}"));
                cell.extend(job.sample.iter().map(|(k, v)| format!("{k}={v}")));
            }
            let (index, id, field, replicate, seed) = (job.index, &job.id, &job.field, job.replicate, job.seed);
            let mem = memory::human(estimate.bytes);
            writeln!(
                out,
                "{index:>5} {id} {field} replicate {replicate} seed {seed:016x} mem {mem} {}",
                cell.join(" ")
            )?;
        }
        Ok(())
    };
    // A closed pipe (`plan ... | head`) is the reader's choice, not an error.
    match print() {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(Outcome::Ok),
    }
}
