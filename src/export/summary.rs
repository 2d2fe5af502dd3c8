//! The campaign tables: `summary.csv` (one row per job, failed jobs included with their status and
//! reason) and `stats.csv` (one row per group x metric), read from the committed result files.
//! Units are in the column names. The same tables as Parquet are `parquet`'s (the default `parquet`
//! feature).

use super::csv_text::csv_text;
use crate::campaign::spec::NULL_FIELD;
use crate::campaign::{Job, Plan};
use crate::metrics::{CRACKED_DAMAGE, cracks};
use crate::scene::Scene;
use crate::solver::RunSummary;
use crate::stats::analysis::Analysis;
use crate::stats::{self, Outcome, Statistics};
use crate::store::record::{JobStatus, RunRecord};
use crate::store::records::{Record, record};
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::Path;

pub use crate::metrics::columns::{METRICS, NULL_METRICS, metric_names};

/// One job's row.
pub struct Row {
    pub index: usize,
    pub id: String,
    pub field: String,
    pub replicate: usize,
    pub seed_hex: String,
    /// The grid and zip values by key path, as the campaign gives them (numbers stay numbers).
    pub cell: Vec<(String, toml::Value)>,
    /// The [sample] point and its drawn values by key path (columns after the cell's).
    pub sample_point: Option<usize>,
    pub sample: Vec<(String, f64)>,
    pub status: String,
    /// The failure's kind (`record::RunFailure::kind`; "" when ok) and its words.
    pub failure: String,
    pub reason: String,
    /// The simulation this row's result is (`plan::simulation_id`): jobs of equal physics share it,
    /// whichever shard ran them and whether or not one committed the other's result.
    pub simulation: String,
    /// The packing the job's particles sit on: its jitter seed, none on the regular lattice. Runs
    /// of two field types on one packing are a pair.
    pub packing: Option<i64>,
    /// How the projectile's flight ended (`metrics::Fate` in the file's words; "failed" for a failed
    /// job, "" without a projectile).
    pub outcome: String,
    pub wall_time_s: f64,
    pub metrics: BTreeMap<String, f64>,
    /// Per sample: time (s), projectile speed along its axis (m/s), contact force along it (N),
    /// target kinetic, internal energy and balance error (J).
    pub history: Vec<[f64; 6]>,
}

fn history_of(summary: Option<&RunSummary>) -> Vec<[f64; 6]> {
    let samples = summary.map_or(&[][..], |s| &s.history[..]);
    samples
        .iter()
        .map(|s| {
            let e = &s.energy;
            let balance =
                e.kinetic_j + e.projectile_kinetic_j + e.internal_j + e.viscous_j + e.hourglass_j + e.contact_j
                    - e.boundary_work_j
                    - e.initial_j;
            // Normal impact flies in -z: the axial speed and force are the negated z components.
            let (speed, force) =
                s.projectile.map_or((f64::NAN, f64::NAN), |p| (-p.velocity_m_s[2], p.contact_force_n[2]));
            [s.time_s, speed, force, e.kinetic_j, e.internal_j, balance]
        })
        .collect()
}

/// The rows of every job of the plan that has a committed result, in plan order.
pub fn rows(dir: &Path, plan: &Plan) -> Result<Vec<Row>> {
    let mut out = Vec::new();
    let with_null = plan.jobs.iter().any(|j| j.field == NULL_FIELD);
    // Per point, the null runs' cracked cells; per row, its field's interface cells.
    let mut null_cracked: BTreeMap<String, Vec<Vec<bool>>> = BTreeMap::new();
    let mut interfaces: Vec<Option<Vec<bool>>> = Vec::new();
    for job in &plan.jobs {
        // Only a sound record of this job under this plan (`store::records`; export names the others).
        let Record::Committed(r) = record(dir, &job.id, &plan.hash) else {
            continue;
        };
        let metrics: BTreeMap<String, f64> = METRICS
            .iter()
            .map(|(name, of)| {
                let value = match (&r.metrics, &r.summary) {
                    (Some(m), Some(s)) => of(m, s),
                    _ => f64::NAN,
                };
                (name.to_string(), value)
            })
            .collect();
        let ok = r.status == JobStatus::Ok;
        let point = point_of(&job.cell);
        let mut interface = None;
        if let (true, true, Some(m)) = (with_null, ok, &r.metrics) {
            if job.field == NULL_FIELD {
                let cracked = m.damage_field.iter().map(|&d| d >= CRACKED_DAMAGE).collect();
                null_cracked.entry(point.clone()).or_default().push(cracked);
            } else {
                interface = field_interfaces(dir, job, &r)?;
            }
        }
        interfaces.push(interface);
        out.push(Row {
            index: job.index,
            id: job.id.clone(),
            field: job.field.clone(),
            replicate: job.replicate,
            seed_hex: format!("{:016x}", job.seed),
            cell: job.cell.iter().filter(|(k, _)| k != "field").cloned().collect(),
            sample_point: job.sample_point,
            sample: job.sample.iter().map(|(k, v)| (k.clone(), v.as_float().unwrap_or(f64::NAN))).collect(),
            status: crate::scene::file_name(&r.status),
            failure: r.failure.as_ref().map_or("", |f| f.kind()).to_string(),
            reason: r.reason(),
            simulation: crate::campaign::plan::simulation_id(job).unwrap_or_else(|| job.id.clone()),
            packing: packing_of(&job.scene),
            outcome: match r.metrics.as_ref().and_then(|m| m.projectile) {
                _ if !ok => "failed".to_string(),
                Some(p) => crate::scene::file_name(&p.outcome),
                None => String::new(),
            },
            wall_time_s: r.wall_time_s,
            metrics,
            history: history_of(r.summary.as_ref()),
        });
    }
    null_interface_shares(&mut out, &interfaces, &null_cracked);
    Ok(out)
}

/// The jitter seed of a jittered packing.
fn packing_of(scene: &toml::Table) -> Option<i64> {
    let block = scene.get("block")?.as_table()?;
    let jitter = block.get("jitter_spacings").and_then(|j| j.as_float()).unwrap_or(0.0);
    (jitter > 0.0).then(|| block.get("jitter_seed").and_then(|s| s.as_integer())).flatten()
}

/// A job's point: its cell without the field, as "key=value ..." (the statistics' groups).
fn point_of(cell: &[(String, toml::Value)]) -> String {
    cell.iter().filter(|(k, _)| k != "field").map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" ")
}

/// The interface cells of a job's field (`cracks::interface_cells`), None for a field without
/// interfaces. The field is not stored: it is a pure function of the job's scene and seed.
fn field_interfaces(dir: &Path, job: &Job, record: &RunRecord) -> Result<Option<Vec<bool>>> {
    let path = dir.join("jobs").join(&job.id).join("result.json");
    let file = toml::Value::Table(record.scene.clone())
        .try_into()
        .with_context(|| format!("{}: the job's scene does not parse", path.display()))?;
    let scene = Scene::validate(file, &job.id).with_context(|| format!("{}: the job's scene", path.display()))?;
    Ok(scene.field().map(|f| cracks::interface_cells(&scene.lattice, &f.selected)).filter(|i| i.iter().any(|&c| c)))
}

/// Fills `NULL_METRICS` (docs/ENSEMBLE.md §2): cracks that ignored the field would lie on its
/// interfaces as often as the null group's cracks of the same point do.
fn null_interface_shares(
    rows: &mut [Row],
    interfaces: &[Option<Vec<bool>>],
    null_cracked: &BTreeMap<String, Vec<Vec<bool>>>,
) {
    for (row, interface) in rows.iter_mut().zip(interfaces) {
        let point = point_of(&row.cell);
        let expected = match (interface, null_cracked.get(&point)) {
            (Some(i), Some(null)) => cracks::null_interface_share(i, null),
            _ => f64::NAN,
        };
        let excess = row.metrics["interface_share_1"] - expected;
        row.metrics.insert(NULL_METRICS[0].into(), expected);
        row.metrics.insert(NULL_METRICS[1].into(), excess);
    }
}

pub use crate::campaign::plan::cell_text;

/// summary.csv: one row per job; a failed job's metrics are NaN.
pub fn summary_csv(rows: &[Row]) -> String {
    let cell_keys: Vec<String> =
        rows.first().map(|r| r.cell.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default();
    let mut header =
        vec!["index", "job_id", "field", "replicate", "seed_hex"].into_iter().map(String::from).collect::<Vec<_>>();
    header.extend(cell_keys.iter().cloned());
    if let Some(first) = rows.first().filter(|r| r.sample_point.is_some()) {
        header.push("sample_point".into());
        header.extend(first.sample.iter().map(|(k, _)| k.clone()));
    }
    header.extend(["status", "outcome", "failure", "reason", "wall_time_s"].map(String::from));
    header.extend(metric_names().map(String::from));
    let mut lines = vec![header];
    for r in rows {
        let ok = r.status == "ok";
        let mut cells =
            vec![r.index.to_string(), r.id.clone(), r.field.clone(), r.replicate.to_string(), r.seed_hex.clone()];
        cells.extend(r.cell.iter().map(|(_, v)| cell_text(v)));
        if let Some(point) = r.sample_point {
            cells.push(point.to_string());
            cells.extend(r.sample.iter().map(|(_, v)| format!("{v}")));
        }
        cells.extend([
            r.status.clone(),
            r.outcome.clone(),
            r.failure.clone(),
            r.reason.clone(),
            format!("{}", r.wall_time_s),
        ]);
        cells.extend(metric_names().map(|n| if ok { format!("{}", r.metrics[n]) } else { "NaN".into() }));
        lines.push(cells);
    }
    csv_text(lines)
}

/// The statistics' groups are field x grid/zip cell: a [sample] study asks for the spread over its
/// drawn points, so the points of a cell are pooled (n = points x replicates), not grouped apart.
pub fn outcomes(rows: &[Row]) -> Vec<Outcome> {
    rows.iter()
        .map(|r| Outcome {
            field: r.field.clone(),
            point: point_of(&r.cell),
            ok: r.status == "ok",
            run: r.simulation.clone(),
            packing: r.packing,
            metrics: r.metrics.clone(),
        })
        .collect()
}

/// Aggregates the rows into statistics under the campaign's declared analysis.
pub fn statistics(rows: &[Row], analysis: &Analysis) -> Statistics {
    stats::aggregate(&outcomes(rows), analysis)
}
