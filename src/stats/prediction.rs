//! Prediction intervals: where one more run of an ensemble would fall, the question behind "is this
//! single simulation (a finer resolution, a test shot's measured residual velocity) consistent with
//! the ensemble?". Wider than the interval of the mean by the run-to-run scatter: the √(1 + 1/n).
//! Pure functions; no I/O, no panics.

use super::paired::{mean_var, t_sf, t_upper_quantile};

/// The interval that holds one more draw from the group with probability `level`: mean ± t_{(1+level)/2, n-1} s sqrt(1 + 1/n). None for n < 2.
/// Zero spread gives the degenerate interval (mean, mean); None also for `level` outside (0, 1).
pub fn prediction_interval(values: &[f64], level: f64) -> Option<(f64, f64)> {
    let (mean, var) = mean_var(values)?;
    let n = values.len() as f64;
    let t = t_upper_quantile((1.0 - level) / 2.0, n - 1.0)?;
    let half = t * (var * (1.0 + 1.0 / n)).sqrt();
    half.is_finite().then_some((mean - half, mean + half))
}

/// The two-sided p-value of one value x as a draw from the group: t = (x - mean)/(s sqrt(1+1/n)), df n-1. None for n < 2 or zero spread.
pub fn prediction_p(values: &[f64], x: f64) -> Option<f64> {
    let (mean, var) = mean_var(values)?;
    if var == 0.0 || x.is_nan() {
        return None;
    }
    let n = values.len() as f64;
    let t = (x - mean) / (var * (1.0 + 1.0 / n)).sqrt();
    Some((2.0 * t_sf(t.abs(), n - 1.0)).min(1.0))
}
