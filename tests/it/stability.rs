//! The hard cases of issue 6 (numerical stability), as fast variants of the full-size scenes in
//! campaigns/hard/: the same file with a 10 mm lattice, a 200 x 200 mm block and a short end
//! time, a second or two each. Every case must end cleanly (end time or projectile exit) with a finite
//! state, a bounded energy error and no particle faster than a physical bound; the elastic block
//! thrown at a rigid wall must rebound whole. scripts/reproduce/hard-cases.sh runs the full-size scenes,
//! and with `--fast` these variants through the command line, for the tables of docs/STABILITY.md.

use crate::support::repo_path;
use heterosph::scene::Scene;
use heterosph::scene::file::SceneFile;
use heterosph::solver::tensor::{Vec3, dot, norm, sub};
use heterosph::solver::{RunSummary, SetupError, Simulation, StopReason};

/// The fast lattice: 10 mm, as the coarse paper-target test; the 25.4 mm projectile is 2.5 spacings across.
const SPACING: f64 = 0.01;

/// The energy gate on |ΔE| / E0 (docs/MODEL.md §6). The paper target and its heterogeneous variants close to
/// 0.03 % of E0 at worst (docs/RESULTS.md); hard cases may use more of the gate, since each deleted
/// particle and broken bond releases stored strain energy that the ledger does not book, and these
/// cases delete more. A run beyond 2 % is not stable, whatever else it does.
const ENERGY_GATE: f64 = 0.02;

/// The full-size hard-case scene `name`, coarsened: 10 mm lattice, lateral size `lateral` (m), `depth`
/// particles deep, simulated to `end_time` (s) with 50 history samples.
fn fast_variant(name: &str, lateral: f64, depth: usize, end_time: f64) -> Scene {
    let file = hard_scene_file(name);
    coarsen(file, name, [lateral, lateral, depth as f64 * SPACING], end_time)
}

fn hard_scene_file(name: &str) -> SceneFile {
    let path = repo_path(&format!("campaigns/hard/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn coarsen(mut file: SceneFile, name: &str, size: Vec3, end_time: f64) -> Scene {
    file.block.size_m = size;
    file.block.spacing_m = Some(SPACING);
    file.block.particles = None;
    file.numerics.end_time_s = end_time;
    file.numerics.output_interval_s = Some(end_time / 50.0);
    Scene::validate(file, name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// What a case measured, for the assertions and the printed row.
struct Outcome {
    summary: RunSummary,
    /// max |v| over the history samples (particles still in the body) and over every particle at the end.
    max_speed: f64,
    final_max_speed: f64,
    /// Every position and velocity finite at the end.
    finite: bool,
    /// Σ m before and after, summed in the same order.
    mass: (f64, f64),
    /// The projectile's final speed along its axis (m/s).
    final_axial_velocity: f64,
}

fn run(name: &str, scene: &Scene) -> Outcome {
    let setup = scene.setup();
    let mass_before: f64 = setup.body.mass.iter().sum();
    let mut sim = Simulation::new(setup).unwrap_or_else(|e| panic!("{name}: {e}"));
    let summary = sim.run();
    let speed = |v: &Vec3| dot(*v, *v).sqrt();
    let finite = sim.position().iter().chain(sim.velocity()).flatten().all(|c| c.is_finite());
    let final_axial_velocity = scene.projectile.map_or(0.0, |p| {
        let (s, c) = p.obliquity_rad.sin_cos();
        dot(sim.projectile().unwrap().velocity_m_s, [s, 0.0, -c])
    });
    Outcome {
        max_speed: summary.history.iter().map(|s| s.max_speed_m_s).fold(0.0, f64::max),
        final_max_speed: sim.velocity().iter().map(speed).fold(0.0, f64::max),
        finite,
        mass: (mass_before, sim.mass().iter().sum()),
        final_axial_velocity,
        summary,
    }
}

/// The checks of an impact case, each with its name: a clean stop, a finite state, the energy gate,
/// the mass unchanged, and no particle faster than a physical bound. Returns the ones that failed.
///
/// The speed bound, 2 v0 for every particle. The projectile is rigid and its contact a penalty
/// spring, so a particle struck by it leaves at most as from an elastic collision with an infinitely
/// heavy wall: at 2 V - u (normal components, V the nose's velocity, u the particle's before). Material
/// ahead of the nose moves with it (u along V) or rests, so |2 V - u| <= 2 v0; only ejecta moving back
/// against the nose could do better, and crater ejecta of concrete move at a small fraction of v0. The stress waves
/// the contact drives carry particle velocities below v0. A deleted particle flies free and touches
/// the nose and other particles; their contact is critically damped (restitution e^-2 = 0.135 for a
/// pair), so a struck particle leaves at most 1.135 times the striker's speed and a chain of such
/// collisions barely amplifies it: the same bound holds. Nothing else puts energy in: a faster
/// particle is numerical.
/// (The solver's own divergence bound, SPEED_BOUND_FACTOR (c_p + v0), is 12.8 km/s at 500 m/s, and
/// catches only blow-ups.)
fn failures(scene: &Scene, out: &Outcome) -> Vec<(&'static str, String)> {
    let s = &out.summary;
    let v0 = scene.projectile.unwrap().speed;
    let checks = [
        ("stop", matches!(s.stop_reason, StopReason::EndTime | StopReason::ProjectileExited), s.stop_reason.describe()),
        ("finite", out.finite, "non-finite position or velocity".into()),
        (
            "energy",
            s.max_relative_energy_error < ENERGY_GATE,
            format!("energy error {:.3e} of E0", s.max_relative_energy_error),
        ),
        // The masses are reference data: not one bit may change.
        ("mass", out.mass.0 == out.mass.1, format!("total mass {} -> {}", out.mass.0, out.mass.1)),
        ("body speed", out.max_speed < 2.0 * v0, format!("a particle in the body at {:.0} m/s", out.max_speed)),
        // Deleted particles fly free with the speed they had; they too must stay below the bound.
        ("free speed", out.final_max_speed < 2.0 * v0, format!("a particle ends at {:.0} m/s", out.final_max_speed)),
        // None of these blocks can stop the projectile or turn it round, and it cannot gain speed.
        (
            "projectile",
            out.final_axial_velocity > 0.0 && out.final_axial_velocity <= v0,
            format!("final axial velocity {:.1} m/s", out.final_axial_velocity),
        ),
    ];
    checks.into_iter().filter(|c| !c.1).map(|(name, _, detail)| (name, detail)).collect()
}

/// 120 us at 500 m/s: the tip is through a 50 mm block at 100 us, so the run covers entry, the
/// crushing under the nose and the rear breakout.
const END_500: f64 = 120e-6;

/// Runs the fast variant of `name` and asserts every check.
fn impact_case(name: &str, depth: usize, end_time: f64) {
    let scene = fast_variant(name, 0.2, depth, end_time);
    let out = run(name, &scene);
    let failed = failures(&scene, &out);
    assert!(failed.is_empty(), "{name}: {failed:?}");
}

#[test]
fn pores_20_percent_of_mass_factor_1e_3() {
    impact_case("pores-20pc", 5, END_500);
}

#[test]
fn mass_oscillation_amplitude_0_9() {
    impact_case("amplitude-0.9", 5, END_500);
}

#[test]
fn impact_at_1500_m_s() {
    // The tip is through the 50 mm block at 33 us; 60 us covers the breakout.
    impact_case("impact-1500", 5, 60e-6);
}

#[test]
fn thin_plate_three_particles_deep() {
    impact_case("thin-plate", 3, END_500);
}

#[test]
fn oblique_impact_at_30_degrees_with_an_offset_aim() {
    impact_case("oblique-30", 5, END_500);
}

/// Filed 2026-12-12 as a known failure: a front-face particle under the flat face, pressed 2.1 mm
/// (0.42 of its contact radius) into the penalty spring while the body held it, was deleted at step 11
/// and the spring's stored energy threw it off at 1009 m/s (1022 m/s after the bond-order mend), more
/// than 2 v0: deleted, it touched nothing but the nose. With particle contact (2026-12-15) it stays
/// pressed against the body behind it through a critically damped contact: fastest particle 817 m/s.
#[test]
fn flat_nosed_projectile() {
    impact_case("flat-nose", 5, END_500);
}

/// Filed 2026-12-12 with an 11.8 % energy error (gate 2 %): the fully damaged particles under the nose
/// were driven up the HJC dense branch (mu 0.17 -> 0.43, p 0.6 -> 11.6 GPa) and booked ~930 J each.
/// The cause was the solver's, not the EOS's: pass 1 (F, stress, P B) used the bond weights of the
/// step before, pass 2 the updated ones, so the internal energy and the force work differed by
/// P (ds/dt) each step (first order in dt); and a particle at D -> 1 kept its whole stress through the
/// gradient correction. Both mended (bonds before pass 1; a particle at D >= 0.99 fails): 3.7e-5 of E0.
#[test]
fn weak_concrete_20_mpa() {
    impact_case("weak-concrete-20mpa", 5, END_500);
}

#[test]
fn strong_concrete_140_mpa() {
    impact_case("strong-concrete-140mpa", 5, END_500);
}

#[test]
fn strong_concrete_with_the_papers_fracture_energy_is_refused_at_setup() {
    // 140 MPa with G_F = 83.25 J/m^2: the snap-back limit 2 E G_F / (5 f_t)^2 = 4.5 mm is below the
    // 10 mm crack band, so the softening could not dissipate G_F. The setup says so instead of running.
    let mut file = hard_scene_file("strong-concrete-140mpa");
    file.material.concrete.as_mut().unwrap().fracture_energy_j_m2 = 83.25;
    let scene = coarsen(file, "strong-concrete-83", [0.2, 0.2, 0.05], END_500);
    match Simulation::new(scene.setup()) {
        Err(e @ SetupError::CrackBandTooWide { width_m, limit_m, .. }) => {
            println!("strong concrete, G_F 83.25: {e}");
            assert!((width_m - SPACING).abs() < 1e-12, "crack band {width_m}");
            // 2 * 44.04e9 * 83.25 / (5 * 8.09e6)^2 = 4.49 mm; 1 % for the rounded constants above.
            assert!((limit_m - 4.49e-3).abs() < 0.01 * 4.49e-3, "limit {limit_m}");
        }
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => panic!("a crack band wider than the snap-back limit was accepted"),
    }
}

/// The tensile-instability check (after the colliding rubber rings of LAMMPS SMD's
/// `rubber_rings_3d` example, in the form this solver can pose): a free elastic block at 200 m/s into a rigid wall 1000 times its mass.
#[test]
fn elastic_block_rebounds_from_a_rigid_wall_without_numerical_fracture() {
    let name = "elastic-rebound";
    // 100 mm cube at 10 mm; 150 us: the contact lasts about 2 L / c_p = 53 us, then the block flies free.
    let scene = coarsen(hard_scene_file(name), name, [0.1, 0.1, 0.1], 150e-6);
    let lattice = scene.lattice;
    let v0 = scene.initial_velocity[2];
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let p0 = sim.momentum();
    let total_mass: f64 = sim.mass().iter().sum();
    // Face neighbours on the lattice: the pairs a numerical crack would open first.
    let n = lattice.len();
    let mut face_pairs = Vec::new();
    for i in 0..n {
        let c = lattice.cell(i);
        for a in 0..3 {
            if c[a] + 1 < lattice.counts[a] {
                let mut d = c;
                d[a] += 1;
                face_pairs.push((i, lattice.index(d)));
            }
        }
    }
    let half_diagonal = 0.5 * 3f64.sqrt() * lattice.counts[0] as f64 * SPACING;
    let (mut max_stretch, mut min_stretch, mut max_radius, mut max_error, mut max_speed) =
        (0.0f64, f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    let mut peak_force: f64 = 0.0;
    let mut steps = 0;
    while sim.time() < 150e-6 {
        sim.step().unwrap_or_else(|why| panic!("{name}: diverged: {why}"));
        steps += 1;
        peak_force = peak_force.max(norm(sim.projectile().unwrap().contact_force_n));
        if steps % 5 == 0 {
            let x = sim.position();
            for &(i, j) in &face_pairs {
                let r = norm(sub(x[j], x[i])) / SPACING;
                max_stretch = max_stretch.max(r);
                min_stretch = min_stretch.min(r);
            }
            let centre = centre_of_mass(&sim, total_mass);
            max_radius = max_radius.max(x.iter().map(|p| norm(sub(*p, centre))).fold(0.0, f64::max));
            max_error = max_error.max(sim.energy().relative_error());
            max_speed = max_speed.max(sim.velocity().iter().map(|v| norm(*v)).fold(0.0, f64::max));
        }
    }
    let velocity = centre_velocity(&sim, total_mass);
    let restitution = -velocity[2] / v0;
    let p = sim.momentum();
    assert!(peak_force > 0.0, "the block never reached the wall");
    // Elastic material has no damage: a deleted particle or a broken bond could only be numerical
    // (det F out of bounds, or a neighbourhood that collapsed).
    assert!(sim.active().iter().all(|&a| a), "particles deleted");
    assert_eq!(sim.broken_bonds(), 0);
    // The elastic tests' 0.5 % (viscosity off, only Verlet's O(dt^2) error and the booked hourglass
    // term); the rings' reference run drifts by 0.06 %.
    assert!(max_error < 5e-3, "energy error {max_error:e}");
    // The wall is rigid and the contact a conservative spring; the block's 6 face-pair strains are
    // those of the impact, v0 / c_p = 5 %, doubled at most where waves cross. A face pair beyond
    // 1.5 dx or below 0.5 dx is a crack or a collapse, not elasticity.
    assert!(max_stretch < 1.5 && min_stretch > 0.5, "face pairs between {min_stretch} and {max_stretch} dx");
    // Every particle stays within the block: 10 % over its half-diagonal allows the elastic strains.
    assert!(max_radius < 1.1 * half_diagonal, "a particle {max_radius} m from the centre of mass");
    // Rebound: the block moves away from the wall; e <= 1 by energy (plus the energy error), and
    // e >= 0.5 keeps at least a quarter of E0 in the flight of the block (the rest rings in it).
    assert!((0.5..=1.0 + max_error).contains(&restitution), "restitution {restitution}");
    // The speeds: none beyond twice v0 (an elastic collision with the wall gives at most 2 v0).
    assert!(max_speed < 2.0 * v0, "a particle at {max_speed} m/s");
    // The wall and the free block exchange momentum only through the contact, exactly antisymmetric:
    // round-off as in the contact tests.
    assert!(norm(sub(p, p0)) < 1e-12 * norm(p0), "momentum {p0:?} -> {p:?}");
}

fn centre_of_mass(sim: &Simulation, total_mass: f64) -> Vec3 {
    weighted_mean(sim.position(), sim.mass(), total_mass)
}

fn centre_velocity(sim: &Simulation, total_mass: f64) -> Vec3 {
    weighted_mean(sim.velocity(), sim.mass(), total_mass)
}

fn weighted_mean(values: &[Vec3], mass: &[f64], total_mass: f64) -> Vec3 {
    let mut sum = [0.0; 3];
    for (v, m) in values.iter().zip(mass) {
        for a in 0..3 {
            sum[a] += m * v[a] / total_mass;
        }
    }
    sum
}

#[test]
fn full_size_hard_scenes_validate() {
    let dir = repo_path("campaigns/hard");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            names.push(scene.name);
        }
    }
    names.sort();
    assert_eq!(names.len(), 9, "{names:?}");
}

/// A particle crushed past the det F bound is deleted with its last admissible stress and books: the
/// material law's answer at det F below 0.2 (1.3 TPa on this run) would book stress work that no force
/// does. The paper target at 10 mm with the Wendland C2 kernel crushes such particles under the nose
/// from 63 us (docs/STABILITY.md, solver problem 6; before the mend its balance was off by 13 % of E0
/// from that step on). That happens with `comminution = "debris"`; in the comminuted zone (the
/// default) the same particles are crushed (D_c = 1) and converted before det F reaches the bound, so
/// that run checks only that the books still close. The gate is the hard cases' (ENERGY_GATE).
#[test]
fn a_particle_crushed_past_the_det_f_bound_books_no_work_it_does_not_do() {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/paper-target.toml"))
        .unwrap()
        .replace("spacing_m = 0.005", "spacing_m = 0.01")
        .replace("end_time_s = 300e-6", "end_time_s = 66e-6")
        .replace("[numerics]", "[numerics]\nkernel = \"wendland_c2\"");
    for comminution in ["debris", "updated_lagrangian"] {
        let text = text.replace("[numerics]", &format!("[numerics]\ncomminution = \"{comminution}\""));
        let scene = Scene::parse(&text, std::path::Path::new("paper-target-wendland.toml")).unwrap();
        let mut sim = Simulation::new(scene.setup()).unwrap();
        let summary = sim.run();
        if comminution == "debris" {
            assert!(
                summary.deletions.det_f_low > 0,
                "the run must crush a particle past the bound: {:?}",
                summary.deletions
            );
        } else {
            let zone = summary.comminuted.expect("the default model forms a comminuted zone");
            assert!(zone.particles > 0, "the nose must crush particles into the zone: {zone:?}");
        }
        assert!(
            summary.max_relative_energy_error < ENERGY_GATE,
            "{comminution}: energy error {:.3e} of E0",
            summary.max_relative_energy_error
        );
    }
}
