//! The `simulate` command end to end: files written, exit codes 0 and 2.

use crate::support::repo_path;
use std::process::Command;

fn heterosph() -> Command {
    Command::new(env!("CARGO_BIN_EXE_heterosph"))
}

#[test]
fn simulate_writes_result_and_history() {
    let out = std::env::temp_dir().join(format!("heterosph-cli-{}", std::process::id()));
    // Progress lines every 0.2 s (5 s by default) of the run's 10-15 s on 2 cores.
    let run = heterosph()
        .env("HETEROSPH_PROGRESS_S", "0.2")
        .args(["simulate", "--threads", "2", "--out"])
        .arg(&out)
        .arg(repo_path("campaigns/scenes/confined-wave.toml"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    // Without a terminal, plain lines: simulated time of the end time, steps, rate and ETA.
    let progress: Vec<&str> = stderr.lines().filter(|l| l.starts_with("confined-wave: t = ")).collect();
    assert!(progress.len() >= 2, "{stderr}");
    assert!(progress.iter().all(|l| l.contains(" of 40.0 us (") && l.contains(" steps/s, ETA ")), "{stderr}");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let summary = &result["summary"];
    assert_eq!(summary["stop_reason"]["kind"], "end_time");
    assert_eq!(summary["threads"], 2);
    assert_eq!(summary["discretisation"]["particles"], 3200);
    assert!(summary["steps"].as_u64().unwrap() > 100);
    assert!(summary["energy"]["kinetic_j"].as_f64().unwrap() > 0.0);
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = history.lines();
    assert!(lines.next().unwrap().starts_with("time_s,step,dt_s,kinetic_energy_j"));
    // One row per microsecond of the 40 us run, plus t = 0.
    assert!(lines.count() >= 41);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_scene_exits_with_code_2_and_names_the_file() {
    let bad = repo_path("tests/fixtures/bad/kappa-out-of-range.toml");
    let output = heterosph().arg("simulate").arg(&bad).output().unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("kappa-out-of-range.toml") && stderr.contains("[numerics] kappa = 3.0"), "{stderr}");
    let missing = heterosph().args(["simulate", "no/such/scene.toml"]).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no/such/scene.toml"));
}

#[test]
fn fields_writes_the_mass_factor_maps_and_the_field_numbers() {
    let dir = std::env::temp_dir().join(format!("heterosph-fields-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml")).unwrap().replace(
        "[numerics]",
        "[heterogeneity]\nfield = \"random\"\namplitude = 0.2\ngrain_shape = \"sharp\"\n\n[numerics]",
    );
    // grain_shape belongs to the transition layer only: a clear error, exit 2.
    std::fs::write(&scene, &text).unwrap();
    let bad = heterosph().args(["fields"]).arg(&scene).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("[heterogeneity] grain_shape"));
    std::fs::write(&scene, text.replace("grain_shape = \"sharp\"\n", "")).unwrap();
    let out = dir.join("fields");
    let status = heterosph()
        .args(["fields", "--field", "transition_layer", "--seed", "5", "--out"])
        .arg(&out)
        .arg(&scene)
        .status()
        .unwrap();
    // The scene's field is random: switching it to the transition layer needs grains, which the
    // section does not give; the defaults (coarse, rounded) apply.
    assert_eq!(status.code(), Some(0));
    for suffix in ["mass-factor.png", "phases.png", "json"] {
        let file = format!("paper-target-transition_layer-seed5{}{suffix}", if suffix == "json" { "." } else { "-" });
        assert!(out.join(&file).is_file(), "{file} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("paper-target-transition_layer-seed5.json")).unwrap())
            .unwrap();
    assert!(report["grains"]["grains_placed"].as_u64().unwrap() > 10);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// README's `fields` example runs as written, on the scene it names (it named a scene without a
/// [heterogeneity] section, which `fields` refuses).
#[test]
fn the_readmes_fields_example_runs() {
    let readme = std::fs::read_to_string(repo_path("README.md")).unwrap();
    let line = readme.lines().find(|l| l.starts_with("cargo run --release -- fields ")).expect("README shows fields");
    let args: Vec<&str> =
        line.trim_start_matches("cargo run --release -- ").split('#').next().unwrap().split_whitespace().collect();
    let out = std::env::temp_dir().join(format!("heterosph-readme-fields-{}", std::process::id()));
    let run = heterosph().args(&args).arg("--out").arg(&out).current_dir(repo_path("")).output().unwrap();
    assert_eq!(run.status.code(), Some(0), "{line}: {}", String::from_utf8_lossy(&run.stderr));
    assert!(
        std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().ends_with("mass-factor.png"))
    );
    std::fs::remove_dir_all(&out).unwrap();
}
