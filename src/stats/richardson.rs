//! Richardson extrapolation (Roache 1998; the grid convergence index procedure of Celik et al. 2008,
//! J. Fluids Eng. 130, 078001, for spacing ratios that differ): from a quantity computed at three
//! spacings, its observed order of convergence p and its estimated value at zero spacing. Only where
//! the three values converge monotonically; otherwise the reason why not, since an extrapolation of
//! oscillating or diverging values means nothing.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Richardson {
    /// The spacing ratio of the two finest, h2/h1.
    pub ratio: f64,
    /// Observed order p.
    pub order: f64,
    /// The value at zero spacing, f1 + (f1 - f2) / (r^p - 1), r = h2/h1.
    pub extrapolated: f64,
}

/// The fixed-point iteration for p stops when a step changes it by less than this.
const ORDER_TOLERANCE: f64 = 1e-12;
const MAX_ITERATIONS: usize = 200;

/// `points` are (spacing, value), finest first. The differences e21 = f2 - f1 and e32 = f3 - f2 must
/// have one sign and give a positive order. With ratios r21 = h2/h1 and r32 = h3/h2, p
/// solves |e32 / e21| = r21^p (r32^p - 1) / (r21^p - 1) (f = f0 + C h^p), by Celik's iteration
/// p = ln(|e32 / e21| (r21^p - 1) / (r32^p - 1)) / ln r21.
pub fn extrapolate(points: [(f64, f64); 3]) -> Result<Richardson, String> {
    let [(h1, f1), (h2, f2), (h3, f3)] = points;
    if !(points.iter().all(|(h, f)| h.is_finite() && *h > 0.0 && f.is_finite()) && h1 < h2 && h2 < h3) {
        return Err(format!("needs three finite values at growing spacings; got {points:?}"));
    }
    let (ratio, r32) = (h2 / h1, h3 / h2);
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e21 == 0.0 {
        return Err("the two finest values are equal: no order to observe".into());
    }
    if e21.signum() != e32.signum() {
        return Err(format!("not monotone (f2 - f1 = {e21:.4}, f3 - f2 = {e32:.4})"));
    }
    let step = |p: f64| ((e32 / e21) * (ratio.powf(p) - 1.0) / (r32.powf(p) - 1.0)).ln() / ratio.ln();
    let not_converging = || format!("not converging (f2 - f1 = {e21:.4}, f3 - f2 = {e32:.4})");
    // From p = 1; with equal ratios the first step is the answer.
    let mut order = 1.0;
    for _ in 0..MAX_ITERATIONS {
        let next = step(order);
        // A non-positive order: the differences do not shrink as fast as the spacings.
        if !(next.is_finite() && next > 0.0) {
            return Err(not_converging());
        }
        if (next - order).abs() < ORDER_TOLERANCE {
            return Ok(Richardson { ratio, order: next, extrapolated: f1 - e21 / (ratio.powf(next) - 1.0) });
        }
        order = next;
    }
    Err(format!("the order iteration did not settle in {MAX_ITERATIONS} steps (p = {order:.4})"))
}

/// Celik et al.'s (2008) safety factor on the grid convergence index for three or more grids.
pub const SAFETY_FACTOR: f64 = 1.25;

/// The grid convergence index of the finest value f1, as an absolute uncertainty of `r`'s value at
/// zero spacing: F_s |f2 - f1| / (r21^p - 1) (Celik et al. 2008, step 5, times |f1|).
pub fn uncertainty(r: &Richardson, f1: f64, f2: f64) -> f64 {
    SAFETY_FACTOR * (f2 - f1).abs() / (r.ratio.powf(r.order) - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_power_law_gives_its_order_and_limit_back() {
        // f = 3 + 0.7 h^1.6 exactly: p and f(0) come back to round-off (1e-10 covers the powf and ln).
        let f = |h: f64| 3.0 + 0.7 * h.powf(1.6);
        let hs = [0.25, 0.25 * 2f64.sqrt(), 0.5];
        let r = extrapolate(hs.map(|h| (h, f(h)))).unwrap();
        assert!((r.order - 1.6).abs() < 1e-10, "{r:?}");
        assert!((r.extrapolated - 3.0).abs() < 1e-10, "{r:?}");
        assert!((r.ratio - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn unequal_spacing_ratios_give_the_order_and_limit_back_too() {
        // The spacings of the paper study, 2.5, 25/7 and 5 mm (ratios 1.43 and 1.4), on
        // f = 480 - 30 h^1.3 (h in cm): the iteration recovers p and f(0) to round-off.
        let f = |h: f64| 480.0 - 30.0 * h.powf(1.3);
        let r = extrapolate([0.25, 2.5 / 7.0, 0.5].map(|h| (h, f(h)))).unwrap();
        assert!((r.order - 1.3).abs() < 1e-9, "{r:?}");
        assert!((r.extrapolated - 480.0).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn the_uncertainty_band_of_a_power_law_holds_its_limit_with_the_safety_factor_to_spare() {
        // f = 3 + 0.7 h^1.6: the finest value's error against the limit is exactly the estimate
        // |f2 - f1| / (r^p - 1), so the index is 1.25 times the true error.
        let f = |h: f64| 3.0 + 0.7 * h.powf(1.6);
        let hs = [0.25, 0.25 * 2f64.sqrt(), 0.5];
        let r = extrapolate(hs.map(|h| (h, f(h)))).unwrap();
        let u = uncertainty(&r, f(hs[0]), f(hs[1]));
        let error = f(hs[0]) - 3.0;
        assert!((u - 1.25 * error).abs() < 1e-10 * error, "{u} against 1.25 x {error}");
    }

    #[test]
    fn oscillating_or_diverging_values_are_refused() {
        let not = |points, why: &str| {
            let e = extrapolate(points).unwrap_err();
            assert!(e.contains(why), "{e}");
        };
        not([(1.0, 1.0), (2.0, 2.0), (4.0, 1.5)], "not monotone");
        not([(1.0, 1.0), (2.0, 2.0), (4.0, 2.5)], "not converging");
        not([(1.0, 1.0), (1.0, 2.0), (4.0, 4.0)], "growing spacings");
        not([(1.0, 1.0), (2.0, 1.0), (4.0, 4.0)], "equal");
    }
}
