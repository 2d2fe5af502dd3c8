//! Campaigns end to end: the plan's expansion and stable ids, bad campaign files, kill and resume,
//! thread-count independence, and a failed job that leaves the others standing.

use crate::support::{heterosph, repo_path, results, results_raw, temp_dir};
use heterosph::campaign::{Campaign, plan};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A quick campaign on the coarse paper target (10 mm, 50 us): about a second a job.
fn quick_campaign(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let scene = repo_path("campaigns/scenes/paper-target.toml");
    let text = format!(
        "name = \"{name}\"\nmaster_seed = 7\nreplicates = 2\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
         \"numerics.end_time_s\" = 5e-5\n\"heterogeneity.distribution\" = \"uniform\"\n\"heterogeneity.amplitude\" = 0.2\n\
         [grid]\nfield = [\"homogeneous\", \"random\", \"depth_projection\"]\n{extra}",
        scene.display().to_string()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn plan_expands_as_a_product_with_stable_ids_and_common_seeds() {
    let dir = temp_dir("plan");
    let path = quick_campaign(&dir, "plan", "");
    let a = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    let b = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    assert_eq!(a.description, "3 field x 2 replicates = 6 jobs");
    let ids = |p: &plan::Plan| p.jobs.iter().map(|j| j.id.clone()).collect::<Vec<_>>();
    assert_eq!(ids(&a), ids(&b));
    assert_eq!(a.hash, b.hash);
    let unique: std::collections::BTreeSet<_> = ids(&a).into_iter().collect();
    assert_eq!(unique.len(), 6);
    // Seed scope "replicate": replicate r has the same seed in every cell.
    for r in 0..2 {
        let seeds: std::collections::BTreeSet<u64> =
            a.jobs.iter().filter(|j| j.replicate == r).map(|j| j.seed).collect();
        assert_eq!(seeds.len(), 1);
    }
    // A changed value changes the ids of the jobs it touches, and only those.
    let changed = std::fs::read_to_string(&path).unwrap().replace("\"depth_projection\"", "\"laminar_projection\"");
    let c = plan::expand(&Campaign::parse(&changed, &path).unwrap()).unwrap();
    assert_eq!(ids(&a)[..4], ids(&c)[..4]);
    assert!(ids(&a)[4..].iter().all(|id| !ids(&c).contains(id)));
    // Seed scope "job": every job its own seed.
    let per_job = format!("seed_scope = \"job\"\n{}", std::fs::read_to_string(&path).unwrap());
    let d = plan::expand(&Campaign::parse(&per_job, &path).unwrap()).unwrap();
    let seeds: std::collections::BTreeSet<u64> = d.jobs.iter().map(|j| j.seed).collect();
    assert_eq!(seeds.len(), 6);
    let output = heterosph().arg("plan").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("3 field x 2 replicates = 6 jobs") && stdout.contains(&a.jobs[5].id));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_campaign_files_give_their_expected_message() {
    let mut checked = 0;
    for entry in std::fs::read_dir(repo_path("tests/fixtures/bad-campaigns")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = text.lines().next().and_then(|l| l.strip_prefix("# expect: ")).unwrap();
        let message = match Campaign::load(&path).and_then(|c| plan::expand(&c)) {
            Ok(_) => panic!("{} was accepted", path.display()),
            Err(e) => e.to_string(),
        };
        assert!(message.contains(expected), "{}:\n  got:      {message}\n  expected: {expected}", path.display());
        assert!(message.starts_with(&path.display().to_string()), "must name the file: {message}");
        checked += 1;
    }
    assert!(checked >= 20);
}

#[test]
fn a_diverging_job_fails_alone_with_its_reason() {
    let dir = temp_dir("diverge");
    // An elastic cantilever without viscosity, at ten times the stable time step: the job built to
    // diverge, beside the same job at the default step.
    let path = dir.join("diverge.toml");
    std::fs::write(
        &path,
        "name = \"diverge\"\n[scene]\nname = \"block\"\n[scene.block]\nsize_m = [0.03, 0.006, 0.008]\nspacing_m = 0.001\n\
         [scene.material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n\
         [scene.initial]\nvelocity_m_s = [1.0, 0.5, -0.3]\n[[scene.boundary]]\nfaces = [\"x_min\"]\n\
         [scene.numerics]\nviscosity_q1 = 0.0\nviscosity_q2 = 0.0\nend_time_s = 3e-5\n\
         [grid]\n\"numerics.dt_safety\" = [0.1, 1.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(1), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = results(&out);
    assert_eq!(rows.len(), 2);
    let failed: Vec<_> = rows.values().filter(|r| r["status"] == "failed").collect();
    let ok: Vec<_> = rows.values().filter(|r| r["status"] == "ok").collect();
    assert_eq!((failed.len(), ok.len()), (1, 1));
    assert_eq!(failed[0]["failure"]["kind"], "diverged", "{}", failed[0]["failure"]);
    assert_eq!(failed[0]["scene"]["numerics"]["dt_safety"], 1.0);
    let status = heterosph().arg("status").arg(&out).output().unwrap();
    assert!(String::from_utf8_lossy(&status.stdout).contains("done 1  failed 1  pending 0  total 2"));
    // The failed job keeps its row in the summary, with its status, reason and NaN metrics; the
    // export says a run failed (1).
    assert_eq!(heterosph().args(["export", "--format", "csv"]).arg(&out).status().unwrap().code(), Some(1));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let failed_row = summary.lines().find(|l| l.contains(",failed,")).unwrap();
    assert!(failed_row.contains("diverged") && failed_row.ends_with("NaN"), "{failed_row}");
    assert_eq!(summary.lines().count(), 3);
    assert!(std::fs::read_to_string(out.join("stats.csv")).unwrap().lines().count() > 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_submit_on_the_same_directory_is_refused_while_the_first_holds_the_lock() {
    let dir = temp_dir("lock");
    let path = quick_campaign(&dir, "lock", "");
    let out = dir.join("out");
    let mut first = heterosph().args(["submit", "--threads", "1", "--out"]).arg(&out).arg(&path).spawn().unwrap();
    let started = std::time::Instant::now();
    while !out.join("plan.json").exists() {
        assert!(started.elapsed().as_secs() < 60);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = heterosph().args(["submit", "--out"]).arg(&out).arg(&path).output().unwrap();
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&second.stderr).contains("holds this campaign's lock"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shipped_campaigns_plan() {
    for (file, description) in [
        ("campaigns/examples/smoke.toml", "3 field x 3 replicates + the null group, 3 packings a point = 12 jobs"),
        ("campaigns/examples/paper.toml", "5 field x 10 replicates + the null group, 10 packings a point = 60 jobs"),
        ("campaigns/examples/sample-lhs.toml", "2 field x 6 lhs points x 1 replicates = 12 jobs"),
        // Zipped spacings with the block sizes they divide, each pair valid only together.
        (
            "campaigns/validation/hanchak1992-quarter-resolution.toml",
            "8 zip points (block.size_m, block.spacing_m, numerics.end_time_s, projectile.speed_m_s) x 1 replicates = 8 jobs",
        ),
    ] {
        let p = plan::expand(&Campaign::load(&repo_path(file)).unwrap()).unwrap();
        assert_eq!(p.description, description, "{file}");
    }
}

/// A bad run flag is refused by the parser, naming it, before anything is written: no plan, campaign
/// copy or lock is left in the results directory.
#[test]
fn a_bad_run_flag_is_refused_before_the_results_directory_is_touched() {
    let dir = temp_dir("bad-flags");
    let path = quick_campaign(&dir, "bad-flags", "");
    let out = dir.join("out");
    for (flag, value) in
        [("--job-deadline-s", "-1"), ("--job-deadline-s", "inf"), ("--threads", "0"), ("--memory", "lots")]
    {
        // `--flag=value`, so that the parser reads "-1" as the flag's value.
        let run = heterosph()
            .arg("submit")
            .arg(format!("{flag}={value}"))
            .arg("--out")
            .arg(&out)
            .arg(&path)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{flag} {value}: {stderr}");
        assert!(stderr.contains(&format!("'{value}' for '{flag}")), "{flag} {value}: {stderr}");
        assert!(!out.exists(), "{flag} {value} left {} behind", out.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_job_past_its_deadline_fails_with_that_reason() {
    let dir = temp_dir("deadline");
    let path = quick_campaign(&dir, "deadline", "");
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--job-deadline-s", "0.05", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(1));
    let rows = results_raw(&out);
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|r| r["status"] == "failed" && r["failure"] == serde_json::json!({"kind": "deadline", "detail": 0.05})));
    // Every job failed and none is left to run: status and export say "failed" (1), not done.
    for command in ["status", "export"] {
        let code = heterosph()
            .arg(command)
            .arg(&out)
            .args(if command == "export" { &["--format", "csv"][..] } else { &[] })
            .status()
            .unwrap()
            .code();
        assert_eq!(code, Some(1), "{command} of a campaign whose every job failed");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The Parquet tables open in an independent reader (pyarrow) with the expected columns and rows.
#[cfg(feature = "parquet")]
#[test]
fn parquet_tables_open_in_pyarrow() {
    let have_pyarrow = Command::new("python3").args(["-c", "import pyarrow"]).status().is_ok_and(|s| s.success());
    if !have_pyarrow {
        // .ci/run installs pyarrow, and there it must be present; elsewhere say so and stop.
        assert!(std::env::var("CI").is_err(), "pyarrow is missing in CI: .ci/run must install it");
        eprintln!("pyarrow is not installed: the independent-reader check is skipped (pip install pyarrow)");
        return;
    }
    let dir = temp_dir("parquet");
    // A grid key of one number, whose column must be a number column, not text.
    let path = quick_campaign(&dir, "parquet", "\"projectile.speed_m_s\" = [500.0]\n");
    let out = dir.join("out");
    assert_eq!(heterosph().args(["submit", "--out"]).arg(&out).arg(&path).status().unwrap().code(), Some(0));
    assert_eq!(heterosph().arg("export").arg(&out).status().unwrap().code(), Some(0));
    // Three field types x thirteen metrics, less those without a value to count: the residual
    // velocity (the 50 us runs end with the rod still inside), and the interface share of the
    // homogeneous and random fields (they have no interfaces). 11 + 11 + 12.
    let script = format!(
        "import pyarrow as pa, pyarrow.parquet as pq\n\
         s = pq.read_table({summary:?})\n\
         assert s.num_rows == 6, s.num_rows\n\
         assert s.schema.field('projectile.speed_m_s').type == pa.float64(), s.schema\n\
         assert s.column('projectile.speed_m_s').to_pylist() == [500.0] * 6\n\
         for c in ['job_id', 'field', 'status', 'outcome', 'residual_velocity_m_s', 'asymmetry_index_1', 'coarse_asymmetry_index_1', 'damaged_fraction_1', 'major_crack_area_m2', 'interface_share_1']:\n    assert c in s.column_names, c\n\
         st = pq.read_table({stats:?})\n\
         assert st.num_rows == 34, st.num_rows\n\
         assert {{'mean', 'ci_lo', 'ci_hi', 'pi_lo', 'pi_hi', 'p05', 'p50', 'p95', 'homogeneous_difference', 'homogeneous_p', 'null_design', 'null_p', 'null_p_holm', 'null_q_bh', 'null_wilcoxon_p', 'null_ks_method', 'null_tost_p', 'null_verdict', 'null_beyond_noise'}} <= set(st.column_names)\n\
         assert st.schema.field('null_beyond_noise').type == pa.bool_(), st.schema\n\
         h = pq.read_table({histories:?})\n\
         assert h.num_rows > 6 * 10 and 't_s' in h.column_names\n\
         print('pyarrow ok', s.num_rows, st.num_rows, h.num_rows)\n",
        summary = out.join("summary.parquet").display().to_string(),
        stats = out.join("stats.parquet").display().to_string(),
        histories = out.join("histories.parquet").display().to_string(),
    );
    let check = Command::new("python3").args(["-c", &script]).output().unwrap();
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `submit ... 2>&1 | head -1`: the reader of both streams goes away at once. The campaign must go on
/// as if its terminal had gone, commit every job, and write its log to the campaign's log file.
#[test]
fn a_closed_output_pipe_loses_no_job() {
    let dir = temp_dir("pipe");
    let path = quick_campaign(&dir, "pipe", "");
    let out = dir.join("out");
    let mut child = heterosph()
        .args(["submit", "--threads", "2", "--out"])
        .arg(&out)
        .arg(&path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Both read ends closed before the first line is written.
    drop(child.stdout.take());
    drop(child.stderr.take());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(0), "submit with its output pipe closed");
    let status = heterosph().arg("status").arg(&out).output().unwrap();
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains("done 6  failed 0  pending 0  total 6"), "{text}");
    let log = std::fs::read_to_string(out.join("campaign.log")).unwrap();
    assert_eq!(log.lines().filter(|l| l.contains("] job ") && l.contains(") ok, ")).count(), 6, "{log}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A record that cannot be its job's (another job's copy, an ok result without metrics, a truncated
/// file) is reported by `status` as corrupt with its file, skipped by `export` with a message, and
/// run again by `resume`; before, the copy was exported under the wrong id with exit code 0.
#[test]
fn corrupt_records_are_named_skipped_and_rerun() {
    let dir = temp_dir("records");
    let path = quick_campaign(&dir, "records", "");
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let plan = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    // Jobs 2 (random, replicate 0), 4 and 5 (depth projection): each ran its own simulation.
    let file = |k: usize| out.join("jobs").join(&plan.jobs[k].id).join("result.json");
    let other = std::fs::read_to_string(file(3)).unwrap();
    std::fs::write(file(2), &other).unwrap();
    let mut stripped: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file(4)).unwrap()).unwrap();
    stripped.as_object_mut().unwrap().remove("metrics");
    std::fs::write(file(4), stripped.to_string()).unwrap();
    let whole = std::fs::read_to_string(file(5)).unwrap();
    std::fs::write(file(5), &whole[..whole.len() / 2]).unwrap();

    let status = heterosph().arg("status").arg(&out).output().unwrap();
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains("done 3  failed 0  pending 3  total 6"), "{text}");
    for (k, why) in [(2, "is the record of job"), (4, "missing field `metrics`"), (5, "does not parse")] {
        let line = text.lines().find(|l| l.contains(&plan.jobs[k].id)).unwrap_or_else(|| panic!("job {k} in {text}"));
        assert!(line.starts_with("corrupt") && line.contains(why), "{line}");
    }

    let export = heterosph().args(["export", "--format", "csv"]).arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&export.stderr);
    // Not every job exported: incomplete, the corrupt ones to run again.
    assert_eq!(export.status.code(), Some(3), "{stderr}");
    assert_eq!(stderr.matches("skipped a corrupt record").count(), 3, "{stderr}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 3, "{summary}");
    for k in [2, 4, 5] {
        assert!(!summary.contains(&plan.jobs[k].id), "job {k} exported: {summary}");
    }

    let resume = heterosph().args(["resume", "--threads", "2"]).arg(&out).output().unwrap();
    assert_eq!(resume.status.code(), Some(0), "{}", String::from_utf8_lossy(&resume.stderr));
    let status = heterosph().arg("status").arg(&out).output().unwrap();
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains("done 6  failed 0  pending 0  total 6") && !text.contains("corrupt ("), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The quick campaign ends at 50 us with the rod still in the block: its residual velocity is not
/// known, and nothing may say it is 0 (the jobs printed "V_r 0.0 m/s" and the summary had 0).
#[test]
fn a_rod_still_inside_at_the_end_time_has_no_residual_velocity() {
    let dir = temp_dir("inside");
    let path = quick_campaign(&dir, "inside", "");
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&out).arg(&path).output().unwrap();
    let log = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{log}");
    assert_eq!(log.matches("still inside at the end time (moving at").count(), 6, "{log}");
    assert!(!log.contains("V_r 0"), "{log}");
    for r in results(&out).values() {
        let p = &r["metrics"]["projectile"];
        assert_eq!(p["outcome"], "inside_at_end_time", "{p}");
        assert!(p["residual_velocity_m_s"].is_null(), "{p}");
        // Still moving forward, well above zero: the run did not stop it.
        assert!(p["final_axial_velocity_m_s"].as_f64().unwrap() > 100.0, "{p}");
    }
    assert_eq!(heterosph().args(["export", "--format", "csv"]).arg(&out).status().unwrap().code(), Some(0));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap();
    for line in summary.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[column("outcome")], "inside_at_end_time", "{line}");
        assert_eq!(cells[column("residual_velocity_m_s")], "NaN", "{line}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A campaign's null group: the homogeneous material on jittered packings at every point, run with
/// the rest, and every field type compared with it in stats.csv.
#[test]
fn the_null_group_is_planned_run_and_compared_with_every_field() {
    let dir = temp_dir("null");
    let path = quick_campaign(&dir, "null", "[null]\npackings = 3\njitter_spacings = 0.2\n");
    let plan = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    assert_eq!(plan.jobs.len(), 9, "{}", plan.description);
    assert!(plan.description.ends_with("+ the null group, 3 packings a point = 9 jobs"), "{}", plan.description);
    let null: Vec<_> = plan.jobs.iter().filter(|j| j.field == "null").collect();
    assert_eq!(null.len(), 3);
    let seeds: std::collections::BTreeSet<i64> = null
        .iter()
        .map(|j| {
            let block = j.scene["block"].as_table().unwrap();
            assert_eq!(block["jitter_spacings"].as_float(), Some(0.2));
            assert!(!j.scene.contains_key("heterogeneity"), "the null is the homogeneous material");
            block["jitter_seed"].as_integer().unwrap()
        })
        .collect();
    assert_eq!(seeds.len(), 3, "three packings, not one");
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(heterosph().args(["export", "--format", "csv"]).arg(&out).status().unwrap().code(), Some(0));
    let stats = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    let header: Vec<&str> = stats.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"));
    let row = |field: &str, metric: &str| -> Vec<String> {
        let line = stats.lines().find(|l| l.starts_with(&format!("{field},,{metric},"))).unwrap();
        line.split(',').map(String::from).collect()
    };
    // The packings differ, so the null has a spread: the discretisation's own noise.
    let null = row("null", "damaged_fraction_1");
    assert_eq!(null[column("n")], "3");
    assert!(null[column("std")].parse::<f64>().unwrap() > 0.0, "{null:?}");
    assert_eq!(null[column("null_beyond_noise")], "", "the null is not compared with itself");
    for field in ["random", "depth_projection", "homogeneous"] {
        let r = row(field, "damaged_fraction_1");
        // The fields run on the regular lattice here, not on the packings: independent groups, by
        // Welch's t with Mann-Whitney and KS beside it; the homogeneous field is one run, judged by
        // the null's prediction interval.
        let design = if field == "homogeneous" { "one run" } else { "unpaired" };
        assert_eq!(r[column("null_design")], design, "{field}: {r:?}");
        assert_eq!(r[column("null_mann_whitney_p")].is_empty(), field == "homogeneous", "{field}: {r:?}");
        assert_eq!(r[column("null_ks_method")], if field == "homogeneous" { "" } else { "exact" }, "{field}: {r:?}");
        // Beyond the noise is Holm's adjusted p below the default level, 0.05.
        let holm = r[column("null_p_holm")].parse::<f64>().unwrap();
        let beyond = r[column("null_beyond_noise")].parse::<bool>().unwrap();
        assert_eq!(beyond, holm < 0.05, "{field}: {r:?}");
        assert!(holm >= r[column("null_p")].parse::<f64>().unwrap(), "{field}: {r:?}");
    }
    // The share of the null runs' cracks on a job's field interfaces: a depth projection has
    // interfaces (its selected columns' walls), which the null's crack under the nose crosses; the
    // random field and the homogeneous material have none.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"));
    for line in summary.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let expected: f64 = cells[column("null_interface_share_1")].parse().unwrap();
        let excess: f64 = cells[column("interface_excess_1")].parse().unwrap();
        if cells[column("field")] == "depth_projection" {
            assert!(expected > 0.0 && expected <= 1.0, "{line}");
            assert!(excess.is_finite(), "the job's own share is measured: {line}");
        } else {
            assert!(expected.is_nan() && excess.is_nan(), "{line}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// With `fields_on_packings`, replicate r of every heterogeneous field runs on the null's packing r
/// (the same jitter and jitter seed), so that a field and the null differ by the field alone; the
/// homogeneous field keeps the regular lattice.
#[test]
fn fields_on_packings_put_each_replicate_on_the_null_packing_of_its_number() {
    let dir = temp_dir("null-packings");
    let path = quick_campaign(
        &dir,
        "null-packings",
        "[null]\npackings = 3\njitter_spacings = 0.2\nfields_on_packings = true\n",
    );
    let plan = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    let jitter = |j: &plan::Job| {
        let block = j.scene["block"].as_table().unwrap();
        (block.get("jitter_spacings").and_then(|v| v.as_float()), block.get("jitter_seed").and_then(|v| v.as_integer()))
    };
    let packing = |r: usize| {
        let null = plan.jobs.iter().find(|j| j.field == "null" && j.replicate == r).unwrap();
        jitter(null)
    };
    let (mut on_packings, mut homogeneous) = (0, 0);
    for job in plan.jobs.iter().filter(|j| j.field != "null") {
        if job.field == "homogeneous" {
            assert_eq!(jitter(job), (None, None), "the homogeneous field keeps the regular lattice");
            homogeneous += 1;
        } else {
            assert_eq!(jitter(job), packing(job.replicate), "{} replicate {}", job.field, job.replicate);
            assert!(job.scene.contains_key("heterogeneity"), "the field is kept on the packing");
            on_packings += 1;
        }
    }
    assert_eq!((on_packings, homogeneous), (4, 2));
    assert_ne!(packing(0), packing(1), "two packings, not one");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A whole-campaign submit and a shard of it would run the same jobs: whichever starts second is
/// refused (both ran before), while shards beside each other still run.
#[test]
fn a_whole_campaign_submit_and_a_shard_refuse_each_other() {
    let dir = temp_dir("mixed");
    let path = quick_campaign(&dir, "mixed", "");
    for (first, second, refusal) in [
        (vec!["submit"], vec!["submit", "--shard", "0/2"], "a whole-campaign submit or resume holds"),
        (vec!["submit", "--shard", "1/2"], vec!["submit"], "or a shard runs"),
    ] {
        let out = dir.join(format!("out-{}", first.len()));
        let mut running =
            heterosph().args(&first).args(["--threads", "1", "--out"]).arg(&out).arg(&path).spawn().unwrap();
        let started = std::time::Instant::now();
        while !out.join("plan.json").exists() {
            assert!(started.elapsed().as_secs() < 60);
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let refused = heterosph().args(&second).args(["--out"]).arg(&out).arg(&path).output().unwrap();
        // The other shard of the running one is not refused (it only plans when nothing is left).
        let beside = first.len() > 1;
        let other_shard = beside.then(|| {
            heterosph()
                .args(["submit", "--shard", "0/2", "--threads", "1", "--out"])
                .arg(&out)
                .arg(&path)
                .output()
                .unwrap()
        });
        running.kill().unwrap();
        running.wait().unwrap();
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{second:?} after {first:?}: {stderr}");
        assert!(stderr.contains(refusal), "{stderr}");
        if let Some(other) = other_shard {
            assert_eq!(other.status.code(), Some(0), "{}", String::from_utf8_lossy(&other.stderr));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The exit-code table is one: `--help` prints the one the code returns, and README.md quotes it.
#[test]
fn the_exit_code_table_is_the_one_help_prints_and_readme_quotes() {
    let help = heterosph().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    let table = heterosph::cli::EXIT_CODES;
    assert!(help.contains(table), "--help lacks the exit codes:\n{help}");
    let readme = std::fs::read_to_string(repo_path("README.md")).unwrap();
    assert!(readme.contains(table), "README.md does not quote the exit-code table");
}

/// Runs `script` as root of its own user and mount namespaces (`unshare -rm`), where it may mount a
/// small tmpfs that vanishes with it; what it prints comes back. `BIN` is heterosph, `DIR` `dir`.
fn in_own_mounts(dir: &Path, script: &str) -> String {
    let output = Command::new("unshare")
        .args(["-rm", "sh", "-c", script])
        .env("BIN", env!("CARGO_BIN_EXE_heterosph"))
        .env("DIR", dir)
        .output()
        .expect("unshare (util-linux) runs the store's full-disk tests in a mount namespace");
    let stdout = String::from_utf8_lossy(&output.stdout).to_string();
    assert!(
        stdout.contains("mounted"),
        "cannot mount a tmpfs in a namespace: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout + &String::from_utf8_lossy(&output.stderr)
}

/// The lines after `marker` up to the next line starting with "==".
fn section<'a>(text: &'a str, marker: &str) -> Vec<&'a str> {
    text.lines().skip_while(|l| *l != marker).skip(1).take_while(|l| !l.starts_with("==")).collect()
}

/// A disk that fills mid-campaign: the first failed commit stops new jobs, the committed ones stay,
/// nothing half-written stays (no temporary file, no job file without its result.json), the exit
/// code is 2 with the path and the cause, and once there is space `resume` finishes the rest.
#[test]
fn a_full_disk_stops_new_jobs_and_leaves_nothing_half_written() {
    let dir = temp_dir("full-disk");
    let path = quick_campaign(&dir, "full", "");
    std::fs::create_dir_all(dir.join("mnt")).unwrap();
    // A job commits about 180 kB (result.json with its damage field, history.csv): 500 kB holds the
    // plan and two jobs, not all six.
    let script = format!(
        "mount -t tmpfs -o size=500k tmpfs \"$DIR/mnt\" && echo mounted\n\
         \"$BIN\" submit --threads 1 --out \"$DIR/mnt/out\" {campaign:?} 2>\"$DIR/submit.err\"; echo \"== submit $?\"\n\
         cat \"$DIR/submit.err\"\n\
         echo '== files'; find \"$DIR/mnt/out/jobs\" -type f | sort\n\
         echo '== status'; \"$BIN\" status \"$DIR/mnt/out\"\n\
         mount -o remount,size=4m \"$DIR/mnt\"\n\
         \"$BIN\" resume --threads 2 \"$DIR/mnt/out\" 2>/dev/null; echo \"== resume $?\"\n\
         echo '== after'; find \"$DIR/mnt/out/jobs\" -type f | sort\n",
        campaign = path.display().to_string()
    );
    let text = in_own_mounts(&dir, &script);
    assert!(text.contains("== submit 2"), "a failed write is an error (2):\n{text}");
    let submit = section(&text, "== submit 2").join("\n");
    assert!(
        submit.contains("No space left on device") && submit.contains("no further job started"),
        "the message names the cause:\n{submit}"
    );
    let files = section(&text, "== files");
    assert!(files.iter().all(|f| !f.contains(".tmp")), "a temporary file stayed: {files:?}");
    let results = files.iter().filter(|f| f.ends_with("/result.json")).count();
    for f in files.iter().filter(|f| f.ends_with("/history.csv")) {
        let job = f.trim_end_matches("history.csv");
        assert!(files.iter().any(|g| *g == format!("{job}result.json")), "{f} without its result.json");
    }
    // One thread: the jobs that ran are the committed ones and the one whose commit failed.
    let started = submit.lines().filter(|l| l.contains("] job ")).count();
    assert!((1..6).contains(&results) && started == results + 1, "{results} committed, {started} ran:\n{submit}");
    let status = section(&text, "== status").join("\n");
    assert!(status.contains(&format!("done {results}  failed 0  pending {}", 6 - results)), "{status}");
    assert!(text.contains("== resume 0"), "resume with space finishes:\n{text}");
    let after = section(&text, "== after");
    assert_eq!(after.iter().filter(|f| f.ends_with("/result.json")).count(), 6, "{after:?}");
    assert!(after.iter().all(|f| !f.contains(".tmp")), "{after:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A jobs/ directory that cannot be written is found before any job runs (it ran every job in full,
/// then failed each commit).
#[test]
fn an_unwritable_store_runs_no_job() {
    let dir = temp_dir("read-only");
    let path = quick_campaign(&dir, "readonly", "");
    std::fs::create_dir_all(dir.join("mnt")).unwrap();
    let script = format!(
        "mount -t tmpfs -o size=4m tmpfs \"$DIR/mnt\" && echo mounted\n\
         mkdir -p \"$DIR/mnt/out/jobs\" && mount --bind \"$DIR/mnt/out/jobs\" \"$DIR/mnt/out/jobs\" \
         && mount -o remount,bind,ro \"$DIR/mnt/out/jobs\"\n\
         \"$BIN\" submit --threads 1 --out \"$DIR/mnt/out\" {campaign:?}; echo \"== submit $?\"\n",
        campaign = path.display().to_string()
    );
    let text = in_own_mounts(&dir, &script);
    assert!(text.contains("== submit 2"), "{text}");
    assert!(text.contains("the results store is not writable") && text.contains("Read-only file system"), "{text}");
    assert!(!text.contains("] job "), "a job ran: {text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A job that cannot fit the memory budget is refused before anything runs or is written, naming the
/// job, its estimate and the budget; `plan` prints every job's estimate.
#[test]
fn a_job_beyond_the_memory_budget_is_refused_before_any_runs() {
    let dir = temp_dir("memory");
    // The quick campaign's jobs: 10,125 particles of 56 partners, about 63 MB each (the fit of
    // src/run/memory.rs with the comminuted zone's allowance); a budget of 20 MB holds none of them,
    // 200 MB all.
    let path = quick_campaign(&dir, "memory", "");
    let plan = heterosph().arg("plan").arg(&path).output().unwrap();
    let text = String::from_utf8_lossy(&plan.stdout);
    assert!(text.contains("memory: the largest job needs about 62.8 MB (10125 particles, 567000 pairs)"), "{text}");
    assert_eq!(text.lines().filter(|l| l.contains(" mem 62.8 MB ")).count(), 6, "{text}");
    let out = dir.join("out");
    let refused = heterosph().args(["submit", "--memory", "20M", "--out"]).arg(&out).arg(&path).output().unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("6 of 6 jobs cannot fit in memory, so none runs")
            && stderr.contains("needs about 62.8 MB")
            && stderr.contains("more than the 21.0 MB that --memory allows"),
        "{stderr}"
    );
    assert!(!out.join("jobs").read_dir().unwrap().any(|_| true), "a job directory was written");
    let scene = repo_path("campaigns/scenes/paper-target.toml");
    let one =
        heterosph().args(["simulate", "--memory", "100M", "--out"]).arg(dir.join("one")).arg(&scene).output().unwrap();
    let stderr = String::from_utf8_lossy(&one.stderr);
    assert_eq!(one.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("needs about 502 MB (81000 particles, 4536000 pairs)"), "{stderr}");
    assert!(!dir.join("one").exists(), "simulate wrote before refusing");
    let fits = heterosph()
        .args(["submit", "--memory", "200M", "--threads", "2", "--out"])
        .arg(&out)
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(fits.status.code(), Some(0), "{}", String::from_utf8_lossy(&fits.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The directory's campaign.toml is the record of its plan: an edit that changes the plan is refused
/// on resume, naming the file (it was ignored); a comment is not a change.
#[test]
fn an_edited_copy_of_the_campaign_is_refused_on_resume() {
    let dir = temp_dir("edited-copy");
    let path = quick_campaign(&dir, "edited", "");
    let out = dir.join("out");
    let run = heterosph().args(["submit", "--threads", "2", "--out"]).arg(&out).arg(&path).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    let copy = out.join("campaign.toml");
    let text = std::fs::read_to_string(&copy).unwrap();
    std::fs::write(&copy, text.replace("replicates = 2", "replicates = 3")).unwrap();
    let refused = heterosph().arg("resume").arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{}: edited since the plan was written", copy.display()))
            && stderr.contains("now expands to 3 field x 3 replicates = 9 jobs (3 jobs not in the plan"),
        "{stderr}"
    );
    std::fs::write(&copy, format!("# a note\n{text}")).unwrap();
    let resumed = heterosph().arg("resume").arg(&out).output().unwrap();
    assert_eq!(resumed.status.code(), Some(0), "{}", String::from_utf8_lossy(&resumed.stderr));
    std::fs::remove_dir_all(&dir).unwrap();
}
