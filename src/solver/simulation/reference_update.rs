//! The reference configuration replaced by the current one (docs/MODEL.md §1; LAMMPS SMD's
//! `*UPDATE_PAIRWISE`): when it is due, and what each reference configuration derives (pairs,
//! bonds, pair layout, hourglass wave speeds).

use super::Simulation;
use crate::solver::layout;
use crate::solver::neighbours::NeighbourList;
use crate::solver::reference::ReferencePairs;
use crate::solver::tensor::{Mat3, dot, norm, sub};
use rayon::prelude::*;

impl Simulation {
    /// Whether a bonded pair of active particles has moved apart by `reference_update` supports
    /// since the reference configuration was set: (r - r0) / H beyond it (LAMMPS SMD's
    /// `*UPDATE_PAIRWISE`). r - r0 <= |u_i| + |u_j| for the displacements u from the reference, so
    /// only the rows of a particle displaced by half that are read.
    pub(super) fn reference_update_due(&self) -> bool {
        let ratio = self.numerics.reference_update;
        if ratio == 0.0 {
            return false;
        }
        let reach = ratio * self.constants.support;
        let (pairs, bonds, x, active) = (&self.pairs, &self.bonds, &self.position, &self.active);
        let x0 = pairs.reference();
        (0..x.len()).into_par_iter().any(|i| {
            let u = sub(x[i], x0[i]);
            if !(active[i] && dot(u, u) > 0.25 * reach * reach) {
                return false;
            }
            let row = pairs.of(i);
            row.partner.iter().zip(row.r0).zip(&bonds[i]).any(|((&j, &r0), &bond)| {
                let dx = sub(x[j as usize], x[i]);
                bond > 0.0 && active[j as usize] && dot(dx, dx) > (r0 + reach) * (r0 + reach)
            })
        })
    }

    /// The reference configuration becomes the current one (LAMMPS SMD's
    /// `fix smd/tlsph_reference_configuration`; Vignjevic, Reveles & Campbell 2006): X := x, F := I,
    /// V := J V, and the pairs are found again among the active particles. The material keeps its
    /// history, its unrotated stress turned into the current frame (the new reference's unrotated
    /// frame). A pair of the old reference keeps its bond, cut or not; a new pair is bonded unless
    /// the crack band of one of its particles has opened, so that no crack heals. Both rows of a
    /// pair get the same weight. A particle left without a neighbourhood that spans space is
    /// deleted as in a bond update.
    pub(super) fn update_reference(&mut self) {
        let n = self.position.len();
        let (active, f, det_f, zone) = (&self.active, &self.deformation_gradient, &self.det_f, &self.comminuted);
        (&mut self.material_point, &mut self.dilation, &mut self.volume).into_par_iter().enumerate().for_each(
            |(i, (point, dilation, volume))| {
                if !active[i] {
                    return;
                }
                // An active particle's F has a polar decomposition (pass 1 removes the others); a
                // border particle's stress is in the current frame already.
                if let Some((rotation, _)) = f[i].polar_decomposition().filter(|_| !zone.is_current(i)) {
                    let turn = |m: &Mat3| rotation.matmul(m).matmul(&rotation.transpose());
                    point.stress = turn(&point.stress);
                    point.effective_stress = turn(&point.effective_stress);
                }
                *dilation *= det_f[i];
                *volume = self.initial_volume[i] * *dilation;
            },
        );
        let neighbours = NeighbourList::build_among(&self.position, self.kernel.support(), &self.active);
        let pairs = ReferencePairs::build(&self.position, &neighbours, &self.kernel);
        let (old, old_bonds) = (&self.pairs, &self.bonds);
        let (points, limit) = (&self.material_point, &self.failure_strain);
        let open = |k: usize| points[k].tensile_history >= limit[k];
        self.bonds = (0..n)
            .into_par_iter()
            .map(|i| {
                let old_row = old.of(i);
                pairs
                    .of(i)
                    .partner
                    .iter()
                    .map(|&j| match old_row.find(j as usize) {
                        Some(k) => old_bonds[i][k],
                        None if open(i) || open(j as usize) => 0.0,
                        None => 1.0,
                    })
                    .collect()
            })
            .collect();
        for (i, (loose, row)) in self.loose.iter_mut().zip(&self.bonds).enumerate() {
            *loose |= row.contains(&0.0);
            // A new unbonded pair touches from where it is (the map keeps an older pair's entry).
            for (&j, _) in pairs.of(i).partner.iter().zip(row).filter(|&(&j, &bond)| bond == 0.0 && i < j as usize) {
                let d = norm(sub(self.position[j as usize], self.position[i]));
                self.cut_distance.entry((i as u32, j)).or_insert(d);
            }
        }
        let layout =
            layout::choose(self.numerics.pair_layout, &pairs, self.discretisation.spacing_m, &self.mass, &self.volume);
        self.tiles = layout.tiles;
        self.pair_layout = self.pair_layout.then(layout.layout);
        self.pair_layout_why = layout.why;
        self.stale_bond_rows.fill(true);
        self.hourglass_speed = hourglass_wave_speeds(
            &pairs,
            &self.mass,
            &self.volume,
            self.discretisation.spacing_m,
            self.numerics.hourglass_alpha * self.material.elastic().youngs_modulus(),
            self.kernel.support(),
        );
        self.pairs = pairs;
        for (i, f) in self.deformation_gradient.iter_mut().enumerate() {
            if self.active[i] {
                *f = Mat3::IDENTITY;
                self.det_f[i] = 1.0;
            }
        }
        self.row_changed.clone_from(&self.active);
        self.rebuild_shape_inverses();
        // The border particles' partners are new.
        self.comminuted.invalidate();
        self.reference_updates += 1;
    }
}

/// Per particle, the wave speed c_hg = (dx / 2) omega of a chain of spacing dx whose highest
/// frequency is that of the particle's elastic hourglass springs (m/s), so that the CFL limit counts
/// them as it counts the stress. omega^2 = 2 sum_j k_ij / m_i bounds the springs' highest frequency
/// (Gershgorin; exact for a chain), with k_ij = 1/2 alpha E V_i V_j W R^2 / ((R^2 + 0.01 H^2)
/// (R + 0.1 H)(R + 0.01 H)) the elastic form's force per unit of projected error at the reference
/// distance R (`forces::pair_force`). `stiffness` is alpha E.
pub(super) fn hourglass_wave_speeds(
    pairs: &ReferencePairs,
    mass: &[f64],
    volume: &[f64],
    spacing: f64,
    stiffness: f64,
    support: f64,
) -> Vec<f64> {
    (0..mass.len())
        .into_par_iter()
        .map(|i| {
            let row = pairs.of(i);
            let springs: f64 = row
                .partner
                .iter()
                .zip(row.hourglass_weight)
                .zip(row.r0)
                .map(|((&j, &weight), &r)| {
                    0.5 * stiffness * volume[i] * volume[j as usize] * weight * r * r
                        / ((r + 0.1 * support) * (r + 0.01 * support))
                })
                .sum();
            0.5 * spacing * (2.0 * springs / mass[i]).sqrt()
        })
        .collect()
}
