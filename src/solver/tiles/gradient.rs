//! Pass 1's pair sums (`kinematics::GradientSums`) in the tiles: each lane gathers over both halves
//! of its row, with the pair weights of both halves kept in its own tile (`refresh_weights`). Nothing
//! is scattered, so the tiles are independent and any thread count gives the
//! same bits. Each pair's terms are those of `GradientSums::add_term`, operation for operation; only
//! the order of a particle's sum differs from the row's: the lanes' pairs by tile offset, then the
//! pairs into other lanes in row order.
//!
//! The sums are kept lane-major, one run of tiles per slab, so that pass 1 reads them in the order of
//! its particles.

use super::{NO_PAIR, PairTiles, TileState, all_zero, set3};
use crate::solver::kinematics::GradientSums;
use crate::solver::reference::ReferencePairs;
use crate::solver::simd::{LANES, Lane, avx2_available, minus, plus, times};
use crate::solver::tensor::Vec3;
use rayon::prelude::*;

/// What pass 1 reads of a tile's particles: apart from pass 2's state, so that the sums stream a
/// third of its bytes.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct MotionState {
    position: [Lane; 3],
    velocity: [Lane; 3],
    reference: [Lane; 3],
}

/// A tile's sums: du_g then dv_g, row-major, lane by lane.
type TileGradient = [Lane; 18];

/// The fixed part of each tile's motion state, its reference positions, as pass 2's state holds them.
pub(super) fn motion_states(state: &[TileState]) -> Vec<MotionState> {
    state.iter().map(|s| MotionState { reference: s.reference, ..MotionState::default() }).collect()
}

impl PairTiles {
    /// Computes every tile's pair sums for this step's positions and drift velocities, for
    /// `gradient_sums_of`. `stale_rows` as for `pair_forces`.
    pub fn sum_gradients(&mut self, bonds: &[Vec<f64>], stale_rows: &mut [bool], position: &[Vec3], velocity: &[Vec3]) {
        self.gather_bonds(bonds, stale_rows);
        self.refresh_weights();
        self.gather_motion(position, velocity);
        // SAFETY: the flag is what `avx2_available()` found on this CPU.
        unsafe { self.tile_gradients(avx2_available()) };
    }

    /// Particle i's pair sums from the last `sum_gradients`, as `GradientSums::add_pair` over its row
    /// would give them up to the order of the sum: the lanes' pairs, then its partners in other lanes.
    /// `pairs` are the ones the tiles were built from.
    /// Tied to `kinematics::gradient_sums` by the test `tiles::tests::the_lanes_give_the_gradient_sums_of_the_rows`.
    #[inline]
    pub fn gradient_sums_of(
        &self,
        pairs: &ReferencePairs,
        i: usize,
        bonds: &[f64],
        volume: &[f64],
        position: &[Vec3],
        velocity: &[Vec3],
    ) -> GradientSums {
        let (t, l) = (self.tile_of[i].0 as usize, self.tile_of[i].1 as usize);
        let mut sums = self.gradient[l * self.run + t];
        let cross = &self.cross_row[self.cross_start[i] as usize..self.cross_start[i + 1] as usize];
        // Most particles have no partner in another lane, and then no row to look up.
        if !cross.is_empty() {
            let row = pairs.of(i);
            for &k in cross {
                sums.add_pair(row, k as usize, bonds[k as usize], volume, position, velocity);
            }
        }
        sums
    }

    /// This step's positions and drift velocities into the tiles.
    pub(super) fn gather_motion(&mut self, position: &[Vec3], velocity: &[Vec3]) {
        let particle_at = &self.particle_at;
        self.motion.par_iter_mut().zip(particle_at).for_each(|(tile, at)| {
            for (l, &i) in at.iter().enumerate().filter(|(_, i)| **i != NO_PAIR) {
                set3(&mut tile.position, l, position[i as usize]);
                set3(&mut tile.velocity, l, velocity[i as usize]);
            }
        });
    }

    /// The pair weights -V_j s_ij W'/R of the tiles whose bonds changed, both halves of their rows:
    /// for tile t, the slots below in `run`'s order, then those above. The slots below come from the
    /// earlier tile, where the pair is stored, which was gathered too (a pair's bond changes in both
    /// rows). Stored per tile so that the sums stream them instead of reaching back into other tiles.
    pub(super) fn refresh_weights(&mut self) {
        let (run, slot_count) = (self.run, self.offset.len());
        let (offset, slots, bond, volume) = (&self.offset, &self.slots, &self.bond, &self.volume);
        let stale = &mut self.weights_stale;
        self.weight.par_chunks_mut(2 * slot_count).zip(stale.par_iter_mut()).enumerate().for_each(
            |(t, (weights, stale))| {
                if !std::mem::take(stale) {
                    return;
                }
                let (below, above) = weights.split_at_mut(slot_count);
                let lane_weight = |w: &mut Lane, partner: Option<usize>, at: usize| {
                    *w = match partner {
                        Some(u) => std::array::from_fn(|l| -volume[u][l] * bond[at][l] * slots[at].dw_over_r[l]),
                        None => [0.0; LANES],
                    };
                };
                for (w, (s, &d)) in below.iter_mut().zip(offset.iter().enumerate().rev()) {
                    let u = t.checked_sub(d);
                    lane_weight(w, u, u.map_or(0, |u| u * slot_count + s));
                }
                for (w, (s, &d)) in above.iter_mut().zip(offset.iter().enumerate()) {
                    lane_weight(w, (t + d < run).then_some(t + d), t * slot_count + s);
                }
            },
        );
    }

    /// # Safety
    /// `avx2` may be true only where `avx2_available()` is.
    pub(super) unsafe fn tile_gradients(&mut self, avx2: bool) {
        let job = GradientJob { offset: &self.offset, weight: &self.weight, motion: &self.motion };
        // Lane-major, so that pass 1 reads each slab's sums in its particles' order.
        let lanes: Vec<_> = self.gradient.chunks_mut(self.run).map(|lane| lane.par_chunks_mut(CHUNK)).collect();
        let [a, b, c, d]: [_; LANES] = lanes.try_into().expect("one run of tiles per lane");
        a.zip(b).zip(c).zip(d).enumerate().for_each(|(k, (((a, b), c), d))| {
            let mut out = [a, b, c, d];
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `avx2` is true only where `avx2_available()` found AVX2 (the caller's contract).
                return unsafe { job.run_avx2(CHUNK * k, &mut out) };
            }
            let _ = avx2;
            job.run(CHUNK * k, &mut out);
        });
    }
}

/// Tiles per task of the sums.
const CHUNK: usize = 256;

/// What the tiles' sums read.
struct GradientJob<'a> {
    offset: &'a [usize],
    weight: &'a [Lane],
    motion: &'a [MotionState],
}

impl GradientJob<'_> {
    /// The same code built for AVX2; the same operations, and so the same bits (no fused multiply-add).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&self, first: usize, out: &mut [&mut [GradientSums]; LANES]) {
        self.run(first, out)
    }

    /// The sums of tiles first.. into `out`: the slots below (offsets descending), then above.
    #[inline(always)]
    fn run(&self, first: usize, out: &mut [&mut [GradientSums]; LANES]) {
        let slot_count = self.offset.len();
        // The chunk's sums tile by tile, then into the lanes' runs: stored into the lanes at once,
        // the accumulators lived in memory and the compiler vectorised across the components
        // instead of the lanes, at 1.2-1.5 times the cost.
        let mut tiles = [[[0.0; LANES]; 18]; CHUNK];
        for (t, sums) in (first..first + out[0].len()).zip(&mut tiles) {
            let own = &self.motion[t];
            let weights = &self.weight[2 * t * slot_count..2 * (t + 1) * slot_count];
            let (below, above) = weights.split_at(slot_count);
            let mut acc = [[0.0; LANES]; 18];
            // A slot whose partner tile lies beyond the run has all its weights 0 (`refresh_weights`).
            for (w, &d) in below.iter().zip(self.offset.iter().rev()) {
                if !all_zero(w) {
                    debug_assert!(d <= t);
                    add_lanes(&mut acc, own, &self.motion[t - d], w);
                }
            }
            for (w, &d) in above.iter().zip(self.offset) {
                if !all_zero(w) {
                    debug_assert!(t + d < self.motion.len());
                    add_lanes(&mut acc, own, &self.motion[t + d], w);
                }
            }
            *sums = acc;
        }
        for (l, lane) in out.iter_mut().enumerate() {
            for (sums, tile) in lane.iter_mut().zip(&tiles) {
                *sums = GradientSums {
                    du_g: std::array::from_fn(|a| std::array::from_fn(|b| tile[3 * a + b][l])),
                    dv_g: std::array::from_fn(|a| std::array::from_fn(|b| tile[9 + 3 * a + b][l])),
                };
            }
        }
    }
}

/// One slot's pairs into the lanes' sums: in lane l the operations of `GradientSums::add_term` for
/// the pair of particle `own` l and its partner `other` l, whose weight -V_j s_ij W'/R is `weight`
/// (`refresh_weights`). A lane without a pair has weight +-0 and, for a finite state, adds +-0, which
/// leaves a sum as it was (a sum that starts at +0 is never -0); a non-finite state aborts the step
/// either way. A change to one of the two must go into both.
/// Tied to `GradientSums::add_term` by the test `tiles::tests::the_lanes_give_the_gradient_sums_of_the_rows`.
#[inline(always)]
fn add_lanes(acc: &mut TileGradient, own: &MotionState, other: &MotionState, weight: &Lane) {
    let w = *weight;
    let dx0: [Lane; 3] = std::array::from_fn(|a| minus(other.reference[a], own.reference[a]));
    let weighted = dx0.map(|x| times(w, x));
    // u_j - u_i = (x_j - x_i) - X_ij
    let du: [Lane; 3] = std::array::from_fn(|a| minus(minus(other.position[a], own.position[a]), dx0[a]));
    let dv: [Lane; 3] = std::array::from_fn(|a| minus(other.velocity[a], own.velocity[a]));
    for k in 0..3 {
        for m in 0..3 {
            acc[3 * k + m] = plus(acc[3 * k + m], times(du[k], weighted[m]));
            acc[9 + 3 * k + m] = plus(acc[9 + 3 * k + m], times(dv[k], weighted[m]));
        }
    }
}
