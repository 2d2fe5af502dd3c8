//! The ghosts of the mirror planes (`solver::symmetry`, docs/MODEL.md §8): made at the setup, and
//! given their sources' state, reflected, wherever the step has changed it: motion after the drift,
//! material state after pass 1 and after particles leave the continuum, forces after pass 2, bond
//! weights after every bond update. A cut bond is cut together with its mirror.

use super::{SetupError, Simulation};
use crate::solver::body::{Body, Numerics};
use crate::solver::comminuted::mirror_reach;
use crate::solver::forces::ParticleForce;
use crate::solver::reference::ReferencePairs;
use crate::solver::symmetry::{Flip, Ghosts, Symmetry};
use rayon::prelude::*;

/// The ghosts of `body` for the planes of `symmetry`, appended to its particles. Every ghost within
/// reach of a real particle's support, its widest comminuted one and the neighbour list's skin
/// (`mirror_reach`) has one: the band is that reach less the nearest particle's distance to the plane.
pub(super) fn ghosts_of(
    body: &mut Body,
    symmetry: Symmetry,
    numerics: &Numerics,
    support: f64,
) -> Result<(Ghosts, f64), SetupError> {
    let real = body.position.len();
    if symmetry.is_none() {
        return Ok((Ghosts::none(real), 0.0));
    }
    if numerics.reference_update > 0.0 {
        return Err(SetupError::MirroredReferenceUpdate);
    }
    let axes: Vec<usize> = symmetry.axes().collect();
    if let Some((particle, &axis)) = body
        .position
        .iter()
        .enumerate()
        .find_map(|(i, x)| axes.iter().find(|&&a| x[a].is_nan() || x[a] <= 0.0).map(|a| (i, a)))
    {
        return Err(SetupError::BeyondPlane { particle, axis: ["x", "y"][axis] });
    }
    let nearest = body.position.iter().flat_map(|x| axes.iter().map(|&a| x[a])).fold(f64::INFINITY, f64::min);
    let band = mirror_reach(support) - nearest;
    let ghosts = Ghosts::build(&body.position, symmetry, band);
    for (_, source, flip) in ghosts.iter() {
        body.position.push(flip.vec(body.position[source]));
        body.velocity.push(flip.vec(body.velocity[source]));
        body.mass.push(body.mass[source]);
        body.volume.push(body.volume[source]);
        body.strength_factor.push(body.strength_factor[source]);
    }
    Ok((ghosts, band))
}

/// Where each bond weight must follow another: the real rows' bonds to ghosts, paired with their
/// mirrors in the real rows (a cut goes to both), and the ghost rows' bonds to real particles, each
/// with the real bond it mirrors. Each entry is (row, place in it, row, place in it).
#[derive(Clone, Debug, Default)]
pub struct MirrorBonds {
    pairs: Vec<[u32; 4]>,
    ghost_rows: Vec<[u32; 4]>,
}

impl MirrorBonds {
    pub fn build(pairs: &ReferencePairs, ghosts: &Ghosts) -> MirrorBonds {
        let mut out = MirrorBonds::default();
        // The mirror of bond (i, j) across j's reflection f: (source of j, image f of i), which a band
        // of at least a support always holds.
        let mirror = |i: usize, j: usize| -> Option<(usize, usize)> {
            let (source, flip) = ghosts.of(j)?;
            let image = ghosts.image(i, flip)?;
            Some((source, pairs.of(source).find(image)?))
        };
        for i in 0..ghosts.real {
            for (k, &j) in pairs.of(i).partner.iter().enumerate() {
                if let Some((row, place)) = mirror(i, j as usize)
                    && (row, place) > (i, k)
                {
                    out.pairs.push([i as u32, k as u32, row as u32, place as u32]);
                }
            }
        }
        for (g, _, flip) in ghosts.iter() {
            for (k, &j) in pairs.of(g).partner.iter().enumerate() {
                let j = j as usize;
                if j < ghosts.real
                    && let Some(image) = ghosts.image(j, flip)
                    && let Some((source, _)) = ghosts.of(g)
                    && let Some(place) = pairs.of(source).find(image)
                {
                    out.ghost_rows.push([g as u32, k as u32, source as u32, place as u32]);
                }
            }
        }
        out
    }
}

impl Simulation {
    /// The real particles, those before the ghosts.
    pub(super) fn real(&self) -> usize {
        self.ghosts.real
    }

    /// Whole-body copies of the modelled part: 1, 2 or 4.
    pub(super) fn multiplicity(&self) -> f64 {
        self.ghosts.symmetry.multiplicity() as f64
    }

    /// The mirror planes and how many ghosts stand for the mirrored part.
    pub fn symmetry(&self) -> (Symmetry, usize) {
        (self.ghosts.symmetry, self.ghosts.len())
    }

    /// The largest number of real particles without an image, at any step, that came within the
    /// ghosts' band of a plane: 0 unless matter flowed towards a plane from beyond the band.
    pub fn unmirrored_particles(&self) -> usize {
        self.unmirrored
    }

    /// The ghosts' positions and velocities from their sources'; counts the particles that came
    /// within the band without an image.
    pub(super) fn mirror_motion(&mut self) {
        if self.ghosts.symmetry.is_none() {
            return;
        }
        let (real, ghosts) = (self.real(), &self.ghosts);
        for field in [&mut self.position, &mut self.velocity, &mut self.velocity_estimate] {
            let (sources, images) = field.split_at_mut(real);
            images.par_iter_mut().zip(&ghosts.source).zip(&ghosts.flip).for_each(|((g, &s), f)| {
                *g = f.vec(sources[s as usize]);
            });
        }
        let (band, symmetry) = (self.mirror_band, ghosts.symmetry);
        let unmirrored = (0..real)
            .into_par_iter()
            .filter(|&i| {
                let (x, x0) = (self.position[i], self.initial_position[i]);
                symmetry.axes().any(|a| x0[a].abs() >= band && x[a].abs() < band)
            })
            .count();
        self.unmirrored = self.unmirrored.max(unmirrored);
    }

    /// The ghosts' material state, membership of the continuum and of the comminuted zone from
    /// their sources'.
    pub(super) fn mirror_points(&mut self) {
        if self.ghosts.is_empty() {
            return;
        }
        for (g, s, f) in self.ghosts.iter() {
            let mut point = self.material_point[s];
            point.stress = f.mat(&point.stress);
            point.effective_stress = f.mat(&point.effective_stress);
            self.material_point[g] = point;
            self.deformation_gradient[g] = f.mat(&self.deformation_gradient[s]);
            self.pk1_corrected[g] = f.mat(&self.pk1_corrected[s]);
            self.shape_inverse[g] = f.mat(&self.shape_inverse[s]);
            self.det_f[g] = self.det_f[s];
            self.undamaged[g] = self.undamaged[s];
            self.plastic_strain[g] = self.plastic_strain[s];
            self.active[g] = self.active[s];
            self.loose[g] = self.loose[s];
        }
        self.comminuted.mirror_members();
    }

    /// The ghosts' forces from their sources': the kicks then move them as their images.
    pub(super) fn mirror_forces(&mut self) {
        if self.ghosts.is_empty() {
            return;
        }
        let (sources, images) = self.force.split_at_mut(self.ghosts.real);
        let ghosts = &self.ghosts;
        images.par_iter_mut().zip(&ghosts.source).zip(&ghosts.flip).for_each(|((g, &s), f)| {
            *g = reflect_force(&sources[s as usize], f);
        });
    }

    /// Cuts each real bond whose mirror was cut (`MirrorBonds`), flagging its row; the pairs (lower
    /// index first) cut here.
    pub(super) fn mirror_cut_bonds(&mut self) -> Vec<(u32, u32)> {
        let mut cut = Vec::new();
        for &[i, k, m, l] in &self.mirror_bonds.pairs {
            let (i, k, m, l) = (i as usize, k as usize, m as usize, l as usize);
            let (a, b) = (self.bonds[i][k], self.bonds[m][l]);
            if a == b {
                continue;
            }
            let (row, place) = if a > b { (i, k) } else { (m, l) };
            self.bonds[row][place] = 0.0;
            self.row_changed[row] = true;
            self.loose[row] = true;
            let j = self.pairs.of(row).partner[place];
            cut.push(((row as u32).min(j), (row as u32).max(j)));
        }
        cut
    }

    /// Each ghost row's bonds to real particles from the real bonds they mirror; the rows that
    /// change are stale for the lanes.
    pub(super) fn mirror_bond_rows(&mut self) {
        for &[g, k, s, l] in &self.mirror_bonds.ghost_rows {
            let weight = self.bonds[s as usize][l as usize];
            if self.bonds[g as usize][k as usize] != weight {
                self.bonds[g as usize][k as usize] = weight;
                self.stale_bond_rows[g as usize] = true;
            }
        }
    }
}

fn reflect_force(f: &ParticleForce, flip: &Flip) -> ParticleForce {
    ParticleForce {
        total: flip.vec(f.total),
        viscous: flip.vec(f.viscous),
        hourglass: flip.vec(f.hourglass),
        contact: flip.vec(f.contact),
        contact_friction: flip.vec(f.contact_friction),
        collision: flip.vec(f.collision),
        collision_damping: flip.vec(f.collision_damping),
        collision_friction: flip.vec(f.collision_friction),
    }
}

#[cfg(test)]
mod tests;
