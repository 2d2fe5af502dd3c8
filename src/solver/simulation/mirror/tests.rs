//! Verification of the mirror planes' ghosts through the whole step (docs/MODEL.md §8): a uniform
//! stress beside the planes is balanced as inside the body, and a linear motion gives the exact
//! deformation and velocity gradients on the particles beside them.

use crate::scene::Scene;
use crate::solver::simulation::Simulation;
use crate::solver::tensor::{Mat3, norm};
use crate::solver::{Constraint, Setup};

const SPACING: f64 = 0.005;
const ELASTIC: &str = "[material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n";

/// Held layers on the faces that are not planes: four, so that every partner of a free particle
/// has a full neighbourhood too (the partners' corrections enter its force).
const HELD_LAYERS: usize = 4;

/// An elastic block of `counts` particles at 5 mm on the positive sides of the planes `planes`
/// (a TOML list, or "[]" for none).
fn block(counts: [usize; 3], planes: &str) -> Scene {
    let size = counts.map(|c| c as f64 * SPACING);
    let text = format!(
        "[block]\nsize_m = [{}, {}, {}]\nspacing_m = {SPACING}\nsymmetry_planes = {planes}\n{ELASTIC}\
         [numerics]\nend_time_s = 1e-2\nreference_update = 0.0\n",
        size[0], size[1], size[2]
    );
    Scene::parse(&text, std::path::Path::new("mirrored.toml")).unwrap()
}

/// Every particle given v = L X, those within HELD_LAYERS of a face held to it, but for the min
/// faces of the axes `open`; the setup and the free particles.
fn held(s: &Scene, l: Mat3, open: [bool; 3]) -> (Setup, Vec<usize>) {
    let mut setup = s.setup();
    let counts = s.lattice.counts;
    let mut free = Vec::new();
    for (i, x) in setup.body.position.clone().iter().enumerate() {
        let c = s.lattice.cell(i);
        let v = l.mul_vec(*x);
        setup.body.velocity[i] = v;
        let near_face = (0..3).any(|a| (!open[a] && c[a] < HELD_LAYERS) || c[a] + HELD_LAYERS >= counts[a]);
        if near_face {
            setup.body.constraints.push(Constraint { particle: i as u32, mask: [true; 3], velocity: v });
        } else {
            free.push(i);
        }
    }
    (setup, free)
}

/// The largest force on a free particle of a block under the uniform stress sigma0, over the scale
/// sigma0 dx^2 of one particle's share, and the simulation; the min faces along x and y are free.
fn uniformly_stressed(planes: &str, sigma0: Mat3) -> (Simulation, Vec<usize>, f64) {
    let s = block([10, 10, 12], planes);
    let (setup, free) = held(&s, Mat3::ZERO, [true, true, false]);
    let mut sim = Simulation::new(setup).unwrap();
    for p in &mut sim.material_point[..sim.ghosts.real] {
        (p.stress, p.effective_stress) = (sigma0, sigma0);
    }
    sim.compute_stress(0.0);
    sim.compute_forces(0.0);
    let scale = sigma0.norm() * SPACING * SPACING;
    let worst = free.iter().map(|&i| norm(sim.force[i].total)).fold(0.0, f64::max) / scale;
    (sim, free, worst)
}

#[test]
fn a_uniformly_stressed_block_beside_two_planes_is_balanced_and_stays_at_rest() {
    // A stress the two mirrors leave as it is (M sigma M = sigma): no shear across a plane.
    let sigma0 = Mat3([[-50.0, 0.0, 0.0], [0.0, -30.0, 0.0], [0.0, 0.0, -40.0]]) * 1e6;
    let (mut sim, free, worst) = uniformly_stressed("[\"x\", \"y\"]", sigma0);
    let (symmetry, ghosts) = sim.symmetry();
    assert_eq!(symmetry.multiplicity(), 4);
    assert!(ghosts > 0);
    // The ghosts give the particles beside the planes the neighbourhood of the interior: a uniform
    // stress is balanced to round-off, as inside an intact lattice.
    assert!(worst < 1e-12, "beside the planes: largest force {worst:e} of sigma0 dx^2");
    // Control: the same block without planes has free faces there, and its faces carry the stress.
    let (_, _, unmirrored) = uniformly_stressed("[]", sigma0);
    assert!(unmirrored > 0.1, "without the planes: largest force {unmirrored:e} of sigma0 dx^2");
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
fn a_linear_motion_gives_the_exact_gradients_beside_a_plane_in_both_modes() {
    // Velocity gradients the mirror x = 0 leaves as they are: no component that mixes x with y or z.
    let l = Mat3([[30.0, 0.0, 0.0], [0.0, -20.0, 15.0], [0.0, 10.0, -40.0]]);
    let s = block([8, 10, 10], "[\"x\"]");
    let (setup, free) = held(&s, l, [true, false, false]);
    let mut sim = Simulation::new(setup).unwrap();
    sim.step().unwrap();
    let dt = sim.time();
    // x = X + dt L X after the one drift: F = I + dt L, exact to the round-off of the sums.
    let exact = Mat3::IDENTITY + l * dt;
    let beside: Vec<usize> = free.iter().copied().filter(|&i| s.lattice.cell(i)[0] < 2).collect();
    assert!(!beside.is_empty());
    for &i in &beside {
        let off = (sim.deformation_gradient(i) - exact).norm() / (l * dt).norm();
        assert!(off < 1e-9, "particle {i} beside the plane: |F - (I + dt L)| / |dt L| = {off:e}");
    }
    // Every particle comminuted: the current mode's corrected gradient over the real particles and
    // the ghosts is the velocity gradient in the current configuration, L (I + dt L)^-1.
    for i in 0..sim.ghosts.real {
        sim.comminute(i);
    }
    sim.detach_deleted();
    sim.refresh_current_mode(false);
    sim.compute_stress(0.0);
    let current = l.matmul(&exact.inverse().unwrap());
    let zone = &sim.comminuted;
    let mut checked = 0;
    for (k, &i) in zone.current().iter().enumerate() {
        if beside.contains(&(i as usize)) {
            let off = (zone.velocity_gradient(k) - current).norm() / l.norm();
            assert!(off < 1e-9, "comminuted particle {i} beside the plane: |L_h - L| / |L| = {off:e}");
            checked += 1;
        }
    }
    assert_eq!(checked, beside.len());
}
