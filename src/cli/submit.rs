//! `heterosph submit CAMPAIGN.toml [--out DIR] [--shard I/N] [--threads N] [--job-deadline-s S] [--memory SIZE]`:
//! plans, records the plan, and runs every job (of the shard) that has no committed result. Also the
//! engine of `resume`.

use super::Outcome;
use super::run_flags::RunFlags;
use crate::campaign::results::Store;
use crate::campaign::spec::Output;
use crate::campaign::{Campaign, Plan, Shard, plan};
use crate::store::atomic::write_atomically;
use crate::store::record::JobStatus;
use anyhow::{Context, Result, anyhow};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// The campaign file (TOML).
    campaign: PathBuf,
    /// Results directory (default results/<campaign name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    flags: RunFlags,
    /// Run only the jobs whose plan index is I mod N (0 <= I < N). Shards share the results directory
    /// but no lock, so any number of them can run at once (e.g. as a Slurm job array).
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
}

/// Provenance of a submit or resume: `manifest.json` (the results layout: README.md).
#[derive(Serialize)]
struct Manifest {
    tool: &'static str,
    version: &'static str,
    /// The commit the binary was built from, and whether its tree was dirty.
    build: crate::store::record::Build,
    command_line: Vec<String>,
    campaign_path: String,
    plan_hash: String,
    /// `I/N` when the run was one shard of the plan.
    shard: Option<String>,
    host: Option<String>,
    threads: usize,
    started_unix_s: u64,
    finished_unix_s: Option<u64>,
}

fn unix_now() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs())
}

pub fn run(args: Args) -> Result<Outcome> {
    let campaign = Campaign::load(&args.campaign)?;
    let plan = plan::expand(&campaign)?;
    let dir = args.out.unwrap_or_else(|| Path::new("results").join(&campaign.name));
    let store = Store::open(&dir, args.shard)?;
    campaign.output.check(&plan, &args.campaign)?;
    store.record_plan(&campaign.text, &plan)?;
    run_pending(&store, &plan, &Run { campaign_path: &args.campaign, flags: args.flags }, &campaign.output, false)
}

/// How the jobs run: the campaign file they came from, and the run flags.
pub struct Run<'a> {
    pub campaign_path: &'a Path,
    pub flags: RunFlags,
}

/// Runs the jobs of `plan` without a committed result (and the failed ones with `retry_failed`);
/// the jobs that `output` names write ParaView frames.
pub fn run_pending(store: &Store, plan: &Plan, run: &Run, output: &Output, retry_failed: bool) -> Result<Outcome> {
    let Run { campaign_path, flags: RunFlags { threads, job_deadline_s: deadline_s, memory } } = *run;
    crate::run::interrupt::install().context("cannot install the signal handlers")?;
    let started = unix_now();
    let jobs = store.jobs(plan);
    let pending: Vec<_> = jobs
        .iter()
        .copied()
        .filter(|job| match store.committed(job, &plan.hash) {
            None => true,
            Some(status) => retry_failed && status == JobStatus::Failed,
        })
        .collect();
    check_memory(&pending, campaign_path, memory, threads)?;
    let scope = store.shard.map_or(String::new(), |s| format!(" (shard {s}: {} of them)", jobs.len()));
    let first_line =
        format!("{}: {}{scope}; {} to run in {}", plan.campaign, plan.description, pending.len(), store.dir.display());
    if pending.is_empty() {
        // Nothing to do (a shard that already finished, re-run after another task failed): no files
        // are touched, not even the manifest or the log.
        crate::run::log::line(&first_line);
        return Ok(outcome(&store.status(plan)));
    }
    store.check_writable()?;
    store.remove_stale_temporaries(plan);
    let log_path = store.dir.join("campaign.log");
    crate::run::log::to_file(&log_path)
        .map_err(|e| anyhow!("{}: cannot open the campaign's log: {e}", log_path.display()))?;
    crate::run::log::line(&first_line);
    let threads_used = crate::run::with_threads(threads, rayon::current_num_threads)?;
    // Written before the jobs run (so that a killed campaign still records where it came from, which
    // resume needs to detect a changed campaign file) and again when they are done.
    let mut manifest = Manifest {
        tool: "heterosph",
        version: env!("CARGO_PKG_VERSION"),
        build: crate::store::record::Build::current(),
        command_line: std::env::args().collect(),
        campaign_path: std::fs::canonicalize(campaign_path).unwrap_or(campaign_path.into()).display().to_string(),
        plan_hash: plan.hash.clone(),
        shard: store.shard.map(|s| s.to_string()),
        host: std::fs::read_to_string("/etc/hostname").ok().map(|h| h.trim().to_string()),
        threads: threads_used,
        started_unix_s: started,
        finished_unix_s: None,
    };
    let manifest_path = store.manifest_path();
    write_atomically(&manifest_path, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    let ran = crate::run::with_threads(threads, || {
        crate::run::pool::run_jobs(store, plan, &pending, campaign_path, deadline_s, output)
    })?;
    let reports = ran.reports;
    let status = store.status(plan);
    let failed_now = reports.iter().filter(|r| r.status == JobStatus::Failed).count();
    crate::run::log::line(&format!(
        "{}{}: {} done, {} failed, {} pending of {} ({} ran, {} failed in this run)",
        plan.campaign,
        store.shard.map_or(String::new(), |s| format!(" shard {s}")),
        status.done,
        status.failed,
        status.pending,
        status.total,
        reports.len(),
        failed_now
    ));
    if crate::run::interrupt::requested() {
        let again = match store.shard {
            Some(s) => format!("the same `submit --shard {s}`"),
            None => format!("`heterosph resume {}`", store.dir.display()),
        };
        crate::run::log::line(&format!(
            "{}: interrupted; {} jobs left uncommitted: {again} finishes them",
            plan.campaign, status.pending
        ));
    }
    if let Some(why) = ran.write_error {
        anyhow::bail!(
            "{}: a job could not be committed, so no further job started: {why}. The {} committed jobs are kept; \
             {} are left to run: free space or mend the permissions, then `heterosph resume {}`",
            plan.campaign,
            status.done + status.failed,
            status.pending,
            store.dir.display()
        );
    }
    manifest.finished_unix_s = Some(unix_now());
    write_atomically(&manifest_path, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    Ok(outcome(&status))
}

/// Refuses the campaign, naming the jobs, if a pending job's memory estimate exceeds the budget;
/// warns if as many jobs at once as there are threads could exceed it together.
fn check_memory(
    pending: &[&crate::campaign::Job],
    campaign_path: &Path,
    memory: Option<u64>,
    threads: Option<usize>,
) -> Result<()> {
    use crate::run::memory;
    let budget = memory::budget(memory);
    let mut refused = Vec::new();
    let mut largest = 0.0f64;
    for job in pending {
        let scene = crate::run::job::job_scene(job, campaign_path).with_context(|| format!("job {}", job.id))?;
        let estimate = memory::estimate(&scene);
        largest = largest.max(estimate.bytes);
        if let Err(why) = memory::check(&format!("job {} #{}", job.id, job.index), &estimate, budget.as_ref()) {
            refused.push(why);
        }
    }
    if let Some(first) = refused.first() {
        anyhow::bail!(
            "{}: {} of {} jobs cannot fit in memory, so none runs. {first}",
            campaign_path.display(),
            refused.len(),
            pending.len()
        );
    }
    let at_once =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).min(pending.len());
    if let Some(b) = budget.filter(|b| at_once > 1 && at_once as f64 * largest > b.bytes) {
        crate::run::log::line(&format!(
            "warning: {at_once} jobs at once may need {} together, more than the {} that {} allows; use fewer --threads",
            memory::human(at_once as f64 * largest),
            memory::human(b.bytes),
            b.source
        ));
    }
    Ok(())
}

fn outcome(status: &crate::store::records::Status) -> Outcome {
    Outcome::of_jobs(status.failed, status.pending)
}
