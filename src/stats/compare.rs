//! One group of runs against another for one metric (docs/ENSEMBLE.md §3). The design decides the
//! test: runs paired on their packing are compared by their paired differences (paired t, Wilcoxon
//! signed-rank); independent groups by Welch's t (with exact Mann-Whitney and KS beside it); a group
//! of one run by the other group's prediction interval, not its mean's confidence interval. Each
//! comparison carries its margin's equivalence test and power, and, once its family is adjusted
//! (`judge`), its verdict.

use super::analysis::Adjustment;
use super::{equivalence, ks, mann_whitney, paired, power, prediction};
use serde::Serialize;

/// How the two groups' runs relate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Each run paired with the reference's run on the same packing: a run's packing noise is in
    /// both, so their difference is the field's alone.
    Paired,
    /// Independent groups.
    Unpaired,
    /// One of the two is a single run (the regular lattice's): judged as one more draw from the other.
    OneRun,
    /// The metric is itself a difference (as `interface_excess_1`): its runs against zero.
    AgainstZero,
}

impl Design {
    pub fn name(self) -> &'static str {
        match self {
            Design::Paired => "paired",
            Design::Unpaired => "unpaired",
            Design::OneRun => "one run",
            Design::AgainstZero => "against zero",
        }
    }
}

/// What a comparison's numbers say, under the declared level and margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every run gave the same value (or every pair the same difference): the difference is
    /// exact, with no spread to test it against. Left out of the family.
    NoVariation,
    /// Beyond the noise (adjusted p below the level) and not within the margin.
    Differs,
    /// Within the margin (TOST at the level) and not beyond the noise.
    Equivalent,
    /// Both: a difference the runs resolve, smaller than the smallest that matters.
    DiffersWithinMargin,
    /// Neither: undecided at this n (`n_for_margin` says what n would decide it).
    Undecided,
    /// Not beyond the noise, and no equivalence to test: no margin was declared, or one of the two
    /// is a single run, whose spread is not known.
    NotBeyondNoise,
    /// Outside the family (against the homogeneous run): reported, not judged.
    NotJudged,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::NoVariation => "no variation",
            Verdict::Differs => "differs",
            Verdict::Equivalent => "equivalent",
            Verdict::DiffersWithinMargin => "differs within the margin",
            Verdict::Undecided => "undecided at this n",
            Verdict::NotBeyondNoise => "not beyond the noise",
            Verdict::NotJudged => "not judged",
        }
    }
}

/// One group against a reference for one metric: the group's mean less the reference's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The reference: "null", "homogeneous", "zero" or a field type.
    pub against: String,
    pub design: Design,
    /// Pairs (paired), the group's runs (unpaired, against zero), or the other group's (one run).
    pub n: usize,
    /// Mean difference (paired), difference of the means, or the one run less the group's mean.
    pub difference: f64,
    /// Its interval at the level: paired t, Welch or one-sample t; NaN for one run.
    pub ci_lo: f64,
    pub ci_hi: f64,
    /// The primary test and its two-sided p: the one the family adjusts.
    pub method: &'static str,
    pub p: Option<f64>,
    /// Paired or against zero: the signed-rank test, exact at small n.
    pub wilcoxon_p: Option<f64>,
    pub wilcoxon_exact: Option<bool>,
    /// Unpaired: Mann-Whitney U and KS, each exact at small n.
    pub mann_whitney_p: Option<f64>,
    pub mann_whitney_exact: Option<bool>,
    pub ks_p: Option<f64>,
    pub ks_exact: Option<bool>,
    /// Paired: Pearson's correlation of the pairs, how much of the noise the pairing takes out.
    pub correlation: Option<f64>,
    /// The standard deviation the test's standard error comes from: of the paired differences, or
    /// sqrt(s_a^2 + s_b^2) for independent groups of n each; NaN for one run.
    pub spread: f64,
    pub margin: Option<f64>,
    /// TOST against ±margin: below the level, the difference is within the margin.
    pub tost_p: Option<f64>,
    /// The primary test's power (two-sided, at `power_level`) to find a difference equal to the
    /// margin with this spread and n, and the n that would give it 80 %. In the family the level is
    /// the declared one over the family's size, Bonferroni's, which Holm's first step uses: a lower
    /// bound on the power of the adjusted test; outside it the level itself.
    pub power_at_margin: Option<f64>,
    pub n_for_margin: Option<usize>,
    pub power_level: Option<f64>,
    /// Whether the comparison is in the declared family, and its adjusted p-values there.
    pub in_family: bool,
    pub p_holm: Option<f64>,
    pub q_bh: Option<f64>,
    pub verdict: Verdict,
}

/// A group's runs: their values and the packing each ran on (none on the regular lattice).
#[derive(Clone, Copy, Debug)]
pub struct Runs<'a> {
    pub values: &'a [f64],
    pub packings: &'a [Option<i64>],
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The sample standard deviation, exactly 0 when all values are equal (`paired::mean_var`).
fn std(v: &[f64]) -> f64 {
    paired::mean_var(v).map_or(f64::NAN, |(_, var)| var.sqrt())
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let (ma, mb) = (mean(a), mean(b));
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let (va, vb): (f64, f64) = (a.iter().map(|x| (x - ma).powi(2)).sum(), b.iter().map(|y| (y - mb).powi(2)).sum());
    (va > 0.0 && vb > 0.0).then(|| cov / (va * vb).sqrt())
}

/// The pairs of `group` and `reference` on the same packing, if every run of the group has its
/// reference run there and there are at least two.
fn pairs(group: Runs, reference: Runs) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut out = (Vec::new(), Vec::new());
    for (x, packing) in group.values.iter().zip(group.packings) {
        let packing = (*packing)?;
        let k = reference.packings.iter().position(|p| *p == Some(packing))?;
        out.0.push(*x);
        out.1.push(reference.values[k]);
    }
    (out.0.len() >= 2).then_some(out)
}

fn blank(against: &str, design: Design, n: usize, difference: f64, margin: Option<f64>) -> Comparison {
    Comparison {
        against: against.to_string(),
        design,
        n,
        difference,
        ci_lo: f64::NAN,
        ci_hi: f64::NAN,
        method: "",
        p: None,
        wilcoxon_p: None,
        wilcoxon_exact: None,
        mann_whitney_p: None,
        mann_whitney_exact: None,
        ks_p: None,
        ks_exact: None,
        correlation: None,
        spread: f64::NAN,
        margin,
        tost_p: None,
        power_at_margin: None,
        n_for_margin: None,
        power_level: None,
        in_family: false,
        p_holm: None,
        q_bh: None,
        verdict: Verdict::NotJudged,
    }
}

fn with_power(mut c: Comparison, level: f64) -> Comparison {
    c.size(level);
    c
}

/// `group` against `reference` (named `against`) at the two-sided `level`; None when there is
/// nothing to estimate (an empty group, or one run against one run).
pub fn compare(group: Runs, reference: Runs, against: &str, level: f64, margin: Option<f64>) -> Option<Comparison> {
    let (a, b) = (group.values, reference.values);
    if a.is_empty() || b.is_empty() || (a.len() < 2 && b.len() < 2) {
        return None;
    }
    let difference = mean(a) - mean(b);
    if a.len() == 1 || b.len() == 1 {
        // One run as one more draw from the other group: its prediction interval's test.
        let (one, many) = if a.len() == 1 { (a[0], b) } else { (b[0], a) };
        let mut c = blank(against, Design::OneRun, many.len(), difference, margin);
        c.method = "prediction interval";
        c.p = prediction::prediction_p(many, one);
        if c.p.is_none() {
            c.verdict = Verdict::NoVariation;
        }
        return Some(c);
    }
    if let Some((x, y)) = pairs(group, reference) {
        let d: Vec<f64> = x.iter().zip(&y).map(|(x, y)| x - y).collect();
        let mut c = blank(against, Design::Paired, d.len(), mean(&d), margin);
        c.correlation = pearson(&x, &y);
        c.spread = std(&d);
        let Some(t) = paired::one_sample_t(&d, 1.0 - level) else {
            c.verdict = Verdict::NoVariation;
            return Some(c);
        };
        (c.ci_lo, c.ci_hi, c.method, c.p) = (t.lo, t.hi, "paired t", Some(t.p));
        if let Some(w) = paired::wilcoxon_signed_rank(&d) {
            (c.wilcoxon_p, c.wilcoxon_exact) = (Some(w.p), Some(w.exact));
        }
        c.tost_p = margin.and_then(|m| equivalence::tost_one_sample(&d, m));
        return Some(with_power(c, level));
    }
    let mut c = blank(against, Design::Unpaired, a.len(), difference, margin);
    c.spread = (std(a).powi(2) + std(b).powi(2)).sqrt();
    let Some(t) = paired::welch_t(a, b, 1.0 - level) else {
        c.verdict = Verdict::NoVariation;
        return Some(c);
    };
    (c.ci_lo, c.ci_hi, c.method, c.p) = (t.lo, t.hi, "Welch t", Some(t.p));
    if let Some(u) = mann_whitney::mann_whitney(a, b) {
        (c.mann_whitney_p, c.mann_whitney_exact) = (Some(u.p), Some(u.exact));
    }
    if let Some(k) = ks::ks_two_sample(a, b) {
        (c.ks_p, c.ks_exact) = (Some(k.p), Some(k.exact));
    }
    c.tost_p = margin.and_then(|m| equivalence::tost_welch(a, b, m));
    Some(with_power(c, level))
}

/// A metric that is itself a difference, its runs against zero.
pub fn against_zero(values: &[f64], level: f64, margin: Option<f64>) -> Option<Comparison> {
    if values.len() < 2 {
        return None;
    }
    let mut c = blank("zero", Design::AgainstZero, values.len(), mean(values), margin);
    c.spread = std(values);
    let Some(t) = paired::one_sample_t(values, 1.0 - level) else {
        c.verdict = Verdict::NoVariation;
        return Some(c);
    };
    (c.ci_lo, c.ci_hi, c.method, c.p) = (t.lo, t.hi, "one-sample t", Some(t.p));
    if let Some(w) = paired::wilcoxon_signed_rank(values) {
        (c.wilcoxon_p, c.wilcoxon_exact) = (Some(w.p), Some(w.exact));
    }
    c.tost_p = margin.and_then(|m| equivalence::tost_one_sample(values, m));
    Some(with_power(c, level))
}

impl Comparison {
    /// The margin's power and sample size at `level` for the spread, where both are known.
    pub fn size(&mut self, level: f64) {
        if let Some(margin) = self.margin
            && self.spread.is_finite()
            && self.spread > 0.0
        {
            self.power_at_margin = power::paired_t_power(self.n, margin / self.spread, level);
            self.n_for_margin = power::paired_t_sample_size(margin / self.spread, level, 0.8);
            self.power_level = Some(level);
        }
    }

    /// The family's adjusted p under the declared adjustment (none outside the family).
    pub fn adjusted(&self, adjust: Adjustment) -> Option<f64> {
        match adjust {
            Adjustment::Holm => self.p_holm,
            Adjustment::Bh => self.q_bh,
        }
    }

    /// Whether it can join a family: a p-value to adjust (not a group without variation).
    pub fn testable(&self) -> bool {
        self.p.is_some() && self.verdict != Verdict::NoVariation
    }

    /// The verdict, once the family's adjusted p-values are in: beyond the noise where the declared
    /// adjustment's value is below the level; within the margin where TOST's p is.
    pub fn judge(&mut self, adjusted: Option<f64>, level: f64) {
        if self.verdict == Verdict::NoVariation || !self.in_family {
            return;
        }
        let beyond = adjusted.is_some_and(|p| p < level);
        let within = self.tost_p.is_some_and(|p| p < level);
        let testable = self.tost_p.is_some();
        self.verdict = match (beyond, within) {
            (true, false) => Verdict::Differs,
            (false, true) => Verdict::Equivalent,
            (true, true) => Verdict::DiffersWithinMargin,
            (false, false) if testable => Verdict::Undecided,
            (false, false) => Verdict::NotBeyondNoise,
        };
    }

    /// Beyond the noise: in the family and judged a difference.
    pub fn beyond_noise(&self) -> Option<bool> {
        self.in_family.then_some(matches!(self.verdict, Verdict::Differs | Verdict::DiffersWithinMargin))
    }
}
