//! Mirror planes (docs/MODEL.md §8) against the whole body they stand for: a wave reflected by a
//! plane as by the other half of the bar, the rod's momentum against the whole body's, a small
//! impact that the quarter and the full block give alike, and the scenes that cannot be mirrored.

use crate::support::{PAPER_CONCRETE, repo_path};
use heterosph::scene::{Scene, SceneError};
use heterosph::solver::Simulation;
use heterosph::solver::tensor::{Vec3, norm, sub};

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, std::path::Path::new("mirrored.toml"))
}

/// A laterally confined elastic bar at 1 mm, 4 x 4 particles across, from x = `from` for `length`
/// metres, with the boundary sets `pistons` and `[block]` lines `block`.
fn bar(from: f64, length: f64, pistons: &str, block: &str) -> Scene {
    parse(&format!(
        "[block]\nsize_m = [{length}, 0.004, 0.004]\nspacing_m = 0.001\norigin_m = [{from}, 0.0, 0.0]\n{block}\n\
         {PAPER_CONCRETE}\n{pistons}\n\
         [[boundary]]\nname = \"lateral confinement\"\nfaces = [\"y_min\", \"y_max\", \"z_min\", \"z_max\"]\n\
         layers = 2\ncomponents = [\"y\", \"z\"]\n\
         [numerics]\nend_time_s = 40e-6\nreference_update = 0.0\n"
    ))
    .unwrap_or_else(|e| panic!("{e}"))
}

fn piston(face: &str, speed: f64) -> String {
    format!("[[boundary]]\nfaces = [\"{face}\"]\nvelocity_m_s = [{speed}, 0.0, 0.0]\ncomponents = [\"x\"]\n")
}

#[test]
fn a_wave_reflected_by_a_symmetry_plane_is_the_one_the_other_half_of_the_bar_sends_back() {
    // The full bar is struck at both ends; its two waves meet at x = 0 and pass through each other,
    // which is a reflection from a rigid wall for each half. The half bar has that wall as a plane.
    let full = bar(-0.1, 0.2, &(piston("x_min", 1.0) + &piston("x_max", -1.0)), "");
    let half = bar(0.0, 0.1, &piston("x_max", -1.0), "symmetry_planes = [\"x\"]");
    let mut runs = [Simulation::new(full.setup()).unwrap(), Simulation::new(half.setup()).unwrap()];
    // 40 us: the waves reach the middle at 26.5 us (0.1 m at c_p = 3770 m/s) and come back 50 mm.
    for sim in &mut runs {
        while sim.time() < 40e-6 {
            sim.step().unwrap();
        }
    }
    let [full_sim, half_sim] = &runs;
    assert_eq!(full_sim.steps(), half_sim.steps());
    // Half particle (ix, iy, iz) is full particle (ix + 100, iy, iz).
    let (mut worst, mut largest) = (0.0f64, 0.0f64);
    for i in 0..half.lattice.len() {
        let c = half.lattice.cell(i);
        let j = full.lattice.index([c[0] + 100, c[1], c[2]]);
        // The same site, up to the round-off of the full bar's origin at -0.1 m.
        assert!(norm(sub(half_sim.reference_position()[i], full_sim.reference_position()[j])) < 1e-15);
        let u = |sim: &Simulation, k: usize| sub(sim.position()[k], sim.reference_position()[k]);
        worst = worst.max(norm(sub(u(half_sim, i), u(full_sim, j))));
        largest = largest.max(norm(u(full_sim, j)));
    }
    println!("{} steps: displacement differs by {worst:e} m of {largest:e} m", half_sim.steps());
    // The two sum each particle's pair terms in other orders (the ghosts follow the real particles
    // in the arrays), so they agree to round-off, 1e-16 a step, and not to the bit.
    assert!(largest > 1e-6, "the wave has not moved the bar: {largest:e} m");
    assert!(worst < 1e-10 * largest, "the half bar differs from the full by {worst:e} m of {largest:e} m");
}

/// The Hanchak scene (campaigns/scenes/hanchak1992-48mpa.toml) as a small free slab at 12.7 mm:
/// `wide` particles a side of the modelled block, 8 thick, the rod at 434 m/s, with `[block]` lines
/// `block`. Free, for the momentum: a held edge takes momentum out of the body.
fn small_slab(wide: usize, block: &str) -> Scene {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/hanchak1992-48mpa.toml")).unwrap();
    assert!(text.contains("name = \"fixed edges\""));
    let dx = 0.178 / 14.0;
    let text = text
        .replace(
            "size_m = [0.6052, 0.6052, 0.178]\nspacing_m = 0.0089",
            &format!("size_m = [{}, {}, {}]\nspacing_m = {dx}\n{block}", wide as f64 * dx, wide as f64 * dx, 8.0 * dx),
        )
        .replace(
            "[[boundary]]\nname = \"fixed edges\"\nfaces = [\"x_min\", \"x_max\", \"y_min\", \"y_max\"]\nlayers = 1\n",
            "",
        )
        .replace("speed_m_s = 606.0", "speed_m_s = 434.0")
        .replace("stop = \"residual_velocity\"", "reference_update = 0.0");
    parse(&text).unwrap_or_else(|e| panic!("{e}"))
}

fn quarter_slab() -> Scene {
    small_slab(10, "symmetry_planes = [\"x\", \"y\"]")
}

/// The rod's velocity along z after `steps` steps, the largest change of the rod's and the whole
/// body's momentum together over them (kg m/s), the rod's momentum change along z, and the run.
fn strike(scene: &Scene, steps: usize) -> (f64, Vec3, f64, Simulation) {
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let p0 = sim.momentum();
    let rod0 = sim.projectile().unwrap().velocity_m_s;
    let mut drift = [0.0f64; 3];
    for _ in 0..steps {
        sim.step().unwrap();
        let p = sim.momentum();
        drift = [0, 1, 2].map(|a| drift[a].max((p[a] - p0[a]).abs()));
    }
    let rod = sim.projectile().unwrap().velocity_m_s;
    let mass = scene.projectile.unwrap().mass;
    (rod[2], drift, mass * (rod[2] - rod0[2]), sim)
}

#[test]
fn the_rod_loses_to_a_quarter_what_it_loses_to_the_full_slab_and_momentum_is_conserved() {
    let full = small_slab(20, "");
    let quarter = quarter_slab();
    assert_eq!(4 * quarter.lattice.len(), full.lattice.len());
    // 200 steps, 98 us: the nose is through the slab's front half, the crushed zone under it.
    let (v_full, _, loss_full, full_sim) = strike(&full, 200);
    let (v_quarter, drift, loss_quarter, quarter_sim) = strike(&quarter, 200);
    let comminuted = |sim: &Simulation| sim.comminuted_summary().particles;
    println!(
        "rod at {v_full:.9} m/s (full), {v_quarter:.9} m/s (quarter); momentum {loss_full:.6e} / \
         {loss_quarter:.6e} kg m/s lost; comminuted {} / {}; momentum drift {drift:?}",
        comminuted(&full_sim),
        comminuted(&quarter_sim)
    );
    // The rod flies in -z: the momentum it gives the slab is its gain in +z.
    assert!(loss_full > 1.0, "the rod has not struck: {loss_full} kg m/s");
    // The quarter's pairs are the full slab's, summed in another order: the same to round-off.
    assert!((v_quarter - v_full).abs() < 1e-9 * v_full.abs(), "{v_quarter} m/s against {v_full} m/s");
    assert_eq!(comminuted(&quarter_sim), comminuted(&full_sim));
    // What the rod loses the whole body gains: the pair forces across the planes cancel with their
    // mirrors, so momentum holds to round-off (1e-12 of the rod's loss), and the images cancel the
    // transverse components exactly.
    assert!(drift[2] < 1e-12 * loss_full.abs(), "axial momentum drifted by {:e} kg m/s", drift[2]);
    assert_eq!([drift[0], drift[1]], [0.0, 0.0]);
    let rod = quarter_sim.projectile().unwrap();
    assert_eq!([rod.velocity_m_s[0], rod.velocity_m_s[1]], [0.0, 0.0]);
}

#[test]
fn a_quarter_model_gives_the_same_bits_on_one_thread_and_on_two() {
    let scene = quarter_slab();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (v, _, _, sim) = strike(&scene, 120);
            (v.to_bits(), sim.energy().internal_j.to_bits(), sim.comminuted_summary().particles)
        })
    };
    assert_eq!(run(1), run(2));
}

/// The quarter Hanchak scene's text with each `from` replaced by its `to`, parsed: the error's message.
fn refused(lines: &[(&str, &str)]) -> String {
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/hanchak1992-48mpa-quarter.toml")).unwrap();
    let text = lines.iter().fold(text, |t, (from, to)| {
        assert!(t.contains(from), "the quarter scene has no {from:?}");
        t.replace(from, to)
    });
    match parse(&text) {
        Ok(_) => panic!("accepted: {lines:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_scene_that_is_not_its_own_mirror_image_is_refused_with_the_key_that_breaks_it() {
    let cases: &[(&[(&str, &str)], &str)] = &[
        (&[("symmetry_planes = [\"x\", \"y\"]", "symmetry_planes = [\"z\"]")], "[block] symmetry_planes"),
        (&[("symmetry_planes = [\"x\", \"y\"]", "symmetry_planes = [\"x\", \"x\"]")], "[block] symmetry_planes"),
        (&[("spacing_m =", "jitter_spacings = 0.1\nspacing_m =")], "[block] jitter_spacings"),
        (&[("spacing_m =", "lattice_angle_deg = 10.0\nspacing_m =")], "[block] lattice_angle_deg"),
        (&[("spacing_m =", "origin_m = [0.01, 0.0, 0.0]\nspacing_m =")], "[block] origin_m"),
        (&[("faces = [\"x_max\", \"y_max\"]", "faces = [\"x_min\", \"x_max\", \"y_max\"]")], "faces"),
        (&[("speed_m_s = 606.0", "speed_m_s = 606.0\naim_offset_m = [0.0, 0.01]")], "[projectile] aim_offset_m"),
        (&[("speed_m_s = 606.0", "speed_m_s = 606.0\nobliquity_deg = 10.0")], "[projectile] obliquity_deg"),
        (&[("reference_update = 0.0", "reference_update = 1.0")], "[numerics] reference_update"),
        (
            &[("[projectile]", "[heterogeneity]\nfield = \"random\"\namplitude = 0.2\nseed = 1\n\n[projectile]")],
            "[heterogeneity] field",
        ),
    ];
    for (lines, key) in cases {
        let message = refused(lines);
        println!("{message}");
        assert!(message.contains("hanchak") || message.contains("mirrored.toml"), "no file named: {message}");
        assert!(message.contains(key), "{lines:?}: the message does not name {key}: {message}");
    }
    // An oblique rod is refused across x = 0 but may turn within the plane y = 0 alone.
    let text = std::fs::read_to_string(repo_path("campaigns/scenes/hanchak1992-48mpa-quarter.toml")).unwrap();
    let text = text
        .replace("symmetry_planes = [\"x\", \"y\"]", "symmetry_planes = [\"y\"]")
        .replace("speed_m_s = 606.0", "speed_m_s = 606.0\nobliquity_deg = 10.0");
    assert!(parse(&text).is_ok());
}

#[test]
fn the_memory_estimate_counts_the_ghosts_the_setup_makes() {
    let scene = quarter_slab();
    let sim = Simulation::new(scene.setup()).unwrap();
    let (_, ghosts) = sim.symmetry();
    // Three layers a plane at kappa 1.2 (the band is 3.12 spacings): 3 x 10 x 8 each, 3 x 3 x 8 both.
    assert_eq!(ghosts, 2 * 3 * 10 * 8 + 3 * 3 * 8);
    assert_eq!(heterosph::run::memory::ghosts(&scene), ghosts);
    let estimate = heterosph::run::memory::estimate(&scene);
    assert_eq!(estimate.particles, scene.lattice.len() + ghosts);
}
