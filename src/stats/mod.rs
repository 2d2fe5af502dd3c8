//! Ensemble statistics over many job outcomes (docs/ENSEMBLE.md §3): per group (field type x parameter
//! point; [sample] points are pooled within their grid/zip cell) and metric, n, mean, standard
//! deviation, the Student-t interval of the mean, the prediction interval of one more run and the
//! 5/50/95 % quantiles; each field type against the homogeneous run of the same point and against
//! the null group (the discretisation's own noise, `[null]`), paired on the packing where the design
//! pairs (`compare`); the declared family's p-values adjusted (Holm, Benjamini-Hochberg), each
//! comparison's verdict under its margin, and the campaign's claims (`claims`). Pure functions; no I/O.

pub mod analysis;
pub mod ballistic;
pub mod claims;
pub mod compare;
pub mod equivalence;
pub mod ks;
pub mod mann_whitney;
pub mod multiplicity;
pub mod paired;
pub mod power;
pub mod prediction;
pub mod richardson;

/// The field name of the null group's jobs (the campaign's `[null]`).
pub const NULL_FIELD: &str = "null";

use analysis::{Adjustment, Against, Analysis};
use claims::ClaimResult;
use compare::{Comparison, Runs};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// The field type every field is also compared with: the paper's reference, the material without
/// heterogeneity on the regular lattice.
pub const HOMOGENEOUS: &str = "homogeneous";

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
    /// The packing the run's particles sit on (its jitter seed; none on the regular lattice): runs
    /// of two groups on the same packing are a pair.
    pub packing: Option<i64>,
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
    /// The Student-t interval of the mean at the analysis's level; NaN for one run or no variation.
    pub ci_lo: f64,
    pub ci_hi: f64,
    /// The interval that holds one more run of the group at the level; NaN as above.
    pub pi_lo: f64,
    pub pi_hi: f64,
    /// At least two runs, all the same value: no interval, and no test can use the group's spread.
    pub no_variation: bool,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    /// Against the homogeneous run of the same point (none for it, the null, or without one).
    pub vs_homogeneous: Option<Comparison>,
    /// Against the null group of the same point (none for the null itself, or without one).
    pub vs_null: Option<Comparison>,
}

/// The statistics of a campaign: per group and metric, and per claim and point.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Statistics {
    pub level: f64,
    pub adjust: Adjustment,
    /// Comparisons in the family, and those left out of it for want of variation.
    pub family_size: usize,
    pub left_out: Vec<String>,
    pub rows: Vec<MetricStats>,
    pub claims: Vec<ClaimResult>,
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

/// Mean, standard deviation and the t interval of the mean at `confidence` (NaN below two values or
/// without spread: `paired::mean_var` makes the spread exactly 0 when all values are equal).
fn describe(values: &[f64], confidence: f64) -> (f64, f64, f64, f64) {
    let Some((mean, var)) = paired::mean_var(values) else {
        return (values.iter().sum::<f64>() / values.len() as f64, f64::NAN, f64::NAN, f64::NAN);
    };
    let (lo, hi) = paired::one_sample_t(values, confidence).map_or((f64::NAN, f64::NAN), |t| (t.lo, t.hi));
    (mean, var.sqrt(), lo, hi)
}

/// A group's runs of one metric: values and packings.
#[derive(Clone, Debug, Default)]
struct Group {
    values: Vec<f64>,
    packings: Vec<Option<i64>>,
}

impl Group {
    fn runs(&self) -> Runs<'_> {
        Runs { values: &self.values, packings: &self.packings }
    }
}

type Groups = BTreeMap<(String, String), BTreeMap<String, Group>>;

fn groups_of(outcomes: &[Outcome]) -> Groups {
    let mut groups = Groups::new();
    let mut counted = BTreeSet::new();
    for o in outcomes.iter().filter(|o| o.ok) {
        // Copies of one simulation are one sample, not n with std 0 and a p-value.
        if !counted.insert((o.field.as_str(), o.point.as_str(), o.run.as_str())) {
            continue;
        }
        let group = groups.entry((o.field.clone(), o.point.clone())).or_default();
        for (metric, &value) in &o.metrics {
            if value.is_finite() {
                let g = group.entry(metric.clone()).or_default();
                g.values.push(value);
                g.packings.push(o.packing);
            }
        }
    }
    groups
}

/// Statistics of every metric for every (field, point) group, groups in sorted order, judged under
/// `analysis`.
pub fn aggregate(outcomes: &[Outcome], analysis: &Analysis) -> Statistics {
    let confidence = 1.0 - analysis.level;
    let groups = groups_of(outcomes);
    let get = |field: &str, point: &str, metric: &str| {
        groups.get(&(field.to_string(), point.to_string())).and_then(|g| g.get(metric)).filter(|g| !g.values.is_empty())
    };
    let margin = |metric: &str| analysis.margins.get(metric).copied();
    // The family's metrics: the declared ones and every claim's.
    let family: BTreeSet<&str> =
        analysis.metrics.iter().chain(analysis.claims.iter().map(|c| &c.metric)).map(String::as_str).collect();
    let mut rows = Vec::new();
    for ((field, point), metrics) in &groups {
        for (metric, group) in metrics {
            let values = &group.values;
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let (mean, std, ci_lo, ci_hi) = describe(values, confidence);
            let (pi_lo, pi_hi) = if std > 0.0 {
                prediction::prediction_interval(values, confidence).unwrap_or((f64::NAN, f64::NAN))
            } else {
                (f64::NAN, f64::NAN)
            };
            // Reported beside the null's, outside the family: the regular lattice is one run.
            let vs_homogeneous = (field != HOMOGENEOUS && field != NULL_FIELD)
                .then(|| get(HOMOGENEOUS, point, metric))
                .flatten()
                .and_then(|h| compare::compare(group.runs(), h.runs(), HOMOGENEOUS, analysis.level, margin(metric)));
            let vs_null = (field != NULL_FIELD)
                .then(|| get(NULL_FIELD, point, metric))
                .flatten()
                .and_then(|n| compare::compare(group.runs(), n.runs(), NULL_FIELD, analysis.level, margin(metric)))
                .map(|mut c| {
                    c.in_family = family.contains(metric.as_str()) && c.testable();
                    c
                });
            rows.push(MetricStats {
                field: field.clone(),
                point: point.clone(),
                metric: metric.clone(),
                n: values.len(),
                mean,
                std,
                ci_lo,
                ci_hi,
                pi_lo,
                pi_hi,
                no_variation: values.len() >= 2 && std == 0.0,
                p05: quantile(&sorted, 0.05),
                p50: quantile(&sorted, 0.5),
                p95: quantile(&sorted, 0.95),
                vs_homogeneous,
                vs_null,
            });
        }
    }
    // The claims' own comparisons: against another field or zero they join the family; against the
    // null they are the family's comparison at the claim's margin.
    let points: BTreeSet<&str> = groups.keys().map(|(_, p)| p.as_str()).collect();
    let mut extra: Vec<(usize, String, String, Comparison)> = Vec::new();
    for (k, claim) in analysis.claims.iter().enumerate() {
        for point in &points {
            for field in &claim.fields {
                let Some(group) = get(field, point, &claim.metric) else { continue };
                let c = match &claim.against {
                    Against::Zero => compare::against_zero(&group.values, analysis.level, Some(claim.margin)),
                    Against::Null | Against::Field(_) => {
                        get(claim.against.name(), point, &claim.metric).and_then(|r| {
                            compare::compare(
                                group.runs(),
                                r.runs(),
                                claim.against.name(),
                                analysis.level,
                                Some(claim.margin),
                            )
                        })
                    }
                };
                if let Some(mut c) = c {
                    c.in_family = claim.against != Against::Null && c.testable();
                    extra.push((k, point.to_string(), field.clone(), c));
                }
            }
        }
    }
    // Adjust the family.
    let mut members: Vec<&mut Comparison> = rows
        .iter_mut()
        .filter_map(|r| r.vs_null.as_mut())
        .chain(extra.iter_mut().map(|e| &mut e.3))
        .filter(|c| c.in_family)
        .collect();
    let raw: Vec<f64> = members.iter().map(|c| c.p.unwrap_or(f64::NAN)).collect();
    let (holm, bh) = (multiplicity::holm(&raw), multiplicity::benjamini_hochberg(&raw));
    let family_size = members.len();
    for (c, (h, q)) in members.iter_mut().zip(holm.into_iter().zip(bh)) {
        (c.p_holm, c.q_bh) = (Some(h), Some(q));
        c.size(analysis.level / family_size as f64);
        let adjusted = c.adjusted(analysis.adjust);
        c.judge(adjusted, analysis.level);
    }
    let left_out: Vec<String> = rows
        .iter()
        .filter(|r| r.vs_null.as_ref().is_some_and(|c| !c.testable()) && family.contains(r.metric.as_str()))
        .map(|r| {
            format!(
                "{} {}{}",
                r.field,
                r.metric,
                if r.point.is_empty() { String::new() } else { format!(" at {}", r.point) }
            )
        })
        .collect();
    // The claims against the null take the family's adjusted p of their comparison.
    for (k, point, field, c) in extra.iter_mut() {
        if analysis.claims[*k].against == Against::Null {
            let member = rows
                .iter()
                .find(|r| r.field == *field && r.point == *point && r.metric == analysis.claims[*k].metric)
                .and_then(|r| r.vs_null.as_ref());
            if let Some(m) = member.filter(|m| m.in_family) {
                (c.in_family, c.p_holm, c.q_bh) = (true, m.p_holm, m.q_bh);
                c.size(analysis.level / family_size as f64);
                let adjusted = c.adjusted(analysis.adjust);
                c.judge(adjusted, analysis.level);
            }
        }
    }
    let mut claims = Vec::new();
    for (k, claim) in analysis.claims.iter().enumerate() {
        for point in &points {
            let fields = claim
                .fields
                .iter()
                .map(|f| {
                    let c = extra.iter().find(|e| e.0 == k && e.1 == *point && e.2 == *f).map(|e| e.3.clone());
                    (f.clone(), c)
                })
                .collect();
            claims.push(claims::judge(claim, point, fields));
        }
    }
    Statistics { level: analysis.level, adjust: analysis.adjust, family_size, left_out, rows, claims }
}
