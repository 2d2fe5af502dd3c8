//! `heterosph export DIR [--format parquet|csv]`: the summary, statistics, claims and history tables from the
//! committed result files (of every shard).

use super::Outcome;
use crate::export::{stats_table, summary};
use crate::store::atomic::write_atomically;
use anyhow::Result;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Parquet,
    Csv,
}

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory.
    dir: PathBuf,
    /// summary/stats/histories as Parquet (zstd), or summary/stats as CSV.
    #[arg(long, value_enum, default_value = "parquet")]
    format: Format,
}

pub fn run(args: Args) -> Result<Outcome> {
    let plan = crate::campaign::results::read_plan(&args.dir)?;
    let rows = summary::rows(&args.dir, &plan)?;
    for corrupt in &crate::campaign::results::status_of(&args.dir, &plan).corrupt {
        eprintln!("skipped a corrupt record: {corrupt} (`heterosph resume` runs the job again)");
    }
    let analysis = crate::campaign::analysis::of_results(&args.dir)?;
    let stats = summary::statistics(&rows, &analysis);
    let written = match args.format {
        Format::Csv => {
            write_atomically(&args.dir.join("summary.csv"), summary::summary_csv(&rows).as_bytes())?;
            write_atomically(&args.dir.join("stats.csv"), stats_table::csv(&stats_table::stats(&stats)).as_bytes())?;
            write_atomically(&args.dir.join("claims.csv"), stats_table::csv(&stats_table::claims(&stats)).as_bytes())?;
            "summary.csv, stats.csv and claims.csv"
        }
        Format::Parquet => write_parquet(&args.dir, &rows, &stats)?,
    };
    eprintln!(
        "{}: {} of {} jobs exported ({} failed); {} statistics rows, {} comparisons in the family, {} claims; wrote \
         {written} in {}",
        plan.campaign,
        rows.len(),
        plan.jobs.len(),
        rows.iter().filter(|r| r.status != "ok").count(),
        stats.rows.len(),
        stats.family_size,
        stats.claims.len(),
        args.dir.display()
    );
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    Ok(Outcome::of_jobs(failed, plan.jobs.len() - rows.len()))
}

#[cfg(feature = "parquet")]
fn write_parquet(
    dir: &std::path::Path,
    rows: &[summary::Row],
    stats: &crate::stats::Statistics,
) -> Result<&'static str> {
    use crate::export::parquet;
    parquet::write_summary(&dir.join("summary.parquet"), rows)?;
    parquet::write_table(&dir.join("stats.parquet"), &stats_table::stats(stats))?;
    parquet::write_table(&dir.join("claims.parquet"), &stats_table::claims(stats))?;
    parquet::write_histories(&dir.join("histories.parquet"), rows)?;
    Ok("summary.parquet, stats.parquet, claims.parquet and histories.parquet")
}

#[cfg(not(feature = "parquet"))]
fn write_parquet(_: &std::path::Path, _: &[summary::Row], _: &crate::stats::Statistics) -> Result<&'static str> {
    anyhow::bail!("this build has no Parquet support (cargo feature `parquet`); use --format csv")
}
