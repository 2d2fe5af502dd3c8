//! Run control: the time loop to the end time, sampling the history, with the early stop of the
//! scene's stop rule, interruption, a deadline, and the energy balance as a divergence check.

use super::Simulation;
use crate::solver::body::StopRule;
use crate::solver::summary::{HistorySample, RunSummary, StopReason, SymmetrySummary};
use crate::solver::tensor::dot;
use std::time::Instant;

/// History samples over which an exited projectile must stay free and the damage settled before a
/// run stops early.
pub const SETTLING_SAMPLES: usize = 10;

impl Simulation {
    /// Runs to the end time, sampling the history every output interval, or stops early once the
    /// projectile has left (see `StopReason::ProjectileExited`). An energy balance off by more than
    /// half the energy in the system counts as divergence.
    pub fn run(&mut self) -> RunSummary {
        self.run_until(None, None)
    }

    /// `run`, stopping early when `stop` is set or `deadline` passes (checked every step).
    pub fn run_until(&mut self, stop: Option<&std::sync::atomic::AtomicBool>, deadline: Option<Instant>) -> RunSummary {
        self.run_observed(stop, deadline, &mut |_| {})
    }

    /// `run_until`, showing `observe` the state before the first step and after every step (frames,
    /// probes); the observer cannot change the run.
    pub fn run_observed(
        &mut self,
        stop: Option<&std::sync::atomic::AtomicBool>,
        deadline: Option<Instant>,
        observe: &mut dyn FnMut(&Simulation),
    ) -> RunSummary {
        let started = Instant::now();
        observe(self);
        let end = self.numerics.end_time;
        let interval = self.numerics.output_interval;
        let mut history = vec![self.sample()];
        let mut next_output = interval;
        let mut stop_reason = StopReason::EndTime;
        let mut damage_history = vec![self.total_damage()];
        // The last step lands on or just past the end time; the 1e-9 margin keeps a round-off
        // remainder from adding one more step.
        while self.time < end * (1.0 - 1e-9) {
            if stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
                stop_reason = StopReason::Interrupted;
                break;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                stop_reason = StopReason::Deadline;
                break;
            }
            if let Err(why) = self.step() {
                stop_reason = StopReason::Diverged(why);
                break;
            }
            observe(self);
            if self.time >= next_output * (1.0 - 1e-9) || self.time >= end * (1.0 - 1e-9) {
                let sample = self.sample();
                history.push(sample);
                while next_output <= self.time * (1.0 + 1e-9) {
                    next_output += interval;
                }
                damage_history.push(self.total_damage());
                if let Some(reason) = self.early_stop(&history, &damage_history) {
                    stop_reason = reason;
                    break;
                }
                let error = sample.energy.relative_error();
                if !error.is_finite() || error > 0.5 {
                    stop_reason = StopReason::Diverged(format!(
                        "energy balance off by {:.1} % at t = {:.6e} s",
                        100.0 * error,
                        self.time
                    ));
                    break;
                }
            }
        }
        if history.last().map(|s| s.step) != Some(self.steps) {
            history.push(self.sample());
        }
        let wall_time_s = started.elapsed().as_secs_f64();
        let max_relative_energy_error = history.iter().map(|s| s.energy.relative_error()).fold(0.0, f64::max);
        let copies = self.ghosts.symmetry.multiplicity();
        RunSummary {
            stop_reason,
            steps: self.steps,
            simulated_time_s: self.time,
            wall_time_s,
            particle_steps_per_s: self.discretisation.particles as f64 * self.steps as f64 / wall_time_s.max(1e-12),
            threads: rayon::current_num_threads(),
            discretisation: self.discretisation,
            deleted_particles: copies * (0..self.real()).filter(|&i| self.is_deleted(i)).count(),
            deletions: self.deletions.scaled(copies),
            comminuted: Some(self.comminuted_summary()),
            broken_bonds: self.broken_bonds(),
            reference_updates: self.reference_updates,
            pair_layout: self.pair_layout,
            pair_layout_why: self.pair_layout_why.clone(),
            energy: self.energy(),
            max_relative_energy_error,
            phase_times: self.phase_times,
            history,
            symmetry: (!self.ghosts.symmetry.is_none()).then(|| SymmetrySummary {
                planes: self.ghosts.symmetry.names(),
                multiplicity: copies,
                modelled_particles: self.real(),
                ghost_particles: self.ghosts.len(),
                unmirrored_particles: self.unmirrored,
            }),
        }
    }

    /// Whether the run has answered its question under the scene's stop rule, judged on the last
    /// SETTLING_SAMPLES samples: the projectile out of contact and moving away (beyond the rear or
    /// back from the front) with the summed damage unchanged (`DamageSettled`) or with its velocity
    /// unchanged (`ResidualVelocity`, which also stops once the projectile no longer moves forward).
    fn early_stop(&self, history: &[HistorySample], damage: &[f64]) -> Option<StopReason> {
        let p = self.projectile.as_ref()?;
        let axial = dot(p.body.velocity, p.body.axis);
        if self.numerics.stop == StopRule::ResidualVelocity && axial <= 0.0 {
            return Some(StopReason::ProjectileStopped);
        }
        if history.len() <= SETTLING_SAMPLES {
            return None;
        }
        let recent = &history[history.len() - SETTLING_SAMPLES..];
        let free = recent.iter().all(|s| s.projectile.is_some_and(|q| q.contact_force_n == [0.0; 3]));
        let lowest = self.initial_position[..self.real()].iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
        let beyond_rear = p.body.tip[2] < lowest && axial > 0.0;
        let settled = match self.numerics.stop {
            // The summed damage grew by less than 1e-6 of itself over the window.
            StopRule::DamageSettled => {
                let window = &damage[damage.len() - SETTLING_SAMPLES..];
                window[window.len() - 1] - window[0] <= 1e-6 * window[window.len() - 1]
            }
            // Nothing but contact acts on the projectile, so a free flight keeps its velocity to
            // the bit; a touch between two samples shows as a change.
            StopRule::ResidualVelocity => {
                let velocity = |s: &HistorySample| s.projectile.map(|q| q.velocity_m_s);
                velocity(&recent[0]).is_some() && recent.iter().all(|s| velocity(s) == velocity(&recent[0]))
            }
        };
        (free && (beyond_rear || axial < 0.0) && settled).then_some(StopReason::ProjectileExited)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// The phase times are parts of the step's time: none negative, together no more than the
    /// steps took, and the steps no longer than the run. The two passes always do work.
    #[test]
    fn the_phase_times_are_parts_of_the_run() {
        let text = "[block]\nsize_m = [0.05, 0.05, 0.05]\nspacing_m = 0.01\n\
             [material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n\
             [initial]\nvelocity_m_s = [0.0, 0.0, -5.0]\n\
             [numerics]\nend_time_s = 2e-5\n";
        let scene = Scene::parse(text, std::path::Path::new("phases.toml")).unwrap();
        let summary = Simulation::new(scene.setup()).unwrap().run();
        let t = summary.phase_times;
        let parts = [t.bonds_s, t.stress_s, t.pair_forces_s, t.contact_s];
        assert!(parts.iter().all(|&p| p >= 0.0), "{t:?}");
        assert!(t.stress_s > 0.0 && t.pair_forces_s > 0.0, "{t:?}");
        assert!(parts.iter().sum::<f64>() <= t.step_s, "{t:?}");
        assert!(t.step_s <= summary.wall_time_s, "{t:?} against {} s", summary.wall_time_s);
    }
}
