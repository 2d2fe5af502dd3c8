//! A campaign on a real (one-node) Slurm cluster: `slurm --submit` runs a 4-task array and the gather
//! job; the summary equals a local run's; after one task is cancelled mid-run and one before it starts,
//! the same command runs only the missing jobs. `.ci/run` brings the cluster up (`.ci/slurm-up.sh`)
//! and sets HETEROSPH_SLURM=1. The test is skipped only where neither HETEROSPH_SLURM nor CI is set;
//! with either, a cluster that does not answer fails it.

use crate::support::{committed_indices, heterosph, jobs_reported, repo_path, summary_rows_without_timing, temp_dir};
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn slurm_required() -> bool {
    std::env::var_os("HETEROSPH_SLURM").is_some() || std::env::var_os("CI").is_some()
}

fn cluster_answers() -> Result<(), String> {
    let ping = Command::new("scontrol").arg("ping").output().map_err(|e| format!("cannot run scontrol: {e}"))?;
    let text = String::from_utf8_lossy(&ping.stdout);
    if ping.status.success() && text.contains("is UP") {
        Ok(())
    } else {
        Err(format!("scontrol ping: {}", text.trim()))
    }
}

/// Waits until Slurm no longer lists job `id` (squeue polled: `sbatch --wait` polls only every 32 s).
fn wait_gone(id: &str) {
    let started = Instant::now();
    loop {
        let out = Command::new("squeue").args(["-h", "-j", id, "-o", "%i"]).output().unwrap();
        if String::from_utf8_lossy(&out.stdout).trim().is_empty() {
            return;
        }
        if started.elapsed() > Duration::from_secs(300) {
            let _ = Command::new("scancel").arg(id).status();
            panic!("Slurm job {id} still listed after 300 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The id after `prefix` in the slurm command's output ("array job 12: ...").
fn job_id(stdout: &str, prefix: &str) -> String {
    let line = stdout.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no {prefix:?} in {stdout}"));
    line[prefix.len()..].split(':').next().unwrap().trim().to_string()
}

fn indices_of_shard(shard: usize) -> BTreeSet<usize> {
    (0..16).filter(|i| i % 4 == shard).collect()
}

#[test]
fn a_campaign_runs_as_a_slurm_array_and_the_same_command_finishes_only_what_is_missing() {
    if !slurm_required() {
        eprintln!("Slurm test skipped: neither HETEROSPH_SLURM nor CI is set (.ci/slurm-up.sh starts a cluster)");
        return;
    }
    if let Err(why) = cluster_answers() {
        panic!("HETEROSPH_SLURM or CI is set but no Slurm cluster answers ({why}); run .ci/slurm-up.sh");
    }
    let dir = temp_dir("slurm");
    // 16 coarse jobs (paper target, 12.5 mm lattice, 40 us), about a second each.
    let path = dir.join("array.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"array\"\nmaster_seed = 7\nreplicates = 4\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.0125\n\
             \"numerics.end_time_s\" = 4e-5\n\"heterogeneity.distribution\" = \"uniform\"\n\
             \"heterogeneity.amplitude\" = 0.2\n[grid]\nfield = [\"homogeneous\", \"random\", \"depth_projection\", \
             \"laminar_projection\"]\n",
            repo_path("campaigns/scenes/paper-target.toml").display().to_string()
        ),
    )
    .unwrap();
    let (local, cluster) = (dir.join("local"), dir.join("cluster"));
    let slurm = || {
        let output = heterosph()
            .args(["slurm", "--shards", "4", "--max-running", "2", "--time", "10", "--format", "csv", "--submit"])
            .arg("--out")
            .arg(&cluster)
            .arg(&path)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout).to_string();
        assert_eq!(output.status.code(), Some(0), "{stdout}{}", String::from_utf8_lossy(&output.stderr));
        stdout
    };
    let log = |array: &str, task: usize| cluster.join("logs").join(format!("run-{array}_{task}.out"));

    // Round 1: cancel task 3 while it waits behind --max-running 2, and task 0 once it has committed a job.
    let first = slurm();
    assert!(first.contains("4 of 4 shards to run (16 jobs without a committed result): 0-3"), "{first}");
    let (array, gather) = (job_id(&first, "array job "), job_id(&first, "gather job "));
    assert!(Command::new("scancel").arg(format!("{array}_3")).status().unwrap().success());
    let started = Instant::now();
    while committed_indices(&cluster).intersection(&indices_of_shard(0)).next().is_none() {
        assert!(started.elapsed() < Duration::from_secs(180), "shard 0 committed nothing in 180 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(Command::new("scancel").arg(format!("{array}_0")).status().unwrap().success());
    wait_gone(&gather);
    let after_first = committed_indices(&cluster);
    for shard in [1, 2] {
        assert!(after_first.is_superset(&indices_of_shard(shard)), "shard {shard} incomplete: {after_first:?}");
    }
    let done0 = &after_first & &indices_of_shard(0);
    let done3 = &after_first & &indices_of_shard(3);
    assert!(!done0.is_empty() && done0.len() < 4, "shard 0 after its SIGTERM: {done0:?}");
    assert!(done3.len() < 4, "cancelled shard 3 finished: {done3:?}");
    // Task 0 stopped on SIGTERM and said so; the gather job exported the rows there were.
    let log0 = std::fs::read_to_string(log(&array, 0)).unwrap();
    assert!(log0.contains("interrupted;"), "{log0}");
    assert_eq!(summary_rows_without_timing(&cluster).len(), 1 + after_first.len());
    let mtimes = |indices: &BTreeSet<usize>| -> Vec<std::time::SystemTime> {
        let plan: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(cluster.join("plan.json")).unwrap()).unwrap();
        let jobs = plan["jobs"].as_array().unwrap();
        indices
            .iter()
            .map(|&i| {
                let id = jobs[i]["id"].as_str().unwrap();
                std::fs::metadata(cluster.join("jobs").join(id).join("result.json")).unwrap().modified().unwrap()
            })
            .collect()
    };
    let kept = mtimes(&after_first);

    // Round 2: the same command submits shards 0 and 3 only, and they run only their missing jobs.
    let second = slurm();
    assert!(second.contains("2 of 4 shards to run"), "{second}");
    assert!(second.contains("): 0,3"), "{second}");
    let (array2, gather2) = (job_id(&second, "array job "), job_id(&second, "gather job "));
    wait_gone(&gather2);
    for shard in [1, 2] {
        assert!(!log(&array2, shard).exists(), "complete shard {shard} was submitted again");
    }
    for (shard, done) in [(0, &done0), (3, &done3)] {
        let text = std::fs::read_to_string(log(&array2, shard)).unwrap();
        let ran: BTreeSet<usize> = jobs_reported(&text).into_iter().map(|(_, i)| i).collect();
        assert_eq!(ran, &indices_of_shard(shard) - done, "shard {shard} re-ran:\n{text}");
    }
    assert_eq!(committed_indices(&cluster), (0..16).collect());
    assert_eq!(mtimes(&after_first), kept, "a committed job was run again");

    // The same campaign locally, unsharded: the same rows and statistics (timings aside).
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&local).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let export = heterosph().args(["export", "--format", "csv"]).arg(&local).output().unwrap();
    assert_eq!(export.status.code(), Some(0), "{}", String::from_utf8_lossy(&export.stderr));
    let rows = summary_rows_without_timing(&cluster);
    assert_eq!(rows.len(), 1 + 16);
    assert_eq!(rows, summary_rows_without_timing(&local));
    let stats = |d: &Path| std::fs::read_to_string(d.join("stats.csv")).unwrap();
    assert_eq!(stats(&cluster), stats(&local));

    // Round 3: nothing is missing, so only the gather job is submitted.
    let third = slurm();
    assert!(third.contains("0 of 4 shards to run") && third.contains("submitting only the gather job"), "{third}");
    wait_gone(&job_id(&third, "gather job "));
    std::fs::remove_dir_all(&dir).unwrap();
}
