//! Two-sample Kolmogorov-Smirnov test with scipy's exact p-value: whether two ensembles' metrics
//! (a field type against the null group, say) come from one distribution, sensitive to a change of
//! spread or shape that a test of means misses. Ensembles are small (tens of runs), where the
//! asymptotic Kolmogorov distribution misstates p, so the exact lattice-path probability is used up
//! to 10000 per sample. Pure functions; no I/O, no panics.

use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KsTest {
    pub statistic: f64,
    pub p: f64,
    pub exact: bool,
}

/// The largest sample with an exact p (scipy's MAX_AUTO_N).
const EXACT_MAX: usize = 10_000;

/// Two-sample Kolmogorov-Smirnov, two-sided, as scipy.stats.ks_2samp(method="auto"). The statistic
/// D = max |F_a - F_b| over the pooled values is found as the integer max |i m - j n| (n = |a|,
/// m = |b|), so that equal distances are equal, not float near-ties. For max(n, m) <= 10000 the exact
/// p = P(D >= d) under the null (every interleaving of the samples equally likely, ties ignored as
/// scipy ignores them): the probability that a uniformly random lattice path from (0, 0) to (n, m)
/// touches |i m - j n| >= d n m, by dynamic programming over the path's transition probabilities
/// (normalised at each step, so nothing overflows; the absorbed mass is summed directly, so a small p
/// keeps its digits). Larger samples: the asymptotic Kolmogorov distribution of sqrt(nm/(n+m)) D
/// (where scipy uses the one-sample kstwo at round(nm/(n+m)), within O(1/sqrt(nm/(n+m))) of it).
/// D = 0 gives p = 1. None if a sample is empty or holds a NaN.
pub fn ks_two_sample(a: &[f64], b: &[f64]) -> Option<KsTest> {
    if a.is_empty() || b.is_empty() || a.iter().chain(b).any(|v| v.is_nan()) {
        return None;
    }
    let (mut x, mut y) = (a.to_vec(), b.to_vec());
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    let (n, m) = (x.len() as u64, y.len() as u64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0u64);
    while i < x.len() && j < y.len() {
        let v = x[i].min(y[j]);
        while i < x.len() && x[i] <= v {
            i += 1;
        }
        while j < y.len() && y[j] <= v {
            j += 1;
        }
        d = d.max((i as u64 * m).abs_diff(j as u64 * n));
    }
    let statistic = d as f64 / (n * m) as f64;
    if d == 0 {
        return Some(KsTest { statistic, p: 1.0, exact: x.len().max(y.len()) <= EXACT_MAX });
    }
    if x.len().max(y.len()) <= EXACT_MAX {
        let p = exact_outside(n, m, d);
        return Some(KsTest { statistic, p: p.clamp(0.0, 1.0), exact: true });
    }
    let en = (n as f64) * (m as f64) / (n as f64 + m as f64);
    Some(KsTest { statistic, p: kolmogorov_sf(en.sqrt() * statistic), exact: false })
}

/// The probability that a uniformly random monotone lattice path from (0, 0) to (n, m) reaches a point
/// with |i m - j n| >= d. From (i, j) the path steps to i + 1 with probability (n - i)/(n + m - i - j)
/// (the remaining draws), so prob[i][j] is the chance of reaching (i, j) without touching the
/// boundary before; mass on the boundary is absorbed and summed. O(n m) time, O(m) memory.
fn exact_outside(n: u64, m: u64, d: u64) -> f64 {
    let total = n + m;
    let mut row = vec![0.0f64; m as usize + 1];
    let mut outside = 0.0;
    for i in 0..=n {
        for j in 0..=m {
            let ju = j as usize;
            let value = if i == 0 && j == 0 {
                1.0
            } else {
                // From (i - 1, j), stepping in i, and from (i, j - 1), stepping in j.
                let up = if i > 0 { row[ju] * (n - i + 1) as f64 / (total - (i - 1) - j) as f64 } else { 0.0 };
                let left = if j > 0 { row[ju - 1] * (m - j + 1) as f64 / (total - i - (j - 1)) as f64 } else { 0.0 };
                up + left
            };
            if (i * m).abs_diff(j * n) >= d {
                outside += value;
                row[ju] = 0.0;
            } else {
                row[ju] = value;
            }
        }
    }
    outside
}

/// The Kolmogorov distribution's survival function Q(λ) = P(K > λ). For λ >= 1 the alternating series
/// 2 Σ (-1)^(k-1) exp(-2 k² λ²); below, the complement of the Jacobi-theta form
/// sqrt(2π)/λ Σ exp(-(2k-1)² π² / (8 λ²)), which converges fast there. Each sum stops when its terms
/// fall below 1e-16 of the sum (checked, not a fixed number of terms); 1 for λ <= 0.
fn kolmogorov_sf(lambda: f64) -> f64 {
    if lambda.is_nan() {
        return f64::NAN;
    }
    if lambda <= 0.0 {
        return 1.0;
    }
    if lambda >= 1.0 { alternating_sf(lambda) } else { theta_sf(lambda) }
}

/// The largest number of terms of either series (neither comes near it where it is used).
const MAX_TERMS: usize = 10_000;

/// 2 Σ (-1)^(k-1) exp(-2 k² λ²), for λ >= 1.
fn alternating_sf(lambda: f64) -> f64 {
    let mut sum = 0.0;
    for k in 1..=MAX_TERMS {
        let k = k as f64;
        let term = (-2.0 * k * k * lambda * lambda).exp();
        sum += if k % 2.0 == 1.0 { term } else { -term };
        if term <= 1e-16 * sum.abs() {
            break;
        }
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

/// 1 - sqrt(2π)/λ Σ exp(-(2k-1)² π² / (8 λ²)), for λ < 1.
fn theta_sf(lambda: f64) -> f64 {
    let c = -std::f64::consts::PI.powi(2) / (8.0 * lambda * lambda);
    let mut sum = 0.0;
    for k in 1..=MAX_TERMS {
        let odd = (2 * k - 1) as f64;
        let term = (c * odd * odd).exp();
        sum += term;
        if term <= 1e-16 * sum || sum == 0.0 {
            break;
        }
    }
    (1.0 - (2.0 * std::f64::consts::PI).sqrt() / lambda * sum).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kolmogorov_forms_agree_where_they_meet() {
        // The two series are one function; near λ = 1, where one hands over to the other, both
        // converge in a few terms and must agree to round-off.
        for lambda in [0.8, 1.0, 1.2] {
            let (a, t) = (alternating_sf(lambda), theta_sf(lambda));
            assert!((a - t).abs() < 1e-15, "λ = {lambda}: {a} {t}");
        }
        assert_eq!(kolmogorov_sf(0.0), 1.0);
    }
}
