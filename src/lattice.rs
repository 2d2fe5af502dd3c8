//! The regular cubic lattice of particles: cell indices, particle numbering and positions.
//! Geometry only; shared by the scene, the heterogeneity fields, the metrics and the pictures.

use crate::solver::tensor::Vec3;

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
