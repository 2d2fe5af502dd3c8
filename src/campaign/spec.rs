//! The campaign file (TOML, unknown keys rejected): a name, a master seed, a scene (a path, relative
//! to the campaign file, or an inline table), overrides, the grid and zip axes, the sampled
//! parameters, the replicates and the `[output]` settings (ParaView frames; outside the job key).
//! Parsed, then validated once into `Campaign`; every error names the file, the key and what was
//! expected.

use super::sample::{Sample, SampleFile};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    pub name: String,
    #[serde(default)]
    pub master_seed: u64,
    /// Seeds per grid cell (default 1).
    #[serde(default = "one")]
    pub replicates: i64,
    /// "replicate": replicate r has the same seed in every cell (common random numbers);
    /// "job": every job its own seed.
    #[serde(default)]
    pub seed_scope: SeedScope,
    /// The scene: a file path (relative to the campaign file) or an inline scene table.
    pub scene: SceneRef,
    /// Scene values set for every job, by key path ("numerics.end_time_s" = 1e-4).
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// Lists to cross, by scene key path; "field" is short for "heterogeneity.field".
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// Lists advanced together (all of one length), crossed with the grid.
    #[serde(default)]
    pub zip: BTreeMap<String, Vec<toml::Value>>,
    /// What the jobs write besides their results; not part of the job key.
    #[serde(default)]
    pub output: OutputFile,
    /// Monte Carlo or Latin hypercube draws of continuous parameters, crossed with the cells.
    pub sample: Option<SampleFile>,
    /// The discretisation's own noise as a group of its own: the homogeneous material on jittered packings.
    pub null: Option<NullFile>,
    /// How the statistics judge the groups, declared before the runs; not part of the job key.
    #[serde(default)]
    pub analysis: super::analysis::AnalysisFile,
}

/// The `[null]` section: `packings` jittered packings of the homogeneous material at every point of
/// the grid, their particles moved by up to `jitter_spacings` (as `[block] jitter_spacings`); with
/// `fields_on_packings`, replicate r of every heterogeneous field runs on the null's packing r too.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NullFile {
    pub packings: i64,
    pub jitter_spacings: f64,
    #[serde(default)]
    pub fields_on_packings: bool,
}

/// The null group: the homogeneous material on `packings` jittered packings at every point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Null {
    pub packings: usize,
    pub jitter_spacings: f64,
    /// Replicate r of every heterogeneous field runs on packing r, so that a field and the null
    /// carry the same packing noise and differ by the field alone. The homogeneous field keeps the
    /// regular lattice: on the packings it would be the null group itself.
    pub fields_on_packings: bool,
}

pub use crate::stats::NULL_FIELD;

/// The `[output]` section: which jobs write ParaView frames, and how often.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Steps between ParaView frames (the first and last step always get one).
    pub vtk_every: Option<i64>,
    /// The jobs that write frames: the first k in plan order (an integer) or a list of job ids.
    pub vtk_jobs: Option<toml::Value>,
    /// Frames of a model cut at mirror planes show the whole body, unfolded (default: the part
    /// modelled).
    #[serde(default)]
    pub vtk_whole_body: bool,
}

/// Which jobs write ParaView frames.
#[derive(Clone, Debug, PartialEq)]
pub enum VtkJobs {
    /// The first k jobs in plan order.
    First(usize),
    /// The jobs with these ids.
    Ids(Vec<String>),
}

/// Validated output settings. They do not change the physics, so they stay out of the job key:
/// changing them keeps the job ids and the plan, and a resume may change them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Output {
    /// Steps between frames, and the jobs that write them.
    pub vtk: Option<(u64, VtkJobs)>,
    /// The frames unfold a model cut at mirror planes into the whole body.
    pub whole_body: bool,
}

impl Output {
    /// Validates an `[output]` section.
    pub fn validate(file: &OutputFile) -> Result<Output, String> {
        let jobs = match &file.vtk_jobs {
            None => None,
            Some(toml::Value::Integer(k)) if *k >= 1 => Some(VtkJobs::First(*k as usize)),
            Some(toml::Value::Array(items)) if !items.is_empty() && items.iter().all(|v| v.is_str()) => {
                Some(VtkJobs::Ids(items.iter().filter_map(|v| v.as_str().map(String::from)).collect()))
            }
            Some(other) => {
                return Err(format!(
                    "[output] vtk_jobs = {other}: expected a job count of at least 1 (the first k jobs) or a \
                     non-empty list of job ids (as `heterosph plan` prints them)"
                ));
            }
        };
        let whole_body = file.vtk_whole_body;
        if whole_body && file.vtk_every.is_none() {
            return Err(
                "[output] vtk_whole_body = true without vtk_every: it unfolds the frames, and none are written".into(),
            );
        }
        match (file.vtk_every, jobs) {
            (None, None) => Ok(Output { vtk: None, whole_body }),
            (Some(every), Some(jobs)) if every >= 1 => Ok(Output { vtk: Some((every as u64, jobs)), whole_body }),
            (Some(every), Some(_)) => {
                Err(format!("[output] vtk_every = {every}: must be at least 1 (steps between frames)"))
            }
            (Some(every), None) => Err(format!(
                "[output] vtk_every = {every} without vtk_jobs: name the jobs that write frames (vtk_jobs = 2, or a list of ids)"
            )),
            (None, Some(_)) => {
                Err("[output] vtk_jobs without vtk_every: give the steps between frames (e.g. vtk_every = 50)".into())
            }
        }
    }

    /// The output settings of a campaign file's text, without reading its scene (for a resume whose
    /// campaign file is gone: the copy in the results directory names its scene relative to elsewhere).
    pub fn of_campaign_text(text: &str, path: &Path) -> Result<Output, CampaignError> {
        let bad = |message: String| CampaignError::Invalid { path: path.into(), message };
        let file: CampaignFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        Output::validate(&file.output).map_err(bad)
    }

    /// Checks that every named job is in the plan; `path` is the campaign file, named in errors.
    pub fn check(&self, plan: &super::Plan, path: &Path) -> Result<(), CampaignError> {
        if let Some((_, VtkJobs::Ids(ids))) = &self.vtk
            && let Some(missing) = ids.iter().find(|id| !plan.jobs.iter().any(|j| &j.id == *id))
        {
            return Err(CampaignError::Invalid {
                path: path.into(),
                message: format!(
                    "[output] vtk_jobs: {missing:?} is not a job id of this plan (`heterosph plan` lists them)"
                ),
            });
        }
        Ok(())
    }

    /// Steps between frames if `job` writes them.
    pub fn vtk_every(&self, job: &super::Job) -> Option<u64> {
        match &self.vtk {
            Some((every, VtkJobs::First(k))) if job.index < *k => Some(*every),
            Some((every, VtkJobs::Ids(ids))) if ids.contains(&job.id) => Some(*every),
            _ => None,
        }
    }
}

fn one() -> i64 {
    1
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SeedScope {
    #[default]
    Replicate,
    Job,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum SceneRef {
    Path(String),
    Inline(toml::Table),
}

/// A campaign file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// A validated campaign: the base scene as a TOML table and the axes, each key path checked.
#[derive(Clone, Debug)]
pub struct Campaign {
    pub name: String,
    pub path: PathBuf,
    /// The campaign file's text, for the copy in the results directory and its hash.
    pub text: String,
    pub master_seed: u64,
    pub replicates: usize,
    pub seed_scope: SeedScope,
    pub base_scene: toml::Table,
    pub set: Vec<(String, toml::Value)>,
    pub grid: Vec<(String, Vec<toml::Value>)>,
    pub zip: Vec<(String, Vec<toml::Value>)>,
    pub output: Output,
    pub sample: Option<Sample>,
    pub null: Option<Null>,
    pub analysis: crate::stats::analysis::Analysis,
}

/// Scene key paths: "field" is the heterogeneity's field type.
pub fn scene_key(key: &str) -> String {
    if key == "field" { "heterogeneity.field".to_string() } else { key.to_string() }
}

/// Sets `value` at a dotted key path, creating tables on the way.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().filter(|k| !k.is_empty()).ok_or_else(|| format!("'{path}' is not a key path"))?;
    let mut current = table;
    for part in parts {
        let entry = current.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        current = entry.as_table_mut().ok_or_else(|| format!("'{part}' in '{path}' is a value, not a table"))?;
    }
    current.insert(last.to_string(), value);
    Ok(())
}

impl Campaign {
    pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
        let text = std::fs::read_to_string(path).map_err(|source| CampaignError::Io { path: path.into(), source })?;
        Campaign::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Campaign, CampaignError> {
        let bad = |message: String| CampaignError::Invalid { path: path.into(), message };
        let file: CampaignFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        if file.name.is_empty() || !file.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
            return Err(bad(format!(
                "name = {:?}: use letters, digits, '-', '_' or '.' (it names the results directory)",
                file.name
            )));
        }
        let output = Output::validate(&file.output).map_err(bad)?;
        if file.replicates < 1 {
            return Err(bad(format!("replicates = {}: must be at least 1", file.replicates)));
        }
        let base_scene = match &file.scene {
            SceneRef::Inline(table) => table.clone(),
            SceneRef::Path(p) => {
                let scene_path = path.parent().unwrap_or(Path::new(".")).join(p);
                let scene_text = std::fs::read_to_string(&scene_path)
                    .map_err(|e| bad(format!("scene = {p:?}: cannot read {}: {e}", scene_path.display())))?;
                toml::from_str(&scene_text).map_err(|e| bad(format!("scene = {p:?}: {e}")))?
            }
        };
        for (section, axes) in [("grid", &file.grid), ("zip", &file.zip)] {
            for (key, values) in axes {
                if values.is_empty() {
                    return Err(bad(format!("[{section}] {key:?} = []: give at least one value")));
                }
            }
        }
        if let Some(len) = file.zip.values().next().map(Vec::len)
            && let Some((key, values)) = file.zip.iter().find(|(_, v)| v.len() != len)
        {
            return Err(bad(format!(
                "[zip] {key:?} has {} values: every [zip] list must have the same length ({len} for the first)",
                values.len()
            )));
        }
        // Every key path must be a scene key. The reference job takes [set], the first value of
        // every axis and the first sample point; then each axis value and each sample point in turn
        // replaces its first value there.
        let mut base_with_set = base_scene.clone();
        for (key, value) in &file.set {
            set_path(&mut base_with_set, &scene_key(key), value.clone())
                .map_err(|e| bad(format!("[set] {key:?}: {e}")))?;
        }
        let axes: Vec<(&str, &String, &Vec<toml::Value>)> =
            file.grid.iter().map(|(k, v)| ("grid", k, v)).chain(file.zip.iter().map(|(k, v)| ("zip", k, v))).collect();
        let sample = file.sample.as_ref().map(|s| Sample::new(s, file.master_seed)).transpose().map_err(bad)?;
        if let Some(sample) = &sample {
            check_sample_keys(sample, &file, &base_with_set).map_err(bad)?;
        }
        // (what the error calls it, key path, first value)
        let mut first: Vec<(String, &str, toml::Value)> = axes
            .iter()
            .map(|(section, key, values)| {
                (format!("[{section}] {key:?} = {}", values[0]), key.as_str(), values[0].clone())
            })
            .collect();
        if let Some(sample) = &sample {
            let n = sample.points.len();
            first.extend(sample.values(0).into_iter().zip(&sample.keys).map(|((_, value), key)| {
                (format!("[sample.parameters] {key:?} = {value} at sample point 0 (of {n})"), key.as_str(), value)
            }));
        }
        let mut reference = base_with_set.clone();
        for (label, key, value) in &first {
            set_path(&mut reference, &scene_key(key), value.clone()).map_err(|e| bad(format!("{label}: {e}")))?;
        }
        if let Err(e) = check_scene(&reference, path) {
            // Name the entry whose key breaks the scene: the one without which the scene is valid.
            let culprit = first.iter().find(|(skip, _, _)| {
                let mut without = base_with_set.clone();
                for (_, key, value) in first.iter().filter(|(label, _, _)| label != skip) {
                    let _ = set_path(&mut without, &scene_key(key), value.clone());
                }
                check_scene(&without, path).is_ok()
            });
            return Err(bad(match culprit {
                Some((label, _, _)) => format!("{label}: not a valid scene key path or value: {e}"),
                None => format!("the first job's scene ([set], the first value of each axis and sample point 0): {e}"),
            }));
        }
        // A grid value goes with the first value of every other axis; the zip's k-th values go
        // together (a spacing with the block size it divides).
        for (section, key, values) in axes.iter().filter(|(section, _, _)| *section == "grid") {
            for value in values.iter().skip(1) {
                let mut scene = reference.clone();
                set_path(&mut scene, &scene_key(key), value.clone())
                    .map_err(|e| bad(format!("[{section}] {key:?}: {e}")))?;
                check_scene(&scene, path)
                    .map_err(|e| bad(format!("[{section}] {key:?} = {value}: not a valid scene value: {e}")))?;
            }
        }
        let zip_len = file.zip.values().map(Vec::len).max().unwrap_or(0);
        for k in 1..zip_len {
            let mut scene = reference.clone();
            for (key, values) in &file.zip {
                set_path(&mut scene, &scene_key(key), values[k].clone())
                    .map_err(|e| bad(format!("[zip] {key:?}: {e}")))?;
            }
            check_scene(&scene, path).map_err(|e| {
                let entry: Vec<String> =
                    file.zip.iter().map(|(key, values)| format!("{key:?} = {}", values[k])).collect();
                bad(format!("[zip] entry {k} ({}): not a valid scene: {e}", entry.join(", ")))
            })?;
        }
        if let Some(sample) = &sample {
            check_sample_points(sample, &reference, path).map_err(bad)?;
        }
        let null = file.null.as_ref().map(|n| validate_null(n, &file)).transpose().map_err(bad)?;
        let analysis = super::analysis::validate(&file.analysis, &file, null.is_some()).map_err(bad)?;
        Ok(Campaign {
            name: file.name.clone(),
            path: path.into(),
            text: text.to_string(),
            master_seed: file.master_seed,
            replicates: file.replicates as usize,
            seed_scope: file.seed_scope,
            base_scene: base_with_set,
            set: file.set.into_iter().collect(),
            grid: file.grid.into_iter().collect(),
            zip: file.zip.into_iter().collect(),
            output,
            sample,
            null,
            analysis,
        })
    }
}

/// A spread needs two packings; a jitter beyond a quarter spacing is refused by the scene too
/// (neighbours closer than half a spacing).
fn validate_null(null: &NullFile, file: &CampaignFile) -> Result<Null, String> {
    if null.packings < 2 {
        return Err(format!("[null] packings = {}: must be at least 2 (a spread needs two)", null.packings));
    }
    if !(null.jitter_spacings > 0.0 && null.jitter_spacings <= 0.25) {
        return Err(format!(
            "[null] jitter_spacings = {}: must be within (0, 0.25], as [block] jitter_spacings",
            null.jitter_spacings
        ));
    }
    if file.sample.is_some() {
        return Err("[null]: not with [sample] (the null group is drawn per grid point, not per sample point)".into());
    }
    if file.grid.keys().chain(file.zip.keys()).any(|k| k.starts_with("block.jitter")) {
        return Err("[null]: the grid or zip varies block.jitter_*, which the null group sets itself".into());
    }
    if null.fields_on_packings && file.set.keys().any(|k| k.starts_with("block.jitter")) {
        return Err("[null] fields_on_packings = true: [set] gives block.jitter_*, which the packings set".into());
    }
    if null.fields_on_packings && file.replicates > null.packings {
        return Err(format!(
            "[null] fields_on_packings = true: replicates = {} needs as many packings, [null] packings = {}",
            file.replicates, null.packings
        ));
    }
    Ok(Null {
        packings: null.packings as usize,
        jitter_spacings: null.jitter_spacings,
        fields_on_packings: null.fields_on_packings,
    })
}

/// The value at a dotted key path, if there is one.
fn get_path<'a>(table: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let (first, rest) = path.split_once('.').unwrap_or((path, ""));
    let value = table.get(first)?;
    if rest.is_empty() { Some(value) } else { get_path(value.as_table()?, rest) }
}

/// Each sampled key is in no other section, and numeric where the scene (with [set]) has it.
fn check_sample_keys(sample: &Sample, file: &CampaignFile, scene: &toml::Table) -> Result<(), String> {
    let sections: [(&str, Vec<&String>); 3] =
        [("set", file.set.keys().collect()), ("grid", file.grid.keys().collect()), ("zip", file.zip.keys().collect())];
    for key in &sample.keys {
        if let Some((section, _)) =
            sections.iter().find(|(_, keys)| keys.iter().any(|k| scene_key(k) == scene_key(key)))
        {
            return Err(format!(
                "[sample.parameters] {key:?}: also in [{section}]; a key is either sampled or set/listed, not both"
            ));
        }
        match get_path(scene, &scene_key(key)) {
            Some(toml::Value::Float(_) | toml::Value::Integer(_)) | None => {}
            Some(other) => {
                return Err(format!(
                    "[sample.parameters] {key:?}: the scene's value there is {other}, not a number; \
                     only numeric keys can be sampled"
                ));
            }
        }
    }
    Ok(())
}

/// Every drawn point makes a valid scene on the first job's; an error names the point and, where
/// one parameter alone breaks the scene, that parameter.
fn check_sample_points(sample: &Sample, reference: &toml::Table, path: &Path) -> Result<(), String> {
    let n = sample.points.len();
    for p in 1..n {
        let values = sample.values(p);
        let mut scene = reference.clone();
        for (key, value) in &values {
            set_path(&mut scene, &scene_key(key), value.clone())
                .map_err(|e| format!("[sample.parameters] {key:?}: {e}"))?;
        }
        if let Err(e) = check_scene(&scene, path) {
            let culprit = values.iter().find(|(key, value)| {
                let mut alone = reference.clone();
                set_path(&mut alone, &scene_key(key), value.clone()).is_ok() && check_scene(&alone, path).is_err()
            });
            return Err(match culprit {
                Some((key, value)) => format!(
                    "[sample.parameters] {key:?} = {value} at sample point {p} (of {n}): not a valid scene value: {e}"
                ),
                None => format!("sample point {p} (of {n}) on the first job's scene: {e}"),
            });
        }
    }
    Ok(())
}

/// Parses and validates a scene table; the error text is the scene's own (it names the key).
pub fn check_scene(table: &toml::Table, campaign: &Path) -> Result<Scene, String> {
    let text = toml::to_string(table).map_err(|e| e.to_string())?;
    Scene::parse(&text, campaign).map_err(|e| {
        let message = e.to_string();
        // The scene error starts with the path we gave it; keep the part after it.
        let prefix = format!("{}: ", campaign.display());
        message.strip_prefix(&prefix).unwrap_or(&message).to_string()
    })
}
