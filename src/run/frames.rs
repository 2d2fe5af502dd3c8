//! ParaView frames of a run, written while it runs: an observer of the time loop writes every Nth
//! state (and the first and last) through `export::vtk`, and `finish` writes the `.pvd` collections.
//! A frame that cannot be written stops the frames, not the run; the error comes back from `finish`,
//! after the caller has saved the run's results. Does not write result files.

use crate::export::vtk;
use crate::scene::Scene;
use crate::solver::ProjectileShape;
use crate::solver::Simulation;
use crate::solver::symmetry::Flip;
use crate::solver::tensor::Vec3;
use crate::store::atomic::write_atomically;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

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

/// Writes the frames of one run into its directory.
pub struct FrameWriter {
    dir: PathBuf,
    every: u64,
    nominal_mass_kg: f64,
    projectile: Option<(ProjectileShape, Vec3)>,
    /// The whole body's particles, for a model cut at mirror planes whose frames are unfolded.
    images: Option<Vec<(usize, Flip)>>,
    frames: Frames,
    error: Option<anyhow::Error>,
}

impl FrameWriter {
    /// A writer of a frame every `every` steps of a run of `scene` into `dir` (emptied first); of
    /// the whole body (`whole_body`) or of the particles modelled.
    pub fn new(scene: &Scene, every: u64, dir: &Path, whole_body: bool) -> Result<FrameWriter> {
        if every == 0 {
            bail!("frames every 0 steps: must be at least 1");
        }
        if dir.exists() {
            std::fs::remove_dir_all(dir)
                .with_context(|| format!("cannot clear the frame directory {}", dir.display()))?;
        }
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create the frame directory {}", dir.display()))?;
        let projectile = scene.projectile.map(|p| {
            let (body, _) = p.build(&scene.whole_lattice(), &scene.material.elastic());
            (body.shape, body.axis)
        });
        Ok(FrameWriter {
            dir: dir.into(),
            every,
            nominal_mass_kg: scene.material.elastic().density * scene.lattice.spacing.powi(3),
            projectile,
            images: scene.images().filter(|_| whole_body),
            frames: Frames { steps: Vec::new(), times_s: Vec::new() },
            error: None,
        })
    }

    /// The observer of the run: writes the state if its step is due.
    pub fn observe(&mut self, sim: &Simulation) {
        if sim.steps().is_multiple_of(self.every) {
            self.write(sim);
        }
    }

    fn write(&mut self, sim: &Simulation) {
        if self.error.is_some() || self.frames.steps.last() == Some(&sim.steps()) {
            return;
        }
        let (particles, body) = frame_files(sim.steps());
        let mut written = write_atomically(
            &self.dir.join(&particles),
            vtk::particles_vtp(sim, self.images.as_deref(), self.nominal_mass_kg).as_bytes(),
        );
        if let (Ok(()), Some((shape, axis)), Some(state)) = (&written, &self.projectile, sim.projectile()) {
            written = write_atomically(
                &self.dir.join(&body),
                vtk::projectile_vtp(shape, *axis, &state, sim.time()).as_bytes(),
            );
        }
        match written {
            Ok(()) => {
                self.frames.steps.push(sim.steps());
                self.frames.times_s.push(sim.time());
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Writes the last state (if not yet written) and the `.pvd` collections of the frames written.
    pub fn finish(mut self, sim: &Simulation) -> Result<Frames> {
        self.write(sim);
        if let Some(e) = self.error {
            return Err(e);
        }
        let listing = |part: usize| -> Vec<(f64, String)> {
            let name = |s: u64| if part == 0 { frame_files(s).0 } else { frame_files(s).1 };
            self.frames.steps.iter().zip(&self.frames.times_s).map(|(&s, &t)| (t, name(s))).collect()
        };
        write_atomically(&self.dir.join("particles.pvd"), vtk::collection(&listing(0)).as_bytes())?;
        if self.projectile.is_some() {
            write_atomically(&self.dir.join("projectile.pvd"), vtk::collection(&listing(1)).as_bytes())?;
        }
        Ok(self.frames)
    }
}
