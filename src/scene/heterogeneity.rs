//! The `[heterogeneity]` section of a scene: field type, factor distribution, channel, selection
//! noise and seed; validated into `heterogeneity::FieldSpec`.

use super::{Invalid, invalid};
use crate::heterogeneity::{
    Channel, FactorDistribution, FieldSpec, FieldType, GrainShape, GrainSpec, LaminarAxis, NoiseKind,
};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DistributionFile {
    Uniform,
    TruncatedNormal,
    Lognormal,
    Pores,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HeterogeneityFile {
    pub field: FieldType,
    #[serde(default = "uniform")]
    pub distribution: DistributionFile,
    /// Uniform: factors on [1 - amplitude, 1 + amplitude].
    pub amplitude: Option<f64>,
    /// Truncated normal and lognormal: the standard deviation (of ln xi for the lognormal).
    pub std_dev: Option<f64>,
    /// Truncated normal: the bounds (default 1 -/+ 3 std_dev, the lower at least 0.02).
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    /// Pores: the fraction of the selected particles that are pores, and their factor (default 1e-3).
    pub pore_fraction: Option<f64>,
    pub pore_factor: Option<f64>,
    /// Projections: fraction of the columns, or of the laminar projection's extruded cells, the noise
    /// selects (default 0.3).
    pub selected_fraction: Option<f64>,
    /// Feature size of the selection noise (m, default 10 particle spacings).
    pub feature_size_m: Option<f64>,
    #[serde(default = "fbm")]
    pub noise: NoiseKind,
    #[serde(default = "four")]
    pub octaves: usize,
    #[serde(default = "weights")]
    pub channel: Channel,
    /// Laminar projection: the in-plane axis ("x" or "y", default "y") the field is extruded along.
    pub laminar_axis: Option<LaminarAxis>,
    /// Transition layer: "fine" (grains of 3 to 4 spacings) or "coarse" (6 to 8), or the explicit
    /// diameter range below.
    pub grading: Option<Grading>,
    pub grain_min_diameter_m: Option<f64>,
    pub grain_max_diameter_m: Option<f64>,
    /// Transition layer: target volume fraction of the grains (default 0.35).
    pub grain_volume_fraction: Option<f64>,
    /// Transition layer: "rounded" (default) or "sharp".
    pub grain_shape: Option<GrainShape>,
    /// Seed of the field's random streams (campaigns set it per job).
    #[serde(default)]
    pub seed: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Grading {
    Fine,
    Coarse,
}

fn uniform() -> DistributionFile {
    DistributionFile::Uniform
}
fn fbm() -> NoiseKind {
    NoiseKind::Fbm
}
fn four() -> usize {
    4
}
fn weights() -> Channel {
    Channel::Weights
}

pub fn validate(h: &HeterogeneityFile, spacing: f64) -> Result<FieldSpec, Invalid> {
    let key = |k: &str| format!("[heterogeneity] {k}");
    let only = |k: &str, given: bool, applies: bool, to: &str| {
        if given && !applies { Err(invalid(key(k), "given", format!("applies to {to} only"))) } else { Ok(()) }
    };
    use DistributionFile as D;
    let d = h.distribution;
    only("amplitude", h.amplitude.is_some(), d == D::Uniform, "distribution = \"uniform\"")?;
    only(
        "std_dev",
        h.std_dev.is_some(),
        matches!(d, D::TruncatedNormal | D::Lognormal),
        "the truncated normal and lognormal",
    )?;
    only("lower", h.lower.is_some(), d == D::TruncatedNormal, "the truncated normal")?;
    only("upper", h.upper.is_some(), d == D::TruncatedNormal, "the truncated normal")?;
    only("pore_fraction", h.pore_fraction.is_some(), d == D::Pores, "distribution = \"pores\"")?;
    only("pore_factor", h.pore_factor.is_some(), d == D::Pores, "distribution = \"pores\"")?;
    let projection = matches!(h.field, FieldType::DepthProjection | FieldType::LaminarProjection);
    only("selected_fraction", h.selected_fraction.is_some(), projection, "the depth and laminar projections")?;
    only("feature_size_m", h.feature_size_m.is_some(), projection, "the depth and laminar projections")?;
    let laminar = h.field == FieldType::LaminarProjection;
    only("laminar_axis", h.laminar_axis.is_some(), laminar, "field = \"laminar_projection\"")?;
    let required = |k: &str, v: Option<f64>| {
        v.ok_or_else(|| invalid(key(k), "missing", format!("required by distribution = {}", super::file_value(&d))))
    };
    let distribution = match d {
        // The homogeneous field draws nothing: its distribution is never sampled.
        _ if h.field == FieldType::Homogeneous => FactorDistribution::Uniform { amplitude: h.amplitude.unwrap_or(0.0) },
        D::Uniform => {
            let a = required("amplitude", h.amplitude)?;
            // a < 1 keeps every factor positive; the largest is the paper's near-zero-mass test 0.9.
            if !(a > 0.0 && a < 1.0) {
                return Err(invalid(
                    key("amplitude"),
                    a,
                    "must be within (0, 1): factors on [1 - a, 1 + a] stay positive",
                ));
            }
            FactorDistribution::Uniform { amplitude: a }
        }
        D::TruncatedNormal => {
            let s = required("std_dev", h.std_dev)?;
            if !(s.is_finite() && s > 0.0) {
                return Err(invalid(key("std_dev"), s, "must be positive and finite"));
            }
            let lower = h.lower.unwrap_or((1.0 - 3.0 * s).max(0.02));
            let upper = h.upper.unwrap_or(1.0 + 3.0 * s);
            if !(lower > 0.0 && lower < 1.0 && upper > 1.0 && upper.is_finite()) {
                return Err(invalid(key("lower"), (lower, upper), "need 0 < lower < 1 < upper"));
            }
            FactorDistribution::TruncatedNormal { std_dev: s, lower, upper }
        }
        D::Lognormal => {
            let s = required("std_dev", h.std_dev)?;
            if !(s > 0.0 && s <= 2.0) {
                return Err(invalid(key("std_dev"), s, "must be within (0, 2] (of ln xi)"));
            }
            FactorDistribution::LogNormal { sigma: s }
        }
        D::Pores => {
            let fraction = required("pore_fraction", h.pore_fraction)?;
            if !(fraction > 0.0 && fraction < 1.0) {
                return Err(invalid(key("pore_fraction"), fraction, "must be within (0, 1)"));
            }
            let factor = h.pore_factor.unwrap_or(1e-3);
            if !(factor > 0.0 && factor < 1.0) {
                return Err(invalid(key("pore_factor"), factor, "must be within (0, 1): a pore keeps a little mass"));
            }
            FactorDistribution::Pores { fraction, factor }
        }
    };
    let selected_fraction = h.selected_fraction.unwrap_or(0.3);
    if !(selected_fraction > 0.0 && selected_fraction <= 1.0) {
        return Err(invalid(key("selected_fraction"), selected_fraction, "must be within (0, 1]"));
    }
    let feature_size = h.feature_size_m.unwrap_or(10.0 * spacing);
    if !(feature_size.is_finite() && feature_size > 0.0) {
        return Err(invalid(key("feature_size_m"), feature_size, "must be positive and finite"));
    }
    let transition = h.field == FieldType::TransitionLayer;
    let to = "field = \"transition_layer\"";
    only("grading", h.grading.is_some(), transition, to)?;
    only("grain_min_diameter_m", h.grain_min_diameter_m.is_some(), transition, to)?;
    only("grain_max_diameter_m", h.grain_max_diameter_m.is_some(), transition, to)?;
    only("grain_volume_fraction", h.grain_volume_fraction.is_some(), transition, to)?;
    if h.grain_shape.is_some() && !transition {
        return Err(invalid(key("grain_shape"), "given", format!("applies to {to} only")));
    }
    let grains = if transition { Some(validate_grains(h, spacing)?) } else { None };
    if !(1..=16).contains(&h.octaves) {
        return Err(invalid(key("octaves"), h.octaves, "must be within [1, 16]"));
    }
    Ok(FieldSpec {
        field: h.field,
        distribution,
        channel: h.channel,
        selected_fraction,
        feature_size,
        noise: h.noise,
        octaves: h.octaves,
        laminar_axis: h.laminar_axis.unwrap_or_default(),
        grains,
        seed: h.seed,
    })
}

fn validate_grains(h: &HeterogeneityFile, spacing: f64) -> Result<GrainSpec, Invalid> {
    let key = |k: &str| format!("[heterogeneity] {k}");
    let (min, max) = match (h.grading, h.grain_min_diameter_m, h.grain_max_diameter_m) {
        (Some(Grading::Fine), None, None) => (3.0 * spacing, 4.0 * spacing),
        (Some(Grading::Coarse), None, None) => (6.0 * spacing, 8.0 * spacing),
        (None, Some(min), Some(max)) => (min, max),
        (None, None, None) => {
            let coarse = GrainSpec::coarse(spacing);
            (coarse.min_diameter, coarse.max_diameter)
        }
        _ => {
            return Err(invalid(
                key("grading"),
                (h.grading, h.grain_min_diameter_m, h.grain_max_diameter_m),
                "give grading, or both grain_min_diameter_m and grain_max_diameter_m",
            ));
        }
    };
    // A grain narrower than 3 spacings holds too few particles to have a shape.
    if !(min >= 3.0 * spacing * (1.0 - 1e-9) && max >= min && max.is_finite()) {
        return Err(invalid(
            key("grain_min_diameter_m"),
            (min, max),
            format!("need 3 spacings ({:.4} m) <= min <= max: smaller grains are not resolved", 3.0 * spacing),
        ));
    }
    let volume_fraction = h.grain_volume_fraction.unwrap_or(0.35);
    if !(volume_fraction > 0.0 && volume_fraction <= 0.6) {
        return Err(invalid(key("grain_volume_fraction"), volume_fraction, "must be within (0, 0.6]"));
    }
    Ok(GrainSpec {
        min_diameter: min,
        max_diameter: max,
        volume_fraction,
        shape: h.grain_shape.unwrap_or(GrainShape::Rounded),
    })
}
