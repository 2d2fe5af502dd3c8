//! Bond cutting and particle deletion (docs/MODEL.md §3): the det F bounds, the separation rules'
//! bond updates, the debris rules, the bonds of deleted particles, where a cut pair's contact
//! begins, and the shape inverses of the rows that changed.

use super::{SEPARATED_BOND_FRACTION, Simulation, contact_box};
use crate::solver::body::Separation;
use crate::solver::comminuted::Cause;
use crate::solver::kinematics::{DET_F_MAX, admissible};
use crate::solver::material::Material;
use crate::solver::reference::shape_matrix;
use crate::solver::tensor::{Mat3, Vec3, dot, norm, sub, symmetric_eigen};
use rayon::prelude::*;

impl Simulation {
    /// Takes the particles whose det F left [DET_F_MIN, DET_F_MAX] (LAMMPS SMD's bounds) out of the
    /// continuum (`leave_continuum`): comminuted, or deleted to fly free under "debris"; their bonds
    /// go in the next bond update. True if any was.
    pub(super) fn remove_unphysical_particles(&mut self) -> bool {
        let mut removed = false;
        // The ghosts leave with their sources (`mirror_points`).
        for i in 0..self.real() {
            let d = self.det_f[i];
            if self.active[i] && !admissible(d) {
                self.leave_continuum(i, if d > DET_F_MAX { Cause::DetFHigh } else { Cause::DetFLow });
                removed = true;
            }
        }
        removed
    }

    /// With the comminuted zone, converts the concrete that pass 1 has crushed: HJC's damage D_c at
    /// 1, where HJC's own concrete keeps neither cohesion nor tensile strength (A (1 - D), T (1 - D);
    /// Holmquist, Johnson & Cook 1993), which is comminuted concrete's law (`update_comminuted`). True
    /// if any was.
    pub(super) fn comminute_crushed_particles(&mut self) -> bool {
        if !(self.comminuted.enabled && matches!(self.material, Material::Concrete(_))) {
            return false;
        }
        let crushed: Vec<usize> =
            (0..self.real()).filter(|&i| self.active[i] && self.material_point[i].shear_damage >= 1.0).collect();
        for &i in &crushed {
            self.leave_continuum(i, Cause::Crushed);
        }
        !crushed.is_empty()
    }

    /// The bond update of the scene's separation rule; the shape inverses of rows that changed are
    /// rebuilt, and a particle whose remaining bonds no longer span space is deleted.
    pub(super) fn update_bonds(&mut self) {
        match self.numerics.separation {
            Separation::Stretch => self.cut_stretched_bonds(false),
            Separation::Opening => self.cut_stretched_bonds(true),
            Separation::Never => {} // bonds change only where a particle is deleted (`detach_deleted`)
        }
    }

    /// `Separation::Stretch` and `Opening`: cuts every bond whose stretch ln(|x_ij| / |X_ij|) reached
    /// the smaller failure strain of its two particles; under `Opening` only where the material has
    /// opened across it and nothing holds it shut: the crack band of i or j has reached its failure
    /// strain (it carries at most 1 % of f_t), and the pair's mean nominal pressure is at most the
    /// weaker particle's f_t. Radially cracked concrete around a penetrator keeps its bonds: its open
    /// cracks carry no hoop stress and its wedges the radial compression (the cracked zone of
    /// cavity-expansion theory). Under `Opening` a bond through the projectile goes too. Both rows
    /// of a pair see the same numbers, so a bond goes from both at once. A particle cut off goes
    /// as debris (SEPARATED_BOND_FRACTION, DETACHED_SUPPORT_FRACTION), and its remaining bonds go
    /// with it.
    fn cut_stretched_bonds(&mut self, opening: bool) {
        let (pairs, x, limit, active) = (&self.pairs, &self.position, &self.failure_strain, &self.active);
        let stretch_limit = &self.failure_stretch;
        let points = &self.material_point;
        // The projectile displaces the material it occupies: no bond passes through it. A bond does
        // when a point of it lies inside the projectile by more than a quarter spacing beyond its
        // ends (which the penalty contact lets in a little): more than the sagitta of a chord between
        // neighbours on the rod's surface (dx^2 / 8a, an eighth of a spacing for a rod radius a of
        // one spacing), and nothing for particles pressed flat on a flat face.
        let rod = self.projectile.filter(|_| opening).map(|p| {
            let (lower, upper) = contact_box(&p);
            let reach = self.constants.support;
            (p.body, lower.map(|v| v - reach), upper.map(|v| v + reach), 0.25 * self.discretisation.spacing_m)
        });
        // Whether a particle may have a bond through the rod: within the contact box, widened by the
        // support.
        let near = |k: usize| {
            rod.is_some_and(|(_, lower, upper, _)| (0..3).all(|a| x[k][a] >= lower[a] && x[k][a] <= upper[a]))
        };
        // The points w a + (1 - w) b for w = 3/4, 1/2, 1/4: the same bits whichever end is a (the
        // sums commute), so both rows of a pair, and mirrored pairs, agree. A point outside the rod's
        // bounding cylinder is outside the rod: only the others need its distance.
        let through_rod = |lo: usize, hi: usize| {
            rod.is_some_and(|(body, _, _, margin)| {
                let (a, b) = (x[lo], x[hi]);
                let (shape, tip, axis) = (&body.shape, body.tip, body.axis);
                let in_cylinder = |p: Vec3| {
                    let d = sub(p, tip);
                    let behind = -dot(d, axis);
                    let radial = [0, 1, 2].map(|k| d[k] + behind * axis[k]);
                    (0.0..=shape.length).contains(&behind) && dot(radial, radial) < shape.radius * shape.radius
                };
                let depth = |p: Vec3| shape.surface_point(tip, axis, p).distance;
                let mut ends = None;
                [(0.75, 0.25), (0.5, 0.5), (0.25, 0.75)].iter().any(|&(wa, wb)| {
                    let p = [0, 1, 2].map(|k| wa * a[k] + wb * b[k]);
                    in_cylinder(p) && depth(p) < *ends.get_or_insert_with(|| depth(a).min(depth(b)).min(0.0)) - margin
                })
            })
        };
        // A crack band that has reached its failure strain: it carries at most 1 % of f_t.
        let open = |k: usize| points[k].tensile_history >= limit[k];
        // Held shut: the pair's mean nominal pressure, the lower particle's term first so that both
        // rows see the same sum, beyond the weaker particle's f_t. An open crack band carries (almost)
        // no tension, so what is left is the pressure closing it; below f_t it is the noise of a
        // released fragment (a decision on a sign at zero broke the symmetry of centred impacts).
        let strength = &self.tensile_strength;
        let confined = |lo: usize, hi: usize| {
            -(points[lo].stress.trace() + points[hi].stress.trace()) / 6.0 > strength[lo].min(strength[hi])
        };
        // Under `Opening` only the rows of an open or near particle, or of a partner of one, can lose
        // a bond (both rows of such a pair are visited).
        let visit = &mut self.visit;
        visit.fill(!opening);
        if opening {
            for k in (0..points.len()).filter(|&k| open(k) || near(k)) {
                visit[k] = true;
                for &j in pairs.of(k).partner {
                    visit[j as usize] = true;
                }
            }
        }
        let visit = &self.visit;
        let real = self.ghosts.real;
        let mut cut_pairs: Vec<(u32, u32)> = (&mut self.bonds, &mut self.row_changed, &mut self.loose)
            .into_par_iter()
            .enumerate()
            .flat_map_iter(|(i, (row, row_changed, loose))| {
                *row_changed = false;
                let mut cut_pairs = Vec::new();
                // A ghost's row follows its source's (`mirror_bond_rows`).
                if !(active[i] && visit[i]) || i >= real {
                    return cut_pairs;
                }
                let pairs = pairs.of(i);
                for ((bond, &j), &r0) in row.iter_mut().zip(pairs.partner).zip(pairs.r0) {
                    let j = j as usize;
                    if *bond == 0.0 {
                        continue;
                    }
                    let (lo, hi) = (i.min(j), i.max(j));
                    // The failure strain is a logarithmic one (the crack band's equivalent strain is
                    // the effective stress over E, which integrates the log strain rate).
                    let stretched = || {
                        let longest = r0 * stretch_limit[i].min(stretch_limit[j]);
                        let dx = sub(x[j], x[i]);
                        dot(dx, dx) >= longest * longest
                    };
                    let cut = if opening {
                        (near(lo) || near(hi)) && through_rod(lo, hi)
                            || (open(lo) || open(hi)) && stretched() && !confined(lo, hi)
                    } else {
                        stretched()
                    };
                    if cut {
                        *bond = 0.0;
                        *row_changed = true;
                        *loose = true;
                        if i < j {
                            cut_pairs.push((i as u32, j as u32));
                        }
                    }
                }
                cut_pairs
            })
            .collect();
        cut_pairs.extend(self.mirror_cut_bonds());
        self.record_cut_distances(cut_pairs);
        // A deleted particle's bonds go too, which may leave a neighbour below the fraction in turn.
        loop {
            let detached: Vec<usize> = (0..self.real())
                .filter(|&i| self.row_changed[i] && self.active[i])
                .filter(|&i| {
                    let row = &self.bonds[i];
                    if opening {
                        smallest_support(&shape_matrix(self.pairs.of(i), row, &self.volume)) < self.support_floor
                    } else {
                        let intact = row.iter().filter(|&&s| s > 0.0).count();
                        (intact as f64) < SEPARATED_BOND_FRACTION * row.len() as f64
                    }
                })
                .collect();
            if detached.is_empty() {
                break;
            }
            for i in detached {
                self.leave_continuum(i, Cause::Separated);
            }
            self.cut_bonds_of_deleted();
        }
        self.rebuild_shape_inverses();
    }

    /// Removes the bonds of particles deleted since the last bond update and no other: the remaining
    /// weights stay those pass 1 used.
    pub(super) fn detach_deleted(&mut self) {
        self.row_changed.fill(false);
        self.cut_bonds_of_deleted();
        self.rebuild_shape_inverses();
    }

    /// Where the contact of pairs (i < j) whose bonds were just cut begins: their distance now.
    fn record_cut_distances(&mut self, cut: Vec<(u32, u32)>) {
        let x = &self.position;
        for (i, j) in cut {
            self.cut_distance.insert((i, j), norm(sub(x[j as usize], x[i as usize])));
        }
    }

    /// Cuts every bond of a deleted particle, flagging the rows it changes (and leaving the other
    /// flags as they are).
    fn cut_bonds_of_deleted(&mut self) {
        // The ghosts leave the continuum with their sources.
        self.mirror_points();
        let (active, pairs) = (&self.active, &self.pairs);
        let cut: Vec<(u32, u32)> = (&mut self.bonds, &mut self.row_changed, &mut self.loose)
            .into_par_iter()
            .enumerate()
            .flat_map_iter(|(i, (row, row_changed, loose))| {
                let mut cut = Vec::new();
                for (bond, &j) in row.iter_mut().zip(pairs.of(i).partner) {
                    if *bond != 0.0 && !(active[i] && active[j as usize]) {
                        *bond = 0.0;
                        *row_changed = true;
                        *loose = true;
                        if i < j as usize {
                            cut.push((i as u32, j));
                        }
                    }
                }
                cut
            })
            .collect();
        self.record_cut_distances(cut);
    }

    /// Rebuilds the shape inverses of the rows flagged in `row_changed` and deletes a particle whose
    /// remaining bonds no longer span space. Its bonds go at once, so that both rows of every pair
    /// always hold the same weight (the lanes read either), which may leave a neighbour degenerate in
    /// turn.
    pub(super) fn rebuild_shape_inverses(&mut self) {
        loop {
            // Every change of the bonds passes here, with its rows flagged; the ghost rows follow.
            self.mirror_bond_rows();
            for (stale, &changed) in self.stale_bond_rows.iter_mut().zip(&self.row_changed) {
                *stale |= changed;
            }
            if !self.numerics.gradient_correction {
                return;
            }
            // Rebuild in place; the flag is reused to mark the rows left singular.
            let (pairs, bonds, volume, active) = (&self.pairs, &self.bonds, &self.volume, &self.active);
            let real = self.ghosts.real;
            (&mut self.shape_inverse, &mut self.row_changed).into_par_iter().enumerate().for_each(|(i, (b, flag))| {
                // A ghost's shape inverse is its source's (`mirror_points`).
                if !(*flag && active[i]) || i >= real {
                    *flag = false;
                    return;
                }
                match shape_matrix(pairs.of(i), &bonds[i], volume).inverse() {
                    Some(inverse) => {
                        *b = inverse;
                        *flag = false;
                    }
                    None => *flag = true,
                }
            });
            let mut degenerate = false;
            for i in 0..self.active.len() {
                if self.row_changed[i] {
                    self.loose[i] = true;
                    self.leave_continuum(i, Cause::Degenerate);
                    degenerate = true;
                }
            }
            if !degenerate {
                return;
            }
            self.row_changed.fill(false);
            self.cut_bonds_of_deleted();
        }
    }
}

/// The smallest eigenvalue of a shape matrix K_i (symmetric): how well the particle's bonds span
/// space in their weakest direction.
pub(super) fn smallest_support(shape: &Mat3) -> f64 {
    let (values, _) = symmetric_eigen(&shape.symmetric_part());
    values.into_iter().fold(f64::INFINITY, f64::min)
}
