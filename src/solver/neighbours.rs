//! Reference neighbour lists (built once per reference configuration, total-Lagrangian) in CSR layout,
//! sorted by partner index.
//! Uses a uniform cell grid of cell size H. Does not evaluate kernels or forces.

use super::tensor::{Vec3, dot, sub};
use rayon::prelude::*;

/// For each particle i, the partners j != i with |X_j - X_i| < support, ascending in j.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NeighbourList {
    /// Row starts: partners of i are `partners[offsets[i]..offsets[i + 1]]`.
    pub offsets: Vec<usize>,
    pub partners: Vec<u32>,
}

impl NeighbourList {
    pub fn of(&self, i: usize) -> &[u32] {
        &self.partners[self.offsets[i]..self.offsets[i + 1]]
    }

    pub fn particle_count(&self) -> usize {
        self.offsets.len() - 1
    }

    pub fn mean_count(&self) -> f64 {
        self.partners.len() as f64 / self.particle_count().max(1) as f64
    }

    /// Builds the list with a cell grid of cell size `support`; O(n) for bounded density.
    pub fn build(positions: &[Vec3], support: f64) -> NeighbourList {
        let grid = CellGrid::new(positions, support);
        let support_sq = support * support;
        let rows: Vec<Vec<u32>> = (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut row = Vec::new();
                let c = grid.cell_of(positions[i]);
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let Some(cell) = grid.index([c[0] + dx, c[1] + dy, c[2] + dz]) else {
                                continue;
                            };
                            for &j in grid.members(cell) {
                                if j as usize != i && within(positions, i, j as usize, support_sq) {
                                    row.push(j);
                                }
                            }
                        }
                    }
                }
                row.sort_unstable();
                row
            })
            .collect();
        from_rows(rows)
    }

    /// `build` over the particles marked in `include` alone, in the indices of all: an excluded
    /// particle has no partners and is no one's. Debris flown far from the body then does not
    /// stretch the cell grid.
    pub fn build_among(positions: &[Vec3], support: f64, include: &[bool]) -> NeighbourList {
        let kept: Vec<u32> = (0..positions.len() as u32).filter(|&i| include[i as usize]).collect();
        let compact: Vec<Vec3> = kept.iter().map(|&i| positions[i as usize]).collect();
        let inner = NeighbourList::build(&compact, support);
        // The kept indices ascend, so the rows stay sorted.
        let mut rows = vec![Vec::new(); positions.len()];
        for (k, &i) in kept.iter().enumerate() {
            rows[i as usize] = inner.of(k).iter().map(|&j| kept[j as usize]).collect();
        }
        from_rows(rows)
    }

    /// The O(n^2) reference search the cell grid is checked against.
    pub fn build_naive(positions: &[Vec3], support: f64) -> NeighbourList {
        let support_sq = support * support;
        let rows = (0..positions.len())
            .map(|i| {
                (0..positions.len())
                    .filter(|&j| j != i && within(positions, i, j, support_sq))
                    .map(|j| j as u32)
                    .collect()
            })
            .collect();
        from_rows(rows)
    }
}

fn within(positions: &[Vec3], i: usize, j: usize, support_sq: f64) -> bool {
    let d = sub(positions[j], positions[i]);
    dot(d, d) < support_sq
}

fn from_rows(rows: Vec<Vec<u32>>) -> NeighbourList {
    let mut offsets = Vec::with_capacity(rows.len() + 1);
    offsets.push(0);
    let mut partners = Vec::with_capacity(rows.iter().map(Vec::len).sum());
    for row in rows {
        partners.extend_from_slice(&row);
        offsets.push(partners.len());
    }
    NeighbourList { offsets, partners }
}

/// Particles binned into cubic cells; members of a cell are contiguous and in ascending order.
struct CellGrid {
    lower: Vec3,
    cell_size: f64,
    dims: [i64; 3],
    cell_start: Vec<usize>,
    sorted: Vec<u32>,
}

impl CellGrid {
    fn new(positions: &[Vec3], cell_size: f64) -> CellGrid {
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        for p in positions {
            for a in 0..3 {
                lower[a] = lower[a].min(p[a]);
                upper[a] = upper[a].max(p[a]);
            }
        }
        if positions.is_empty() {
            lower = [0.0; 3];
            upper = [0.0; 3];
        }
        let dims = [0, 1, 2].map(|a| ((upper[a] - lower[a]) / cell_size).floor() as i64 + 1);
        let mut grid = CellGrid { lower, cell_size, dims, cell_start: Vec::new(), sorted: Vec::new() };
        let cell_count = (dims[0] * dims[1] * dims[2]) as usize;
        let cells: Vec<usize> =
            positions.iter().map(|&p| grid.index(grid.cell_of(p)).expect("position inside its own grid")).collect();
        let mut counts = vec![0usize; cell_count + 1];
        for &c in &cells {
            counts[c + 1] += 1;
        }
        for c in 0..cell_count {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut sorted = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            sorted[fill[c]] = i as u32;
            fill[c] += 1;
        }
        grid.cell_start = counts;
        grid.sorted = sorted;
        grid
    }

    fn cell_of(&self, p: Vec3) -> [i64; 3] {
        // The clamp only catches the round-off of a point on the upper bound of the box.
        [0, 1, 2].map(|a| (((p[a] - self.lower[a]) / self.cell_size).floor() as i64).clamp(0, self.dims[a] - 1))
    }

    fn index(&self, c: [i64; 3]) -> Option<usize> {
        if (0..3).any(|a| c[a] < 0 || c[a] >= self.dims[a]) {
            return None;
        }
        Some(((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as usize)
    }

    fn members(&self, cell: usize) -> &[u32] {
        &self.sorted[self.cell_start[cell]..self.cell_start[cell + 1]]
    }
}
