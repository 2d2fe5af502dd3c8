//! Equivalence tests: a large p-value does not show that a field type leaves a metric unchanged;
//! two one-sided tests (Schuirmann 1987) do, within a stated margin (say ±1 m/s of residual
//! velocity). Each one-sided test rejects a difference at or beyond one edge of the margin; the
//! equivalence p-value is the larger of the two, and p < alpha shows |difference| < margin at level
//! alpha. Pure functions; no I/O, no panics.

use super::paired::{mean_var, t_sf, welch_part, welch_se_df};

/// Two one-sided tests (Schuirmann 1987) of |mean| < margin on one sample (paired differences): the larger of the two one-sided t p-values. None for n < 2, zero spread or margin <= 0.
/// The tests are H0: mean <= -margin (t = (mean + margin)/se, upper tail) and H0: mean >= margin
/// (t = (mean - margin)/se, lower tail), se = s/√n, df n - 1.
pub fn tost_one_sample(values: &[f64], margin: f64) -> Option<f64> {
    let (mean, var) = mean_var(values)?;
    if var == 0.0 {
        return None;
    }
    tost(mean, (var / values.len() as f64).sqrt(), values.len() as f64 - 1.0, margin)
}

/// The same for mean(a) - mean(b) with Welch's standard error and df.
/// None when either group has < 2 values, both spreads are zero or margin <= 0.
pub fn tost_welch(a: &[f64], b: &[f64], margin: f64) -> Option<f64> {
    let (va, dfa, ma) = welch_part(a)?;
    let (vb, dfb, mb) = welch_part(b)?;
    let (se, df) = welch_se_df(va, dfa, vb, dfb)?;
    tost(ma - mb, se, df, margin)
}

fn tost(difference: f64, se: f64, df: f64, margin: f64) -> Option<f64> {
    let valid = margin > 0.0 && margin.is_finite() && se > 0.0 && difference.is_finite();
    if !valid {
        return None;
    }
    // P(T > (d + margin)/se) and P(T < (d - margin)/se) = P(T > (margin - d)/se), both as survival
    // functions so that small p-values keep their digits.
    let lower = t_sf((difference + margin) / se, df);
    let upper = t_sf((margin - difference) / se, df);
    Some(lower.max(upper))
}
