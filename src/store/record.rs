//! result.json: the one record of a run. `simulate` and every campaign job write it through
//! [`RunRecord`] (made from a job and its outcome by `run::job`, since the store knows no plans), and
//! every reader (store, export, report, convergence) reads it back through [`parse`], so its shape is
//! one by construction. The record carries a `schema_version`: a file of an older version is upgraded
//! here, explicitly, or refused with a message naming the version; a missing or mistyped field is an
//! error that names it (never a NaN column).

use crate::metrics::Metrics;
use crate::nan;
use crate::solver::RunSummary;
use serde::{Deserialize, Serialize};

/// How a job ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Ok,
    Failed,
}

/// The version this build writes and reads. 1: the campaign pool's records before the version
/// existed (no `schema_version`, failures as free text); 2: the one record, with `build` and the
/// typed `failure`; 3: the metrics' `cracks`, the measures of the paper's crack claims; 4: the
/// summary's `comminuted`, the comminuted zone's counts; 5: the angular spectrum's
/// `fourfold_amplitude_1` in place of the 4-fold share, and both symmetry measures sampled at the
/// particles' positions rather than the lattice's sites.
pub const SCHEMA_VERSION: u64 = 5;

/// The code a record came from: the commit the binary was built from and whether the tree differed
/// from it (`build.rs`); "unknown" / null outside a git checkout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Build {
    pub commit: String,
    #[serde(deserialize_with = "nan::present")]
    pub dirty: Option<bool>,
}

impl Build {
    /// This binary's.
    pub fn current() -> Build {
        let dirty = match env!("HETEROSPH_BUILD_DIRTY") {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        };
        Build { commit: env!("HETEROSPH_BUILD_COMMIT").to_string(), dirty }
    }
}

/// Why a run failed: its kind is a column of the tables, so the statistics can count failures by kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "detail", rename_all = "snake_case")]
pub enum RunFailure {
    /// The scene could not be set up (it does not validate, or its neighbourhoods are degenerate).
    Setup(String),
    /// The state became unphysical; the detail says how.
    Diverged(String),
    /// The wall-clock limit (s) passed; the summary is that of an incomplete run.
    Deadline(f64),
    /// The run finished and its result is kept, but its ParaView frames could not be written.
    Frames(String),
    /// The solver panicked: a bug, with its message.
    Panic(String),
}

impl RunFailure {
    /// The kind, as the record and the tables name it.
    pub fn kind(&self) -> &'static str {
        match self {
            RunFailure::Setup(_) => "setup",
            RunFailure::Diverged(_) => "diverged",
            RunFailure::Deadline(_) => "deadline",
            RunFailure::Frames(_) => "frames",
            RunFailure::Panic(_) => "panic",
        }
    }

    /// In words, for the logs and the tables' reason column.
    pub fn describe(&self) -> String {
        match self {
            RunFailure::Setup(why) => why.clone(),
            RunFailure::Diverged(why) => format!("diverged: {why}"),
            RunFailure::Deadline(s) => format!("deadline: {s:.1} s of wall time passed"),
            RunFailure::Frames(why) => format!("cannot write its ParaView frames: {why}"),
            RunFailure::Panic(why) => format!("panic: {why}"),
        }
    }
}

/// One run's result.json: the commit header (job, plan, status) first, then what the job was, the
/// code it ran on, and what it gave.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    pub schema_version: u64,
    pub tool: String,
    /// The crate version of the binary that wrote it.
    pub version: String,
    pub build: Build,
    pub job_id: String,
    pub plan_hash: String,
    pub index: usize,
    pub status: JobStatus,
    /// Why it failed (none when ok).
    #[serde(deserialize_with = "nan::present")]
    pub failure: Option<RunFailure>,
    pub field: String,
    pub replicate: usize,
    pub seed: u64,
    pub seed_hex: String,
    /// The grid and zip values of the job's cell, by key path.
    pub cell: Vec<(String, toml::Value)>,
    /// The [sample] point's index and drawn values (none without a [sample] section).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_point: Option<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sample: Vec<(String, toml::Value)>,
    /// The job whose run this result is (same physics key, `plan::physics_key`); none when it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result_of: Option<String>,
    /// Wall time of the job, setup included (s); 0 for a result of another job's run.
    pub wall_time_s: f64,
    /// Of which the setup: neighbour search, reference pair data, shape matrices (s); none where the
    /// setup failed or the record predates it.
    #[serde(deserialize_with = "nan::present")]
    pub setup_wall_time_s: Option<f64>,
    /// The solver's summary and the metrics: none where the setup failed.
    #[serde(deserialize_with = "nan::present")]
    pub summary: Option<RunSummary>,
    #[serde(deserialize_with = "nan::present")]
    pub metrics: Option<Metrics>,
    /// The resolved scene the job ran.
    pub scene: toml::Table,
}

/// How a job's run went, as the record holds it.
pub struct Outcome<'a> {
    pub status: JobStatus,
    pub failure: Option<RunFailure>,
    pub wall_time_s: f64,
    pub setup_wall_time_s: Option<f64>,
    pub summary: Option<&'a RunSummary>,
    pub metrics: Option<&'a Metrics>,
}

impl RunRecord {
    /// The failure in words ("" when ok), for logs and tables.
    pub fn reason(&self) -> String {
        self.failure.as_ref().map(RunFailure::describe).unwrap_or_default()
    }
}

/// Reads a record's text, upgrading an older version. The error says why, naming the version or the
/// field ("does not read as schema version 2: in `metrics.damage`, missing field `crack_count`"), for
/// the caller to prefix with the file.
pub fn parse(text: &str) -> Result<RunRecord, String> {
    let mut value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("does not parse ({e}): truncated or not a result"))?;
    if !value.is_object() {
        return Err("is not a result record (not a JSON object)".into());
    }
    let version = match value.get("schema_version") {
        None => 1,
        Some(v) => v.as_u64().ok_or_else(|| format!("has schema_version {v}, not a whole number"))?,
    };
    match version {
        1 => {
            upgrade_from_1(&mut value)?;
            upgrade_from_2(&mut value);
            upgrade_from_3(&mut value);
            upgrade_from_4(&mut value);
        }
        2 => {
            upgrade_from_2(&mut value);
            upgrade_from_3(&mut value);
            upgrade_from_4(&mut value);
        }
        3 => {
            upgrade_from_3(&mut value);
            upgrade_from_4(&mut value);
        }
        4 => upgrade_from_4(&mut value),
        SCHEMA_VERSION => {}
        v => {
            return Err(format!(
                "has schema version {v}, and this heterosph {} reads versions 1 to {SCHEMA_VERSION}: read it with the \
                 heterosph that wrote it ({}), or a newer one",
                env!("CARGO_PKG_VERSION"),
                value.get("version").and_then(|v| v.as_str()).unwrap_or("version not recorded")
            ));
        }
    }
    let record: RunRecord = serde_path_to_error::deserialize(&value).map_err(|e| match e.path().to_string() {
        top if top == "." => format!("does not read as schema version {SCHEMA_VERSION}: {}", e.inner()),
        field => format!("does not read as schema version {SCHEMA_VERSION}: in `{field}`, {}", e.inner()),
    })?;
    if record.status == JobStatus::Ok {
        if record.metrics.is_none() {
            return Err("is ok but has no metrics".into());
        }
        if record.summary.is_none() {
            return Err("is ok but has no summary".into());
        }
    }
    Ok(record)
}

/// Reads the record at `path`; the error names the file.
pub fn read(path: &std::path::Path) -> anyhow::Result<RunRecord> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    parse(&text).map_err(|why| anyhow::anyhow!("{}: {why}", path.display()))
}

/// Version 1 is the campaign pool's record before the version existed: the same fields but for
/// `failure` (its `reason` was free text), `tool`, `version`, `build` and `setup_wall_time_s`, and,
/// in the oldest, the coarse asymmetry index (computed here from the stored damage field, as the
/// metric defines it). `simulate`'s version-1 record had another shape (its summary at the top level)
/// and is refused.
fn upgrade_from_1(value: &mut serde_json::Value) -> Result<(), String> {
    use serde_json::{Value, json};
    let object = value.as_object_mut().expect("checked to be an object");
    if !object.contains_key("job_id") {
        return Err(if object.contains_key("scene_name") {
            "is schema version 1 as `heterosph simulate` wrote it (its summary at the top level), which this \
             heterosph no longer reads: run the scene again"
                .into()
        } else {
            "is schema version 1 (no schema_version) but has no job_id: not a result record".into()
        });
    }
    let failure = match object.remove("reason") {
        None | Some(Value::Null) => Value::Null,
        Some(Value::String(text)) => serde_json::to_value(failure_from_1(&text)).expect("a failure serialises"),
        Some(other) => return Err(format!("is schema version 1 with a reason {other} that is not text")),
    };
    object.insert("failure".into(), failure);
    object.insert("schema_version".into(), json!(2));
    object.entry("tool").or_insert(json!("heterosph"));
    object.entry("version").or_insert(json!("unknown (schema version 1)"));
    object.entry("build").or_insert(json!({"commit": "unknown", "dirty": null}));
    object.entry("setup_wall_time_s").or_insert(Value::Null);
    let coarse = coarse_index_from_1(object);
    if let (Some(coarse), Some(Value::Object(metrics))) = (coarse, object.get_mut("metrics")) {
        metrics.entry("coarse_asymmetry_index").or_insert(json!(coarse));
    }
    Ok(())
}

/// Version 2 to 3: the crack claims were not measured, so they are none (null), not made up; the rest
/// reads as it is.
fn upgrade_from_2(value: &mut serde_json::Value) {
    let object = value.as_object_mut().expect("checked to be an object");
    if let Some(serde_json::Value::Object(metrics)) = object.get_mut("metrics") {
        metrics.entry("cracks").or_insert(serde_json::Value::Null);
    }
    object.insert("schema_version".into(), serde_json::json!(3));
}

/// Version 3 to 4: the run had no comminuted zone to count, so its counts are none (null).
fn upgrade_from_3(value: &mut serde_json::Value) {
    let object = value.as_object_mut().expect("checked to be an object");
    if let Some(serde_json::Value::Object(summary)) = object.get_mut("summary") {
        summary.entry("comminuted").or_insert(serde_json::Value::Null);
    }
    object.insert("schema_version".into(), serde_json::json!(4));
}

/// Version 4 to 5: the 4-fold amplitude was not measured, so it is none (null, read as NaN); the
/// 4-fold share it replaces is dropped. The symmetry indices read as they are: they were sampled at
/// the lattice's sites, which on the regular lattice are the particles' positions.
fn upgrade_from_4(value: &mut serde_json::Value) {
    let object = value.as_object_mut().expect("checked to be an object");
    if let Some(serde_json::Value::Object(spectrum)) =
        object.get_mut("metrics").and_then(|m| m.get_mut("angular_spectrum"))
    {
        spectrum.remove("fourfold_fraction_1");
        spectrum.entry("fourfold_amplitude_1").or_insert(serde_json::Value::Null);
    }
    object.insert("schema_version".into(), serde_json::json!(SCHEMA_VERSION));
}

/// A version-1 reason, as the pool wrote it, in its kind.
fn failure_from_1(text: &str) -> RunFailure {
    let rest = |prefix: &str| text.strip_prefix(prefix).map(str::to_string);
    if let Some(why) = rest("diverged: ") {
        RunFailure::Diverged(why)
    } else if let Some(why) = rest("panic: ") {
        RunFailure::Panic(why)
    } else if let Some(why) = rest("cannot write its ParaView frames: ") {
        RunFailure::Frames(why)
    } else if let Some(s) = rest("deadline: ").and_then(|r| r.split(' ').next().and_then(|s| s.parse().ok())) {
        RunFailure::Deadline(s)
    } else {
        RunFailure::Setup(text.to_string())
    }
}

/// The coarse asymmetry index of a version-1 record that lacks it, from its damage field, lattice
/// counts and scene; none where they are missing (the field is then reported missing).
fn coarse_index_from_1(object: &serde_json::Map<String, serde_json::Value>) -> Option<f64> {
    let metrics = object.get("metrics")?;
    if metrics.get("coarse_asymmetry_index").is_some() {
        return None;
    }
    let counts: Vec<usize> = metrics
        .get("lattice_counts")?
        .as_array()?
        .iter()
        .map(|v| v.as_u64().map(|v| v as usize))
        .collect::<Option<_>>()?;
    let damage: Vec<f64> =
        metrics.get("damage_field")?.as_array()?.iter().map(|v| v.as_f64()).collect::<Option<_>>()?;
    let scene = object.get("scene")?;
    let diameter = scene.pointer("/projectile/diameter_m")?.as_f64()?;
    let spacing = scene.pointer("/block/spacing_m")?.as_f64()?;
    let [nx, ny, nz] = counts[..] else { return None };
    // Version 1 knew only the regular lattice: its particles sat on the sites.
    let lattice = crate::lattice::Lattice { origin: [0.0; 3], counts: [nx, ny, nz], spacing: 1.0 };
    let sites: Vec<_> = (0..lattice.len()).map(|i| lattice.position(lattice.cell(i))).collect();
    Some(crate::metrics::coarse_asymmetry_index(&lattice, &sites, &damage, 0.5 * diameter / spacing))
}
