//! Richardson extrapolation (Roache 1998, the grid convergence index method): from a quantity
//! computed at three spacings a constant ratio r apart, its observed order of convergence p and its
//! estimated value at zero spacing. Only where the three values converge monotonically; otherwise
//! the reason why not, since an extrapolation of oscillating or diverging values means nothing.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Richardson {
    /// The spacing ratio h2/h1 = h3/h2.
    pub ratio: f64,
    /// Observed order p.
    pub order: f64,
    /// The value at zero spacing, f1 + (f1 - f2) / (r^p - 1).
    pub extrapolated: f64,
}

/// Ratios of successive spacings equal to this relative tolerance count as one ratio (the spacings
/// come from decimal scene files).
const RATIO_TOLERANCE: f64 = 1e-6;

/// `points` are (spacing, value), finest first. The differences e21 = f2 - f1 and e32 = f3 - f2 must
/// have one sign and shrink towards the finest spacing.
pub fn extrapolate(points: [(f64, f64); 3]) -> Result<Richardson, String> {
    let [(h1, f1), (h2, f2), (h3, f3)] = points;
    if !(points.iter().all(|(h, f)| h.is_finite() && *h > 0.0 && f.is_finite()) && h1 < h2 && h2 < h3) {
        return Err(format!("needs three finite values at growing spacings; got {points:?}"));
    }
    let ratio = h2 / h1;
    if ((h3 / h2) / ratio - 1.0).abs() > RATIO_TOLERANCE {
        return Err(format!("the spacing ratios differ ({:.6} and {:.6})", ratio, h3 / h2));
    }
    let (e21, e32) = (f2 - f1, f3 - f2);
    if e21 == 0.0 {
        return Err("the two finest values are equal: no order to observe".into());
    }
    if e21.signum() != e32.signum() {
        return Err(format!("not monotone (f2 - f1 = {e21:.4}, f3 - f2 = {e32:.4})"));
    }
    if e32.abs() <= e21.abs() {
        return Err(format!("not converging (f2 - f1 = {e21:.4}, f3 - f2 = {e32:.4})"));
    }
    let order = (e32 / e21).ln() / ratio.ln();
    Ok(Richardson { ratio, order, extrapolated: f1 - e21 / (ratio.powf(order) - 1.0) })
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
    fn oscillating_diverging_or_unevenly_spaced_values_are_refused() {
        let not = |points, why: &str| {
            let e = extrapolate(points).unwrap_err();
            assert!(e.contains(why), "{e}");
        };
        not([(1.0, 1.0), (2.0, 2.0), (4.0, 1.5)], "not monotone");
        not([(1.0, 1.0), (2.0, 2.0), (4.0, 2.5)], "not converging");
        not([(1.0, 1.0), (2.0, 2.0), (3.0, 4.0)], "ratios differ");
        not([(1.0, 1.0), (1.0, 2.0), (4.0, 4.0)], "growing spacings");
        not([(1.0, 1.0), (2.0, 1.0), (4.0, 4.0)], "equal");
    }
}
