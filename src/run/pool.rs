//! Runs a campaign's pending jobs on the rayon pool of the current thread budget. Each job is
//! isolated: a divergence, a setup error or a panic becomes a failed result with its reason, and the
//! campaign goes on. Every finished job is committed through the store as soon as it ends.

use super::interrupt;
use crate::campaign::spec::Output;
use crate::campaign::store::{JobStatus, Store};
use crate::campaign::{Job, Plan};
use crate::metrics::{self, Fate, Metrics};
use crate::scene::Scene;
use crate::solver::{RunSummary, Simulation, StopReason};
use rayon::prelude::*;
use serde::Serialize;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// A job's result.json: the commit header first, then what the job was and what it gave.
#[derive(Serialize)]
struct JobResult<'a> {
    job_id: &'a str,
    plan_hash: &'a str,
    index: usize,
    status: JobStatus,
    reason: Option<String>,
    field: &'a str,
    replicate: usize,
    seed: u64,
    seed_hex: String,
    cell: &'a [(String, toml::Value)],
    #[serde(skip_serializing_if = "Option::is_none")]
    sample_point: Option<usize>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    sample: &'a [(String, toml::Value)],
    /// The job whose run this result is (same physics key, see `plan::physics_key`); none when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    result_of: Option<&'a str>,
    wall_time_s: f64,
    summary: Option<&'a RunSummary>,
    metrics: Option<&'a Metrics>,
    scene: &'a toml::Table,
}

/// How one job ended, for the caller's count.
#[derive(Clone, Debug)]
pub struct JobReport {
    pub index: usize,
    pub status: JobStatus,
    pub reason: Option<String>,
}

/// A job's run: its summary, metrics and, when its frames were asked for and could not be written,
/// why not.
type Run = (RunSummary, Metrics, Option<String>);

/// Runs a job; with `frames` (steps between frames, directory) the run writes its ParaView frames
/// as it goes.
fn simulate(
    job: &Job,
    campaign_path: &Path,
    deadline: Option<f64>,
    frames: Option<(u64, &Path)>,
) -> Result<Run, String> {
    let scene = job_scene(job, campaign_path)?;
    let mut sim = Simulation::new(scene.setup()).map_err(|e| e.to_string())?;
    let deadline = deadline.map(|s| Instant::now() + std::time::Duration::from_secs_f64(s));
    let mut writer = frames.map(|(every, dir)| super::frames::FrameWriter::new(&scene, every, dir));
    let summary = match &mut writer {
        Some(Ok(w)) => sim.run_observed(Some(interrupt::flag()), deadline, &mut |s| w.observe(s)),
        _ => sim.run_until(Some(interrupt::flag()), deadline),
    };
    let metrics = metrics::evaluate(&scene, &sim, &summary);
    let frame_error = writer.and_then(|w| w.and_then(|w| w.finish(&sim)).err()).map(|e| format!("{e:#}"));
    Ok((summary, metrics, frame_error))
}

/// A job's resolved scene, validated (errors name the campaign file).
pub fn job_scene(job: &Job, campaign_path: &Path) -> Result<Scene, String> {
    let text = toml::to_string(&job.scene).map_err(|e| e.to_string())?;
    Scene::parse(&text, campaign_path).map_err(|e| e.to_string())
}

/// What a pool of jobs did: a report per job that ended, and the first failure to write the store,
/// after which no job started.
pub struct Ran {
    pub reports: Vec<JobReport>,
    pub write_error: Option<String>,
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
            let frames = output.vtk_every(job).map(|every| (every, frame_dir.as_path()));
            let outcome = catch_unwind(AssertUnwindSafe(|| simulate(job, campaign_path, deadline_s, frames)))
                .unwrap_or_else(|panic| {
                    let message = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_else(|| "unknown panic".into());
                    Err(format!("panic: {message}"))
                });
            let wall_time_s = started.elapsed().as_secs_f64();
            // Interrupted in the run, or while its frames were written.
            if outcome.as_ref().is_ok_and(|(s, _, f)| {
                s.stop_reason == StopReason::Interrupted || (f.is_some() && interrupt::requested())
            }) {
                super::log::line(&format!("job {} #{} interrupted: not committed", job.id, job.index));
                return Vec::new();
            }
            let (status, reason, summary, metrics) = match &outcome {
                // The run's result is kept; the job fails so that `resume --retry-failed` writes the frames.
                Ok((summary, metrics, Some(why))) => (
                    JobStatus::Failed,
                    Some(format!("cannot write its ParaView frames: {why}")),
                    Some(summary),
                    Some(metrics),
                ),
                Ok((summary, metrics, None)) => match &summary.stop_reason {
                    StopReason::Deadline => (
                        JobStatus::Failed,
                        Some(format!("deadline: {:.1} s of wall time passed", deadline_s.unwrap_or(0.0))),
                        Some(summary),
                        Some(metrics),
                    ),
                    StopReason::Diverged(why) => {
                        (JobStatus::Failed, Some(format!("diverged: {why}")), Some(summary), Some(metrics))
                    }
                    _ => (JobStatus::Ok, None, Some(summary), Some(metrics)),
                },
                Err(why) => (JobStatus::Failed, Some(why.clone()), None, None),
            };
            let (run_status, run_reason) = (status, reason);
            let mut reports = Vec::with_capacity(group.len());
            // The same files for every job of the group: built once.
            let files: Vec<(&str, Vec<u8>)> = summary
                .map(|s| ("history.csv", crate::export::history::history_csv(s).into_bytes()))
                .into_iter()
                .collect();
            for (k, &job) in group.iter().enumerate() {
                let (status, reason) = (run_status, run_reason.clone());
                let (result_of, wall_time_s) =
                    if k == 0 { (None, wall_time_s) } else { (Some(group[0].id.as_str()), 0.0) };
                let result = JobResult {
                    job_id: &job.id,
                    plan_hash: &plan.hash,
                    index: job.index,
                    status,
                    reason: reason.clone(),
                    field: &job.field,
                    replicate: job.replicate,
                    seed: job.seed,
                    seed_hex: format!("{:016x}", job.seed),
                    cell: &job.cell,
                    sample_point: job.sample_point,
                    sample: &job.sample,
                    result_of,
                    wall_time_s,
                    summary,
                    metrics,
                    scene: &job.scene,
                };
                let committed = serde_json::to_vec_pretty(&result)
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
                    metrics.and_then(|m| m.projectile).filter(|_| status == JobStatus::Ok).map(|p| match p.outcome {
                        Fate::Perforated => format!(", perforated, V_r {:.1} m/s", p.residual_velocity_m_s),
                        Fate::Stopped => ", stopped in the target, V_r 0".to_string(),
                        Fate::InsideAtEndTime => format!(
                            ", still inside at the end time (moving at {:.1} m/s), V_r not known",
                            p.final_axial_velocity_m_s
                        ),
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
