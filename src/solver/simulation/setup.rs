//! `Simulation::new`: the reference configuration, its pairs, bonds and shape inverses, the
//! material's per-particle limits (crack band, failure strain, tensile strength), the pair layout,
//! the divergence bound, and the forces at t = 0 (docs/MODEL.md §1, §3).

use super::bonds::smallest_support;
use super::mirror::{self, MirrorBonds};
use super::reference_update::hourglass_wave_speeds;
use super::{ContactWork, DETACHED_SUPPORT_FRACTION, ProjectileState, SPEED_BOUND_FACTOR, SetupError, Simulation};
use crate::solver::body::{Comminution, Separation, Setup};
use crate::solver::collision::Collisions;
use crate::solver::comminuted::ComminutedZone;
use crate::solver::forces::{ForceConstants, ParticleForce};
use crate::solver::kernel::Kernel;
use crate::solver::layout;
use crate::solver::material::{Material, MaterialPoint};
use crate::solver::neighbours::NeighbourList;
use crate::solver::reference::{ReferencePairs, intact_bonds, shape_inverses, shape_matrix};
use crate::solver::summary::{Deletions, Discretisation, PhaseTimes};
use crate::solver::tensor::{Mat3, dot};
use rayon::prelude::*;
use std::collections::BTreeMap;

impl Simulation {
    pub fn new(setup: Setup) -> Result<Simulation, SetupError> {
        let Setup { mut body, material, numerics, projectile, collision, symmetry } = setup;
        // The concrete's derived constants from the constants as they are now, whoever built it.
        let material = match material {
            Material::Concrete(c) => Material::Concrete(c.with_derived()),
            elastic => elastic,
        };
        let real = body.position.len();
        if real == 0 {
            return Err(SetupError::Empty);
        }
        let kernel = Kernel::new(numerics.kernel, numerics.kappa * body.spacing);
        let (ghosts, mirror_band) = mirror::ghosts_of(&mut body, symmetry, &numerics, kernel.support())?;
        let n = body.position.len();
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
            * (0..real)
                .into_par_iter()
                .map(|i| smallest_support(&shape_matrix(pairs.of(i), &bonds[i], &body.volume)))
                .reduce(|| f64::INFINITY, f64::min);
        // The modelled particles' (a ghost's pairs are its source's, seen from the other side).
        let counts = (0..real).map(|i| neighbours.of(i).len());
        let directed_pairs = neighbours.offsets[real];
        let discretisation = Discretisation {
            particles: real,
            directed_pairs,
            mean_neighbours: directed_pairs as f64 / real as f64,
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
            comminuted: ComminutedZone::new(
                n,
                numerics.comminution == Comminution::UpdatedLagrangian,
                numerics.kernel,
                kernel.h,
                numerics.gradient_correction,
            )
            .with_ghosts(&ghosts),
            mirror_bonds: MirrorBonds::default(),
            ghosts,
            mirror_band,
            unmirrored: 0,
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
        sim.mirror_bonds = MirrorBonds::build(&sim.pairs, &sim.ghosts);
        sim.apply_constraints();
        sim.mirror_motion();
        sim.velocity_estimate.clone_from(&sim.velocity);
        // Forces at t = 0 (a zero step: no stress increment, no energy).
        sim.compute_stress(0.0);
        sim.compute_forces(0.0);
        // The phase times are the steps' alone.
        sim.phase_times = PhaseTimes::default();
        sim.initial_energy = sim.kinetic_energy() + sim.projectile_kinetic_energy();
        Ok(sim)
    }
}
