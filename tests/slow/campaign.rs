//! Interrupted campaigns: SIGKILL then resume on other threads, and SIGTERM then resume.

use crate::support::{heterosph, repo_path, results, results_raw, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The quick campaign with its random jobs (2 and 3) slow on purpose: 4x the end time, a few seconds
/// each, against about a second for the others. A signal sent once the homogeneous jobs (0 and 1, one
/// simulation) are committed lands while job 2 runs however fast the solver gets, so the tests of
/// interruption know what was committed (0 and 1) and that a running job was stopped.
fn campaign_slow_after_the_first(dir: &Path, name: &str) -> PathBuf {
    let scene = repo_path("campaigns/scenes/paper-target.toml");
    let text = format!(
        "name = \"{name}\"\nmaster_seed = 7\nreplicates = 2\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
         \"heterogeneity.distribution\" = \"uniform\"\n\"heterogeneity.amplitude\" = 0.2\n\
         [zip]\nfield = [\"homogeneous\", \"random\", \"depth_projection\"]\n\"numerics.end_time_s\" = [5e-5, 2e-4, 5e-5]\n",
        scene.display().to_string()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// How many jobs have a committed result.json.
fn committed_jobs(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("jobs"))
        .map_or(0, |it| it.filter(|e| e.as_ref().is_ok_and(|e| e.path().join("result.json").exists())).count())
}

#[test]
fn killed_campaign_resumes_without_rerunning_and_matches_an_uninterrupted_run_on_other_threads() {
    let dir = temp_dir("resume");
    let path = campaign_slow_after_the_first(&dir, "resume");
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let mut child = heterosph().args(["submit", "--threads", "1", "--out"]).arg(&killed).arg(&path).spawn().unwrap();
    // Wait for two committed jobs, then SIGKILL mid-campaign.
    let started = std::time::Instant::now();
    while committed_jobs(&killed) < 2 {
        assert!(started.elapsed().as_secs() < 120, "no job finished in 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = results(&killed);
    // Killed while the slow job 2 ran: the homogeneous pair was committed, nothing else.
    assert_eq!(before.len(), 2, "killed after {} jobs", before.len());
    let status = heterosph().arg("status").arg(&killed).output().unwrap();
    assert_eq!(status.status.code(), Some(3), "pending jobs remain: incomplete");
    assert!(String::from_utf8_lossy(&status.stdout).contains(&format!("done {}", before.len())));
    let resume = heterosph().args(["resume", "--threads", "1"]).arg(&killed).output().unwrap();
    assert_eq!(resume.status.code(), Some(0), "{}", String::from_utf8_lossy(&resume.stderr));
    let stderr = String::from_utf8_lossy(&resume.stderr);
    assert!(stderr.contains(&format!("{} to run", 6 - before.len())), "{stderr}");
    let after = results(&killed);
    // The jobs finished before the kill were not run again: their results are the same bytes.
    for id in before.keys() {
        assert_eq!(before[id], after[id]);
    }
    // The same campaign uninterrupted, on 2 threads, gives the same rows (timings aside).
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&whole).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0));
    assert_eq!(after, results(&whole));
    // The homogeneous replicates are one simulation (the field draws no random numbers): one ran and
    // the other carries its result, bit for bit.
    let homogeneous: Vec<serde_json::Value> =
        results_raw(&whole).into_iter().filter(|r| r["field"] == "homogeneous").collect();
    assert_eq!(homogeneous.len(), 2);
    let (ran, copied) = if homogeneous[0]["result_of"].is_null() { (0, 1) } else { (1, 0) };
    assert_eq!(homogeneous[copied]["result_of"], homogeneous[ran]["job_id"]);
    assert_eq!(homogeneous[copied]["metrics"], homogeneous[ran]["metrics"]);
    assert_ne!(homogeneous[copied]["seed"], homogeneous[ran]["seed"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(stderr.matches("same physics").count(), 1, "{stderr}");
    // A changed campaign is refused on resume, with what changed.
    std::fs::write(&path, std::fs::read_to_string(&path).unwrap().replace("replicates = 2", "replicates = 3")).unwrap();
    let refused = heterosph().arg("resume").arg(&killed).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("changed since the plan was written (changed: replicates;"), "{stderr}");
    // A misspelled directory is refused, naming its missing plan, and nothing is created there.
    let misspelled = dir.join("kiled");
    let refused = heterosph().arg("resume").arg(&misspelled).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("plan.json"));
    assert!(!misspelled.exists(), "resume created {}", misspelled.display());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigterm_stops_a_campaign_cleanly_and_resume_finishes_it() {
    let dir = temp_dir("sigterm");
    let path = campaign_slow_after_the_first(&dir, "sigterm");
    let out = dir.join("out");
    let child = heterosph().args(["submit", "--threads", "1", "--out"]).arg(&out).arg(&path).spawn().unwrap();
    let started = std::time::Instant::now();
    while committed_jobs(&out) < 1 {
        assert!(started.elapsed().as_secs() < 120);
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let term = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(term.success());
    let output = child.wait_with_output().unwrap();
    // It exits by itself, as incomplete, saying what is left.
    assert_eq!(output.status.code(), Some(3), "{}", String::from_utf8_lossy(&output.stderr));
    // The signal landed while the slow job 2 ran: it stopped uncommitted, and the pair before it stays.
    assert_eq!(committed_jobs(&out), 2, "committed after SIGTERM");
    // Nothing half-written: no temporary files, and every job directory that exists is committed.
    for entry in std::fs::read_dir(out.join("jobs")).unwrap() {
        let job = entry.unwrap().path();
        for file in std::fs::read_dir(&job).unwrap() {
            let name = file.unwrap().file_name().into_string().unwrap();
            assert!(!name.starts_with('.'), "{} left the temporary {name}", job.display());
        }
    }
    let resume = heterosph().arg("resume").arg(&out).output().unwrap();
    assert_eq!(resume.status.code(), Some(0), "{}", String::from_utf8_lossy(&resume.stderr));
    assert_eq!(committed_jobs(&out), 6);
    std::fs::remove_dir_all(&dir).unwrap();
}
