//! Reference-configuration data, computed once per run (total-Lagrangian): per-pair kernel values and
//! gradients, and the corrected-gradient shape matrices B_i = K_i^-1. Recomputed only for a particle
//! whose bonds change. Does not advance anything in time.

use super::kernel::Kernel;
use super::neighbours::NeighbourList;
use super::tensor::{Mat3, Vec3, norm, scale, sub};
use rayon::prelude::*;

/// One directed reference pair (i, j), stored in i's row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferencePair {
    /// Partner index j.
    pub j: u32,
    /// X_ij = X_j - X_i (m).
    pub dx0: Vec3,
    /// |X_ij| (m).
    pub r0: f64,
    /// W(|X_ij|) (1/m^3).
    pub w: f64,
    /// W'(|X_ij|) / |X_ij| (1/m^5); the uncorrected gradient is g_ij = (W'/R) X_ij = -grad_i W_ij.
    pub dw_over_r: f64,
    /// W / (R^2 + 0.01 H^2) (1/m^5), the hourglass spring's reference weight.
    pub hourglass_weight: f64,
}

impl ReferencePair {
    /// The uncorrected reference kernel gradient g_ij (1/m^4).
    pub fn gradient(&self) -> Vec3 {
        scale(self.dw_over_r, self.dx0)
    }
}

/// Pair data in CSR rows, one row per particle, same layout as the neighbour list (ascending j).
#[derive(Clone, Debug)]
pub struct ReferencePairs {
    pub offsets: Vec<usize>,
    pub pairs: Vec<ReferencePair>,
    /// Per row, the position of the first partner j > i: the upper half the pair forces run over.
    upper: Vec<u32>,
    /// Particles per block of the deterministic scatter: at least the largest j - i of a pair.
    block_size: usize,
}

/// Smallest scatter block, so that a short index span does not make blocks too small to be worth a task.
const MIN_BLOCK: usize = 1024;

impl ReferencePairs {
    pub fn build(position: &[Vec3], neighbours: &NeighbourList, kernel: &Kernel) -> ReferencePairs {
        let support = kernel.support();
        let pairs = (0..position.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                neighbours.of(i).iter().map(move |&j| {
                    let dx0 = sub(position[j as usize], position[i]);
                    let r0 = norm(dx0);
                    let (w, dw) = kernel.value_and_derivative(r0);
                    let hourglass_weight = w / (r0 * r0 + 0.01 * support * support);
                    ReferencePair { j, dx0, r0, w, dw_over_r: dw / r0, hourglass_weight }
                })
            })
            .collect();
        let upper =
            (0..position.len()).map(|i| neighbours.of(i).partition_point(|&j| (j as usize) < i) as u32).collect();
        let span =
            (0..position.len()).flat_map(|i| neighbours.of(i).last().map(|&j| (j as usize).saturating_sub(i))).max();
        let block_size = span.unwrap_or(0).max(MIN_BLOCK);
        ReferencePairs { offsets: neighbours.offsets.clone(), pairs, upper, block_size }
    }

    pub fn of(&self, i: usize) -> &[ReferencePair] {
        &self.pairs[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Where the partners j > i start in row i.
    pub fn upper_start(&self, i: usize) -> usize {
        self.upper[i] as usize
    }

    /// Particles per scatter block; no pair spans more than one block boundary.
    pub fn block_size(&self) -> usize {
        self.block_size
    }
}

/// Intact bonds: every pair at full weight.
pub fn intact_bonds(pairs: &ReferencePairs) -> Vec<Vec<f64>> {
    (0..pairs.offsets.len() - 1).map(|i| vec![1.0; pairs.of(i).len()]).collect()
}

/// K_i = -Σ_j s_ij V_j X_ij ⊗ g_ij, s_ij the bond weight: the moment matrix whose inverse corrects the kernel gradient so that
/// the deformation gradient is exact for affine motion whatever the volumes V_j (and whatever
/// rounding the stored g_ij carries, since F uses the same g_ij). Accumulated in the same order and
/// form as `kinematics::deformation_gradient`.
pub fn shape_matrix(pairs: &[ReferencePair], bonds: &[f64], volume: &[f64]) -> Mat3 {
    let mut k = [[0.0; 3]; 3];
    for (p, &bond) in pairs.iter().zip(bonds) {
        let weighted = scale(-volume[p.j as usize] * bond * p.dw_over_r, p.dx0);
        for (row, x) in k.iter_mut().zip(p.dx0) {
            for (v, g) in row.iter_mut().zip(weighted) {
                *v += x * g;
            }
        }
    }
    Mat3(k)
}

/// B_i for every particle: K_i^-1 with correction, I without. Fails with the first particle whose
/// neighbourhood is degenerate (K_i singular: all partners in a plane or none at all).
pub fn shape_inverses(
    pairs: &ReferencePairs,
    bonds: &[Vec<f64>],
    volume: &[f64],
    correction: bool,
) -> Result<Vec<Mat3>, usize> {
    let n = volume.len();
    if !correction {
        return Ok(vec![Mat3::IDENTITY; n]);
    }
    let inverses: Vec<Option<Mat3>> =
        (0..n).into_par_iter().map(|i| shape_matrix(pairs.of(i), &bonds[i], volume).inverse()).collect();
    inverses.into_iter().enumerate().map(|(i, b)| b.ok_or(i)).collect()
}
