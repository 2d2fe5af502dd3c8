//! Elastic dynamics against analytic answers: the laterally confined 1-D wave, energy conservation
//! without viscosity, and momentum conservation of a free body with random weights.

use crate::support::{PAPER_CONCRETE, random_velocities, randomise_weights, repo_path, scene};
use heterosph::scene::Scene;
use heterosph::solver::{Simulation, StopReason};

/// Layer-averaged sigma_xx (Pa) per lattice layer along x.
fn layer_stress(sim: &Simulation, scene: &Scene) -> Vec<f64> {
    let lattice = &scene.lattice;
    let mut sum = vec![0.0; lattice.counts[0]];
    for i in 0..lattice.len() {
        sum[lattice.cell(i)[0]] += sim.cauchy_stress(i).0[0][0];
    }
    let per_layer = (lattice.counts[1] * lattice.counts[2]) as f64;
    sum.iter().map(|s| s / per_layer).collect()
}

/// Where the compressive stress first falls below half the amplitude, scanning from the piston (m),
/// interpolated linearly between layer centres.
fn front_position(stress: &[f64], amplitude: f64, spacing: f64) -> f64 {
    let level = -0.5 * amplitude;
    let k = stress.iter().position(|&s| s > level).expect("the front is inside the bar");
    let t = (stress[k - 1] - level) / (stress[k - 1] - stress[k]);
    (k as f64 - 1.0 + t + 0.5) * spacing
}

#[test]
fn confined_wave_travels_at_the_p_wave_speed_with_the_acoustic_amplitude() {
    let scene = Scene::load(&repo_path("campaigns/scenes/confined-wave.toml")).unwrap();
    let m = scene.material.elastic();
    let c_p = ((m.bulk_modulus + 4.0 / 3.0 * m.shear_modulus) / m.density).sqrt();
    assert!((c_p - 3770.0).abs() < 1.0, "c_p = {c_p}");
    let v0 = 1.0;
    let amplitude = m.density * c_p * v0; // 8.32 MPa
    let spacing = scene.lattice.spacing;
    let mut sim = Simulation::new(scene.setup()).unwrap();
    let mut fronts = Vec::new();
    for t in [15e-6, 35e-6] {
        while sim.time() < t {
            sim.step().unwrap();
        }
        let stress = layer_stress(&sim, &scene);
        fronts.push((sim.time(), front_position(&stress, amplitude, spacing), stress));
    }
    let (t1, x1, _) = &fronts[0];
    let (t2, x2, stress) = &fronts[1];
    let speed = (x2 - x1) / (t2 - t1);
    println!("front speed {speed:.1} m/s (c_p {c_p:.1} m/s)");
    // 2 % (the bound): the consistent gradient has no long-wave dispersion; what remains is
    // the smearing of the front by the viscosity, which moves both fronts alike.
    assert!((speed - c_p).abs() < 0.02 * c_p, "front speed {speed} m/s vs c_p {c_p} m/s");
    // The plateau: 20 mm behind the front to 20 mm from the piston, clear of both transients.
    let (from, to) = ((0.02 / spacing) as usize, ((x2 - 0.02) / spacing) as usize);
    let plateau = -stress[from..to].iter().sum::<f64>() / (to - from) as f64;
    println!("plateau stress {plateau:.4e} Pa (rho c_p v0 {amplitude:.4e} Pa)");
    // 5 % (the bound) on the mean over the plateau; the viscous ringing behind the front is
    // a few % peak to peak and averages out.
    assert!((plateau - amplitude).abs() < 0.05 * amplitude, "plateau {plateau} Pa vs rho c v0 {amplitude} Pa");
}

fn vibrating_block(viscosity: bool) -> Scene {
    vibrating_block_with(viscosity, "")
}

/// The cantilever with more `[numerics]` lines.
fn vibrating_block_with(viscosity: bool, numerics: &str) -> Scene {
    let q = if viscosity { "" } else { "viscosity_q1 = 0.0\nviscosity_q2 = 0.0" };
    scene(&format!(
        "{PAPER_CONCRETE}
        [block]
        size_m = [0.03, 0.006, 0.008]
        spacing_m = 0.001
        [initial]
        velocity_m_s = [1.0, 0.5, -0.3]
        [[boundary]]
        faces = [\"x_min\"]
        [numerics]
        {q}
        {numerics}
        end_time_s = 1.3e-4
        output_interval_s = 2e-6
        "
    ))
}

#[test]
fn elastic_vibration_without_viscosity_conserves_energy() {
    let summary = vibration_without_viscosity(vibrating_block(false));
    let e0 = summary.energy.initial_j;
    println!("hourglass {:.3e} of E0", summary.energy.hourglass_j / e0);
    assert!(summary.energy.hourglass_j.abs() < 0.01 * e0, "hourglass took {} J", summary.energy.hourglass_j);
    // The default threshold is never reached by an elastic vibration: the run is total-Lagrangian.
    assert_eq!(summary.reference_updates, 0);
}

/// The same vibration with its reference configuration updated every few steps (a ten-thousandth of
/// a support, where the block's pairs move by a few thousandths of one), while it bends: the update
/// keeps the stress (turned with the particle) and moves the volumes with J, so it neither makes nor
/// takes energy. Without hourglass control: an update resets the springs' reference, and the energy
/// they held is lost to them (docs/MODEL.md §1), which would hide what the update itself does.
#[test]
fn elastic_vibration_conserves_energy_across_reference_updates() {
    let summary =
        vibration_without_viscosity(vibrating_block_with(false, "hourglass_alpha = 0.0\nreference_update = 1e-4"));
    // The test means something only if the reference really moved, many times over the run.
    assert!(summary.reference_updates > 100, "{} reference updates", summary.reference_updates);
}

fn vibration_without_viscosity(scene: Scene) -> heterosph::solver::RunSummary {
    // A cantilevered block set moving at t = 0: its kinetic energy turns into strain energy and back
    // through many wave reflections and bending.
    let summary = Simulation::new(scene.setup()).unwrap().run();
    assert_eq!(summary.stop_reason, StopReason::EndTime);
    assert!(summary.steps >= 2000, "{} steps", summary.steps);
    let e0 = summary.energy.initial_j;
    println!(
        "{} steps, {} reference updates, max energy error {:.3e}",
        summary.steps, summary.reference_updates, summary.max_relative_energy_error
    );
    let peak_internal = summary.history.iter().map(|s| s.energy.internal_j).fold(0.0, f64::max);
    // The test means something only if most of the energy really went through the strain.
    assert!(peak_internal > 0.3 * e0, "peak strain energy {peak_internal} J of {e0} J");
    // 0.5 % over >= 2000 steps (the bound); Verlet's error is bounded and O(dt^2), and
    // the hourglass term is booked, not hidden.
    assert!(summary.max_relative_energy_error < 5e-3, "energy error {:e}", summary.max_relative_energy_error);
    summary
}

#[test]
fn viscosity_only_dissipates() {
    let summary = Simulation::new(vibrating_block(true).setup()).unwrap().run();
    let viscous: Vec<f64> = summary.history.iter().map(|s| s.energy.viscous_j).collect();
    assert!(viscous.windows(2).all(|w| w[1] >= w[0] - 1e-12 * summary.energy.initial_j), "viscous energy decreased");
    assert!(*viscous.last().unwrap() > 0.0);
    // The ledger still closes with the dissipation booked.
    assert!(summary.max_relative_energy_error < 5e-3, "energy error {:e}", summary.max_relative_energy_error);
}

#[test]
fn free_body_with_random_weights_conserves_linear_momentum() {
    let scene = scene(&format!(
        "{PAPER_CONCRETE}
        [block]
        size_m = [0.008, 0.008, 0.008]
        spacing_m = 0.001
        [numerics]
        end_time_s = 1e-5
        "
    ));
    let mut setup = scene.setup();
    randomise_weights(&mut setup, 0.5, 3);
    random_velocities(&mut setup, 2.0, 4);
    let mut sim = Simulation::new(setup).unwrap();
    let p0 = sim.momentum();
    let scale: f64 =
        sim.mass().iter().zip(sim.velocity()).map(|(m, v)| m * v.iter().map(|c| c.abs()).sum::<f64>()).sum();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let p = sim.momentum();
    println!("momentum drift {:?} of scale {scale:e}", [0, 1, 2].map(|a| p[a] - p0[a]));
    for a in 0..3 {
        // Pair forces are exactly antisymmetric; what remains is the round-off of summing them in
        // different orders (~1e-16 per term over 300 steps and 512 particles), far below 1e-12.
        assert!((p[a] - p0[a]).abs() < 1e-12 * scale, "momentum {a}: {} -> {}", p0[a], p[a]);
    }
    assert!(sim.max_displacement() > 0.0);
}
