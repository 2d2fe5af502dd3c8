//! A body being simulated: `Simulation`, its reference data and state as per-field arrays, the
//! bounds that declare a run diverged or a particle destroyed, and the per-particle read-outs. Every
//! parallel loop gathers into particle i and writes only i, and every reduction that feeds the
//! physics is exact (max) or sequential, so results do not depend on the thread count. By job:
//! `setup` builds it, `step` advances it (velocity Verlet, docs/MODEL.md §1), `bonds` cuts bonds
//! and deletes particles (§3), `reference_update` replaces the reference configuration (§1),
//! `readout` gives the energy ledger (§6), momentum and history samples, and `run` is the time loop.

mod bonds;
mod comminution;
mod mirror;
mod readout;
mod reference_update;
mod run;
mod setup;
mod step;

pub use readout::BodyView;
pub use run::SETTLING_SAMPLES;

use super::body::{Constraint, Numerics};
use super::collision::{CollisionLaw, Collisions};
use super::comminuted::ComminutedZone;
use super::forces::{ForceConstants, ParticleForce};
use super::kernel::Kernel;
use super::layout::PairLayout;
use super::material::{Material, MaterialPoint};
use super::projectile::{ContactLaw, Projectile};
use super::reference::ReferencePairs;
use super::summary::{Deletions, Discretisation, PhaseTimes};
use super::symmetry::Ghosts;
use super::tensor::{Mat3, Vec3, scale, sub};
use super::tiles::PairTiles;
use mirror::MirrorBonds;
use std::collections::BTreeMap;

/// A particle faster than this multiple of (c_p + the fastest initial or prescribed speed) means the
/// run has diverged: no physical process here accelerates matter that far.
pub const SPEED_BOUND_FACTOR: f64 = 3.0;

/// Under `Separation::Stretch`, a particle that keeps fewer than this fraction of its reference
/// bonds is debris: one side of a crack keeps more than half of a particle's bonds (the bonds that
/// cross a plane through its neighbourhood are at most half), so only a particle cut off on
/// several sides goes. Without this rule such a particle, its few bonds still carrying the full
/// stress through a nearly singular shape matrix, blew the coarse paper target up (energy error
/// 85 % at 42 us); any fraction from 0.3 to 0.7 closes its balance to 0.04-0.05 %.
pub const SEPARATED_BOND_FRACTION: f64 = 0.5;

/// Under `Separation::Opening`, a particle whose remaining bonds span space more weakly than this
/// share of the weakest neighbourhood of the intact body (the smallest eigenvalue of the shape
/// matrix K_i, which is smallest at the block's corners) is debris: its gradient would rest on
/// fewer and flatter partners than any particle the run starts with. A fragment's corner as good as
/// the block's own stays; a particle left on a sheet or a thread of bonds goes.
pub const DETACHED_SUPPORT_FRACTION: f64 = 0.5;

/// Why a setup cannot be simulated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SetupError {
    #[error("the body has no particles")]
    Empty,
    #[error("particle {0} has a degenerate neighbourhood (singular shape matrix); raise kappa")]
    DegenerateNeighbourhood(usize),
    #[error("symmetry planes need [numerics] reference_update = 0: the reference update does not mirror its ghosts")]
    MirroredReferenceUpdate,
    #[error("particle {particle} does not lie on the positive side of the symmetry plane {axis} = 0")]
    BeyondPlane { particle: usize, axis: &'static str },
    #[error(
        "particle {particle}: crack band {width_m:.4e} m exceeds the snap-back limit 2 E G_F / f_t,max^2 = {limit_m:.4e} m; refine the lattice"
    )]
    CrackBandTooWide { particle: usize, width_m: f64, limit_m: f64 },
}

/// The rigid projectile during a run.
#[derive(Clone, Copy, Debug)]
struct ProjectileState {
    body: Projectile,
    contact: ContactLaw,
    /// V^{n+1/2} + dt/(2M) F^n, the time level of the particles' velocity estimate.
    velocity_estimate: Vec3,
    /// Total contact force on the projectile (N), summed in particle order.
    force: Vec3,
}

/// The axis-aligned box outside which no particle can touch the projectile: the tip and the rear
/// centre, widened by the shank radius and the particles' contact radius.
fn contact_box(p: &ProjectileState) -> (Vec3, Vec3) {
    let shape = &p.body.shape;
    let rear = sub(p.body.tip, scale(shape.length, p.body.axis));
    let margin = shape.radius + p.contact.particle_radius;
    let lower = [0, 1, 2].map(|a| p.body.tip[a].min(rear[a]) - margin);
    let upper = [0, 1, 2].map(|a| p.body.tip[a].max(rear[a]) + margin);
    (lower, upper)
}

/// The work one particle has done against contact forces, by kind (J).
#[derive(Clone, Copy, Debug, Default)]
struct ContactWork {
    rod_spring: f64,
    rod_friction: f64,
    particle_spring: f64,
    particle_damping: f64,
    particle_friction: f64,
}

/// A body being simulated: reference data (fixed) and state (advanced by `step`).
pub struct Simulation {
    numerics: Numerics,
    material: Material,
    constants: ForceConstants,
    discretisation: Discretisation,
    constraints: Vec<Constraint>,
    kernel: Kernel,
    mass: Vec<f64>,
    /// The positions and volumes the run started from: what the exports and the energy books refer
    /// to, whatever the reference configuration now is.
    initial_position: Vec<Vec3>,
    initial_volume: Vec<f64>,
    // The reference configuration: the initial one until `update_reference` replaces it.
    /// Reference volumes V_i, the weights of the SPH sums (m^3).
    volume: Vec<f64>,
    /// Per particle, its reference volume over its initial one: det F of the reference updates so
    /// far, so that J = dilation det F measures the volume from the start.
    dilation: Vec<f64>,
    pairs: ReferencePairs,
    shape_inverse: Vec<Mat3>,
    /// How often the reference configuration was updated.
    reference_updates: u64,
    // State.
    /// Bond weights s_ij per directed pair, row by row: 1, or 0 once cut (damage acts on the stress).
    bonds: Vec<Vec<f64>>,
    /// Per pair (lower index first) whose bond was cut, or that a reference update found unbonded:
    /// its distance at that moment. Its contact touches from there at most: a pair cut or met while
    /// compressed starts its contact free of stress instead of with the penalty spring's energy of
    /// an overlap the continuum had compacted plastically. Kept apart from the rows, which a
    /// reference update rebuilds without the deleted particles.
    cut_distance: BTreeMap<(u32, u32), f64>,
    /// Both passes' pairs in vector lanes, where the body is a lattice (`tiles`); otherwise the rows.
    tiles: Option<PairTiles>,
    /// The layout so far, over the reference configurations, and why the current one has its own.
    pair_layout: PairLayout,
    pair_layout_why: String,
    /// Per particle: its bond row changed since the lanes last read it.
    stale_bond_rows: Vec<bool>,
    /// False once a particle has left the total-Lagrangian continuum: comminuted (`comminuted`), or
    /// deleted under `comminution = "debris"` (it keeps its mass and flies free of its neighbours).
    active: Vec<bool>,
    /// The comminuted zone: the updated-Lagrangian particles and the intact ones beside them.
    comminuted: ComminutedZone,
    /// Scratch per particle: its bond row changed (then: its rebuilt shape matrix is singular).
    row_changed: Vec<bool>,
    /// Particle-particle contact, if the scene has it, and its pair search.
    collision: Option<CollisionLaw>,
    collisions: Collisions,
    /// Loose particles, those that look for contacts: a bond of theirs broke, or they were deleted
    /// (a deleted particle's bonds all go, in the same step).
    loose: Vec<bool>,
    any_loose: bool,
    /// Speed above which the run is declared diverged (m/s).
    speed_bound: f64,
    deletions: Deletions,
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    velocity_estimate: Vec<Vec3>,
    force: Vec<ParticleForce>,
    /// The forces being assembled (reused buffer; swapped with `force` once complete).
    new_force: Vec<ParticleForce>,
    material_point: Vec<MaterialPoint>,
    /// Crack-band width h_c = V^(1/3) of each particle (m).
    crack_band: Vec<f64>,
    /// Per particle, the crack band's failure strain, a logarithmic one, at which `Stretch` and
    /// `Opening` may cut a bond (infinite for an elastic body or `Never`).
    failure_strain: Vec<f64>,
    /// exp of it: the longest a bond may grow, over its reference length, before the rule looks at it.
    failure_stretch: Vec<f64>,
    /// Scratch per particle: its bond row may lose a bond in this update (`cut_stretched_bonds`).
    visit: Vec<bool>,
    /// Per particle, the quasi-static tensile strength f_t (Pa; infinite for an elastic body), the
    /// scale of the confinement that keeps an open crack's bonds under `Separation::Opening`.
    tensile_strength: Vec<f64>,
    /// Per particle, the wave speed of the hourglass springs alone (m/s; `hourglass_wave_speeds`).
    hourglass_speed: Vec<f64>,
    /// The least support a particle may keep under `Separation::Opening` (DETACHED_SUPPORT_FRACTION).
    support_floor: f64,
    /// Strength factor of each particle (the heterogeneity's strength channel).
    strength_factor: Vec<f64>,
    deformation_gradient: Vec<Mat3>,
    /// det F per particle; NaN for a non-finite F (the step stops), at most 0 for a finite F
    /// without a polar decomposition (the particle is deleted).
    det_f: Vec<f64>,
    pk1_corrected: Vec<Mat3>,
    /// 1 - D and the equivalent plastic strain per particle, from pass 1, for hourglass control.
    undamaged: Vec<f64>,
    plastic_strain: Vec<f64>,
    /// Forces on the constrained particles at the start of the step (reused buffer).
    boundary_force_buffer: Vec<Vec3>,
    viscous_energy: Vec<f64>,
    hourglass_energy: Vec<f64>,
    contact_energy: Vec<ContactWork>,
    projectile: Option<ProjectileState>,
    boundary_work: f64,
    initial_energy: f64,
    time: f64,
    steps: u64,
    dt: f64,
    first_dt: Option<f64>,
    phase_times: PhaseTimes,
    /// The mirror planes' ghosts, after the real particles in every per-particle array, and the
    /// bond weights that follow each other across the planes (`mirror`).
    ghosts: Ghosts,
    mirror_bonds: MirrorBonds,
    /// The distance from a plane within which a particle has a ghost (m).
    mirror_band: f64,
    /// The most real particles without a ghost within that band at any step.
    unmirrored: usize,
}

impl Simulation {
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn discretisation(&self) -> Discretisation {
        self.discretisation
    }

    /// The positions the run started from (m).
    pub fn reference_position(&self) -> &[Vec3] {
        &self.initial_position[..self.real()]
    }

    // The per-particle read-outs are the modelled particles'; a mirror plane's ghosts are not
    // among them (`whole_body` unfolds the images).
    pub fn position(&self) -> &[Vec3] {
        &self.position[..self.real()]
    }

    pub fn velocity(&self) -> &[Vec3] {
        &self.velocity[..self.real()]
    }

    pub fn mass(&self) -> &[f64] {
        &self.mass[..self.real()]
    }

    /// Initial volumes V_i (m^3), those of `reference_position`.
    pub fn initial_volume(&self) -> &[f64] {
        &self.initial_volume[..self.real()]
    }

    /// Cauchy stress of particle i in the current frame (Pa, tension positive).
    pub fn cauchy_stress(&self, i: usize) -> Mat3 {
        // The current mode holds it in the current frame already.
        if self.comminuted.is_current(i) || self.comminuted.is_member(i) {
            return self.material_point[i].stress;
        }
        let (rotation, _) =
            self.deformation_gradient[i].polar_decomposition().unwrap_or((Mat3::IDENTITY, Mat3::IDENTITY));
        rotation.matmul(&self.material_point[i].stress).matmul(&rotation.transpose())
    }

    /// Damage D in [0, 1] of every particle; a comminuted or deleted particle counts as fully damaged.
    pub fn damage(&self) -> impl Iterator<Item = f64> + '_ {
        self.material_point[..self.real()].iter().zip(&self.active).map(|(p, &a)| if a { p.damage() } else { 1.0 })
    }

    /// Whether each particle is still in the total-Lagrangian continuum (neither comminuted nor
    /// deleted).
    pub fn active(&self) -> &[bool] {
        &self.active[..self.real()]
    }

    /// Whether each particle is comminuted (an updated-Lagrangian particle of the crushed zone).
    pub fn comminuted(&self) -> &[bool] {
        &self.comminuted.members()[..self.real()]
    }

    /// Whether particle i has been deleted: out of the continuum and not comminuted.
    pub fn is_deleted(&self, i: usize) -> bool {
        !self.active[i] && !self.comminuted.is_member(i)
    }

    /// Converts particle i into a comminuted particle, as the separation rules do where the
    /// continuum can no longer follow it (docs/MODEL.md §3); for verification. Its bonds go in the
    /// next step's bond update. Nothing happens to a particle already out of the continuum, or
    /// under `comminution = "debris"` beyond its deletion.
    pub fn comminute(&mut self, i: usize) {
        if i < self.real() && self.active[i] {
            self.leave_continuum(i, crate::solver::comminuted::Cause::Separated);
        }
    }

    /// Directed pairs whose bond is cut, by the separation rule or with a deleted particle. The
    /// bonds of a particle converted into the comminuted zone go with it and are not counted: the
    /// zone is a continuum, not a crack, so `separation = "never"` reports none while the nose still
    /// crushes particles into it. With mirror planes the whole body's.
    pub fn broken_bonds(&self) -> usize {
        let member = self.comminuted.members();
        let cut: usize = (0..self.real())
            .filter(|&i| !member[i])
            .map(|i| {
                let partners = self.pairs.of(i).partner;
                self.bonds[i].iter().zip(partners).filter(|&(&s, &j)| s == 0.0 && !member[j as usize]).count()
            })
            .sum();
        self.ghosts.symmetry.multiplicity() * cut
    }

    /// The material state of particle i.
    pub fn material_point(&self, i: usize) -> &MaterialPoint {
        &self.material_point[i]
    }

    /// Unrotated Cauchy stress of every particle (Pa).
    pub fn unrotated_stress(&self) -> impl Iterator<Item = Mat3> + '_ {
        self.material_point[..self.real()].iter().map(|p| p.stress)
    }

    pub fn deformation_gradient(&self, i: usize) -> Mat3 {
        self.deformation_gradient[i]
    }
}
