//! Expansion of a campaign into jobs: the grid crossed (first key slowest), each grid cell crossed
//! with the zip points, each of those with the [sample] points, each of those with the replicates.
//! A job's id is a versioned hash of its canonical key (the fully resolved scene, sampled values
//! included, and the seed), so it is the same on every run and machine.

use super::spec::{Campaign, CampaignError, NULL_FIELD, SeedScope, check_scene, scene_key, set_path};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Bumped when the canonical key changes meaning: ids of version 1 stay valid as long as it is 1.
pub const JOB_KEY_VERSION: u32 = 1;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Job {
    pub index: usize,
    pub id: String,
    /// The grid and zip values of the job's cell, by key path.
    pub cell: Vec<(String, toml::Value)>,
    /// The [sample] point's index and drawn values, by key path (none without a [sample] section).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_point: Option<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sample: Vec<(String, toml::Value)>,
    pub replicate: usize,
    /// The seed of the job's random streams (written to heterogeneity.seed when the scene has one).
    pub seed: u64,
    /// The field type, for grouping ("homogeneous" when the scene has no heterogeneity).
    pub field: String,
    /// The resolved scene.
    pub scene: toml::Table,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    pub campaign: String,
    /// "3 field x 2 projectile.speed_m_s x 4 replicates = 24 jobs", "3 field x 8 lhs points x 2 replicates = 48 jobs".
    pub description: String,
    /// Hash of the job ids in order: two plans with the same hash run the same jobs.
    pub hash: String,
    pub jobs: Vec<Job>,
}

/// A grid or zip value as text: a string without its quotes, anything else as TOML writes it.
pub fn cell_text(value: &toml::Value) -> String {
    value.as_str().map_or_else(|| value.to_string(), str::to_string)
}

/// A job's grid and zip values but its field type, `key=value` apart by spaces (empty without a
/// grid beyond the field types): its point, as the report and the progress lines name it.
pub fn point_label(cell: &[(String, toml::Value)]) -> String {
    cell.iter()
        .filter(|(k, _)| k != "field")
        .map(|(k, v)| format!("{k}={}", cell_text(v)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The simulation a job stands for: its resolved scene, without the seed where the field draws no
/// random numbers (homogeneous). Jobs with equal physics keys give bit-identical results (the solver is
/// deterministic), so a campaign runs one of them and commits its result for the others: the
/// homogeneous replicates of a study cost one run.
pub fn physics_key(job: &Job) -> Result<String, String> {
    let mut scene = job.scene.clone();
    if job.field == "homogeneous"
        && let Some(toml::Value::Table(h)) = scene.get_mut("heterogeneity")
    {
        h.remove("seed");
    }
    canonical_json(&toml::Value::Table(scene))
}

/// A short digest of the job's physics key: the simulation it stands for, whoever ran it (`None`
/// where the key cannot be written).
pub fn simulation_id(job: &Job) -> Option<String> {
    physics_key(job).ok().map(|key| hash_hex(&key))
}

/// A key's canonical JSON text: keys sorted, -0.0 written as 0.0, NaN and infinities refused.
pub fn canonical_json(value: &toml::Value) -> Result<String, String> {
    Ok(match value {
        toml::Value::String(s) => serde_json::to_string(s).map_err(|e| e.to_string())?,
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => {
            if !f.is_finite() {
                return Err(format!("{f} is not a finite number"));
            }
            let f = if *f == 0.0 { 0.0 } else { *f };
            format!("{f:?}")
        }
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => serde_json::to_string(&d.to_string()).map_err(|e| e.to_string())?,
        toml::Value::Array(items) => {
            let parts: Result<Vec<String>, String> = items.iter().map(canonical_json).collect();
            format!("[{}]", parts?.join(","))
        }
        toml::Value::Table(table) => {
            let mut keys: Vec<&String> = table.keys().collect();
            keys.sort();
            let mut parts = Vec::new();
            for k in keys {
                parts.push(format!(
                    "{}:{}",
                    serde_json::to_string(k).map_err(|e| e.to_string())?,
                    canonical_json(&table[k])?
                ));
            }
            format!("{{{}}}", parts.join(","))
        }
    })
}

fn hash_hex(text: &str) -> String {
    blake3::hash(text.as_bytes()).to_hex()[..16].to_string()
}

/// A seed from a hash, in [0, 2^63) so that it fits a TOML integer.
fn seed_of(text: &str) -> u64 {
    let bytes = blake3::hash(text.as_bytes());
    u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("8 bytes")) >> 1
}

/// A job: its field type is the scene's, and its id the digest of its resolved scene and seed.
fn job_of(
    index: usize,
    cell: Vec<(String, toml::Value)>,
    sample_point: Option<usize>,
    sample: Vec<(String, toml::Value)>,
    replicate: usize,
    seed: u64,
    scene: toml::Table,
) -> Result<Job, String> {
    let field = scene
        .get("heterogeneity")
        .and_then(|h| h.get("field"))
        .and_then(|f| f.as_str())
        .unwrap_or("homogeneous")
        .to_string();
    let key = format!(
        "heterosph-job-v{JOB_KEY_VERSION}:{{\"scene\":{},\"seed\":{seed}}}",
        canonical_json(&toml::Value::Table(scene.clone()))?
    );
    Ok(Job { index, id: hash_hex(&key), cell, sample_point, sample, replicate, seed, field, scene })
}

/// The plan of one scene run as it stands (`simulate`): one job, whose seed is the scene's own
/// (`heterogeneity.seed`, 0 without one), so its id is the one a campaign gives the same scene and seed.
/// `path` is the scene file, named in errors.
pub fn of_scene(name: &str, scene: toml::Table, path: &Path) -> Result<Plan, CampaignError> {
    let bad = |message: String| CampaignError::Invalid { path: path.into(), message };
    let seed = match scene.get("heterogeneity").and_then(|h| h.get("seed")) {
        None => 0,
        Some(toml::Value::Integer(seed)) if *seed >= 0 => *seed as u64,
        Some(other) => return Err(bad(format!("[heterogeneity] seed = {other}: expected a whole number >= 0"))),
    };
    let job = job_of(0, Vec::new(), None, Vec::new(), 0, seed, scene).map_err(bad)?;
    let hash = hash_hex(&format!("heterosph-plan-v1/{name}/{}", job.id));
    Ok(Plan { campaign: name.to_string(), description: "1 scene = 1 job".into(), hash, jobs: vec![job] })
}

/// Expands the campaign; every job's scene is validated, and an error names the campaign file and
/// the job's cell.
pub fn expand(campaign: &Campaign) -> Result<Plan, CampaignError> {
    expand_jobs(campaign).map_err(|message| CampaignError::Invalid { path: campaign.path.clone(), message })
}

fn expand_jobs(campaign: &Campaign) -> Result<Plan, String> {
    let grid_sizes: Vec<usize> = campaign.grid.iter().map(|(_, v)| v.len()).collect();
    let cells: usize = grid_sizes.iter().product();
    let zip_points = campaign.zip.first().map_or(1, |(_, v)| v.len());
    let sample_points = campaign.sample.as_ref().map_or(1, |s| s.points.len());
    let mut jobs = Vec::new();
    for cell_index in 0..cells {
        // Odometer over the grid axes, the last fastest.
        let mut rest = cell_index;
        let mut choice = vec![0; grid_sizes.len()];
        for (k, size) in grid_sizes.iter().enumerate().rev() {
            choice[k] = rest % size;
            rest /= size;
        }
        for z in 0..zip_points {
            let mut cell: Vec<(String, toml::Value)> =
                campaign.grid.iter().zip(&choice).map(|((key, values), &c)| (key.clone(), values[c].clone())).collect();
            cell.extend(campaign.zip.iter().map(|(key, values)| (key.clone(), values[z].clone())));
            let cell_text = canonical_json(&toml::Value::Table(cell.iter().cloned().collect()))?;
            for point in 0..sample_points {
                let sample = campaign.sample.as_ref().map(|s| s.values(point)).unwrap_or_default();
                // Without [sample] the texts are those of before it existed, so old ids stay valid.
                let (point_seed_text, point_text) = match &campaign.sample {
                    None => (String::new(), String::new()),
                    Some(_) => {
                        let values = canonical_json(&toml::Value::Table(sample.iter().cloned().collect()))?;
                        (format!("sample/{values}/"), format!(", sample point {point} {values}"))
                    }
                };
                for replicate in 0..campaign.replicates {
                    let seed = match campaign.seed_scope {
                        SeedScope::Replicate => {
                            seed_of(&format!("heterosph-seed-v1/{}/replicate/{replicate}", campaign.master_seed))
                        }
                        SeedScope::Job => seed_of(&format!(
                            "heterosph-seed-v1/{}/job/{cell_text}/{point_seed_text}{replicate}",
                            campaign.master_seed
                        )),
                    };
                    let mut scene = campaign.base_scene.clone();
                    for (key, value) in cell.iter().chain(&sample) {
                        set_path(&mut scene, &scene_key(key), value.clone())?;
                    }
                    if scene.contains_key("heterogeneity") {
                        set_path(&mut scene, "heterogeneity.seed", toml::Value::Integer(seed as i64))?;
                    }
                    if let Some(null) = campaign.null.filter(|n| n.fields_on_packings && !homogeneous(&scene)) {
                        let point = canonical_json(&toml::Value::Table(point_of(&cell).into_iter().collect()))?;
                        jitter(&mut scene, campaign.master_seed, &point, replicate, null.jitter_spacings)?;
                    }
                    check_scene(&scene, &campaign.path)
                        .map_err(|e| format!("job with {cell_text}{point_text}, replicate {replicate}: {e}"))?;
                    jobs.push(job_of(
                        jobs.len(),
                        cell.clone(),
                        campaign.sample.as_ref().map(|_| point),
                        sample.clone(),
                        replicate,
                        seed,
                        scene,
                    )?);
                }
            }
        }
    }
    let null_jobs = null_jobs(campaign, &jobs)?;
    jobs.extend(null_jobs);
    let mut factors: Vec<String> = campaign.grid.iter().map(|(k, v)| format!("{} {k}", v.len())).collect();
    if !campaign.zip.is_empty() {
        let keys: Vec<&str> = campaign.zip.iter().map(|(k, _)| k.as_str()).collect();
        factors.push(format!("{zip_points} zip points ({})", keys.join(", ")));
    }
    if let Some(sample) = &campaign.sample {
        factors.push(format!("{sample_points} {} points", sample.method.name()));
    }
    factors.push(format!("{} replicates", campaign.replicates));
    let null = campaign.null.map_or(String::new(), |n| format!(" + the null group, {} packings a point", n.packings));
    let description = format!("{}{null} = {} jobs", factors.join(" x "), jobs.len());
    let ids: Vec<&str> = jobs.iter().map(|j| j.id.as_str()).collect();
    let hash = hash_hex(&format!("heterosph-plan-v1/{}/{}", campaign.name, ids.join(",")));
    Ok(Plan { campaign: campaign.name.clone(), description, hash, jobs })
}

/// A cell without its field type: the point the null group is drawn at.
fn point_of(cell: &[(String, toml::Value)]) -> Vec<(String, toml::Value)> {
    cell.iter().filter(|(k, _)| scene_key(k) != "heterogeneity.field").cloned().collect()
}

fn homogeneous(scene: &toml::Table) -> bool {
    scene.get("heterogeneity").and_then(|h| h.get("field")).and_then(|f| f.as_str()).is_none_or(|f| f == "homogeneous")
}

/// Puts `scene` on the null group's packing `packing` of the point `point_text`: its jitter, and its
/// seed drawn from the master seed and the point, which it returns.
fn jitter(
    scene: &mut toml::Table,
    master_seed: u64,
    point_text: &str,
    packing: usize,
    spacings: f64,
) -> Result<u64, String> {
    let seed = seed_of(&format!("heterosph-null-v1/{master_seed}/{point_text}/{packing}"));
    set_path(scene, "block.jitter_spacings", toml::Value::Float(spacings))?;
    set_path(scene, "block.jitter_seed", toml::Value::Integer(seed as i64))?;
    Ok(seed)
}

/// The null group ([null]): at every point of the grid and zip (the cells without their field type),
/// the homogeneous material on `packings` jittered packings, each packing's seed drawn from the
/// master seed and the point. Their field is `NULL_FIELD`, so the statistics group them apart.
fn null_jobs(campaign: &Campaign, jobs: &[Job]) -> Result<Vec<Job>, String> {
    let Some(null) = campaign.null else { return Ok(Vec::new()) };
    let mut points: Vec<Vec<(String, toml::Value)>> = Vec::new();
    for job in jobs {
        let point = point_of(&job.cell);
        if !points.contains(&point) {
            points.push(point);
        }
    }
    let mut out = Vec::new();
    for point in points {
        let point_text = canonical_json(&toml::Value::Table(point.iter().cloned().collect()))?;
        for packing in 0..null.packings {
            // The homogeneous material: no heterogeneity, whatever [set] or the point give it.
            let mut scene = campaign.base_scene.clone();
            scene.remove("heterogeneity");
            for (key, value) in point.iter().filter(|(k, _)| !scene_key(k).starts_with("heterogeneity.")) {
                set_path(&mut scene, &scene_key(key), value.clone())?;
            }
            let seed = jitter(&mut scene, campaign.master_seed, &point_text, packing, null.jitter_spacings)?;
            check_scene(&scene, &campaign.path)
                .map_err(|e| format!("null job with {point_text}, packing {packing}: {e}"))?;
            let mut job = job_of(jobs.len() + out.len(), point.clone(), None, Vec::new(), packing, seed, scene)?;
            job.field = NULL_FIELD.to_string();
            out.push(job);
        }
    }
    Ok(out)
}
