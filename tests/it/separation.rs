//! The separation rules (`[numerics] separation`, PHYSICS.md §1.9) on a concrete bar pulled apart
//! at its ends: "stretch" cuts exactly the bonds whose stretch reached the crack band's failure
//! strain and fails no particle, "never" cuts none, "damage" cuts bonds and fails particles.

use crate::support::{PAPER_CONCRETE, scene};
use heterosph::solver::neighbours::NeighbourList;
use heterosph::solver::tensor::{dot, norm, sub};
use heterosph::solver::{Material, Simulation};
use std::collections::BTreeSet;

/// A 40 x 10 x 10 mm bar of the paper's concrete at 2 mm, its end layers pulled apart along x at
/// 2 m/s each; returns the simulation and the failure strain of its particles.
fn pulled_bar(separation: &str) -> (Simulation, f64) {
    let s = scene(&format!(
        "{PAPER_CONCRETE}
        [material.concrete]
        compressive_strength_pa = 43.1e6
        fracture_energy_j_m2 = 83.25
        [block]
        size_m = [0.04, 0.01, 0.01]
        spacing_m = 0.002
        [[boundary]]
        faces = [\"x_min\"]
        velocity_m_s = [-2.0, 0.0, 0.0]
        components = [\"x\"]
        [[boundary]]
        faces = [\"x_max\"]
        velocity_m_s = [2.0, 0.0, 0.0]
        components = [\"x\"]
        [numerics]
        end_time_s = 1e-3
        separation = \"{separation}\"
        "
    ));
    let Material::Concrete(concrete) = s.material else { panic!("not concrete") };
    let sim = Simulation::new(s.setup()).unwrap();
    // Every particle has the same volume, so the same crack band and failure strain.
    let failure_strain = concrete.failure_strain(sim.volume()[0].cbrt());
    (sim, failure_strain)
}

#[test]
fn stretch_cuts_exactly_the_bonds_stretched_to_the_failure_strain() {
    let (mut sim, failure_strain) = pulled_bar("stretch");
    let reference = sim.reference_position().to_vec();
    let neighbours = NeighbourList::build(&reference, sim.discretisation().support_m);
    // Directed pairs whose stretch has ever reached the failure strain, tested as the rule does
    // (squared lengths), so that the comparison is exact.
    let mut stretched = BTreeSet::new();
    let mut first_cut = None;
    for step in 0..10_000 {
        sim.step().unwrap();
        let x = sim.position();
        for i in 0..reference.len() {
            for &j in neighbours.of(i) {
                let j = j as usize;
                let longest = norm(sub(reference[j], reference[i])) * (1.0 + failure_strain);
                let dx = sub(x[j], x[i]);
                if dot(dx, dx) >= longest * longest {
                    stretched.insert((i, j));
                }
            }
        }
        // Cut: the stretched pairs, and every bond of a particle deleted as debris.
        let active = sim.active();
        let of_deleted = (0..reference.len())
            .flat_map(|i| neighbours.of(i).iter().map(move |&j| (i, j as usize)))
            .filter(|&(i, j)| !(stretched.contains(&(i, j)) || active[i] && active[j]))
            .count();
        assert_eq!(sim.broken_bonds(), stretched.len() + of_deleted, "step {step}: cut against stretched bonds");
        if first_cut.is_none() && !stretched.is_empty() {
            first_cut = Some(step);
        }
        if first_cut.is_some_and(|f| step > f + 300) {
            break;
        }
    }
    let first_cut = first_cut.expect("the bar must part within 10 000 steps");
    println!("failure strain {failure_strain:.4}; first cut at step {first_cut}; {} bonds cut", sim.broken_bonds());
    // Damage alone fails no particle; a particle goes only once cut off on several sides.
    let lost = sim.active().iter().filter(|&&a| !a).count();
    assert!(lost < sim.broken_bonds() / 10, "{lost} particles lost for {} cut bonds", sim.broken_bonds());
    // The crack crossed the bar: some particle ends up with every bond towards the far end cut.
    assert!(sim.broken_bonds() >= 2 * 25, "only {} bonds cut: the bar did not part", sim.broken_bonds());
}

#[test]
fn never_keeps_the_bonds_and_damage_cuts_them() {
    for (separation, cuts) in [("never", false), ("damage", true)] {
        let (mut sim, _) = pulled_bar(separation);
        for _ in 0..1500 {
            sim.step().unwrap();
        }
        let damaged = sim.damage().filter(|&d| d > 0.99).count();
        println!("{separation}: {} bonds cut, {damaged} particles at D > 0.99", sim.broken_bonds());
        assert!(damaged > 0, "{separation}: the bar must crack in 1500 steps");
        assert_eq!(sim.broken_bonds() > 0, cuts, "{separation}: {} bonds cut", sim.broken_bonds());
    }
}
