//! Determinism: the same scene gives bit-identical states on 1 and 2 threads, and a golden hash pins
//! the result of a small run. Re-mint the hash only for a change meant to change results, and say so
//! in the commit message.

use crate::support::{PAPER_CONCRETE, randomise_weights, repo_path, scene};
use heterosph::run::with_threads;
use heterosph::scene::Scene;
use heterosph::solver::Simulation;

/// FNV-1a over the bit patterns of the state.
fn state_hash(sim: &Simulation) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for byte in v.to_bits().to_le_bytes() {
            hash ^= byte as u64;
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for x in sim.position().iter().chain(sim.velocity()) {
        x.iter().for_each(|&c| eat(c));
    }
    for s in sim.unrotated_stress() {
        s.0.iter().flatten().for_each(|&c| eat(c));
    }
    let e = sim.energy();
    for v in [e.kinetic_j, e.internal_j, e.viscous_j, e.hourglass_j, e.boundary_work_j] {
        eat(v);
    }
    hash
}

fn small_run(threads: usize) -> u64 {
    block_run([0.012, 0.01], 150, threads)
}

/// The elastic test block, `lateral` (m) across and 6 mm deep at 1 mm, with randomised weights and its
/// x faces fixed, falling at 5 m/s: the hash of its state after `steps` steps on `threads` threads.
fn block_run(lateral: [f64; 2], steps: usize, threads: usize) -> u64 {
    let [x, y] = lateral;
    let scene = scene(&format!(
        "{PAPER_CONCRETE}
        [block]
        size_m = [{x}, {y}, 0.006]
        spacing_m = 0.001
        [initial]
        velocity_m_s = [0.0, 0.0, -5.0]
        [[boundary]]
        faces = [\"x_min\", \"x_max\"]
        [numerics]
        end_time_s = 1e-5
        "
    ));
    let mut setup = scene.setup();
    randomise_weights(&mut setup, 0.3, 11);
    with_threads(Some(threads), || {
        let mut sim = Simulation::new(setup).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        state_hash(&sim)
    })
    .unwrap()
}

#[test]
fn one_and_two_threads_give_identical_states() {
    assert_eq!(small_run(1), small_run(2));
}

/// A block of several pair-force scatter blocks (5,400 particles, a span of two 900-particle layers
/// against blocks of 1,024: each block's pairs reach two blocks on), so that the phases and their
/// windows are what runs, on 1, 2 and 3 threads.
#[test]
fn a_body_of_several_scatter_blocks_is_identical_on_one_two_and_three_threads() {
    let run = |threads| block_run([0.03, 0.03], 20, threads);
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// Re-minted 2026-12-18 for the model of record of docs/MODEL.md: the viscosity on approaching pairs
/// with LAMMPS's rate limit and q1 0.06, q2 0, and the time step from the tangent and hourglass
/// stiffness.
#[test]
fn golden_hash_of_a_small_run() {
    assert_eq!(small_run(2), 5521261516908876380, "re-mint only on purpose");
}

/// The same for a body that takes the lanes of `solver::tiles` in both passes (the small run's is
/// too small for them), so that a change to their summation order shows.
#[test]
fn golden_hash_of_a_run_in_the_lanes() {
    // Re-minted with the small run's.
    assert_eq!(block_run([0.03, 0.03], 20, 2), 11871071717003887315, "re-mint only on purpose");
}

/// The paper target at 10 mm for 100 us: concrete, damage, bond breaking, the comminuted zone and the
/// contact of loose particles, the code paths the elastic run above does not reach.
fn impact_run(threads: usize) -> (u64, usize) {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("spacing_m = 0.005", "spacing_m = 0.01")
        .replace("end_time_s = 300e-6", "end_time_s = 100e-6");
    let scene = Scene::parse(&text, std::path::Path::new("paper-target-coarse.toml")).unwrap();
    with_threads(Some(threads), || {
        let mut sim = Simulation::new(scene.setup()).unwrap();
        let summary = sim.run();
        let comminuted = summary.comminuted.expect("this build counts the comminuted zone");
        assert!(summary.broken_bonds > 0, "no bond was cut: the crack faces' contact did not run");
        (state_hash(&sim), comminuted.particles)
    })
    .unwrap()
}

#[test]
fn a_fracturing_impact_is_identical_on_one_and_two_threads() {
    let (one, comminuted) = impact_run(1);
    // The comminuted zone must form, or its pairs were not exercised.
    assert!(comminuted > 10, "only {comminuted} particles comminuted");
    assert_eq!((one, comminuted), impact_run(2));
}
