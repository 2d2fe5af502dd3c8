//! What a run reports of its state: the energy ledger and its partition (docs/MODEL.md §6),
//! momentum, the fastest particle, the projectile, and the history sample.

use super::Simulation;
use crate::solver::energy::{EnergyLedger, EnergyPartition};
use crate::solver::summary::{HistorySample, ProjectileSample};
use crate::solver::symmetry::Flip;
use crate::solver::tensor::{Mat3, Vec3, dot, sub};
use rayon::prelude::*;

impl Simulation {
    /// The whole body's: with mirror planes, the modelled part's times its images (docs/MODEL.md §8).
    pub fn kinetic_energy(&self) -> f64 {
        let real = self.real();
        self.multiplicity()
            * self.velocity[..real].iter().zip(&self.mass).map(|(v, m)| 0.5 * m * dot(*v, *v)).sum::<f64>()
    }

    /// The whole body's ledger (with mirror planes, the modelled part's books times its images).
    pub fn energy(&self) -> EnergyLedger {
        let (real, copies) = (self.real(), self.multiplicity());
        let partition = self.energy_partition();
        EnergyLedger {
            kinetic_j: self.kinetic_energy(),
            projectile_kinetic_j: self.projectile_kinetic_energy(),
            contact_j: partition.contact_j(),
            partition,
            internal_j: copies * self.material_point[..real].iter().map(|p| p.internal_energy).sum::<f64>(),
            viscous_j: copies * self.viscous_energy[..real].iter().sum::<f64>(),
            hourglass_j: copies * self.hourglass_energy[..real].iter().sum::<f64>(),
            boundary_work_j: copies * self.boundary_work,
            initial_j: self.initial_energy,
        }
    }

    /// The parts of the ledger's terms, summed in particle order.
    fn energy_partition(&self) -> EnergyPartition {
        let mut p = EnergyPartition::default();
        for (i, point) in self.material_point[..self.real()].iter().enumerate() {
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
        p.scaled(self.multiplicity())
    }

    /// Σ m v over the particles plus M V of the projectile (kg m/s); with mirror planes the whole
    /// body's, whose momentum along a plane's normal cancels between the images.
    pub fn momentum(&self) -> Vec3 {
        let mut p = [0.0; 3];
        for (v, m) in self.velocity[..self.real()].iter().zip(&self.mass) {
            for a in 0..3 {
                p[a] += m * v[a];
            }
        }
        p = p.map(|c| self.multiplicity() * c);
        for a in self.ghosts.symmetry.axes() {
            p[a] = 0.0;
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
        self.position[..self.real()]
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

/// The state of every particle of the whole body, for the metrics and the pictures: with mirror
/// planes each modelled particle once per image (`Simulation::whole_body`).
#[derive(Clone, Debug, Default)]
pub struct BodyView {
    pub reference_position: Vec<Vec3>,
    pub position: Vec<Vec3>,
    pub velocity: Vec<Vec3>,
    pub mass: Vec<f64>,
    pub initial_volume: Vec<f64>,
    /// D in [0, 1]; a comminuted or deleted particle counts as fully damaged.
    pub damage: Vec<f64>,
    /// In the total-Lagrangian continuum; comminuted; deleted (neither).
    pub active: Vec<bool>,
    pub comminuted: Vec<bool>,
    pub deleted: Vec<bool>,
    /// Cauchy stress in the current frame (Pa, tension positive).
    pub stress: Vec<Mat3>,
}

impl Simulation {
    /// The whole body: each particle `(i, flip)` of `images` is the image of modelled particle i
    /// (`Lattice::images_in`); without images the modelled particles as they are.
    pub fn whole_body(&self, images: Option<&[(usize, Flip)]>) -> BodyView {
        let identity: Vec<(usize, Flip)>;
        let images = match images {
            Some(images) => images,
            None => {
                identity = (0..self.real()).map(|i| (i, Flip::IDENTITY)).collect();
                &identity
            }
        };
        let damage: Vec<f64> = self.damage().collect();
        let stress: Vec<Mat3> = (0..self.real()).into_par_iter().map(|i| self.cauchy_stress(i)).collect();
        let member = self.comminuted();
        BodyView {
            reference_position: images.iter().map(|&(i, f)| f.vec(self.initial_position[i])).collect(),
            position: images.iter().map(|&(i, f)| f.vec(self.position[i])).collect(),
            velocity: images.iter().map(|&(i, f)| f.vec(self.velocity[i])).collect(),
            mass: images.iter().map(|&(i, _)| self.mass[i]).collect(),
            initial_volume: images.iter().map(|&(i, _)| self.initial_volume[i]).collect(),
            damage: images.iter().map(|&(i, _)| damage[i]).collect(),
            active: images.iter().map(|&(i, _)| self.active[i]).collect(),
            comminuted: images.iter().map(|&(i, _)| member[i]).collect(),
            deleted: images.iter().map(|&(i, _)| self.is_deleted(i)).collect(),
            stress: images.iter().map(|&(i, f)| f.mat(&stress[i])).collect(),
        }
    }
}
