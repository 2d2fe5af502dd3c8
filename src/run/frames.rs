//! ParaView frames of a finished run. The solver's run loop takes no observer, so the frames come from
//! a replay: a fresh simulation of the same setup, stepped as many times as the run was, with every
//! Nth state (and the first and last) written through `export::vtk`. The solver is deterministic, so
//! the replay passes through the run's own states; the final positions are compared to make sure.
//! Costs a second run of the job; only the jobs asked for write frames. Does not write result files.

use crate::campaign::store::write_atomically;
use crate::export::vtk;
use crate::scene::Scene;
use crate::solver::{RunSummary, Simulation, StopReason};
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// What a frame writer left in its directory.
#[derive(Clone, Debug, PartialEq)]
pub struct Frames {
    /// The steps written, in order.
    pub steps: Vec<u64>,
    /// Their physical times (s).
    pub times_s: Vec<f64>,
}

/// File names of a frame's particles and projectile.
pub fn frame_files(step: u64) -> (String, String) {
    (format!("particles_{step:08}.vtp"), format!("projectile_{step:08}.vtp"))
}

/// Replays the run of `scene` that ended as `summary` (its final state in `run`) and writes a frame
/// every `every` steps, plus the first and last, into `dir` (emptied first): `particles.pvd` and
/// `projectile.pvd` (when the scene has one) with their `.vtp` files. Stops with an error when
/// `stop` is set.
pub fn write_frames(
    scene: &Scene,
    run: &Simulation,
    summary: &RunSummary,
    every: u64,
    dir: &Path,
    stop: Option<&AtomicBool>,
) -> Result<Frames> {
    if every == 0 {
        bail!("frames every 0 steps: must be at least 1");
    }
    if dir.exists() {
        std::fs::remove_dir_all(dir).with_context(|| format!("cannot clear the frame directory {}", dir.display()))?;
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create the frame directory {}", dir.display()))?;
    let nominal_mass_kg = scene.material.elastic().density * scene.lattice.spacing.powi(3);
    let projectile = scene.projectile.map(|p| {
        let (body, _) = p.build(&scene.lattice, &scene.material.elastic());
        (body.shape, body.axis)
    });
    let mut replay = Simulation::new(scene.setup()).map_err(|e| anyhow!("cannot set up the replay for frames: {e}"))?;
    let mut frames = Frames { steps: Vec::new(), times_s: Vec::new() };
    let mut write = |sim: &Simulation| -> Result<()> {
        let (particles, body) = frame_files(sim.steps());
        write_atomically(&dir.join(&particles), vtk::particles_vtp(sim, nominal_mass_kg).as_bytes())?;
        if let (Some((shape, axis)), Some(state)) = (&projectile, sim.projectile()) {
            write_atomically(&dir.join(&body), vtk::projectile_vtp(shape, *axis, &state, sim.time()).as_bytes())?;
        }
        frames.steps.push(sim.steps());
        frames.times_s.push(sim.time());
        Ok(())
    };
    write(&replay)?;
    while replay.steps() < summary.steps {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            bail!("interrupted while writing frames at step {}", replay.steps());
        }
        replay.step().map_err(|why| anyhow!("the replay for frames diverged at step {}: {why}", replay.steps()))?;
        if replay.steps() % every == 0 || replay.steps() == summary.steps {
            write(&replay)?;
        }
    }
    // A run that diverged inside a step left that step's partial state; the replay stops before it.
    if !matches!(summary.stop_reason, StopReason::Diverged(_)) && replay.position() != run.position() {
        bail!("the replay for frames did not reproduce the run's final state (the solver is not deterministic)");
    }
    let listing = |part: usize| -> Vec<(f64, String)> {
        frames
            .steps
            .iter()
            .zip(&frames.times_s)
            .map(|(&s, &t)| (t, if part == 0 { frame_files(s).0 } else { frame_files(s).1 }))
            .collect()
    };
    write_atomically(&dir.join("particles.pvd"), vtk::collection(&listing(0)).as_bytes())?;
    if projectile.is_some() {
        write_atomically(&dir.join("projectile.pvd"), vtk::collection(&listing(1)).as_bytes())?;
    }
    Ok(frames)
}
