//! Verification of the comminuted zone through the whole step (docs/MODEL.md §3): the patch tests
//! of its kinematics and of the interface with the intact body, the conversion's conservation, and
//! the comminuted concrete's law through the SPH sums (compaction, the fractured surface, no tension).

use crate::scene::Scene;
use crate::solver::material::Material;
use crate::solver::simulation::Simulation;
use crate::solver::tensor::{Mat3, Vec3, norm, symmetric_eigen};
use crate::solver::{Concrete, Constraint, Setup};

/// Particles per edge of the test cubes at 5 mm, and the driven layers on each face: three, more
/// than the support of 2.4 spacings, so that every free particle has a full neighbourhood of free
/// and driven particles.
const EDGE: usize = 12;
const DRIVEN_LAYERS: usize = 3;

/// The held layers of the block at rest: four, so that also every partner of a free particle has
/// a full neighbourhood (the partners' corrections enter its force); the edge that leaves 6^3 free.
const HELD_LAYERS: usize = 4;
const HELD_EDGE: usize = 14;
const SPACING: f64 = 0.005;

/// The paper's elastic constants (Hušek et al. 2018, Tab. 1).
const ELASTIC: &str = "[material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n";

/// Hanchak's 48 MPa concrete as campaigns/scenes/hanchak1992-48mpa.toml has it (HJC 1993's
/// published set), without rate effects so that the surface is HJC's quasi-static one.
const CONCRETE: &str = "[material]\ndensity_kg_m3 = 2440.0\nbulk_modulus_pa = 16.0e9\nshear_modulus_pa = 14.86e9\n\
    [material.concrete]\ncompressive_strength_pa = 48.0e6\ntensile_strength_pa = 4.0e6\nfracture_energy_j_m2 = 90.0\n\
    hjc_a = 0.79\nhjc_b = 1.60\nhjc_n = 0.61\nhjc_c = 0.007\nhjc_s_max = 7.0\nhjc_d1 = 0.04\nhjc_d2 = 1.0\n\
    hjc_ef_min = 0.01\ncrush_pressure_pa = 16.0e6\nlock_pressure_pa = 0.80e9\nlock_compression = 0.10\n\
    hjc_k1_pa = 85.0e9\nhjc_k2_pa = -171.0e9\nhjc_k3_pa = 208.0e9\nrate_effects = false\n";

/// A cube of `edge` particles a side (a bar where `length` is longer) of the material `material`,
/// with `block` added to its [block] section.
fn scene(material: &str, counts: [usize; 3], block: &str) -> Scene {
    let size = counts.map(|c| c as f64 * SPACING);
    let text = format!(
        "[block]\nsize_m = [{}, {}, {}]\nspacing_m = {SPACING}\n{block}\n{material}[numerics]\nend_time_s = 1e-2\n",
        size[0], size[1], size[2]
    );
    Scene::parse(&text, std::path::Path::new("comminuted.toml")).unwrap()
}

/// Whether a lattice cell of `counts` is among the outer `layers`.
fn outer(c: [usize; 3], counts: [usize; 3], layers: usize) -> bool {
    (0..3).any(|a| c[a] < layers || c[a] >= counts[a] - layers)
}

fn driven(c: [usize; 3], counts: [usize; 3]) -> bool {
    outer(c, counts, DRIVEN_LAYERS)
}

/// Every particle given v = L (X - X_centre), the outer `layers` held to it; returns the setup and
/// the free particles.
fn driven_setup(s: &Scene, l: Mat3) -> (Setup, Vec<usize>) {
    held_setup(s, l, DRIVEN_LAYERS)
}

fn held_setup(s: &Scene, l: Mat3, layers: usize) -> (Setup, Vec<usize>) {
    let mut setup = s.setup();
    let counts = s.lattice.counts;
    let centre = counts.map(|c| 0.5 * c as f64 * SPACING);
    let mut free = Vec::new();
    for (i, x) in setup.body.position.clone().iter().enumerate() {
        let v = l.mul_vec([0, 1, 2].map(|a| x[a] - centre[a]));
        setup.body.velocity[i] = v;
        if outer(s.lattice.cell(i), counts, layers) {
            setup.body.constraints.push(Constraint { particle: i as u32, mask: [true; 3], velocity: v });
        } else {
            free.push(i);
        }
    }
    (setup, free)
}

/// Converts the particles `which` picks, as a separation rule would, and brings the step's state
/// (bonds, current mode, stresses' frames, forces) up to date without advancing time.
fn comminute(sim: &mut Simulation, which: impl Fn(usize) -> bool) {
    for i in 0..sim.mass.len() {
        if which(i) {
            sim.comminute(i);
        }
    }
    sim.detach_deleted();
    sim.refresh_current_mode(false);
    sim.compute_stress(0.0);
    sim.compute_forces(0.0);
}

/// Pressure (compression positive) and von Mises stress.
fn invariants(sigma: &Mat3) -> (f64, f64) {
    let s = sigma.deviator();
    (-sigma.trace() / 3.0, (1.5 * s.contract(&s)).sqrt())
}

#[test]
fn a_linear_velocity_field_gives_the_exact_velocity_gradient_on_a_jittered_comminuted_cloud() {
    let s = scene(ELASTIC, [EDGE; 3], "jitter_spacings = 0.25\njitter_seed = 7");
    let a = Mat3([[1.0, 2.0, -0.5], [0.3, -1.5, 0.7], [-0.2, 0.4, 0.9]]) * 100.0;
    let mut setup = s.setup();
    for (v, x) in setup.body.velocity.iter_mut().zip(&setup.body.position) {
        let ax = a.mul_vec(*x);
        *v = [ax[0] + 3.0, ax[1] - 1.0, ax[2] + 0.5];
    }
    let mut sim = Simulation::new(setup).unwrap();
    comminute(&mut sim, |_| true);
    let zone = &sim.comminuted;
    let mut checked = 0;
    for (k, &i) in zone.current().iter().enumerate() {
        let c = s.lattice.cell(i as usize);
        if driven(c, [EDGE; 3]) {
            continue;
        }
        // L = G C = A K K^-1: exact up to the round-off of the sums and the inverse.
        let error = (zone.velocity_gradient(k) - a).norm() / a.norm();
        assert!(error < 1e-10, "particle {i}: |L - A| / |A| = {error:e}");
        checked += 1;
    }
    assert_eq!(checked, (EDGE - 2 * DRIVEN_LAYERS).pow(3));
}

/// A 14^3 elastic cube held on its outer four layers, every particle under the uniform stress
/// sigma0, its half x < centre comminuted: the largest force on a free particle over the scale
/// sigma0 dx^2 of one particle's share, before and after the conversion.
fn prestressed_half_and_half() -> (Simulation, Vec<usize>, f64, f64, Mat3) {
    let s = scene(ELASTIC, [HELD_EDGE; 3], "");
    let (setup, free) = held_setup(&s, Mat3::ZERO, HELD_LAYERS);
    let mut sim = Simulation::new(setup).unwrap();
    let sigma0 = Mat3([[-50.0, 8.0, 0.0], [8.0, -30.0, -5.0], [0.0, -5.0, -40.0]]) * 1e6;
    for p in &mut sim.material_point {
        (p.stress, p.effective_stress) = (sigma0, sigma0);
    }
    sim.compute_stress(0.0);
    sim.compute_forces(0.0);
    let scale = sigma0.norm() * SPACING * SPACING;
    let worst = |sim: &Simulation| free.iter().map(|&i| norm(sim.force[i].total)).fold(0.0, f64::max) / scale;
    let before = worst(&sim);
    comminute(&mut sim, |i| s.lattice.cell(i)[0] < HELD_EDGE / 2);
    let after = worst(&sim);
    (sim, free, before, after, sigma0)
}

#[test]
fn a_uniform_stress_crosses_the_interface_and_a_half_comminuted_block_at_rest_stays_at_rest() {
    let (mut sim, free, before, after, sigma0) = prestressed_half_and_half();
    let comminuted = free.iter().filter(|&&i| sim.comminuted.is_member(i)).count();
    let border = free.iter().filter(|&&i| sim.comminuted.is_border(i)).count();
    assert!(comminuted == free.len() / 2 && border > 0, "{comminuted} comminuted, {border} border");
    // The intact lattice balances a uniform stress to round-off, and so does the interface: both
    // sides of every pair see full neighbourhoods, in the same kernel and weights.
    assert!(before < 1e-12, "intact: largest force {before:e} of sigma0 dx^2");
    assert!(after < 1e-12, "half comminuted: largest force {after:e} of sigma0 dx^2");
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let fastest = free.iter().map(|&i| norm(sim.velocity[i])).fold(0.0, f64::max);
    let off = free.iter().map(|&i| (sim.cauchy_stress(i) - sigma0).norm() / sigma0.norm()).fold(0.0, f64::max);
    println!("after 100 steps: fastest free particle {fastest:e} m/s, stress off by {off:e}");
    // Round-off forces of 1e-12 sigma0 dx^2 move a particle of 2.8e-4 kg by 1e-11 m/s in 100 steps.
    assert!(fastest < 1e-9, "the block at rest moves: {fastest:e} m/s");
    assert!(off < 1e-9, "the uniform stress changed by {off:e}");
}

#[test]
fn a_homogeneous_deformation_gives_the_same_stress_on_both_sides_of_the_interface() {
    // Triaxial compression with shear, symmetric, so that the motion x = (I + L t) X has no spin and
    // the hypoelastic stress is exact in closed form: d = L (I + L t)^-1 and sigma = K tr(e) I
    // + 2 G dev(e), e = ln(I + L t) (L and I + L t commute).
    let l = Mat3([[30.0, 20.0, 0.0], [20.0, 30.0, 0.0], [0.0, 0.0, -100.0]]);
    let s = scene(ELASTIC, [EDGE; 3], "");
    let (setup, free) = driven_setup(&s, l);
    let mut sim = Simulation::new(setup).unwrap();
    comminute(&mut sim, |i| s.lattice.cell(i)[0] < EDGE / 2);
    while sim.time() < 1e-5 {
        sim.step().unwrap();
    }
    let stretch = Mat3::IDENTITY + l * sim.time();
    let (values, vectors) = symmetric_eigen(&stretch);
    let mut log = Mat3::ZERO;
    for (k, lambda) in values.iter().enumerate() {
        let n: Vec3 = [vectors.0[0][k], vectors.0[1][k], vectors.0[2][k]];
        log += Mat3::outer(n, n) * lambda.ln();
    }
    let Material::LinearElastic(e) = sim.material else { unreachable!() };
    let exact = Mat3::diagonal(e.bulk_modulus * log.trace()) + log.deviator() * (2.0 * e.shear_modulus);
    let (mut worst_intact, mut worst_comminuted) = (0.0f64, 0.0f64);
    for &i in &free {
        let off = (sim.cauchy_stress(i) - exact).norm() / exact.norm();
        if sim.comminuted.is_member(i) {
            worst_comminuted = worst_comminuted.max(off);
        } else {
            worst_intact = worst_intact.max(off);
        }
    }
    println!(
        "{} steps: stress off the exact {:.3e} intact, {:.3e} comminuted",
        sim.steps(),
        worst_intact,
        worst_comminuted
    );
    // 1 %: the bound on the stress that crosses the interface (measured: far inside it).
    assert!(worst_intact < 0.01 && worst_comminuted < 0.01, "{worst_intact:e} intact, {worst_comminuted:e} comminuted");
}

#[test]
fn a_conversion_conserves_mass_momentum_and_the_energy_books() {
    // Concrete under triaxial compression, yielded, then converted in its middle.
    let s = scene(CONCRETE, [EDGE; 3], "");
    let (setup, free) = driven_setup(&s, Mat3([[30.0, 0.0, 0.0], [0.0, 30.0, 0.0], [0.0, 0.0, -100.0]]) * 10.0);
    let mut sim = Simulation::new(setup).unwrap();
    while sim.time() < 2e-5 {
        sim.step().unwrap();
    }
    let chosen: Vec<usize> = free.iter().copied().filter(|&i| s.lattice.cell(i)[0] < EDGE / 2).collect();
    assert!(chosen.iter().all(|&i| sim.material_point(i).plastic_strain > 0.0), "the block has not yielded");
    let (mass, momentum, energy) = (sim.mass.iter().sum::<f64>(), sim.momentum(), sim.energy());
    let stresses: Vec<Mat3> = chosen.iter().map(|&i| sim.cauchy_stress(i)).collect();
    for &i in &chosen {
        sim.comminute(i);
    }
    let after = sim.energy();
    assert_eq!(sim.mass.iter().sum::<f64>(), mass);
    assert_eq!(sim.momentum(), momentum);
    assert_eq!((after.kinetic_j, after.internal_j), (energy.kinetic_j, energy.internal_j));
    let books = |e: &crate::solver::EnergyLedger| {
        let p = e.partition;
        p.strain_j + p.plastic_j + p.compaction_j + p.fracture_j
    };
    let drift = (books(&after) - books(&energy)).abs() / books(&energy);
    println!(
        "books {:.6e} -> {:.6e} J (strain {:.4e} -> {:.4e} J)",
        books(&energy),
        books(&after),
        energy.partition.strain_j,
        after.partition.strain_j
    );
    assert!(drift < 1e-12, "the books moved by {drift:e}");
    for (&i, before) in chosen.iter().zip(&stresses) {
        assert!((sim.cauchy_stress(i) - *before).norm() <= 1e-12 * before.norm(), "particle {i} changed its stress");
    }
}

/// A comminuted cube of Hanchak's concrete driven homogeneously at `l` (1/s) until `until(sim)`.
/// Returns the simulation and its free particles.
fn comminuted_cube(l: Mat3) -> (Simulation, Vec<usize>) {
    let s = scene(CONCRETE, [EDGE; 3], "");
    let (setup, free) = driven_setup(&s, l);
    let mut sim = Simulation::new(setup).unwrap();
    comminute(&mut sim, |_| true);
    (sim, free)
}

/// Reverses the driven motion: every velocity and every prescribed one turned round.
fn reverse(sim: &mut Simulation) {
    for v in sim.velocity.iter_mut().chain(sim.velocity_estimate.iter_mut()) {
        *v = v.map(|c| -c);
    }
    for c in &mut sim.constraints {
        c.velocity = c.velocity.map(|v| -v);
    }
}

fn concrete(sim: &Simulation) -> Concrete {
    let Material::Concrete(c) = sim.material else { unreachable!("the scene is concrete") };
    c
}

#[test]
fn uniaxial_strain_compacts_comminuted_concrete_along_the_hjc_eos_and_unloads_on_its_line() {
    // Uniaxial strain at 300 / s, to past HJC's lock point (mu 0.1106 for mu_lock 0.10, P_lock
    // 0.8 GPa) and back by 0.4 % of volume.
    let rate = 300.0;
    let (mut sim, free) = comminuted_cube(Mat3([[0.0; 3], [0.0; 3], [0.0, 0.0, -rate]]));
    let c = concrete(&sim);
    let mu_of = |t: f64| 1.0 / (1.0 - rate * t) - 1.0;
    let worst_off = |sim: &Simulation, expected: f64| {
        free.iter().map(|&i| (invariants(&sim.cauchy_stress(i)).0 / expected - 1.0).abs()).fold(0.0, f64::max)
    };
    let (mut loading_off, mut samples) = (0.0f64, 0);
    let mut next = 0.01;
    while mu_of(sim.time()) < 1.01 * c.dense_compression() {
        sim.step().unwrap();
        let mu = mu_of(sim.time());
        if mu >= next {
            loading_off = loading_off.max(worst_off(&sim, c.loading_pressure(mu)));
            samples += 1;
            next += 0.01;
        }
    }
    let mu_max = mu_of(sim.time());
    let lock = worst_off(&sim, c.loading_pressure(mu_max));
    let pressure = invariants(&sim.cauchy_stress(free[0])).0;
    reverse(&mut sim);
    let turned = sim.time();
    // Back at the same rate: J = 1 - rate t_turn + rate (t - t_turn).
    let mu_back = |t: f64| 1.0 / (1.0 - rate * turned + rate * (t - turned)) - 1.0;
    while mu_back(sim.time()) > mu_max - 0.004 {
        sim.step().unwrap();
    }
    let mu = mu_back(sim.time());
    let unloading = worst_off(&sim, c.pressure(mu, mu_max));
    let worst_j =
        free.iter().map(|&i| (sim.material_point(i).log_volume.exp() * (1.0 + mu) - 1.0).abs()).fold(0.0, f64::max);
    println!(
        "{samples} samples to mu {mu_max:.4} (P {:.1} MPa, HJC {:.1} MPa): worst {loading_off:.2e} loading, {lock:.2e} at the \
         lock, {unloading:.2e} unloading to mu {mu:.4}; J off the driven one by {worst_j:.1e}; {} steps",
        pressure / 1e6,
        c.loading_pressure(mu_max) / 1e6,
        sim.steps()
    );
    assert!(samples >= 10, "{samples} samples");
    // The pair sums give every free particle the driven volume (the kinematics' patch test).
    assert!(worst_j < 1e-3, "J off the driven one by {worst_j:e}");
    // 5 %: the bound, on the pressure the pair forces carry.
    assert!(loading_off < 0.05 && lock < 0.05, "off the loading curve by {loading_off:e}, {lock:e} at the lock");
    assert!(unloading < 0.05, "off the unloading line by {unloading:e}");
    // The comminuted law's books are the stress power less the change of the stored energy.
    let e = sim.energy();
    let residual = e.partition.material_residual_j(e.internal_j);
    assert!(residual.abs() < 1e-9 * e.internal_j, "books {residual:e} J off {:e} J", e.internal_j);
}

#[test]
fn triaxial_compression_brings_comminuted_concrete_to_hjcs_fractured_surface() {
    // Lateral expansion at 0.3 of the axial compression, until the mean pressure of the free
    // particles passes 200 MPa; there HJC's fractured surface is f_c B P*^N = 183.4 MPa for f_c
    // 48 MPa, B 1.6, N 0.61 (rate effects off).
    let rate = 300.0;
    let (mut sim, free) = comminuted_cube(Mat3([[0.3 * rate, 0.0, 0.0], [0.0, 0.3 * rate, 0.0], [0.0, 0.0, -rate]]));
    let mean_pressure =
        |sim: &Simulation| free.iter().map(|&i| invariants(&sim.cauchy_stress(i)).0).sum::<f64>() / free.len() as f64;
    while mean_pressure(&sim) < 200e6 {
        sim.step().unwrap();
    }
    let c = concrete(&sim);
    let surface = |p: f64| c.compressive_strength * c.b * (p / c.compressive_strength).powf(c.n);
    let mut worst = 0.0f64;
    for &i in &free {
        let (p, q) = invariants(&sim.cauchy_stress(i));
        worst = worst.max((q / surface(p) - 1.0).abs());
    }
    let p = mean_pressure(&sim);
    println!(
        "mean pressure {:.1} MPa after {} steps: surface {:.1} MPa; worst |q / surface - 1| {worst:.2e}",
        p / 1e6,
        sim.steps(),
        surface(p) / 1e6
    );
    assert!((183.0e6..186.0e6).contains(&surface(200e6)), "HJC's check value");
    // 5 %: the bound.
    assert!(worst < 0.05, "von Mises stress off the fractured surface by {worst:e}");
}

/// The largest axial force (N) the driven ends of a bar of Hanchak's concrete, 30 x 30 x 100 mm,
/// pulled apart at 100 / s for 20 us, exert on it; intact or comminuted from the start.
fn pulled_bar_force(comminuted: bool) -> f64 {
    let counts = [6, 6, 20];
    let s = scene(CONCRETE, counts, "");
    let mut setup = s.setup();
    let length = counts[2] as f64 * SPACING;
    let mut ends = Vec::new();
    for (i, x) in setup.body.position.clone().iter().enumerate() {
        let v = [0.0, 0.0, 100.0 * (x[2] - 0.5 * length)];
        setup.body.velocity[i] = v;
        let k = s.lattice.cell(i)[2];
        if k < DRIVEN_LAYERS || k >= counts[2] - DRIVEN_LAYERS {
            setup.body.constraints.push(Constraint { particle: i as u32, mask: [true; 3], velocity: v });
            if k >= counts[2] - DRIVEN_LAYERS {
                ends.push(i);
            }
        }
    }
    let mut sim = Simulation::new(setup).unwrap();
    if comminuted {
        comminute(&mut sim, |_| true);
    }
    let mut largest = 0.0f64;
    while sim.time() < 2e-5 {
        sim.step().unwrap();
        // What the bar pulls the upper end back with.
        largest = largest.max(-ends.iter().map(|&i| sim.force[i].total[2]).sum::<f64>());
    }
    largest
}

#[test]
fn a_comminuted_bar_pulled_apart_carries_no_tension() {
    let tensile_force = 4.0e6 * 0.03 * 0.03;
    let (intact, comminuted) = (pulled_bar_force(false), pulled_bar_force(true));
    println!(
        "largest pull: intact {:.3} f_t A, comminuted {:.2e} f_t A",
        intact / tensile_force,
        comminuted / tensile_force
    );
    // Control: the intact bar reaches its tensile strength (f_t A at the peak, the crack band's), so
    // the path does load it.
    assert!(intact > 0.8 * tensile_force, "the intact bar carried only {intact} N");
    // 1 % of f_t: the bound.
    assert!(comminuted < 0.01 * tensile_force, "the comminuted bar carried {comminuted} N");
}

#[test]
fn a_particle_past_the_det_f_bounds_is_converted_with_its_last_admissible_state() {
    // The prestressed block at rest, one free particle's det F put below the bound as pass 1 would
    // report it: it is converted (its cause counted), keeps the stress it had and its F, and the
    // interface it opens keeps the block at rest.
    let (mut sim, free, _, _, sigma0) = prestressed_half_and_half();
    let i = *free.iter().rev().find(|&&i| sim.comminuted.is_border(i)).expect("an intact free particle at the border");
    sim.det_f[i] = 0.15;
    assert!(sim.remove_unphysical_particles());
    assert!(sim.comminuted.is_member(i) && sim.comminuted.conversions.det_f_low == 1);
    assert_eq!(sim.deformation_gradient(i), Mat3::IDENTITY);
    assert!((sim.cauchy_stress(i) - sigma0).norm() < 1e-12 * sigma0.norm());
    sim.detach_deleted();
    sim.reassemble_current_mode();
    sim.compute_forces(0.0);
    let scale = sigma0.norm() * SPACING * SPACING;
    let worst = free.iter().map(|&j| norm(sim.force[j].total)).fold(0.0, f64::max) / scale;
    assert!(worst < 1e-12, "largest force {worst:e} of sigma0 dx^2 after the conversion");
}
