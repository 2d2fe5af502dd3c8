//! The block's cubic lattice of cells, and the packing of particles in it: on the cells' sites,
//! jittered off them, or on the lattice turned about the impact axis. Geometry only; shared by the
//! scene, the heterogeneity fields, the metrics and the pictures, which all work on the cells.

use crate::solver::symmetry::{Flip, Symmetry};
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

    /// The cell whose cube holds `x`, clamped to the block: a particle's cell for the boundary sets
    /// and the fields (on an unturned packing, jittered by at most a quarter spacing, its own cell).
    pub fn cell_containing(&self, x: Vec3) -> [usize; 3] {
        [0, 1, 2].map(|a| {
            let k = ((x[a] - self.origin[a]) / self.spacing).floor();
            if k > 0.0 { (k as usize).min(self.counts[a] - 1) } else { 0 }
        })
    }

    /// This lattice unfolded across the mirror planes through the origin (`Symmetry`), on which
    /// this one is the part on their positive sides: twice the cells along each mirrored axis.
    pub fn unfolded(&self, symmetry: Symmetry) -> Lattice {
        let mut whole = *self;
        for a in symmetry.axes() {
            whole.origin[a] = self.origin[a] - self.counts[a] as f64 * self.spacing;
            whole.counts[a] = 2 * self.counts[a];
        }
        whole
    }

    /// For each cell of `whole` (`unfolded`), in index order, this lattice's cell whose image it
    /// is and the reflection that maps one to the other.
    pub fn images_in(&self, whole: &Lattice) -> Vec<(usize, Flip)> {
        (0..whole.len())
            .map(|k| {
                let c = whole.cell(k);
                let mut sign = [1.0; 3];
                let cell = [0, 1, 2].map(|a| {
                    if whole.counts[a] == self.counts[a] {
                        c[a]
                    } else if c[a] < self.counts[a] {
                        sign[a] = -1.0;
                        self.counts[a] - 1 - c[a]
                    } else {
                        c[a] - self.counts[a]
                    }
                });
                (self.index(cell), Flip(sign))
            })
            .collect()
    }

    /// Whether a lattice cell lies within `layers` layers of the min (or max) face of axis `a`.
    pub fn near_face(&self, c: [usize; 3], axis: usize, min_side: bool, layers: usize) -> bool {
        if min_side { c[axis] < layers } else { c[axis] + layers >= self.counts[axis] }
    }
}

/// Where the particles sit: on the lattice's sites, or on the lattice turned by `angle` about the
/// impact axis (z) through the block's centre and cut to the block, and in either case each moved
/// off its site by a seeded uniform random fraction of the spacing per coordinate. The jitter and the
/// turn break the lattice's symmetries (planes of particles along the block's edges, a column on the
/// impact axis). An unturned packing keeps its cells: volumes, the particle numbering and the
/// heterogeneity fields (sampled at the sites) stay those of the lattice. A turned one has about as
/// many particles as cells, each of the cell's volume; the cells read the particle nearest their site.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Packing {
    /// Largest move per coordinate, in spacings.
    pub jitter: f64,
    pub seed: u64,
    /// Turn of the lattice about the impact axis (rad); 0 keeps the block's edges as its axes.
    pub angle: f64,
}

impl Packing {
    /// The particle positions: with no turn in lattice index order, with no jitter either exactly the
    /// sites; turned, layer by layer from z min, then by row and column of the turned lattice.
    pub fn positions(&self, lattice: &Lattice) -> Vec<Vec3> {
        let sites: Vec<Vec3> = if self.angle == 0.0 {
            (0..lattice.len()).map(|i| lattice.position(lattice.cell(i))).collect()
        } else {
            turned_sites(lattice, self.angle)
        };
        if self.jitter == 0.0 {
            return sites;
        }
        // One stream drawn in particle order, so the packing depends on the seed alone.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.seed);
        let reach = self.jitter * lattice.spacing;
        sites.into_iter().map(|x| x.map(|c| c + reach * (2.0 * rng.random::<f64>() - 1.0))).collect()
    }

    /// For every lattice cell (index order), the particle nearest its site, whose values the cell
    /// takes in the metrics and the pictures. Unturned, that is the cell's own particle: a jitter of at
    /// most a quarter spacing per coordinate leaves it within 0.43 spacings of its site and every
    /// other particle beyond 0.57.
    pub fn site_particles(&self, lattice: &Lattice, positions: &[Vec3]) -> Vec<usize> {
        if self.angle == 0.0 {
            return (0..lattice.len()).collect();
        }
        let mut bucket = vec![Vec::new(); lattice.len()];
        for (i, &x) in positions.iter().enumerate() {
            bucket[lattice.index(lattice.cell_containing(x))].push(i);
        }
        let dist2 = |a: Vec3, b: Vec3| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
        (0..lattice.len())
            .map(|k| {
                let c = lattice.cell(k);
                let site = lattice.position(c);
                // Every square of side sqrt(2) spacings holds a turned site, so every square of
                // side 2.12 holds a particle jittered by at most a quarter spacing: the 5 x 5 cells
                // of the site's layer around it, cut to the block (3 x 3 at a corner), always do.
                let near = |a: usize| c[a].saturating_sub(2)..(c[a] + 3).min(lattice.counts[a]);
                near(1)
                    .flat_map(|iy| near(0).map(move |ix| [ix, iy, c[2]]))
                    .flat_map(|cell| bucket[lattice.index(cell)].iter().copied())
                    .min_by(|&i, &j| dist2(positions[i], site).total_cmp(&dist2(positions[j], site)).then(i.cmp(&j)))
                    .unwrap_or_else(|| {
                        (0..positions.len())
                            .min_by(|&i, &j| dist2(positions[i], site).total_cmp(&dist2(positions[j], site)))
                            .unwrap_or(0)
                    })
            })
            .collect()
    }
}

/// The sites of the lattice turned by `angle` about the z axis through the block's centre: every
/// turned site whose centre lies in the block (half-open, as the unturned sites do), in each z layer
/// of the unturned lattice.
fn turned_sites(lattice: &Lattice, angle: f64) -> Vec<Vec3> {
    let (sin, cos) = angle.sin_cos();
    let [nx, ny, nz] = lattice.counts;
    let dx = lattice.spacing;
    let size = lattice.counts.map(|n| n as f64 * dx);
    let centre = [0, 1].map(|a| lattice.origin[a] + 0.5 * size[a]);
    // The turned rows and columns must reach the block's corners: half its diagonal, in spacings.
    let reach = (0.5 * ((nx * nx + ny * ny) as f64).sqrt()).ceil() as i64 + 1;
    let inside = |x: f64, a: usize| x >= lattice.origin[a] && x < lattice.origin[a] + size[a];
    let mut plane = Vec::new();
    for j in -reach..ny as i64 + reach {
        for i in -reach..nx as i64 + reach {
            // The unturned lattice's offsets from the centre, continued past the block, then turned.
            let u = (i as f64 + 0.5 - 0.5 * nx as f64) * dx;
            let v = (j as f64 + 0.5 - 0.5 * ny as f64) * dx;
            let (x, y) = (centre[0] + cos * u - sin * v, centre[1] + sin * u + cos * v);
            if inside(x, 0) && inside(y, 1) {
                plane.push([x, y]);
            }
        }
    }
    (0..nz)
        .flat_map(|iz| {
            let z = lattice.origin[2] + (iz as f64 + 0.5) * dx;
            plane.iter().map(move |&[x, y]| [x, y, z])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_of_the_unfolded_lattice_is_the_mirror_image_of_one_modelled_cell() {
        let quarter = Lattice { origin: [0.0, 0.0, -0.3], counts: [3, 4, 2], spacing: 0.1 };
        let symmetry = Symmetry { x: true, y: true };
        let whole = quarter.unfolded(symmetry);
        assert_eq!(whole.counts, [6, 8, 2]);
        let images = quarter.images_in(&whole);
        let mut seen = vec![0; quarter.len()];
        for (k, &(i, flip)) in images.iter().enumerate() {
            let (site, image) = (whole.position(whole.cell(k)), flip.vec(quarter.position(quarter.cell(i))));
            assert!((0..3).all(|a| (site[a] - image[a]).abs() < 1e-12), "cell {k}: {site:?} against {image:?}");
            seen[i] += 1;
        }
        // Each modelled cell once in each of the four quadrants.
        assert!(seen.iter().all(|&n| n == 4), "{seen:?}");
    }
}
