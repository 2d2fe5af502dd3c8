//! Pass 2 of a step, per particle: the pair forces on particle i from the stress (first
//! Piola-Kirchhoff), the artificial viscosity and the hourglass control. Gathers from neighbours and
//! writes only particle i; every pair force is exactly antisymmetric, so momentum is conserved to
//! round-off. Does not integrate.

use super::reference::ReferencePair;
use super::tensor::{Mat3, Vec3, add_assign, dot, norm, scale, sub};

/// Per-run constants of the pair forces.
#[derive(Clone, Copy, Debug)]
pub struct ForceConstants {
    /// Support radius H (m).
    pub support: f64,
    /// Reference longitudinal wave speed c0 (m/s), the viscosity's signal speed.
    pub wave_speed: f64,
    /// Reference density rho0 (kg/m^3).
    pub density: f64,
    /// Young's modulus E (Pa), the hourglass stiffness scale.
    pub youngs_modulus: f64,
    pub viscosity_q1: f64,
    pub viscosity_q2: f64,
    pub hourglass_alpha: f64,
}

/// Read-only views of the fields a force evaluation gathers.
pub struct ForceInputs<'a> {
    pub constants: ForceConstants,
    pub mass: &'a [f64],
    pub volume: &'a [f64],
    pub position: &'a [Vec3],
    pub velocity: &'a [Vec3],
    pub deformation_gradient: &'a [Mat3],
    pub pk1_corrected: &'a [Mat3],
}

/// The force on one particle, with the non-physical parts kept apart for the energy ledger.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ParticleForce {
    /// Sum of all pair forces (N).
    pub total: Vec3,
    /// Artificial-viscosity part (N).
    pub viscous: Vec3,
    /// Hourglass-control part (N).
    pub hourglass: Vec3,
    /// Contact force from the projectile (N), included in `total`.
    pub contact: Vec3,
}

/// The pair forces on particle i; each pair is weighted by its bond weight s_ij (a broken bond has 0).
pub fn particle_force(i: usize, pairs: &[ReferencePair], bonds: &[f64], input: &ForceInputs) -> ParticleForce {
    let c = input.constants;
    let h = c.support;
    let (xi, vi) = (input.position[i], input.velocity[i]);
    let (mi, voli) = (input.mass[i], input.volume[i]);
    let (fi, pki) = (input.deformation_gradient[i], input.pk1_corrected[i]);
    let viscosity = c.viscosity_q1 > 0.0 || c.viscosity_q2 > 0.0;
    let hourglass = c.hourglass_alpha > 0.0;
    let mut out = ParticleForce::default();
    for (p, &bond) in pairs.iter().zip(bonds) {
        if bond == 0.0 {
            continue;
        }
        let j = p.j as usize;
        let dx = sub(input.position[j], xi);
        let r = norm(dx);
        // The regularised inverse distances of the LAMMPS SMD pair forms (two divisions per pair).
        let inv_soft = 1.0 / (r + 0.1 * h);
        let inv_direction = 1.0 / (r + 0.01 * h);
        let vol_ij = voli * input.volume[j] * bond;

        // Stress: f_i = -V_i V_j (P_i B_i + P_j B_j) g_ij (PHYSICS.md §1.5).
        let mut pair = scale(-vol_ij, (pki + input.pk1_corrected[j]).mul_vec(p.gradient()));

        // Artificial viscosity in the LAMMPS SMD pair form, with the quadratic term made odd in the
        // approach rate so that it damps separating pairs instead of pushing them apart, and without
        // LAMMPS's clamp of the approach rate to 1 % of c0.
        if viscosity {
            let dv = sub(input.velocity[j], vi);
            let mu = h * dot(dx, dv) * inv_soft * inv_soft;
            let pi = -(c.viscosity_q1 * c.wave_speed + c.viscosity_q2 * mu.abs()) * mu / c.density;
            let visc = scale(bond * mi * input.mass[j] * pi * p.dw_over_r * p.r0 * inv_direction, dx);
            add_assign(&mut out.viscous, visc);
            add_assign(&mut pair, visc);
        }

        // Hourglass control, elastic branch (Ganzenmüller, CMAME 286 (2015) 87): the error of the
        // separation predicted by the mean F, projected on the pair, pushed back by a spring of
        // stiffness alpha E. The projected error is capped at 10 % of the pair distance.
        if hourglass {
            let predicted = ((fi + input.deformation_gradient[j]) * 0.5).mul_vec(p.dx0);
            let gamma = sub(predicted, dx);
            let projected = (dot(gamma, dx) * inv_soft).clamp(-0.1 * r, 0.1 * r);
            let magnitude = -c.hourglass_alpha * c.youngs_modulus * vol_ij * p.hourglass_weight * 0.5 * projected;
            let hg = scale(magnitude * inv_direction, dx);
            add_assign(&mut out.hourglass, hg);
            add_assign(&mut pair, hg);
        }
        add_assign(&mut out.total, pair);
    }
    out
}
