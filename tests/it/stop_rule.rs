//! The scene's stop rule: `numerics.stop = "residual_velocity"` ends a run once the projectile's fate
//! is known, and the answer is the one the full run gives.

use super::support::repo_path;
use heterosph::metrics;
use heterosph::scene::Scene;
use heterosph::solver::{Simulation, StopReason};

/// The paper target at 10 mm, 200 x 200 mm, at `speed`, depth `depth` m, ending at `end` s.
fn coarse_target(speed: f64, depth: f64, end: f64, stop: &str) -> Scene {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("size_m = [0.45, 0.45, 0.05]", &format!("size_m = [0.2, 0.2, {depth}]"))
        .replace("spacing_m = 0.005", "spacing_m = 0.01")
        .replace("speed_m_s = 500.0", &format!("speed_m_s = {speed}"))
        .replace("end_time_s = 300e-6", &format!("end_time_s = {end}\nstop = \"{stop}\""));
    Scene::parse(&text, std::path::Path::new("paper-target-coarse.toml")).unwrap()
}

#[test]
fn residual_velocity_rule_stops_once_the_projectile_flies_free_with_the_full_runs_answer() {
    // 500 m/s through 50 mm: free of contact from about 150 us; the damage keeps growing after that
    // (the plate rings), so the damage rule runs to the end time.
    let run = |stop: &str| {
        let scene = coarse_target(500.0, 0.05, 400e-6, stop);
        let mut sim = Simulation::new(scene.setup()).unwrap();
        let summary = sim.run();
        let p = metrics::evaluate(&scene, &sim, &summary).projectile.unwrap();
        (summary, p)
    };
    let (early, p_early) = run("residual_velocity");
    let (full, p_full) = run("damage_settled");
    println!(
        "stop rule: residual_velocity {:?} at {:.1} us, V_r {}; damage_settled {:?} at {:.1} us, V_r {}",
        early.stop_reason,
        early.simulated_time_s * 1e6,
        p_early.residual_velocity_m_s,
        full.stop_reason,
        full.simulated_time_s * 1e6,
        p_full.residual_velocity_m_s
    );
    assert_eq!(early.stop_reason, StopReason::ProjectileExited);
    assert!(early.steps < full.steps, "{} vs {} steps", early.steps, full.steps);
    assert!(p_early.perforated && p_full.perforated);
    // Free flight changes nothing on the projectile, so the two runs agree to the bit.
    assert_eq!(p_early.residual_velocity_m_s.to_bits(), p_full.residual_velocity_m_s.to_bits());
}

#[test]
fn residual_velocity_rule_stops_a_projectile_that_turns_back() {
    // The Hertz sphere on its elastic block, at 2.5 mm (3072 particles): it turns back at about half
    // the contact time and leaves at the end of it. The rule stops the run at the first sample with
    // the sphere moving back, while it still presses on the block.
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/hertz-sphere.toml"))
        .unwrap()
        .replace("spacing_m = 0.001", "spacing_m = 0.0025")
        .replace("[numerics]", "[numerics]\nstop = \"residual_velocity\"");
    let scene = Scene::parse(&text, std::path::Path::new("hertz-sphere.toml")).unwrap();
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let summary = sim.run();
    let p = metrics::evaluate(&scene, &sim, &summary).projectile.unwrap();
    let last = summary.history.last().unwrap().projectile.unwrap();
    println!(
        "stop rule, Hertz sphere: {:?} at {:.1} us, axial velocity {:.2} m/s, contact force {:.3e} N",
        summary.stop_reason,
        summary.simulated_time_s * 1e6,
        -last.velocity_m_s[2],
        last.contact_force_n[2]
    );
    assert_eq!(summary.stop_reason, StopReason::ProjectileStopped);
    assert!(-last.velocity_m_s[2] <= 0.0 && last.contact_force_n[2] > 0.0, "{last:?}");
    assert!(!p.perforated && p.residual_velocity_m_s == 0.0, "{p:?}");
}
