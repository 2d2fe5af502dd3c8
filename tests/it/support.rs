//! Shared test scaffolding: scenes from text, seeded random weights.

use heterosph::heterogeneity::{Channel, FactorDistribution, FieldSpec, FieldType, LaminarAxis, NoiseKind};
use heterosph::metrics;
use heterosph::scene::Scene;
use heterosph::solver::{RunSummary, Setup, Simulation};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

pub fn repo_path(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

pub fn scene(text: &str) -> Scene {
    Scene::parse(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's concrete (Hušek et al. 2018, Tab. 1).
pub const PAPER_CONCRETE: &str = "
[material]
density_kg_m3 = 2207.0
bulk_modulus_pa = 14.15e9
shear_modulus_pa = 12.92e9
";

/// Gives every particle a random mass factor in [1 - a, 1 + a] at constant density (V = m / rho).
pub fn randomise_weights(setup: &mut Setup, amplitude: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let density = setup.material.elastic().density;
    for (m, v) in setup.body.mass.iter_mut().zip(setup.body.volume.iter_mut()) {
        *m *= 1.0 + amplitude * (2.0 * rng.random::<f64>() - 1.0);
        *v = *m / density;
    }
}

pub fn random_velocities(setup: &mut Setup, scale: f64, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for v in setup.body.velocity.iter_mut() {
        *v = [0, 1, 2].map(|_| scale * (2.0 * rng.random::<f64>() - 1.0));
    }
}

/// The heterosph binary this test build made.
pub fn heterosph() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_heterosph"))
}

/// A fresh, empty directory under the system's temp dir, unique to this test process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("heterosph-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The job ids a submit reported as finished, from its progress lines (`[k/n] job ID #INDEX ...`),
/// with their plan indices.
pub fn jobs_reported(stderr: &str) -> Vec<(String, usize)> {
    stderr
        .lines()
        .filter_map(|line| {
            let rest = line.split_once("] job ")?.1;
            let mut words = rest.split_whitespace();
            let id = words.next()?.to_string();
            let index = words.next()?.strip_prefix('#')?.parse().ok()?;
            Some((id, index))
        })
        .collect()
}

/// The plan indices of the jobs with a committed result.json under `dir`, read from those files.
pub fn committed_indices(dir: &Path) -> std::collections::BTreeSet<usize> {
    let Ok(entries) = std::fs::read_dir(dir.join("jobs")) else { return Default::default() };
    entries
        .filter_map(|e| std::fs::read_to_string(e.ok()?.path().join("result.json")).ok())
        .map(|text| serde_json::from_str::<serde_json::Value>(&text).unwrap()["index"].as_u64().unwrap() as usize)
        .collect()
}

/// summary.csv without its timing column, one string per row (header included).
pub fn summary_rows_without_timing(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timing = header.iter().position(|c| *c == "wall_time_s").expect("summary.csv has wall_time_s");
    // No quoted commas before the timing column in these campaigns (no cell values with commas).
    std::iter::once(header.join(","))
        .chain(lines.map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(timing);
            cells.join(",")
        }))
        .collect()
}

/// Every job's result.json, keyed by job id, without the wall-clock fields.
pub fn results(dir: &Path) -> std::collections::BTreeMap<String, serde_json::Value> {
    let mut out = std::collections::BTreeMap::new();
    for entry in std::fs::read_dir(dir.join("jobs")).unwrap() {
        let path = entry.unwrap().path().join("result.json");
        let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        // Provenance, not results: which run a same-physics job's result came from depends on timing.
        for provenance in ["wall_time_s", "setup_wall_time_s", "result_of"] {
            v.as_object_mut().unwrap().remove(provenance);
        }
        let summary = v["summary"].as_object_mut().unwrap();
        for timing in ["wall_time_s", "particle_steps_per_s", "threads", "phase_times"] {
            summary.remove(timing);
        }
        out.insert(v["job_id"].as_str().unwrap().to_string(), v);
    }
    out
}

pub fn results_raw(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_dir(dir.join("jobs"))
        .unwrap()
        .map(|e| {
            serde_json::from_str(&std::fs::read_to_string(e.unwrap().path().join("result.json")).unwrap()).unwrap()
        })
        .collect()
}

/// The paper target at 10 mm (45 x 45 x 5 particles: the same physics, 8x fewer particles), ending at
/// `end_time_s` (a TOML number) with `block` and `numerics` added to its [block] and [numerics], run:
/// its summary and metrics.
pub fn coarse_paper_target(end_time_s: &str, block: &str, numerics: &str) -> (RunSummary, metrics::Metrics) {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("spacing_m = 0.005", &format!("spacing_m = 0.01\n{block}"))
        .replace("end_time_s = 300e-6", &format!("end_time_s = {end_time_s}"))
        .replace("[numerics]", &format!("[numerics]\n{numerics}"));
    let scene = Scene::parse(&text, std::path::Path::new("paper-target-coarse.toml")).unwrap();
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let summary = sim.run();
    let m = metrics::evaluate(&scene, &sim, &summary);
    (summary, m)
}

/// A field of `field` and `distribution` with the paper's selection (30 %, Fbm noise of 50 mm, 4
/// octaves) on the weights, the laminar projection extruded along y.
pub fn field_spec(field: FieldType, distribution: FactorDistribution, seed: u64) -> FieldSpec {
    FieldSpec {
        field,
        distribution,
        channel: Channel::Weights,
        selected_fraction: 0.3,
        feature_size: 0.05,
        noise: NoiseKind::Fbm,
        octaves: 4,
        laminar_axis: LaminarAxis::Y,
        grains: None,
        seed,
    }
}
