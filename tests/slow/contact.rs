//! The Hertz impact of a sphere on an elastic block.

use crate::support::repo_path;
use heterosph::scene::Scene;
use heterosph::solver::tensor::dot;
use heterosph::solver::{Simulation, StopReason};

#[test]
fn sphere_on_elastic_block_follows_hertz() {
    let scene = Scene::load(&repo_path("campaigns/scenes/hertz-sphere.toml")).unwrap();
    let p = scene.projectile.unwrap();
    let m = scene.material.elastic();
    let e_star = m.youngs_modulus() / (1.0 - m.poisson_ratio().powi(2));
    let (radius, v) = (p.shape.radius, p.speed);
    let delta = (15.0 * p.mass * v * v / (16.0 * e_star * radius.sqrt())).powf(0.4);
    let force = 4.0 / 3.0 * e_star * radius.sqrt() * delta.powf(1.5);
    let duration = 2.94 * delta / v;
    let summary = Simulation::new(scene.setup()).unwrap().run();
    // The sphere bounces off, and the run stops once it has been free for the settling window.
    assert_eq!(summary.stop_reason, StopReason::ProjectileExited);
    let contact: Vec<(f64, f64)> = summary
        .history
        .iter()
        .filter_map(|s| s.projectile.map(|p| (s.time_s, dot(p.contact_force_n, [0.0, 0.0, 1.0]))))
        .collect();
    let peak = contact.iter().map(|c| c.1).fold(0.0, f64::max);
    let touching: Vec<f64> = contact.iter().filter(|c| c.1 > 0.0).map(|c| c.0).collect();
    let measured = touching.last().unwrap() - touching.first().unwrap();
    println!("Hertz: peak {peak:.4e} N vs {force:.4e} N; contact {measured:.4e} s vs {duration:.4e} s");
    // 10 % (the bound): the block is a finite half-space resolved by 5 particles across the
    // contact radius; the rest is the penalty springs' compliance (~2 %) and wave radiation (v/c = 1 %).
    assert!((peak - force).abs() < 0.1 * force, "peak force {peak} N vs Hertz {force} N");
    assert!((measured - duration).abs() < 0.1 * duration, "contact time {measured} s vs Hertz {duration} s");
    assert!(summary.max_relative_energy_error < 5e-3);
}
