//! SPH smoothing kernels in 3-D: value W(r) and radial derivative dW/dr for a support radius H = 2h.
//! Does not know about particles or neighbour lists; the solver evaluates a kernel once per
//! reference pair.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which kernel weights the SPH sums.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Cubic B-spline (M4), support 2h: the LS-DYNA default that the paper's kappa = 1.2 refers to.
    #[default]
    CubicSpline,
    /// Wendland C2, support 2h: smoother, no pairing instability.
    WendlandC2,
}

/// A kernel with its smoothing length h (m); the support radius is 2h.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub kind: KernelKind,
    /// Smoothing length h (m).
    pub h: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: f64) -> Self {
        Kernel { kind, h }
    }

    /// Support radius H = 2h (m): W(r) = 0 for r >= H.
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// W(r) (1/m^3) and dW/dr (1/m^4) at distance r >= 0.
    pub fn value_and_derivative(&self, r: f64) -> (f64, f64) {
        let h = self.h;
        match self.kind {
            KernelKind::CubicSpline => {
                // Monaghan & Lattanzio (1985), 3-D normalisation 1/(pi h^3).
                let sigma = 1.0 / (PI * h * h * h);
                let q = r / h;
                if q < 1.0 {
                    let w = sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
                    let dw = sigma / h * (-3.0 * q + 2.25 * q * q);
                    (w, dw)
                } else if q < 2.0 {
                    let t = 2.0 - q;
                    (sigma * 0.25 * t * t * t, -sigma / h * 0.75 * t * t)
                } else {
                    (0.0, 0.0)
                }
            }
            KernelKind::WendlandC2 => {
                // Wendland (1995) C2 in 3-D, s = r/H: 21/(2 pi H^3) (1-s)^4 (1+4s).
                let support = 2.0 * h;
                let s = r / support;
                if s < 1.0 {
                    let sigma = 21.0 / (2.0 * PI * support * support * support);
                    let t = 1.0 - s;
                    let w = sigma * t * t * t * t * (1.0 + 4.0 * s);
                    let dw = -sigma / support * 20.0 * s * t * t * t;
                    (w, dw)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }
}
