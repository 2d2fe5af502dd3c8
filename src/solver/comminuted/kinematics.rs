//! The current configuration's kinematics of one particle (after LAMMPS SMD's ULSPH,
//! `pair_smd_ulsph.cpp`; docs/MODEL.md §3): the shape matrix and the velocity gradient over the
//! particle's row, their guarded correction, and the objective stress update. Pure functions.

use crate::solver::material::{Material, MaterialPoint};
use crate::solver::tensor::{Mat3, Vec3, symmetric_eigen};

/// Fewer partners than this and the gradient is not corrected: three non-coplanar ones are the
/// least that span space, and a fourth lets one of them go without the matrix turning singular.
pub const MIN_CORRECTED_PARTNERS: usize = 4;

/// The correction may at most double a gradient in any direction (the eigenvalues of K^-1 are
/// limited to 2, as LAMMPS SMD's ULSPH limits them): a particle on a free surface or a thread of
/// partners gets a bounded correction where the inverse of a nearly singular K would amplify the
/// noise of its few partners without bound, the instability LAMMPS's documentation warns of.
pub const LARGEST_CORRECTION: f64 = 2.0;

/// K_i = Σ_j w_ij x_ij ⊗ x_ij and G_i = Σ_j w_ij (v_j - v_i) ⊗ x_ij, w_ij = -V_j W'(r_ij) / r_ij >= 0,
/// over the particle's partners: for v = A x, G = A K, so L = G K^-1 = A on any cloud.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CurrentSums {
    pub shape: Mat3,
    pub velocity: Mat3,
    pub partners: usize,
}

impl CurrentSums {
    /// Adds a partner at x_ij = `dx` moving at v_j - v_i = `dv`, with weight w_ij. The sign of the
    /// pair's vectors does not matter (x (x) x and dv (x) dx are even in them), so both ends of a pair
    /// add the same terms with their own weights.
    #[inline(always)]
    pub fn add(&mut self, weight: f64, dx: Vec3, dv: Vec3) {
        for a in 0..3 {
            for b in 0..3 {
                self.shape.0[a][b] += weight * dx[a] * dx[b];
                self.velocity.0[a][b] += weight * dv[a] * dx[b];
            }
        }
        self.partners += 1;
    }

    /// C_i, the correction of the kernel gradient (`MIN_CORRECTED_PARTNERS`, `LARGEST_CORRECTION`):
    /// K^-1 with its eigenvalues at most LARGEST_CORRECTION, or I for too few partners or without
    /// correction. Symmetric, as K is.
    pub fn correction(&self, corrected: bool) -> Mat3 {
        if !corrected || self.partners < MIN_CORRECTED_PARTNERS {
            return Mat3::IDENTITY;
        }
        let (values, vectors) = symmetric_eigen(&self.shape);
        let mut c = Mat3::ZERO;
        for (k, &lambda) in values.iter().enumerate() {
            let inverse = if lambda > 1.0 / LARGEST_CORRECTION { 1.0 / lambda } else { LARGEST_CORRECTION };
            let n = [vectors.0[0][k], vectors.0[1][k], vectors.0[2][k]];
            c += Mat3::outer(n, n) * inverse;
        }
        c
    }
}

/// The rotation of the Cauchy stress over a step by the spin W: Hughes & Winget's (IJNME 15 (1980)
/// 1862) Q = (I - W dt/2)^-1 (I + W dt/2), an exact rotation (the Cayley transform of a skew
/// matrix), so that turning the stress neither creates nor destroys its invariants, as the Jaumann
/// rate's forward step would.
pub fn spin_rotation(spin: &Mat3, dt: f64) -> Mat3 {
    let half = *spin * (0.5 * dt);
    let back = (Mat3::IDENTITY - half).inverse().expect("I - W dt/2 is invertible for a skew W");
    back.matmul(&(Mat3::IDENTITY + half))
}

/// Advances a current-mode particle's Cauchy stress (held in the current frame) over dt: the
/// stress turned by the spin (`spin_rotation`), then the material's update with D = sym L, the
/// comminuted law or the intact one. The internal energy grows by the stress power V sigma : D, V
/// the current volume, with the mid-step stress, as `kinematics::update_material_point` books it.
#[allow(clippy::too_many_arguments)] // one particle's inputs, each a different field
pub fn update_current_point(
    material: &Material,
    point: &mut MaterialPoint,
    velocity_gradient: &Mat3,
    volume: f64,
    volume_ratio: f64,
    band_width: f64,
    strength: f64,
    dt: f64,
) {
    let rate = velocity_gradient.symmetric_part();
    let spin = (*velocity_gradient - velocity_gradient.transpose()) * 0.5;
    let q = spin_rotation(&spin, dt);
    let turn = |m: &Mat3| q.matmul(m).matmul(&q.transpose());
    point.stress = turn(&point.stress);
    point.effective_stress = turn(&point.effective_stress);
    let old_stress = point.stress;
    if point.comminuted {
        material.update_comminuted(point, &rate, volume_ratio, dt, strength);
    } else {
        material.update(point, &rate, volume_ratio, dt, band_width, strength);
    }
    point.internal_energy += dt * volume * ((old_stress + point.stress) * 0.5).contract(&rate);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spin_rotation_is_a_rotation_and_follows_a_steady_spin() {
        // A spin of 1e4 rad/s about z over 1e-5 s: Q is orthogonal to round-off and turns by the
        // Cayley angle 2 atan(omega dt / 2), within (omega dt)^3 / 12 of omega dt.
        let omega = 1e4;
        let spin = Mat3([[0.0, -omega, 0.0], [omega, 0.0, 0.0], [0.0, 0.0, 0.0]]);
        let q = spin_rotation(&spin, 1e-5);
        let qqt = q.matmul(&q.transpose());
        assert!((qqt - Mat3::IDENTITY).norm() < 1e-15, "{qqt:?}");
        let angle = q.0[1][0].atan2(q.0[0][0]);
        assert!((angle - 0.1).abs() < 0.1f64.powi(3) / 12.0 * 1.01, "angle {angle}");
    }

    #[test]
    fn the_correction_is_the_inverse_where_it_is_well_posed_and_bounded_where_not() {
        let mut sums = CurrentSums::default();
        for (w, x) in [(1.0, [1.0, 0.0, 0.0]), (1.0, [0.0, 2.0, 0.0]), (2.0, [0.0, 0.0, 1.0]), (1.0, [1.0, 1.0, 1.0])] {
            sums.add(w, x, [0.0; 3]);
        }
        let inverse = sums.shape.inverse().unwrap();
        let c = sums.correction(true);
        assert!((c - inverse).norm() < 1e-14 * inverse.norm(), "{c:?} against {inverse:?}");
        // Three partners: uncorrected; four on a line: K is singular across it, its inverse there
        // limited to LARGEST_CORRECTION.
        let mut three = CurrentSums::default();
        for x in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
            three.add(1.0, x, [0.0; 3]);
        }
        assert_eq!(three.correction(true), Mat3::IDENTITY);
        let mut line = CurrentSums::default();
        for s in [-2.0, -1.0, 1.0, 2.0] {
            line.add(0.1, [s, 0.0, 0.0], [0.0; 3]);
        }
        let c = line.correction(true);
        assert!((c.0[0][0] - 1.0).abs() < 1e-14 && (c.0[1][1] - LARGEST_CORRECTION).abs() < 1e-14, "{c:?}");
    }
}
