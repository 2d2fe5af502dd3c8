//! The campaign file's `[analysis]` section: how the statistics judge the groups, declared before the
//! runs (docs/ENSEMBLE.md §3). Validated into `stats::analysis::Analysis`; every error names the key.

use super::spec::{CampaignFile, NULL_FIELD, scene_key};
use crate::metrics::columns::metric_names;
use crate::stats::analysis::{Adjustment, Against, Analysis, Claim, Expect};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisFile {
    /// Two-sided level of every test (default 0.05).
    pub level: Option<f64>,
    /// "holm" (default) or "bh".
    #[serde(default)]
    pub adjust: Adjustment,
    /// The family's metrics (default: every response, `metrics::columns::responses`).
    pub metrics: Option<Vec<String>>,
    /// Per metric, the smallest difference that matters, in the metric's unit.
    #[serde(default)]
    pub margins: BTreeMap<String, f64>,
    #[serde(default)]
    pub claims: Vec<ClaimFile>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimFile {
    pub name: String,
    pub metric: String,
    pub fields: Vec<String>,
    /// "null", "zero", or a field type of the campaign.
    pub against: String,
    pub expect: Expect,
    /// The claim's own margin; without one, `[analysis.margins]`'s for its metric.
    pub margin: Option<f64>,
}

/// The field types the campaign runs: its grid's or zip's, else its [set]'s or its scene's one.
fn fields_of(file: &CampaignFile) -> Vec<String> {
    let listed = file.grid.iter().chain(&file.zip).find(|(k, _)| scene_key(k) == "heterogeneity.field");
    match listed {
        Some((_, values)) => values.iter().filter_map(|v| v.as_str().map(String::from)).collect(),
        None => file
            .set
            .get("heterogeneity.field")
            .and_then(|v| v.as_str())
            .map_or_else(|| vec!["homogeneous".to_string()], |f| vec![f.to_string()]),
    }
}

pub fn validate(file: &AnalysisFile, campaign: &CampaignFile, has_null: bool) -> Result<Analysis, String> {
    let known = |m: &str| metric_names().any(|n| n == m);
    let names = || metric_names().collect::<Vec<_>>().join(", ");
    let mut analysis = Analysis { adjust: file.adjust, ..Analysis::default() };
    if let Some(level) = file.level {
        if !(level > 0.0 && level < 0.5) {
            return Err(format!("[analysis] level = {level}: expected a two-sided level in (0, 0.5), as 0.05"));
        }
        analysis.level = level;
    }
    if let Some(metrics) = &file.metrics {
        if let Some(bad) = metrics.iter().find(|m| !known(m)) {
            return Err(format!("[analysis] metrics: {bad:?} is not a metric; the metrics are {}", names()));
        }
        if metrics.is_empty() {
            return Err("[analysis] metrics = []: expected at least one metric (or leave it out for all)".into());
        }
        analysis.metrics = metrics.clone();
    }
    for (metric, &margin) in &file.margins {
        if !known(metric) {
            return Err(format!("[analysis.margins] {metric:?}: not a metric; the metrics are {}", names()));
        }
        if !(margin.is_finite() && margin > 0.0) {
            return Err(format!(
                "[analysis.margins] {metric:?} = {margin}: expected a positive difference in the metric's unit"
            ));
        }
    }
    analysis.margins = file.margins.clone();
    let fields = fields_of(campaign);
    for (k, claim) in file.claims.iter().enumerate() {
        let at = format!("[[analysis.claims]] {} ({:?})", k + 1, claim.name);
        if !known(&claim.metric) {
            return Err(format!("{at} metric = {:?}: not a metric; the metrics are {}", claim.metric, names()));
        }
        if claim.fields.is_empty() {
            return Err(format!("{at} fields = []: expected the field types the claim is about"));
        }
        if let Some(bad) = claim.fields.iter().find(|f| !fields.contains(f)) {
            return Err(format!("{at} fields: {bad:?} is not a field type of this campaign ({})", fields.join(", ")));
        }
        let against = match claim.against.as_str() {
            NULL_FIELD if has_null => Against::Null,
            NULL_FIELD => return Err(format!("{at} against = \"null\": the campaign has no [null] group")),
            "zero" => Against::Zero,
            f if fields.iter().any(|g| g == f) && !claim.fields.iter().any(|g| g == f) => Against::Field(f.into()),
            f => {
                return Err(format!(
                    "{at} against = {f:?}: expected \"null\", \"zero\" or a field type of this campaign not among \
                     the claim's fields ({})",
                    fields.join(", ")
                ));
            }
        };
        let margin = match claim.margin.or_else(|| file.margins.get(&claim.metric).copied()) {
            Some(m) if m.is_finite() && m > 0.0 => m,
            Some(m) => return Err(format!("{at} margin = {m}: expected a positive difference in the metric's unit")),
            None => {
                return Err(format!(
                    "{at}: no margin for {:?}; give the claim a margin or [analysis.margins] one, chosen before the runs",
                    claim.metric
                ));
            }
        };
        analysis.claims.push(Claim {
            name: claim.name.clone(),
            metric: claim.metric.clone(),
            fields: claim.fields.clone(),
            against,
            expect: claim.expect,
            margin,
        });
    }
    Ok(analysis)
}

/// The analysis a results directory's campaign declares (its copy, `campaign.toml`), read without its
/// scene, whose path is relative to the original file; the default analysis where there is no copy
/// (a directory `simulate` wrote).
pub fn of_results(dir: &std::path::Path) -> Result<Analysis, super::CampaignError> {
    let path = dir.join("campaign.toml");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Analysis::default()),
        Err(source) => return Err(super::CampaignError::Io { path, source }),
    };
    let bad = |message: String| super::CampaignError::Invalid { path: path.clone(), message };
    let file: CampaignFile = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    validate(&file.analysis, &file, file.null.is_some()).map_err(bad)
}
