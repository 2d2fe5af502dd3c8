//! The comminuted zone's pairs in the current configuration: a Verlet list of candidates (every
//! pair with a comminuted particle within the list radius, the support's largest value plus a
//! skin), rebuilt only when a particle has moved half the skin or the zone has changed, and each
//! step's interacting pairs drawn from it and from the border particles' bonds.

use crate::solver::tensor::{Vec3, dot, sub};
use rayon::prelude::*;

/// Bits of a cell key per axis (x lowest), as in `collision`.
const AXIS_BITS: u32 = 21;

/// Cells this far from the origin or further are out of reach (kilometres away at any spacing):
/// their particles find no candidates.
const CELL_RANGE: i64 = (1 << (AXIS_BITS - 1)) - 1;

fn key(c: [i64; 3]) -> u64 {
    let [x, y, z] = c.map(|v| (v + CELL_RANGE) as u64);
    (z << (2 * AXIS_BITS)) | (y << AXIS_BITS) | x
}

/// The candidate pairs (a < b, at least one comminuted) and where the particles were when they
/// were found.
#[derive(Clone, Debug, Default)]
pub struct Candidates {
    pub pairs: Vec<(u32, u32)>,
    /// Positions of every particle at the last build (empty before the first).
    built_at: Vec<Vec3>,
    /// The zone's generation (its count of conversions) at the last build.
    generation: u64,
    /// How often the list was built.
    pub builds: u64,
}

impl Candidates {
    /// Whether the list no longer holds every pair within `radius - skin`: the zone changed, or a
    /// particle moved more than half the skin since the build (two such approach by at most the skin).
    pub fn stale(&self, position: &[Vec3], generation: u64, skin: f64) -> bool {
        if self.built_at.len() != position.len() || generation != self.generation {
            return true;
        }
        let limit = 0.25 * skin * skin;
        (position, &self.built_at).into_par_iter().any(|(x, x0)| {
            let d = sub(*x, *x0);
            // NaN moves count as moved: the run's own checks report them.
            let moved = dot(d, d);
            moved > limit || moved.is_nan()
        })
    }

    /// Finds every pair within `radius` of which one particle is comminuted (`member`) and the
    /// other comminuted or in `include` (the intact body). Sorted, so deterministic whatever the
    /// thread count.
    pub fn build(&mut self, position: &[Vec3], member: &[bool], include: &[bool], radius: f64, generation: u64) {
        self.built_at.clear();
        self.built_at.extend_from_slice(position);
        self.generation = generation;
        self.builds += 1;
        self.pairs.clear();
        let cell_of = |x: &Vec3| -> Option<[i64; 3]> {
            let c = x.map(|v| (v / radius).floor());
            c.iter().all(|v| v.abs() < CELL_RANGE as f64).then(|| c.map(|v| v as i64))
        };
        // The cells within one of a comminuted particle's, and the particles in them.
        let mut near: Vec<u64> = (0..position.len())
            .filter(|&i| member[i])
            .filter_map(|i| cell_of(&position[i]))
            .flat_map(|[cx, cy, cz]| (0..27).map(move |k| key([cx + k % 3 - 1, cy + (k / 3) % 3 - 1, cz + k / 9 - 1])))
            .collect();
        if near.is_empty() {
            return;
        }
        near.sort_unstable();
        near.dedup();
        let mut cells: Vec<(u64, u32)> = (0..position.len())
            .into_par_iter()
            .filter(|&i| member[i] || include[i])
            .filter_map(|i| {
                let k = key(cell_of(&position[i])?);
                near.binary_search(&k).is_ok().then_some((k, i as u32))
            })
            .collect();
        cells.sort_unstable();
        let reach = radius * radius;
        let mut pairs: Vec<(u32, u32)> = (0..position.len())
            .into_par_iter()
            .filter(|&a| member[a])
            .flat_map_iter(|a| {
                let mut found = Vec::new();
                let Some([cx, cy, cz]) = cell_of(&position[a]) else { return found };
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        let (first, last) = (key([cx - 1, cy + dy, cz + dz]), key([cx + 1, cy + dy, cz + dz]));
                        let start = cells.partition_point(|&(c, _)| c < first);
                        for &(_, b) in cells[start..].iter().take_while(|&&(c, _)| c <= last) {
                            let b = b as usize;
                            // A pair of two comminuted particles is taken from its lower index.
                            if b == a || (member[b] && b < a) {
                                continue;
                            }
                            let d = sub(position[b], position[a]);
                            if dot(d, d) < reach {
                                found.push((a.min(b) as u32, a.max(b) as u32));
                            }
                        }
                    }
                }
                found
            })
            .collect();
        pairs.sort_unstable();
        self.pairs = pairs;
    }
}

/// One pair of the current configuration, with what its step needs: which ends' stresses act on
/// it (an end acts where the other end is in its velocity gradient), its geometry and kernel.
#[derive(Clone, Copy, Debug, Default)]
pub struct CurrentPair {
    pub a: u32,
    pub b: u32,
    pub a_acts: bool,
    pub b_acts: bool,
    /// A pair with a comminuted end: it has the current configuration's artificial viscosity. A
    /// bonded pair of intact particles has the total-Lagrangian one, in `forces`.
    pub comminuted: bool,
    /// x_b - x_a (m), its length (m), the pair's support H_ab = 2 (h_a + h_b) / 2 (m) and the kernel
    /// slope W'(r) at the pair's smoothing length (1/m^4).
    pub dx: Vec3,
    pub r: f64,
    pub support: f64,
    pub slope: f64,
}

/// The current-mode particles' rows: for each, the pairs in which its stress acts, in pair order.
#[derive(Clone, Debug, Default)]
pub struct Rows {
    /// Row k (the k-th current-mode particle) is `pairs[offsets[k]..offsets[k + 1]]`.
    pub offsets: Vec<u32>,
    pub pairs: Vec<u32>,
}

impl Rows {
    pub fn of(&self, k: usize) -> &[u32] {
        &self.pairs[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// The rows of the particles whose slot (`slot[i]`, u32::MAX for none) is given, from the pairs
    /// in their order.
    pub fn build(&mut self, pairs: &[CurrentPair], slot: &[u32], count: usize) {
        self.offsets.clear();
        self.offsets.resize(count + 1, 0);
        let ends = |p: &CurrentPair| [(p.a, p.a_acts), (p.b, p.b_acts)];
        for p in pairs {
            for (i, acts) in ends(p) {
                if acts {
                    self.offsets[slot[i as usize] as usize + 1] += 1;
                }
            }
        }
        for k in 0..count {
            self.offsets[k + 1] += self.offsets[k];
        }
        let mut fill: Vec<u32> = self.offsets[..count].to_vec();
        self.pairs.clear();
        self.pairs.resize(self.offsets[count] as usize, 0);
        for (n, p) in pairs.iter().enumerate() {
            for (i, acts) in ends(p) {
                if acts {
                    let k = slot[i as usize] as usize;
                    self.pairs[fill[k] as usize] = n as u32;
                    fill[k] += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_candidates_are_every_pair_with_a_comminuted_end_within_the_radius() {
        // A jittered 8^3 cloud, every fifth particle comminuted, a few outside the body, against an
        // all-pairs search.
        let mut state = 99u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let x: Vec<Vec3> = (0..512)
            .map(|k| [(k % 8) as f64, ((k / 8) % 8) as f64, (k / 64) as f64].map(|v| v + 0.3 * uniform()))
            .collect();
        let member: Vec<bool> = (0..512).map(|k| k % 5 == 0).collect();
        let include: Vec<bool> = (0..512).map(|k| k % 7 != 3).collect();
        let radius = 2.5;
        let mut c = Candidates::default();
        c.build(&x, &member, &include, radius, 1);
        let mut direct = Vec::new();
        for a in 0..512 {
            for b in a + 1..512 {
                let d = sub(x[b], x[a]);
                let ends = (member[a] && (member[b] || include[b])) || (member[b] && include[a]);
                if ends && dot(d, d) < radius * radius {
                    direct.push((a as u32, b as u32));
                }
            }
        }
        assert!(direct.len() > 1000, "{} pairs", direct.len());
        assert_eq!(c.pairs, direct);
        assert!(!c.stale(&x, 1, 0.2), "nothing moved");
        assert!(c.stale(&x, 2, 0.2), "the zone changed");
        let mut moved = x.clone();
        moved[17][2] += 0.11;
        assert!(c.stale(&moved, 1, 0.2), "a particle moved more than half the skin");
    }
}
