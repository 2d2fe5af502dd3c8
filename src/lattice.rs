//! The regular cubic lattice of particles: cell indices, particle numbering and positions.
//! Geometry only; shared by the scene, the heterogeneity fields, the metrics and the pictures.

use crate::solver::tensor::Vec3;
use rand::{RngExt, SeedableRng};

/// A regular cubic lattice: particle (ix, iy, iz) sits at origin + (i + 1/2) spacing and has
/// index ix + nx (iy + ny iz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    pub origin: Vec3,
    pub counts: [usize; 3],
    /// Lattice spacing (m).
    pub spacing: f64,
}

impl Lattice {
    pub fn len(&self) -> usize {
        self.counts.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.counts[0] * (c[1] + self.counts[1] * c[2])
    }

    pub fn cell(&self, index: usize) -> [usize; 3] {
        let (nx, ny) = (self.counts[0], self.counts[1]);
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    pub fn position(&self, c: [usize; 3]) -> Vec3 {
        [0, 1, 2].map(|a| self.origin[a] + (c[a] as f64 + 0.5) * self.spacing)
    }

    /// Whether a lattice cell lies within `layers` layers of the min (or max) face of axis `a`.
    pub fn near_face(&self, c: [usize; 3], axis: usize, min_side: bool, layers: usize) -> bool {
        if min_side { c[axis] < layers } else { c[axis] + layers >= self.counts[axis] }
    }
}

/// Where the particles sit: on the lattice's sites, or each moved off its site by a seeded uniform
/// random fraction of the spacing per coordinate. The jitter breaks the lattice's symmetries (planes
/// of particles, a column on the impact axis) while keeping its cells: volumes, the particle
/// numbering and the heterogeneity fields (sampled at the sites) stay those of the lattice.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Packing {
    /// Largest move per coordinate, in spacings.
    pub jitter: f64,
    pub seed: u64,
}

impl Packing {
    /// The particle positions, in lattice index order; with no jitter exactly the sites.
    pub fn positions(&self, lattice: &Lattice) -> Vec<Vec3> {
        let sites = (0..lattice.len()).map(|i| lattice.position(lattice.cell(i)));
        if self.jitter == 0.0 {
            return sites.collect();
        }
        // One stream drawn in index order, so the packing depends on the seed alone.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let reach = self.jitter * lattice.spacing;
        sites.map(|x| x.map(|c| c + reach * (2.0 * rng.random::<f64>() - 1.0))).collect()
    }
}
