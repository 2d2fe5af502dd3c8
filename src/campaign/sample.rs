//! The `[sample]` section: Monte Carlo or Latin hypercube draws of continuous scene parameters from
//! statrs distributions, by inverse transform of uniforms from one ChaCha stream per parameter.
//! Pure: the same section and seed give the same values on every run. Does not touch scenes.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, LogNormal, Normal, Triangular, Uniform};
use std::collections::BTreeMap;

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SampleFile {
    pub method: Method,
    /// Parameter points drawn; each is crossed with the grid and zip cells and the replicates.
    pub points: i64,
    /// The draws' seed; by default derived from the campaign's master seed.
    pub seed: Option<u64>,
    /// Scene key path -> distribution table; checked one by one so that errors name the key.
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Table>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Latin hypercube: each parameter's `points` equal-probability strata hold one draw each.
    Lhs,
    /// Independent draws.
    MonteCarlo,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Lhs => "lhs",
            Method::MonteCarlo => "monte_carlo",
        }
    }
}

/// One parameter's distribution as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
enum DistributionFile {
    Uniform {
        min: f64,
        max: f64,
    },
    Normal {
        mean: f64,
        std: f64,
    },
    /// Either mu and sigma of ln x, or the mean and std of x itself (as Dakota allows both).
    Lognormal {
        mu: Option<f64>,
        sigma: Option<f64>,
        mean: Option<f64>,
        std: Option<f64>,
    },
    TruncatedNormal {
        mean: f64,
        std: f64,
        min: f64,
        max: f64,
    },
    Triangular {
        min: f64,
        mode: f64,
        max: f64,
    },
}

/// A validated distribution: its quantile function and CDF.
#[derive(Clone, Debug)]
pub enum Law {
    Uniform(Uniform),
    Normal(Normal),
    LogNormal(LogNormal),
    /// The normal restricted to [min, max]: the CDF values of the bounds.
    TruncatedNormal {
        normal: Normal,
        lo: f64,
        hi: f64,
    },
    Triangular(Triangular),
}

impl Law {
    /// The value at probability u in (0, 1).
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Law::Uniform(d) => d.inverse_cdf(u),
            Law::Normal(d) => d.inverse_cdf(u),
            Law::LogNormal(d) => d.inverse_cdf(u),
            Law::TruncatedNormal { normal, lo, hi } => normal.inverse_cdf(lo + u * (hi - lo)),
            Law::Triangular(d) => d.inverse_cdf(u),
        }
    }

    pub fn cdf(&self, x: f64) -> f64 {
        match self {
            Law::Uniform(d) => d.cdf(x),
            Law::Normal(d) => d.cdf(x),
            Law::LogNormal(d) => d.cdf(x),
            Law::TruncatedNormal { normal, lo, hi } => ((normal.cdf(x) - lo) / (hi - lo)).clamp(0.0, 1.0),
            Law::Triangular(d) => d.cdf(x),
        }
    }
}

/// A validated `[sample]` section with its drawn points.
#[derive(Clone, Debug)]
pub struct Sample {
    pub method: Method,
    pub seed: u64,
    /// Key paths, sorted; `laws` and each point's values are in this order.
    pub keys: Vec<String>,
    pub laws: Vec<Law>,
    /// points[p][k]: point p's value of keys[k].
    pub points: Vec<Vec<f64>>,
}

fn finite(key: &str, name: &str, pairs: &[(&str, f64)]) -> Result<(), String> {
    match pairs.iter().find(|(_, v)| !v.is_finite()) {
        Some((field, v)) => Err(format!("[sample.parameters] {key:?}: {name} needs a finite {field} (got {v})")),
        None => Ok(()),
    }
}

fn law(key: &str, table: &toml::Table) -> Result<Law, String> {
    let file: DistributionFile = toml::Value::Table(table.clone())
        .try_into()
        .map_err(|e| format!("[sample.parameters] {key:?}: {}", e.to_string().trim()))?;
    let bad = |what: String| format!("[sample.parameters] {key:?}: {what}");
    Ok(match file {
        DistributionFile::Uniform { min, max } => {
            finite(key, "uniform", &[("min", min), ("max", max)])?;
            if min >= max {
                return Err(bad(format!("uniform needs min < max (min = {min}, max = {max})")));
            }
            Law::Uniform(Uniform::new(min, max).map_err(|e| bad(e.to_string()))?)
        }
        DistributionFile::Normal { mean, std } => {
            finite(key, "normal", &[("mean", mean), ("std", std)])?;
            if std <= 0.0 {
                return Err(bad(format!("normal needs std > 0 (std = {std})")));
            }
            Law::Normal(Normal::new(mean, std).map_err(|e| bad(e.to_string()))?)
        }
        DistributionFile::Lognormal { mu, sigma, mean, std } => {
            let (mu, sigma) = match (mu, sigma, mean, std) {
                (Some(mu), Some(sigma), None, None) => {
                    finite(key, "lognormal", &[("mu", mu), ("sigma", sigma)])?;
                    if sigma <= 0.0 {
                        return Err(bad(format!("lognormal needs sigma > 0 (sigma = {sigma})")));
                    }
                    (mu, sigma)
                }
                (None, None, Some(mean), Some(std)) => {
                    finite(key, "lognormal", &[("mean", mean), ("std", std)])?;
                    if mean <= 0.0 || std <= 0.0 {
                        return Err(bad(format!("lognormal needs mean > 0 and std > 0 (mean = {mean}, std = {std})")));
                    }
                    // The mu and sigma of ln x for which x has this mean and std.
                    let s2 = (1.0 + (std / mean).powi(2)).ln();
                    (mean.ln() - 0.5 * s2, s2.sqrt())
                }
                _ => {
                    return Err(bad(
                        "lognormal takes either mu and sigma (of ln x) or mean and std (of x), not a mix".into()
                    ));
                }
            };
            Law::LogNormal(LogNormal::new(mu, sigma).map_err(|e| bad(e.to_string()))?)
        }
        DistributionFile::TruncatedNormal { mean, std, min, max } => {
            finite(key, "truncated_normal", &[("mean", mean), ("std", std), ("min", min), ("max", max)])?;
            if std <= 0.0 || min >= max {
                return Err(bad(format!(
                    "truncated_normal needs std > 0 and min < max (std = {std}, min = {min}, max = {max})"
                )));
            }
            let normal = Normal::new(mean, std).map_err(|e| bad(e.to_string()))?;
            let (lo, hi) = (normal.cdf(min), normal.cdf(max));
            if hi - lo < 1e-12 {
                return Err(bad(format!(
                    "truncated_normal: [min, max] = [{min}, {max}] holds almost none of the normal's probability"
                )));
            }
            Law::TruncatedNormal { normal, lo, hi }
        }
        DistributionFile::Triangular { min, mode, max } => {
            finite(key, "triangular", &[("min", min), ("mode", mode), ("max", max)])?;
            if !(min < max && min <= mode && mode <= max) {
                return Err(bad(format!(
                    "triangular needs min <= mode <= max and min < max (min = {min}, mode = {mode}, max = {max})"
                )));
            }
            Law::Triangular(Triangular::new(min, max, mode).map_err(|e| bad(e.to_string()))?)
        }
    })
}

/// A uniform in the open interval (0, 1): 53 random bits plus one half, so that no quantile is infinite.
fn open_unit(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A drawn value rounded to 12 significant digits: a last-bit difference between platforms' libm
/// (exp, ln in the quantile functions) must not change the value, and with it the job id.
fn round12(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// `n` probabilities for one parameter: independent, or one in each of the n strata in random order.
fn probabilities(method: Method, n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    match method {
        Method::MonteCarlo => (0..n).map(|_| open_unit(rng)).collect(),
        Method::Lhs => {
            let mut strata: Vec<usize> = (0..n).collect();
            for k in (1..n).rev() {
                strata.swap(k, rng.random_range(0..=k));
            }
            strata
                .iter()
                .map(|&s| {
                    loop {
                        // (s + v) / n can round up to the stratum's upper edge only for v next to 1: draw again.
                        let u = (s as f64 + open_unit(rng)) / n as f64;
                        if u < (s + 1) as f64 / n as f64 {
                            break u;
                        }
                    }
                })
                .collect()
        }
    }
}

/// The seed of one parameter's stream: by key, so that adding a parameter leaves the others' draws.
fn stream(seed: u64, key: &str) -> ChaCha8Rng {
    let hash = blake3::hash(format!("heterosph-sample-v1/{seed}/{key}").as_bytes());
    ChaCha8Rng::from_seed(*hash.as_bytes())
}

impl Sample {
    /// Validates the section (every error names the key) and draws its points.
    pub fn new(file: &SampleFile, master_seed: u64) -> Result<Sample, String> {
        if file.points < 1 {
            return Err(format!("[sample] points = {}: must be at least 1", file.points));
        }
        if file.parameters.is_empty() {
            return Err("[sample.parameters]: give at least one parameter to sample".into());
        }
        let keys: Vec<String> = file.parameters.keys().cloned().collect();
        let laws = file.parameters.iter().map(|(k, t)| law(k, t)).collect::<Result<Vec<_>, _>>()?;
        let seed = file.seed.unwrap_or_else(|| {
            let hash = blake3::hash(format!("heterosph-sample-seed-v1/{master_seed}").as_bytes());
            u64::from_le_bytes(hash.as_bytes()[..8].try_into().unwrap_or_default()) >> 1
        });
        let n = file.points as usize;
        let columns: Vec<Vec<f64>> = keys
            .iter()
            .zip(&laws)
            .map(|(key, law)| {
                let mut rng = stream(seed, key);
                probabilities(file.method, n, &mut rng).into_iter().map(|u| round12(law.quantile(u))).collect()
            })
            .collect();
        let points = (0..n).map(|p| columns.iter().map(|c| c[p]).collect()).collect();
        Ok(Sample { method: file.method, seed, keys, laws, points })
    }

    /// Point p's values by key path, as scene values.
    pub fn values(&self, p: usize) -> Vec<(String, toml::Value)> {
        self.keys.iter().zip(&self.points[p]).map(|(k, &v)| (k.clone(), toml::Value::Float(v))).collect()
    }
}
