//! The statistics as tables, one list of columns for CSV and Parquet alike: `stats` (one row per
//! group x metric, its comparisons with the homogeneous run and the null group) and `claims` (one
//! row per claim x point x field type). Column names carry no unit: a metric's values are in the
//! metric's unit, p-values in [0, 1].

use crate::stats::compare::Comparison;
use crate::stats::{MetricStats, Statistics};

/// A column's values: text, numbers (NaN for none), optional numbers, counts or flags.
pub enum Values {
    Text(Vec<String>),
    Number(Vec<f64>),
    Optional(Vec<Option<f64>>),
    Count(Vec<Option<u64>>),
    Flag(Vec<Option<bool>>),
}

impl Values {
    /// A cell as CSV shows it: none is empty.
    pub fn cell(&self, row: usize) -> String {
        let opt = |v: Option<String>| v.unwrap_or_default();
        match self {
            Values::Text(v) => v[row].clone(),
            Values::Number(v) => format!("{}", v[row]),
            Values::Optional(v) => opt(v[row].map(|x| format!("{x}"))),
            Values::Count(v) => opt(v[row].map(|x| x.to_string())),
            Values::Flag(v) => opt(v[row].map(|x| x.to_string())),
        }
    }
}

pub type Table = Vec<(String, Values)>;

/// A comparison's columns, each name prefixed (`null_`, `homogeneous_`, or none for a claim's).
fn comparison_columns(prefix: &str, of: &[Option<&Comparison>], table: &mut Table) {
    let text =
        |f: &dyn Fn(&Comparison) -> String| Values::Text(of.iter().map(|c| c.map_or(String::new(), f)).collect());
    let number = |f: &dyn Fn(&Comparison) -> Option<f64>| Values::Optional(of.iter().map(|c| c.and_then(f)).collect());
    let finite = |x: f64| x.is_finite().then_some(x);
    let columns: Vec<(&str, Values)> = vec![
        ("design", text(&|c| c.design.name().into())),
        ("n", Values::Count(of.iter().map(|c| c.map(|c| c.n as u64)).collect())),
        ("difference", number(&|c| Some(c.difference))),
        ("ci_lo", number(&|c| finite(c.ci_lo))),
        ("ci_hi", number(&|c| finite(c.ci_hi))),
        ("method", text(&|c| c.method.into())),
        ("p", number(&|c| c.p)),
        ("p_holm", number(&|c| c.p_holm)),
        ("q_bh", number(&|c| c.q_bh)),
        ("in_family", Values::Flag(of.iter().map(|c| c.map(|c| c.in_family)).collect())),
        ("beyond_noise", Values::Flag(of.iter().map(|c| c.and_then(|c| c.beyond_noise())).collect())),
        ("wilcoxon_p", number(&|c| c.wilcoxon_p)),
        (
            "wilcoxon_method",
            text(&|c| c.wilcoxon_exact.map_or("", |e| if e { "exact" } else { "normal approximation" }).into()),
        ),
        ("mann_whitney_p", number(&|c| c.mann_whitney_p)),
        (
            "mann_whitney_method",
            text(&|c| c.mann_whitney_exact.map_or("", |e| if e { "exact" } else { "normal approximation" }).into()),
        ),
        ("ks_p", number(&|c| c.ks_p)),
        ("ks_method", text(&|c| c.ks_exact.map_or("", |e| if e { "exact" } else { "asymptotic" }).into())),
        ("correlation", number(&|c| c.correlation)),
        ("spread", number(&|c| finite(c.spread))),
        ("margin", number(&|c| c.margin)),
        ("tost_p", number(&|c| c.tost_p)),
        ("power_at_margin", number(&|c| c.power_at_margin)),
        ("n_for_margin", Values::Count(of.iter().map(|c| c.and_then(|c| c.n_for_margin.map(|n| n as u64))).collect())),
        ("power_level", number(&|c| c.power_level)),
        ("verdict", text(&|c| c.verdict.name().into())),
    ];
    table.extend(columns.into_iter().map(|(name, values)| (format!("{prefix}{name}"), values)));
}

/// stats: one row per group x metric.
pub fn stats(s: &Statistics) -> Table {
    let rows = &s.rows;
    let text = |f: &dyn Fn(&MetricStats) -> String| Values::Text(rows.iter().map(f).collect());
    let number = |f: &dyn Fn(&MetricStats) -> f64| Values::Number(rows.iter().map(f).collect());
    let mut table: Table = vec![
        ("field".into(), text(&|r| r.field.clone())),
        ("point".into(), text(&|r| r.point.clone())),
        ("metric".into(), text(&|r| r.metric.clone())),
        ("n".into(), Values::Count(rows.iter().map(|r| Some(r.n as u64)).collect())),
        ("mean".into(), number(&|r| r.mean)),
        ("std".into(), number(&|r| r.std)),
        ("variation".into(), text(&|r| if r.no_variation { "none".into() } else { String::new() })),
        ("ci_lo".into(), number(&|r| r.ci_lo)),
        ("ci_hi".into(), number(&|r| r.ci_hi)),
        ("pi_lo".into(), number(&|r| r.pi_lo)),
        ("pi_hi".into(), number(&|r| r.pi_hi)),
        ("p05".into(), number(&|r| r.p05)),
        ("p50".into(), number(&|r| r.p50)),
        ("p95".into(), number(&|r| r.p95)),
    ];
    let null: Vec<Option<&Comparison>> = rows.iter().map(|r| r.vs_null.as_ref()).collect();
    let homogeneous: Vec<Option<&Comparison>> = rows.iter().map(|r| r.vs_homogeneous.as_ref()).collect();
    comparison_columns("null_", &null, &mut table);
    comparison_columns("homogeneous_", &homogeneous, &mut table);
    table
}

/// claims: one row per claim x point x field type, the claim's verdict on each.
pub fn claims(s: &Statistics) -> Table {
    let rows: Vec<(&crate::stats::claims::ClaimResult, &str, Option<&Comparison>)> =
        s.claims.iter().flat_map(|c| c.fields.iter().map(move |(f, cmp)| (c, f.as_str(), cmp.as_ref()))).collect();
    let text = |f: &dyn Fn(&crate::stats::claims::ClaimResult, &str) -> String| {
        Values::Text(rows.iter().map(|(c, field, _)| f(c, field)).collect())
    };
    let mut table: Table = vec![
        ("claim".into(), text(&|c, _| c.claim.name.clone())),
        ("point".into(), text(&|c, _| c.point.clone())),
        ("metric".into(), text(&|c, _| c.claim.metric.clone())),
        ("field".into(), text(&|_, f| f.to_string())),
        ("against".into(), text(&|c, _| c.claim.against.name().to_string())),
        ("expect".into(), text(&|c, _| crate::scene::file_name(&c.claim.expect))),
        ("claim_verdict".into(), text(&|c, _| c.verdict.name().to_string())),
    ];
    let of: Vec<Option<&Comparison>> = rows.iter().map(|r| r.2).collect();
    comparison_columns("", &of, &mut table);
    table
}

/// A table as CSV text, the header first.
pub fn csv(table: &Table) -> String {
    let height = table.first().map_or(0, |(_, v)| len(v));
    let header = table.iter().map(|(name, _)| name.clone()).collect::<Vec<_>>();
    let rows = (0..height).map(|r| table.iter().map(|(_, v)| v.cell(r)).collect::<Vec<_>>());
    super::csv_text::csv_text(std::iter::once(header).chain(rows))
}

fn len(v: &Values) -> usize {
    match v {
        Values::Text(v) => v.len(),
        Values::Number(v) => v.len(),
        Values::Optional(v) => v.len(),
        Values::Count(v) => v.len(),
        Values::Flag(v) => v.len(),
    }
}
