//! The energy ledger of a run: kinetic energy, stored internal energy, the energy taken by the
//! numerical dissipation (viscosity, hourglass control) and the work done by prescribed boundaries.
//! Sums are taken in particle order so that the ledger is bit-reproducible.

use serde::{Deserialize, Serialize};

/// Energy terms at one instant (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Kinetic energy of the particles.
    pub kinetic_j: f64,
    /// Kinetic energy of the rigid projectile.
    pub projectile_kinetic_j: f64,
    /// Stress work stored in (or dissipated by) the material.
    pub internal_j: f64,
    /// Energy taken out of the motion by the artificial viscosity (>= 0).
    pub viscous_j: f64,
    /// Energy taken out of the motion by the hourglass control.
    pub hourglass_j: f64,
    /// Work done against the contact forces: the penalty springs' energy plus friction dissipation.
    pub contact_j: f64,
    /// Work done on the body by the prescribed-velocity boundaries.
    pub boundary_work_j: f64,
    /// Total energy at t = 0.
    pub initial_j: f64,
    /// What the internal energy, the contact work and the kinetic energy consist of.
    pub partition: EnergyPartition,
}

/// The parts of the ledger's terms (J): where the energy taken from the projectile went. Not part of
/// the balance, which the terms above close; `material_residual_j` is how far the material's own
/// parts miss its internal energy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyPartition {
    /// Elastic energy stored in the material now.
    pub strain_j: f64,
    /// Dissipated in plastic shear, in compaction (the EOS's irreversible volume change), and in
    /// cracking (the crack band's softening).
    pub plastic_j: f64,
    pub compaction_j: f64,
    pub fracture_j: f64,
    /// Work against the projectile's contact: its penalty spring, and friction on the rod.
    pub rod_spring_j: f64,
    pub rod_friction_j: f64,
    /// Work against particle contact (debris and crack faces): the springs, the dashpots, friction.
    pub particle_spring_j: f64,
    pub particle_damping_j: f64,
    pub particle_friction_j: f64,
    /// Kinetic energy of the particles that have left the total-Lagrangian body: the comminuted zone
    /// and deleted debris.
    pub fragment_kinetic_j: f64,
}

impl EnergyPartition {
    /// Every term times `copies` (the images of a mirrored body; exact for 1).
    pub fn scaled(self, copies: f64) -> EnergyPartition {
        EnergyPartition {
            strain_j: copies * self.strain_j,
            plastic_j: copies * self.plastic_j,
            compaction_j: copies * self.compaction_j,
            fracture_j: copies * self.fracture_j,
            rod_spring_j: copies * self.rod_spring_j,
            rod_friction_j: copies * self.rod_friction_j,
            particle_spring_j: copies * self.particle_spring_j,
            particle_damping_j: copies * self.particle_damping_j,
            particle_friction_j: copies * self.particle_friction_j,
            fragment_kinetic_j: copies * self.fragment_kinetic_j,
        }
    }

    /// The internal energy less its parts: the error of integrating the material's books.
    pub fn material_residual_j(&self, internal_j: f64) -> f64 {
        internal_j - self.strain_j - self.plastic_j - self.compaction_j - self.fracture_j
    }

    /// The contact work of every kind.
    pub fn contact_j(&self) -> f64 {
        self.rod_spring_j
            + self.rod_friction_j
            + self.particle_spring_j
            + self.particle_damping_j
            + self.particle_friction_j
    }
}

impl EnergyLedger {
    /// Kinetic + internal + viscous + hourglass + contact - boundary work - initial: zero for an
    /// exact balance.
    pub fn balance_error_j(&self) -> f64 {
        self.kinetic_j
            + self.projectile_kinetic_j
            + self.internal_j
            + self.viscous_j
            + self.hourglass_j
            + self.contact_j
            - self.boundary_work_j
            - self.initial_j
    }

    /// The balance error relative to the energy that entered the system (initial plus boundary work),
    /// or to the largest term if that is larger. Zero for a system with no energy at all.
    pub fn relative_error(&self) -> f64 {
        let input = self.initial_j.abs() + self.boundary_work_j.abs();
        let content = self.kinetic_j
            + self.projectile_kinetic_j
            + self.internal_j.abs()
            + self.viscous_j.abs()
            + self.hourglass_j.abs()
            + self.contact_j.abs();
        let scale = input.max(content);
        if scale > 0.0 { self.balance_error_j().abs() / scale } else { 0.0 }
    }
}
