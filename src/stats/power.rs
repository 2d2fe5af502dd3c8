//! Power and sample size of the paired t test: how many paired runs (the same seeds under two
//! settings) an ensemble needs to detect a given change of a metric, in units of the standard
//! deviation of the paired differences. Each run is minutes to hours of SPH, so the ensemble is sized
//! before it is run. Pure functions; no I/O, no panics.

use super::paired::{normal_sf, t_upper_quantile};
use statrs::function::gamma::ln_gamma;
use std::sync::OnceLock;

/// Gauss-Legendre points per panel.
const GL_POINTS: usize = 20;
/// Panels per piece of the integration range.
const PANELS: usize = 16;
/// The range of s kept: where the density is within exp(-50) of its peak.
const LOG_DENSITY_DROP: f64 = 50.0;
/// The first panel is cut into this many, each GRADING of the one to its right (0.2^40 ~ 1e-28).
const GRADED_PANELS: usize = 40;
const GRADING: f64 = 0.2;
/// Half-width of the piece around the integrand's step, in units of 1/|t| (Phi(-12) ~ 2e-33).
const STEP_HALF_WIDTH: f64 = 12.0;

/// CDF of the noncentral t distribution with df degrees of freedom and noncentrality nc: P(T <= t).
/// Accurate to ~1e-9 absolute for df in [1, 1000], |nc| <= 40.
///
/// T = (Z + nc) / S with S = sqrt(V/df), V ~ chi²_df, so P(T <= t) = E[Phi(t S - nc)]. The expectation
/// is integrated over the density of S, 2 (df/2)^(df/2) s^(df-1) exp(-df s²/2) / Gamma(df/2), on the
/// range where it is within exp(-50) of its peak (found by bisection on its concave logarithm), with
/// composite 20-point Gauss-Legendre; the range is split at s = nc/t ± 12/|t|, where Phi(t s - nc)
/// steps from 0 to 1, so that the step has panels of its own. The result is divided by the integral
/// of the density on the same nodes, which cancels most of the truncation and quadrature error.
/// NaN for NaN arguments or df <= 0; df = inf gives Phi(t - nc). Below df = 1 the density has an
/// integrable singularity at 0 and the accuracy is not claimed.
pub fn noncentral_t_cdf(t: f64, df: f64, nc: f64) -> f64 {
    noncentral_t_tail(t, df, nc, false)
}

/// P(T > t) as its own integral, E[Phi(nc - t S)], not 1 - cdf.
fn noncentral_t_sf(t: f64, df: f64, nc: f64) -> f64 {
    noncentral_t_tail(t, df, nc, true)
}

fn noncentral_t_tail(t: f64, df: f64, nc: f64, upper: bool) -> f64 {
    if t.is_nan() || df.is_nan() || nc.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    let phi = |x: f64| normal_sf(-x);
    // The integrand: Phi(t s - nc) for the cdf, Phi(nc - t s) for the survival function.
    let g = |s: f64| if upper { phi(nc - t * s) } else { phi(t * s - nc) };
    if t.is_infinite() || nc.is_infinite() {
        // S > 0, so t s - nc has the sign of the infinite one (t wins a tie: P(T <= inf) = 1).
        let x = if t.is_infinite() { t } else { -nc };
        let below = x > 0.0;
        return if below != upper { 1.0 } else { 0.0 };
    }
    if df.is_infinite() {
        return g(1.0);
    }
    let log_norm = std::f64::consts::LN_2 + df / 2.0 * (df / 2.0).ln() - ln_gamma(df / 2.0);
    let log_density = |s: f64| {
        if s <= 0.0 {
            if df == 1.0 {
                log_norm
            } else if df > 1.0 {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        } else {
            log_norm + (df - 1.0) * s.ln() - df * s * s / 2.0
        }
    };
    let mode = if df > 1.0 { ((df - 1.0) / df).sqrt() } else { 0.0 };
    // Below df = 1 the density is singular at 0: measure the drop from its value at s = 0.01.
    let peak = if df >= 1.0 { log_density(mode) } else { log_density(0.01) };
    let floor = peak - LOG_DENSITY_DROP;
    let mut hi = mode + 1.0;
    while log_density(hi) > floor && hi < 1e300 {
        hi *= 2.0;
    }
    hi = bisect(|s| log_density(s) > floor, mode, hi);
    let lo = if mode > 0.0 { bisect(|s| log_density(s) <= floor, 0.0, mode) } else { 0.0 };
    let mut cuts = vec![lo, hi];
    if t != 0.0 {
        let step = nc / t;
        let w = STEP_HALF_WIDTH / t.abs();
        cuts.extend([step - w, step, step + w].into_iter().filter(|c| c.is_finite() && *c > lo && *c < hi));
    }
    cuts.sort_by(f64::total_cmp);
    let (nodes, weights) = gauss_legendre();
    let (mut mass, mut integral) = (0.0, 0.0);
    let mut panel = |a: f64, b: f64| {
        let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
        for (x, w) in nodes.iter().zip(weights) {
            let s = mid + half * x;
            let f = w * half * (log_density(s) - peak).exp();
            mass += f;
            integral += f * g(s);
        }
    };
    for (p, piece) in cuts.windows(2).enumerate() {
        let h = (piece[1] - piece[0]) / PANELS as f64;
        for k in 0..PANELS {
            let (a, b) = (piece[0] + k as f64 * h, piece[0] + (k + 1) as f64 * h);
            if p == 0 && k == 0 {
                // Near s = 0 the density goes as s^(df-1), not smooth for a fractional df (df = 1.5:
                // a square root, which costs uniform panels 1e-7): panels shrinking geometrically
                // towards the left end, whose last is too thin to matter.
                let mut right = b;
                for _ in 0..GRADED_PANELS {
                    let left = a + (right - a) * GRADING;
                    panel(left, right);
                    right = left;
                }
                panel(a, right);
            } else {
                panel(a, b);
            }
        }
    }
    if mass > 0.0 { (integral / mass).clamp(0.0, 1.0) } else { f64::NAN }
}

/// The boundary between `inside` (true at `a`) and not (at `b`), by 200 halvings or until the
/// interval stops shrinking.
fn bisect(inside: impl Fn(f64) -> bool, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let mid = (a + b) / 2.0;
        if mid == a || mid == b {
            break;
        }
        if inside(mid) {
            a = mid;
        } else {
            b = mid;
        }
    }
    (a + b) / 2.0
}

/// The 20-point Gauss-Legendre nodes and weights on [-1, 1], by Newton's method on the Legendre
/// recurrence (computed once).
fn gauss_legendre() -> &'static ([f64; GL_POINTS], [f64; GL_POINTS]) {
    static RULE: OnceLock<([f64; GL_POINTS], [f64; GL_POINTS])> = OnceLock::new();
    RULE.get_or_init(|| {
        let n = GL_POINTS;
        let (mut nodes, mut weights) = ([0.0; GL_POINTS], [0.0; GL_POINTS]);
        for i in 0..n {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                // P_n(x) and P_n'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
                }
                derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / derivative;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            nodes[i] = x;
            weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
        }
        (nodes, weights)
    })
}

/// Power of the two-sided one-sample (paired) t test at level alpha with n pairs to detect a mean difference of `effect_over_sd` standard deviations of the differences: P(|T| > t_{1-alpha/2, n-1}) with T ~ nct(n-1, effect_over_sd*sqrt(n)). As statsmodels' TTestPower().power(effect_size, nobs=n, alpha, alternative="two-sided") and R's power.t.test(type="one.sample", strict=TRUE). None for n < 2.
/// None also for alpha outside (0, 1) or a non-finite effect.
pub fn paired_t_power(n: usize, effect_over_sd: f64, alpha: f64) -> Option<f64> {
    let valid = n >= 2 && alpha > 0.0 && alpha < 1.0 && effect_over_sd.is_finite();
    if !valid {
        return None;
    }
    let nf = n as f64;
    let df = nf - 1.0;
    let nc = effect_over_sd * nf.sqrt();
    let critical = t_upper_quantile(alpha / 2.0, df)?;
    Some((noncentral_t_sf(critical, df, nc) + noncentral_t_cdf(-critical, df, nc)).min(1.0))
}

/// The largest ensemble the sample-size search considers.
const MAX_PAIRS: usize = 100_000;

/// The smallest n (>= 2) at which paired_t_power reaches `power`; None if not reached by n = 100000 or effect is 0/non-finite.
/// The power grows with n (the noncentrality grows and the critical t falls), so the search doubles n
/// until the power is reached and then bisects. None also for `power` or alpha outside (0, 1).
pub fn paired_t_sample_size(effect_over_sd: f64, alpha: f64, power: f64) -> Option<usize> {
    let valid = effect_over_sd != 0.0 && effect_over_sd.is_finite() && power > 0.0 && power < 1.0;
    if !valid {
        return None;
    }
    let reaches = |n: usize| paired_t_power(n, effect_over_sd, alpha).map(|p| p >= power);
    if reaches(2)? {
        return Some(2);
    }
    // reaches(lo) is false, reaches(hi) true.
    let (mut lo, mut hi) = (2, 4);
    while !reaches(hi)? {
        if hi == MAX_PAIRS {
            return None;
        }
        lo = hi;
        hi = (hi * 2).min(MAX_PAIRS);
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if reaches(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}
