//! Reference-configuration data, computed once per reference configuration (total-Lagrangian; again
//! at a reference update, docs/MODEL.md §1): per-pair kernel values and gradients, and the
//! corrected-gradient shape matrices B_i = K_i^-1. B_i is recomputed for a particle whose bonds
//! change. Does not advance anything in time.

use super::kernel::Kernel;
use super::neighbours::NeighbourList;
use super::tensor::{Mat3, Vec3, norm, scale, sub};
use rayon::prelude::*;

/// Reference pair data in CSR rows, one row per particle, same layout as the neighbour list
/// (ascending j), stored as one array per quantity so that each pass streams only what it reads.
/// X_ij = X_j - X_i is not stored: it is recomputed from the reference positions, which gives the
/// same bits as storing it and halves the bytes a pass streams per pair.
#[derive(Clone, Debug)]
pub struct ReferencePairs {
    pub offsets: Vec<usize>,
    /// Partner j of each directed pair.
    partner: Vec<u32>,
    /// W'(|X_ij|) / |X_ij| (1/m^5); the uncorrected gradient is g_ij = (W'/R) X_ij = -grad_i W_ij.
    dw_over_r: Vec<f64>,
    /// |X_ij| (m).
    r0: Vec<f64>,
    /// W / (R^2 + 0.01 H^2) (1/m^5), the hourglass spring's reference weight.
    hourglass_weight: Vec<f64>,
    /// The reference positions X the pairs were built from.
    reference: Vec<Vec3>,
    /// Per row, the position of the first partner j > i: the upper half the pair forces run over.
    upper: Vec<u32>,
    /// Particles per block of the deterministic scatter: at least 1/SPAN_BLOCKS of the largest j - i
    /// of a pair.
    block_size: usize,
    /// The largest j - i of a pair.
    span: usize,
}

/// Row i of the reference pairs.
#[derive(Clone, Copy, Debug)]
pub struct PairRow<'a> {
    pub i: usize,
    pub partner: &'a [u32],
    pub dw_over_r: &'a [f64],
    pub r0: &'a [f64],
    pub hourglass_weight: &'a [f64],
    /// All reference positions (indexed by particle, not by pair).
    pub reference: &'a [Vec3],
}

impl PairRow<'_> {
    pub fn len(&self) -> usize {
        self.partner.len()
    }

    pub fn is_empty(&self) -> bool {
        self.partner.is_empty()
    }

    /// X_ij = X_j - X_i of the row's k-th pair (m).
    #[inline(always)]
    pub fn dx0(&self, k: usize) -> Vec3 {
        sub(self.reference[self.partner[k] as usize], self.reference[self.i])
    }

    /// Where partner j sits in the row, if it is one.
    pub fn find(&self, j: usize) -> Option<usize> {
        self.partner.binary_search(&(j as u32)).ok()
    }
}

/// Smallest scatter block, so that a short index span does not make blocks too small to be worth a task.
const MIN_BLOCK: usize = 1024;

/// Scatter blocks per pair span: a block's pairs reach at most this many blocks beyond it. With one
/// block per span the paper's 81,000 particles made 5 blocks, too few to share among threads.
const SPAN_BLOCKS: usize = 4;

impl ReferencePairs {
    pub fn build(position: &[Vec3], neighbours: &NeighbourList, kernel: &Kernel) -> ReferencePairs {
        let support = kernel.support();
        let scalars: Vec<(f64, f64, f64)> = (0..position.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                neighbours.of(i).iter().map(move |&j| {
                    let r0 = norm(sub(position[j as usize], position[i]));
                    let (w, dw) = kernel.value_and_derivative(r0);
                    (dw / r0, r0, w / (r0 * r0 + 0.01 * support * support))
                })
            })
            .collect();
        let upper =
            (0..position.len()).map(|i| neighbours.of(i).partition_point(|&j| (j as usize) < i) as u32).collect();
        let span =
            (0..position.len()).flat_map(|i| neighbours.of(i).last().map(|&j| (j as usize).saturating_sub(i))).max();
        let span = span.unwrap_or(0);
        let block_size = span.div_ceil(SPAN_BLOCKS).max(MIN_BLOCK);
        ReferencePairs {
            offsets: neighbours.offsets.clone(),
            partner: neighbours.partners.clone(),
            dw_over_r: scalars.iter().map(|s| s.0).collect(),
            r0: scalars.iter().map(|s| s.1).collect(),
            hourglass_weight: scalars.iter().map(|s| s.2).collect(),
            reference: position.to_vec(),
            upper,
            block_size,
            span,
        }
    }

    pub fn of(&self, i: usize) -> PairRow<'_> {
        let rows = self.offsets[i]..self.offsets[i + 1];
        PairRow {
            i,
            partner: &self.partner[rows.clone()],
            dw_over_r: &self.dw_over_r[rows.clone()],
            r0: &self.r0[rows.clone()],
            hourglass_weight: &self.hourglass_weight[rows],
            reference: &self.reference,
        }
    }

    /// The reference positions X the pairs were built from.
    pub fn reference(&self) -> &[Vec3] {
        &self.reference
    }

    /// Where the partners j > i start in row i.
    pub fn upper_start(&self, i: usize) -> usize {
        self.upper[i] as usize
    }

    /// Particles per scatter block.
    pub fn block_size(&self) -> usize {
        self.block_size
    }

    /// How many blocks beyond its own a block's pairs reach at most.
    pub fn block_reach(&self) -> usize {
        self.span.div_ceil(self.block_size)
    }
}

/// Intact bonds: every pair at full weight.
pub fn intact_bonds(pairs: &ReferencePairs) -> Vec<Vec<f64>> {
    (0..pairs.offsets.len() - 1).map(|i| vec![1.0; pairs.of(i).len()]).collect()
}

/// K_i = -Σ_j s_ij V_j X_ij ⊗ g_ij, s_ij the bond weight: the moment matrix whose inverse corrects the kernel gradient so that
/// the deformation gradient is exact for affine motion whatever the volumes V_j (and whatever
/// rounding the stored g_ij carries, since F uses the same g_ij). Accumulated in the same form as
/// `kinematics::GradientSums` (and in the same order as its rows; the lanes of `tiles` sum in
/// another).
pub fn shape_matrix(row: PairRow, bonds: &[f64], volume: &[f64]) -> Mat3 {
    let mut k = [[0.0; 3]; 3];
    for (p, &bond) in bonds.iter().enumerate() {
        let dx0 = row.dx0(p);
        let weighted = scale(-volume[row.partner[p] as usize] * bond * row.dw_over_r[p], dx0);
        for (k_row, x) in k.iter_mut().zip(dx0) {
            for (v, g) in k_row.iter_mut().zip(weighted) {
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
