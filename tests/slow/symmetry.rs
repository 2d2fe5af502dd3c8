//! A quarter model of the Hanchak slab against the full slab (docs/MODEL.md §8): the same run at
//! 12.7 mm and 434 m/s on a quarter of the particles.

use crate::support::repo_path;
use heterosph::metrics::{self, Metrics};
use heterosph::scene::Scene;
use heterosph::solver::{RunSummary, Simulation};

/// The full slab at 12.7 mm (campaigns/validation/hanchak1992.toml's), or the quarter of
/// campaigns/scenes/hanchak1992-48mpa-quarter.toml at that spacing, at 434 m/s. Both keep their
/// first reference configuration, as a quarter model must (its update fires on neither).
fn hanchak(quarter: bool) -> (Scene, RunSummary, Metrics) {
    let dx = 0.178 / 14.0;
    let (file, wide, from) = if quarter {
        ("hanchak1992-48mpa-quarter.toml", 24.0, "size_m = [0.3026, 0.3026, 0.178]")
    } else {
        ("hanchak1992-48mpa.toml", 48.0, "size_m = [0.6052, 0.6052, 0.178]")
    };
    let text = std::fs::read_to_string(repo_path(&format!("campaigns/scenes/{file}"))).unwrap();
    assert!(text.contains(from) && text.contains("spacing_m = 0.0089") && text.contains("speed_m_s = 606.0"));
    let mut text = text
        .replace(from, &format!("size_m = [{}, {}, 0.178]", wide * dx, wide * dx))
        .replace("spacing_m = 0.0089", &format!("spacing_m = {dx}"))
        .replace("speed_m_s = 606.0", "speed_m_s = 434.0")
        .replace("end_time_s = 3e-3", "end_time_s = 1.6e-3");
    if !quarter {
        text = text.replace("stop = \"residual_velocity\"", "stop = \"residual_velocity\"\nreference_update = 0.0");
    }
    let scene = Scene::parse(&text, &repo_path(&format!("campaigns/scenes/{file}"))).unwrap();
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let summary = sim.run();
    let metrics = metrics::evaluate(&scene, &sim, &summary);
    (scene, summary, metrics)
}

#[test]
fn a_quarter_of_the_hanchak_slab_perforates_as_the_whole_slab_does() {
    let (full_scene, full, full_m) = hanchak(false);
    let (quarter_scene, quarter, quarter_m) = hanchak(true);
    assert_eq!(4 * quarter_scene.lattice.len(), full_scene.lattice.len());
    let symmetry = quarter.symmetry.as_ref().expect("the quarter's summary names its planes");
    assert_eq!((symmetry.planes.clone(), symmetry.multiplicity), (vec!["x".to_string(), "y".to_string()], 4));
    assert_eq!(symmetry.unmirrored_particles, 0, "matter came within the band without an image");
    let v = |m: &Metrics| m.projectile.unwrap().residual_velocity_m_s;
    let (v_full, v_quarter) = (v(&full_m), v(&quarter_m));
    println!(
        "V_r {v_full:.6} / {v_quarter:.6} m/s; {} / {} steps; {:.1} / {:.1} s",
        full.steps, quarter.steps, full.wall_time_s, quarter.wall_time_s
    );
    // The bounds. The two agree far inside them up to the moment either run stops (both to
    // 1e-12 at equal times, 2026-12-25); the stop rule sees each run's last touch of loose debris,
    // which round-off places a few steps apart (the full slab's transverse forces are round-off,
    // the quarter's exactly zero), and the late debris differs that much.
    assert!((v_quarter - v_full).abs() < 0.01 * v_full, "V_r {v_quarter} m/s against {v_full} m/s");
    let loss = |s: &RunSummary| s.history[0].energy.projectile_kinetic_j - s.energy.projectile_kinetic_j;
    let terms = |s: &RunSummary| {
        let (e, p) = (&s.energy, &s.energy.partition);
        [
            ("strain", p.strain_j),
            ("plastic", p.plastic_j),
            ("compaction", p.compaction_j),
            ("fracture", p.fracture_j),
            ("kinetic", e.kinetic_j),
            ("fragment kinetic", p.fragment_kinetic_j),
            ("viscous", e.viscous_j),
            ("hourglass", e.hourglass_j),
            ("rod contact", p.rod_spring_j + p.rod_friction_j),
            ("particle contact", p.particle_spring_j + p.particle_damping_j + p.particle_friction_j),
        ]
    };
    for ((name, a), (_, b)) in terms(&full).into_iter().zip(terms(&quarter)) {
        let off = (a - b).abs() / loss(&full);
        println!("{name}: {a:.4e} / {b:.4e} J, {:.3} % of the rod's loss", 100.0 * off);
        assert!(off < 0.02, "{name}: {a} J against {b} J, {:.2} % of the rod's loss", 100.0 * off);
    }
    let (d_full, d_quarter) = (&full_m.damage, &quarter_m.damage);
    for (name, a, b) in [
        ("crater area", d_full.front_crater_area_m2, d_quarter.front_crater_area_m2),
        ("damaged fraction", d_full.damaged_fraction_1, d_quarter.damaged_fraction_1),
    ] {
        println!("{name}: {a:.5} / {b:.5}");
        assert!((a - b).abs() < 0.05 * a, "{name}: {b} against the full slab's {a}");
    }
    // The whole body's fields: the quarter's damage unfolded onto the full lattice.
    assert_eq!(quarter_m.lattice_counts, full_m.lattice_counts);
}
