//! Mirror planes (docs/MODEL.md §8): a body symmetric about x = 0, y = 0 or both is modelled by the
//! part on their positive sides, and every particle within reach of a plane has a ghost, its mirror
//! image X' = M X, x' = M x, v' = M v, F' = M F M, sigma' = M sigma M, M = I - 2 n n^T, as LS-DYNA's
//! `*BOUNDARY_SPH_SYMMETRY_PLANE` and Radioss's `/SPHBCS` reflect their particles. The ghosts sit in
//! the particle arrays after the real particles, so every pair search, bond, lane and contact sees
//! them as it sees any partner; their state is never advanced, only copied from their sources
//! (`Simulation::mirror_*`). The planes pass through the origin, so a reflection is a change of sign,
//! exact in floating point: a ghost's pair with a real particle has the same bits as the mirrored
//! pair it stands for.

use super::tensor::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Which mirror planes a body has: x = 0, y = 0, or both. The planes contain the impact axis (z).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Symmetry {
    pub x: bool,
    pub y: bool,
}

impl Symmetry {
    pub const NONE: Symmetry = Symmetry { x: false, y: false };

    pub fn is_none(&self) -> bool {
        !(self.x || self.y)
    }

    /// The mirrored axes (0 for x, 1 for y).
    pub fn axes(&self) -> impl Iterator<Item = usize> + '_ {
        [self.x, self.y].into_iter().enumerate().filter(|&(_, on)| on).map(|(a, _)| a)
    }

    /// How many copies of the modelled part make the whole body: 1, 2 or 4.
    pub fn multiplicity(&self) -> usize {
        1 << self.axes().count()
    }

    /// Every reflection of the group the planes generate, the identity first: the images that make
    /// up the whole body.
    pub fn reflections(&self) -> Vec<Flip> {
        let mut flips = vec![Flip::IDENTITY];
        for a in self.axes() {
            let with_a: Vec<Flip> = flips.iter().map(|f| f.and(a)).collect();
            flips.extend(with_a);
        }
        flips
    }

    /// The planes as the scene file names them.
    pub fn names(&self) -> Vec<String> {
        self.axes().map(|a| ["x", "y"][a].to_string()).collect()
    }
}

/// A reflection about some of the coordinate planes through the origin: the sign of each axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flip(pub [f64; 3]);

impl Flip {
    pub const IDENTITY: Flip = Flip([1.0; 3]);

    /// This reflection followed by the one about the plane normal to axis `a`.
    fn and(self, a: usize) -> Flip {
        let mut s = self.0;
        s[a] = -s[a];
        Flip(s)
    }

    /// M v.
    #[inline(always)]
    pub fn vec(&self, v: Vec3) -> Vec3 {
        [self.0[0] * v[0], self.0[1] * v[1], self.0[2] * v[2]]
    }

    /// M A M, for any tensor whose both indices live in the mirrored space (F, P, B, sigma).
    #[inline(always)]
    pub fn mat(&self, m: &Mat3) -> Mat3 {
        let s = self.0;
        Mat3([0, 1, 2].map(|a| [0, 1, 2].map(|b| s[a] * s[b] * m.0[a][b])))
    }
}

/// The ghosts of a body: ghost k is particle `real + k`, the image `flip[k]` of particle `source[k]`.
#[derive(Clone, Debug, Default)]
pub struct Ghosts {
    pub symmetry: Symmetry,
    /// The real particles, those before the ghosts.
    pub real: usize,
    pub source: Vec<u32>,
    pub flip: Vec<Flip>,
    /// Each reflection's ghosts, contiguous and ascending by source: (flip, first, end).
    groups: Vec<(Flip, usize, usize)>,
}

impl Ghosts {
    /// No planes, no ghosts.
    pub fn none(real: usize) -> Ghosts {
        Ghosts { symmetry: Symmetry::NONE, real, source: Vec::new(), flip: Vec::new(), groups: Vec::new() }
    }

    /// The ghosts of the particles at `position` (all on the planes' positive sides): for every
    /// reflection but the identity, the image of each particle within `band` of every plane it
    /// reflects about; by reflection, then by particle.
    pub fn build(position: &[Vec3], symmetry: Symmetry, band: f64) -> Ghosts {
        let mut ghosts = Ghosts::none(position.len());
        ghosts.symmetry = symmetry;
        for flip in symmetry.reflections().into_iter().skip(1) {
            let first = ghosts.source.len();
            for (i, x) in position.iter().enumerate() {
                if (0..2).all(|a| flip.0[a] > 0.0 || x[a].abs() < band) {
                    ghosts.source.push(i as u32);
                    ghosts.flip.push(flip);
                }
            }
            ghosts.groups.push((flip, first, ghosts.source.len()));
        }
        ghosts
    }

    pub fn len(&self) -> usize {
        self.source.len()
    }

    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// Ghost particles with their sources and reflections: (ghost, source, flip).
    pub fn iter(&self) -> impl Iterator<Item = (usize, usize, Flip)> + '_ {
        self.source.iter().zip(&self.flip).enumerate().map(|(k, (&s, &f))| (self.real + k, s as usize, f))
    }

    /// The source of particle i, if it is a ghost, and its reflection.
    pub fn of(&self, i: usize) -> Option<(usize, Flip)> {
        let k = i.checked_sub(self.real)?;
        Some((self.source[k] as usize, self.flip[k]))
    }

    /// The ghost that is the image `flip` of particle `i`, or `i` itself for the identity.
    pub fn image(&self, i: usize, flip: Flip) -> Option<usize> {
        if flip == Flip::IDENTITY {
            return Some(i);
        }
        let &(_, start, end) = self.groups.iter().find(|(f, _, _)| *f == flip)?;
        self.source[start..end].binary_search(&(i as u32)).ok().map(|k| self.real + start + k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_planes_make_four_images_and_their_ghosts_lie_within_the_band() {
        let s = Symmetry { x: true, y: true };
        assert_eq!(s.multiplicity(), 4);
        let signs: Vec<[f64; 3]> = s.reflections().iter().map(|f| f.0).collect();
        assert_eq!(signs, vec![[1.0, 1.0, 1.0], [-1.0, 1.0, 1.0], [1.0, -1.0, 1.0], [-1.0, -1.0, 1.0]]);
        // Particles at 0.5, 1.5 and 2.5 along x and y, band 2: the first two along each mirror.
        let position: Vec<Vec3> =
            (0..3).flat_map(|j| (0..3).map(move |i| [i as f64 + 0.5, j as f64 + 0.5, 0.0])).collect();
        let ghosts = Ghosts::build(&position, s, 2.0);
        // x mirror: 2 x 3 columns; y mirror: 3 x 2; both: 2 x 2.
        assert_eq!(ghosts.len(), 6 + 6 + 4);
        for (g, source, flip) in ghosts.iter() {
            assert_eq!(ghosts.of(g), Some((source, flip)));
            assert_eq!(ghosts.image(source, flip), Some(g));
        }
        // The particle at (2.5, 0.5) has a y image only.
        let far = 2;
        assert!(ghosts.image(far, Flip([-1.0, 1.0, 1.0])).is_none());
        assert!(ghosts.image(far, Flip([1.0, -1.0, 1.0])).is_some());
    }

    #[test]
    fn a_reflection_of_a_tensor_flips_the_mixed_components_only() {
        let f = Flip([-1.0, 1.0, 1.0]);
        let m = Mat3([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
        assert_eq!(f.mat(&m).0, [[1.0, -2.0, -3.0], [-4.0, 5.0, 6.0], [-7.0, 8.0, 9.0]]);
        // Reflecting twice gives the tensor back, bit for bit.
        assert_eq!(f.mat(&f.mat(&m)), m);
        assert_eq!(f.vec([1.0, 2.0, 3.0]), [-1.0, 2.0, 3.0]);
    }
}
