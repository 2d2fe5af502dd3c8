//! Pass 1 of a step, per particle: the corrected deformation gradient F and its rate, the polar
//! decomposition, the unrotated rate of deformation and the stress update, ending in the corrected
//! first Piola-Kirchhoff stress P B that pass 2 needs. Gathers from neighbours, writes only particle i.
//! `lanes` runs the update after the sums four particles at a time, with the same bits.

pub mod lanes;

use super::material::{Material, MaterialPoint};
use super::reference::PairRow;
use super::tensor::{Mat3, Vec3, scale, sub};

/// F_i = I + [-Σ_j s_ij V_j (u_j - u_i) ⊗ g_ij] B_i and Ḟ_i = [-Σ_j s_ij V_j (v_j - v_i) ⊗ g_ij] B_i
/// (docs/MODEL.md §1), s_ij the bond weights. Both are exact for affine fields whatever the positive
/// weights s_ij V_j, as long as B_i was built from the same weights.
pub fn deformation_gradient(
    row: PairRow,
    bonds: &[f64],
    volume: &[f64],
    position: &[Vec3],
    velocity: &[Vec3],
    shape_inverse: &Mat3,
) -> (Mat3, Mat3) {
    gradient_sums(row, bonds, volume, position, velocity).deformation_gradient(shape_inverse)
}

/// The sums of `deformation_gradient` before the shape inverse, row by row.
/// Tied to `tiles::PairTiles::gradient_sums_of` by the test
/// `tiles::tests::the_lanes_give_the_gradient_sums_of_the_rows`.
pub fn gradient_sums(
    row: PairRow,
    bonds: &[f64],
    volume: &[f64],
    position: &[Vec3],
    velocity: &[Vec3],
) -> GradientSums {
    debug_assert_eq!(bonds.len(), row.partner.len(), "one bond weight a pair");
    let mut sums = GradientSums::default();
    let own = PairEnd::of(row.i, row.reference, position, velocity);
    for ((&j, &dw_over_r), &bond) in row.partner.iter().zip(row.dw_over_r).zip(bonds) {
        let j = j as usize;
        sums.add_term(&own, &PairEnd::of(j, row.reference, position, velocity), -volume[j] * bond * dw_over_r);
    }
    sums
}

/// Σ_j V_j (u_j - u_i) ⊗ g_ij and Σ_j V_j (v_j - v_i) ⊗ g_ij of one particle, with the sign folded
/// into the weight: F and Ḟ before the shape inverse.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GradientSums {
    pub du_g: [[f64; 3]; 3],
    pub dv_g: [[f64; 3]; 3],
}

impl GradientSums {
    /// Adds the row's k-th pair with bond weight `bond`.
    #[inline(always)]
    pub fn add_pair(
        &mut self,
        row: PairRow,
        k: usize,
        bond: f64,
        volume: &[f64],
        position: &[Vec3],
        velocity: &[Vec3],
    ) {
        let j = row.partner[k] as usize;
        let (own, other) =
            (PairEnd::of(row.i, row.reference, position, velocity), PairEnd::of(j, row.reference, position, velocity));
        self.add_term(&own, &other, -volume[j] * bond * row.dw_over_r[k]);
    }

    /// Adds the pair of `own` and `other` with weight -V_j s_ij W'/R; written out so that the loop
    /// compiles to straight multiply-adds. The lanes of `tiles` do the same operations.
    /// Tied to `tiles::gradient::add_lanes` by the test `tiles::tests::the_lanes_give_the_gradient_sums_of_the_rows`.
    #[inline(always)]
    fn add_term(&mut self, own: &PairEnd, other: &PairEnd, weight: f64) {
        let dx0 = sub(other.reference, own.reference);
        let weighted = scale(weight, dx0);
        let (xi, vi, xj, vj) = (own.position, own.velocity, other.position, other.velocity);
        // u_j - u_i = (x_j - x_i) - X_ij
        let du = [xj[0] - xi[0] - dx0[0], xj[1] - xi[1] - dx0[1], xj[2] - xi[2] - dx0[2]];
        let dv = [vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]];
        for a in 0..3 {
            for (b, &w) in weighted.iter().enumerate() {
                self.du_g[a][b] += du[a] * w;
                self.dv_g[a][b] += dv[a] * w;
            }
        }
    }

    /// F and Ḟ: the sums times the shape inverse B_i, F with the identity added.
    pub fn deformation_gradient(&self, shape_inverse: &Mat3) -> (Mat3, Mat3) {
        (Mat3::IDENTITY + Mat3(self.du_g).matmul(shape_inverse), Mat3(self.dv_g).matmul(shape_inverse))
    }
}

/// What a pair's term reads of one of its particles. The row loop reads its own particle's once.
struct PairEnd {
    reference: Vec3,
    position: Vec3,
    velocity: Vec3,
}

impl PairEnd {
    #[inline(always)]
    fn of(i: usize, reference: &[Vec3], position: &[Vec3], velocity: &[Vec3]) -> PairEnd {
        PairEnd { reference: reference[i], position: position[i], velocity: velocity[i] }
    }
}

/// det F bounds outside which a particle is considered destroyed (LAMMPS SMD's DETF_MIN/MAX).
pub const DET_F_MIN: f64 = 0.2;
pub const DET_F_MAX: f64 = 2.0;

/// Whether a particle of this det F is still material: within the bounds (false for NaN).
pub fn admissible(det_f: f64) -> bool {
    (DET_F_MIN..=DET_F_MAX).contains(&det_f)
}

/// What pass 1 hands to pass 2 and the time-step control.
#[derive(Clone, Copy, Debug)]
pub struct StressState {
    pub deformation_gradient: Mat3,
    /// det F; NaN for a non-finite F, and at most 0 for a finite F without a polar decomposition.
    pub det_f: f64,
    /// P B: the first Piola-Kirchhoff stress premultiplied by the shape inverse.
    pub pk1_corrected: Mat3,
}

/// A particle past the det F bounds, deleted in this step (`Simulation::delete_unphysical_particles`):
/// its stress and its books keep their last admissible state, and it exerts no stress. The material
/// law's answer to a crushed particle (1.3 TPa at det F below 0.2) would book stress work that no force
/// ever does (docs/STABILITY.md, solver problem 6).
pub fn destroyed(f: Mat3, det_f: f64) -> StressState {
    StressState { deformation_gradient: f, det_f, pk1_corrected: Mat3::ZERO }
}

/// Advances one particle's stress over dt from its F and Ḟ. The internal energy grows by the stress
/// power J V0 sigma : d, integrated with the mid-step stress (exact for the linear law). F maps the
/// particle's reference configuration, of volume `reference_volume`, which a reference update
/// (docs/MODEL.md §1) resets; `dilation` is that volume over the initial one, so that the material
/// books its nominal stress per initial volume with J = dilation det F. `lanes` repeats this
/// operation for operation; change both.
/// Tied to `lanes::update_material_points` by the test
/// `kinematics::lanes::tests::each_lane_gets_the_bits_of_the_scalar_update`.
#[allow(clippy::too_many_arguments)] // one particle's inputs, each a different field
pub fn update_material_point(
    material: &Material,
    point: &mut MaterialPoint,
    f: Mat3,
    f_rate: Mat3,
    shape_inverse: &Mat3,
    reference_volume: f64,
    dilation: f64,
    band_width: f64,
    strength: f64,
    dt: f64,
) -> StressState {
    // A non-finite F means the state itself diverged (NaN); a finite F without a polar decomposition
    // is an inverted particle, reported through its det F (<= 0) so that it is deleted.
    let Some((rotation, _, f_inv)) = f.polar_decomposition_and_inverse() else {
        let det_f = if f.is_finite() { f.determinant().min(0.0) } else { f64::NAN };
        return destroyed(f, det_f);
    };
    let det_f = f.determinant();
    if !admissible(det_f) {
        return destroyed(f, det_f);
    }
    let velocity_gradient = f_rate.matmul(&f_inv);
    let rate = rotation.transpose().matmul(&velocity_gradient.symmetric_part()).matmul(&rotation);
    let old_stress = point.stress;
    material.update(point, &rate, dilation * det_f, dt, band_width, strength);
    point.internal_energy += dt * det_f * reference_volume * ((old_stress + point.stress) * 0.5).contract(&rate);
    let cauchy = rotation.matmul(&point.stress).matmul(&rotation.transpose());
    let pk1 = cauchy.matmul(&f_inv.transpose()) * det_f;
    StressState { deformation_gradient: f, det_f, pk1_corrected: pk1.matmul(shape_inverse) }
}
