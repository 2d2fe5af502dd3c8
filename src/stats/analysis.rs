//! What a campaign's statistics judge, declared in its file before the runs (`[analysis]`,
//! docs/ENSEMBLE.md §3): the level, the adjustment of the family's p-values, the metrics of the
//! family, each metric's margin (the smallest difference that matters, in its unit) and the claims.

use serde::Serialize;
use std::collections::BTreeMap;

/// How the family's p-values are adjusted for "beyond the noise".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Adjustment {
    /// Holm's step-down: the chance of any false finding in the family stays below the level.
    #[default]
    Holm,
    /// Benjamini-Hochberg: the expected share of false findings among the findings stays below it.
    Bh,
}

/// What a claim says of its fields against its reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    /// No difference that matters: within the margin (TOST).
    Equivalent,
    /// Above the reference by at least a significant amount, and not within the margin.
    Greater,
    Less,
    /// A difference either way.
    Differs,
}

/// What a claim's fields are compared with.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub enum Against {
    /// The null group of the same point: the packing's noise.
    Null,
    /// Zero: the metric is already a difference (as `interface_excess_1`).
    Zero,
    /// Another field type of the same point.
    Field(String),
}

impl Against {
    pub fn name(&self) -> &str {
        match self {
            Against::Null => super::NULL_FIELD,
            Against::Zero => "zero",
            Against::Field(f) => f,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    pub name: String,
    pub metric: String,
    pub fields: Vec<String>,
    pub against: Against,
    pub expect: Expect,
    pub margin: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The two-sided level of every test, TOST's included.
    pub level: f64,
    pub adjust: Adjustment,
    /// The metrics of the family (field type x metric against the null at each point).
    pub metrics: Vec<String>,
    pub margins: BTreeMap<String, f64>,
    pub claims: Vec<Claim>,
}

impl Default for Analysis {
    /// 5 %, Holm, every response of the target, no margins and no claims.
    fn default() -> Self {
        Analysis {
            level: 0.05,
            adjust: Adjustment::Holm,
            metrics: crate::metrics::columns::responses().map(String::from).collect(),
            margins: BTreeMap::new(),
            claims: Vec::new(),
        }
    }
}
