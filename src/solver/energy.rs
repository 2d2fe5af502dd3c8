//! The energy ledger of a run: kinetic energy, stored internal energy, the energy taken by the
//! numerical dissipation (viscosity, hourglass control) and the work done by prescribed boundaries.
//! Sums are taken in particle order so that the ledger is bit-reproducible.

use serde::Serialize;

/// Energy terms at one instant (J).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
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
