//! The step's side of the comminuted zone (`solver::comminuted`, docs/MODEL.md §3): a particle
//! leaving the total-Lagrangian continuum (converted, or deleted under `comminution = "debris"`),
//! the frame changes of particles entering and leaving the current mode, and the current mode's
//! pass 1: the velocity gradients, the border particles' F, the stress updates and sigma C.

use super::Simulation;
use crate::solver::comminuted::Cause;
use crate::solver::comminuted::kinematics::update_current_point;
use crate::solver::kinematics::{admissible, gradient_sums};
use crate::solver::material::MaterialPoint;
use crate::solver::summary::ComminutedZoneSummary;
use crate::solver::tensor::Mat3;
use rayon::prelude::*;

impl Simulation {
    /// Takes particle i out of the total-Lagrangian continuum: its bonds go in the next bond update
    /// (`cut_bonds_of_deleted`). It becomes comminuted, or under `comminution = "debris"` it is
    /// deleted. A comminuted particle keeps its mass, momentum and position, and its state: the
    /// Cauchy stress turned into the current frame (it was held in the unrotated one, unless the
    /// particle was already in the current mode), J, the compaction reached, plastic strain, damage
    /// and books. What the elastic energy's measure changes (the comminuted one has no crack band
    /// and no tension) is booked as fracture, so that the material's books still make up its
    /// internal energy.
    pub(super) fn leave_continuum(&mut self, i: usize, cause: Cause) {
        self.active[i] = false;
        self.pk1_corrected[i] = Mat3::ZERO;
        if !self.comminuted.enabled {
            self.deletions.count(cause);
            return;
        }
        let before = self.stored_energy_density(i);
        if !self.comminuted.is_border(i) {
            self.turn_stress(i, false);
        }
        let point = &mut self.material_point[i];
        point.comminuted = true;
        point.effective_stress = point.stress;
        self.comminuted.convert(i, cause);
        let after = self.stored_energy_density(i);
        self.material_point[i].fracture_work += before - after;
    }

    /// The zone's counts now.
    pub fn comminuted_summary(&self) -> ComminutedZoneSummary {
        // The whole body's counts: with mirror planes, the modelled part's times its images.
        let copies = self.ghosts.symmetry.multiplicity();
        let (particles, border_particles, candidate_searches) = self.comminuted.counts();
        ComminutedZoneSummary {
            particles: copies * particles,
            causes: self.comminuted.conversions.scaled(copies),
            border_particles: copies * border_particles,
            candidate_searches,
        }
    }

    /// J of particle i, its volume over the initial one, as its material update takes it (and so
    /// its books): in the total-Lagrangian mode det F of its bonds (over the reference updates)
    /// where that is admissible; in the current mode, or past the bounds, the J its EOS integrates.
    pub fn volume_ratio(&self, i: usize) -> f64 {
        if self.comminuted.is_current(i) || self.comminuted.is_member(i) || !admissible(self.det_f[i]) {
            self.material_point[i].log_volume.exp()
        } else {
            self.dilation[i] * self.det_f[i]
        }
    }

    /// The elastic energy particle i stores per unit initial volume (J/m^3).
    pub(super) fn stored_energy_density(&self, i: usize) -> f64 {
        self.material.strain_energy_density(&self.material_point[i], self.volume_ratio(i), self.strength_factor[i])
    }

    /// Turns particle i's stress between the unrotated frame of its F and the current frame: into
    /// the current one (R s R^T), or back (`back`, R^T s R). An F without a polar decomposition
    /// (never the last admissible one) leaves it as it is.
    fn turn_stress(&mut self, i: usize, back: bool) {
        let Some((rotation, _)) = self.deformation_gradient[i].polar_decomposition() else { return };
        let (r, rt) = if back { (rotation.transpose(), rotation) } else { (rotation, rotation.transpose()) };
        let point = &mut self.material_point[i];
        point.stress = r.matmul(&point.stress).matmul(&rt);
        point.effective_stress = r.matmul(&point.effective_stress).matmul(&rt);
    }

    /// Sets the current mode for this step, at its start or (`within_step`) after particles were
    /// converted in it: intact particles that enter it have their stress turned into the current
    /// frame, those that leave (only at a step's start) back into the unrotated one.
    pub(super) fn refresh_current_mode(&mut self, within_step: bool) {
        if self.comminuted.is_empty() {
            return;
        }
        let transitions = self.comminuted.refresh(&self.position, &self.active, &self.pairs, !within_step);
        for &i in &transitions.entered {
            self.turn_stress(i as usize, false);
            self.pk1_corrected[i as usize] = Mat3::ZERO;
        }
        for &i in &transitions.left {
            self.turn_stress(i as usize, true);
        }
    }

    /// Pass 1 of the current mode, after the total-Lagrangian one: the pairs, sums and corrections
    /// (`ComminutedZone::assemble`), the border particles' F from their bonds (for the hourglass
    /// control and the det F bounds), every current-mode stress advanced by its velocity gradient,
    /// and sigma C for pass 2.
    pub(super) fn update_current_mode(&mut self, dt: f64) {
        if self.comminuted.current().is_empty() {
            return;
        }
        self.assemble_current_mode();
        let zone = &self.comminuted;
        let (material, points, pairs, bonds) = (&self.material, &self.material_point, &self.pairs, &self.bonds);
        let (volume, x, v_half, b, tiles) =
            (&self.volume, &self.position, &self.velocity, &self.shape_inverse, &self.tiles);
        let (initial_volume, crack_band, strength) = (&self.initial_volume, &self.crack_band, &self.strength_factor);
        let real = self.ghosts.real;
        let updated: Vec<(MaterialPoint, Option<(Mat3, f64)>)> = zone
            .current()
            .par_iter()
            .enumerate()
            .map(|(k, &i)| {
                let i = i as usize;
                let mut point = points[i];
                // A ghost takes its source's state (`mirror_points`).
                if i >= real {
                    return (point, None);
                }
                // A border particle's F from its bonds, as pass 1 forms it.
                let f = (!point.comminuted).then(|| {
                    let sums = match tiles {
                        Some(t) => t.gradient_sums_of(pairs, i, &bonds[i], volume, x, v_half),
                        None => gradient_sums(pairs.of(i), &bonds[i], volume, x, v_half),
                    };
                    let (f, _) = sums.deformation_gradient(&b[i]);
                    (f, f.determinant())
                });
                let ratio = point.log_volume.exp();
                let l = zone.velocity_gradient(k);
                update_current_point(
                    material,
                    &mut point,
                    &l,
                    initial_volume[i] * ratio,
                    ratio,
                    crack_band[i],
                    strength[i],
                    dt,
                );
                (point, f)
            })
            .collect();
        for (&i, (point, f)) in self.comminuted.current().iter().zip(updated) {
            let i = i as usize;
            if i >= real {
                continue;
            }
            self.material_point[i] = point;
            self.pk1_corrected[i] = Mat3::ZERO;
            self.undamaged[i] = 1.0 - point.damage();
            self.plastic_strain[i] = point.plastic_strain;
            match f {
                // A border particle past the det F bounds keeps its last admissible F; it is
                // converted in this step.
                Some((f, det)) => {
                    if admissible(det) {
                        self.deformation_gradient[i] = f;
                    }
                    self.det_f[i] = if f.is_finite() { det } else { f64::NAN };
                }
                None => self.det_f[i] = point.log_volume.exp(),
            }
        }
        self.mirror_points();
        self.load_current_stresses();
    }

    /// After particles were converted within the step: the current mode refreshed, its pairs and
    /// corrections assembled again for pass 2 (the converted particles' stresses as they are).
    pub(super) fn reassemble_current_mode(&mut self) {
        self.refresh_current_mode(true);
        if self.comminuted.current().is_empty() {
            return;
        }
        self.assemble_current_mode();
        self.load_current_stresses();
    }

    fn assemble_current_mode(&mut self) {
        let points = &self.material_point;
        self.comminuted.assemble(
            &self.position,
            &self.velocity,
            &self.active,
            &self.pairs,
            &self.bonds,
            |i| points[i].log_volume,
            &self.initial_volume,
        );
    }

    fn load_current_stresses(&mut self) {
        let points = &self.material_point;
        self.comminuted.load_stresses(|i| points[i].stress, self.constants.wave_speed);
    }
}

#[cfg(test)]
mod tests;
