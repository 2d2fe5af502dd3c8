//! Ensemble statistics over many job outcomes (docs/MODEL.md §9): per group (field type x parameter
//! point; [sample] points are pooled within their grid/zip cell) and metric, n, mean, standard
//! deviation, the Student-t 95 % interval of the mean and the 5/50/95 % quantiles; each field type
//! against the homogeneous baseline of the same point by Mann-Whitney U and two-sample
//! Kolmogorov-Smirnov p-values. Pure functions; no I/O.

pub mod ballistic;
pub mod richardson;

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
        let baseline = groups.get(&("homogeneous".to_string(), point.clone()));
        for (metric, values) in metrics {
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let (mean, std, ci95_lo, ci95_hi) = describe(values);
            let reference = baseline.filter(|_| field != "homogeneous").and_then(|b| b.get(metric));
            let (mann_whitney_p, ks_p) = match reference {
                Some(base) if base.len() >= 2 && values.len() >= 2 => (
                    // The normal approximation with continuity correction (as scipy's "asymptotic"):
                    // statrs 0.19's exact branch returns the complement for equal group sizes.
                    mannwhitneyu(
                        values,
                        base,
                        MannWhitneyUMethod::AsymptoticInclContinuityCorrection,
                        Alternative::TwoSided,
                    )
                    .ok()
                    .map(|r| r.1),
                    Some(ks_two_sample_p(values, base)),
                ),
                _ => (None, None),
            };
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
            });
        }
    }
    out
}
