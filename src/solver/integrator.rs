//! The time loop: velocity-Verlet integration with a CFL time step, prescribed velocities, the
//! divergence checks and the history of a run. Owns the particle state as per-field arrays; every
//! parallel loop gathers into particle i and writes only i, and every reduction that feeds the
//! physics is exact (max) or sequential, so results do not depend on the thread count.

use super::body::{Constraint, Numerics, Separation, Setup, StopRule};
use super::collision::{CollisionLaw, Collisions};
use super::energy::{EnergyLedger, EnergyPartition};
use super::forces::{ForceConstants, ForceInputs, ParticleForce, pair_forces};
use super::kernel::Kernel;
use super::kinematics::gradient_sums;
use super::kinematics::lanes::{PointInputs, update_material_points};
use super::layout::{self, PairLayout};
use super::material::{Material, MaterialPoint};
use super::neighbours::NeighbourList;
use super::projectile::{ContactLaw, Projectile};
use super::reference::{ReferencePairs, intact_bonds, shape_inverses, shape_matrix};
use super::simd::LANES;
use super::summary::{Deletions, Discretisation, HistorySample, PhaseTimes, ProjectileSample, RunSummary, StopReason};
use super::tensor::{Mat3, Vec3, dot, norm, scale, sub, symmetric_eigen};
use super::tiles::PairTiles;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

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

/// det F bounds outside which a particle is considered destroyed (LAMMPS SMD's DETF_MIN/MAX).
pub const DET_F_MIN: f64 = 0.2;
pub const DET_F_MAX: f64 = 2.0;

/// Why a setup cannot be simulated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SetupError {
    #[error("the body has no particles")]
    Empty,
    #[error("particle {0} has a degenerate neighbourhood (singular shape matrix); raise kappa")]
    DegenerateNeighbourhood(usize),
    #[error(
        "particle {particle}: crack band {width_m:.4e} m exceeds the snap-back limit 2 E G_F / f_t,max^2 = {limit_m:.4e} m; refine the lattice"
    )]
    CrackBandTooWide { particle: usize, width_m: f64, limit_m: f64 },
}

/// History samples over which an exited projectile must stay free and the damage settled before a
/// run stops early.
pub const SETTLING_SAMPLES: usize = 10;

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
    /// False once a particle is deleted: it keeps its mass and flies free of its neighbours.
    active: Vec<bool>,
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
}

impl Simulation {
    pub fn new(setup: Setup) -> Result<Simulation, SetupError> {
        let Setup { body, material, numerics, projectile, collision } = setup;
        // The concrete's derived constants from the constants as they are now, whoever built it.
        let material = match material {
            Material::Concrete(c) => Material::Concrete(c.with_derived()),
            elastic => elastic,
        };
        let n = body.position.len();
        if n == 0 {
            return Err(SetupError::Empty);
        }
        let kernel = Kernel::new(numerics.kernel, numerics.kappa * body.spacing);
        let neighbours = NeighbourList::build(&body.position, kernel.support());
        let pairs = ReferencePairs::build(&body.position, &neighbours, &kernel);
        let bonds = intact_bonds(&pairs);
        // The lanes read a pair's bond weight from either of its rows: every bond update keeps the
        // two rows equal (`rebuild_shape_inverses` cuts a degenerate particle's bonds at once).
        let layout = layout::choose(numerics.pair_layout, &pairs, body.spacing, &body.mass, &body.volume);
        let shape_inverse = shape_inverses(&pairs, &bonds, &body.volume, numerics.gradient_correction)
            .map_err(SetupError::DegenerateNeighbourhood)?;
        let mut fastest = body
            .velocity
            .iter()
            .chain(body.constraints.iter().map(|c| &c.velocity))
            .fold(0.0, |m: f64, v| m.max(dot(*v, *v).sqrt()));
        if let Some((p, _)) = &projectile {
            fastest = fastest.max(dot(p.velocity, p.velocity).sqrt());
        }
        let speed_bound = SPEED_BOUND_FACTOR * (material.elastic().wave_speed() + fastest);
        // Crack-band width h_c = V^(1/3) per particle (the weights change it), checked against the
        // snap-back limit at the largest tensile strength the rate factor allows.
        let crack_band: Vec<f64> = body.volume.iter().map(|v| v.cbrt()).collect();
        if let Material::Concrete(c) = &material {
            let strongest = c.tensile_strength * c.tensile_rate_factor(f64::INFINITY);
            let limit_m = 2.0 * c.youngs_modulus() * c.fracture_energy / (strongest * strongest);
            // A strength factor s scales f_t and G_F alike, so the limit scales with 1 / s.
            let limit = |i: usize| limit_m / body.strength_factor[i];
            if let Some(particle) = (0..n).find(|&i| crack_band[i] >= limit(i)) {
                return Err(SetupError::CrackBandTooWide {
                    particle,
                    width_m: crack_band[particle],
                    limit_m: limit(particle),
                });
            }
        }
        let failure_strain = match (&material, numerics.separation) {
            (Material::Concrete(c), Separation::Stretch | Separation::Opening) => {
                (0..n).map(|i| c.scaled(body.strength_factor[i]).failure_strain(crack_band[i])).collect()
            }
            _ => vec![f64::INFINITY; n],
        };
        let tensile_strength = match &material {
            Material::Concrete(c) => body.strength_factor.iter().map(|s| c.tensile_strength * s).collect(),
            Material::LinearElastic(_) => vec![f64::INFINITY; n],
        };
        let hourglass_speed = hourglass_wave_speeds(
            &pairs,
            &body.mass,
            &body.volume,
            body.spacing,
            numerics.hourglass_alpha * material.elastic().youngs_modulus(),
            kernel.support(),
        );
        let support_floor = DETACHED_SUPPORT_FRACTION
            * (0..n)
                .into_par_iter()
                .map(|i| smallest_support(&shape_matrix(pairs.of(i), &bonds[i], &body.volume)))
                .reduce(|| f64::INFINITY, f64::min);
        let counts = (0..n).map(|i| neighbours.of(i).len());
        let discretisation = Discretisation {
            particles: n,
            directed_pairs: neighbours.partners.len(),
            mean_neighbours: neighbours.mean_count(),
            min_neighbours: counts.clone().min().unwrap_or(0),
            max_neighbours: counts.max().unwrap_or(0),
            spacing_m: body.spacing,
            smoothing_length_m: kernel.h,
            support_m: kernel.support(),
        };
        let constants = ForceConstants {
            support: kernel.support(),
            wave_speed: material.elastic().wave_speed(),
            density: material.elastic().density,
            youngs_modulus: material.elastic().youngs_modulus(),
            viscosity_q1: numerics.viscosity_q1,
            viscosity_q2: numerics.viscosity_q2,
            hourglass_alpha: numerics.hourglass_alpha,
        };
        let (initial_position, initial_volume) = (body.position.clone(), body.volume.clone());
        let mut sim = Simulation {
            numerics,
            material,
            constants,
            discretisation,
            constraints: body.constraints,
            position: body.position,
            velocity_estimate: body.velocity.clone(),
            velocity: body.velocity,
            mass: body.mass,
            initial_position,
            initial_volume,
            volume: body.volume,
            dilation: vec![1.0; n],
            kernel,
            pairs,
            reference_updates: 0,
            shape_inverse,
            tiles: layout.tiles,
            pair_layout: layout.layout,
            pair_layout_why: layout.why,
            stale_bond_rows: vec![true; n],
            cut_distance: BTreeMap::new(),
            bonds,
            active: vec![true; n],
            row_changed: vec![false; n],
            collision,
            collisions: Collisions::default(),
            loose: vec![false; n],
            any_loose: false,
            speed_bound,
            deletions: Deletions::default(),
            force: vec![ParticleForce::default(); n],
            new_force: vec![ParticleForce::default(); n],
            material_point: vec![MaterialPoint::default(); n],
            crack_band,
            failure_stretch: failure_strain.iter().map(|e| e.exp()).collect(),
            failure_strain,
            visit: vec![false; n],
            tensile_strength,
            hourglass_speed,
            support_floor,
            strength_factor: body.strength_factor,
            deformation_gradient: vec![Mat3::IDENTITY; n],
            det_f: vec![1.0; n],
            pk1_corrected: vec![Mat3::ZERO; n],
            undamaged: vec![1.0; n],
            plastic_strain: vec![0.0; n],
            boundary_force_buffer: Vec::new(),
            viscous_energy: vec![0.0; n],
            hourglass_energy: vec![0.0; n],
            contact_energy: vec![ContactWork::default(); n],
            projectile: projectile.map(|(body, contact)| ProjectileState {
                body,
                contact,
                velocity_estimate: body.velocity,
                force: [0.0; 3],
            }),
            boundary_work: 0.0,
            initial_energy: 0.0,
            time: 0.0,
            steps: 0,
            dt: 0.0,
            first_dt: None,
            phase_times: PhaseTimes::default(),
        };
        sim.apply_constraints();
        sim.velocity_estimate.clone_from(&sim.velocity);
        // Forces at t = 0 (a zero step: no stress increment, no energy).
        sim.compute_stress(0.0);
        sim.compute_forces(0.0);
        // The phase times are the steps' alone.
        sim.phase_times = PhaseTimes::default();
        sim.initial_energy = sim.kinetic_energy() + sim.projectile_kinetic_energy();
        Ok(sim)
    }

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
        &self.initial_position
    }

    pub fn position(&self) -> &[Vec3] {
        &self.position
    }

    pub fn velocity(&self) -> &[Vec3] {
        &self.velocity
    }

    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Initial volumes V_i (m^3), those of `reference_position`.
    pub fn initial_volume(&self) -> &[f64] {
        &self.initial_volume
    }

    /// Cauchy stress of particle i in the current frame (Pa, tension positive).
    pub fn cauchy_stress(&self, i: usize) -> Mat3 {
        let (rotation, _) =
            self.deformation_gradient[i].polar_decomposition().unwrap_or((Mat3::IDENTITY, Mat3::IDENTITY));
        rotation.matmul(&self.material_point[i].stress).matmul(&rotation.transpose())
    }

    /// Damage D in [0, 1] of every particle; a deleted particle counts as fully damaged.
    pub fn damage(&self) -> impl Iterator<Item = f64> + '_ {
        self.material_point.iter().zip(&self.active).map(|(p, &a)| if a { p.damage() } else { 1.0 })
    }

    /// Whether each particle is still part of the body (not deleted).
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// Directed pairs whose bond is deleted.
    pub fn broken_bonds(&self) -> usize {
        self.bonds.iter().flatten().filter(|&&s| s == 0.0).count()
    }

    /// The material state of particle i.
    pub fn material_point(&self, i: usize) -> &MaterialPoint {
        &self.material_point[i]
    }

    /// Unrotated Cauchy stress of every particle (Pa).
    pub fn unrotated_stress(&self) -> impl Iterator<Item = Mat3> + '_ {
        self.material_point.iter().map(|p| p.stress)
    }

    pub fn deformation_gradient(&self, i: usize) -> Mat3 {
        self.deformation_gradient[i]
    }

    /// The time step for the current state: the CFL limit C H / (c_max + |v|_max), with the
    /// projectile's speed counted in |v|_max, and at most half a radian of the penalty spring's
    /// oscillation (12 steps a period). c_max is the largest over the body's particles of
    /// sqrt(c_t^2 + c_hg^2): c_t from the particle's tangent stiffness (the EOS's dense branch is
    /// five times stiffer than its elastic one for HJC's constants) and c_hg from its hourglass
    /// springs (`hourglass_wave_speeds`); stiffnesses acting on one mass add, and so do their
    /// squared frequencies.
    pub fn stable_time_step(&self) -> f64 {
        let (material, points, det_f, active, hourglass) =
            (&self.material, &self.material_point, &self.det_f, &self.active, &self.hourglass_speed);
        let (strength, dilation) = (&self.strength_factor, &self.dilation);
        let fastest_wave = (0..points.len())
            .into_par_iter()
            .map(|i| {
                if !active[i] {
                    return 0.0;
                }
                let c = material.wave_speed_of(&points[i], dilation[i] * det_f[i], strength[i]);
                (c * c + hourglass[i] * hourglass[i]).sqrt()
            })
            .reduce(|| 0.0, f64::max);
        let mut max_speed = self.max_speed();
        // Particle contact limits the step once loose particles exist (those of the last step: a bond
        // that breaks in this step's update is seen by the next step's, as the CFL sees last step's F).
        let mut contact_limit = self.collision.filter(|_| self.any_loose).map_or(f64::INFINITY, |c| 0.5 / c.frequency);
        if let Some(p) = &self.projectile {
            max_speed = max_speed.max(dot(p.body.velocity, p.body.velocity).sqrt());
            contact_limit = contact_limit.min(0.5 / p.contact.frequency());
        }
        let cfl = self.numerics.dt_safety * self.constants.support / (fastest_wave + max_speed);
        cfl.min(contact_limit)
    }

    /// The projectile's tip, velocity and contact force, if the scene has one.
    pub fn projectile(&self) -> Option<ProjectileSample> {
        self.projectile.map(|p| ProjectileSample {
            tip_m: p.body.tip,
            velocity_m_s: p.body.velocity,
            contact_force_n: p.force,
        })
    }

    fn projectile_kinetic_energy(&self) -> f64 {
        self.projectile.map_or(0.0, |p| 0.5 * p.body.mass * dot(p.body.velocity, p.body.velocity))
    }

    /// The fastest particle still in the body (m/s); deleted particles fly free and do not limit dt.
    fn max_speed(&self) -> f64 {
        (&self.velocity, &self.active)
            .into_par_iter()
            .map(|(v, &a)| if a { dot(*v, *v) } else { 0.0 })
            .reduce(|| 0.0, f64::max)
            .sqrt()
    }

    /// One velocity-Verlet step (docs/MODEL.md §1). Returns the divergence if the new state is unphysical.
    pub fn step(&mut self) -> Result<(), String> {
        let started = Instant::now();
        let result = self.advance();
        self.phase_times.step_s += started.elapsed().as_secs_f64();
        result
    }

    /// The step itself, untimed as a whole.
    fn advance(&mut self) -> Result<(), String> {
        let dt = self.stable_time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("time step {dt:e} s is not positive and finite"));
        }
        // A step a million times shorter than the first means the run can no longer finish.
        let first = *self.first_dt.get_or_insert(dt);
        if dt < 1e-6 * first {
            return Err(format!("time step collapsed to {dt:e} s (first step {first:e} s)"));
        }
        self.dt = dt;
        let half = 0.5 * dt;
        let mut old_boundary_forces = std::mem::take(&mut self.boundary_force_buffer);
        old_boundary_forces.clear();
        old_boundary_forces.extend(self.constraints.iter().map(|c| self.force[c.particle as usize].total));
        // Half kick, the extrapolated velocity for the rates, drift.
        let (force, mass) = (&self.force, &self.mass);
        (&mut self.velocity, &mut self.velocity_estimate, &mut self.position).into_par_iter().enumerate().for_each(
            |(i, (v, v_est, x))| {
                let kick = scale(half / mass[i], force[i].total);
                *v = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
                *v_est = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
                *x = [x[0] + dt * v[0], x[1] + dt * v[1], x[2] + dt * v[2]];
            },
        );
        if let Some(p) = &mut self.projectile {
            let kick = scale(half / p.body.mass, p.force);
            p.body.velocity = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
            p.velocity_estimate = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
            p.body.tip = [0, 1, 2].map(|a| p.body.tip[a] + dt * p.body.velocity[a]);
        }
        // Prescribed components: velocities set, positions moved with them (the drift above used the
        // unconstrained half-step velocity, so redo it from the previous position).
        for c in &self.constraints {
            let i = c.particle as usize;
            for a in 0..3 {
                if c.mask[a] {
                    let drifted_with = self.velocity[i][a];
                    self.position[i][a] += dt * (c.velocity[a] - drifted_with);
                    self.velocity[i][a] = c.velocity[a];
                    self.velocity_estimate[i][a] = c.velocity[a];
                }
            }
        }
        // Bonds first: F, the stress and P B of pass 1 and the forces of pass 2 must use the same bond
        // weights, or the booked stress power and the forces' work differ by P ds/dt every step (a
        // first-order energy error that reached 30 % of E0 where crushed particles lose their bonds).
        let bonding = Instant::now();
        if self.reference_update_due() {
            self.update_reference();
        }
        self.update_bonds();
        let bonded = Instant::now();
        self.compute_stress(dt);
        let stressed = Instant::now();
        self.phase_times.bonds_s += (bonded - bonding).as_secs_f64();
        self.phase_times.stress_s += (stressed - bonded).as_secs_f64();
        if let Some(i) = self.det_f.iter().position(|d| d.is_nan()) {
            return Err(format!("non-finite state at particle {i}, t = {:.6e} s", self.time + dt));
        }
        let too_fast = |v: &Vec3| {
            let speed = dot(*v, *v).sqrt();
            speed.is_nan() || speed > self.speed_bound
        };
        if let Some(i) = self.velocity.iter().position(too_fast) {
            return Err(format!(
                "particle {i} at t = {:.6e} s moves at {:.4e} m/s, beyond the bound {:.4e} m/s",
                self.time + dt,
                dot(self.velocity[i], self.velocity[i]).sqrt(),
                self.speed_bound
            ));
        }
        // A particle deleted here leaves at once: its bonds go before the forces, whose pairs would
        // otherwise still see its out-of-bounds F in the hourglass and viscous terms. Only its bonds:
        // re-weighting the others by this step's damage would bring back the lag mended above.
        if self.delete_unphysical_particles() {
            let detaching = Instant::now();
            self.detach_deleted();
            self.phase_times.bonds_s += detaching.elapsed().as_secs_f64();
        }
        self.compute_forces(dt);
        if let Some(p) = &mut self.projectile {
            // Newton's third law, summed in particle order so that the sum is reproducible.
            let mut total = [0.0; 3];
            for f in &self.force {
                for (t, c) in total.iter_mut().zip(f.contact) {
                    *t -= c;
                }
            }
            p.force = total;
            let kick = scale(half / p.body.mass, total);
            p.body.velocity = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
        }
        // Second half kick.
        let (force, mass) = (&self.force, &self.mass);
        self.velocity.par_iter_mut().enumerate().for_each(|(i, v)| {
            let kick = scale(half / mass[i], force[i].total);
            *v = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
        });
        // Work of the reactions that hold the prescribed components: the internal force there does
        // work -f.dx on the boundary, trapezoidal in time over the step's displacement.
        for (c, old) in self.constraints.iter().zip(&old_boundary_forces) {
            let new = self.force[c.particle as usize].total;
            for a in 0..3 {
                if c.mask[a] {
                    self.boundary_work -= 0.5 * (old[a] + new[a]) * dt * c.velocity[a];
                    self.velocity[c.particle as usize][a] = c.velocity[a];
                }
            }
        }
        self.boundary_force_buffer = old_boundary_forces;
        self.time += dt;
        self.steps += 1;
        Ok(())
    }

    fn apply_constraints(&mut self) {
        for c in &self.constraints {
            for a in 0..3 {
                if c.mask[a] {
                    self.velocity[c.particle as usize][a] = c.velocity[a];
                }
            }
        }
    }

    /// Whether a bonded pair of active particles has moved apart by `reference_update` supports
    /// since the reference configuration was set: (r - r0) / H beyond it (LAMMPS SMD's
    /// `*UPDATE_PAIRWISE`). r - r0 <= |u_i| + |u_j| for the displacements u from the reference, so
    /// only the rows of a particle displaced by half that are read.
    fn reference_update_due(&self) -> bool {
        let ratio = self.numerics.reference_update;
        if ratio == 0.0 {
            return false;
        }
        let reach = ratio * self.constants.support;
        let (pairs, bonds, x, active) = (&self.pairs, &self.bonds, &self.position, &self.active);
        let x0 = pairs.reference();
        (0..x.len()).into_par_iter().any(|i| {
            let u = sub(x[i], x0[i]);
            if !(active[i] && dot(u, u) > 0.25 * reach * reach) {
                return false;
            }
            let row = pairs.of(i);
            row.partner.iter().zip(row.r0).zip(&bonds[i]).any(|((&j, &r0), &bond)| {
                let dx = sub(x[j as usize], x[i]);
                bond > 0.0 && active[j as usize] && dot(dx, dx) > (r0 + reach) * (r0 + reach)
            })
        })
    }

    /// The reference configuration becomes the current one (LAMMPS SMD's
    /// `fix smd/tlsph_reference_configuration`; Vignjevic, Reveles & Campbell 2006): X := x, F := I,
    /// V := J V, and the pairs are found again among the active particles. The material keeps its
    /// history, its unrotated stress turned into the current frame (the new reference's unrotated
    /// frame). A pair of the old reference keeps its bond, cut or not; a new pair is bonded unless
    /// the crack band of one of its particles has opened, so that no crack heals. Both rows of a
    /// pair get the same weight. A particle left without a neighbourhood that spans space is
    /// deleted as in a bond update.
    fn update_reference(&mut self) {
        let n = self.position.len();
        let (active, f, det_f) = (&self.active, &self.deformation_gradient, &self.det_f);
        (&mut self.material_point, &mut self.dilation, &mut self.volume).into_par_iter().enumerate().for_each(
            |(i, (point, dilation, volume))| {
                if !active[i] {
                    return;
                }
                // An active particle's F has a polar decomposition (pass 1 deletes the others).
                if let Some((rotation, _)) = f[i].polar_decomposition() {
                    let turn = |m: &Mat3| rotation.matmul(m).matmul(&rotation.transpose());
                    point.stress = turn(&point.stress);
                    point.effective_stress = turn(&point.effective_stress);
                }
                *dilation *= det_f[i];
                *volume = self.initial_volume[i] * *dilation;
            },
        );
        let neighbours = NeighbourList::build_among(&self.position, self.kernel.support(), &self.active);
        let pairs = ReferencePairs::build(&self.position, &neighbours, &self.kernel);
        let (old, old_bonds) = (&self.pairs, &self.bonds);
        let (points, limit) = (&self.material_point, &self.failure_strain);
        let open = |k: usize| points[k].tensile_history >= limit[k];
        self.bonds = (0..n)
            .into_par_iter()
            .map(|i| {
                let old_row = old.of(i);
                pairs
                    .of(i)
                    .partner
                    .iter()
                    .map(|&j| match old_row.find(j as usize) {
                        Some(k) => old_bonds[i][k],
                        None if open(i) || open(j as usize) => 0.0,
                        None => 1.0,
                    })
                    .collect()
            })
            .collect();
        for (i, (loose, row)) in self.loose.iter_mut().zip(&self.bonds).enumerate() {
            *loose |= row.contains(&0.0);
            // A new unbonded pair touches from where it is (the map keeps an older pair's entry).
            for (&j, _) in pairs.of(i).partner.iter().zip(row).filter(|&(&j, &bond)| bond == 0.0 && i < j as usize) {
                let d = norm(sub(self.position[j as usize], self.position[i]));
                self.cut_distance.entry((i as u32, j)).or_insert(d);
            }
        }
        let layout =
            layout::choose(self.numerics.pair_layout, &pairs, self.discretisation.spacing_m, &self.mass, &self.volume);
        self.tiles = layout.tiles;
        self.pair_layout = self.pair_layout.then(layout.layout);
        self.pair_layout_why = layout.why;
        self.stale_bond_rows.fill(true);
        self.hourglass_speed = hourglass_wave_speeds(
            &pairs,
            &self.mass,
            &self.volume,
            self.discretisation.spacing_m,
            self.numerics.hourglass_alpha * self.material.elastic().youngs_modulus(),
            self.kernel.support(),
        );
        self.pairs = pairs;
        for (i, f) in self.deformation_gradient.iter_mut().enumerate() {
            if self.active[i] {
                *f = Mat3::IDENTITY;
                self.det_f[i] = 1.0;
            }
        }
        self.row_changed.clone_from(&self.active);
        self.rebuild_shape_inverses();
        self.reference_updates += 1;
    }

    /// Deletes the particles whose det F left [DET_F_MIN, DET_F_MAX] (LAMMPS SMD's rule): they keep
    /// their mass and momentum and fly free; their bonds go in the next bond update. True if any was.
    fn delete_unphysical_particles(&mut self) -> bool {
        let mut deleted = false;
        for (i, d) in self.det_f.iter().enumerate() {
            if self.active[i] && !(DET_F_MIN..=DET_F_MAX).contains(d) {
                if *d > DET_F_MAX {
                    self.deletions.det_f_high += 1;
                } else {
                    self.deletions.det_f_low += 1;
                }
                self.active[i] = false;
                self.pk1_corrected[i] = Mat3::ZERO;
                deleted = true;
            }
        }
        deleted
    }

    /// The bond update of the scene's separation rule; the shape inverses of rows that changed are
    /// rebuilt, and a particle whose remaining bonds no longer span space is deleted.
    fn update_bonds(&mut self) {
        match self.numerics.separation {
            Separation::Stretch => self.cut_stretched_bonds(false),
            Separation::Opening => self.cut_stretched_bonds(true),
            Separation::Never => {} // bonds change only where a particle is deleted (`detach_deleted`)
        }
    }

    /// `Separation::Stretch` and `Opening`: cuts every bond whose stretch ln(|x_ij| / |X_ij|) reached
    /// the smaller failure strain of its two particles; under `Opening` only where the material has
    /// opened across it and nothing holds it shut: the crack band of i or j has reached its failure
    /// strain (it carries at most 1 % of f_t), and the pair's mean nominal pressure is at most the
    /// weaker particle's f_t. Radially cracked concrete around a penetrator keeps its bonds: its open
    /// cracks carry no hoop stress and its wedges the radial compression (the cracked zone of
    /// cavity-expansion theory). Under `Opening` a bond through the projectile goes too. Both rows
    /// of a pair see the same numbers, so a bond goes from both at once. A particle cut off goes
    /// as debris (SEPARATED_BOND_FRACTION, DETACHED_SUPPORT_FRACTION), and its remaining bonds go
    /// with it.
    fn cut_stretched_bonds(&mut self, opening: bool) {
        let (pairs, x, limit, active) = (&self.pairs, &self.position, &self.failure_strain, &self.active);
        let stretch_limit = &self.failure_stretch;
        let points = &self.material_point;
        // The projectile displaces the material it occupies: no bond passes through it. A bond does
        // when a point of it lies inside the projectile by more than a quarter spacing beyond its
        // ends (which the penalty contact lets in a little): more than the sagitta of a chord between
        // neighbours on the rod's surface (dx^2 / 8a, an eighth of a spacing for a rod radius a of
        // one spacing), and nothing for particles pressed flat on a flat face.
        let rod = self.projectile.filter(|_| opening).map(|p| {
            let (lower, upper) = contact_box(&p);
            let reach = self.constants.support;
            (p.body, lower.map(|v| v - reach), upper.map(|v| v + reach), 0.25 * self.discretisation.spacing_m)
        });
        // Whether a particle may have a bond through the rod: within the contact box, widened by the
        // support.
        let near = |k: usize| {
            rod.is_some_and(|(_, lower, upper, _)| (0..3).all(|a| x[k][a] >= lower[a] && x[k][a] <= upper[a]))
        };
        // The points w a + (1 - w) b for w = 3/4, 1/2, 1/4: the same bits whichever end is a (the
        // sums commute), so both rows of a pair, and mirrored pairs, agree. A point outside the rod's
        // bounding cylinder is outside the rod: only the others need its distance.
        let through_rod = |lo: usize, hi: usize| {
            rod.is_some_and(|(body, _, _, margin)| {
                let (a, b) = (x[lo], x[hi]);
                let (shape, tip, axis) = (&body.shape, body.tip, body.axis);
                let in_cylinder = |p: Vec3| {
                    let d = sub(p, tip);
                    let behind = -dot(d, axis);
                    let radial = [0, 1, 2].map(|k| d[k] + behind * axis[k]);
                    (0.0..=shape.length).contains(&behind) && dot(radial, radial) < shape.radius * shape.radius
                };
                let depth = |p: Vec3| shape.surface_point(tip, axis, p).distance;
                let mut ends = None;
                [(0.75, 0.25), (0.5, 0.5), (0.25, 0.75)].iter().any(|&(wa, wb)| {
                    let p = [0, 1, 2].map(|k| wa * a[k] + wb * b[k]);
                    in_cylinder(p) && depth(p) < *ends.get_or_insert_with(|| depth(a).min(depth(b)).min(0.0)) - margin
                })
            })
        };
        // A crack band that has reached its failure strain: it carries at most 1 % of f_t.
        let open = |k: usize| points[k].tensile_history >= limit[k];
        // Held shut: the pair's mean nominal pressure, the lower particle's term first so that both
        // rows see the same sum, beyond the weaker particle's f_t. An open crack band carries (almost)
        // no tension, so what is left is the pressure closing it; below f_t it is the noise of a
        // released fragment (a decision on a sign at zero broke the symmetry of centred impacts).
        let strength = &self.tensile_strength;
        let confined = |lo: usize, hi: usize| {
            -(points[lo].stress.trace() + points[hi].stress.trace()) / 6.0 > strength[lo].min(strength[hi])
        };
        // Under `Opening` only the rows of an open or near particle, or of a partner of one, can lose
        // a bond (both rows of such a pair are visited).
        let visit = &mut self.visit;
        visit.fill(!opening);
        if opening {
            for k in (0..points.len()).filter(|&k| open(k) || near(k)) {
                visit[k] = true;
                for &j in pairs.of(k).partner {
                    visit[j as usize] = true;
                }
            }
        }
        let visit = &self.visit;
        let cut_pairs: Vec<(u32, u32)> = (&mut self.bonds, &mut self.row_changed, &mut self.loose)
            .into_par_iter()
            .enumerate()
            .flat_map_iter(|(i, (row, row_changed, loose))| {
                *row_changed = false;
                let mut cut_pairs = Vec::new();
                if !(active[i] && visit[i]) {
                    return cut_pairs;
                }
                let pairs = pairs.of(i);
                for ((bond, &j), &r0) in row.iter_mut().zip(pairs.partner).zip(pairs.r0) {
                    let j = j as usize;
                    if *bond == 0.0 {
                        continue;
                    }
                    let (lo, hi) = (i.min(j), i.max(j));
                    // The failure strain is a logarithmic one (the crack band's equivalent strain is
                    // the effective stress over E, which integrates the log strain rate).
                    let stretched = || {
                        let longest = r0 * stretch_limit[i].min(stretch_limit[j]);
                        let dx = sub(x[j], x[i]);
                        dot(dx, dx) >= longest * longest
                    };
                    let cut = if opening {
                        (near(lo) || near(hi)) && through_rod(lo, hi)
                            || (open(lo) || open(hi)) && stretched() && !confined(lo, hi)
                    } else {
                        stretched()
                    };
                    if cut {
                        *bond = 0.0;
                        *row_changed = true;
                        *loose = true;
                        if i < j {
                            cut_pairs.push((i as u32, j as u32));
                        }
                    }
                }
                cut_pairs
            })
            .collect();
        self.record_cut_distances(cut_pairs);
        // A deleted particle's bonds go too, which may leave a neighbour below the fraction in turn.
        loop {
            let mut separated = false;
            for (i, row) in self.bonds.iter().enumerate() {
                if self.row_changed[i] && self.active[i] {
                    let detached = if opening {
                        smallest_support(&shape_matrix(self.pairs.of(i), row, &self.volume)) < self.support_floor
                    } else {
                        let intact = row.iter().filter(|&&s| s > 0.0).count();
                        (intact as f64) < SEPARATED_BOND_FRACTION * row.len() as f64
                    };
                    if detached {
                        self.deletions.separated += 1;
                        self.active[i] = false;
                        self.pk1_corrected[i] = Mat3::ZERO;
                        separated = true;
                    }
                }
            }
            if !separated {
                break;
            }
            self.cut_bonds_of_deleted();
        }
        self.rebuild_shape_inverses();
    }

    /// Removes the bonds of particles deleted since the last bond update and no other: the remaining
    /// weights stay those pass 1 used.
    fn detach_deleted(&mut self) {
        self.row_changed.fill(false);
        self.cut_bonds_of_deleted();
        self.rebuild_shape_inverses();
    }

    /// Where the contact of pairs (i < j) whose bonds were just cut begins: their distance now.
    fn record_cut_distances(&mut self, cut: Vec<(u32, u32)>) {
        let x = &self.position;
        for (i, j) in cut {
            self.cut_distance.insert((i, j), norm(sub(x[j as usize], x[i as usize])));
        }
    }

    /// Cuts every bond of a deleted particle, flagging the rows it changes (and leaving the other
    /// flags as they are).
    fn cut_bonds_of_deleted(&mut self) {
        let (active, pairs) = (&self.active, &self.pairs);
        let cut: Vec<(u32, u32)> = (&mut self.bonds, &mut self.row_changed, &mut self.loose)
            .into_par_iter()
            .enumerate()
            .flat_map_iter(|(i, (row, row_changed, loose))| {
                let mut cut = Vec::new();
                for (bond, &j) in row.iter_mut().zip(pairs.of(i).partner) {
                    if *bond != 0.0 && !(active[i] && active[j as usize]) {
                        *bond = 0.0;
                        *row_changed = true;
                        *loose = true;
                        if i < j as usize {
                            cut.push((i as u32, j));
                        }
                    }
                }
                cut
            })
            .collect();
        self.record_cut_distances(cut);
    }

    /// Rebuilds the shape inverses of the rows flagged in `row_changed` and deletes a particle whose
    /// remaining bonds no longer span space. Its bonds go at once, so that both rows of every pair
    /// always hold the same weight (the lanes read either), which may leave a neighbour degenerate in
    /// turn.
    fn rebuild_shape_inverses(&mut self) {
        loop {
            // Every change of the bonds passes here, with its rows flagged.
            for (stale, &changed) in self.stale_bond_rows.iter_mut().zip(&self.row_changed) {
                *stale |= changed;
            }
            if !self.numerics.gradient_correction {
                return;
            }
            // Rebuild in place; the flag is reused to mark the rows left singular.
            let (pairs, bonds, volume, active) = (&self.pairs, &self.bonds, &self.volume, &self.active);
            (&mut self.shape_inverse, &mut self.row_changed).into_par_iter().enumerate().for_each(|(i, (b, flag))| {
                if !(*flag && active[i]) {
                    *flag = false;
                    return;
                }
                match shape_matrix(pairs.of(i), &bonds[i], volume).inverse() {
                    Some(inverse) => {
                        *b = inverse;
                        *flag = false;
                    }
                    None => *flag = true,
                }
            });
            let mut degenerate = false;
            for i in 0..self.active.len() {
                if self.row_changed[i] {
                    self.deletions.degenerate += 1;
                    self.loose[i] = true;
                    self.active[i] = false;
                    self.pk1_corrected[i] = Mat3::ZERO;
                    degenerate = true;
                }
            }
            if !degenerate {
                return;
            }
            self.row_changed.fill(false);
            self.cut_bonds_of_deleted();
        }
    }

    /// Pass 1: F, Ḟ, stress update and P B for every particle. The rate Ḟ uses the drift velocity
    /// v^{n+1/2} (central difference, as LS-DYNA) rather than LAMMPS's extrapolated v^{n+1}: the
    /// strain increment is then exactly the one of the positions, and the stress stays consistent
    /// with F, which closes the energy balance to second order.
    fn compute_stress(&mut self, dt: f64) {
        let (pairs, volume, x, v_half, b) =
            (&self.pairs, &self.volume, &self.position, &self.velocity, &self.shape_inverse);
        let (material, crack_band, bonds, active) = (&self.material, &self.crack_band, &self.bonds, &self.active);
        if let Some(tiles) = &mut self.tiles {
            tiles.sum_gradients(bonds, &mut self.stale_bond_rows, x, v_half);
        }
        let lanes = self.tiles.as_ref();
        let (strength, dilation) = (&self.strength_factor, &self.dilation);
        // Groups of LANES particles in index order, so the groups, and each particle's bits, do not
        // depend on the thread count.
        (
            self.material_point.par_chunks_mut(LANES),
            self.deformation_gradient.par_chunks_mut(LANES),
            self.det_f.par_chunks_mut(LANES),
            self.pk1_corrected.par_chunks_mut(LANES),
            self.undamaged.par_chunks_mut(LANES),
            self.plastic_strain.par_chunks_mut(LANES),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(group, (points, f_out, det_out, pk1_out, undamaged_out, plastic_out))| {
                let first = group * LANES;
                let mut inputs = [None; LANES];
                for (l, input) in inputs.iter_mut().enumerate().take(points.len()) {
                    let i = first + l;
                    if !active[i] {
                        continue;
                    }
                    let sums = match lanes {
                        Some(tiles) => tiles.gradient_sums_of(pairs, i, &bonds[i], volume, x, v_half),
                        None => gradient_sums(pairs.of(i), &bonds[i], volume, x, v_half),
                    };
                    *input = Some(PointInputs {
                        sums,
                        shape_inverse: &b[i],
                        reference_volume: volume[i],
                        dilation: dilation[i],
                        band_width: crack_band[i],
                        strength: strength[i],
                    });
                }
                let states = update_material_points(material, points, &inputs[..points.len()], dt);
                for (l, state) in states.into_iter().take(points.len()).enumerate() {
                    (f_out[l], det_out[l], pk1_out[l]) = match state {
                        Some(s) => (s.deformation_gradient, s.det_f, s.pk1_corrected),
                        // An inactive particle keeps its F.
                        None => (f_out[l], 1.0, Mat3::ZERO),
                    };
                    // What the hourglass control of pass 2 reads of the new state.
                    (undamaged_out[l], plastic_out[l]) = (1.0 - points[l].damage(), points[l].plastic_strain);
                }
            });
    }

    /// Pass 2: pair forces, contact, and the energy that viscosity, hourglass control and contact
    /// take over the step (trapezoidal in time over the drift dx = dt v^{n+1/2}, relative to the
    /// projectile's drift for contact).
    fn compute_forces(&mut self, dt: f64) {
        let input = ForceInputs {
            constants: self.constants,
            mass: &self.mass,
            volume: &self.volume,
            position: &self.position,
            velocity: &self.velocity_estimate,
            deformation_gradient: &self.deformation_gradient,
            pk1_corrected: &self.pk1_corrected,
            undamaged: &self.undamaged,
            plastic_strain: &self.plastic_strain,
        };
        let started = Instant::now();
        match &mut self.tiles {
            Some(tiles) => {
                tiles.pair_forces(&self.pairs, &self.bonds, &mut self.stale_bond_rows, &input, &mut self.new_force)
            }
            None => pair_forces(&self.pairs, &self.bonds, &input, &mut self.new_force),
        }
        let paired = Instant::now();
        self.phase_times.pair_forces_s += (paired - started).as_secs_f64();
        self.collide();
        let contact = self.projectile.map(|p| (p, contact_box(&p)));
        let (v_half, mass, x, v_est) = (&self.velocity, &self.mass, &self.position, &self.velocity_estimate);
        (
            &mut self.force,
            &mut self.new_force,
            &mut self.viscous_energy,
            &mut self.hourglass_energy,
            &mut self.contact_energy,
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (force, new, e_visc, e_hg, e_contact))| {
                let mut relative_drift = scale(dt, v_half[i]);
                if let Some((p, (lower, upper))) = &contact {
                    if (0..3).all(|a| x[i][a] >= lower[a] && x[i][a] <= upper[a]) {
                        let surface = p.body.shape.surface_point(p.body.tip, p.body.axis, x[i]);
                        (new.contact, new.contact_friction) =
                            p.contact.force_parts(surface, mass[i], sub(v_est[i], p.velocity_estimate));
                        new.total = [0, 1, 2].map(|a| new.total[a] + new.contact[a]);
                    }
                    relative_drift = sub(relative_drift, scale(dt, p.body.velocity));
                }
                let dx = scale(dt, v_half[i]);
                // The work of a force over the drift, trapezoidal in time.
                let work = |old: Vec3, new: Vec3, drift: Vec3| -dot([0, 1, 2].map(|a| 0.5 * (old[a] + new[a])), drift);
                let spring = |f: &ParticleForce| sub(sub(f.collision, f.collision_damping), f.collision_friction);
                if new.collision != [0.0; 3] || force.collision != [0.0; 3] {
                    new.total = [0, 1, 2].map(|a| new.total[a] + new.collision[a]);
                }
                // The parts also where the dashpot cancels the spring (a zero total): each is booked.
                let parts = |f: &ParticleForce| [f.collision, f.collision_damping, f.collision_friction];
                if parts(new) != [[0.0; 3]; 3] || parts(force) != [[0.0; 3]; 3] {
                    e_contact.particle_spring += work(spring(force), spring(new), dx);
                    e_contact.particle_damping += work(force.collision_damping, new.collision_damping, dx);
                    e_contact.particle_friction += work(force.collision_friction, new.collision_friction, dx);
                }
                *e_visc += work(force.viscous, new.viscous, dx);
                *e_hg += work(force.hourglass, new.hourglass, dx);
                let rod_spring = |f: &ParticleForce| sub(f.contact, f.contact_friction);
                e_contact.rod_spring += work(rod_spring(force), rod_spring(new), relative_drift);
                e_contact.rod_friction += work(force.contact_friction, new.contact_friction, relative_drift);
            });
        std::mem::swap(&mut self.force, &mut self.new_force);
        self.phase_times.contact_s += paired.elapsed().as_secs_f64();
    }

    /// Particle-particle contact forces into `new_force[..].collision`, summed in the sorted pair
    /// order whatever the thread count.
    fn collide(&mut self) {
        let Some(law) = &self.collision else {
            return;
        };
        let active = &self.active;
        self.any_loose = self.loose.iter().any(|&l| l);
        let (pairs, bonds) = (&self.pairs, &self.bonds);
        let bonded =
            |a: usize, b: usize| active[a] && active[b] && pairs.of(a).find(b).is_some_and(|k| bonds[a][k] > 0.0);
        self.collisions.find(law, &self.position, &self.loose, bonded);
        // The touch distance of a pair comes from where it started, whatever the reference now is: a
        // reference update must not move where contact begins (a compressed pair would lose its
        // spring's energy).
        let (x, x0, v, mass) = (&self.position, &self.initial_position, &self.velocity_estimate, &self.mass);
        for &(a, b) in &self.collisions.pairs {
            let (a, b) = (a as usize, b as usize);
            let cut_at = self.cut_distance.get(&(a as u32, b as u32)).copied().unwrap_or(f64::INFINITY);
            let touch = law.touch_distance(sub(x0[b], x0[a])).min(cut_at);
            let f = law.force_parts(sub(x[b], x[a]), sub(v[b], v[a]), mass[a], mass[b], touch);
            for (particle, sign) in [(a, 1.0), (b, -1.0)] {
                let on = &mut self.new_force[particle];
                for k in 0..3 {
                    on.collision[k] += sign * f.total[k];
                    on.collision_damping[k] += sign * f.damping[k];
                    on.collision_friction[k] += sign * f.friction[k];
                }
            }
        }
    }

    pub fn kinetic_energy(&self) -> f64 {
        self.velocity.iter().zip(&self.mass).map(|(v, m)| 0.5 * m * dot(*v, *v)).sum()
    }

    pub fn energy(&self) -> EnergyLedger {
        let partition = self.energy_partition();
        EnergyLedger {
            kinetic_j: self.kinetic_energy(),
            projectile_kinetic_j: self.projectile_kinetic_energy(),
            contact_j: partition.contact_j(),
            partition,
            internal_j: self.material_point.iter().map(|p| p.internal_energy).sum(),
            viscous_j: self.viscous_energy.iter().sum(),
            hourglass_j: self.hourglass_energy.iter().sum(),
            boundary_work_j: self.boundary_work,
            initial_j: self.initial_energy,
        }
    }

    /// The parts of the ledger's terms, summed in particle order.
    fn energy_partition(&self) -> EnergyPartition {
        let mut p = EnergyPartition::default();
        for (i, point) in self.material_point.iter().enumerate() {
            // The books are per initial volume (`kinematics::update_material_point`).
            let (volume, det_f) = (self.initial_volume[i], self.dilation[i] * self.det_f[i]);
            // A deleted particle keeps the strain energy it had (its internal energy stays booked).
            p.strain_j += volume * self.material.strain_energy_density(point, det_f, self.strength_factor[i]);
            if !self.active[i] {
                let v = self.velocity[i];
                p.fragment_kinetic_j += 0.5 * self.mass[i] * dot(v, v);
            }
            p.plastic_j += volume * point.plastic_work;
            p.compaction_j += volume * point.compaction_work;
            p.fracture_j += volume * point.fracture_work;
            let c = &self.contact_energy[i];
            p.rod_spring_j += c.rod_spring;
            p.rod_friction_j += c.rod_friction;
            p.particle_spring_j += c.particle_spring;
            p.particle_damping_j += c.particle_damping;
            p.particle_friction_j += c.particle_friction;
        }
        p
    }

    /// Σ m v over the particles plus M V of the projectile (kg m/s).
    pub fn momentum(&self) -> Vec3 {
        let mut p = [0.0; 3];
        for (v, m) in self.velocity.iter().zip(&self.mass) {
            for a in 0..3 {
                p[a] += m * v[a];
            }
        }
        if let Some(proj) = &self.projectile {
            for (total, v) in p.iter_mut().zip(proj.body.velocity) {
                *total += proj.body.mass * v;
            }
        }
        p
    }

    /// max |x - X| over the body (m).
    pub fn max_displacement(&self) -> f64 {
        self.position
            .iter()
            .zip(self.pairs.reference())
            .map(|(x, x0)| {
                let u = sub(*x, *x0);
                dot(u, u)
            })
            .fold(0.0, f64::max)
            .sqrt()
    }

    fn total_damage(&self) -> f64 {
        self.damage().sum()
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
        let lowest = self.initial_position.iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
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

    pub fn sample(&self) -> HistorySample {
        HistorySample {
            time_s: self.time,
            step: self.steps,
            dt_s: self.dt,
            energy: self.energy(),
            momentum_kg_m_s: self.momentum(),
            max_speed_m_s: self.max_speed(),
            projectile: self.projectile(),
        }
    }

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
        RunSummary {
            stop_reason,
            steps: self.steps,
            simulated_time_s: self.time,
            wall_time_s,
            particle_steps_per_s: self.discretisation.particles as f64 * self.steps as f64 / wall_time_s.max(1e-12),
            threads: rayon::current_num_threads(),
            discretisation: self.discretisation,
            deleted_particles: self.active.iter().filter(|&&a| !a).count(),
            deletions: self.deletions,
            broken_bonds: self.broken_bonds(),
            reference_updates: self.reference_updates,
            pair_layout: self.pair_layout,
            pair_layout_why: self.pair_layout_why.clone(),
            energy: self.energy(),
            max_relative_energy_error,
            phase_times: self.phase_times,
            history,
        }
    }
}

/// The smallest eigenvalue of a shape matrix K_i (symmetric): how well the particle's bonds span
/// space in their weakest direction.
fn smallest_support(shape: &Mat3) -> f64 {
    let (values, _) = symmetric_eigen(&shape.symmetric_part());
    values.into_iter().fold(f64::INFINITY, f64::min)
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

/// Per particle, the wave speed c_hg = (dx / 2) omega of a chain of spacing dx whose highest
/// frequency is that of the particle's elastic hourglass springs (m/s), so that the CFL limit counts
/// them as it counts the stress. omega^2 = 2 sum_j k_ij / m_i bounds the springs' highest frequency
/// (Gershgorin; exact for a chain), with k_ij = 1/2 alpha E V_i V_j W R^2 / ((R^2 + 0.01 H^2)
/// (R + 0.1 H)(R + 0.01 H)) the elastic form's force per unit of projected error at the reference
/// distance R (`forces::pair_force`). `stiffness` is alpha E.
fn hourglass_wave_speeds(
    pairs: &ReferencePairs,
    mass: &[f64],
    volume: &[f64],
    spacing: f64,
    stiffness: f64,
    support: f64,
) -> Vec<f64> {
    (0..mass.len())
        .into_par_iter()
        .map(|i| {
            let row = pairs.of(i);
            let springs: f64 = row
                .partner
                .iter()
                .zip(row.hourglass_weight)
                .zip(row.r0)
                .map(|((&j, &weight), &r)| {
                    0.5 * stiffness * volume[i] * volume[j as usize] * weight * r * r
                        / ((r + 0.1 * support) * (r + 0.01 * support))
                })
                .sum();
            0.5 * spacing * (2.0 * springs / mass[i]).sqrt()
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use crate::solver::LinearElastic;

    /// An elastic 5 x 5 x 5 block at rest and, 3 dx above it (beyond the kernel support, so never
    /// bonded to it), a 2 x 2 x 2 cube flying down at 50 m/s, its particles marked loose. Steps until
    /// the cube has bounced or passed: returns the cube's mean z velocity, the closest approach of a
    /// cube particle to a block particle (m), and the worst momentum and energy errors.
    fn drop_cube(particle_contact: bool, damping_ratio: f64, dt_safety: f64) -> (f64, f64, f64, f64) {
        let d = drop_cube_sliding(particle_contact, damping_ratio, 0.0, 0.0, dt_safety);
        (d.velocity[2], d.closest, d.momentum_error, d.energy_error)
    }

    /// What `drop_cube_sliding` measures at the end.
    struct Drop {
        /// The cube's mean velocity (m/s).
        velocity: Vec3,
        closest: f64,
        momentum_error: f64,
        energy_error: f64,
        /// Energy booked to contact (J).
        contact_j: f64,
    }

    /// `drop_cube` with the cube also moving along x at `lateral` m/s and debris friction `friction`.
    fn drop_cube_sliding(
        particle_contact: bool,
        damping_ratio: f64,
        friction: f64,
        lateral: f64,
        dt_safety: f64,
    ) -> Drop {
        let text = format!(
            "[block]\nsize_m = [0.05, 0.05, 0.05]\nspacing_m = 0.01\n\
             [material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n\
             [contact]\nparticles = {particle_contact}\nparticle_damping_ratio = {damping_ratio}\n\
             particle_friction = {friction}\n\
             [numerics]\nend_time_s = 1e-3\ndt_safety = {dt_safety}\n"
        );
        let scene = Scene::parse(&text, std::path::Path::new("cube.toml")).unwrap();
        let mut setup = scene.setup();
        let block = setup.body.position.len();
        let cell_mass = setup.body.mass[0];
        for k in 0..8 {
            let (x, y, z) = ((k % 2) as f64, ((k / 2) % 2) as f64, (k / 4) as f64);
            setup.body.position.push([0.02 + 0.01 * x, 0.02 + 0.01 * y, 0.045 + 0.03 + 0.01 * z]);
            setup.body.mass.push(cell_mass);
            setup.body.volume.push(setup.body.volume[0]);
            setup.body.strength_factor.push(1.0);
            setup.body.velocity.push([lateral, 0.0, -50.0]);
        }
        let mut sim = Simulation::new(setup).unwrap();
        sim.loose[block..].iter_mut().for_each(|l| *l = true);
        let p0 = sim.momentum();
        let scale_p = norm(p0);
        let (mut closest, mut momentum_error, mut energy_error) = (f64::INFINITY, 0.0f64, 0.0f64);
        let cube_velocity = |sim: &Simulation| {
            let sum = sim.velocity[block..].iter().fold([0.0; 3], |s, v| [s[0] + v[0], s[1] + v[1], s[2] + v[2]]);
            scale(1.0 / 8.0, sum)
        };
        // 3 dx to close at 50 m/s is 600 us; stop once the cube moves up again and is clear.
        while sim.time() < 2e-3 {
            sim.step().unwrap();
            for a in &sim.position[block..] {
                for b in &sim.position[..block] {
                    closest = closest.min(norm(sub(*a, *b)));
                }
            }
            momentum_error = momentum_error.max(norm(sub(sim.momentum(), p0)) / scale_p);
            energy_error = energy_error.max(sim.energy().relative_error());
            let lowest = sim.position[block..].iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
            if (cube_velocity(&sim)[2] > 0.0 && lowest > 0.045 + 0.012) || lowest < -0.01 {
                break;
            }
        }
        Drop { velocity: cube_velocity(&sim), closest, momentum_error, energy_error, contact_j: sim.energy().contact_j }
    }

    fn wave_speed() -> f64 {
        LinearElastic { density: 2207.0, bulk_modulus: 14.15e9, shear_modulus: 12.92e9 }.wave_speed()
    }

    #[test]
    fn critically_damped_contact_books_what_it_dissipates() {
        let (elastic, ..) = drop_cube(true, 0.0, 0.1);
        let (v, closest, momentum_error, energy_error) = drop_cube(true, 1.0, 0.1);
        // Critical damping: the cube stops on the block or leaves far slower than elastically.
        assert!(v < 0.5 * elastic, "rebound {v} m/s against {elastic} m/s elastic");
        assert!(closest > 0.009, "closest approach {closest} m");
        assert!(momentum_error < 1e-12, "momentum error {momentum_error:e}");
        // The dashpot's force jumps to c v0 at first touch, which the trapezoidal booking follows less
        // well than a spring's: 2.5 % of E0 at dt_safety 0.1 here, where the collision is all the energy
        // there is (the coarse paper target closes to 0.06 %). The error must fall as dt^2.
        let (_, _, _, half_step_error) = drop_cube(true, 1.0, 0.05);
        let order = (energy_error / half_step_error).log2();
        assert!((1.8..2.3).contains(&order), "energy error {energy_error:e} -> {half_step_error:e} at dt / 2");
    }

    #[test]
    fn loose_particles_bounce_off_the_body_instead_of_passing_through() {
        let (v, closest, momentum_error, energy_error) = drop_cube(true, 0.0, 0.1);
        assert!(v > 0.0, "the cube must bounce back, moves at {v} m/s");
        // Penalty overlap at most v0 / w = 50 m/s dx / sqrt(K / rho) = 0.02 dx for one spring; a few
        // springs in series at most double it, so the centres stay beyond 0.9 dx = 2r - 0.1 dx.
        assert!(closest > 0.009, "closest approach {closest} m");
        // Pair forces are exactly antisymmetric: momentum changes only by round-off.
        assert!(momentum_error < 1e-12, "momentum error {momentum_error:e}");
        // Leapfrog on a spring of frequency w holds its energy to (w dt)^2 / 8 of it, w dt = 0.15 here
        // (w = sqrt(K / rho) / dx, dt = 0.1 H / (c + 50 m/s)): 2.8e-3 at most, and second order in dt.
        let (omega, dt) = ((14.15e9f64 / 2207.0).sqrt() / 0.01, 0.1 * 0.024 / (wave_speed() + 50.0));
        assert!(energy_error < (omega * dt).powi(2) / 8.0, "energy error {energy_error:e}");
        let (_, _, _, half_step_error) = drop_cube(true, 0.0, 0.05);
        let order = (energy_error / half_step_error).log2();
        assert!((1.8..2.2).contains(&order), "energy error {energy_error:e} -> {half_step_error:e} at dt / 2");
        // Control: without particle contact the cube flies through the block, between its particles
        // (dx / sqrt 2 from the nearest).
        let (v, closest, _, _) = drop_cube(false, 0.0, 0.1);
        assert!(v < -49.0 && closest < 0.008, "without contact: v {v} m/s, closest {closest} m");
    }

    #[test]
    fn debris_friction_takes_the_slip_and_books_what_it_dissipates() {
        // An elastic bounce (no dashpot) with the cube sliding at 30 m/s: only friction dissipates.
        let free = drop_cube_sliding(true, 0.0, 0.0, 30.0, 0.1);
        let rough = drop_cube_sliding(true, 0.0, 0.4, 30.0, 0.1);
        println!(
            "frictionless: v {:?}, contact {:.3e} J; mu 0.4: v {:?}, contact {:.3e} J, energy error {:.2e}",
            free.velocity, free.contact_j, rough.velocity, rough.contact_j, rough.energy_error
        );
        // Friction opposes the slip: the cube keeps less of its 30 m/s along x than without it.
        assert!(rough.velocity[0] < free.velocity[0] - 1.0, "{:?} against {:?}", rough.velocity, free.velocity);
        assert!(rough.velocity[0] > 0.0, "Coulomb friction stops the slip, never reverses it: {:?}", rough.velocity);
        // What friction takes is booked to contact, and the ledger still closes: the leapfrog bound of
        // the elastic test, (w dt)^2 / 8, and second order in dt.
        assert!(
            rough.contact_j > free.contact_j.abs() + 1e-3,
            "contact {:e} J against {:e} J",
            rough.contact_j,
            free.contact_j
        );
        let (omega, dt) = ((14.15e9f64 / 2207.0).sqrt() / 0.01, 0.1 * 0.024 / (wave_speed() + 58.3));
        assert!(rough.energy_error < (omega * dt).powi(2) / 8.0, "energy error {:e}", rough.energy_error);
        let half_step = drop_cube_sliding(true, 0.0, 0.4, 30.0, 0.05);
        let order = (rough.energy_error / half_step.energy_error).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "energy error {:e} -> {:e} at dt / 2",
            rough.energy_error,
            half_step.energy_error
        );
        // Friction forces are pair forces too: momentum to round-off.
        assert!(rough.momentum_error < 1e-12, "momentum error {:e}", rough.momentum_error);
    }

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
