//! Ensemble statistics over many job outcomes (docs/ENSEMBLE.md §3): per group (field type x parameter
//! point; [sample] points are pooled within their grid/zip cell) and metric, n, mean, standard
//! deviation, the Student-t 95 % interval of the mean and the 5/50/95 % quantiles; each field type
//! against the homogeneous baseline of the same point and against the null group (the
//! discretisation's own noise, `[null]`) by Mann-Whitney U and two-sample Kolmogorov-Smirnov
//! p-values, and the difference of the means with its Welch 95 % interval. Pure functions; no I/O.

pub mod ballistic;
pub mod equivalence;
pub mod ks;
pub mod multiplicity;
pub mod paired;
pub mod power;
pub mod prediction;
pub mod richardson;

use crate::campaign::spec::NULL_FIELD;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};
use statrs::stats_tests::Alternative;
use statrs::stats_tests::mannwhitneyu::{MannWhitneyUMethod, mannwhitneyu};
use std::collections::BTreeMap;

/// One job's outcome as the statistics see it.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub field: String,
    /// The parameter point: the job's cell without the field, as "key=value ..." ("" for none).
    pub point: String,
    pub ok: bool,
    /// The simulation the outcome comes from (`plan::simulation_id`: the homogeneous replicates are
    /// one simulation). Each is one sample, however many jobs carry it, whichever shard ran them.
    pub run: String,
    /// Metric name -> value (only ok jobs count).
    pub metrics: BTreeMap<String, f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MetricStats {
    pub field: String,
    pub point: String,
    pub metric: String,
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub ci95_lo: f64,
    pub ci95_hi: f64,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    /// Against the homogeneous jobs of the same point (None for the baseline or too few samples).
    pub mann_whitney_p: Option<f64>,
    pub ks_p: Option<f64>,
    /// The mean less the homogeneous jobs' mean, with its 95 % interval (None for the baseline).
    pub effect_vs_homogeneous: Option<Effect>,
    /// Against the null group of the same point (None for the null itself, or without one).
    pub null_mann_whitney_p: Option<f64>,
    pub null_ks_p: Option<f64>,
    pub effect_vs_null: Option<Effect>,
}

/// A difference of two means with its Welch 95 % interval: an effect in the metric's own unit.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Effect {
    pub difference: f64,
    pub ci95_lo: f64,
    pub ci95_hi: f64,
}

impl Effect {
    /// Whether the interval excludes zero: the effect exceeds the other group's spread (for the
    /// null group: the discretisation's noise) at the 5 % level.
    pub fn significant(&self) -> bool {
        self.ci95_lo > 0.0 || self.ci95_hi < 0.0
    }
}

/// mean(a) - mean(b) with Welch's interval (Welch-Satterthwaite degrees of freedom). A group of one
/// (the regular lattice's homogeneous run, one simulation however many replicates) is taken as
/// exact, so the interval is that of the other mean; None when neither group has two values.
pub fn effect(a: &[f64], b: &[f64]) -> Option<Effect> {
    if a.is_empty() || b.is_empty() || (a.len() < 2 && b.len() < 2) {
        return None;
    }
    let (ma, mb) = (describe(a).0, describe(b).0);
    // Per group: s^2 / n and n - 1, or nothing for a group of one.
    let part = |v: &[f64], m: f64| {
        (v.len() >= 2).then(|| {
            let n = v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n, n - 1.0)
        })
    };
    let parts: Vec<(f64, f64)> = [part(a, ma), part(b, mb)].into_iter().flatten().collect();
    let variance: f64 = parts.iter().map(|p| p.0).sum();
    let difference = ma - mb;
    if variance == 0.0 {
        return Some(Effect { difference, ci95_lo: difference, ci95_hi: difference });
    }
    let df = variance * variance / parts.iter().map(|(v, dof)| v * v / dof).sum::<f64>();
    let t = StudentsT::new(0.0, 1.0, df).map(|d| d.inverse_cdf(0.975)).unwrap_or(f64::NAN);
    let half = t * variance.sqrt();
    Some(Effect { difference, ci95_lo: difference - half, ci95_hi: difference + half })
}

/// Mann-Whitney U (two-sided) and two-sample KS p-values of `values` against `base`, with at least
/// two of each.
fn tests(values: &[f64], base: &[f64]) -> (Option<f64>, Option<f64>) {
    if base.len() < 2 || values.len() < 2 {
        return (None, None);
    }
    (
        // The normal approximation with continuity correction (as scipy's "asymptotic"): statrs
        // 0.19's exact branch returns the complement for equal group sizes.
        mannwhitneyu(values, base, MannWhitneyUMethod::AsymptoticInclContinuityCorrection, Alternative::TwoSided)
            .ok()
            .map(|r| r.1),
        Some(ks_two_sample_p(values, base)),
    )
}

/// Quantile q of sorted values, linear between order statistics (type 7, as numpy and R default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Two-sample Kolmogorov-Smirnov p-value: the asymptotic Kolmogorov distribution with Stephens'
/// small-sample correction (Numerical Recipes §14.3). Written out because statrs 0.19's asymptotic
/// series does not terminate for identical samples (D = 0), which homogeneous replicates are.
pub fn ks_two_sample_p(a: &[f64], b: &[f64]) -> f64 {
    let (mut x, mut y) = (a.to_vec(), b.to_vec());
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    let (n, m) = (x.len() as f64, y.len() as f64);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < x.len() && j < y.len() {
        let v = x[i].min(y[j]);
        while i < x.len() && x[i] <= v {
            i += 1;
        }
        while j < y.len() && y[j] <= v {
            j += 1;
        }
        d = d.max((i as f64 / n - j as f64 / m).abs());
    }
    let ne = (n * m / (n + m)).sqrt();
    let lambda = (ne + 0.12 + 0.11 / ne) * d;
    if lambda < 1e-3 {
        return 1.0;
    }
    let series: f64 = (1..=100)
        .map(|k| {
            let k = k as f64;
            2.0 * (if k as i64 % 2 == 1 { 1.0 } else { -1.0 }) * (-2.0 * k * k * lambda * lambda).exp()
        })
        .sum();
    series.clamp(0.0, 1.0)
}

fn describe(values: &[f64]) -> (f64, f64, f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, f64::NAN, f64::NAN, f64::NAN);
    }
    let std = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let t = StudentsT::new(0.0, 1.0, n - 1.0).map(|d| d.inverse_cdf(0.975)).unwrap_or(f64::NAN);
    let half = t * std / n.sqrt();
    (mean, std, mean - half, mean + half)
}

/// A baseline group's values of `metric`, unless `skip` (a group is not compared with itself).
fn against<'a>(base: Option<&'a BTreeMap<String, Vec<f64>>>, metric: &str, skip: bool) -> Option<&'a Vec<f64>> {
    base.filter(|_| !skip).and_then(|b| b.get(metric)).filter(|b| !b.is_empty())
}

/// Statistics of every metric for every (field, point) group, groups in sorted order.
pub fn aggregate(outcomes: &[Outcome]) -> Vec<MetricStats> {
    let mut groups: BTreeMap<(String, String), BTreeMap<String, Vec<f64>>> = BTreeMap::new();
    let mut counted = std::collections::BTreeSet::new();
    for o in outcomes.iter().filter(|o| o.ok) {
        // Copies of one simulation are one sample, not n with std 0 and a p-value.
        if !counted.insert((o.field.as_str(), o.point.as_str(), o.run.as_str())) {
            continue;
        }
        let group = groups.entry((o.field.clone(), o.point.clone())).or_default();
        for (metric, &value) in &o.metrics {
            if value.is_finite() {
                group.entry(metric.clone()).or_default().push(value);
            }
        }
    }
    let mut out = Vec::new();
    for ((field, point), metrics) in &groups {
        let group_of = |name: &str| groups.get(&(name.to_string(), point.clone()));
        let (homogeneous, null) = (group_of("homogeneous"), group_of(NULL_FIELD));
        for (metric, values) in metrics {
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let (mean, std, ci95_lo, ci95_hi) = describe(values);
            let reference = against(homogeneous, metric, field == "homogeneous" || field == NULL_FIELD);
            let noise = against(null, metric, field == NULL_FIELD);
            let (mann_whitney_p, ks_p) = reference.map_or((None, None), |b| tests(values, b));
            let (null_mann_whitney_p, null_ks_p) = noise.map_or((None, None), |b| tests(values, b));
            out.push(MetricStats {
                field: field.clone(),
                point: point.clone(),
                metric: metric.clone(),
                n: values.len(),
                mean,
                std,
                ci95_lo,
                ci95_hi,
                p05: quantile(&sorted, 0.05),
                p50: quantile(&sorted, 0.5),
                p95: quantile(&sorted, 0.95),
                mann_whitney_p,
                ks_p,
                effect_vs_homogeneous: reference.and_then(|b| effect(values, b)),
                null_mann_whitney_p,
                null_ks_p,
                effect_vs_null: noise.and_then(|b| effect(values, b)),
            });
        }
    }
    out
}
