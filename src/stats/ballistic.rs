//! The Recht-Ipson ballistic-limit curve, V_r = a (V_s^p - V_bl^p)^(1/p) above the ballistic limit
//! V_bl and 0 below it, fitted to (striking, residual velocity) points by least squares. Recht and
//! Ipson (1963) derived p = 2 and a = m / (m + m_plug) from momentum and energy; a free p is the
//! usual generalisation (Lambert & Jonas 1976) when a plug or debris leaves with the rod.

use serde::Serialize;

/// A fitted curve and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RechtIpson {
    pub a: f64,
    pub p: f64,
    /// Ballistic limit (m/s).
    pub ballistic_limit_m_s: f64,
    /// Root-mean-square residual over every point, stopped ones included (m/s).
    pub rms_m_s: f64,
    /// The bracket the data alone give: the fastest stopped and the slowest perforating strike
    /// (m/s; NaN where the data have none).
    pub highest_stop_m_s: f64,
    pub lowest_perforation_m_s: f64,
    /// p ended on an end of its search range: the data do not pin it (e.g. no point near the limit).
    pub p_at_bound: bool,
}

impl RechtIpson {
    pub fn residual_velocity(&self, striking: f64) -> f64 {
        curve(striking, self.ballistic_limit_m_s, self.p) * self.a
    }
}

/// (V_s^p - V_bl^p)^(1/p) above the limit, 0 at and below it; written as V_s (1 - (V_bl/V_s)^p)^(1/p)
/// so that a large p does not overflow.
fn curve(striking: f64, limit: f64, p: f64) -> f64 {
    if striking <= limit {
        return 0.0;
    }
    striking * (1.0 - (limit / striking).powf(p)).powf(1.0 / p)
}

/// The best a for a given limit and p (linear least squares) and the sum of squared residuals.
fn best_a(points: &[(f64, f64)], limit: f64, p: f64) -> (f64, f64) {
    let (gy, gg) = points.iter().fold((0.0, 0.0), |(gy, gg), &(vs, vr)| {
        let g = curve(vs, limit, p);
        (gy + g * vr, gg + g * g)
    });
    let a = if gg > 0.0 { gy / gg } else { 0.0 };
    let sse = points.iter().map(|&(vs, vr)| (a * curve(vs, limit, p) - vr).powi(2)).sum();
    (a, sse)
}

/// Range of the exponent searched; p = 2 is Recht-Ipson's own.
const P_RANGE: (f64, f64) = (1.0, 10.0);

/// Fits a, p and V_bl, or a and V_bl with p = 2 where the rod perforates at fewer than three distinct
/// striking velocities (three parameters need three). Points are (striking, residual) in m/s, residual 0
/// for a rod that stopped. The limit is searched in [0, slowest perforating strike]; a coarse grid
/// over (V_bl, p), then four refinements each narrowing the box around the best cell by 10, pins
/// the optimum to well below 1e-3 m/s on smooth data.
pub fn fit(points: &[(f64, f64)]) -> Result<RechtIpson, String> {
    if let Some(&(vs, vr)) =
        points.iter().find(|(vs, vr)| !(vs.is_finite() && *vs > 0.0 && vr.is_finite() && *vr >= 0.0))
    {
        return Err(format!("point ({vs}, {vr}) m/s: striking velocity must be positive and residual velocity >= 0"));
    }
    // Distinct striking velocities: repeated shots at one velocity (seeds) pin the curve at one point only.
    let mut perforating: Vec<f64> = points.iter().filter(|p| p.1 > 0.0).map(|p| p.0).collect();
    perforating.sort_by(f64::total_cmp);
    perforating.dedup();
    if perforating.len() < 2 {
        return Err(format!(
            "{} perforating striking velocit{}: the fit needs at least 2",
            perforating.len(),
            if perforating.len() == 1 { "y" } else { "ies" }
        ));
    }
    let lowest_perforation = perforating.iter().copied().fold(f64::INFINITY, f64::min);
    let highest_stop = points.iter().filter(|p| p.1 == 0.0).map(|p| p.0).fold(f64::NAN, f64::max);
    let free_p = perforating.len() >= 3;
    let (mut limit_box, mut p_box) = ((0.0, lowest_perforation), if free_p { P_RANGE } else { (2.0, 2.0) });
    let mut best = (f64::INFINITY, 0.0, 0.0, 0.0); // (sse, limit, p, a)
    const N: usize = 60;
    for _ in 0..5 {
        for i in 0..=N {
            let limit = limit_box.0 + (limit_box.1 - limit_box.0) * i as f64 / N as f64;
            for j in 0..=N {
                let p = p_box.0 + (p_box.1 - p_box.0) * j as f64 / N as f64;
                let (a, sse) = best_a(points, limit, p);
                if sse < best.0 {
                    best = (sse, limit, p, a);
                }
            }
        }
        let shrink = |(lo, hi): (f64, f64), at: f64, bounds: (f64, f64)| {
            let half = (hi - lo) / 10.0;
            ((at - half).max(bounds.0), (at + half).min(bounds.1))
        };
        limit_box = shrink(limit_box, best.1, (0.0, lowest_perforation));
        p_box = if free_p { shrink(p_box, best.2, P_RANGE) } else { p_box };
    }
    let (sse, limit, p, a) = best;
    Ok(RechtIpson {
        a,
        p,
        ballistic_limit_m_s: limit,
        rms_m_s: (sse / points.len() as f64).sqrt(),
        highest_stop_m_s: highest_stop,
        lowest_perforation_m_s: lowest_perforation,
        p_at_bound: free_p && (p <= P_RANGE.0 || p >= P_RANGE.1),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_curve_it_was_sampled_from() {
        let truth = RechtIpson {
            a: 0.9,
            p: 2.5,
            ballistic_limit_m_s: 320.0,
            rms_m_s: 0.0,
            highest_stop_m_s: f64::NAN,
            lowest_perforation_m_s: f64::NAN,
            p_at_bound: false,
        };
        let points: Vec<(f64, f64)> =
            [300.0, 360.0, 400.0, 500.0, 700.0, 1000.0].iter().map(|&v| (v, truth.residual_velocity(v))).collect();
        let f = fit(&points).unwrap();
        // Exact data: the only error is the search's resolution, (lowest perforation / 60) / 10^4
        // on V_bl; 1e-2 m/s and 1e-3 on a and p leave room for the valley's tilt.
        assert!((f.ballistic_limit_m_s - 320.0).abs() < 1e-2, "{f:?}");
        assert!((f.p - 2.5).abs() < 1e-3 && (f.a - 0.9).abs() < 1e-3, "{f:?}");
        assert!(f.rms_m_s < 1e-2 && !f.p_at_bound, "{f:?}");
        assert_eq!((f.highest_stop_m_s, f.lowest_perforation_m_s), (300.0, 360.0));
    }

    #[test]
    fn two_perforations_fix_p_to_two() {
        let points = [
            (200.0, 0.0),
            (500.0, 0.8 * (500.0f64.powi(2) - 250.0f64.powi(2)).sqrt()),
            (800.0, 0.8 * (800.0f64.powi(2) - 250.0f64.powi(2)).sqrt()),
        ];
        let f = fit(&points).unwrap();
        assert_eq!(f.p, 2.0);
        assert!((f.ballistic_limit_m_s - 250.0).abs() < 1e-2 && (f.a - 0.8).abs() < 1e-4, "{f:?}");
    }

    #[test]
    fn hanchak_data_put_the_limit_between_their_stop_and_first_perforation() {
        // Hanchak et al. (1992), 48 MPa: the experiment's own bracket is 301-360 m/s.
        let points = [
            (301.0, 0.0),
            (360.0, 58.0),
            (381.0, 136.0),
            (434.0, 214.0),
            (606.0, 449.0),
            (749.0, 615.0),
            (1058.0, 947.0),
        ];
        let f = fit(&points).unwrap();
        assert!(f.ballistic_limit_m_s > 301.0 && f.ballistic_limit_m_s < 360.0, "{f:?}");
        // The scatter of the data themselves (136 m/s at 381 against 58 at 360) sets the rms; a fit
        // worse than 40 m/s would be no fit.
        assert!(f.rms_m_s < 40.0, "{f:?}");
    }

    #[test]
    fn refuses_what_it_cannot_fit() {
        assert!(fit(&[(300.0, 0.0), (400.0, 10.0)]).unwrap_err().contains("at least 2"));
        // Seeds repeated at one velocity are one velocity.
        assert!(
            fit(&[(400.0, 10.0), (400.0, 12.0), (400.0, 11.0)])
                .unwrap_err()
                .contains("1 perforating striking velocity")
        );
        // Two velocities with many seeds: p is not free.
        let seeds = [(434.0, 320.0), (434.0, 325.0), (434.0, 330.0), (1058.0, 860.0), (1058.0, 870.0)];
        assert_eq!(fit(&seeds).unwrap().p, 2.0);
        assert!(fit(&[(300.0, -1.0), (400.0, 10.0), (500.0, 20.0)]).unwrap_err().contains("residual velocity >= 0"));
        assert!(fit(&[(f64::NAN, 0.0), (400.0, 10.0), (500.0, 20.0)]).is_err());
    }
}
