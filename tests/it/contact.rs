//! The rigid projectile and its penalty contact: exact signed distances of the nose shapes, momentum
//! exchanged to round-off, and the Hertz impact of a sphere on an elastic block.

use crate::support::{PAPER_CONCRETE, scene};
use heterosph::scene::Scene;
use heterosph::solver::tensor::{Vec3, add, dot, norm, scale, sub};
use heterosph::solver::{Nose, ProjectileShape, Simulation};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const AXIS: Vec3 = [0.0, 0.0, -1.0];
const TIP: Vec3 = [0.01, -0.02, 0.03];

/// Distance in the meridian plane from (s, rho) to a densely sampled outline of the profile.
fn sampled_distance(shape: &ProjectileShape, s: f64, rho: f64, samples: usize) -> f64 {
    let ln = shape.nose_length();
    let mut outline = Vec::new();
    for k in 0..=samples {
        let t = k as f64 / samples as f64;
        outline.push([t * ln, shape.profile_radius(t * ln)]); // nose
        outline.push([ln + t * (shape.length - ln), shape.radius]); // shank
        outline.push([shape.length, t * shape.radius]); // rear face
        if matches!(shape.nose, Nose::Flat) {
            outline.push([0.0, t * shape.radius]);
        }
    }
    outline.iter().map(|q| ((s - q[0]).powi(2) + (rho - q[1]).powi(2)).sqrt()).fold(f64::INFINITY, f64::min)
}

#[test]
fn signed_distance_matches_a_sampled_outline_for_every_nose() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let radius = 0.0127;
    for nose in [Nose::Flat, Nose::Ogive { crh: 0.5 }, Nose::Ogive { crh: 3.0 }] {
        let shape = ProjectileShape { nose, radius, length: 0.1437 };
        for _ in 0..400 {
            // Points around the nose and the front of the shank, inside and outside.
            let s = -0.01 + 0.08 * rng.random::<f64>();
            let rho = 0.025 * rng.random::<f64>();
            let angle = std::f64::consts::TAU * rng.random::<f64>();
            let x = add(TIP, add(scale(-s, AXIS), [rho * angle.cos(), rho * angle.sin(), 0.0]));
            let surface = shape.surface_point(TIP, AXIS, x);
            let sampled = sampled_distance(&shape, s, rho, 20_000);
            // The outline is sampled every <= 7 um, which bounds the sampled distance's error.
            assert!((surface.distance.abs() - sampled).abs() < 1e-5, "{nose:?} at s={s}, rho={rho}");
            let inside = s >= 0.0 && rho <= shape.profile_radius(s);
            assert_eq!(surface.distance < 0.0, inside, "{nose:?} sign at s={s}, rho={rho}");
            // The normal is the gradient of the distance (central differences, 1e-7 m steps).
            if surface.distance.abs() > 1e-4 {
                let eps = 1e-7;
                let grad = [0, 1, 2].map(|a| {
                    let mut e = [0.0; 3];
                    e[a] = eps;
                    let plus = shape.surface_point(TIP, AXIS, add(x, e)).distance;
                    let minus = shape.surface_point(TIP, AXIS, sub(x, e)).distance;
                    (plus - minus) / (2.0 * eps)
                });
                assert!(norm(sub(grad, surface.normal)) < 1e-5, "{nose:?} normal at s={s}, rho={rho}");
            }
        }
    }
}

#[test]
fn on_the_axis_the_normal_is_the_axial_derivative_of_the_distance() {
    // Inside an ogive nose a point on the axis is equally near a whole ring of the surface: the
    // distance has a ridge there, with no preferred sideways direction. The force direction must be
    // the axis, weighted by the derivative of the distance along it (central differences).
    let shape = ProjectileShape { nose: Nose::Ogive { crh: 3.0 }, radius: 0.0127, length: 0.1437 };
    for depth in [-0.002, 0.001, 0.005, 0.02, 0.04] {
        let x = add(TIP, scale(-depth, AXIS));
        let surface = shape.surface_point(TIP, AXIS, x);
        assert!(
            surface.normal[0] == 0.0 && surface.normal[1] == 0.0,
            "sideways normal {:?} at s = {depth}",
            surface.normal
        );
        let eps = 1e-7;
        let along = |d: f64| shape.surface_point(TIP, AXIS, add(x, scale(d, AXIS))).distance;
        let derivative = (along(eps) - along(-eps)) / (2.0 * eps);
        let gradient = surface.gradient_weight * dot(surface.normal, AXIS);
        assert!((gradient - derivative).abs() < 1e-6, "s = {depth}: {gradient} against {derivative}");
        assert_eq!(surface.distance < 0.0, depth > 0.0);
    }
}

#[test]
fn hemisphere_distance_and_volume_are_exact() {
    let radius = 0.02;
    let shape = ProjectileShape { nose: Nose::Ogive { crh: 0.5 }, radius, length: radius };
    assert!((shape.nose_length() - radius).abs() < 1e-15);
    // The half ball: 2/3 pi R^3 (Simpson is exact on the quadratic r(s)^2).
    let volume = 2.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    assert!((shape.volume() - volume).abs() < 1e-12 * volume);
    let centre = sub(TIP, scale(radius, AXIS));
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let u = [rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, -rng.random::<f64>() - 0.2];
        let u = scale(1.0 / norm(u), u); // forward of the cap
        if dot(u, AXIS) < 0.5 {
            continue;
        }
        // Inside, at most 0.3 R deep: closer to the cap than to the flat rear face through the centre,
        // which is d (u . axis) >= 0.35 R away.
        let d = radius * (0.7 + 0.8 * rng.random::<f64>());
        let p = shape.surface_point(TIP, AXIS, add(centre, scale(d, u)));
        // Round-off on lengths of order R.
        assert!((p.distance - (d - radius)).abs() < 1e-14, "{} vs {}", p.distance, d - radius);
        assert!(norm(sub(p.normal, u)) < 1e-12);
    }
}

fn momentum_scene(friction: f64) -> Scene {
    scene(&format!(
        "{PAPER_CONCRETE}
        [block]
        size_m = [0.012, 0.012, 0.006]
        spacing_m = 0.001
        [projectile]
        nose = \"ogive\"
        crh = 2.0
        diameter_m = 0.004
        length_m = 0.01
        mass_kg = 0.002
        speed_m_s = 60.0
        obliquity_deg = 25.0
        aim_offset_m = [0.0013, -0.0021]
        [contact]
        friction = {friction}
        [numerics]
        end_time_s = 1e-5
        "
    ))
}

#[test]
fn projectile_and_free_block_exchange_momentum_exactly() {
    for friction in [0.0, 0.4] {
        let mut sim = Simulation::new(momentum_scene(friction).setup()).unwrap();
        let p0 = sim.momentum();
        let mut peak_force: f64 = 0.0;
        for _ in 0..400 {
            sim.step().unwrap();
            peak_force = peak_force.max(norm(sim.projectile().unwrap().contact_force_n));
        }
        assert!(peak_force > 0.0, "the projectile never touched the block");
        let p = sim.momentum();
        let scale = 0.002 * 60.0;
        println!("friction {friction}: momentum drift {:?}, peak force {peak_force:.3e} N", sub(p, p0));
        // The contact force on the projectile is minus the sum of the forces on the particles, so
        // only summation round-off remains (~1e-16 per term).
        assert!(norm(sub(p, p0)) < 1e-12 * scale, "momentum {p0:?} -> {p:?}");
        let energy = sim.energy();
        // The ledger closes with contact and friction booked (0.5 %: as for the elastic runs).
        assert!(energy.relative_error() < 5e-3, "energy error {}", energy.relative_error());
        if friction > 0.0 {
            assert!(energy.contact_j > 0.0);
        }
    }
}

/// The contact radius: a flat nose starts on the front face, whose particle centres lie dx/2 behind
/// it, so the first particle is touched once the nose has flown (0.5 - radius_spacings) dx.
#[test]
fn contact_radius_sets_where_the_first_touch_happens() {
    let (dx, speed) = (0.001, 50.0);
    for radius in [0.5, 0.25, 0.0] {
        let mut sim = Simulation::new(
            scene(&format!(
                "{PAPER_CONCRETE}
                [block]
                size_m = [0.008, 0.008, 0.004]
                spacing_m = {dx}
                [projectile]
                nose = \"flat\"
                diameter_m = 0.004
                length_m = 0.01
                mass_kg = 0.002
                speed_m_s = {speed}
                [contact]
                radius_spacings = {radius}
                [numerics]
                end_time_s = 1e-5
                "
            ))
            .setup(),
        )
        .unwrap();
        let mut first_touch = None;
        while first_touch.is_none() && sim.time() < 2e-5 {
            let before = sim.time();
            sim.step().unwrap();
            if norm(sim.projectile().unwrap().contact_force_n) > 0.0 {
                first_touch = Some((before, sim.time()));
            }
        }
        let (before, after) = first_touch.expect("the nose never touched the block");
        // The force is evaluated at the step's end positions, so the touch lies within one step:
        // the gap closes at t = (0.5 - r) dx / v (the block has not moved before the touch).
        let gap_time = (0.5 - radius) * dx / speed;
        println!(
            "radius {radius} dx: first force in step ({before:.3e}, {after:.3e}] s, gap closes at {gap_time:.3e} s"
        );
        assert!(
            before <= gap_time + 1e-15 && gap_time <= after + 1e-15,
            "radius {radius}: ({before}, {after}] vs {gap_time}"
        );
    }
}
