//! Small fixed-size vectors and 3x3 matrices for the per-particle and per-pair algebra.
//! Plain arrays, no SIMD tricks: every operation has one fixed evaluation order, which keeps runs
//! bit-reproducible. Does not know about particles.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A 3-vector (components x, y, z).
pub type Vec3 = [f64; 3];

pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn scale(s: f64, a: Vec3) -> Vec3 {
    [s * a[0], s * a[1], s * a[2]]
}

pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

pub fn add_assign(a: &mut Vec3, b: Vec3) {
    a[0] += b[0];
    a[1] += b[1];
    a[2] += b[2];
}

/// The last Newton step of a converged polar decomposition is at most this large (entries of order 1).
pub(crate) const POLAR_CHANGE: f64 = 3e-8;

/// Newton iterations of the polar decomposition before it counts as failed.
pub(crate) const POLAR_ITERATIONS: usize = 30;

/// A 3x3 matrix, row-major: `m.0[row][col]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Mat3(pub [[f64; 3]; 3]);

impl Mat3 {
    pub const ZERO: Mat3 = Mat3([[0.0; 3]; 3]);
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    /// The dyadic product a ⊗ b, (a ⊗ b)_kl = a_k b_l.
    pub fn outer(a: Vec3, b: Vec3) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (k, row) in m.iter_mut().enumerate() {
            for (l, v) in row.iter_mut().enumerate() {
                *v = a[k] * b[l];
            }
        }
        Mat3(m)
    }

    pub fn diagonal(d: f64) -> Mat3 {
        Mat3([[d, 0.0, 0.0], [0.0, d, 0.0], [0.0, 0.0, d]])
    }

    pub fn transpose(&self) -> Mat3 {
        let a = &self.0;
        Mat3([[a[0][0], a[1][0], a[2][0]], [a[0][1], a[1][1], a[2][1]], [a[0][2], a[1][2], a[2][2]]])
    }

    pub fn trace(&self) -> f64 {
        self.0[0][0] + self.0[1][1] + self.0[2][2]
    }

    pub fn determinant(&self) -> f64 {
        let a = &self.0;
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    }

    /// The inverse by the adjugate, or `None` when the matrix is singular to working precision
    /// (|det| below 1e-14 of the product of the row norms).
    pub fn inverse(&self) -> Option<Mat3> {
        let a = &self.0;
        let det = self.determinant();
        // The product of the row norms as the root of the product of their squares: one square root
        // instead of three (an inverse is taken in every polar iteration of every particle).
        let row_scale = a.iter().map(|r| dot(*r, *r)).product::<f64>().sqrt();
        if !det.is_finite() || det.abs() <= 1e-14 * row_scale {
            return None;
        }
        let inv_det = 1.0 / det;
        let cofactor = |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
        Some(Mat3([
            [cofactor(1, 2, 1, 2) * inv_det, -cofactor(0, 2, 1, 2) * inv_det, cofactor(0, 1, 1, 2) * inv_det],
            [-cofactor(1, 2, 0, 2) * inv_det, cofactor(0, 2, 0, 2) * inv_det, -cofactor(0, 1, 0, 2) * inv_det],
            [cofactor(1, 2, 0, 1) * inv_det, -cofactor(0, 2, 0, 1) * inv_det, cofactor(0, 1, 0, 1) * inv_det],
        ]))
    }

    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let a = &self.0;
        [
            a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
            a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
            a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
        ]
    }

    pub fn matmul(&self, b: &Mat3) -> Mat3 {
        let (a, b) = (&self.0, &b.0);
        let mut m = [[0.0; 3]; 3];
        for (k, row) in m.iter_mut().enumerate() {
            for (l, v) in row.iter_mut().enumerate() {
                *v = a[k][0] * b[0][l] + a[k][1] * b[1][l] + a[k][2] * b[2][l];
            }
        }
        Mat3(m)
    }

    /// The double contraction A : B = Σ A_kl B_kl.
    pub fn contract(&self, b: &Mat3) -> f64 {
        let mut s = 0.0;
        for k in 0..3 {
            for l in 0..3 {
                s += self.0[k][l] * b.0[k][l];
            }
        }
        s
    }

    pub fn symmetric_part(&self) -> Mat3 {
        let t = self.transpose();
        (*self + t) * 0.5
    }

    /// The deviator A - tr(A)/3 I.
    pub fn deviator(&self) -> Mat3 {
        *self - Mat3::diagonal(self.trace() / 3.0)
    }

    /// The Frobenius norm sqrt(A : A).
    pub fn norm(&self) -> f64 {
        self.contract(self).sqrt()
    }

    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|v| v.is_finite())
    }

    /// Polar decomposition F = R U with R a proper rotation and U symmetric positive definite.
    /// Newton's iteration R <- (R + R^-T)/2 (Higham 1986), which converges quadratically from F for
    /// det F > 0. Returns `None` for det F <= 0 or when `POLAR_ITERATIONS` do not converge.
    pub fn polar_decomposition(&self) -> Option<(Mat3, Mat3)> {
        self.polar_decomposition_and_inverse().map(|(r, u, _)| (r, u))
    }

    /// The polar decomposition and the inverse of the matrix itself, which Newton's first iteration
    /// computes anyway: (R, U, F^-1). R is a Newton iterate at round-off from the limit.
    /// `kinematics::lanes` repeats this and `inverse` operation for operation; change both.
    pub fn polar_decomposition_and_inverse(&self) -> Option<(Mat3, Mat3, Mat3)> {
        if self.determinant() <= 0.0 || !self.is_finite() {
            return None;
        }
        let inverse = self.inverse()?;
        let mut r = *self;
        for iteration in 0..POLAR_ITERATIONS {
            let inv_t = if iteration == 0 { inverse } else { r.inverse()? }.transpose();
            let next = (r + inv_t) * 0.5;
            let step = next - r;
            let change_squared = step.contract(&step);
            r = next;
            // Quadratic convergence: the new iterate's error is of the order of change^2 / 2, so a
            // change of 3e-8 leaves it at round-off (5e-16 on entries of order 1). Waiting for the
            // change itself to reach round-off cost one more inverse a particle (7 % of pass 1).
            if change_squared <= POLAR_CHANGE * POLAR_CHANGE {
                let u = r.transpose().matmul(self);
                return Some((r, u.symmetric_part(), inverse));
            }
        }
        None
    }
}

/// Eigenvalues and unit eigenvectors (the columns of the returned matrix) of a symmetric matrix, by
/// cyclic Jacobi rotations: arithmetic and square roots only, so the result is bit-reproducible.
pub fn symmetric_eigen(m: &Mat3) -> ([f64; 3], Mat3) {
    let mut a = m.0;
    let mut v = Mat3::IDENTITY.0;
    let scale = m.norm();
    for _sweep in 0..12 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        // Converged when the off-diagonal part is at round-off of the whole matrix.
        if off <= (1e-15 * scale).powi(2) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // Rotation that zeroes a[p][q] (Golub & Van Loan, Alg. 8.4.1).
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            a[p] = [0, 1, 2].map(|k| c * row_p[k] - s * row_q[k]);
            a[q] = [0, 1, 2].map(|k| s * row_p[k] + c * row_q[k]);
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2]], Mat3(v))
}

/// The tensile part Σ_{λ>0} λ n ⊗ n of a symmetric matrix.
pub fn positive_part(m: &Mat3) -> Mat3 {
    let (values, vectors) = symmetric_eigen(m);
    let mut out = Mat3::ZERO;
    for (k, &lambda) in values.iter().enumerate() {
        if lambda > 0.0 {
            let n = [vectors.0[0][k], vectors.0[1][k], vectors.0[2][k]];
            out += Mat3::outer(n, n) * lambda;
        }
    }
    out
}

/// An upper bound of the largest eigenvalue of a symmetric matrix (Gershgorin), cheap enough to
/// skip the eigen decomposition where nothing can be in tension.
pub fn max_eigenvalue_bound(m: &Mat3) -> f64 {
    let a = &m.0;
    (0..3).map(|k| a[k][k] + (0..3).filter(|&l| l != k).map(|l| a[k][l].abs()).sum::<f64>()).fold(f64::MIN, f64::max)
}

impl Add for Mat3 {
    type Output = Mat3;
    fn add(self, b: Mat3) -> Mat3 {
        let mut m = self.0;
        for (row, brow) in m.iter_mut().zip(b.0.iter()) {
            for (v, bv) in row.iter_mut().zip(brow.iter()) {
                *v += bv;
            }
        }
        Mat3(m)
    }
}

impl AddAssign for Mat3 {
    fn add_assign(&mut self, b: Mat3) {
        *self = *self + b;
    }
}

// A - B entry by entry: the same bits as A + (-B) (IEEE 754 defines subtraction so; a NaN's sign
// aside, which nothing reads), which the compiler had built as a loop flipping sign bits in memory.
impl Sub for Mat3 {
    type Output = Mat3;
    fn sub(self, b: Mat3) -> Mat3 {
        let mut m = self.0;
        for (row, brow) in m.iter_mut().zip(b.0.iter()) {
            for (v, bv) in row.iter_mut().zip(brow.iter()) {
                *v -= bv;
            }
        }
        Mat3(m)
    }
}

impl Neg for Mat3 {
    type Output = Mat3;
    fn neg(self) -> Mat3 {
        Mat3(self.0.map(|row| row.map(|v| -v)))
    }
}

impl Mul<f64> for Mat3 {
    type Output = Mat3;
    fn mul(self, s: f64) -> Mat3 {
        let mut m = self.0;
        for v in m.iter_mut().flatten() {
            *v *= s;
        }
        Mat3(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        let a = Mat3([[2.0, 0.3, -0.1], [0.2, 1.5, 0.4], [-0.3, 0.1, 1.1]]);
        let i = a.matmul(&a.inverse().unwrap());
        // 1e-14: a handful of round-offs on entries of order 1.
        assert!((i - Mat3::IDENTITY).norm() < 1e-14);
        assert!(Mat3::ZERO.inverse().is_none());
    }

    /// The singular test is relative to the rows' size: a well-conditioned matrix inverts and one
    /// singular to round-off is refused at any scale the solver's matrices (F, the shape matrices,
    /// the polar iterates: entries of order 1) could reach, and far beyond. (The product of the
    /// squared row norms leaves the f64 range for row norms beyond about 1e51 or below 1e-51.)
    #[test]
    fn the_singular_test_does_not_depend_on_the_scale() {
        let good = Mat3([[2.0, 0.3, -0.1], [0.2, 1.5, 0.4], [-0.3, 0.1, 1.1]]);
        // Rows in arithmetic progression: determinant zero, up to the rounding of the scaled entries.
        let flat = Mat3([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
        for e in [-40, -20, -3, 0, 3, 20, 40] {
            let s = 10f64.powi(e);
            assert!((good * s).inverse().is_some(), "scale {s:e}");
            assert!((flat * s).inverse().is_none(), "scale {s:e}");
        }
    }

    #[test]
    fn symmetric_eigen_diagonalises() {
        let m = Mat3([[4.0, 1.0, -2.0], [1.0, 2.0, 0.5], [-2.0, 0.5, -3.0]]);
        let (values, v) = symmetric_eigen(&m);
        let d = v.transpose().matmul(&m).matmul(&v);
        // Round-off of a few rotations on entries of order 5.
        assert!((d - Mat3([[values[0], 0.0, 0.0], [0.0, values[1], 0.0], [0.0, 0.0, values[2]]])).norm() < 1e-13);
        assert!((v.transpose().matmul(&v) - Mat3::IDENTITY).norm() < 1e-14);
        assert!((values.iter().sum::<f64>() - m.trace()).abs() < 1e-13);
        let plus = positive_part(&m);
        let (plus_values, _) = symmetric_eigen(&plus);
        assert!(plus_values.iter().all(|&l| l > -1e-13));
        assert!(max_eigenvalue_bound(&m) >= values.iter().copied().fold(f64::MIN, f64::max));
    }

    #[test]
    fn polar_decomposition_recovers_rotation_and_stretch() {
        let angle: f64 = 0.7;
        let (s, c) = angle.sin_cos();
        let rot = Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]);
        let stretch = Mat3([[1.3, 0.1, 0.0], [0.1, 0.8, 0.05], [0.0, 0.05, 1.1]]);
        let f = rot.matmul(&stretch);
        let (r, u) = f.polar_decomposition().unwrap();
        // 1e-12: Newton's iteration stops at round-off; entries are of order 1.
        assert!((r - rot).norm() < 1e-12);
        assert!((u - stretch).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!(Mat3::diagonal(-1.0).polar_decomposition().is_none());
    }

    /// The early stop returns a fixed point of Newton's iteration to round-off: another step moves R
    /// by no more than a few units in the last place of its entries (4e-15), and R stays orthogonal,
    /// for principal stretches from 0.59 to 1.68 about varied axes and for the small strains of an
    /// elastic step.
    #[test]
    fn the_polar_rotation_is_a_newton_fixed_point_to_round_off() {
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let t = k as f64;
            let rotation = |a: f64, b: f64| {
                let (sa, ca) = a.sin_cos();
                let (sb, cb) = b.sin_cos();
                Mat3([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]]).matmul(&Mat3([
                    [1.0, 0.0, 0.0],
                    [0.0, cb, -sb],
                    [0.0, sb, cb],
                ]))
            };
            let (q, r0) = (rotation(0.37 * t, 1.1 * t), rotation(2.3 * t, 0.61 * t));
            // Principal stretches 2^(+-0.75) = 0.59-1.68 for the first half, within 1e-4 of 1 for the second.
            let range = if k < 100 { 0.75 } else { 1e-4 };
            let s = [0, 1, 2].map(|a| (range * (1.7 * t + 2.1 * a as f64).sin()).exp2());
            let principal = Mat3([[s[0], 0.0, 0.0], [0.0, s[1], 0.0], [0.0, 0.0, s[2]]]);
            let stretch = q.matmul(&principal).matmul(&q.transpose());
            let f = r0.matmul(&stretch);
            let (r, u) = f.polar_decomposition().unwrap();
            let next = (r + r.inverse().unwrap().transpose()) * 0.5;
            worst = worst.max((next - r).norm());
            assert!((r.transpose().matmul(&r) - Mat3::IDENTITY).norm() < 1e-14, "case {k}");
            assert!((r.matmul(&u) - f).norm() < 1e-13, "case {k}");
        }
        assert!(worst < 4e-15, "another Newton step moves R by {worst:e}");
    }
}
