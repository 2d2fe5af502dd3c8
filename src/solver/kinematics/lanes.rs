//! `update_material_point` four particles at a time: the polar decomposition, the unrotated rate of
//! deformation, the stress power and P B in vector lanes, the material law lane by lane. Each lane
//! does the operations of the scalar function in its order (no fused multiply-add), so each particle
//! gets that function's bits whatever its neighbours in the group. The polar iteration runs until
//! every lane has converged; a converged lane keeps its iterate while the others go on. A lane whose
//! decomposition fails (an inverted, singular or diverged particle, or no convergence in
//! `POLAR_ITERATIONS`) is left to the scalar function, which reports it. A change to one of the two
//! codes must go into both; `each_lane_gets_the_bits_of_the_scalar_update` compares them.

use super::{GradientSums, StressState, admissible, destroyed, update_material_point};
use crate::solver::material::{Material, MaterialPoint};
/// Particles in a group: as many as a tile has lanes, four f64 to an AVX2 register.
use crate::solver::simd::LANES;
#[cfg(target_arch = "x86_64")]
use crate::solver::simd::avx2_available;
use crate::solver::simd::{Lane, minus, plus, times};
use crate::solver::tensor::{Mat3, POLAR_CHANGE, POLAR_ITERATIONS};

type Mask = [bool; LANES];

/// One particle's inputs to `update_material_point`.
#[derive(Clone, Copy, Debug)]
pub struct PointInputs<'a> {
    /// F and Ḟ before the shape inverse.
    pub sums: GradientSums,
    pub shape_inverse: &'a Mat3,
    pub reference_volume: f64,
    /// The reference volume over the initial one (`update_material_point`).
    pub dilation: f64,
    pub band_width: f64,
    pub strength: f64,
}

/// `GradientSums::deformation_gradient` and `update_material_point` for each particle of a group
/// that has inputs (at most LANES); the others are left alone and get `None`.
/// Tied to `kinematics::update_material_point` by the test
/// `kinematics::lanes::tests::each_lane_gets_the_bits_of_the_scalar_update`.
pub fn update_material_points(
    material: &Material,
    points: &mut [MaterialPoint],
    inputs: &[Option<PointInputs>],
    dt: f64,
) -> [Option<StressState>; LANES] {
    assert!(points.len() == inputs.len() && inputs.len() <= LANES, "a group is one input a point, at most {LANES}");
    if inputs.iter().all(Option::is_none) {
        return [None; LANES];
    }
    #[cfg(target_arch = "x86_64")]
    if avx2_available() {
        // SAFETY: AVX2 was found on this CPU.
        return unsafe { update_avx2(material, points, inputs, dt) };
    }
    update(material, points, inputs, dt)
}

/// The same code built for AVX2: four lanes a register instead of two, the same operations and bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn update_avx2(
    material: &Material,
    points: &mut [MaterialPoint],
    inputs: &[Option<PointInputs>],
    dt: f64,
) -> [Option<StressState>; LANES] {
    update(material, points, inputs, dt)
}

#[inline(always)]
fn update(
    material: &Material,
    points: &mut [MaterialPoint],
    inputs: &[Option<PointInputs>],
    dt: f64,
) -> [Option<StressState>; LANES] {
    // Empty lanes hold B = I and zero sums (F = I, Ḟ = 0), whose arithmetic is harmless; they never
    // iterate.
    let lane_input = |l: usize| inputs.get(l).and_then(Option::as_ref);
    // F and Ḟ as `GradientSums::deformation_gradient` forms them.
    let shape_inverse = LaneMat3::of(|l| lane_input(l).map_or(Mat3::IDENTITY, |p| *p.shape_inverse));
    let du_g = LaneMat3::of(|l| lane_input(l).map_or(Mat3::ZERO, |p| Mat3(p.sums.du_g)));
    let dv_g = LaneMat3::of(|l| lane_input(l).map_or(Mat3::ZERO, |p| Mat3(p.sums.dv_g)));
    let f = LaneMat3::of(|_| Mat3::IDENTITY).add(&du_g.matmul(&shape_inverse));
    let f_rate = dv_g.matmul(&shape_inverse);
    let present: Mask = std::array::from_fn(|l| lane_input(l).is_some());

    let polar = Polar::of(&f, present);
    let velocity_gradient = f_rate.matmul(&polar.inverse);
    let rate = polar.rotation.transpose().matmul(&velocity_gradient.symmetric_part()).matmul(&polar.rotation);

    let mut out = [None; LANES];
    let mut old_stress = [Mat3::ZERO; LANES];
    let mut new_stress = [Mat3::ZERO; LANES];
    for (l, (point, input)) in points.iter_mut().zip(inputs).enumerate() {
        let Some(p) = input else { continue };
        if !polar.converged[l] {
            out[l] = Some(update_material_point(
                material,
                point,
                f.lane(l),
                f_rate.lane(l),
                p.shape_inverse,
                p.reference_volume,
                p.dilation,
                p.band_width,
                p.strength,
                dt,
            ));
            continue;
        }
        if !admissible(polar.det[l]) {
            out[l] = Some(destroyed(f.lane(l), polar.det[l]));
            continue;
        }
        old_stress[l] = point.stress;
        material.update(point, &rate.lane(l), p.dilation * polar.det[l], dt, p.band_width, p.strength);
        new_stress[l] = point.stress;
    }

    // The stress power and P B, as `update_material_point` forms them.
    let (old_stress, new_stress) = (LaneMat3::of(|l| old_stress[l]), LaneMat3::of(|l| new_stress[l]));
    let volume: Lane = std::array::from_fn(|l| lane_input(l).map_or(0.0, |p| p.reference_volume));
    let power = times(
        times(times([dt; LANES], polar.det), volume),
        old_stress.add(&new_stress).times_scalar(0.5).contract(&rate),
    );
    let cauchy = polar.rotation.matmul(&new_stress).matmul(&polar.rotation.transpose());
    let pk1 = cauchy.matmul(&polar.inverse.transpose()).times(polar.det);
    let pk1_corrected = pk1.matmul(&shape_inverse);
    for (l, (point, input)) in points.iter_mut().zip(inputs).enumerate() {
        if input.is_some() && polar.converged[l] && out[l].is_none() {
            point.internal_energy += power[l];
            out[l] = Some(StressState {
                deformation_gradient: f.lane(l),
                det_f: polar.det[l],
                pk1_corrected: pk1_corrected.lane(l),
            });
        }
    }
    out
}

/// The polar decompositions F = R U of a group and F's inverses, as `Mat3::polar_decomposition_and_inverse`.
struct Polar {
    rotation: LaneMat3,
    inverse: LaneMat3,
    det: Lane,
    /// The lanes whose decomposition succeeded; the others' values are meaningless.
    converged: Mask,
}

impl Polar {
    #[inline(always)]
    fn of(f: &LaneMat3, present: Mask) -> Polar {
        let det = f.determinant();
        let finite = f.is_finite();
        let (inverse, regular) = f.inverse_with(det);
        // The tests of `polar_decomposition_and_inverse`: F finite and regular, det F > 0.
        let mut running: Mask = std::array::from_fn(|l| present[l] && finite[l] && regular[l] && det[l] > 0.0);
        let mut converged = [false; LANES];
        let mut r = *f;
        for iteration in 0..POLAR_ITERATIONS {
            if !running.iter().any(|&r| r) {
                break;
            }
            let (inv, regular) =
                if iteration == 0 { (inverse, [true; LANES]) } else { r.inverse_with(r.determinant()) };
            let next = r.add(&inv.transpose()).times_scalar(0.5);
            let step = next.sub(&r);
            let change_squared = step.contract(&step);
            for l in 0..LANES {
                running[l] &= regular[l];
            }
            r = LaneMat3::select(running, &next, &r);
            for l in 0..LANES {
                let done = running[l] && change_squared[l] <= POLAR_CHANGE * POLAR_CHANGE;
                converged[l] |= done;
                running[l] &= !done;
            }
        }
        Polar { rotation: r, inverse, det, converged }
    }
}

/// A 3x3 matrix a lane: `m.0[row][col][lane]`. Each operation is `Mat3`'s, lane by lane.
#[derive(Clone, Copy, Debug)]
struct LaneMat3([[Lane; 3]; 3]);

impl LaneMat3 {
    #[inline(always)]
    fn of(m: impl Fn(usize) -> Mat3) -> LaneMat3 {
        let mut out = [[[0.0; LANES]; 3]; 3];
        for l in 0..LANES {
            let m = m(l).0;
            for (row, m_row) in out.iter_mut().zip(m) {
                for (v, m) in row.iter_mut().zip(m_row) {
                    v[l] = m;
                }
            }
        }
        LaneMat3(out)
    }

    #[inline(always)]
    fn lane(&self, l: usize) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (row, lanes) in m.iter_mut().zip(&self.0) {
            for (v, lane) in row.iter_mut().zip(lanes) {
                *v = lane[l];
            }
        }
        Mat3(m)
    }

    #[inline(always)]
    fn map2(&self, b: &LaneMat3, op: impl Fn(Lane, Lane) -> Lane) -> LaneMat3 {
        let mut m = self.0;
        for (row, b_row) in m.iter_mut().zip(&b.0) {
            for (v, b) in row.iter_mut().zip(b_row) {
                *v = op(*v, *b);
            }
        }
        LaneMat3(m)
    }

    #[inline(always)]
    fn add(&self, b: &LaneMat3) -> LaneMat3 {
        self.map2(b, plus)
    }

    #[inline(always)]
    fn sub(&self, b: &LaneMat3) -> LaneMat3 {
        self.map2(b, minus)
    }

    #[inline(always)]
    fn times(&self, s: Lane) -> LaneMat3 {
        let mut m = self.0;
        for v in m.iter_mut().flatten() {
            *v = times(*v, s);
        }
        LaneMat3(m)
    }

    #[inline(always)]
    fn times_scalar(&self, s: f64) -> LaneMat3 {
        self.times([s; LANES])
    }

    #[inline(always)]
    fn transpose(&self) -> LaneMat3 {
        let a = &self.0;
        LaneMat3([[a[0][0], a[1][0], a[2][0]], [a[0][1], a[1][1], a[2][1]], [a[0][2], a[1][2], a[2][2]]])
    }

    #[inline(always)]
    fn symmetric_part(&self) -> LaneMat3 {
        self.add(&self.transpose()).times_scalar(0.5)
    }

    #[inline(always)]
    fn matmul(&self, b: &LaneMat3) -> LaneMat3 {
        let (a, b) = (&self.0, &b.0);
        let mut m = [[[0.0; LANES]; 3]; 3];
        for (k, row) in m.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = plus(plus(times(a[k][0], b[0][c]), times(a[k][1], b[1][c])), times(a[k][2], b[2][c]));
            }
        }
        LaneMat3(m)
    }

    /// A : B, summed from 0 in row order as `Mat3::contract`.
    #[inline(always)]
    fn contract(&self, b: &LaneMat3) -> Lane {
        let mut s = [0.0; LANES];
        for k in 0..3 {
            for c in 0..3 {
                s = plus(s, times(self.0[k][c], b.0[k][c]));
            }
        }
        s
    }

    #[inline(always)]
    fn determinant(&self) -> Lane {
        let a = &self.0;
        let minor = |r0: usize, r1: usize, c0: usize, c1: usize| {
            minus(times(a[r0][c0], a[r1][c1]), times(a[r0][c1], a[r1][c0]))
        };
        plus(
            minus(times(a[0][0], minor(1, 2, 1, 2)), times(a[0][1], minor(1, 2, 0, 2))),
            times(a[0][2], minor(1, 2, 0, 1)),
        )
    }

    #[inline(always)]
    fn is_finite(&self) -> Mask {
        std::array::from_fn(|l| self.0.iter().flatten().all(|v| v[l].is_finite()))
    }

    /// `Mat3::inverse` given the determinant: the inverse, and whether the lane is regular (where
    /// it is not, its inverse is meaningless).
    #[inline(always)]
    fn inverse_with(&self, det: Lane) -> (LaneMat3, Mask) {
        let a = &self.0;
        let row_square =
            |r: usize| plus(plus(times(a[r][0], a[r][0]), times(a[r][1], a[r][1])), times(a[r][2], a[r][2]));
        let row_scale = times(times(row_square(0), row_square(1)), row_square(2)).map(f64::sqrt);
        let singular: Mask = std::array::from_fn(|l| !det[l].is_finite() || det[l].abs() <= 1e-14 * row_scale[l]);
        let regular = singular.map(|s| !s);
        let inv_det = det.map(|d| 1.0 / d);
        let cofactor = |r0: usize, r1: usize, c0: usize, c1: usize| {
            times(minus(times(a[r0][c0], a[r1][c1]), times(a[r0][c1], a[r1][c0])), inv_det)
        };
        let negated = |r0: usize, r1: usize, c0: usize, c1: usize| {
            times(minus(times(a[r0][c0], a[r1][c1]), times(a[r0][c1], a[r1][c0])).map(|v| -v), inv_det)
        };
        let inverse = LaneMat3([
            [cofactor(1, 2, 1, 2), negated(0, 2, 1, 2), cofactor(0, 1, 1, 2)],
            [negated(1, 2, 0, 2), cofactor(0, 2, 0, 2), negated(0, 1, 0, 2)],
            [cofactor(1, 2, 0, 1), negated(0, 2, 0, 1), cofactor(0, 1, 0, 1)],
        ]);
        (inverse, regular)
    }

    /// Lane by lane `a` where `take`, else `b`.
    #[inline(always)]
    fn select(take: Mask, a: &LaneMat3, b: &LaneMat3) -> LaneMat3 {
        a.map2(b, |x, y| std::array::from_fn(|l| if take[l] { x[l] } else { y[l] }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::path::Path;

    /// The paper's concrete (Tab. 1) with rate effects on, so that every branch of the law is open.
    fn concrete() -> Material {
        let text = "
            [block]
            size_m = [0.01, 0.01, 0.01]
            spacing_m = 0.005
            [material]
            density_kg_m3 = 2207.0
            bulk_modulus_pa = 14.15e9
            shear_modulus_pa = 12.92e9
            [material.concrete]
            compressive_strength_pa = 43.1e6
            fracture_energy_j_m2 = 83.25
            rate_effects = true
            [numerics]
            end_time_s = 1e-5
        ";
        Scene::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}")).material
    }

    const DT: f64 = 2e-7;

    /// A particle's inputs and state. Most are near the identity, with strains of up to 2 % and
    /// rates of up to 2e4/s, enough to crack, crush and yield; six of every nine are hard cases: a
    /// large rotation with large stretches (many polar iterations, next to lanes that need two),
    /// an inverted, a singular, a collapsed (about 0) and a diverged F, and one whose stretches of
    /// 1e12 and 1e-6 take more than `POLAR_ITERATIONS`.
    fn particle(rng: &mut ChaCha8Rng, k: usize) -> (GradientSums, Mat3, MaterialPoint) {
        let mut uniform = |scale: f64| scale * (2.0 * rng.random::<f64>() - 1.0);
        let shape_inverse = Mat3(std::array::from_fn(|a| std::array::from_fn(|b| f64::from(a == b) + uniform(0.2))));
        let shape_inverse = Mat3(shape_inverse.0.map(|row| row.map(|v| v * 1e3)));
        let b_inverse = shape_inverse.inverse().expect("a regular shape matrix");
        // The sums that give F = I + H: H B^-1 before B.
        let strain = Mat3(std::array::from_fn(|_| std::array::from_fn(|_| uniform(0.02))));
        let mut f = Mat3::IDENTITY + strain;
        match k % 9 {
            1 => {
                let (c, s) = (2.5f64.cos(), 2.5f64.sin());
                f = Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).matmul(&Mat3([
                    [3.0, 0.4, 0.0],
                    [0.0, 0.5, 0.2],
                    [0.1, 0.0, 1.2],
                ]));
            }
            2 => f.0[0] = f.0[0].map(|v| -v),
            // Crushed past the det F bound (det F 0.18) with a polar decomposition that converges.
            7 => f = Mat3([[0.6, 0.05, 0.0], [0.0, 0.6, 0.0], [0.0, 0.0, 0.5]]),
            3 => f = Mat3([[1.0, 1.0, 0.0], [1.0, 1.0 + 1e-15, 0.0], [0.0, 0.0, 1.0]]),
            4 => f = Mat3::ZERO,
            5 => f.0[1][2] = f64::NAN,
            6 => {
                let (c, s) = (0.7f64.cos(), 0.7f64.sin());
                f = Mat3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]).matmul(&Mat3([
                    [1e12, 0.0, 0.0],
                    [0.0, 1e-6, 0.0],
                    [0.0, 0.0, 1e6],
                ]));
            }
            _ => {}
        }
        let rate = Mat3(std::array::from_fn(|_| std::array::from_fn(|_| uniform(2e4))));
        let sums = GradientSums { du_g: (f - Mat3::IDENTITY).matmul(&b_inverse).0, dv_g: rate.matmul(&b_inverse).0 };
        let mut point = MaterialPoint::default();
        if k % 4 == 3 {
            point.stress = Mat3(std::array::from_fn(|_| std::array::from_fn(|_| uniform(3e7))));
            point.effective_stress = point.stress;
            point.shear_damage = uniform(0.5).abs();
            point.tensile_damage = uniform(0.5).abs();
            point.tensile_history = 1e-3;
            point.max_compression = uniform(0.02).abs();
        }
        (sums, shape_inverse, point)
    }

    /// Every particle of every group, lanes against `update_material_point`, as Debug text: the
    /// shortest round-trip form of each f64, so that equal text is equal bits (a NaN's sign and
    /// payload aside).
    #[test]
    fn each_lane_gets_the_bits_of_the_scalar_update() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let concrete = concrete();
        let elastic = Material::LinearElastic(concrete.elastic());
        let particles: Vec<_> = (0..4 * 90).map(|k| particle(&mut rng, k)).collect();
        if !crate::solver::simd::avx2_available() {
            // In CI (AVX2 machines) the AVX2 build must be among those compared.
            assert!(std::env::var("CI").is_err(), "no AVX2 on this CI machine: the AVX2 build is not compared");
            eprintln!("no AVX2 here: only the plain build is compared (CI requires AVX2)");
        }
        let (mut yielded, mut cracked, mut failed, mut unconverged, mut crushed) = (0, 0, 0, 0, 0);
        for material in [&concrete, &elastic] {
            // Groups of 4, 3 and 1, one of them with an empty lane in the middle.
            for (g, group) in particles.chunks(4).enumerate() {
                let size = [4, 3, 1][g % 3];
                let group = &group[..size];
                let inputs: Vec<Option<PointInputs>> = group
                    .iter()
                    .enumerate()
                    .map(|(l, (sums, b, _))| {
                        (g % 5 != 0 || l != 1).then_some(PointInputs {
                            sums: *sums,
                            shape_inverse: b,
                            reference_volume: 1.25e-7,
                            // An updated reference (a dilated one) in some groups.
                            dilation: [1.0, 0.93][g % 2],
                            band_width: 5e-3,
                            strength: [1.0, 0.8][g % 2],
                        })
                    })
                    .collect();
                let mut points: Vec<MaterialPoint> = group.iter().map(|p| p.2).collect();
                let mut scalar_points = points.clone();
                let mut plain_points = points.clone();
                let states = update_material_points(material, &mut points, &inputs, DT);
                let plain = update(material, &mut plain_points, &inputs, DT);
                for (l, input) in inputs.iter().enumerate() {
                    let expected = input.map(|p| {
                        let (f, f_rate) = p.sums.deformation_gradient(p.shape_inverse);
                        update_material_point(
                            material,
                            &mut scalar_points[l],
                            f,
                            f_rate,
                            p.shape_inverse,
                            p.reference_volume,
                            p.dilation,
                            p.band_width,
                            p.strength,
                            DT,
                        )
                    });
                    let context = format!("group {g}, lane {l}");
                    assert_eq!(format!("{:?}", states[l]), format!("{expected:?}"), "{context}");
                    assert_eq!(format!("{:?}", points[l]), format!("{:?}", scalar_points[l]), "{context}");
                    assert_eq!(format!("{:?}", plain[l]), format!("{expected:?}"), "{context}: plain build");
                    assert_eq!(
                        format!("{:?}", plain_points[l]),
                        format!("{:?}", scalar_points[l]),
                        "{context}: plain build"
                    );
                    let before = &group[l].2;
                    yielded += usize::from(points[l].plastic_strain > before.plastic_strain);
                    cracked += usize::from(points[l].tensile_damage > before.tensile_damage);
                    failed += usize::from(expected.is_some_and(|s| s.det_f.is_nan() || s.det_f <= 0.0));
                    crushed += usize::from(
                        expected.is_some_and(|s| s.det_f > 0.0 && s.det_f < crate::solver::kinematics::DET_F_MIN),
                    );
                    let f = input.map(|p| p.sums.deformation_gradient(p.shape_inverse).0);
                    unconverged += usize::from(f.is_some_and(|f| {
                        f.determinant() > 0.0 && f.inverse().is_some() && f.polar_decomposition().is_none()
                    }));
                }
                assert!(states[size..].iter().all(Option::is_none), "group {g}: no state past the group");
            }
        }
        // The cases reach every branch: yield, crack, a failed decomposition, the iteration limit and
        // a particle crushed past the det F bound.
        let counts = format!(
            "yielded {yielded}, cracked {cracked}, failed {failed}, unconverged {unconverged}, crushed {crushed}"
        );
        eprintln!("{counts}");
        assert!(yielded > 10 && cracked > 10 && failed > 40 && unconverged > 5 && crushed > 10, "{counts}");
    }
}
