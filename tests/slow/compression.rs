//! Concrete under compression through the SPH discretisation (docs/MODEL.md): a block whose outer
//! layers are driven with a homogeneous velocity field, so that its interior deforms as one
//! material point would, but through the pair sums, the pair forces, the hourglass control and the
//! artificial viscosity. Confined (uniaxial strain) and triaxial (lateral expansion) paths reach
//! HJC's surface, and compressed concrete keeps every bond however far its bonds are stretched.

use crate::support::{PAPER_CONCRETE, scene};
use heterosph::solver::tensor::Mat3;
use heterosph::solver::{Constraint, Simulation};

/// Particles per edge of the cube, and the driven layers on each face: three, more than the
/// support of 2.4 spacings, so that the interior's neighbourhoods hold only free or driven
/// particles of the homogeneous field.
const EDGE: usize = 12;
const DRIVEN_LAYERS: usize = 3;

/// A 60 mm cube of the paper's concrete at 5 mm (rate effects off, so that the surface is HJC's
/// quasi-static one), every particle given the velocity v = L (X - X_centre) at the start and the
/// outer layers held to it. Returns the simulation and the interior particles.
fn driven_cube(separation: &str, comminution: &str, velocity_gradient: [f64; 3]) -> (Simulation, Vec<usize>) {
    let spacing = 0.005;
    let s = scene(&format!(
        "{PAPER_CONCRETE}
        [material.concrete]
        compressive_strength_pa = 43.1e6
        fracture_energy_j_m2 = 83.25
        rate_effects = false
        [block]
        size_m = [0.06, 0.06, 0.06]
        spacing_m = {spacing}
        [numerics]
        end_time_s = 1e-3
        separation = \"{separation}\"
        comminution = \"{comminution}\"
        "
    ));
    let mut setup = s.setup();
    let centre = 0.5 * EDGE as f64 * spacing;
    let velocity = |x: [f64; 3]| [0, 1, 2].map(|a| velocity_gradient[a] * (x[a] - centre));
    let mut interior = Vec::new();
    for (i, x) in setup.body.position.iter().enumerate() {
        setup.body.velocity[i] = velocity(*x);
        let c = s.lattice.cell(i);
        if c.iter().all(|&k| (DRIVEN_LAYERS..EDGE - DRIVEN_LAYERS).contains(&k)) {
            interior.push(i);
        } else {
            setup.body.constraints.push(Constraint { particle: i as u32, mask: [true; 3], velocity: velocity(*x) });
        }
    }
    (Simulation::new(setup).unwrap(), interior)
}

/// HJC's quasi-static surface (Holmquist, Johnson & Cook 1993): sigma* = A (1 - D) + B P*^N, at
/// most S_max, with the published constants the scene's defaults are (A 0.79, B 1.60, N 0.61,
/// S_max 7.0) and f_c = 43.1 MPa.
fn hjc_surface(pressure: f64, damage: f64) -> f64 {
    let fc = 43.1e6;
    fc * (0.79 * (1.0 - damage) + 1.60 * (pressure / fc).max(0.0).powf(0.61)).min(7.0)
}

/// Pressure (compression positive) and von Mises stress of a Cauchy stress.
fn invariants(sigma: &Mat3) -> (f64, f64) {
    let s = sigma.deviator();
    (-sigma.trace() / 3.0, (1.5 * s.contract(&s)).sqrt())
}

/// What `compress` measures over the interior at the end.
struct Compressed {
    /// The worst relative distance of the von Mises stress from HJC's surface.
    off_surface: f64,
    /// The worst relative distance of det F from the driven field's J.
    off_volume: f64,
    least_pressure: f64,
    least_plastic_strain: f64,
    sim: Simulation,
}

/// Drives the cube to an axial strain of 10 % at 100 / s.
fn compress(separation: &str, comminution: &str, lateral: f64) -> Compressed {
    let rate = 100.0;
    let (mut sim, interior) = driven_cube(separation, comminution, [lateral * rate, lateral * rate, -rate]);
    while sim.time() < 0.1 / rate {
        sim.step().unwrap();
    }
    // The driven field's x = X + L X t: F = I + L t.
    let t = sim.time();
    let volume = (1.0 + lateral * rate * t).powi(2) * (1.0 - rate * t);
    let mut out = Compressed {
        off_surface: 0.0,
        off_volume: 0.0,
        least_pressure: f64::INFINITY,
        least_plastic_strain: f64::INFINITY,
        sim,
    };
    for &i in &interior {
        let (pressure, q) = invariants(&out.sim.cauchy_stress(i));
        let point = out.sim.material_point(i);
        out.off_surface = out.off_surface.max((q / hjc_surface(pressure, point.shear_damage) - 1.0).abs());
        // J as the material takes it: det F of the bonds, or in the comminuted zone (which HJC's
        // damage reaching 1 under compaction sends every particle into) the integrated ln J.
        out.off_volume = out.off_volume.max((out.sim.volume_ratio(i) / volume - 1.0).abs());
        out.least_pressure = out.least_pressure.min(pressure);
        out.least_plastic_strain = out.least_plastic_strain.min(point.plastic_strain);
    }
    out
}

#[test]
fn confined_and_triaxial_compression_through_sph_reach_the_hjc_surface() {
    // Uniaxial strain (laterally confined) and a triaxial path whose lateral faces move outwards at
    // 0.3 of the axial rate: two pressures for the same axial strain.
    for (name, lateral) in [("confined", 0.0), ("triaxial", 0.3)] {
        let c = compress("opening", "updated_lagrangian", lateral);
        println!(
            "{name}: least pressure {:.1} MPa, least plastic strain {:.3e}, worst |J / J_driven - 1| {:.2e}, \
             worst |q / q_HJC - 1| {:.2e}; comminuted {}, bonds cut {}",
            c.least_pressure / 1e6,
            c.least_plastic_strain,
            c.off_volume,
            c.off_surface,
            c.sim.comminuted().iter().filter(|&&a| a).count(),
            c.sim.broken_bonds()
        );
        let e = c.sim.energy();
        let p = &e.partition;
        println!(
            "{name}: internal {:.4e} J: strain {:.4e}, plastic {:.4e}, compaction {:.4e}, fracture {:.4e}, residual {:.3e}; \
             boundary work {:.4e}, kinetic {:.3e}, viscous {:.3e}, hourglass {:.3e}",
            e.internal_j,
            p.strain_j,
            p.plastic_j,
            p.compaction_j,
            p.fracture_j,
            p.material_residual_j(e.internal_j),
            e.boundary_work_j,
            e.kinetic_j,
            e.viscous_j,
            e.hourglass_j
        );
        // The material's books make up its internal energy: 1 %, the time step's error of books
        // integrated apart from the stress power (0.05-0.13 % measured).
        let residual = p.material_residual_j(e.internal_j);
        assert!(residual.abs() < 0.01 * e.internal_j, "{name}: residual {residual:e} J of {:e}", e.internal_j);
        // Every interior particle has flowed plastically under compression, so it sits on the
        // surface, not below it.
        assert!(c.least_plastic_strain > 1e-3 && c.least_pressure > 0.0, "{name}: not yielded in compression");
        // The pair sums give the interior the driven deformation: 1 % of J, a tenth of the 10 %
        // volume change of the confined path (what the waves of the yield leave in it).
        assert!(c.off_volume < 0.01, "{name}: det F {:.4} off the driven field's", c.off_volume);
        // 5 %: the bound, on the stress the pair forces carry.
        assert!(c.off_surface < 0.05, "{name}: von Mises stress {:.4} off HJC's surface", c.off_surface);
    }
}

#[test]
fn a_compressed_block_never_cuts_a_bond_or_deletes_a_particle() {
    // The triaxial path stretches every lateral bond by 3 % at the end, beyond the crack band's
    // failure strain at 5 mm (2.1 %), while the material across it stays in compression. HJC's
    // damage reaches 1 on the way (compaction counts towards it), which in the default model sends
    // every particle into the comminuted zone with its bonds; the rule is tested on the bonds alone,
    // with the zone off ("debris", which never converts crushed concrete).
    let opening = compress("opening", "debris", 0.3).sim;
    assert_eq!(opening.broken_bonds(), 0, "opening cut bonds of compressed concrete");
    assert!(opening.active().iter().all(|&a| a), "opening deleted a particle of compressed concrete");
    // Control: the rule by stretch alone cuts them, so the path does reach the failure strain.
    let stretch = compress("stretch", "debris", 0.3).sim;
    println!(
        "stretch alone: {} bonds cut, {} deleted",
        stretch.broken_bonds(),
        stretch.active().iter().filter(|&&a| !a).count()
    );
    assert!(stretch.broken_bonds() > 0, "the control cut no bond: the path does not test the rule");
}
