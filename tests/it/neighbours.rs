//! Reference neighbour lists against a naive O(n^2) search, and the lattice counts of docs/MODEL.md §1.

use heterosph::solver::neighbours::NeighbourList;
use heterosph::solver::tensor::Vec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn lattice(counts: [usize; 3], spacing: f64) -> Vec<Vec3> {
    let mut points = Vec::new();
    for k in 0..counts[2] {
        for j in 0..counts[1] {
            for i in 0..counts[0] {
                points.push([i, j, k].map(|c| (c as f64 + 0.5) * spacing));
            }
        }
    }
    points
}

#[test]
fn cell_grid_equals_naive_search_on_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let points: Vec<Vec3> = (0..1500).map(|_| [0.3, 0.2, 0.1].map(|l| l * rng.random::<f64>())).collect();
    for support in [0.01, 0.037, 0.2] {
        let fast = NeighbourList::build(&points, support);
        assert_eq!(fast, NeighbourList::build_naive(&points, support), "support {support}");
        assert!(!fast.partners.is_empty());
    }
}

#[test]
fn cell_grid_equals_naive_search_on_a_lattice() {
    let points = lattice([12, 9, 7], 0.005);
    for kappa in [0.75, 1.2, 1.5, 2.0] {
        let support = 2.0 * kappa * 0.005;
        assert_eq!(
            NeighbourList::build(&points, support),
            NeighbourList::build_naive(&points, support),
            "kappa {kappa}"
        );
    }
}

#[test]
fn paper_lattice_has_the_expected_neighbour_counts() {
    // 90 x 90 x 10 particles at 5 mm, kappa 1.2: support 2.4 dx takes the shells at 1, √2, √3, 2, √5 dx.
    let spacing = 0.005;
    let points = lattice([90, 90, 10], spacing);
    let list = NeighbourList::build(&points, 2.0 * 1.2 * spacing);
    let interior = 5 * 90 * 90 + 45 * 90 + 45;
    assert_eq!(list.of(interior).len(), 6 + 12 + 8 + 6 + 24);
    // Independent count: each lattice offset o inside the support pairs Π_a (N_a - |o_a|) particles.
    let mut expected = 0;
    for a in -2i64..=2 {
        for b in -2i64..=2 {
            for c in -2i64..=2 {
                let d2 = (a * a + b * b + c * c) as f64;
                if d2 > 0.0 && d2 < 2.4 * 2.4 {
                    expected += (90 - a.abs()) * (90 - b.abs()) * (10 - c.abs());
                }
            }
        }
    }
    assert_eq!(list.partners.len() as i64, expected, "directed pairs (4.09 M)");
    assert_eq!((list.mean_count() * 10.0).round() / 10.0, 50.4);
}

#[test]
fn a_search_among_some_particles_is_the_full_search_without_the_others() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut points: Vec<Vec3> = (0..800).map(|_| [0.1, 0.08, 0.05].map(|l| l * rng.random::<f64>())).collect();
    let include: Vec<bool> = (0..points.len()).map(|i| i % 3 != 1).collect();
    // The excluded particles flown far off: they must neither appear nor stretch the grid.
    for (p, _) in points.iter_mut().zip(&include).filter(|(_, keep)| !**keep) {
        p[0] += 1e3;
    }
    let support = 0.012;
    let among = NeighbourList::build_among(&points, support, &include);
    let full = NeighbourList::build_naive(&points, support);
    for i in 0..points.len() {
        let expected: Vec<u32> =
            if include[i] { full.of(i).iter().copied().filter(|&j| include[j as usize]).collect() } else { vec![] };
        assert_eq!(among.of(i), expected.as_slice(), "particle {i}");
    }
    assert!(among.partners.len() > 1000, "{} pairs", among.partners.len());
}
