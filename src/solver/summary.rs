//! What a run reports: the summary written into result.json, its history rows, why it stopped, and
//! the counts and times it gathers. Types only; `simulation` fills them.

use super::energy::EnergyLedger;
use super::layout::PairLayout;
use super::tensor::Vec3;
use serde::{Deserialize, Serialize};

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", content = "detail", rename_all = "snake_case")]
pub enum StopReason {
    /// Reached the scene's end time.
    #[default]
    EndTime,
    /// The projectile left the block and stayed out of contact over the settling window; under
    /// `StopRule::DamageSettled` the damage also stopped changing, under `ResidualVelocity` the
    /// projectile's velocity did.
    ProjectileExited,
    /// `StopRule::ResidualVelocity`: the projectile stopped moving forward inside the target
    /// (embedded or rebounding), so it does not perforate.
    ProjectileStopped,
    /// The caller asked the run to stop (a signal); the state is incomplete.
    Interrupted,
    /// The run's wall-clock deadline passed; the state is incomplete.
    Deadline,
    /// The state became unphysical; the detail says how.
    Diverged(String),
}

impl StopReason {
    /// As result.json names it: "end_time", "diverged".
    pub fn kind(&self) -> &'static str {
        match self {
            StopReason::EndTime => "end_time",
            StopReason::ProjectileExited => "projectile_exited",
            StopReason::ProjectileStopped => "projectile_stopped",
            StopReason::Interrupted => "interrupted",
            StopReason::Deadline => "deadline",
            StopReason::Diverged(_) => "diverged",
        }
    }

    /// The kind with the detail: "end_time", "diverged: ...".
    pub fn describe(&self) -> String {
        match self {
            StopReason::Diverged(why) => format!("diverged: {why}"),
            other => other.kind().into(),
        }
    }
}

/// One row of the time history.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct HistorySample {
    pub time_s: f64,
    pub step: u64,
    pub dt_s: f64,
    pub energy: EnergyLedger,
    /// Σ m v (kg m/s).
    pub momentum_kg_m_s: Vec3,
    /// max |v| over the particles (m/s).
    pub max_speed_m_s: f64,
    #[serde(deserialize_with = "crate::nan::present")]
    pub projectile: Option<ProjectileSample>,
}

/// The projectile's state in a history row.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ProjectileSample {
    pub tip_m: Vec3,
    pub velocity_m_s: Vec3,
    /// Total contact force on the projectile (N).
    pub contact_force_n: Vec3,
}

/// Counts that describe the discretisation.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, Default)]
pub struct Discretisation {
    pub particles: usize,
    pub directed_pairs: usize,
    pub mean_neighbours: f64,
    pub min_neighbours: usize,
    pub max_neighbours: usize,
    pub spacing_m: f64,
    pub smoothing_length_m: f64,
    pub support_m: f64,
}

/// What a finished run reports.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct RunSummary {
    pub stop_reason: StopReason,
    pub steps: u64,
    pub simulated_time_s: f64,
    pub wall_time_s: f64,
    #[serde(deserialize_with = "crate::nan::f64")]
    pub particle_steps_per_s: f64,
    pub threads: usize,
    pub discretisation: Discretisation,
    /// Particles deleted (det F out of bounds, cut off, or no usable neighbourhood left) under
    /// `comminution = "debris"`; their mass stays.
    pub deleted_particles: usize,
    /// The deleted particles by cause.
    pub deletions: Deletions,
    /// The comminuted zone: the particles converted, by cause (docs/MODEL.md §3). None in a record
    /// written before the zone existed (schema version 3).
    #[serde(deserialize_with = "crate::nan::present")]
    pub comminuted: Option<ComminutedZoneSummary>,
    /// Directed pairs whose bond was deleted, among the pairs of the last reference configuration.
    pub broken_bonds: usize,
    /// How often the reference configuration was updated (docs/MODEL.md §1).
    pub reference_updates: u64,
    /// How the pairs were laid out (`solver::layout`), and why the last reference configuration took
    /// its layout.
    pub pair_layout: PairLayout,
    pub pair_layout_why: String,
    pub energy: EnergyLedger,
    /// Largest relative energy-balance error over the history samples.
    #[serde(deserialize_with = "crate::nan::f64")]
    pub max_relative_energy_error: f64,
    /// Where the steps' wall time went.
    pub phase_times: PhaseTimes,
    pub history: Vec<HistorySample>,
    /// The mirror planes, for a model cut at them (absent for a whole body).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<SymmetrySummary>,
}

/// Wall time of the parts of a step (s), summed over the run: where the solver's time goes
/// (docs/PERFORMANCE.md). Timing only; nothing in the results depends on it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Bond updates (and the bonds of particles deleted in pass 1), with the shape matrices rebuilt
    /// where bonds changed.
    pub bonds_s: f64,
    /// Pass 1: F and its rate, the polar decomposition and the stress update.
    pub stress_s: f64,
    /// Pass 2: the pair forces (stress, viscosity, hourglass control).
    pub pair_forces_s: f64,
    /// Particle and projectile contact, and the energy books of the forces.
    pub contact_s: f64,
    /// All of `step` (the parts above plus the kicks, the drift and the checks).
    pub step_s: f64,
}

/// Particles deleted, by why (each particle counted once, under its first cause).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Deletions {
    /// det F below DET_F_MIN (crushed or inverted).
    pub det_f_low: usize,
    /// det F above DET_F_MAX (torn apart).
    pub det_f_high: usize,
    /// The remaining bonds no longer span space (singular shape matrix).
    pub degenerate: usize,
    /// Cut off by its cut bonds: under `Separation::Stretch` more than half of the particle's
    /// reference bonds went, under `Opening` its remaining bonds span space too weakly
    /// (DETACHED_SUPPORT_FRACTION).
    pub separated: usize,
}

impl Deletions {
    /// The counts of `copies` images of a mirrored body.
    pub fn scaled(self, copies: usize) -> Deletions {
        let Deletions { det_f_low, det_f_high, degenerate, separated } = self;
        Deletions {
            det_f_low: copies * det_f_low,
            det_f_high: copies * det_f_high,
            degenerate: copies * degenerate,
            separated: copies * separated,
        }
    }
}

impl Conversions {
    /// The counts of `copies` images of a mirrored body.
    pub fn scaled(self, copies: usize) -> Conversions {
        let Conversions { det_f_low, det_f_high, degenerate, separated, crushed } = self;
        Conversions {
            det_f_low: copies * det_f_low,
            det_f_high: copies * det_f_high,
            degenerate: copies * degenerate,
            separated: copies * separated,
            crushed: copies * crushed,
        }
    }
}

/// A model cut at mirror planes (docs/MODEL.md §8): the counts of a run's summary are the whole
/// body's, `discretisation` and the speed are the modelled part's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SymmetrySummary {
    /// The planes, "x" for x = 0 and "y" for y = 0.
    pub planes: Vec<String>,
    /// Copies of the modelled part in the whole body (2 or 4).
    pub multiplicity: usize,
    /// Particles modelled, and their ghosts (the images within reach of a plane).
    pub modelled_particles: usize,
    pub ghost_particles: usize,
    /// The most real particles at any step that had come within the ghosts' band of a plane
    /// without an image: 0 unless matter flowed towards a plane from beyond the band, where the
    /// mirror would have been incomplete.
    pub unmirrored_particles: usize,
}

/// Particles converted into the comminuted zone, by the rule that converted them (docs/MODEL.md §3;
/// each counted under its first).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Conversions {
    /// det F below DET_F_MIN or above DET_F_MAX.
    pub det_f_low: usize,
    pub det_f_high: usize,
    /// The remaining bonds no longer span space (singular shape matrix).
    pub degenerate: usize,
    /// Cut off by its cut bonds (DETACHED_SUPPORT_FRACTION, or SEPARATED_BOND_FRACTION under "stretch").
    pub separated: usize,
    /// Crushed: HJC's damage D_c reached 1, where HJC's concrete has neither cohesion nor tensile
    /// strength left (A (1 - D) and T (1 - D) are zero).
    pub crushed: usize,
}

/// What the comminuted zone came to over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ComminutedZoneSummary {
    /// Particles converted into the comminuted zone, and by which rule.
    pub particles: usize,
    pub causes: Conversions,
    /// Intact particles in the current mode at the end (those beside the zone).
    pub border_particles: usize,
    /// How often the zone's candidate pairs were searched.
    pub candidate_searches: u64,
}
