//! The [sample] section: Latin hypercube strata, Monte Carlo draws against their distribution, the
//! draws' determinism and their place in the plan, the summary and the statistics. Plan-only: no
//! simulation runs.

use crate::support::repo_path;
use heterosph::campaign::sample::{Sample, SampleFile};

use heterosph::campaign::{Campaign, plan};
use heterosph::export::summary;
use heterosph::metrics::{Fate, Metrics, ProjectileOutcome};
use heterosph::solver::RunSummary;
use heterosph::stats::ks::ks_two_sample;
use heterosph::store::record::{JobStatus, Outcome, RunRecord};
use std::path::{Path, PathBuf};

/// One parameter of each distribution and both lognormal forms.
const PARAMETERS: &str = r#"
[parameters]
a = { distribution = "uniform", min = 450.0, max = 550.0 }
b = { distribution = "normal", mean = 0.2, std = 0.03 }
c = { distribution = "lognormal", mu = 17.6, sigma = 0.1 }
d = { distribution = "lognormal", mean = 43.1e6, std = 4.3e6 }
e = { distribution = "truncated_normal", mean = 0.2, std = 0.1, min = 0.05, max = 0.3 }
f = { distribution = "triangular", min = 1.0, mode = 1.5, max = 3.0 }
"#;

fn sample(method: &str, points: usize, seed: u64) -> Sample {
    let text = format!("method = {method:?}\npoints = {points}\nseed = {seed}\n{PARAMETERS}");
    let file: SampleFile = toml::from_str(&text).unwrap();
    Sample::new(&file, 0).unwrap()
}

#[test]
fn latin_hypercube_puts_one_draw_in_each_stratum_of_each_parameter() {
    for points in [1, 2, 7, 50, 400] {
        let s = sample("lhs", points, 11);
        assert_eq!(s.points.len(), points);
        for (k, law) in s.laws.iter().enumerate() {
            let mut strata: Vec<usize> =
                s.points.iter().map(|p| (law.cdf(p[k]) * points as f64).floor() as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..points).collect::<Vec<_>>(), "{} with {points} points", s.keys[k]);
        }
    }
    // The parameters are permuted independently: two columns are not in the same stratum order.
    let s = sample("lhs", 50, 11);
    let rank = |k: usize| s.points.iter().map(|p| (s.laws[k].cdf(p[k]) * 50.0) as usize).collect::<Vec<_>>();
    assert_ne!(rank(0), rank(1));
}

#[test]
fn monte_carlo_draws_follow_their_distribution() {
    // Two-sample KS of 5000 draws against 20000 quantiles at evenly spaced probabilities (a
    // stand-in for the exact CDF). For a correct sampler p is uniform on (0, 1), so p > 1e-3 fails a
    // correct one with probability 1e-3 per parameter; the seed is fixed, so the test cannot flicker.
    // The control below shows the size has power: a shift of 0.2 std gives p far below 1e-3.
    let (n, m) = (5000, 20000);
    let s = sample("monte_carlo", n, 3);
    for (k, law) in s.laws.iter().enumerate() {
        let draws: Vec<f64> = s.points.iter().map(|p| p[k]).collect();
        let reference: Vec<f64> = (0..m).map(|i| law.quantile((i as f64 + 0.5) / m as f64)).collect();
        let p = ks_two_sample(&draws, &reference).unwrap().p;
        assert!(p > 1e-3, "{}: KS p = {p}", s.keys[k]);
        // The control: the same draws against the distribution moved by 0.2 of its std.
        let mean = reference.iter().sum::<f64>() / m as f64;
        let std = (reference.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m as f64).sqrt();
        let moved: Vec<f64> = reference.iter().map(|x| x + 0.2 * std).collect();
        assert!(ks_two_sample(&draws, &moved).unwrap().p < 1e-3, "{}: KS cannot tell a shift", s.keys[k]);
    }
    // Monte Carlo draws are not stratified: with 50 points some stratum holds two.
    let s = sample("monte_carlo", 50, 3);
    let mut strata: Vec<usize> = s.points.iter().map(|p| (s.laws[0].cdf(p[0]) * 50.0) as usize).collect();
    strata.sort();
    strata.dedup();
    assert!(strata.len() < 50);
}

#[test]
fn draws_depend_on_the_seed_and_key_only() {
    let (a, b) = (sample("lhs", 20, 5), sample("lhs", 20, 5));
    assert_eq!(a.points, b.points);
    assert_ne!(a.points, sample("lhs", 20, 6).points);
    // One stream per parameter, by key: dropping a parameter leaves the others' draws.
    let text = format!("method = \"lhs\"\npoints = 20\nseed = 5\n{}", PARAMETERS.replace("b = {", "# b = {"));
    let fewer = Sample::new(&toml::from_str(&text).unwrap(), 0).unwrap();
    let column = |s: &Sample, key: &str| {
        let k = s.keys.iter().position(|x| x == key).unwrap();
        s.points.iter().map(|p| p[k]).collect::<Vec<_>>()
    };
    assert_eq!(column(&a, "a"), column(&fewer, "a"));
    assert_eq!(column(&a, "f"), column(&fewer, "f"));
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("heterosph-sample-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Three field types, 8 LHS points over speed, amplitude and strength, 2 replicates.
fn lhs_campaign(dir: &Path) -> PathBuf {
    let scene = repo_path("campaigns/scenes/paper-target.toml");
    let text = format!(
        "name = \"lhs\"\nmaster_seed = 7\nreplicates = 2\nscene = {:?}\n[set]\n\"block.spacing_m\" = 0.01\n\
         \"heterogeneity.distribution\" = \"uniform\"\n\
         [grid]\nfield = [\"homogeneous\", \"random\", \"depth_projection\"]\n\
         [sample]\nmethod = \"lhs\"\npoints = 8\n[sample.parameters]\n\
         \"projectile.speed_m_s\" = {{ distribution = \"uniform\", min = 450.0, max = 550.0 }}\n\
         \"heterogeneity.amplitude\" = {{ distribution = \"normal\", mean = 0.2, std = 0.03 }}\n\
         \"material.concrete.compressive_strength_pa\" = \
         {{ distribution = \"lognormal\", mean = 43.1e6, std = 4.3e6 }}\n",
        scene.display().to_string()
    );
    let path = dir.join("lhs.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sample_points_cross_the_cells_with_stable_ids_in_plan_and_plan_output() {
    let dir = temp_dir("plan");
    let path = lhs_campaign(&dir);
    let a = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    let b = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    assert_eq!(a.description, "3 field x 8 lhs points x 2 replicates = 48 jobs");
    let key = |p: &plan::Plan| p.jobs.iter().map(|j| (j.id.clone(), j.sample.clone())).collect::<Vec<_>>();
    assert_eq!(key(&a), key(&b));
    assert_eq!(a.hash, b.hash);
    let ids: std::collections::BTreeSet<&str> = a.jobs.iter().map(|j| j.id.as_str()).collect();
    assert_eq!(ids.len(), 48);
    // Order: field, then point, then replicate; a point has the same values in every cell, and they
    // are in the job's scene.
    for job in &a.jobs {
        let point = job.sample_point.unwrap();
        assert_eq!(
            job.index,
            (["homogeneous", "random", "depth_projection"].iter().position(|f| *f == job.field).unwrap() * 8 + point)
                * 2
                + job.replicate
        );
        assert_eq!(job.sample, a.jobs[point * 2].sample);
        let speed = job.sample.iter().find(|(k, _)| k == "projectile.speed_m_s").unwrap().1.as_float().unwrap();
        assert_eq!(job.scene["projectile"]["speed_m_s"].as_float(), Some(speed));
    }
    // The draws are pinned: the same file gives these on every machine and version (a changed draw
    // changes the ids, so a new sampler must come with a new key version). Ids are not pinned: they
    // also hash the shipped scene file, which may change.
    let first: Vec<f64> = a.jobs[0].sample.iter().map(|(_, v)| v.as_float().unwrap()).collect();
    assert_eq!(first, [0.206587709124, 41113564.4799, 463.506511413]);
    // The sample seed comes from master_seed unless given; an explicit seed keeps the draws when
    // master_seed changes.
    let text = std::fs::read_to_string(&path).unwrap();
    let other_master = Campaign::parse(&text.replace("master_seed = 7", "master_seed = 8"), &path).unwrap();
    assert_ne!(plan::expand(&other_master).unwrap().jobs[0].sample, a.jobs[0].sample);
    let pinned = |master: u64| {
        let t = text
            .replace("master_seed = 7", &format!("master_seed = {master}"))
            .replace("points = 8", "points = 8\nseed = 99");
        plan::expand(&Campaign::parse(&t, &path).unwrap()).unwrap().jobs[0].sample.clone()
    };
    assert_eq!(pinned(7), pinned(8));
    // Seed scope "job" gives every job its own seed, sample points included.
    let per_job = Campaign::parse(&format!("seed_scope = \"job\"\n{text}"), &path).unwrap();
    let seeds: std::collections::BTreeSet<u64> = plan::expand(&per_job).unwrap().jobs.iter().map(|j| j.seed).collect();
    assert_eq!(seeds.len(), 48);
    // plan.json carries the points; the plan command prints the description and each job's values.
    let json = serde_json::to_value(&a).unwrap();
    assert_eq!(json["jobs"][3]["sample_point"], 1);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_heterosph")).arg("plan").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("3 field x 8 lhs points x 2 replicates = 48 jobs"), "{stdout}");
    assert!(
        stdout
            .lines()
            .find(|l| l.contains(&a.jobs[0].id))
            .unwrap()
            .contains(&format!("point 0 heterogeneity.amplitude={}", a.jobs[0].sample[0].1))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn summary_has_a_column_per_sampled_key_and_stats_pool_the_points() {
    let dir = temp_dir("summary");
    let path = lhs_campaign(&dir);
    let plan = plan::expand(&Campaign::load(&path).unwrap()).unwrap();
    // Committed results written by hand: residual velocity = impact speed / 2.
    for job in &plan.jobs {
        let speed = job.scene["projectile"]["speed_m_s"].as_float().unwrap();
        let metrics = Metrics {
            projectile: Some(ProjectileOutcome {
                impact_velocity_m_s: speed,
                outcome: Fate::Perforated,
                final_axial_velocity_m_s: speed / 2.0,
                perforated: true,
                residual_velocity_m_s: speed / 2.0,
                exit_time_s: None,
                peak_deceleration_m_s2: 0.0,
            }),
            ..Metrics::default()
        };
        let summary = RunSummary::default();
        let outcome = Outcome {
            status: JobStatus::Ok,
            failure: None,
            wall_time_s: 1.0,
            setup_wall_time_s: Some(0.1),
            summary: Some(&summary),
            metrics: Some(&metrics),
        };
        let record = RunRecord::new(job, &plan.hash, outcome, None);
        let job_dir = dir.join("jobs").join(&job.id);
        std::fs::create_dir_all(&job_dir).unwrap();
        std::fs::write(job_dir.join("result.json"), serde_json::to_string(&record).unwrap()).unwrap();
    }
    let rows = summary::rows(&dir, &plan).unwrap();
    let csv = summary::summary_csv(&rows);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for column in
        ["sample_point", "heterogeneity.amplitude", "material.concrete.compressive_strength_pa", "projectile.speed_m_s"]
    {
        assert!(header.contains(&column), "{header:?}");
    }
    let speed_column = header.iter().position(|c| *c == "projectile.speed_m_s").unwrap();
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(
        first[speed_column].parse::<f64>().unwrap(),
        plan.jobs[0].scene["projectile"]["speed_m_s"].as_float().unwrap()
    );
    // One group per field type, pooling 8 points x 2 replicates; the homogeneous replicates of a
    // point are one simulation (they draw no random numbers), so that group has 8 samples.
    let stats = summary::statistics(&rows, &Default::default());
    let residual: Vec<_> = stats.rows.iter().filter(|s| s.metric == "residual_velocity_m_s").collect();
    assert_eq!(residual.len(), 3);
    let samples = |s: &&heterosph::stats::MetricStats| if s.field == "homogeneous" { 8 } else { 16 };
    assert!(residual.iter().all(|s| s.n == samples(s) && s.point.is_empty()), "{residual:?}");
    // LHS over [450, 550): the mean of the 8 stratified speeds is within half a stratum of 500.
    assert!((residual[0].mean - 250.0).abs() < 0.5 * 100.0 / 8.0 / 2.0, "{}", residual[0].mean);
    std::fs::remove_dir_all(&dir).unwrap();
}
