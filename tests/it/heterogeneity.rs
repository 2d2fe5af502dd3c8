//! Heterogeneity fields: the total mass is exact, the draws follow their distribution, the
//! projections are constant where they must be, fields are reproducible per seed, and the weights
//! channel's effect under gradient correction is measured (docs/ENSEMBLE.md §1).

use crate::support::field_spec;
use heterosph::heterogeneity::{self, FactorDistribution, FieldType, LaminarAxis, kahan_sum};
use heterosph::lattice::Lattice;
use heterosph::solver::forces::{ForceConstants, ForceInputs, ParticleForce, pair_forces};
use heterosph::solver::kernel::{Kernel, KernelKind};
use heterosph::solver::neighbours::NeighbourList;
use heterosph::solver::reference::{ReferencePairs, intact_bonds, shape_inverses};
use heterosph::solver::tensor::{Mat3, norm};
use statrs::distribution::ContinuousCDF;
use statrs::statistics::{Max, Min};
use statrs::stats_tests::NaNPolicy;
use statrs::stats_tests::ks_test::{KSOneSampleAlternativeMethod, ks_onesample};

const PAPER_LATTICE: Lattice = Lattice { origin: [0.0; 3], counts: [90, 90, 10], spacing: 0.005 };

const DISTRIBUTIONS: [FactorDistribution; 5] = [
    FactorDistribution::Uniform { amplitude: 0.2 },
    FactorDistribution::Uniform { amplitude: 0.9 },
    FactorDistribution::TruncatedNormal { std_dev: 0.15, lower: 0.55, upper: 1.45 },
    FactorDistribution::LogNormal { sigma: 0.25 },
    FactorDistribution::Pores { fraction: 0.1, factor: 1e-3 },
];
const FIELDS: [FieldType; 4] =
    [FieldType::Homogeneous, FieldType::Random, FieldType::DepthProjection, FieldType::LaminarProjection];

#[test]
fn total_mass_is_preserved_for_every_field_and_distribution() {
    let m0 = 2207.0 * 0.005f64.powi(3);
    let total0 = m0 * PAPER_LATTICE.len() as f64;
    for field in FIELDS {
        for distribution in DISTRIBUTIONS {
            let f = heterogeneity::sample(&field_spec(field, distribution, 3), &PAPER_LATTICE);
            let masses: Vec<f64> = f.factor.iter().map(|x| m0 * x).collect();
            let error = (kahan_sum(&masses) - total0).abs() / total0;
            // 1e-12 (the bound); one rounding per particle after the compensated
            // renormalisation leaves ~sqrt(n) eps ~ 1e-14.
            assert!(error < 1e-12, "{field:?} {distribution:?}: relative mass error {error:e}");
            assert!(f.factor.iter().all(|&x| x > 0.0));
        }
    }
}

/// A distribution as statrs's KS test wants it.
struct Law(FactorDistribution);
impl ContinuousCDF<f64, f64> for Law {
    fn cdf(&self, x: f64) -> f64 {
        self.0.cdf(x)
    }
}
impl Min<f64> for Law {
    fn min(&self) -> f64 {
        0.0
    }
}
impl Max<f64> for Law {
    fn max(&self) -> f64 {
        f64::INFINITY
    }
}

#[test]
fn draws_follow_their_distribution() {
    for field in [FieldType::Random, FieldType::DepthProjection] {
        for distribution in &DISTRIBUTIONS[..4] {
            let f = heterogeneity::sample(&field_spec(field, *distribution, 11), &PAPER_LATTICE);
            let (statistic, p) = ks_onesample(
                f.draws.clone(),
                &Law(*distribution),
                KSOneSampleAlternativeMethod::TwoSidedAsymptotic,
                NaNPolicy::Error,
            )
            .unwrap();
            println!("{field:?} {distribution:?}: {} draws, KS D = {statistic:.5}, p = {p:.3}", f.draws.len());
            // The criterion: the test does not reject the distribution at the 1 % level.
            assert!(p > 0.01, "{field:?} {distribution:?}: KS p = {p}");
        }
    }
    // Pores: an exact count, the rest untouched.
    let f = heterogeneity::sample(&field_spec(FieldType::Random, DISTRIBUTIONS[4], 11), &PAPER_LATTICE);
    let pores = f.draws.iter().filter(|&&x| x == 1e-3).count();
    assert_eq!(pores, 8100);
    assert_eq!(f.draws.iter().filter(|&&x| x == 1.0).count(), 81000 - 8100);
}

#[test]
fn projections_are_constant_where_they_must_be() {
    let l = PAPER_LATTICE;
    let depth = heterogeneity::sample(&field_spec(FieldType::DepthProjection, DISTRIBUTIONS[0], 5), &l);
    for i in 0..l.len() {
        let [x, y, z] = l.cell(i);
        // Exactly, bit for bit: one draw per column.
        assert_eq!(depth.factor[i], depth.factor[l.index([x, y, 0])], "depth projection at {:?}", [x, y, z]);
    }
    // The selected fraction is exact: 30 % of the 8100 columns.
    assert_eq!(depth.selected.iter().filter(|&&s| s).count(), 2430 * 10);
    // And the depth projection varies over the face: its 2430 selected columns have their own draws.
    let columns: std::collections::BTreeSet<u64> =
        (0..90 * 90).map(|c| depth.factor[l.index([c % 90, c / 90, 0])].to_bits()).collect();
    assert_eq!(columns.len(), 2430 + 1, "one factor per selected column, plus the unselected one");
}

/// The laminar projection (paper type c, "regions extending laminarly along the surface", side by
/// side): constant along its extrusion axis, and varying across the target in the plane, so that
/// its interfaces cross the target (a field of layers parallel to the face would have none).
#[test]
fn the_laminar_projection_is_extruded_along_its_axis_and_its_interfaces_cross_the_target() {
    let l = PAPER_LATTICE;
    // (axis, the in-plane lattice axis it is constant along, the one it varies along)
    for (axis, along, across) in [(LaminarAxis::Y, 1, 0), (LaminarAxis::X, 0, 1)] {
        let mut s = field_spec(FieldType::LaminarProjection, DISTRIBUTIONS[0], 5);
        s.laminar_axis = axis;
        let f = heterogeneity::sample(&s, &l);
        for i in 0..l.len() {
            let mut c = l.cell(i);
            let cell = c;
            c[along] = 0;
            // Exactly, bit for bit: one draw per cell of the section, extruded.
            assert_eq!(f.factor[i], f.factor[l.index(c)], "{axis:?}: not constant along the axis at {cell:?}");
        }
        // The selected fraction is exact: 30 % of the 90 x 10 cells of the section, each 90 particles long.
        assert_eq!(f.selected.iter().filter(|&&s| s).count(), 270 * 90, "{axis:?}");
        let section_cell = |a: usize, z: usize| {
            let mut c = [0, 0, z];
            c[across] = a;
            l.index(c)
        };
        let factors: std::collections::BTreeSet<u64> = (0..90)
            .flat_map(|a| (0..10).map(move |z| (a, z)))
            .map(|(a, z)| f.factor[section_cell(a, z)].to_bits())
            .collect();
        assert_eq!(factors.len(), 270 + 1, "{axis:?}: one factor per selected cell, plus the unselected one");
        // Interfaces across the target: in every layer the selection changes along the in-plane axis
        // (the 50 mm noise over a 450 mm face, 30 % selected).
        for z in 0..10 {
            let interfaces =
                (1..90).filter(|&a| f.selected[section_cell(a, z)] != f.selected[section_cell(a - 1, z)]).count();
            assert!(interfaces >= 2, "{axis:?}: layer {z} has {interfaces} in-plane interfaces");
        }
    }
}

#[test]
fn a_seed_gives_the_same_field_bit_for_bit_and_another_seed_another_field() {
    for field in &FIELDS[1..] {
        let a = heterogeneity::sample(&field_spec(*field, DISTRIBUTIONS[2], 21), &PAPER_LATTICE);
        let b = heterogeneity::sample(&field_spec(*field, DISTRIBUTIONS[2], 21), &PAPER_LATTICE);
        let c = heterogeneity::sample(&field_spec(*field, DISTRIBUTIONS[2], 22), &PAPER_LATTICE);
        let bits = |f: &heterogeneity::Field| f.factor.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{field:?}");
        assert_ne!(bits(&a), bits(&c), "{field:?}");
    }
}

#[test]
fn uniform_stress_with_random_volumes_leaves_a_residual_force_only_through_the_weights() {
    // A 14^3 lattice under uniform stress sigma_0 = 10 MPa (all components), the particles' P = sigma_0.
    // Interior forces vanish for uniform volumes; random volumes leave a force imbalance, which is
    // how the weights channel acts under gradient correction (docs/ENSEMBLE.md §1).
    let n = 14;
    let dx = 0.005;
    let lattice = Lattice { origin: [0.0; 3], counts: [n, n, n], spacing: dx };
    let position: Vec<_> = (0..lattice.len()).map(|i| lattice.position(lattice.cell(i))).collect();
    let kernel = Kernel::new(KernelKind::CubicSpline, 1.2 * dx);
    let pairs = ReferencePairs::build(&position, &NeighbourList::build(&position, kernel.support()), &kernel);
    let bonds = intact_bonds(&pairs);
    let sigma0 = Mat3([[10e6, 2e6, 0.0], [2e6, -5e6, 1e6], [0.0, 1e6, 3e6]]);
    let field = heterogeneity::sample(
        &field_spec(FieldType::Random, FactorDistribution::Uniform { amplitude: 0.3 }, 4),
        &lattice,
    );
    let mut report = Vec::new();
    for (label, random) in [("uniform V", false), ("random V (a = 0.3)", true)] {
        let volume: Vec<f64> =
            (0..lattice.len()).map(|i| dx.powi(3) * if random { field.factor[i] } else { 1.0 }).collect();
        for correction in [true, false] {
            let b = shape_inverses(&pairs, &bonds, &volume, correction).unwrap();
            let pk1: Vec<Mat3> = b.iter().map(|bi| sigma0.matmul(bi)).collect();
            let f = vec![Mat3::IDENTITY; lattice.len()];
            let zero = vec![[0.0; 3]; lattice.len()];
            let constants = ForceConstants {
                support: kernel.support(),
                wave_speed: 3770.0,
                density: 2207.0,
                youngs_modulus: 29.7e9,
                viscosity_q1: 0.0,
                viscosity_q2: 0.0,
                hourglass_alpha: 0.0,
            };
            let mass: Vec<f64> = volume.iter().map(|v| 2207.0 * v).collect();
            let input = ForceInputs {
                constants,
                mass: &mass,
                volume: &volume,
                position: &position,
                velocity: &zero,
                deformation_gradient: &f,
                pk1_corrected: &pk1,
                undamaged: &vec![1.0; lattice.len()],
                plastic_strain: &vec![0.0; lattice.len()],
            };
            // Interior particles only: 4 layers (two supports of 2.4 dx) from every face, so that their
            // neighbours' neighbourhoods are complete too.
            let mut forces = vec![ParticleForce::default(); lattice.len()];
            pair_forces(&pairs, &bonds, &input, &mut forces);
            let worst = (0..lattice.len())
                .filter(|&i| lattice.cell(i).iter().all(|&c| (4..n - 4).contains(&c)))
                .map(|i| norm(forces[i].total))
                .fold(0.0, f64::max);
            let residual = worst / (sigma0.norm() * dx * dx);
            println!("{label}, correction {correction}: max |f| / (|sigma0| dx^2) = {residual:.3e}");
            report.push((random, correction, residual));
        }
    }
    let get = |r: bool, c: bool| report.iter().find(|x| x.0 == r && x.1 == c).unwrap().2;
    // Uniform volumes: the lattice sums cancel pair by pair, to round-off.
    assert!(get(false, true) < 1e-12 && get(false, false) < 1e-12);
    // Random volumes: an O(a) imbalance, with and without correction.
    assert!(get(true, true) > 1e-3 && get(true, false) > 1e-3);
}

fn transition_layer(grading: (f64, f64), shape: heterogeneity::GrainShape, seed: u64) -> heterogeneity::Field {
    let mut s = field_spec(FieldType::TransitionLayer, FactorDistribution::Uniform { amplitude: 0.3 }, seed);
    s.grains = Some(heterogeneity::GrainSpec {
        min_diameter: grading.0,
        max_diameter: grading.1,
        volume_fraction: 0.35,
        shape,
    });
    heterogeneity::sample(&s, &PAPER_LATTICE)
}

#[test]
fn transition_layer_variants_differ_as_their_names_say() {
    use heterogeneity::GrainShape::{Rounded, Sharp};
    let (fine, coarse) = ((0.015, 0.020), (0.030, 0.040)); // 3-4 and 6-8 spacings
    let mut rows = Vec::new();
    for (grading, label) in [(fine, "fine"), (coarse, "coarse")] {
        for shape in [Rounded, Sharp] {
            let f = transition_layer(grading, shape, 3);
            let g = f.grains.clone().unwrap();
            let mean_d = g.diameters_m.iter().sum::<f64>() / g.diameters_m.len() as f64;
            println!(
                "{label} {shape:?}: {} grains (mean {:.1} mm, {} dropped), grains {:.3}, ITZ {:.3} of the particles, ITZ/grain {:.3}",
                g.grains_placed,
                1e3 * mean_d,
                g.grains_dropped,
                g.grain_particle_fraction,
                g.itz_particle_fraction,
                g.itz_per_grain_particle
            );
            // The oscillation sits on the transition layer only, which lies outside the grains and
            // touches one.
            assert_eq!(f.selected.iter().filter(|&&s| s).count(), f.phase.iter().filter(|&&p| p == 1).count());
            assert!(g.diameters_m.iter().all(|&d| d >= grading.0 && d <= grading.1));
            rows.push((label, shape, g.grains_placed, mean_d, g.itz_particle_fraction, g.itz_per_grain_particle));
        }
    }
    let row = |l: &str, s| *rows.iter().find(|r| r.0 == l && r.1 == s).unwrap();
    for shape in [Rounded, Sharp] {
        let (f, c) = (row("fine", shape), row("coarse", shape));
        // Fine grading: more, smaller grains and a larger transition layer (more grain surface).
        assert!(f.2 > 3 * c.2 && f.3 < 0.6 * c.3 && f.4 > 1.5 * c.4, "{f:?} vs {c:?}");
    }
    for grading in ["fine", "coarse"] {
        // Sharp: the same ellipsoids cut by planes, so more transition layer per grain particle.
        assert!(row(grading, Sharp).5 > row(grading, Rounded).5, "{grading}");
    }
}

#[test]
fn transition_layer_keeps_the_mass_and_reproduces() {
    let m0 = 2207.0 * 0.005f64.powi(3);
    let a = transition_layer((0.015, 0.020), heterogeneity::GrainShape::Sharp, 8);
    let b = transition_layer((0.015, 0.020), heterogeneity::GrainShape::Sharp, 8);
    let masses: Vec<f64> = a.factor.iter().map(|x| m0 * x).collect();
    let total0 = m0 * PAPER_LATTICE.len() as f64;
    assert!((kahan_sum(&masses) - total0).abs() < 1e-12 * total0);
    assert_eq!(a.factor, b.factor);
    assert_eq!(a.phase, b.phase);
}

#[test]
fn the_channel_decides_what_the_field_scales() {
    use heterosph::scene::Scene;
    let scene = |channel: &str| {
        let text = std::fs::read_to_string(crate::support::repo_path("campaigns/scenes/paper-target.toml")).unwrap().replace(
            "[numerics]",
            &format!("[heterogeneity]\nfield = \"random\"\namplitude = 0.3\nchannel = \"{channel}\"\nseed = 2\n\n[numerics]"),
        );
        Scene::parse(&text, std::path::Path::new("channel.toml")).unwrap().setup()
    };
    let (weights, strength, both) = (scene("weights"), scene("strength"), scene("both"));
    let m0 = weights.material.elastic().density * 0.005f64.powi(3);
    let varies = |v: &[f64], base: f64| v.iter().any(|&x| (x - base).abs() > 1e-6 * base);
    assert!(varies(&weights.body.mass, m0) && !varies(&weights.body.strength_factor, 1.0));
    assert!(!varies(&strength.body.mass, m0) && varies(&strength.body.strength_factor, 1.0));
    assert!(varies(&both.body.mass, m0) && varies(&both.body.strength_factor, 1.0));
    // Volumes follow the masses at constant density, and both channels use the one field.
    for (m, v) in weights.body.mass.iter().zip(&weights.body.volume) {
        assert!((m / v - 2207.0).abs() < 1e-9);
    }
    for (m, s) in both.body.mass.iter().zip(&both.body.strength_factor) {
        assert!((m / m0 - s).abs() < 1e-12);
    }
}
