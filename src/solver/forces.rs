//! Pass 2 of a step: the pair forces from the stress (first Piola-Kirchhoff), the artificial
//! viscosity and the hourglass control. Every pair force is exactly antisymmetric (docs/MODEL.md §1),
//! so each pair is evaluated once, on the upper half of the rows (j > i), and added to i and
//! subtracted from j: half the work of a gather over full rows, and momentum conserved to the last
//! bit. Lattice bodies take the same pair forces in vector lanes instead (`tiles`). Does not integrate.
//!
//! The scatter stays deterministic under any thread count: particles are cut into fixed blocks (a
//! quarter of the widest index span of a pair, or more), so a block's pairs write only into itself
//! and the next `reach` blocks. Blocks b = c (mod reach + 1) write disjoint windows and run in
//! parallel in phase c, which leaves every particle's sum in one fixed order.

use super::reference::{PairRow, ReferencePairs};
use super::tensor::{Mat3, Vec3, sub};
use rayon::prelude::*;

/// Per-run constants of the pair forces.
#[derive(Clone, Copy, Debug)]
pub struct ForceConstants {
    /// Support radius H (m).
    pub support: f64,
    /// Reference longitudinal wave speed c0 (m/s), the viscosity's signal speed.
    pub wave_speed: f64,
    /// Reference density rho0 (kg/m^3).
    pub density: f64,
    /// Young's modulus E (Pa), the hourglass stiffness scale.
    pub youngs_modulus: f64,
    pub viscosity_q1: f64,
    pub viscosity_q2: f64,
    pub hourglass_alpha: f64,
}

/// Read-only views of the fields a force evaluation gathers.
pub struct ForceInputs<'a> {
    pub constants: ForceConstants,
    pub mass: &'a [f64],
    pub volume: &'a [f64],
    pub position: &'a [Vec3],
    pub velocity: &'a [Vec3],
    pub deformation_gradient: &'a [Mat3],
    pub pk1_corrected: &'a [Mat3],
    /// 1 - D per particle (the combined damage): the share of hourglass control it keeps.
    pub undamaged: &'a [f64],
    /// Equivalent plastic strain per particle, the hourglass control's switch to its viscous form.
    pub plastic_strain: &'a [f64],
}

/// The largest rate of approach or separation a pair's viscous forms see, as a share of c0 (LAMMPS
/// SMD's `pair_smd_tlsph.cpp`, `LimitDoubleMagnitude(delVdotDelR, 0.01 c0)`).
pub const VISCOUS_RATE_LIMIT: f64 = 0.01;

/// Above this equivalent plastic strain of either particle a pair's hourglass control is viscous
/// (LAMMPS SMD's `pair_smd_tlsph.cpp`, after Ganzenmüller, CMAME 286 (2015) 87): a spring of the
/// elastic modulus would resist plastic flow, which is not affine at the kernel's scale.
pub const PLASTIC_HOURGLASS_STRAIN: f64 = 1e-3;

/// The viscous hourglass form's least error |gamma| / r0 (LAMMPS SMD's, against instability when the
/// error is near zero).
pub const HOURGLASS_ERROR_FLOOR: f64 = 0.05;

/// The force on one particle, with the non-physical parts kept apart for the energy ledger.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ParticleForce {
    /// Sum of all pair forces (N).
    pub total: Vec3,
    /// Artificial-viscosity part (N).
    pub viscous: Vec3,
    /// Hourglass-control part (N).
    pub hourglass: Vec3,
    /// Contact force from the projectile (N), included in `total`, and its friction part.
    pub contact: Vec3,
    pub contact_friction: Vec3,
    /// Contact force from other particles (N, `collision`), included in `total`, and its dashpot
    /// and friction parts.
    pub collision: Vec3,
    pub collision_damping: Vec3,
    pub collision_friction: Vec3,
}

impl ParticleForce {
    #[inline(always)]
    pub(super) fn add(&mut self, sign: f64, f: &PairForce) {
        for a in 0..3 {
            self.total[a] += sign * f.total[a];
            self.viscous[a] += sign * f.viscous[a];
            self.hourglass[a] += sign * f.hourglass[a];
        }
    }
}

/// The force of one pair on its first particle i; j feels the opposite.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PairForce {
    total: Vec3,
    viscous: Vec3,
    hourglass: Vec3,
}

/// Overwrites `out` with the pair forces on every particle (contact left zero); each pair is weighted
/// by its bond weight s_ij (a broken bond has 0).
/// Tied to `tiles::PairTiles::pair_forces` by the test `tiles::tests::the_lanes_give_the_pair_forces_of_the_scatter`.
pub fn pair_forces(pairs: &ReferencePairs, bonds: &[Vec<f64>], input: &ForceInputs, out: &mut [ParticleForce]) {
    let c = input.constants;
    match (c.viscosity_q1 > 0.0 || c.viscosity_q2 > 0.0, c.hourglass_alpha > 0.0) {
        (true, true) => scatter::<true, true>(pairs, bonds, input, out),
        (true, false) => scatter::<true, false>(pairs, bonds, input, out),
        (false, true) => scatter::<false, true>(pairs, bonds, input, out),
        (false, false) => scatter::<false, false>(pairs, bonds, input, out),
    }
}

fn scatter<const VISCOSITY: bool, const HOURGLASS: bool>(
    pairs: &ReferencePairs,
    bonds: &[Vec<f64>],
    input: &ForceInputs,
    out: &mut [ParticleForce],
) {
    out.fill(ParticleForce::default());
    let (block, n) = (pairs.block_size(), out.len());
    for_each_window(out, block, pairs.block_reach(), |start, window| {
        for i in start..(start + block).min(n) {
            let row = pairs.of(i);
            let upper = pairs.upper_start(i);
            // Row i's own pairs add to a local copy: nothing else writes to i meanwhile (its partners
            // here are all j > i), so the sum and its order are those of adding in place.
            let mut own_i = window[i - start];
            let mut separations = [Separation::default(); BATCH];
            for first in (upper..row.len()).step_by(BATCH) {
                let batch = first..row.len().min(first + BATCH);
                for (s, &j) in separations.iter_mut().zip(&row.partner[batch.clone()]) {
                    *s = Separation::of(input.position[i], input.position[j as usize], input.constants.support);
                }
                for ((k, &bond), s) in batch.clone().zip(&bonds[i][batch]).zip(&separations) {
                    if bond == 0.0 {
                        continue;
                    }
                    let j = row.partner[k] as usize;
                    let f = pair_force::<VISCOSITY, HOURGLASS>(&row, k, j, bond, s, input);
                    own_i.add(1.0, &f);
                    window[j - start].add(-1.0, &f);
                }
            }
            window[i - start] = own_i;
        }
    });
}

/// Runs `block_task(start, window)` for every block of `block` items of `out`, where a block's task
/// writes only into its window: its own block and the next `reach`. Blocks `reach + 1` apart write
/// disjoint windows and run in parallel, phase by phase, so every item's sum has one fixed order
/// whatever the thread count.
pub(super) fn for_each_window<T: Send>(
    out: &mut [T],
    block: usize,
    reach: usize,
    block_task: impl Fn(usize, &mut [T]) + Sync,
) {
    let n = out.len();
    let stride = reach + 1;
    for phase in 0..stride {
        let mut tasks = Vec::new();
        let (mut rest, mut rest_start) = (&mut out[..], 0);
        for b in (phase..n.div_ceil(block)).step_by(stride) {
            let start = b * block;
            let window_end = ((b + stride) * block).min(n);
            let (window, tail) = std::mem::take(&mut rest)[start - rest_start..].split_at_mut(window_end - start);
            tasks.push((start, window));
            (rest, rest_start) = (tail, window_end);
        }
        tasks.into_par_iter().for_each(|(start, window)| block_task(start, window));
    }
}

/// Pairs whose separations are taken together before their forces: the square roots and divisions
/// of a batch are independent and overlap in the pipeline, where pair by pair each force waited on
/// its own (12 % of the elastic step, 2026-12-16; docs/PERFORMANCE.md's git history). The same
/// operations on the same values: the same bits.
const BATCH: usize = 16;

/// A pair's current separation x_j - x_i, its length, and the regularised inverse distances of the
/// LAMMPS SMD pair forms.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Separation {
    dx: Vec3,
    r: f64,
    inv_soft: f64,
    inv_direction: f64,
}

impl Separation {
    #[inline(always)]
    pub(super) fn of(xi: Vec3, xj: Vec3, h: f64) -> Separation {
        let dx = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
        let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        Separation { dx, r, inv_soft: 1.0 / (r + 0.1 * h), inv_direction: 1.0 / (r + 0.01 * h) }
    }
}

/// LAMMPS SMD's mu_ij = H w / (r + 0.1 H) of a pair at separation `dx` with relative velocity `dv`,
/// support `h` and `inv_soft` = 1 / (r + 0.1 H): w = (x_ij . v_ij) / (r + 0.1 H), the pair's rate of
/// approach (negative) or separation, limited to VISCOUS_RATE_LIMIT of c0. The total-Lagrangian pairs
/// and the comminuted zone's (`comminuted`) both take it from here; the lanes repeat it.
#[inline(always)]
pub(super) fn approach_rate(c: &ForceConstants, h: f64, dx: Vec3, dv: Vec3, inv_soft: f64) -> f64 {
    let rate_limit = VISCOUS_RATE_LIMIT * c.wave_speed;
    let w = ((dx[0] * dv[0] + dx[1] * dv[1] + dx[2] * dv[2]) * inv_soft).clamp(-rate_limit, rate_limit);
    h * w * inv_soft
}

/// The artificial viscosity's pair pressure Pi_ij = -(q1 c0 + q2 |mu|) mu / rho0 on an approaching
/// pair (mu < 0), zero on a separating one (Monaghan's form, as LAMMPS SMD codes it). The pair
/// force is m_i m_j Pi W'(r) / (r + 0.01 H) along x_ij.
#[inline(always)]
pub(super) fn viscous_pressure(c: &ForceConstants, mu: f64) -> f64 {
    // A select, not f64::min, whose choice between -0 and +0 is unspecified: the lanes do the same.
    let approach = if mu < 0.0 { mu } else { 0.0 };
    -(c.viscosity_q1 * c.wave_speed + c.viscosity_q2 * approach.abs()) * approach / c.density
}

/// The pair force on i from j, in the LAMMPS SMD pair forms.
/// Tied to `tiles::lane_forces` by the test `tiles::tests::the_lanes_give_the_pair_forces_of_the_scatter`.
#[inline(always)]
pub(super) fn pair_force<const VISCOSITY: bool, const HOURGLASS: bool>(
    row: &PairRow,
    k: usize,
    j: usize,
    bond: f64,
    separation: &Separation,
    input: &ForceInputs,
) -> PairForce {
    let c = &input.constants;
    let h = c.support;
    let i = row.i;
    let dx0 = sub(row.reference[j], row.reference[i]);
    let dw_over_r = row.dw_over_r[k];
    let Separation { dx, r, inv_soft, inv_direction } = *separation;
    let vol_ij = input.volume[i] * input.volume[j] * bond;

    // Stress: f_i = -V_i V_j (P_i B_i + P_j B_j) g_ij (docs/MODEL.md §1).
    let (pi, pj) = (&input.pk1_corrected[i].0, &input.pk1_corrected[j].0);
    let g = [dw_over_r * dx0[0], dw_over_r * dx0[1], dw_over_r * dx0[2]];
    let mut total = [0.0; 3];
    for (k, t) in total.iter_mut().enumerate() {
        let (a, b) = (&pi[k], &pj[k]);
        *t = -vol_ij * ((a[0] + b[0]) * g[0] + (a[1] + b[1]) * g[1] + (a[2] + b[2]) * g[2]);
    }

    // LAMMPS SMD's mu_ij = H w / (r + 0.1 H), w = (x_ij . v_ij) / (r + 0.1 H) the pair's rate of
    // approach (negative) or separation, limited to 1 % of c0 as LAMMPS limits it: the viscous
    // stresses then stay below q1 rho0 c0 (0.01 c0) (H / (r + 0.1 H)), a small share of the
    // material's strength, however fast the flow.
    let (vi, vj) = (input.velocity[i], input.velocity[j]);
    let dv = [vj[0] - vi[0], vj[1] - vi[1], vj[2] - vi[2]];
    let mu = approach_rate(c, h, dx, dv, inv_soft);
    // W'(R), the reference kernel slope of the pair's viscous forms.
    let slope = dw_over_r * row.r0[k];

    // Artificial viscosity in the LAMMPS SMD pair form (Monaghan's), on approaching pairs only: it
    // resists compression and shocks, and a pair that separates (a crack opening, spall) is not
    // held back. Symmetric in i and j (the masses multiply first), so that the pair force is
    // antisymmetric to the bit.
    let mut viscous = [0.0; 3];
    if VISCOSITY {
        let magnitude = bond * (input.mass[i] * input.mass[j]) * viscous_pressure(c, mu) * slope * inv_direction;
        viscous = [magnitude * dx[0], magnitude * dx[1], magnitude * dx[2]];
    }

    // Hourglass control (Ganzenmüller, CMAME 286 (2015) 87; LAMMPS SMD's two forms): gamma, the
    // error of the separation predicted by the mean F, projected on the pair. Elastic pairs: pushed
    // back by a spring of stiffness alpha E, the projected error capped at 10 % of the pair distance.
    // Plastic pairs (PLASTIC_HOURGLASS_STRAIN): a viscosity alpha max(|gamma| / r0, 0.05) c0 that
    // acts only while the error grows. Both scaled by (1 - D_i)(1 - D_j), as LAMMPS SMD scales them:
    // by the crack damage alone, the viscous form resisted the crushed concrete's flow round a
    // penetrating nose like an artificial viscosity of 0.5 (docs/MODEL.md).
    let mut hourglass = [0.0; 3];
    if HOURGLASS {
        let (fi, fj) = (&input.deformation_gradient[i].0, &input.deformation_gradient[j].0);
        let (mut projected, mut error_squared) = (0.0, 0.0);
        for k in 0..3 {
            let (a, b) = (&fi[k], &fj[k]);
            let predicted = (a[0] + b[0]) * 0.5 * dx0[0] + (a[1] + b[1]) * 0.5 * dx0[1] + (a[2] + b[2]) * 0.5 * dx0[2];
            let gamma = predicted - dx[k];
            projected += gamma * dx[k];
            error_squared += gamma * gamma;
        }
        let intact = input.undamaged[i] * input.undamaged[j];
        let plastic = input.plastic_strain[i].max(input.plastic_strain[j]) > PLASTIC_HOURGLASS_STRAIN;
        let magnitude = if plastic {
            if mu * projected < 0.0 {
                let error = (error_squared.sqrt() / row.r0[k]).max(HOURGLASS_ERROR_FLOOR);
                let pressure = -(error * (c.hourglass_alpha * c.wave_speed)) * mu / c.density;
                intact * (bond * (input.mass[i] * input.mass[j]) * pressure * slope * inv_direction)
            } else {
                0.0
            }
        } else {
            let projected = (projected * inv_soft).clamp(-0.1 * r, 0.1 * r);
            intact
                * (-c.hourglass_alpha
                    * c.youngs_modulus
                    * vol_ij
                    * row.hourglass_weight[k]
                    * 0.5
                    * projected
                    * inv_direction)
        };
        hourglass = [magnitude * dx[0], magnitude * dx[1], magnitude * dx[2]];
    }
    for a in 0..3 {
        total[a] = total[a] + viscous[a] + hourglass[a];
    }
    PairForce { total, viscous, hourglass }
}
