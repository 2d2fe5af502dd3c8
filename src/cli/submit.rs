//! `heterosph submit CAMPAIGN.toml [--out DIR] [--threads N]`: plans, records the plan, and runs every
//! job that has no committed result. Also the engine of `resume`.

use super::Outcome;
use crate::campaign::spec::Output;
use crate::campaign::store::{JobStatus, Store, write_atomically};
use crate::campaign::{Campaign, Plan, plan};
use anyhow::{Result, anyhow};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The campaign file (TOML).
    campaign: PathBuf,
    /// Results directory (default results/<campaign name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads, shared by the jobs and the loops inside them (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Wall-clock limit per job (s): a job past it fails with that reason.
    #[arg(long)]
    job_deadline_s: Option<f64>,
}

/// Provenance of a submit or resume (DESIGN.md "Results layout").
#[derive(Serialize)]
struct Manifest {
    tool: &'static str,
    version: &'static str,
    git_commit: Option<String>,
    command_line: Vec<String>,
    campaign_path: String,
    plan_hash: String,
    host: Option<String>,
    threads: usize,
    started_unix_s: u64,
    finished_unix_s: Option<u64>,
}

fn unix_now() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs())
}

fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git").args(["rev-parse", "HEAD"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

pub fn run(args: Args) -> Result<Outcome> {
    if args.threads == Some(0) {
        anyhow::bail!("--threads 0: must be at least 1");
    }
    let campaign = Campaign::load(&args.campaign)?;
    let plan = plan::expand(&campaign).map_err(|e| anyhow!("{}: {e}", args.campaign.display()))?;
    let dir = args.out.unwrap_or_else(|| Path::new("results").join(&campaign.name));
    let store = Store::open(&dir)?;
    campaign.output.check(&plan).map_err(|e| anyhow!("{}: {e}", args.campaign.display()))?;
    store.record_plan(&campaign.text, &plan)?;
    let run = Run { campaign_path: &args.campaign, threads: args.threads, deadline_s: args.job_deadline_s };
    run_pending(&store, &plan, &run, &campaign.output, false)
}

/// How the jobs run: the campaign file they came from, the thread budget and the per-job deadline (s).
pub struct Run<'a> {
    pub campaign_path: &'a Path,
    pub threads: Option<usize>,
    pub deadline_s: Option<f64>,
}

/// Runs the jobs of `plan` without a committed result (and the failed ones with `retry_failed`);
/// the jobs that `output` names write ParaView frames.
pub fn run_pending(store: &Store, plan: &Plan, run: &Run, output: &Output, retry_failed: bool) -> Result<Outcome> {
    let Run { campaign_path, threads, deadline_s } = *run;
    if deadline_s.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
        anyhow::bail!("--job-deadline-s {}: must be positive", deadline_s.unwrap_or(0.0));
    }
    crate::run::interrupt::install().map_err(|e| anyhow!("cannot install the signal handlers: {e}"))?;
    let started = unix_now();
    let pending: Vec<_> = plan
        .jobs
        .iter()
        .filter(|job| match store.committed(job, &plan.hash) {
            None => true,
            Some(h) => retry_failed && h.status == JobStatus::Failed,
        })
        .collect();
    eprintln!("{}: {}; {} to run in {}", plan.campaign, plan.description, pending.len(), store.dir.display());
    let threads_used = crate::run::with_threads(threads, rayon::current_num_threads)?;
    // Written before the jobs run (so that a killed campaign still records where it came from, which
    // resume needs to detect a changed campaign file) and again when they are done.
    let mut manifest = Manifest {
        tool: "heterosph",
        version: env!("CARGO_PKG_VERSION"),
        git_commit: git_commit(),
        command_line: std::env::args().collect(),
        campaign_path: std::fs::canonicalize(campaign_path).unwrap_or(campaign_path.into()).display().to_string(),
        plan_hash: plan.hash.clone(),
        host: std::fs::read_to_string("/etc/hostname").ok().map(|h| h.trim().to_string()),
        threads: threads_used,
        started_unix_s: started,
        finished_unix_s: None,
    };
    let manifest_path = store.dir.join("manifest.json");
    write_atomically(&manifest_path, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    let reports = crate::run::with_threads(threads, || {
        crate::run::pool::run_jobs(store, plan, &pending, campaign_path, deadline_s, output)
    })?;
    manifest.finished_unix_s = Some(unix_now());
    write_atomically(&manifest_path, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    let status = store.status(plan);
    let failed_now = reports.iter().filter(|r| r.status == JobStatus::Failed).count();
    eprintln!(
        "{}: {} done, {} failed, {} pending of {} ({} failed in this run)",
        plan.campaign, status.done, status.failed, status.pending, status.total, failed_now
    );
    if crate::run::interrupt::requested() {
        eprintln!(
            "{}: interrupted; {} jobs left uncommitted: `heterosph resume {}` finishes them",
            plan.campaign,
            status.pending,
            store.dir.display()
        );
    }
    Ok(if status.failed > 0 || status.pending > 0 { Outcome::Failed } else { Outcome::Ok })
}
