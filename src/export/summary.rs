//! The campaign tables: `summary.csv` (one row per job, failed jobs included with their status and
//! reason) and `stats.csv` (one row per group x metric), read from the committed result files.
//! Units are in the column names. The same tables as Parquet are `parquet`'s (the default `parquet`
//! feature).

use crate::campaign::Plan;
use crate::stats::{self, MetricStats, Outcome};
use std::collections::BTreeMap;
use std::path::Path;

/// The metrics a summary row carries: column name and JSON pointer into result.json.
pub const METRICS: [(&str, &str); 10] = [
    ("residual_velocity_m_s", "/metrics/projectile/residual_velocity_m_s"),
    ("damaged_fraction_1", "/metrics/damage/damaged_fraction_1"),
    ("mean_damage_1", "/metrics/damage/mean_damage_1"),
    ("front_crater_area_m2", "/metrics/damage/front_crater_area_m2"),
    ("rear_spall_area_m2", "/metrics/damage/rear_spall_area_m2"),
    ("crack_count_1", "/metrics/damage/crack_count"),
    ("asymmetry_index_1", "/metrics/symmetry/asymmetry_index"),
    ("coarse_asymmetry_index_1", "/metrics/coarse_asymmetry_index"),
    ("fourfold_fraction_1", "/metrics/angular_spectrum/fourfold_fraction_1"),
    ("energy_error_1", "/summary/max_relative_energy_error"),
];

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
    pub reason: String,
    /// The simulation this row's result is (`plan::simulation_id`): jobs of equal physics share it,
    /// whichever shard ran them and whether or not one committed the other's result.
    pub simulation: String,
    /// How the projectile's flight ended (`metrics::Fate` in the file's words; "failed" for a failed
    /// job, "" without a projectile).
    pub outcome: String,
    pub wall_time_s: f64,
    pub metrics: BTreeMap<String, f64>,
    /// Per sample: time (s), projectile speed along its axis (m/s), contact force along it (N),
    /// target kinetic, internal energy and balance error (J).
    pub history: Vec<[f64; 6]>,
}

fn history_of(r: &serde_json::Value) -> Vec<[f64; 6]> {
    let samples = r.pointer("/summary/history").and_then(|h| h.as_array()).cloned().unwrap_or_default();
    let f = |v: &serde_json::Value, p: &str| v.pointer(p).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
    samples
        .iter()
        .map(|s| {
            let e = &s["energy"];
            let balance = ["kinetic_j", "projectile_kinetic_j", "internal_j", "viscous_j", "hourglass_j", "contact_j"]
                .iter()
                .map(|k| e[k].as_f64().unwrap_or(f64::NAN))
                .sum::<f64>()
                - f(e, "/boundary_work_j")
                - f(e, "/initial_j");
            // Normal impact flies in -z: the axial speed and force are the negated z components.
            [
                f(s, "/time_s"),
                -f(s, "/projectile/velocity_m_s/2"),
                f(s, "/projectile/contact_force_n/2"),
                f(e, "/kinetic_j"),
                f(e, "/internal_j"),
                balance,
            ]
        })
        .collect()
}

/// The rows of every job of the plan that has a committed result, in plan order.
pub fn rows(dir: &Path, plan: &Plan) -> Vec<Row> {
    let mut out = Vec::new();
    for job in &plan.jobs {
        // Only a sound record of this job under this plan (`store::record`; export names the others).
        let crate::campaign::store::Record::Committed(_, r) = crate::campaign::store::record(dir, job, &plan.hash)
        else {
            continue;
        };
        let mut metrics: BTreeMap<String, f64> = METRICS
            .iter()
            .map(|(name, pointer)| (name.to_string(), r.pointer(pointer).and_then(|v| v.as_f64()).unwrap_or(f64::NAN)))
            .collect();
        // Results committed before the coarse index existed carry the damage field it comes from.
        if metrics["coarse_asymmetry_index_1"].is_nan() {
            metrics.insert("coarse_asymmetry_index_1".into(), coarse_index_of(&r));
        }
        out.push(Row {
            index: job.index,
            id: job.id.clone(),
            field: job.field.clone(),
            replicate: job.replicate,
            seed_hex: format!("{:016x}", job.seed),
            cell: job.cell.iter().filter(|(k, _)| k != "field").cloned().collect(),
            sample_point: job.sample_point,
            sample: job.sample.iter().map(|(k, v)| (k.clone(), v.as_float().unwrap_or(f64::NAN))).collect(),
            status: r["status"].as_str().unwrap_or("unknown").to_string(),
            reason: r["reason"].as_str().unwrap_or("").to_string(),
            simulation: crate::campaign::plan::simulation_id(job).unwrap_or_else(|| job.id.clone()),
            outcome: if r["status"] == "ok" {
                r.pointer("/metrics/projectile/outcome").and_then(|v| v.as_str()).unwrap_or("").to_string()
            } else {
                "failed".to_string()
            },
            wall_time_s: r["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            metrics,
            history: history_of(&r),
        });
    }
    out
}

/// The coarse asymmetry index from a result's stored damage field, lattice and scene (NaN without them).
fn coarse_index_of(r: &serde_json::Value) -> f64 {
    let counts: Option<Vec<usize>> = r
        .pointer("/metrics/lattice_counts")
        .and_then(|c| c.as_array())
        .map(|c| c.iter().filter_map(|v| v.as_u64().map(|v| v as usize)).collect());
    let damage: Option<Vec<f64>> = r
        .pointer("/metrics/damage_field")
        .and_then(|d| d.as_array())
        .map(|d| d.iter().filter_map(|v| v.as_f64()).collect());
    let number = |pointer: &str| r.pointer(pointer).and_then(|v| v.as_f64());
    match (counts.as_deref(), damage, number("/scene/projectile/diameter_m"), number("/scene/block/spacing_m")) {
        (Some(&[nx, ny, nz]), Some(damage), Some(diameter), Some(spacing)) => {
            crate::metrics::coarse_asymmetry_index([nx, ny, nz], &damage, 0.5 * diameter / spacing)
        }
        _ => f64::NAN,
    }
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) { format!("\"{}\"", text.replace('"', "\"\"")) } else { text.to_string() }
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
    header.extend(["status", "outcome", "reason", "wall_time_s"].map(String::from));
    header.extend(METRICS.iter().map(|(n, _)| n.to_string()));
    let mut csv = header.join(",") + "\n";
    for r in rows {
        let ok = r.status == "ok";
        let mut cells =
            vec![r.index.to_string(), r.id.clone(), r.field.clone(), r.replicate.to_string(), r.seed_hex.clone()];
        cells.extend(r.cell.iter().map(|(_, v)| csv_field(&cell_text(v))));
        if let Some(point) = r.sample_point {
            cells.push(point.to_string());
            cells.extend(r.sample.iter().map(|(_, v)| format!("{v}")));
        }
        cells.extend([r.status.clone(), r.outcome.clone(), csv_field(&r.reason), format!("{}", r.wall_time_s)]);
        cells.extend(METRICS.iter().map(|(n, _)| if ok { format!("{}", r.metrics[*n]) } else { "NaN".into() }));
        csv += &(cells.join(",") + "\n");
    }
    csv
}

/// The statistics' groups are field x grid/zip cell: a [sample] study asks for the spread over its
/// drawn points, so the points of a cell are pooled (n = points x replicates), not grouped apart.
pub fn outcomes(rows: &[Row]) -> Vec<Outcome> {
    rows.iter()
        .map(|r| Outcome {
            field: r.field.clone(),
            point: r.cell.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(" "),
            ok: r.status == "ok",
            run: r.simulation.clone(),
            metrics: r.metrics.clone(),
        })
        .collect()
}

/// stats.csv: one row per group x metric.
pub fn stats_csv(stats: &[MetricStats]) -> String {
    let mut csv = String::from("field,point,metric,n,mean,std,ci95_lo,ci95_hi,p05,p50,p95,mann_whitney_p,ks_p\n");
    let opt = |p: Option<f64>| p.map_or(String::new(), |v| format!("{v}"));
    for s in stats {
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            s.field,
            csv_field(&s.point),
            s.metric,
            s.n,
            s.mean,
            s.std,
            s.ci95_lo,
            s.ci95_hi,
            s.p05,
            s.p50,
            s.p95,
            opt(s.mann_whitney_p),
            opt(s.ks_p)
        );
    }
    csv
}

/// Aggregates the rows into statistics.
pub fn statistics(rows: &[Row]) -> Vec<MetricStats> {
    stats::aggregate(&outcomes(rows))
}
