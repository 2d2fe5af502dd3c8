//! The Mann-Whitney U test (Mann & Whitney, Ann. Math. Stat. 18 (1947) 50), two-sided, for two
//! independent groups of runs: exact at the group sizes of an ensemble, where the normal
//! approximation misstates small p-values. Pure functions; no I/O, no panics.

use super::paired::{RankTest, normal_sf};

/// The largest n_a + n_b with the exact distribution: 60 runs, a DP of at most 30 x 3660 counts per run.
const EXACT_MAX: usize = 60;

/// U of `a` against `b` (U_a = R_a - n_a (n_a + 1)/2, as scipy reports it) and its two-sided p. For
/// n_a + n_b <= 60 the p is exact: the distribution of a's rank sum over every way of choosing its
/// runs among all, by dynamic programming over doubled midranks (integers). Without ties this is
/// scipy's `mannwhitneyu(method="exact")`; with ties it is the exact conditional (permutation)
/// distribution given the tie pattern, `scipy.stats.permutation_test` on U. Above, the normal
/// approximation with tie and continuity corrections (scipy's `method="asymptotic"`). None when a
/// group is empty or a value is NaN.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<RankTest> {
    if a.is_empty() || b.is_empty() || a.iter().chain(b).any(|v| v.is_nan()) {
        return None;
    }
    let (na, nb) = (a.len(), b.len());
    let n = na + nb;
    // Pooled, sorted, each value marked by its group.
    let mut pooled: Vec<(f64, bool)> = a.iter().map(|&v| (v, true)).chain(b.iter().map(|&v| (v, false))).collect();
    pooled.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut ranks2 = vec![0usize; n];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && pooled[j].0 == pooled[i].0 {
            j += 1;
        }
        // Ranks i+1..=j share the midrank (i+1+j)/2: doubled, i+1+j.
        ranks2[i..j].fill(i + 1 + j);
        ties.push((j - i) as f64);
        i = j;
    }
    let sum_a2: usize = pooled.iter().zip(&ranks2).filter(|(p, _)| p.1).map(|(_, r)| r).sum();
    let statistic = sum_a2 as f64 / 2.0 - (na * (na + 1)) as f64 / 2.0;
    if n <= EXACT_MAX {
        // ways[k][s]: the subsets of k runs whose doubled rank sum is s (at most C(60, 30) ~ 1.2e17).
        let total2: usize = ranks2.iter().sum();
        let mut ways = vec![vec![0u128; total2 + 1]; na + 1];
        ways[0][0] = 1;
        for (seen, &r) in ranks2.iter().enumerate() {
            for k in (1..=na.min(seen + 1)).rev() {
                let (lower, upper) = ways.split_at_mut(k);
                for s in (r..=total2).rev() {
                    upper[0][s] += lower[k - 1][s - r];
                }
            }
        }
        let all: u128 = ways[na].iter().sum();
        let below: u128 = ways[na][..=sum_a2].iter().sum();
        let above: u128 = ways[na][sum_a2..].iter().sum();
        let p = (2.0 * below.min(above) as f64 / all as f64).min(1.0);
        return Some(RankTest { statistic, p, exact: true });
    }
    let (fa, fb, fnn) = (na as f64, nb as f64, n as f64);
    let mean = fa * fb / 2.0;
    let tie_correction: f64 = ties.iter().map(|t| t * t * t - t).sum::<f64>() / (fnn * (fnn - 1.0));
    let sd = (fa * fb / 12.0 * (fnn + 1.0 - tie_correction)).sqrt();
    let larger = statistic.max(fa * fb - statistic);
    let z = (larger - mean - 0.5) / sd;
    Some(RankTest { statistic, p: (2.0 * normal_sf(z)).min(1.0), exact: false })
}
