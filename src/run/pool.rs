//! Runs a campaign's pending jobs on the rayon pool of the current thread budget. Each job is
//! isolated: a divergence, a setup error or a panic becomes a failed result with its reason, and the
//! campaign goes on. Every finished job is committed through the store as soon as it ends.

use super::interrupt;
use super::job::{self, JobRun};
use crate::campaign::results::Store;
use crate::campaign::spec::Output;
use crate::campaign::{Job, Plan};
use crate::metrics::Fate;
use crate::store::record::{JobStatus, RunFailure, RunRecord};
use rayon::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How one job ended, for the caller's count.
#[derive(Clone, Debug)]
pub struct JobReport {
    pub index: usize,
    pub status: JobStatus,
    pub reason: Option<String>,
}

/// What a pool of jobs did: a report per job that ended, and the first failure to write the store,
/// after which no job started.
pub struct Ran {
    pub reports: Vec<JobReport>,
    pub write_error: Option<String>,
}

/// A panic's message, as the failure records it.
fn panic_message(panic: Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `pending` (in plan order as far as the pool allows), committing each as it ends. A job that
/// passes `deadline_s` of wall time fails with that reason; once a signal arrives no job starts and
/// the running ones stop uncommitted (they stay pending for `resume`). Once a commit fails (a full
/// disk, a store made read-only) no job starts either: the running ones end and try to commit.
pub fn run_jobs(
    store: &Store,
    plan: &Plan,
    pending: &[&Job],
    campaign_path: &Path,
    deadline_s: Option<f64>,
    output: &Output,
) -> Ran {
    let write_error = std::sync::OnceLock::<String>::new();
    let progress = super::progress::Progress::new(pending.len());
    let finished = AtomicUsize::new(0);
    let total = pending.len();
    let groups = twin_groups(pending, output);
    let mut reports: Vec<JobReport> = groups
        .par_iter()
        .flat_map_iter(|group| {
            let job = group[0];
            if interrupt::requested() || write_error.get().is_some() {
                return Vec::new();
            }
            let started = Instant::now();
            let frame_dir = store.job_dir(job).join("vtk");
            let run_progress = progress.run(format!("job {} #{}", job.id, job.index));
            let options = job::Options {
                deadline_s,
                frames: output.vtk_every(job).map(|every| (every, frame_dir.as_path(), output.whole_body)),
                progress: Some(&run_progress),
            };
            let run = catch_unwind(AssertUnwindSafe(|| job::run(job, campaign_path, options)))
                .unwrap_or_else(|panic| Err(RunFailure::Panic(panic_message(panic))));
            drop(run_progress);
            let wall_time_s = started.elapsed().as_secs_f64();
            if job::interrupted(&run) {
                super::log::line(&format!("job {} #{} interrupted: not committed", job.id, job.index));
                return Vec::new();
            }
            let mut reports = Vec::with_capacity(group.len());
            // The same files for every job of the group: built once.
            let files: Vec<(&str, Vec<u8>)> = run
                .as_ref()
                .ok()
                .map(|r: &JobRun| ("history.csv", crate::export::history::history_csv(&r.summary).into_bytes()))
                .into_iter()
                .collect();
            for (k, &job) in group.iter().enumerate() {
                // The first of the group ran; the others are its result, at no cost of their own.
                let (result_of, wall_time_s) =
                    if k == 0 { (None, wall_time_s) } else { (Some(group[0].id.as_str()), 0.0) };
                let record = RunRecord::new(job, &plan.hash, job::outcome(&run, deadline_s, wall_time_s), result_of);
                let (status, reason) = (record.status, record.failure.as_ref().map(RunFailure::describe));
                let committed = serde_json::to_vec_pretty(&record)
                    .map_err(|e| e.to_string())
                    .and_then(|json| store.commit(job, &files, &json).map_err(|e| format!("{e:#}")));
                let (status, reason) = match committed {
                    Ok(()) => (status, reason),
                    Err(why) => {
                        write_error.get_or_init(|| why.clone());
                        (JobStatus::Failed, Some(format!("not committed: {why}")))
                    }
                };
                let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
                // Only what was computed: a failed job prints no velocity.
                let residual =
                    record.metrics.as_ref().and_then(|m| m.projectile).filter(|_| status == JobStatus::Ok).map(|p| {
                        match p.outcome {
                            Fate::Perforated => format!(", perforated, V_r {:.1} m/s", p.residual_velocity_m_s),
                            Fate::Stopped => ", stopped in the target, V_r 0".to_string(),
                            Fate::InsideAtEndTime => format!(
                                ", still inside at the end time (moving at {:.1} m/s), V_r not known",
                                p.final_axial_velocity_m_s
                            ),
                        }
                    });
                let took = match result_of {
                    None => format!("in {wall_time_s:.1} s"),
                    Some(id) => format!("(the result of job {id}, same physics)"),
                };
                let point = match crate::campaign::plan::point_label(&job.cell) {
                    label if label.is_empty() => label,
                    label => format!(", {label}"),
                };
                let line = format!(
                    "[{n}/{total}] job {} #{} ({}{point}, replicate {}) {}{} {took}{}",
                    job.id,
                    job.index,
                    job.field,
                    job.replicate,
                    crate::scene::file_name(&status),
                    residual.unwrap_or_default(),
                    reason.as_ref().map(|r| format!(": {r}")).unwrap_or_default()
                );
                progress.finished(&line, status == JobStatus::Failed);
                reports.push(JobReport { index: job.index, status, reason });
            }
            reports
        })
        .collect();
    progress.finish();
    reports.sort_by_key(|r| r.index);
    Ran { reports, write_error: write_error.into_inner() }
}

/// The pending jobs grouped by physics key, in plan order: the first of a group runs and the others
/// commit its result. A job that writes ParaView frames runs on its own.
fn twin_groups<'a>(pending: &[&'a Job], output: &Output) -> Vec<Vec<&'a Job>> {
    let mut groups: Vec<Vec<&Job>> = Vec::new();
    let mut by_key: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for &job in pending {
        let key = match crate::campaign::plan::physics_key(job) {
            Ok(key) if output.vtk_every(job).is_none() => key,
            _ => format!("own:{}", job.id),
        };
        match by_key.get(&key) {
            Some(&g) => groups[g].push(job),
            None => {
                by_key.insert(key, groups.len());
                groups.push(vec![job]);
            }
        }
    }
    groups
}
