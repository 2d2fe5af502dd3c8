//! t and signed-rank inference for paired ensembles: the same seeds (or the same field realisations)
//! run under two settings give paired differences, whose mean and interval say what the setting
//! changed in the metric's own unit, without the seed-to-seed scatter the two groups share. Welch's t
//! covers unpaired groups of unequal spread (a heterogeneous field type against the null group).
//! Pure functions; no I/O, no panics: what cannot be estimated is None.

use serde::Serialize;
use statrs::distribution::{Continuous, ContinuousCDF, Normal, StudentsT};
use statrs::function::gamma::{checked_gamma_lr, checked_gamma_ur};

/// A t-based estimate: the estimate (mean or difference of means), its two-sided interval at `level`,
/// the two-sided p-value against 0, the degrees of freedom and the standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TEstimate {
    pub estimate: f64,
    pub lo: f64,
    pub hi: f64,
    pub p: f64,
    pub df: f64,
    pub se: f64,
}

/// One-sample t on values (for a paired design: the paired differences). None for n < 2 or zero spread.
/// The interval is estimate ± t_{(1+level)/2, n-1} se with se = s/√n; `level` must lie in (0, 1).
/// Zero spread means all values equal (tested exactly, so that a rounding residue of the mean is not
/// taken for a spread).
pub fn one_sample_t(values: &[f64], level: f64) -> Option<TEstimate> {
    let (mean, var) = mean_var(values)?;
    let n = values.len() as f64;
    if var == 0.0 {
        return None;
    }
    estimate(mean, (var / n).sqrt(), n - 1.0, level)
}

/// Welch's t for mean(a) - mean(b) (Welch-Satterthwaite df). None when either group has < 2 values or both spreads are zero.
/// One group of zero spread leaves the other's s²/n and n - 1 degrees of freedom.
pub fn welch_t(a: &[f64], b: &[f64], level: f64) -> Option<TEstimate> {
    let (va, dfa, ma) = welch_part(a)?;
    let (vb, dfb, mb) = welch_part(b)?;
    let (se, df) = welch_se_df(va, dfa, vb, dfb)?;
    estimate(ma - mb, se, df, level)
}

/// s²/n, n - 1 and the mean of one Welch group (n >= 2).
pub(crate) fn welch_part(values: &[f64]) -> Option<(f64, f64, f64)> {
    let (mean, var) = mean_var(values)?;
    let n = values.len() as f64;
    Some((var / n, n - 1.0, mean))
}

/// Welch's standard error and Welch-Satterthwaite degrees of freedom from each group's s²/n and n - 1;
/// None when both are zero.
pub(crate) fn welch_se_df(va: f64, dfa: f64, vb: f64, dfb: f64) -> Option<(f64, f64)> {
    let v = va + vb;
    let valid = v > 0.0 && v.is_finite();
    if !valid {
        return None;
    }
    let df = v * v / (va * va / dfa + vb * vb / dfb);
    Some((v.sqrt(), df))
}

fn estimate(estimate: f64, se: f64, df: f64, level: f64) -> Option<TEstimate> {
    let valid = level > 0.0 && level < 1.0 && se > 0.0 && estimate.is_finite();
    if !valid {
        return None;
    }
    let t = estimate / se;
    let half = t_upper_quantile((1.0 - level) / 2.0, df)? * se;
    let p = (2.0 * t_sf(t.abs(), df)).min(1.0);
    Some(TEstimate { estimate, lo: estimate - half, hi: estimate + half, p, df, se })
}

/// Mean and sample variance (divisor n - 1, two passes) for n >= 2. The variance is exactly 0 when all
/// values are equal, whatever the rounding of the mean.
pub(crate) fn mean_var(values: &[f64]) -> Option<(f64, f64)> {
    if values.len() < 2 {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.iter().all(|&v| v == values[0]) {
        return Some((values[0], 0.0));
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Some((mean, var))
}

/// P(T > t) for Student's t with df degrees of freedom, from the incomplete beta function directly
/// (not 1 - cdf, which loses the digits of a small tail). NaN for a NaN t or an invalid df.
pub(crate) fn t_sf(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return if t > 0.0 { 0.0 } else { 1.0 };
    }
    if df.is_infinite() {
        return normal_sf(t);
    }
    StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |d| d.sf(t))
}

/// P(Z > z) for a standard normal, through the regularised incomplete gamma function
/// (erfc(x) = Q(1/2, x²)): statrs 0.19's erfc is good to only ~1e-10 relative (erfc(0.5) is
/// 1.0e-10 high), Q(1/2, ·) to ~1e-14.
pub(crate) fn normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    let x = z * z / 2.0;
    if x == 0.0 {
        return 0.5;
    }
    if z > 0.0 {
        0.5 * checked_gamma_ur(0.5, x).unwrap_or(0.0)
    } else {
        0.5 + 0.5 * checked_gamma_lr(0.5, x).unwrap_or(1.0)
    }
}

/// The t with P(T > t) = q, q in (0, 1): statrs' inverse (taken on the lower tail, where its argument
/// is exact) polished by Newton steps on the survival function, so that the quantile is good to a few
/// ulps rather than the inverse incomplete beta's ~1e-10.
pub(crate) fn t_upper_quantile(q: f64, df: f64) -> Option<f64> {
    let valid = q > 0.0 && q < 1.0 && df > 0.0;
    if !valid {
        return None;
    }
    if q > 0.5 {
        return t_upper_quantile(1.0 - q, df).map(|t| -t);
    }
    if df.is_infinite() {
        return Some(-Normal::standard().inverse_cdf(q));
    }
    let d = StudentsT::new(0.0, 1.0, df).ok()?;
    let mut t = -d.inverse_cdf(q);
    for _ in 0..4 {
        let density = d.pdf(t);
        let usable = density > 0.0 && t.is_finite();
        if !usable {
            break;
        }
        let step = (d.sf(t) - q) / density;
        t += step;
        if step.abs() <= 1e-15 * t.abs().max(1.0) {
            break;
        }
    }
    t.is_finite().then_some(t)
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RankTest {
    pub statistic: f64,
    pub p: f64,
    pub exact: bool,
}

/// The largest n (zeros dropped) with an exact null distribution.
const WILCOXON_EXACT_MAX: usize = 50;

/// Wilcoxon signed-rank test, two-sided, of paired differences `d` against 0. Zeros dropped (scipy's
/// default zero_method="wilcox"); statistic = min(W+, W-) as scipy reports it. For n <= 50 nonzero
/// differences the p-value is exact: the null distribution of W+ by dynamic programming over the
/// ranks, each sign + or - with probability 1/2. Without ties this is scipy's method="exact". With
/// ties the DP runs over doubled midranks (integers), so it is the exact conditional (permutation)
/// distribution given the tie pattern — scipy.stats.permutation_test on W+ with
/// permutation_type="samples" — where scipy's "exact" would use the untied table. For n > 50 the
/// normal approximation with tie correction and no continuity correction (scipy's method="approx").
/// None when no nonzero difference remains (or a difference is NaN).
pub fn wilcoxon_signed_rank(d: &[f64]) -> Option<RankTest> {
    if d.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut nonzero: Vec<f64> = d.iter().copied().filter(|&v| v != 0.0).collect();
    if nonzero.is_empty() {
        return None;
    }
    nonzero.sort_by(|x, y| x.abs().total_cmp(&y.abs()));
    let n = nonzero.len();
    // Doubled midranks: a tie block over ranks i+1..=j (1-based) has midrank (i+1+j)/2, doubled i+1+j.
    let mut ranks2 = vec![0u64; n];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && nonzero[j].abs() == nonzero[i].abs() {
            j += 1;
        }
        ranks2[i..j].fill((i + 1 + j) as u64);
        ties.push((j - i) as f64);
        i = j;
    }
    let plus2: u64 = nonzero.iter().zip(&ranks2).filter(|(v, _)| **v > 0.0).map(|(_, r)| r).sum();
    let total2 = (n * (n + 1)) as u64;
    let minus2 = total2 - plus2;
    let statistic = plus2.min(minus2) as f64 / 2.0;
    if n <= WILCOXON_EXACT_MAX {
        // counts[s]: sign assignments whose doubled W+ is s; at most 2^50 in all, exact in u64.
        let mut counts = vec![0u64; total2 as usize + 1];
        counts[0] = 1;
        let mut reach = 0usize;
        for &r in &ranks2 {
            let r = r as usize;
            for s in (0..=reach).rev() {
                counts[s + r] += counts[s];
            }
            reach += r;
        }
        let low: u64 = counts[..=plus2.min(minus2) as usize].iter().sum();
        // Symmetric about total2 / 2: the two-sided p is twice the lower tail, at most 1.
        let p = (2.0 * low as f64 / 2f64.powi(n as i32)).min(1.0);
        return Some(RankTest { statistic, p, exact: true });
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let tie_correction: f64 = ties.iter().map(|t| t * t * t - t).sum();
    let var = (nf * (nf + 1.0) * (2.0 * nf + 1.0) - tie_correction / 2.0) / 24.0;
    let z = (plus2 as f64 / 2.0 - mean) / var.sqrt();
    let p = (2.0 * normal_sf(z.abs())).min(1.0);
    Some(RankTest { statistic, p, exact: false })
}
