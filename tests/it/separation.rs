//! The separation rules (`[numerics] separation`, docs/MODEL.md §3) on a concrete bar pulled apart
//! at its ends: "opening" parts it where its crack band has opened, "stretch" cuts exactly the bonds
//! whose stretch reached the crack band's failure strain, "never" cuts none; none fails a particle
//! by its damage.

use crate::support::{PAPER_CONCRETE, scene};
use heterosph::solver::neighbours::NeighbourList;
use heterosph::solver::tensor::{Vec3, dot, norm, sub};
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
    let failure_strain = concrete.failure_strain(sim.initial_volume()[0].cbrt());
    (sim, failure_strain)
}

/// The directed pairs whose stretch has ever reached the failure strain, tested as the rule does
/// (squared lengths, the logarithmic strain's stretch), so that the comparison is exact.
struct Stretched {
    reference: Vec<Vec3>,
    neighbours: NeighbourList,
    longest_stretch: f64,
    pairs: BTreeSet<(usize, usize)>,
}

impl Stretched {
    fn of(sim: &Simulation, failure_strain: f64) -> Stretched {
        let reference = sim.reference_position().to_vec();
        let neighbours = NeighbourList::build(&reference, sim.discretisation().support_m);
        Stretched { reference, neighbours, longest_stretch: failure_strain.exp(), pairs: BTreeSet::new() }
    }

    /// Adds the pairs stretched to the failure strain now.
    fn record(&mut self, sim: &Simulation) {
        let (x, x0) = (sim.position(), &self.reference);
        for i in 0..x0.len() {
            for &j in self.neighbours.of(i) {
                let j = j as usize;
                let longest = norm(sub(x0[j], x0[i])) * self.longest_stretch;
                let dx = sub(x[j], x[i]);
                if dot(dx, dx) >= longest * longest {
                    self.pairs.insert((i, j));
                }
            }
        }
    }

    fn len(&self) -> usize {
        self.pairs.len()
    }
}

#[test]
fn stretch_cuts_exactly_the_bonds_stretched_to_the_failure_strain() {
    let (mut sim, failure_strain) = pulled_bar("stretch");
    let mut stretched = Stretched::of(&sim, failure_strain);
    let mut first_cut = None;
    for step in 0..10_000 {
        sim.step().unwrap();
        stretched.record(&sim);
        // Cut: the stretched pairs, and every bond of a particle deleted as debris; the bonds of a
        // particle converted into the comminuted zone go with it and are not counted.
        let (active, member) = (sim.active(), sim.comminuted());
        let cut = (0..stretched.reference.len())
            .flat_map(|i| stretched.neighbours.of(i).iter().map(move |&j| (i, j as usize)))
            .filter(|&(i, j)| !(member[i] || member[j]))
            .filter(|&(i, j)| stretched.pairs.contains(&(i, j)) || !(active[i] && active[j]))
            .count();
        assert_eq!(sim.broken_bonds(), cut, "step {step}: cut against stretched bonds");
        if first_cut.is_none() && !stretched.pairs.is_empty() {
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
fn never_keeps_the_bonds_of_a_cracked_bar() {
    let (mut sim, _) = pulled_bar("never");
    for _ in 0..1500 {
        sim.step().unwrap();
    }
    let damaged = sim.damage().filter(|&d| d > 0.99).count();
    println!("never: {} bonds cut, {damaged} particles at D > 0.99", sim.broken_bonds());
    assert!(damaged > 0, "the bar must crack in 1500 steps");
    assert_eq!(sim.broken_bonds(), 0);
}

/// The bar pulled apart under the default rule: it parts where its crack band has opened, every cut
/// bond stretched past the failure strain, and a layer of particles that cracked through dissipates
/// G_F over the bar's section (the crack band's regularisation, through the SPH forces).
#[test]
fn opening_parts_a_pulled_bar_at_the_failure_strain_and_dissipates_the_fracture_energy() {
    let (mut sim, failure_strain) = pulled_bar("opening");
    let reference = sim.reference_position().to_vec();
    let mut stretched = Stretched::of(&sim, failure_strain);
    let mut first_cut = None;
    for step in 0..20_000 {
        sim.step().unwrap();
        stretched.record(&sim);
        // No particle is deleted here, so every cut bond is one the rule cut: each must have reached
        // the failure strain.
        assert!(sim.active().iter().all(|&a| a), "step {step}: a particle of the pulled bar was deleted");
        assert!(sim.broken_bonds() <= stretched.len(), "step {step}: a bond cut short of the failure strain");
        if first_cut.is_none() && sim.broken_bonds() > 0 {
            first_cut = Some(step);
        }
        if first_cut.is_some_and(|f| step > f + 2000) {
            break;
        }
    }
    let first_cut = first_cut.expect("the bar must part within 20 000 steps");
    // The fracture work of each particle layer across the bar (2 mm apart along x).
    let mut layers = [0.0f64; 20];
    for (i, x) in reference.iter().enumerate() {
        layers[(x[0] / 0.002) as usize] += sim.material_point(i).fracture_work * sim.initial_volume()[i];
    }
    let fracture_area = 83.25 * 0.01 * 0.01;
    let total = sim.energy().partition.fracture_j;
    println!(
        "first cut at step {first_cut}; {} bonds cut; fracture {total:.4e} J = {:.3} G_F A; by layer, in G_F A: {:?}",
        sim.broken_bonds(),
        total / fracture_area,
        layers.map(|w| (100.0 * w / fracture_area).round() / 100.0)
    );
    // It parted: at least every bond across one plane of the 5 x 5 section went (each particle next
    // to the plane has bonds to 9 or more across it).
    assert!(sim.broken_bonds() >= 2 * 25 * 9, "only {} bonds cut: the bar did not part", sim.broken_bonds());
    // 5 %: the crack band's bound (`concrete::crack_band_dissipates_the_fracture_energy_...`).
    let most = layers.iter().copied().fold(0.0, f64::max);
    assert!((most / fracture_area - 1.0).abs() < 0.05, "the cracked layer dissipated {most:e} J");
}
