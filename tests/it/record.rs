//! The result record (src/store/record.rs): one shape whoever writes it, read back whole, with the code's
//! provenance; older versions upgraded or refused, a missing field named.

use crate::support::{heterosph, repo_path, temp_dir};
use heterosph::campaign::plan;

use heterosph::metrics::Metrics;
use heterosph::solver::RunSummary;
use heterosph::store::record::{self, JobStatus, Outcome, RunFailure, RunRecord};
use serde_json::{Value, json};
use std::path::Path;
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("git").arg("-C").arg(dir).args(args).output().expect("git runs");
    assert!(out.status.success(), "git {args:?} in {}: {}", dir.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// The record without what differs between two runs of the same physics: the job's identity (a
/// campaign derives the seed, and so the id), and the timings.
fn physics_of(mut record: Value) -> Value {
    let object = record.as_object_mut().unwrap();
    for key in ["job_id", "plan_hash", "seed", "seed_hex", "wall_time_s", "setup_wall_time_s"] {
        object.remove(key);
    }
    let summary = object["summary"].as_object_mut().unwrap();
    for timing in ["wall_time_s", "particle_steps_per_s", "phase_times"] {
        summary.remove(timing);
    }
    record
}

/// `simulate` is a campaign of one job: it writes the record a campaign job writes, field for field,
/// and the typed record reads every field of it (what it writes back is the file). Both name the
/// commit the binary was built from, not that of the directory they were run in.
#[test]
fn simulate_writes_a_campaign_jobs_record_that_reads_back_whole() {
    let dir = temp_dir("record");
    // Another git repository, with a commit of its own, as the working directory of both runs.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    git(&elsewhere, &["init", "-q"]);
    std::fs::write(elsewhere.join("note"), "not heterosph").unwrap();
    git(&elsewhere, &["add", "note"]);
    git(&elsewhere, &["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "elsewhere"]);
    let (ours, theirs) = (git(&repo_path(""), &["rev-parse", "HEAD"]), git(&elsewhere, &["rev-parse", "HEAD"]));

    let scene = repo_path("campaigns/scenes/confined-wave.toml");
    let simulated = dir.join("simulate");
    let run = heterosph()
        .current_dir(&elsewhere)
        .args(["simulate", "--threads", "2", "--out"])
        .arg(&simulated)
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let campaign = dir.join("one.toml");
    std::fs::write(&campaign, format!("name = \"one\"\nmaster_seed = 1\nreplicates = 1\nscene = {:?}\n", scene))
        .unwrap();
    let submitted = dir.join("campaign");
    let run = heterosph()
        .current_dir(&elsewhere)
        .env("HETEROSPH_PROGRESS_S", "0.2")
        .args(["submit", "--threads", "2", "--out"])
        .arg(&submitted)
        .arg(&campaign)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    // The running job's progress, without a terminal: plain lines naming the job (10-15 s at 0.2 s).
    let progress = stderr.lines().filter(|l| l.starts_with("job ") && l.contains(" #0: t = ")).count();
    assert!(progress >= 2, "{stderr}");

    let text = std::fs::read_to_string(simulated.join("result.json")).unwrap();
    let written: Value = serde_json::from_str(&text).unwrap();
    let read = record::parse(&text).unwrap();
    // Every field typed: nothing is dropped or altered on the way in (the NaN of a scene without a
    // projectile, written as null, included).
    assert_eq!(serde_json::to_value(&read).unwrap(), written);
    assert_eq!(read.schema_version, record::SCHEMA_VERSION);
    assert_eq!(read.build.commit, ours, "the binary's commit, not the working directory's ({theirs})");
    assert!(read.build.dirty.is_some());
    assert!(read.metrics.as_ref().unwrap().coarse_asymmetry_index.is_nan(), "no projectile: no coarse index");

    let jobs: Vec<_> = std::fs::read_dir(submitted.join("jobs")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(jobs.len(), 1);
    let job: Value = serde_json::from_str(&std::fs::read_to_string(jobs[0].join("result.json")).unwrap()).unwrap();
    // The same physics (a homogeneous scene draws no random numbers), so the same record but its
    // identity and timings: the shape is one, and so are the numbers.
    assert_eq!(physics_of(job), physics_of(written));
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(submitted.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["build"]["commit"], ours);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A record as this build writes it, of the paper target's one job, failed or ok.
fn record_json(failure: Option<RunFailure>) -> Value {
    let path = repo_path("campaigns/scenes/paper-target.toml");
    let table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let plan = plan::of_scene("paper-target", table, &path).unwrap();
    let (summary, metrics) = (RunSummary::default(), Metrics::default());
    let outcome = Outcome {
        status: if failure.is_some() { JobStatus::Failed } else { JobStatus::Ok },
        failure,
        wall_time_s: 1.0,
        setup_wall_time_s: Some(0.1),
        summary: Some(&summary),
        metrics: Some(&metrics),
    };
    serde_json::to_value(RunRecord::new(&plan.jobs[0], &plan.hash, outcome, None)).unwrap()
}

fn parse(value: &Value) -> Result<RunRecord, String> {
    record::parse(&value.to_string())
}

#[test]
fn version_1_is_upgraded_and_its_reason_becomes_a_typed_failure() {
    // Version 1, as the campaign pool wrote it: no version, no build, the failure as free text.
    let mut old = record_json(Some(RunFailure::Diverged("det F = 0.1 at particle 7".into())));
    let object = old.as_object_mut().unwrap();
    for key in ["schema_version", "tool", "version", "build", "setup_wall_time_s", "failure"] {
        object.remove(key);
    }
    object.insert("reason".into(), json!("diverged: det F = 0.1 at particle 7"));
    let read = parse(&old).unwrap();
    assert_eq!(read.failure, Some(RunFailure::Diverged("det F = 0.1 at particle 7".into())));
    assert_eq!((read.build.commit.as_str(), read.build.dirty), ("unknown", None));
    assert_eq!(read.setup_wall_time_s, None);
    // Each kind the pool wrote reads back as its kind.
    for failure in [
        RunFailure::Deadline(12.5),
        RunFailure::Panic("index out of bounds".into()),
        RunFailure::Frames("No space left on device".into()),
        RunFailure::Setup("the body has no particles".into()),
    ] {
        old["reason"] = json!(failure.describe());
        assert_eq!(parse(&old).unwrap().failure, Some(failure));
    }
}

#[test]
fn version_2_is_upgraded_with_its_crack_claims_not_measured() {
    // Version 2 had no metrics.cracks: it reads as none (not measured by that build), not as zeros.
    let mut old = record_json(None);
    old["schema_version"] = json!(2);
    old["metrics"].as_object_mut().unwrap().remove("cracks");
    let read = parse(&old).unwrap();
    assert_eq!(read.schema_version, record::SCHEMA_VERSION);
    assert!(read.metrics.unwrap().cracks.is_none());
    // In this version the field must be there, null or not.
    let mut missing = record_json(None);
    missing["metrics"].as_object_mut().unwrap().remove("cracks");
    let why = parse(&missing).unwrap_err();
    assert!(why.contains("missing field `cracks`"), "{why}");
}

#[test]
fn version_4_is_upgraded_with_its_fourfold_amplitude_not_measured() {
    // Version 4 had the 4-fold share, not the amplitude: the amplitude reads as not measured (NaN),
    // never as the share under another name.
    let mut old = record_json(None);
    old["schema_version"] = json!(4);
    old["metrics"]["angular_spectrum"] = json!({
        "inner_radius_m": 0.025, "outer_radius_m": 0.15, "fourfold_fraction_1": 0.64,
        "mode1_fraction_1": 0.1, "mode2_fraction_1": 0.05, "radial_crack_count": 0, "profile": [0.5, 0.25]
    });
    let read = parse(&old).unwrap();
    assert_eq!(read.schema_version, record::SCHEMA_VERSION);
    assert!(read.metrics.unwrap().angular_spectrum.unwrap().fourfold_amplitude_1.is_nan());
}

#[test]
fn a_version_this_build_cannot_read_is_refused_with_the_version() {
    let mut newer = record_json(None);
    newer["schema_version"] = json!(6);
    let why = parse(&newer).unwrap_err();
    assert!(why.contains("schema version 6") && why.contains("versions 1 to 5"), "{why}");
    // `simulate`'s version 1 had its summary at the top level and no job.
    let old_simulate = json!({"tool": "heterosph", "version": "0.1.0", "scene_name": "paper-target", "steps": 10});
    let why = parse(&old_simulate).unwrap_err();
    assert!(why.contains("schema version 1") && why.contains("heterosph simulate"), "{why}");
}

#[test]
fn a_missing_field_is_an_error_that_names_it() {
    let mut missing = record_json(None);
    missing["metrics"]["damage"].as_object_mut().unwrap().remove("crack_count");
    let why = parse(&missing).unwrap_err();
    assert!(why.contains("`metrics.damage`") && why.contains("missing field `crack_count`"), "{why}");
    // An optional value is null when there is none; a missing one is an error all the same, not none.
    let mut missing = record_json(None);
    missing["metrics"].as_object_mut().unwrap().remove("projectile");
    let why = parse(&missing).unwrap_err();
    assert!(why.contains("missing field `projectile`"), "{why}");
    // A renamed field is a missing one.
    let mut renamed = record_json(None);
    let summary = renamed["summary"].as_object_mut().unwrap();
    let steps = summary.remove("steps").unwrap();
    summary.insert("step_count".into(), steps);
    let why = parse(&renamed).unwrap_err();
    assert!(why.contains("`summary`") && why.contains("missing field `steps`"), "{why}");
    // The file reader names the file.
    let dir = temp_dir("record-missing");
    let path = dir.join("result.json");
    std::fs::write(&path, renamed.to_string()).unwrap();
    let why = record::read(&path).unwrap_err().to_string();
    assert!(why.starts_with(&path.display().to_string()) && why.contains("missing field `steps`"), "{why}");
    std::fs::remove_dir_all(&dir).unwrap();
}
