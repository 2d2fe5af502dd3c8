//! Patch tests: the corrected deformation gradient and its rate are exact for affine fields whatever
//! the particle volumes and positions (docs/MODEL.md §1), which the paper's weight heterogeneity and
//! the jittered packings rely on.

use heterosph::lattice::{Lattice, Packing};
use heterosph::solver::kernel::{Kernel, KernelKind};
use heterosph::solver::kinematics::deformation_gradient;
use heterosph::solver::neighbours::NeighbourList;
use heterosph::solver::reference::{ReferencePairs, intact_bonds, shape_inverses};
use heterosph::solver::tensor::{Mat3, Vec3, add};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn affine_motion_gives_exact_deformation_gradient_with_random_volumes() {
    let spacing = 0.005;
    let lattice = Lattice { origin: [0.0; 3], counts: [10, 10, 10], spacing };
    let a = Mat3([[0.02, -0.05, 0.01], [0.03, -0.01, 0.04], [-0.02, 0.06, 0.015]]);
    let rate = Mat3([[120.0, -30.0, 5.0], [10.0, -80.0, 45.0], [-60.0, 25.0, 15.0]]);
    let translation: Vec3 = [1e-4, -2e-4, 3e-4];
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    // On the lattice's sites, on the most irregular packing a scene may ask for ([block]
    // jitter_spacings = 0.25), and on the lattice turned by 30 degrees and cut to the block (ragged
    // faces): the correction makes F exact whatever the particles' arrangement.
    let turned = Packing { angle: 30f64.to_radians(), ..Packing::default() };
    for packing in [Packing::default(), Packing { jitter: 0.25, seed: 3, angle: 0.0 }, turned] {
        let reference = packing.positions(&lattice);
        // Volumes oscillated by up to ±90 %, as the paper's strongest mass oscillation.
        let volume: Vec<f64> =
            reference.iter().map(|_| spacing.powi(3) * (1.0 + 0.9 * (2.0 * rng.random::<f64>() - 1.0))).collect();
        let position: Vec<Vec3> = reference.iter().map(|&x| add(add(x, a.mul_vec(x)), translation)).collect();
        let velocity: Vec<Vec3> = reference.iter().map(|&x| add(rate.mul_vec(x), [3.0, 1.0, -2.0])).collect();

        for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
            let kernel = Kernel::new(kind, 1.2 * spacing);
            let neighbours = NeighbourList::build(&reference, kernel.support());
            let pairs = ReferencePairs::build(&reference, &neighbours, &kernel);
            // Random bond weights too, as damage leaves them: F stays exact for any positive weights.
            let mut bonds = intact_bonds(&pairs);
            bonds.iter_mut().flatten().for_each(|s| *s = 0.05 + 0.95 * rng.random::<f64>());
            let b = shape_inverses(&pairs, &bonds, &volume, true).unwrap();
            let mut worst = (0.0f64, 0.0f64);
            for (i, b_i) in b.iter().enumerate() {
                let (f, f_rate) = deformation_gradient(pairs.of(i), &bonds[i], &volume, &position, &velocity, b_i);
                worst.0 = worst.0.max((f - (Mat3::IDENTITY + a)).norm());
                worst.1 = worst.1.max((f_rate - rate).norm() / rate.norm());
            }
            // 1e-12 (the bound): the sums cancel to round-off, ~1e-14 here, corners included.
            assert!(worst.0 < 1e-12, "{kind:?}, {packing:?}: |F - (I + A)| = {:e}", worst.0);
            assert!(worst.1 < 1e-12, "{kind:?}, {packing:?}: |Fdot - L| / |L| = {:e}", worst.1);
        }
    }
}

#[test]
fn uncorrected_gradient_is_exact_only_in_the_uniform_interior() {
    // Without the correction, F is exact only where the neighbourhood is complete and the volumes
    // equal those of the lattice; this pins that the switch really turns the correction off.
    let spacing = 1.0;
    let mut reference = Vec::new();
    for k in 0..9 {
        for j in 0..9 {
            for i in 0..9 {
                reference.push([i, j, k].map(|c| c as f64 * spacing));
            }
        }
    }
    let volume = vec![1.0; reference.len()];
    let a = Mat3([[0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    let position: Vec<Vec3> = reference.iter().map(|&x| add(x, a.mul_vec(x))).collect();
    let kernel = Kernel::new(KernelKind::CubicSpline, 1.2 * spacing);
    let pairs = ReferencePairs::build(&reference, &NeighbourList::build(&reference, kernel.support()), &kernel);
    let bonds = intact_bonds(&pairs);
    let b = shape_inverses(&pairs, &bonds, &volume, false).unwrap();
    let zero = vec![[0.0; 3]; reference.len()];
    let centre = 4 * 81 + 4 * 9 + 4;
    let (f_centre, _) = deformation_gradient(pairs.of(centre), &bonds[centre], &volume, &position, &zero, &b[centre]);
    let (f_corner, _) = deformation_gradient(pairs.of(0), &bonds[0], &volume, &position, &zero, &b[0]);
    // In the interior the lattice sum Σ V (-W'/R) X X is I to the kernel's discretisation error (~1 %).
    assert!((f_centre - (Mat3::IDENTITY + a)).norm() < 0.02 * a.norm());
    // At a corner a third of the neighbourhood is missing: the uncorrected F is far off.
    assert!((f_corner - (Mat3::IDENTITY + a)).norm() > 0.3 * a.norm());
}
