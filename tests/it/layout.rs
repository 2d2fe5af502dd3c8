//! The pair layout: the coarse paper target takes the vector lanes under "auto", and forcing the rows
//! gives the same run up to the order of the sums.

use crate::support::repo_path;
use heterosph::run::with_threads;
use heterosph::scene::Scene;
use heterosph::solver::{PairLayout, RunSummary, Simulation};

/// The paper target at 10 mm for 100 us (as in `determinism`): concrete, damage, cut bonds and the
/// comminuted zone, so that both passes and every book run in either layout.
fn coarse_target(pair_layout: &str) -> (RunSummary, f64, f64) {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("spacing_m = 0.005", "spacing_m = 0.01")
        .replace("end_time_s = 300e-6", &format!("end_time_s = 100e-6\npair_layout = \"{pair_layout}\""));
    let scene = Scene::parse(&text, std::path::Path::new("paper-target-coarse.toml")).unwrap_or_else(|e| panic!("{e}"));
    with_threads(Some(2), || {
        let mut sim = Simulation::new(scene.setup()).unwrap();
        let summary = sim.run();
        let velocity = sim.projectile().expect("the scene has a projectile").velocity_m_s[2];
        let damage: f64 = sim.damage().sum();
        (summary, velocity, damage)
    })
    .unwrap()
}

/// The two layouts compute each pair term with the same operations and differ only in the order in
/// which a particle's terms are summed (`solver::layout`), so each sum differs by a few rounding
/// steps, about 1e-16 of its size, a step; the run carries that forward through 295 steps of a
/// nonlinear, damaging body. Measured here: projectile velocity 6e-16 relative, energy terms at most
/// 1.1e-15 of the initial energy, summed damage 1e-13 relative, the same steps, deletions and cut
/// bonds. 1e-10 leaves a thousandfold margin over that growth; a bond cut or a deletion falling
/// differently is a threshold crossed on one side only, and the counts must then agree exactly.
const TOLERANCE: f64 = 1e-10;

#[test]
fn auto_takes_the_lanes_on_a_lattice_and_the_rows_give_the_same_run() {
    // The lanes have a plain build beside the AVX2 one (same bits), so a lattice takes them on any CPU.
    let (auto, auto_v, auto_damage) = coarse_target("auto");
    let (rows, rows_v, rows_damage) = coarse_target("rows");
    assert_eq!(auto.pair_layout, PairLayout::Tiles, "{}", auto.pair_layout_why);
    assert_eq!(rows.pair_layout, PairLayout::Rows, "{}", rows.pair_layout_why);
    assert_eq!(auto.stop_reason, rows.stop_reason);
    assert_eq!(auto.steps, rows.steps);
    assert_eq!(auto.reference_updates, rows.reference_updates);
    assert_eq!((auto.comminuted, auto.broken_bonds), (rows.comminuted, rows.broken_bonds));
    let comminuted = auto.comminuted.expect("this build counts the comminuted zone").particles;
    assert!(comminuted > 10, "the comminuted zone must form, or its pairs did not run");
    let relative = |x: f64, y: f64, scale: f64| (x - y).abs() / scale;
    assert!(relative(auto_v, rows_v, rows_v.abs()) < TOLERANCE, "projectile velocity {auto_v} against {rows_v}");
    assert!(
        relative(auto_damage, rows_damage, rows_damage) < TOLERANCE,
        "summed damage {auto_damage} against {rows_damage}"
    );
    let (a, r) = (auto.energy, rows.energy);
    assert_eq!(a.initial_j, r.initial_j, "the same start");
    for (name, x, y) in [
        ("kinetic", a.kinetic_j, r.kinetic_j),
        ("projectile kinetic", a.projectile_kinetic_j, r.projectile_kinetic_j),
        ("internal", a.internal_j, r.internal_j),
        ("viscous", a.viscous_j, r.viscous_j),
        ("hourglass", a.hourglass_j, r.hourglass_j),
        ("contact", a.contact_j, r.contact_j),
        ("boundary work", a.boundary_work_j, r.boundary_work_j),
    ] {
        assert!(relative(x, y, a.initial_j) < TOLERANCE, "{name} energy {x} J against {y} J");
    }
}
