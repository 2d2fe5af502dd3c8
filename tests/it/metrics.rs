//! Per-run metrics on fields with known answers: crack components, major cracks and their area, the
//! crack share on a field's interfaces, D4 asymmetry indices and the angular spectrum; and the coarse
//! paper target end to end (energy balance, perforation, symmetry).

use crate::support::{coarse_paper_target, field_spec};
use heterosph::heterogeneity::{self, FactorDistribution, FieldType};
use heterosph::lattice::Packing;
use heterosph::metrics::cracks::{interface_cells, interface_share, major_cracks, null_interface_share};
use heterosph::metrics::{self, crack_components};
use heterosph::scene::Lattice;
use heterosph::solver::StopReason;

fn square(n: usize, nz: usize) -> Lattice {
    Lattice { origin: [0.0; 3], counts: [n, n, nz], spacing: 0.01 }
}

/// The lattice's sites: the particles of the regular packing.
fn sites(lattice: &Lattice) -> Vec<[f64; 3]> {
    (0..lattice.len()).map(|i| lattice.position(lattice.cell(i))).collect()
}

/// A packing jittered by 0.2 spacings, as the null group's.
fn jittered(lattice: &Lattice, seed: u64) -> Vec<[f64; 3]> {
    Packing { jitter: 0.2, seed, angle: 0.0 }.positions(lattice)
}

#[test]
fn crack_components_count_connected_sets_of_at_least_five() {
    let lattice = square(12, 3);
    let mut cracked = vec![false; lattice.len()];
    let mut mark = |c: [usize; 3]| cracked[lattice.index(c)] = true;
    (0..6).for_each(|x| mark([x, 0, 0])); // a line of 6
    (0..2).for_each(|y| (0..2).for_each(|z| mark([10, y, z]))); // a block of 4: too small
    (0..5).for_each(|z| {
        if z < 3 {
            mark([5, 8, z])
        }
    }); // 3 in a column: too small
    (0..5).for_each(|y| mark([0, 6 + y.min(4), 2])); // an L...
    mark([1, 10, 2]); // ...of 6 with its foot
    let (count, largest) = crack_components(&lattice, &cracked);
    assert_eq!((count, largest), (2, 6));
}

/// Cracked cells of a square `size` (m) block at `spacing`, 5 cells deep at every spacing, along
/// polylines given in metres in the plane (each segment a staircase of 6-connected cells).
fn cracked_along(size: f64, spacing: f64, lines: &[&[[f64; 2]]]) -> (Lattice, Vec<bool>) {
    let n = (size / spacing).round() as usize;
    let lattice = Lattice { origin: [0.0; 3], counts: [n, n, 5], spacing };
    let mut cracked = vec![false; lattice.len()];
    let cell = |p: f64| ((p / spacing).floor() as usize).min(n - 1);
    for line in lines {
        for w in line.windows(2) {
            let ([x0, y0], [x1, y1]) = (w[0], w[1]);
            let steps = (((x1 - x0).abs().max((y1 - y0).abs())) / spacing * 4.0).ceil() as usize;
            let mut last: Option<(usize, usize)> = None;
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                let here = (cell(x0 + t * (x1 - x0)), cell(y0 + t * (y1 - y0)));
                // A diagonal move becomes two 6-connected ones.
                let path = match last {
                    Some((lx, ly)) if lx != here.0 && ly != here.1 => vec![(here.0, ly), here],
                    _ => vec![here],
                };
                for (x, y) in path {
                    (0..5).for_each(|z| cracked[lattice.index([x, y, z])] = true);
                }
                last = Some(here);
            }
        }
    }
    (lattice, cracked)
}

#[test]
fn major_cracks_are_the_sets_spanning_two_diameters_and_their_area_converges() {
    // The paper target's rod: 25.4 mm, so a major crack spans at least 50.8 mm.
    let min_span = 2.0 * 0.0254;
    // 150 mm along x, from x = 10 to 160 mm: cells 2-31 at 5 mm, 4-63 at 2.5 mm.
    let straight: &[[f64; 2]] = &[[0.0101, 0.1525], [0.1599, 0.1525]];
    // A staircase through cells 40 to 49 along each axis: its extent along x and along y is 50 mm,
    // below 50.8 mm, but it spans 9 sqrt(2) + 1 spacings, 68.6 mm, along the diagonal: major.
    let diagonal: &[[f64; 2]] = &[[0.2025, 0.2025], [0.2465, 0.2465]];
    let short: &[[f64; 2]] = &[[0.2025, 0.0525], [0.2425, 0.0525]]; // 40 mm: not major
    let (lattice, cracked) = cracked_along(0.3, 0.005, &[straight, diagonal, short]);
    let major = major_cracks(&lattice, &cracked, min_span);
    assert_eq!(major.count, 2, "{:?}", major.spans_m);
    // Spans between cell centres plus a cell's width: 30 cells along x; the diagonal's found within
    // the 0.48 % of the 16 directions (it lies on one of them, so closer still).
    assert!((major.spans_m[0] - 0.150).abs() < 1e-12, "{:?}", major.spans_m);
    let diagonal_span = (9.0 * 2f64.sqrt() + 1.0) * 0.005;
    assert!((major.spans_m[1] - diagonal_span).abs() < 0.0048 * diagonal_span, "{:?}", major.spans_m);
    // The same two cracks at half the spacing: a band one cell wide has the area of its surface, so
    // the straight crack's area is its length times the depth at both spacings, exactly.
    let (fine, fine_cracked) = cracked_along(0.3, 0.0025, &[straight]);
    let (coarse, coarse_cracked) = cracked_along(0.3, 0.005, &[straight]);
    let (a_fine, a_coarse) = (
        major_cracks(&fine, &fine_cracked, min_span).crack_area_m2,
        major_cracks(&coarse, &coarse_cracked, min_span).crack_area_m2,
    );
    assert!((a_coarse - 0.150 * 0.025).abs() < 1e-15, "coarse {a_coarse} m^2");
    assert!((a_fine - 0.150 * 0.0125).abs() < 1e-15, "fine {a_fine} m^2 (the block is 5 cells deep)");
    // The cell count doubles with each halving in the plane, the area per unit depth does not.
    assert_eq!(a_fine / 0.0125, a_coarse / 0.025);
}

#[test]
fn the_crack_share_on_a_field_interface_is_one_on_it_and_the_interface_fraction_across_it() {
    let lattice = square(40, 4);
    // A field whose left half is selected: its interface is the plane between columns 19 and 20.
    let selected: Vec<bool> = (0..lattice.len()).map(|i| lattice.cell(i)[0] < 20).collect();
    let interface = interface_cells(&lattice, &selected);
    assert_eq!(interface.iter().filter(|&&c| c).count(), 2 * 40 * 4, "the two columns beside the plane");
    let crack =
        |on: &dyn Fn([usize; 3]) -> bool| -> Vec<bool> { (0..lattice.len()).map(|i| on(lattice.cell(i))).collect() };
    // A crack along the interface lies on it; one across it crosses it in 2 of its 40 cells, as a
    // crack that ignored the field would, and as the fully cracked block does.
    assert_eq!(interface_share(&crack(&|c| c[0] == 20), &interface), 1.0);
    assert_eq!(interface_share(&crack(&|c| c[1] == 7), &interface), 2.0 / 40.0);
    assert_eq!(interface_share(&crack(&|_| true), &interface), 2.0 / 40.0);
    assert!(interface_share(&crack(&|_| false), &interface).is_nan(), "no crack: no share");
    // On the laminar projection, whose interfaces cross the target: a crack along the y-extruded
    // field's interfaces lies on them; a fully cracked block gives their volume fraction.
    let lattice = Lattice { origin: [0.0; 3], counts: [90, 90, 10], spacing: 0.005 };
    let spec = field_spec(FieldType::LaminarProjection, FactorDistribution::Uniform { amplitude: 0.2 }, 5);
    let field = heterogeneity::sample(&spec, &lattice);
    let interface = interface_cells(&lattice, &field.selected);
    let fraction = interface.iter().filter(|&&c| c).count() as f64 / lattice.len() as f64;
    assert!(fraction > 0.0 && fraction < 1.0, "interface fraction {fraction}");
    assert_eq!(interface_share(&vec![true; lattice.len()], &interface), fraction);
    assert_eq!(interface_share(&interface, &interface), 1.0);
}

/// Cracks that ignored the field lie on its interfaces as often as the null group's cracks do: the
/// expectation is the null runs' mean share on the field's interfaces, and a null run without a
/// crack has no share to count.
#[test]
fn the_share_expected_without_the_field_is_the_null_runs_mean_share_on_its_interfaces() {
    let lattice = square(40, 4);
    let selected: Vec<bool> = (0..lattice.len()).map(|i| lattice.cell(i)[0] < 20).collect();
    let interface = interface_cells(&lattice, &selected);
    let crack =
        |on: &dyn Fn([usize; 3]) -> bool| -> Vec<bool> { (0..lattice.len()).map(|i| on(lattice.cell(i))).collect() };
    // Null runs cracked along the plane (share 1), across it (2 of 40 cells) and not at all.
    let null = [crack(&|c| c[0] == 19), crack(&|c| c[1] == 7), crack(&|_| false)];
    assert_eq!(null_interface_share(&interface, &null), (1.0 + 2.0 / 40.0) / 2.0);
    // Null runs cracked everywhere expect the interfaces' volume fraction; none cracked, nothing.
    assert_eq!(null_interface_share(&interface, &[vec![true; lattice.len()]]), 2.0 / 40.0);
    assert!(null_interface_share(&interface, &[crack(&|_| false)]).is_nan());
    assert!(null_interface_share(&interface, &[]).is_nan(), "no null group: no expectation");
}

#[test]
fn asymmetry_is_zero_for_a_d4_pattern_and_one_for_a_quadrant() {
    let lattice = square(10, 2);
    let radial: Vec<f64> = (0..lattice.len())
        .map(|i| {
            let [x, y, z] = lattice.cell(i);
            let (dx, dy) = (x as f64 - 4.5, y as f64 - 4.5);
            (-(dx * dx + dy * dy) / 8.0).exp() * (1.0 + z as f64)
        })
        .collect();
    let s = metrics::symmetry_indices(&lattice, &sites(&lattice), &radial);
    // The pattern maps onto itself exactly under every element, so every index is exactly 0.
    assert_eq!(s.asymmetry_index, 0.0, "{s:?}");
    let quadrant: Vec<f64> = (0..lattice.len())
        .map(|i| {
            let [x, y, _] = lattice.cell(i);
            if x < 5 && y < 5 { 1.0 } else { 0.0 }
        })
        .collect();
    let q = metrics::symmetry_indices(&lattice, &sites(&lattice), &quadrant);
    assert_eq!((q.mirror_x, q.mirror_y, q.rotation_180), (1.0, 1.0, 1.0));
    // The quadrant is its own mirror image in the diagonal.
    assert_eq!(q.mirror_diagonal, Some(0.0));
    // On a jittered packing the image of a particle is the particle nearest its mirrored position:
    // the quadrant, read at the particles' positions, still has no overlap with its mirror images
    // (every image of a particle with x < 0.05 lies beyond 0.05) and is its own diagonal image but
    // for the particles within a jitter of the diagonal that it splits.
    let positions = jittered(&lattice, 3);
    let quadrant: Vec<f64> = positions.iter().map(|p| if p[0] < 0.05 && p[1] < 0.05 { 1.0 } else { 0.0 }).collect();
    let q = metrics::symmetry_indices(&lattice, &positions, &quadrant);
    println!("jittered quadrant: diagonal index {:?}", q.mirror_diagonal);
    assert_eq!((q.mirror_x, q.mirror_y, q.rotation_180), (1.0, 1.0, 1.0), "{q:?}");
    // The quadrant is its own diagonal image in space; only a particle whose image lands nearer a
    // particle across the splitting lines could break that, and none does (measured 0.0). The bound
    // leaves room for one such particle per layer's 25 (a share of 1/25 of the sum).
    assert!(q.mirror_diagonal.unwrap() < 0.04, "{q:?}");
    // Mismatched input is NaN, not a panic.
    assert!(metrics::symmetry_indices(&lattice, &positions[1..], &quadrant).asymmetry_index.is_nan());
}

#[test]
fn the_fourfold_amplitude_is_that_of_the_pattern_and_near_zero_for_an_isotropic_crater() {
    let lattice = square(60, 2);
    let centre = [0.3, 0.3];
    let (d, rear) = (0.02, 0.01);
    let polar = |p: &[f64; 3]| {
        let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
        ((dx * dx + dy * dy).sqrt(), dy.atan2(dx))
    };
    let spectrum = |positions: &[[f64; 3]], damage: &dyn Fn(f64, f64) -> f64| {
        let values: Vec<f64> = positions.iter().map(polar).map(|(r, t)| damage(r, t)).collect();
        metrics::angular_spectrum(positions, &values, centre, d, rear)
    };
    // D = 0.5 (1 + 0.3 cos 4θ): the amplitude over the mean is 0.3, times the 5° bins' average of
    // cos 4θ, sin(x)/x at x = 4 × 2.5° = 0.99494. What is left is the sampling of the bins by ~20
    // particles each at the inner radius: within 0.01 (measured 1.7e-3 on the sites, 4e-4 jittered).
    let fourfold = |_r: f64, t: f64| 0.5 * (1.0 + 0.3 * (4.0 * t).cos());
    let expected = 0.3 * 0.99494;
    for positions in [sites(&lattice), jittered(&lattice, 11)] {
        let s = spectrum(&positions, &fourfold);
        println!("cos 4θ pattern: 4-fold amplitude {:.5} against {expected:.5}", s.fourfold_amplitude_1);
        assert!((s.fourfold_amplitude_1 - expected).abs() < 0.01, "{}", s.fourfold_amplitude_1);
    }
    // An isotropic crater (damage falling with the radius alone): its angular profile is flat but for
    // how the lattice's particles fall in the bins, so its amplitude is that floor, not the 1 that
    // the 4-fold share of its power was on the regular lattice. Below 0.05 on the sites and on a
    // jittered packing: measured 0.008 and 0.042. The jittered floor is the particles' uneven share of
    // the steep crater in each bin; it is the floor the null group measures in a campaign (0.045 ±
    // 0.014 in docs/RESULTS.md), which is why the amplitude is judged against the null.
    let crater = |r: f64, _t: f64| (-(r / 0.06).powi(2)).exp();
    let (on_sites, on_packing) = (spectrum(&sites(&lattice), &crater), spectrum(&jittered(&lattice, 11), &crater));
    println!(
        "isotropic crater: 4-fold amplitude {:.4} on the sites, {:.4} jittered",
        on_sites.fourfold_amplitude_1, on_packing.fourfold_amplitude_1
    );
    assert!(on_sites.fourfold_amplitude_1 < 0.05 && on_packing.fourfold_amplitude_1 < 0.05);
    // Four rays along the axes are four radial cracks; one ray is one, and mostly mode 1.
    let cross = spectrum(&sites(&lattice), &|r, t| {
        let (x, y) = (r * t.cos(), r * t.sin());
        if x.abs() < 0.011 || y.abs() < 0.011 { 1.0 } else { 0.0 }
    });
    assert_eq!(cross.radial_crack_count, 4);
    let one_ray = spectrum(&sites(&lattice), &|r, t| {
        let (x, y) = (r * t.cos(), r * t.sin());
        if x > 0.0 && y.abs() < 0.011 { 1.0 } else { 0.0 }
    });
    assert!(one_ray.mode1_fraction_1 > 0.02, "{one_ray:?}");
    assert_eq!(one_ray.radial_crack_count, 1);
}

#[test]
fn coarse_paper_target_perforates_with_a_closed_energy_balance_and_symmetric_damage() {
    let (summary, m) = coarse_paper_target("300e-6", "", "");
    assert!(!matches!(summary.stop_reason, StopReason::Diverged(_)), "{:?}", summary.stop_reason);
    let p = m.projectile.unwrap();
    println!(
        "coarse paper target: {:?}, V_r {:.1} m/s, damaged {:.4}, cracks {}, A {:.2e}, energy error {:.3e}",
        summary.stop_reason,
        p.residual_velocity_m_s,
        m.damage.damaged_fraction_1,
        m.damage.crack_count,
        m.symmetry.asymmetry_index,
        summary.max_relative_energy_error
    );
    assert!(p.perforated && p.residual_velocity_m_s > 0.0 && p.residual_velocity_m_s < 500.0);
    // The crack claims of the run: major cracks are cracks (at most as many, their area at most the
    // cracked volume over the spacing), each spanning two 25.4 mm diameters; a homogeneous block
    // has no field interface to crack along.
    let c = m.cracks.as_ref().unwrap();
    let cracked_area = m.damage.damaged_fraction_1 * 0.45 * 0.45 * 0.05 / 0.01;
    assert!(c.major_crack_count <= m.damage.crack_count, "{c:?}");
    assert!(c.major_crack_area_m2 <= cracked_area * (1.0 + 1e-9), "{c:?} against {cracked_area} m^2");
    assert!((c.min_span_m - 0.0508).abs() < 1e-12 && c.major_crack_spans_m.iter().all(|&s| s >= c.min_span_m));
    assert!(c.interface_share_1.is_nan() && c.interface_fraction_1.is_nan(), "{c:?}");
    // The gate: the balance closes within 2 % of the initial kinetic energy, every term booked.
    let e = summary.energy;
    assert!(e.balance_error_j().abs() < 0.02 * e.initial_j, "{e:?}");
    assert!(m.damage.damaged_fraction_1 > 0.0 && m.damage.crack_count >= 1);
    // Normal impact at the centre of a homogeneous square plate is D4-symmetric; the solver's fixed
    // summation order keeps the round-off asymmetry far below any physical one (1e-6).
    assert!(m.symmetry.asymmetry_index < 1e-6, "{:?}", m.symmetry);
    // Where the projectile's energy went (docs/MODEL.md, the energy partition).
    let lost = summary.history[0].energy.projectile_kinetic_j - e.projectile_kinetic_j;
    let p = &e.partition;
    let share = |x: f64| x / lost;
    println!(
        "of the {lost:.4e} J the rod lost: plastic {:.3}, compaction {:.3}, fracture {:.4}, strain {:.4}, \
         residual {:.4}; hourglass {:.4}, viscous {:.4}; contact spring {:.4}, damping {:.4}; fragments {:.3}",
        share(p.plastic_j),
        share(p.compaction_j),
        share(p.fracture_j),
        share(p.strain_j),
        share(p.material_residual_j(e.internal_j)),
        share(e.hourglass_j),
        share(e.viscous_j),
        share(p.particle_spring_j + p.rod_spring_j),
        share(p.particle_damping_j),
        share(p.fragment_kinetic_j)
    );
    // The numerical dissipation stays a small share of what the concrete takes on a plastic case:
    // 5 % each, the bound of the hourglass energy above which hourglassing dominates (docs/MODEL.md
    // §6, gates); the viscosity acts on approaching pairs only, limited as in LAMMPS SMD.
    assert!(
        share(e.hourglass_j) < 0.05 && share(e.viscous_j) < 0.05,
        "hourglass {}, viscous {}",
        e.hourglass_j,
        e.viscous_j
    );
    // The material's books make up its internal energy: their parts are integrated apart from the
    // stress power (the plastic work at the end-of-step stress, the strain energy on the EOS's
    // unloading line), so they agree to the time step's error, not to round-off: 5 % of the energy
    // that went into the concrete.
    let residual = p.material_residual_j(e.internal_j);
    assert!(residual.abs() < 0.05 * e.internal_j, "material residual {residual:e} J of {:e}", e.internal_j);
}

#[test]
fn coarse_asymmetry_ignores_particle_noise_but_sees_a_shifted_pattern() {
    // A 60 x 60 x 3 plate with a D4-symmetric damage ring (radius 12 cells), then the same ring with
    // independent particle-scale noise (each value times 1 +- 0.5), then the clean ring shifted by
    // 3 cells. Smoothing over 2.5 cells (the paper target's projectile radius in its 5 mm cells)
    // averages ~80 particles, so the noise's share falls ~9-fold; the shift is wider than the kernel
    // and stays.
    let (n, nz) = (60, 3);
    let ring = |shift: f64, i: usize| {
        let (x, y) = ((i % n) as f64 - 29.5 - shift, ((i / n) % n) as f64 - 29.5);
        (-((x * x + y * y).sqrt() - 12.0).powi(2) / 8.0).exp()
    };
    let clean: Vec<f64> = (0..n * n * nz).map(|i| ring(0.0, i)).collect();
    let mut state: u64 = 12345;
    let noisy: Vec<f64> = clean
        .iter()
        .map(|d| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            d * (1.0 + ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5))
        })
        .collect();
    let shifted: Vec<f64> = (0..n * n * nz).map(|i| ring(3.0, i)).collect();
    let lattice = square(n, nz);
    let on_sites = sites(&lattice);
    let fine = |d: &[f64]| metrics::symmetry_indices(&lattice, &on_sites, d).asymmetry_index;
    let coarse = |d: &[f64]| metrics::coarse_asymmetry_index(&lattice, &on_sites, d, 2.5);
    println!(
        "fine / coarse A: clean {:.2e} / {:.2e}, noisy {:.3} / {:.4}, shifted {:.3} / {:.3}",
        fine(&clean),
        coarse(&clean),
        fine(&noisy),
        coarse(&noisy),
        fine(&shifted),
        coarse(&shifted)
    );
    // Symmetric: zero to round-off (sums of ~1e4 terms of order 1).
    assert!(fine(&clean) < 1e-12 && coarse(&clean) < 1e-12);
    // Noise: large at the particle level, at least 5 times smaller once smoothed (expected ~9).
    assert!(fine(&noisy) > 0.05 && coarse(&noisy) < fine(&noisy) / 5.0);
    // A real shift of the pattern keeps most of its asymmetry after smoothing.
    assert!(coarse(&shifted) > 0.5 * fine(&shifted) && coarse(&shifted) > 10.0 * coarse(&noisy));
    // Where the particles are, not where their sites are: every particle moved off its site by
    // (0.2, 0.1) spacings, and the ring centred on the plate where they now are. Smoothed at the
    // particles' positions the ring stays symmetric but for the kernel's cut at whole cells, which
    // now falls 0.2 cells off centre where its weight is 0.6 % (measured 1.2e-4); read on the sites
    // it is the ring moved by the shift, 200 times as asymmetric (measured 2.5e-2).
    let moved: Vec<[f64; 3]> = on_sites.iter().map(|p| [p[0] + 0.002, p[1] + 0.001, p[2]]).collect();
    let ring_at: Vec<f64> = moved
        .iter()
        .map(|p| {
            let (x, y) = (p[0] / 0.01 - 30.0, p[1] / 0.01 - 30.0);
            (-((x * x + y * y).sqrt() - 12.0).powi(2) / 8.0).exp()
        })
        .collect();
    let (placed, on_the_sites) = (
        metrics::coarse_asymmetry_index(&lattice, &moved, &ring_at, 2.5),
        metrics::coarse_asymmetry_index(&lattice, &on_sites, &ring_at, 2.5),
    );
    println!("ring on moved particles, coarse A: at the particles {placed:.2e}, on the sites {on_the_sites:.2e}");
    assert!(placed < 1e-3 && on_the_sites > 1e-2, "{placed} against {on_the_sites}");
    // Bad input gives NaN, not a panic.
    assert!(metrics::coarse_asymmetry_index(&lattice, &on_sites[1..], &clean, 2.5).is_nan());
}

#[test]
fn an_undamaged_block_reports_a_damaged_fraction_of_plus_zero() {
    // The paper target at 10 mm for 2 us, before the first crack: nothing is damaged, and the
    // fraction must be +0.0 (an empty float sum is -0.0, which the summary printed as "-0.0000").
    let (_, m) = coarse_paper_target("2e-6", "", "");
    assert_eq!(m.damage.damaged_fraction_1.to_bits(), 0.0f64.to_bits(), "{}", m.damage.damaged_fraction_1);
}

#[test]
fn each_separation_rule_cuts_what_it_says_and_closes_the_balance() {
    // The coarse paper target for 150 us, the projectile crushing the plate under its nose (into the
    // comminuted zone, whose particles take their bonds with them) and cracking it beyond: by 60 us
    // every opened bond is in the crushed zone, by 150 us the crater and the spall have cracked
    // (288 bonds under "opening"). "opening" and "stretch" cut bonds between continuum particles,
    // "never" leaves the same damage in the stress alone: no bond breaks.
    for separation in ["opening", "stretch", "never"] {
        let (summary, m) = coarse_paper_target("150e-6", "", &format!("separation = \"{separation}\""));
        println!(
            "{separation}: damaged {:.4}, deletions {:?}, broken bonds {}, energy error {:.2e}",
            m.damage.damaged_fraction_1, summary.deletions, summary.broken_bonds, summary.max_relative_energy_error
        );
        assert!(m.damage.damaged_fraction_1 > 0.0, "the projectile must damage the plate");
        let broken = summary.broken_bonds;
        match separation {
            "never" => assert_eq!(broken, 0),
            _ => assert!(broken > 0, "{separation}: no bond cut"),
        }
        // The energy gate of docs/MODEL.md §6.
        assert!(summary.max_relative_energy_error < 0.02, "energy error {}", summary.max_relative_energy_error);
    }
}
