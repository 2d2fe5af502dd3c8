//! Determinism: the same scene gives bit-identical states on 1 and 2 threads, and a golden hash pins
//! the result of a small run. Re-mint the hash only for a change meant to change results, and say so
//! in the commit message.

use crate::support::{PAPER_CONCRETE, randomise_weights, scene};
use heterosph::run::with_threads;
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
    let scene = scene(&format!(
        "{PAPER_CONCRETE}
        [block]
        size_m = [0.012, 0.01, 0.006]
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
        for _ in 0..150 {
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

#[test]
fn golden_hash_of_a_small_run() {
    assert_eq!(small_run(2), 10625443085356535565, "re-mint only on purpose");
}
