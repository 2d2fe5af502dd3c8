//! Kernel invariants: unit integral, compact support, derivative consistent with the value.

use heterosph::solver::{Kernel, KernelKind};
use std::f64::consts::PI;

const KINDS: [KernelKind; 2] = [KernelKind::CubicSpline, KernelKind::WendlandC2];
const SMOOTHING_LENGTHS: [f64; 3] = [1e-3, 6e-3, 0.7];

/// ∫ 4 pi r^2 W(r) dr over [0, H] by composite Simpson on each polynomial piece.
fn radial_integral(kernel: &Kernel) -> f64 {
    let h = kernel.h;
    let breaks = match kernel.kind {
        KernelKind::CubicSpline => vec![0.0, h, 2.0 * h],
        KernelKind::WendlandC2 => vec![0.0, 2.0 * h],
    };
    let f = |r: f64| 4.0 * PI * r * r * kernel.value_and_derivative(r).0;
    let intervals = 2000;
    breaks
        .windows(2)
        .map(|w| {
            let step = (w[1] - w[0]) / intervals as f64;
            let inner: f64 =
                (1..intervals).map(|k| f(w[0] + k as f64 * step) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
            step / 3.0 * (f(w[0]) + inner + f(w[1]))
        })
        .sum()
}

#[test]
fn kernels_integrate_to_one() {
    for kind in KINDS {
        for h in SMOOTHING_LENGTHS {
            let integral = radial_integral(&Kernel::new(kind, h));
            // Simpson's error on these degree <= 7 polynomial pieces is ~1e-13 with 2000 intervals, so
            // 1e-6 (the bound) tests the normalisation constant, not the quadrature.
            assert!((integral - 1.0).abs() < 1e-6, "{kind:?} h = {h}: integral {integral}");
        }
    }
}

#[test]
fn kernels_have_compact_support() {
    for kind in KINDS {
        for h in SMOOTHING_LENGTHS {
            let kernel = Kernel::new(kind, h);
            let support = kernel.support();
            assert_eq!(support, 2.0 * h);
            for r in [support, support * (1.0 + 1e-12), 1.5 * support, 10.0 * support] {
                assert_eq!(kernel.value_and_derivative(r), (0.0, 0.0), "{kind:?} at r = {r}");
            }
            for k in 0..100 {
                let r = support * k as f64 / 100.0;
                let (w, dw) = kernel.value_and_derivative(r);
                assert!(w > 0.0, "{kind:?}: W({r}) = {w} must be positive inside the support");
                assert!(dw <= 0.0, "{kind:?}: W is monotone, dW/dr({r}) = {dw}");
            }
        }
    }
}

#[test]
fn kernel_derivative_matches_central_difference() {
    for kind in KINDS {
        for h in SMOOTHING_LENGTHS {
            let kernel = Kernel::new(kind, h);
            let support = kernel.support();
            let peak =
                (0..1000).map(|k| kernel.value_and_derivative(support * k as f64 / 1000.0).1.abs()).fold(0.0, f64::max);
            let eps = 1e-6 * support;
            for k in 1..200 {
                let r = support * k as f64 / 200.0;
                let fd =
                    (kernel.value_and_derivative(r + eps).0 - kernel.value_and_derivative(r - eps).0) / (2.0 * eps);
                let dw = kernel.value_and_derivative(r).1;
                // Truncation error eps^2 W''' / 6 ~ 1e-13 and round-off 1e-16 W / eps ~ 1e-10 of the
                // peak slope; 1e-7 leaves room for both and still catches a wrong factor or sign.
                assert!((dw - fd).abs() < 1e-7 * peak, "{kind:?} h = {h} r = {r}: {dw} vs {fd}");
            }
        }
    }
}
