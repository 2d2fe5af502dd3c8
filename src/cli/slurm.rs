//! `heterosph slurm CAMPAIGN.toml --shards N [--max-running K] [--cpus-per-task C] [--time T]
//! [--partition P] [--submit]`: writes `run.sbatch` (a job array, task I runs `submit --shard I/N`) and
//! `gather.sbatch` (`export`, after the array whatever its tasks ended in) into the results directory,
//! and with `--submit` submits them. Run again after a failure, it submits only the shards that still
//! have jobs without a committed result: completion is read from the result files, never from Slurm.

use super::Outcome;
use super::export::Format;
use super::run_flags::{at_least_one, positive_seconds};
use crate::campaign::results::record_plan;
use crate::campaign::{Campaign, Plan, Shard, plan};
use crate::store::atomic::write_atomically;
use crate::store::records::committed;
use anyhow::{Context, Result, anyhow, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign file (TOML).
    campaign: PathBuf,
    /// Results directory, on a filesystem every node sees (default results/<campaign name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of array tasks; task I runs the jobs whose plan index is I mod N.
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    shards: usize,
    /// At most K array tasks running at once (`--array=...%K`).
    #[arg(long, value_name = "K", value_parser = at_least_one)]
    max_running: Option<usize>,
    /// CPUs per array task; each task runs `submit --threads C`.
    #[arg(long, value_name = "C", value_parser = at_least_one, default_value = "1")]
    cpus_per_task: usize,
    /// Time limit per array task, in Slurm's format (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS).
    #[arg(long, value_name = "T", value_parser = slurm_time)]
    time: Option<String>,
    /// Slurm partition(s) for the array and the gather job.
    #[arg(long, value_name = "P", value_parser = slurm_partition)]
    partition: Option<String>,
    /// Wall-clock limit per job (s), passed to each shard's submit.
    #[arg(long, value_name = "S", value_parser = positive_seconds)]
    job_deadline_s: Option<f64>,
    /// The gather job's export format.
    #[arg(long, value_enum, default_value = "parquet")]
    format: Format,
    /// Submit the scripts with `sbatch --parsable` (the array, then gather with afterany) and print
    /// their job ids.
    #[arg(long)]
    submit: bool,
}

/// Slurm's time formats: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS.
fn slurm_time(text: &str) -> Result<String, String> {
    let expected = "expected Slurm's MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS, e.g. 2:00:00";
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match text.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, text),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let ok = days.is_none_or(digits) && parts.len() <= 3 && parts.iter().all(|p| digits(p));
    if !ok {
        return Err(format!("{text:?}: {expected}"));
    }
    if parts.iter().chain(days.iter()).all(|p| p.bytes().all(|b| b == b'0')) {
        return Err(format!("{text:?} is zero: a task needs some time ({expected})"));
    }
    Ok(text.into())
}

fn slurm_partition(text: &str) -> Result<String, String> {
    let ok = !text.is_empty() && text.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.,".contains(&b));
    if ok { Ok(text.into()) } else { Err(format!("{text:?}: expected a partition name (letters, digits, _ - . ,)")) }
}

/// `'text'` for bash, with single quotes escaped.
fn shell_quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// A path that goes into a script: absolute, valid UTF-8, and without what a script line or Slurm's
/// `%` patterns would misread.
fn script_path(path: &Path, what: &str) -> Result<String> {
    let text = path.to_str().ok_or_else(|| anyhow!("{what} {}: not valid UTF-8", path.display()))?;
    if text.contains(['\n', '"', '%']) {
        bail!("{what} {text:?}: a path in a batch script cannot hold a newline, '\"' or '%'");
    }
    Ok(text.into())
}

/// Array indices as Slurm writes them: `0-3`, `1,4-6`.
fn index_list(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j { indices[i].to_string() } else { format!("{}-{}", indices[i], indices[j]) });
        i = j + 1;
    }
    parts.join(",")
}

/// The shards with at least one job that has no committed result, each with that count.
fn incomplete_shards(dir: &Path, plan: &Plan, count: usize) -> Vec<(usize, usize)> {
    (0..count)
        .filter_map(|index| {
            let shard = Shard { index, count };
            let missing = shard.jobs(plan).iter().filter(|job| committed(dir, &job.id, &plan.hash).is_none()).count();
            (missing > 0).then_some((index, missing))
        })
        .collect()
}

struct Scripts {
    run: String,
    gather: String,
}

fn scripts(args: &Args, campaign: &Campaign, plan: &Plan, exe: &str, campaign_path: &str, dir: &str) -> Scripts {
    let name: String =
        campaign.name.chars().map(|c| if c.is_ascii_alphanumeric() || "_.-".contains(c) { c } else { '_' }).collect();
    let n = args.shards;
    let mut common = String::new();
    if let Some(p) = &args.partition {
        common += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &args.time {
        common += &format!("#SBATCH --time={t}\n");
    }
    let throttle = args.max_running.map_or(String::new(), |k| format!("%{k}"));
    let deadline = args.job_deadline_s.map_or(String::new(), |d| format!(" --job-deadline-s {d}"));
    let format = match args.format {
        Format::Parquet => "parquet",
        Format::Csv => "csv",
    };
    let (exe, campaign_q, dir_q) = (shell_quote(exe), shell_quote(campaign_path), shell_quote(dir));
    let run = format!(
        "#!/bin/bash\n\
         # Written by `heterosph slurm`: campaign {name} ({description}) as {n} shards; array task I runs the\n\
         # jobs whose plan index is I mod {n}. `heterosph slurm ... --submit` again submits only the shards\n\
         # that still have jobs without a committed result.\n\
         #SBATCH --job-name=heterosph-{name}\n\
         #SBATCH --array=0-{last}{throttle}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         {common}\
         #SBATCH --output=\"{dir}/logs/run-%A_%a.out\"\n\
         # exec: Slurm's SIGTERM (time limit, scancel) reaches heterosph, which stops cleanly: finished jobs\n\
         # stay committed, unfinished ones leave nothing.\n\
         exec {exe} submit {campaign_q} --out {dir_q} --threads {cpus}{deadline} \\\n    \
         --shard \"${{SLURM_ARRAY_TASK_ID:?run this script with sbatch, as a job array}}/{n}\"\n",
        description = plan.description,
        last = n - 1,
        cpus = args.cpus_per_task,
    );
    let gather = format!(
        "#!/bin/bash\n\
         # Written by `heterosph slurm`: the summary of every shard's results, once the array is over\n\
         # (submit with --dependency=afterany:<array job id>, so that it runs whatever the tasks ended in).\n\
         #SBATCH --job-name=heterosph-{name}-gather\n\
         #SBATCH --cpus-per-task=1\n\
         {common}\
         #SBATCH --output=\"{dir}/logs/gather-%j.out\"\n\
         {exe} status {dir_q}\n\
         exec {exe} export {dir_q} --format {format}\n"
    );
    Scripts { run, gather }
}

/// Runs `sbatch --parsable ARGS SCRIPT` in `dir` and returns the job id it prints.
fn sbatch(dir: &Path, args: &[String], script: &Path) -> Result<String> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .current_dir(dir)
        .output()
        .context("cannot run sbatch (is Slurm's client installed and on PATH?)")?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        bail!("sbatch {} {} failed ({}): {}", args.join(" "), script.display(), output.status, stderr.trim());
    }
    // --parsable prints `id` or `id;cluster`.
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        bail!("sbatch {}: expected a job id, got {:?} ({})", script.display(), stdout.trim(), stderr.trim());
    }
    Ok(id)
}

pub fn run(args: Args) -> Result<Outcome> {
    if args.format == Format::Parquet && !cfg!(feature = "parquet") {
        bail!("--format parquet: this build has no Parquet support (cargo feature `parquet`); pass --format csv");
    }
    let campaign = Campaign::load(&args.campaign)?;
    let plan = plan::expand(&campaign)?;
    let dir = args.out.clone().unwrap_or_else(|| Path::new("results").join(&campaign.name));
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("cannot create {}", logs.display()))?;
    // Absolute paths: the tasks run wherever Slurm starts them.
    let dir = std::fs::canonicalize(&dir).with_context(|| format!("cannot resolve {}", dir.display()))?;
    let campaign_path =
        std::fs::canonicalize(&args.campaign).with_context(|| format!("cannot resolve {}", args.campaign.display()))?;
    let exe = std::env::current_exe().context("cannot find the heterosph binary (std::env::current_exe)")?;
    // Refuses here, before anything is queued, if the directory holds another campaign's plan.
    record_plan(&dir, &campaign.text, &plan)?;
    let (exe_s, campaign_s, dir_s) = (
        script_path(&exe, "the heterosph binary")?,
        script_path(&campaign_path, "the campaign file")?,
        script_path(&dir, "the results directory")?,
    );
    let Scripts { run, gather } = scripts(&args, &campaign, &plan, &exe_s, &campaign_s, &dir_s);
    let (run_path, gather_path) = (dir.join("run.sbatch"), dir.join("gather.sbatch"));
    write_atomically(&run_path, run.as_bytes())?;
    write_atomically(&gather_path, gather.as_bytes())?;
    println!("wrote {} and {}", run_path.display(), gather_path.display());

    let incomplete = incomplete_shards(&dir, &plan, args.shards);
    let indices: Vec<usize> = incomplete.iter().map(|(i, _)| *i).collect();
    let missing: usize = incomplete.iter().map(|(_, m)| m).sum();
    if args.shards > plan.jobs.len() {
        println!(
            "note: {} shards for {} jobs: shards {}.. have no jobs",
            args.shards,
            plan.jobs.len(),
            plan.jobs.len()
        );
    }
    println!(
        "{}: {}; {} of {} shards to run ({missing} jobs without a committed result){}",
        campaign.name,
        plan.description,
        indices.len(),
        args.shards,
        if indices.is_empty() { String::new() } else { format!(": {}", index_list(&indices)) }
    );
    if !args.submit {
        let throttle = args.max_running.map_or(String::new(), |k| format!("%{k}"));
        if indices.is_empty() {
            println!("nothing to run; export with: cd {dir_s} && sbatch gather.sbatch");
        } else {
            println!(
                "submit with: cd {dir_s} && A=$(sbatch --parsable --array={}{throttle} run.sbatch) && \
                 sbatch --dependency=afterany:$A gather.sbatch",
                index_list(&indices)
            );
        }
        return Ok(Outcome::Ok);
    }
    let mut gather_args = Vec::new();
    if indices.is_empty() {
        println!("every shard is complete: submitting only the gather job");
    } else {
        let throttle = args.max_running.map_or(String::new(), |k| format!("%{k}"));
        // --array on the command line overrides the script's: only the incomplete shards run.
        let array = sbatch(&dir, &[format!("--array={}{throttle}", index_list(&indices))], &run_path)?;
        println!("array job {array}: shards {} of {}", index_list(&indices), args.shards);
        gather_args.push(format!("--dependency=afterany:{array}"));
    }
    let gather_id = sbatch(&dir, &gather_args, &gather_path)?;
    println!("gather job {gather_id}: export of {dir_s}");
    Ok(Outcome::Ok)
}
