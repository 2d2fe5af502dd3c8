//! What a run reports of its state: the energy ledger and its partition (docs/MODEL.md §6),
//! momentum, the fastest particle, the projectile, and the history sample.

use super::Simulation;
use crate::solver::energy::{EnergyLedger, EnergyPartition};
use crate::solver::summary::{HistorySample, ProjectileSample};
use crate::solver::tensor::{Vec3, dot, sub};
use rayon::prelude::*;

impl Simulation {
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
            let volume = self.initial_volume[i];
            // A deleted particle keeps the strain energy it had (its internal energy stays booked).
            p.strain_j += volume * self.stored_energy_density(i);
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

    pub(super) fn total_damage(&self) -> f64 {
        self.damage().sum()
    }

    /// The projectile's tip, velocity and contact force, if the scene has one.
    pub fn projectile(&self) -> Option<ProjectileSample> {
        self.projectile.map(|p| ProjectileSample {
            tip_m: p.body.tip,
            velocity_m_s: p.body.velocity,
            contact_force_n: p.force,
        })
    }

    pub(super) fn projectile_kinetic_energy(&self) -> f64 {
        self.projectile.map_or(0.0, |p| 0.5 * p.body.mass * dot(p.body.velocity, p.body.velocity))
    }

    /// The fastest particle still in the body (m/s): intact, or comminuted with partners; deleted
    /// particles and comminuted ones without partners fly free and do not limit dt.
    pub(super) fn max_speed(&self) -> f64 {
        let zone = &self.comminuted;
        let intact = (&self.velocity, &self.active)
            .into_par_iter()
            .map(|(v, &a)| if a { dot(*v, *v) } else { 0.0 })
            .reduce(|| 0.0, f64::max);
        let v = &self.velocity;
        let comminuted = zone
            .current()
            .par_iter()
            .enumerate()
            .map(|(k, &i)| if zone.partners(k) > 0 { dot(v[i as usize], v[i as usize]) } else { 0.0 })
            .reduce(|| 0.0, f64::max);
        intact.max(comminuted).sqrt()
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
}
