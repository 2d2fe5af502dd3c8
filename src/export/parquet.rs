//! The campaign tables as Parquet (polars, zstd): summary.parquet (one row per job), stats.parquet
//! (one row per group x metric), claims.parquet (one row per claim x point x field type) and
//! histories.parquet (long format: one row per job and sample).
//! The only place polars appears.

use super::stats_table::{Table, Values};
use super::summary::{Row, metric_names};
use anyhow::{Context, Result};
use polars::prelude::{Column, DataFrame, ParquetCompression, ParquetWriter};
use std::path::Path;

fn write(path: &Path, mut frame: DataFrame) -> Result<()> {
    crate::store::atomic::write_atomically_with(path, |tmp| {
        let file = std::fs::File::create(tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        ParquetWriter::new(file)
            .with_compression(ParquetCompression::Zstd(None))
            .finish(&mut frame)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        Ok(())
    })
}

fn text(name: &str, values: impl Iterator<Item = String>) -> Column {
    Column::new(name.into(), values.collect::<Vec<String>>())
}

fn numbers(name: &str, values: impl Iterator<Item = f64>) -> Column {
    Column::new(name.into(), values.collect::<Vec<f64>>())
}

/// A grid or zip key's column: numbers as f64 (integers too, where the campaign mixes them with
/// floats), whole numbers alone as i64, booleans as booleans, anything else as text.
fn cell_column(name: &str, values: Vec<&toml::Value>) -> Column {
    use toml::Value;
    if values.iter().all(|v| v.is_integer()) {
        Column::new(name.into(), values.iter().filter_map(|v| v.as_integer()).collect::<Vec<i64>>())
    } else if values.iter().all(|v| v.is_integer() || v.is_float()) {
        numbers(name, values.iter().map(|v| v.as_float().unwrap_or_else(|| v.as_integer().unwrap_or(0) as f64)))
    } else if values.iter().all(|v| matches!(v, Value::Boolean(_))) {
        Column::new(name.into(), values.iter().filter_map(|v| v.as_bool()).collect::<Vec<bool>>())
    } else {
        text(name, values.iter().map(|v| super::summary::cell_text(v)))
    }
}

pub fn write_summary(path: &Path, rows: &[Row]) -> Result<()> {
    let mut columns = vec![
        Column::new("index".into(), rows.iter().map(|r| r.index as u64).collect::<Vec<u64>>()),
        text("job_id", rows.iter().map(|r| r.id.clone())),
        text("field", rows.iter().map(|r| r.field.clone())),
        Column::new("replicate".into(), rows.iter().map(|r| r.replicate as u64).collect::<Vec<u64>>()),
        text("seed_hex", rows.iter().map(|r| r.seed_hex.clone())),
    ];
    let keys: Vec<String> = rows.first().map(|r| r.cell.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default();
    for (k, key) in keys.iter().enumerate() {
        columns.push(cell_column(key, rows.iter().map(|r| &r.cell[k].1).collect()));
    }
    if let Some(first) = rows.first().filter(|r| r.sample_point.is_some()) {
        let points = rows.iter().map(|r| r.sample_point.unwrap_or_default() as u64).collect::<Vec<u64>>();
        columns.push(Column::new("sample_point".into(), points));
        for (k, (key, _)) in first.sample.iter().enumerate() {
            columns.push(numbers(key, rows.iter().map(|r| r.sample.get(k).map_or(f64::NAN, |s| s.1))));
        }
    }
    columns.push(text("status", rows.iter().map(|r| r.status.clone())));
    columns.push(text("outcome", rows.iter().map(|r| r.outcome.clone())));
    columns.push(text("failure", rows.iter().map(|r| r.failure.clone())));
    columns.push(text("reason", rows.iter().map(|r| r.reason.clone())));
    columns.push(numbers("wall_time_s", rows.iter().map(|r| r.wall_time_s)));
    for name in metric_names() {
        columns.push(numbers(name, rows.iter().map(|r| if r.status == "ok" { r.metrics[name] } else { f64::NAN })));
    }
    write(path, DataFrame::new_infer_height(columns)?)
}

/// A statistics table (`stats_table`: stats or claims) as Parquet, none as null.
pub fn write_table(path: &Path, table: &Table) -> Result<()> {
    let columns = table
        .iter()
        .map(|(name, values)| match values {
            Values::Text(v) => Column::new(name.into(), v.clone()),
            Values::Number(v) => Column::new(name.into(), v.clone()),
            Values::Optional(v) => Column::new(name.into(), v.clone()),
            Values::Count(v) => Column::new(name.into(), v.clone()),
            Values::Flag(v) => Column::new(name.into(), v.clone()),
        })
        .collect();
    write(path, DataFrame::new_infer_height(columns)?)
}

pub fn write_histories(path: &Path, rows: &[Row]) -> Result<()> {
    let samples = || rows.iter().flat_map(|r| r.history.iter().map(move |h| (r, h)));
    let columns = vec![
        text("job_id", samples().map(|(r, _)| r.id.clone())),
        text("field", samples().map(|(r, _)| r.field.clone())),
        numbers("t_s", samples().map(|(_, h)| h[0])),
        numbers("projectile_velocity_m_s", samples().map(|(_, h)| h[1])),
        numbers("contact_force_n", samples().map(|(_, h)| h[2])),
        numbers("kinetic_energy_j", samples().map(|(_, h)| h[3])),
        numbers("internal_energy_j", samples().map(|(_, h)| h[4])),
        numbers("energy_error_j", samples().map(|(_, h)| h[5])),
    ];
    write(path, DataFrame::new_infer_height(columns)?)
}
