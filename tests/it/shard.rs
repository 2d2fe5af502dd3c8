//! Shards without Slurm: N concurrent `submit --shard I/N` run every job exactly once, each shard only
//! its own; SIGTERM stops a shard cleanly; the generated batch scripts run by hand; bad flags are
//! refused with what was expected.

use crate::support::{committed_indices, heterosph, jobs_reported, repo_path, temp_dir};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Seven jobs of a 160-particle elastic block, a few milliseconds each.
fn mini_campaign(dir: &Path) -> PathBuf {
    let path = dir.join("mini.toml");
    std::fs::write(
        &path,
        "name = \"mini\"\nreplicates = 7\n[scene]\nname = \"block\"\n[scene.block]\nsize_m = [0.01, 0.004, 0.004]\n\
         spacing_m = 0.001\n[scene.material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\n\
         shear_modulus_pa = 12.92e9\n[scene.initial]\nvelocity_m_s = [1.0, 0.5, -0.3]\n[[scene.boundary]]\n\
         faces = [\"x_min\"]\n[scene.numerics]\nend_time_s = 1e-5\n",
    )
    .unwrap();
    path
}

fn plan_ids(path: &Path) -> Vec<String> {
    let campaign = heterosph::campaign::Campaign::load(path).unwrap();
    heterosph::campaign::plan::expand(&campaign).unwrap().jobs.into_iter().map(|j| j.id).collect()
}

#[test]
fn n_concurrent_shards_run_every_job_exactly_once() {
    let dir = temp_dir("shards");
    let path = mini_campaign(&dir);
    let ids = plan_ids(&path);
    assert_eq!(ids.len(), 7);
    for n in [1, 2, 3, 7, 10] {
        let out = dir.join(format!("n{n}"));
        // All shards at once on one directory: no shared lock, one plan file.
        let children: Vec<_> = (0..n)
            .map(|i| {
                heterosph()
                    .args(["submit", "--threads", "1", "--shard", &format!("{i}/{n}"), "--out"])
                    .arg(&out)
                    .arg(&path)
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let mut runs: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        for (i, child) in children.into_iter().enumerate() {
            let output = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(0), "shard {i}/{n}: {stderr}");
            let ran = jobs_reported(&stderr);
            assert!(ran.iter().all(|(_, index)| index % n == i), "shard {i}/{n} ran another shard's job: {ran:?}");
            assert_eq!(ran.len(), (0..7).filter(|j| j % n == i).count(), "shard {i}/{n}: {stderr}");
            for (id, _) in ran {
                runs.entry(id).or_default().push(i);
            }
            // Each shard has its own lock and manifest (an empty shard writes no manifest).
            assert!(out.join(format!("shard-{i}-of-{n}.lock")).exists());
            assert_eq!(out.join(format!("manifest-shard-{i}-of-{n}.json")).exists(), i < 7);
        }
        // Shards hold the campaign's lock shared (so that a whole-campaign submit is refused while
        // they run) and never alone: all ran at once above, and once they are done it is free.
        let campaign_lock = std::fs::File::open(out.join("campaign.lock")).unwrap();
        assert!(campaign_lock.try_lock().is_ok(), "a shard kept the whole campaign's lock");
        campaign_lock.unlock().unwrap();
        let expected: BTreeMap<String, usize> = ids.iter().map(|id| (id.clone(), 1)).collect();
        let counted: BTreeMap<String, usize> = runs.iter().map(|(id, shards)| (id.clone(), shards.len())).collect();
        assert_eq!(counted, expected, "N = {n}: every job exactly once");
        assert_eq!(committed_indices(&out), (0..7).collect());
        let status = heterosph().arg("status").arg(&out).output().unwrap();
        assert_eq!(status.status.code(), Some(0));
        assert!(String::from_utf8_lossy(&status.stdout).contains("done 7  failed 0  pending 0  total 7"));
    }
    // A finished shard run again does nothing: no job runs, no file changes.
    let out = dir.join("n3");
    let mtimes = |out: &Path| -> Vec<std::time::SystemTime> {
        let mut names: Vec<PathBuf> = std::fs::read_dir(out).unwrap().map(|e| e.unwrap().path()).collect();
        names.sort();
        names.iter().map(|p| std::fs::metadata(p).unwrap().modified().unwrap()).collect()
    };
    let before = (mtimes(&out), mtimes(&out.join("jobs")));
    let again = heterosph().args(["submit", "--shard", "1/3", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(again.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&again.stderr).contains("; 0 to run"));
    assert_eq!((mtimes(&out), mtimes(&out.join("jobs"))), before);
    // A shard of another campaign is refused on this directory, saying why.
    let other = dir.join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(&path).unwrap().replace("replicates = 7", "replicates = 8"))
        .unwrap();
    let refused = heterosph().args(["submit", "--shard", "0/2", "--out"]).arg(&out).arg(&other).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("changed since its plan was written"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigterm_stops_a_shard_cleanly_and_the_same_shard_finishes_only_its_missing_jobs() {
    let dir = temp_dir("shard-sigterm");
    // Six coarse paper-target jobs, about a second each but jobs 2 and 3, slow on purpose (4x the end
    // time): shard 0/2 holds jobs 0, 2, 4, so a signal sent once job 0 is committed lands while job 2
    // runs, however fast the solver gets.
    let scene = repo_path("campaigns/scenes/paper-target.toml");
    let path = dir.join("term.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"term\"\nreplicates = 2\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
             [zip]\n\"projectile.speed_m_s\" = [400.0, 500.0, 600.0]\n\"numerics.end_time_s\" = [5e-5, 2e-4, 5e-5]\n",
            scene.display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let submit = || {
        let mut c = heterosph();
        c.args(["submit", "--threads", "1", "--shard", "0/2", "--out"]).arg(&out).arg(&path);
        c
    };
    let child = submit().stderr(std::process::Stdio::piped()).spawn().unwrap();
    let started = std::time::Instant::now();
    while committed_indices(&out).is_empty() {
        assert!(started.elapsed().as_secs() < 120, "no job finished in 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "interrupted: incomplete; {stderr}");
    assert!(stderr.contains("submit --shard 0/2` finishes them"), "{stderr}");
    let done = committed_indices(&out);
    assert_eq!(done, [0].into(), "committed after SIGTERM");
    // Nothing half-written: no temporary files anywhere, every job directory committed.
    for entry in std::fs::read_dir(out.join("jobs")).unwrap() {
        let job = entry.unwrap().path();
        assert!(job.join("result.json").exists(), "{} has no result.json", job.display());
        for file in std::fs::read_dir(&job).unwrap() {
            let name = file.unwrap().file_name().into_string().unwrap();
            assert!(!name.starts_with('.'), "{} left the temporary {name}", job.display());
        }
    }
    let again = submit().output().unwrap();
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(0), "{stderr}");
    let reran: Vec<usize> = jobs_reported(&stderr).into_iter().map(|(_, i)| i).collect();
    let missing: Vec<usize> = [0, 2, 4].into_iter().filter(|i| !done.contains(i)).collect();
    let mut sorted = reran.clone();
    sorted.sort();
    assert_eq!(sorted, missing, "the re-run ran exactly the missing jobs");
    assert_eq!(committed_indices(&out), [0, 2, 4].into());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_generated_batch_scripts_run_a_shard_and_gather_by_hand() {
    let dir = temp_dir("sbatch-scripts");
    let path = mini_campaign(&dir);
    let out = dir.join("out");
    let written = heterosph()
        .args(["slurm", "--shards", "3", "--max-running", "2", "--cpus-per-task", "1", "--time", "0:30:00"])
        .args(["--partition", "ci", "--format", "csv", "--out"])
        .arg(&out)
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&written.stdout);
    assert_eq!(written.status.code(), Some(0), "{}", String::from_utf8_lossy(&written.stderr));
    assert!(stdout.contains("3 of 3 shards to run (7 jobs without a committed result): 0-2"), "{stdout}");
    let run = std::fs::read_to_string(out.join("run.sbatch")).unwrap();
    let out_abs = std::fs::canonicalize(&out).unwrap().display().to_string();
    let campaign_abs = std::fs::canonicalize(&path).unwrap().display().to_string();
    for line in [
        "#SBATCH --array=0-2%2",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=0:30:00",
        "#SBATCH --partition=ci",
        &format!("#SBATCH --output=\"{out_abs}/logs/run-%A_%a.out\""),
        &format!("exec '{}' submit '{campaign_abs}' --out '{out_abs}' --threads 1", env!("CARGO_BIN_EXE_heterosph")),
        "--shard \"${SLURM_ARRAY_TASK_ID:?run this script with sbatch, as a job array}/3\"",
    ] {
        assert!(run.contains(line), "run.sbatch lacks {line:?}:\n{run}");
    }
    let gather = std::fs::read_to_string(out.join("gather.sbatch")).unwrap();
    assert!(gather.contains(&format!("export '{out_abs}' --format csv")), "{gather}");
    assert!(out.join("plan.json").exists() && out.join("logs").is_dir());
    // Array task 1, as Slurm would start it.
    let task = Command::new("bash").arg(out.join("run.sbatch")).env("SLURM_ARRAY_TASK_ID", "1").output().unwrap();
    assert_eq!(task.status.code(), Some(0), "{}", String::from_utf8_lossy(&task.stderr));
    assert_eq!(committed_indices(&out), [1, 4].into());
    // Without the array index it refuses instead of guessing a shard.
    let bare = Command::new("bash").arg(out.join("run.sbatch")).env_remove("SLURM_ARRAY_TASK_ID").output().unwrap();
    assert_ne!(bare.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&bare.stderr).contains("run this script with sbatch"));
    let gathered = Command::new("bash").arg(out.join("gather.sbatch")).output().unwrap();
    assert_eq!(gathered.status.code(), Some(3), "2 of 7 rows: incomplete");
    assert_eq!(std::fs::read_to_string(out.join("summary.csv")).unwrap().lines().count(), 1 + 2);
    // Planning again names only the shards with missing jobs.
    let again = heterosph().args(["slurm", "--shards", "3", "--format", "csv", "--out"]).arg(&out).arg(&path).output();
    let stdout = String::from_utf8_lossy(&again.as_ref().unwrap().stdout).to_string();
    assert!(stdout.contains("2 of 3 shards to run (5 jobs without a committed result): 0,2"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_shard_flags_name_the_flag_and_what_was_expected() {
    let dir = temp_dir("shard-flags");
    let path = mini_campaign(&dir);
    let cases: [(&[&str], &str); 10] = [
        (&["submit", "--shard", "3/2"], "'--shard <I/N>': the shard index 3 is not below the shard count 2"),
        (&["submit", "--shard", "x"], "'--shard <I/N>': no '/' in \"x\": expected I/N"),
        (&["submit", "--shard", "1/0"], "'--shard <I/N>': the shard count N must be at least 1"),
        (&["submit", "--shard=-1/2"], "'--shard <I/N>': the shard index I \"-1\" is not a whole number"),
        (&["slurm", "--shards", "0"], "'--shards <N>': must be at least 1"),
        (&["slurm", "--shards", "four"], "'--shards <N>': \"four\" is not a whole number"),
        (&["slurm", "--shards", "2", "--max-running", "0"], "'--max-running <K>': must be at least 1"),
        (&["slurm", "--shards", "2", "--cpus-per-task", "0"], "'--cpus-per-task <C>': must be at least 1"),
        (&["slurm", "--shards", "2", "--time", "1h"], "'--time <T>': \"1h\": expected Slurm's MM, MM:SS"),
        (&["slurm", "--shards", "2", "--partition", "a b"], "'--partition <P>': \"a b\": expected a partition name"),
    ];
    for (args, expected) in cases {
        let output = heterosph().args(args).arg("--out").arg(dir.join("out")).arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}:\n  got:      {stderr}\n  expected: {expected}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!dir.join("out").exists(), "a refused command wrote its results directory");
    std::fs::remove_dir_all(&dir).unwrap();
}
