//! Distributions of the mass (or strength) factor xi, sampled by inverse transform from uniform
//! draws so that a draw depends only on the random stream.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

/// The distribution of the factor on the selected particles, before renormalisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FactorDistribution {
    /// Uniform on [1 - a, 1 + a], 0 < a < 1 (the paper's choice).
    Uniform { amplitude: f64 },
    /// Normal with mean 1 and standard deviation s, truncated to [lower, upper] (lower > 0).
    TruncatedNormal { std_dev: f64, lower: f64, upper: f64 },
    /// Lognormal with mean 1: ln xi ~ N(-s^2/2, s).
    LogNormal { sigma: f64 },
    /// Air pores: a set fraction of the selected particles get `factor` (near zero), the rest 1.
    Pores { fraction: f64, factor: f64 },
}

fn standard_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("unit normal")
}

impl FactorDistribution {
    /// The factor for a uniform draw u in [0, 1) (the quantile function); not for `Pores`.
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            FactorDistribution::Uniform { amplitude } => 1.0 - amplitude + 2.0 * amplitude * u,
            FactorDistribution::TruncatedNormal { std_dev, lower, upper } => {
                let n = standard_normal();
                let (lo, hi) = (n.cdf((lower - 1.0) / std_dev), n.cdf((upper - 1.0) / std_dev));
                1.0 + std_dev * n.inverse_cdf(lo + u * (hi - lo))
            }
            FactorDistribution::LogNormal { sigma } => {
                (-0.5 * sigma * sigma + sigma * standard_normal().inverse_cdf(u.max(f64::MIN_POSITIVE))).exp()
            }
            FactorDistribution::Pores { .. } => 1.0,
        }
    }

    /// The cumulative distribution function of the factor (for `Pores`, of its two-point law).
    pub fn cdf(&self, x: f64) -> f64 {
        match *self {
            FactorDistribution::Uniform { amplitude } => ((x - (1.0 - amplitude)) / (2.0 * amplitude)).clamp(0.0, 1.0),
            FactorDistribution::TruncatedNormal { std_dev, lower, upper } => {
                let n = standard_normal();
                let (lo, hi) = (n.cdf((lower - 1.0) / std_dev), n.cdf((upper - 1.0) / std_dev));
                ((n.cdf((x - 1.0) / std_dev) - lo) / (hi - lo)).clamp(0.0, 1.0)
            }
            FactorDistribution::LogNormal { sigma } => {
                if x <= 0.0 {
                    0.0
                } else {
                    standard_normal().cdf((x.ln() + 0.5 * sigma * sigma) / sigma)
                }
            }
            FactorDistribution::Pores { fraction, factor } => {
                if x < factor {
                    0.0
                } else if x < 1.0 {
                    fraction
                } else {
                    1.0
                }
            }
        }
    }
}
