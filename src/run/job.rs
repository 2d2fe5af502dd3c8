//! One job's run, the one path that `simulate` and every campaign job take: the scene resolved from
//! the job, the setup, the time loop (stopped by a signal or a wall-clock deadline), the metrics, the
//! ParaView frames if asked, and what the record says about how it went.

use super::interrupt;
use crate::campaign::Job;
use crate::metrics::{self, Metrics};
use crate::scene::{Scene, SceneError};
use crate::solver::{RunSummary, Simulation, StopReason};
use crate::store::record::{Build, JobStatus, Outcome, RunFailure, RunRecord, SCHEMA_VERSION};
use std::path::Path;
use std::time::{Duration, Instant};

/// What a job's run gave.
pub struct JobRun {
    pub summary: RunSummary,
    pub metrics: Metrics,
    /// Neighbour search, reference pair data and shape matrices (s).
    pub setup_wall_time_s: f64,
    /// Why its frames, when asked for, could not be written.
    pub frame_error: Option<String>,
}

/// How a job runs beyond its scene.
#[derive(Clone, Copy, Default)]
pub struct Options<'a> {
    /// Wall-clock limit of the run (s).
    pub deadline_s: Option<f64>,
    /// Steps between ParaView frames, their directory, and whether they unfold a model cut at
    /// mirror planes into the whole body.
    pub frames: Option<(u64, &'a Path, bool)>,
    /// Prints progress lines within the run.
    pub progress: Option<&'a super::progress::RunProgress>,
}

/// A job's resolved scene, validated; `base` is the file its relative paths are relative to, and
/// names it in errors.
pub fn job_scene(job: &Job, base: &Path) -> Result<Scene, SceneError> {
    let text = toml::to_string(&job.scene)
        .map_err(|e| SceneError::Parse { path: base.into(), message: format!("job {}: {e}", job.id) })?;
    Scene::parse(&text, base)
}

/// Runs the job. A scene that cannot be set up is a failure; a run that diverges or passes its
/// deadline is a run, whose record says so (`outcome`).
pub fn run(job: &Job, base: &Path, options: Options) -> Result<JobRun, RunFailure> {
    let started = Instant::now();
    let scene = job_scene(job, base).map_err(|e| RunFailure::Setup(e.to_string()))?;
    let mut sim = Simulation::new(scene.setup()).map_err(|e| RunFailure::Setup(e.to_string()))?;
    let setup_wall_time_s = started.elapsed().as_secs_f64();
    let deadline = options.deadline_s.map(|s| Instant::now() + Duration::from_secs_f64(s));
    let mut writer =
        options.frames.map(|(every, dir, whole)| super::frames::FrameWriter::new(&scene, every, dir, whole));
    let end_time = scene.numerics.end_time;
    let summary = sim.run_observed(Some(interrupt::flag()), deadline, &mut |sim| {
        if let Some(progress) = options.progress {
            progress.observe(sim.time(), end_time, sim.steps());
        }
        if let Some(Ok(w)) = &mut writer {
            w.observe(sim);
        }
    });
    let metrics = metrics::evaluate(&scene, &sim, &summary);
    let frame_error = writer.and_then(|w| w.and_then(|w| w.finish(&sim)).err()).map(|e| format!("{e:#}"));
    Ok(JobRun { summary, metrics, setup_wall_time_s, frame_error })
}

/// Whether a run was stopped by a signal (in the run, or while its frames were written): such a run
/// is not committed, and its job stays pending.
pub fn interrupted(run: &Result<JobRun, RunFailure>) -> bool {
    run.as_ref().is_ok_and(|r| {
        r.summary.stop_reason == StopReason::Interrupted || (r.frame_error.is_some() && interrupt::requested())
    })
}

/// What the record says of a run that took `wall_time_s` under the deadline `deadline_s`.
pub fn outcome(run: &Result<JobRun, RunFailure>, deadline_s: Option<f64>, wall_time_s: f64) -> Outcome<'_> {
    let failed = |failure| (JobStatus::Failed, Some(failure));
    let (status, failure) = match run {
        Err(failure) => failed(failure.clone()),
        // The run's result is kept; the job fails so that `resume --retry-failed` writes the frames.
        Ok(JobRun { frame_error: Some(why), .. }) => failed(RunFailure::Frames(why.clone())),
        Ok(r) => match &r.summary.stop_reason {
            StopReason::Deadline => failed(RunFailure::Deadline(deadline_s.unwrap_or(f64::NAN))),
            StopReason::Diverged(why) => failed(RunFailure::Diverged(why.clone())),
            _ => (JobStatus::Ok, None),
        },
    };
    let ran = run.as_ref().ok();
    Outcome {
        status,
        failure,
        wall_time_s,
        setup_wall_time_s: ran.map(|r| r.setup_wall_time_s),
        summary: ran.map(|r| &r.summary),
        metrics: ran.map(|r| &r.metrics),
    }
}

// Here, not in the store, because a record is made from a planned job: the store knows jobs by id.
impl RunRecord {
    /// The record of `job` of the plan `plan_hash`, as this binary writes it; `result_of` names the
    /// job whose run it is, when it is not its own.
    pub fn new(job: &Job, plan_hash: &str, outcome: Outcome, result_of: Option<&str>) -> RunRecord {
        RunRecord {
            schema_version: SCHEMA_VERSION,
            tool: "heterosph".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            build: Build::current(),
            job_id: job.id.clone(),
            plan_hash: plan_hash.into(),
            index: job.index,
            status: outcome.status,
            failure: outcome.failure,
            field: job.field.clone(),
            replicate: job.replicate,
            seed: job.seed,
            seed_hex: format!("{:016x}", job.seed),
            cell: job.cell.clone(),
            sample_point: job.sample_point,
            sample: job.sample.clone(),
            result_of: result_of.map(str::to_string),
            wall_time_s: outcome.wall_time_s,
            setup_wall_time_s: outcome.setup_wall_time_s,
            summary: outcome.summary.cloned(),
            metrics: outcome.metrics.cloned(),
            scene: job.scene.clone(),
        }
    }
}
