//! The comminuted zone (docs/MODEL.md §3): concrete that HJC's damage has crushed (D_c = 1), or that
//! the total-Lagrangian continuum can no longer follow (its bonds no longer span space, its shape
//! matrix is singular, or det F has left its bounds), is converted into an updated-Lagrangian SPH
//! particle, as LS-DYNA turns failing solids
//! into SPH particles (`*DEFINE_ADAPTIVE_SOLID_TO_SPH`) and Radioss and Impetus erode to SPH, "so
//! that mass and confinement are preserved". It keeps its mass, momentum, stress, J, compaction,
//! damage and books, and goes on as crushed concrete (`Concrete::update_comminuted`).
//!
//! A comminuted particle's velocity gradient is corrected over every particle within its current
//! support (after LAMMPS SMD's ULSPH, `pair_smd_ulsph.cpp`): L_i = G_i C_i, G_i = Σ_j w_ij (v_j - v_i)
//! ⊗ x_ij, C_i = K_i^-1, K_i = Σ_j w_ij x_ij ⊗ x_ij, w_ij = -V_j W'(r_ij) / r_ij, and its stress acts
//! through the adjoint of that gradient, the pair force f_i = -V_i V_j (W'/r) (sigma_i C_i + sigma_j
//! C_j) x_ij: momentum exact pair by pair, and the work of the forces the stress power the
//! particles book. An intact particle within reach of the zone (a **border** particle) is in the
//! same current mode: its velocity gradient runs over its bonded partners and the comminuted
//! particles in its support, so that both sides of the interface see a full neighbourhood and a
//! uniform stress crosses it unchanged; it keeps its bonds, its F (for the hourglass control and
//! the det F bounds) and the intact concrete's law. Bonded pairs of intact particles keep their
//! total-Lagrangian forces; the pairs of this module hold what acts in the current configuration.

pub mod kinematics;
pub mod pairs;

use super::forces::{ForceConstants, ParticleForce, approach_rate, viscous_pressure};
use super::kernel::{Kernel, KernelKind};
use super::kinematics::DET_F_MAX;
use super::reference::ReferencePairs;
use super::summary::{Conversions, Deletions};
use super::symmetry::{Flip, Ghosts};
use super::tensor::{Mat3, Vec3, sub};
use kinematics::CurrentSums;
use pairs::{Candidates, CurrentPair, Rows};
use rayon::prelude::*;

/// Why a particle leaves the total-Lagrangian continuum (the rules of docs/MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cause {
    DetFLow,
    DetFHigh,
    Degenerate,
    Separated,
    /// HJC's damage reached 1 (converted only: the model with debris deletes no crushed particle).
    Crushed,
}

impl Deletions {
    /// Counts one more particle of this cause.
    pub fn count(&mut self, cause: Cause) {
        match cause {
            Cause::DetFLow => self.det_f_low += 1,
            Cause::DetFHigh => self.det_f_high += 1,
            Cause::Degenerate => self.degenerate += 1,
            Cause::Separated => self.separated += 1,
            Cause::Crushed => unreachable!("no rule deletes a crushed particle"),
        }
    }
}

impl Conversions {
    /// Counts one more particle of this cause.
    pub fn count(&mut self, cause: Cause) {
        match cause {
            Cause::DetFLow => self.det_f_low += 1,
            Cause::DetFHigh => self.det_f_high += 1,
            Cause::Degenerate => self.degenerate += 1,
            Cause::Separated => self.separated += 1,
            Cause::Crushed => self.crushed += 1,
        }
    }
}

/// The largest J^(1/3) the smoothing length follows: DET_F_MAX's, beyond which the comminuted
/// particle's volume is mostly gaps between grains that part without load (its pressure is zero)
/// and a wider kernel would only gather particles that no longer touch it.
pub fn smoothing_growth_limit() -> f64 {
    DET_F_MAX.cbrt()
}

/// The Verlet list's skin in supports: the list is rebuilt when a particle has moved half of it,
/// an eighth of a support (0.3 spacings at kappa 1.2), about ten steps at the rod's speed.
const SKIN_SUPPORTS: f64 = 0.25;

/// How far from a particle another can act on it through the zone, or enter its neighbour list,
/// for a support H: its widest current support and the list's skin. The ghosts of a mirror plane
/// must reach this far (`symmetry`).
pub fn mirror_reach(support: f64) -> f64 {
    support * (smoothing_growth_limit() + SKIN_SUPPORTS)
}

/// Balsara's (1995) floor on the switch's denominator, in c0 / h: a particle at rest keeps its share
/// of the viscosity defined.
const BALSARA_FLOOR: f64 = 1e-4;

/// What a step's forces read of the particles.
pub struct ZoneInputs<'a> {
    pub constants: ForceConstants,
    pub mass: &'a [f64],
    pub velocity: &'a [Vec3],
}

/// The zone's state; `Simulation` holds one.
#[derive(Clone, Debug)]
pub struct ComminutedZone {
    /// False under `[numerics] comminution = "debris"`: a particle leaving the continuum is deleted.
    pub enabled: bool,
    kind: KernelKind,
    corrected: bool,
    /// kappa dx (m).
    smoothing_length: f64,
    member: Vec<bool>,
    border: Vec<bool>,
    /// The current-mode particles (comminuted and border), ascending, and each particle's place
    /// among them (u32::MAX for none).
    current: Vec<u32>,
    slot: Vec<u32>,
    /// Changes of the zone so far (conversions, reference updates): each makes the candidates stale.
    generation: u64,
    candidates: Candidates,
    /// The particles whose volume and smoothing length the pairs read: the candidates' ends and the
    /// border particles' partners, ascending.
    involved: Vec<u32>,
    /// Per particle (the involved ones): the current volume V0 J and smoothing length.
    volume: Vec<f64>,
    smoothing: Vec<f64>,
    pairs: Vec<CurrentPair>,
    rows: Rows,
    /// Per slot: the sums, the correction C, sigma C and Balsara's shear switch.
    sums: Vec<CurrentSums>,
    correction: Vec<Mat3>,
    stressed: Vec<Mat3>,
    compression_share: Vec<f64>,
    /// The particles converted, by cause.
    pub conversions: Conversions,
    /// The real particles (those before the ghosts of a mirror plane), and each ghost's source and
    /// reflection: a ghost's mode and its sums are its source's, reflected.
    real: usize,
    images: Vec<(u32, Flip)>,
}

/// Particles that entered or left the current mode at a refresh: their stress changes frame.
#[derive(Clone, Debug, Default)]
pub struct Transitions {
    pub entered: Vec<u32>,
    pub left: Vec<u32>,
}

impl ComminutedZone {
    pub fn new(n: usize, enabled: bool, kind: KernelKind, smoothing_length: f64, corrected: bool) -> ComminutedZone {
        ComminutedZone {
            enabled,
            kind,
            corrected,
            smoothing_length,
            member: vec![false; n],
            border: vec![false; n],
            current: Vec::new(),
            slot: vec![u32::MAX; n],
            generation: 0,
            candidates: Candidates::default(),
            involved: Vec::new(),
            volume: vec![0.0; n],
            smoothing: vec![0.0; n],
            pairs: Vec::new(),
            rows: Rows::default(),
            sums: Vec::new(),
            correction: Vec::new(),
            stressed: Vec::new(),
            compression_share: Vec::new(),
            conversions: Conversions::default(),
            real: n,
            images: Vec::new(),
        }
    }

    /// The zone of a body with the mirror planes' `ghosts`.
    pub fn with_ghosts(mut self, ghosts: &Ghosts) -> ComminutedZone {
        self.real = ghosts.real;
        self.images = ghosts.source.iter().copied().zip(ghosts.flip.iter().copied()).collect();
        self
    }

    /// Each ghost comminuted where its source is (the caller has taken it out of the continuum).
    pub fn mirror_members(&mut self) {
        for (k, &(source, _)) in self.images.iter().enumerate() {
            let (g, member) = (self.real + k, self.member[source as usize]);
            if self.member[g] != member {
                self.member[g] = member;
                self.border[g] &= !member;
                self.generation += 1;
            }
        }
    }

    /// Whether particle i is comminuted.
    pub fn is_member(&self, i: usize) -> bool {
        self.member[i]
    }

    pub fn members(&self) -> &[bool] {
        &self.member
    }

    /// Whether particle i is an intact particle in the current mode.
    pub fn is_border(&self, i: usize) -> bool {
        self.border[i]
    }

    /// Whether particle i is in the current mode (comminuted or border).
    pub fn is_current(&self, i: usize) -> bool {
        self.slot[i] != u32::MAX
    }

    pub fn is_empty(&self) -> bool {
        self.generation == 0
    }

    /// The current-mode particles, ascending.
    pub fn current(&self) -> &[u32] {
        &self.current
    }

    /// How many comminuted and border particles there are now, and how often the candidates were
    /// searched.
    pub fn counts(&self) -> (usize, usize, u64) {
        let real = |flags: &[bool]| flags[..self.real].iter().filter(|&&m| m).count();
        (real(&self.member), real(&self.border), self.candidates.builds)
    }

    /// Marks particle i comminuted; the caller has taken it out of the continuum.
    pub fn convert(&mut self, i: usize, cause: Cause) {
        self.member[i] = true;
        self.border[i] = false;
        self.generation += 1;
        self.conversions.count(cause);
    }

    /// Makes the candidates stale (the body's pairs changed: a reference update).
    pub fn invalidate(&mut self) {
        if !self.is_empty() {
            self.generation += 1;
        }
    }

    /// The support's largest radius (m) and the list's skin (m).
    fn reach(&self) -> (f64, f64) {
        let support = 2.0 * self.smoothing_length;
        (support * smoothing_growth_limit(), SKIN_SUPPORTS * support)
    }

    /// The smoothing length of a particle whose J is exp(log_volume): kappa dx J^(1/3), J^(1/3) at
    /// most `smoothing_growth_limit` (the lattice spacing, not the particle's weight V0^(1/3), is the
    /// scale: the heterogeneity's weights are not sizes).
    fn smoothing_of(&self, log_volume: f64) -> f64 {
        self.smoothing_length * (log_volume / 3.0).exp().min(smoothing_growth_limit())
    }

    /// Rebuilds the candidates where they are stale and sets the current mode from them: the
    /// comminuted particles and every intact particle (`active`) among the candidates' ends. A border
    /// particle leaves only where `allow_leaving` (at a step's start, before any stress update);
    /// within a step the zone only grows. Returns the particles whose mode changed.
    pub fn refresh(
        &mut self,
        position: &[Vec3],
        active: &[bool],
        pairs: &ReferencePairs,
        allow_leaving: bool,
    ) -> Transitions {
        let mut transitions = Transitions::default();
        let (radius, skin) = self.reach();
        if self.is_empty() || !self.candidates.stale(position, self.generation, skin) {
            return transitions;
        }
        self.candidates.build(position, &self.member, active, radius + skin, self.generation);
        let n = position.len();
        let mut near = vec![false; n];
        for &(a, b) in &self.candidates.pairs {
            near[a as usize] = true;
            near[b as usize] = true;
        }
        for i in 0..n {
            let intact = active[i] && !self.member[i];
            let border = match i.checked_sub(self.real) {
                // A ghost is in the current mode where its source is (the sources come first).
                Some(k) => intact && self.border[self.images[k].0 as usize],
                None => intact && (near[i] || (self.border[i] && !allow_leaving)),
            };
            if border && !self.border[i] {
                transitions.entered.push(i as u32);
            } else if !border && self.border[i] {
                transitions.left.push(i as u32);
            }
            self.border[i] = border;
        }
        self.slot.fill(u32::MAX);
        self.current = (0..n as u32).filter(|&i| self.member[i as usize] || self.border[i as usize]).collect();
        for (k, &i) in self.current.iter().enumerate() {
            self.slot[i as usize] = k as u32;
        }
        // The particles the pairs read: the candidates' ends, and the border particles with their
        // partners.
        for &i in &self.current {
            if self.border[i as usize] {
                near[i as usize] = true;
                for &j in pairs.of(i as usize).partner {
                    near[j as usize] = true;
                }
            }
        }
        self.involved = (0..n as u32).filter(|&i| near[i as usize]).collect();
        transitions
    }

    /// This step's pairs: the candidates with a comminuted end within their support, and the border
    /// particles' bonded partners within theirs; then each current-mode particle's row, its sums
    /// over it with the half-step velocities, and its correction. `log_volume` and
    /// `initial_volume` give each particle's J and V0.
    #[allow(clippy::too_many_arguments)] // the step's state, each a different field
    pub fn assemble(
        &mut self,
        position: &[Vec3],
        velocity: &[Vec3],
        active: &[bool],
        reference: &ReferencePairs,
        bonds: &[Vec<f64>],
        log_volume: impl Fn(usize) -> f64 + Sync,
        initial_volume: &[f64],
    ) {
        self.pairs.clear();
        if self.current.is_empty() {
            self.sums.clear();
            self.correction.clear();
            return;
        }
        let looked_up: Vec<(f64, f64)> = self
            .involved
            .par_iter()
            .map(|&i| {
                let l = log_volume(i as usize);
                (initial_volume[i as usize] * l.exp(), self.smoothing_of(l))
            })
            .collect();
        for (&i, &(v, h)) in self.involved.iter().zip(&looked_up) {
            (self.volume[i as usize], self.smoothing[i as usize]) = (v, h);
        }
        let (smoothing, kind) = (&self.smoothing, self.kind);
        let pair = |a: usize, b: usize, a_acts: bool, b_acts: bool, comminuted: bool| -> Option<CurrentPair> {
            let dx = sub(position[b], position[a]);
            let r2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
            let h = 0.5 * (smoothing[a] + smoothing[b]);
            let support = 2.0 * h;
            // Coincident particles have no direction between them: they exert nothing on each other.
            if !(r2 < support * support && r2 > 0.0) {
                return None;
            }
            let r = r2.sqrt();
            let (_, slope) = Kernel::new(kind, h).value_and_derivative(r);
            Some(CurrentPair { a: a as u32, b: b as u32, a_acts, b_acts, comminuted, dx, r, support, slope })
        };
        // A pair of two ghosts acts on ghosts alone, whose forces and sums are their sources'.
        let real = self.real;
        self.pairs.par_extend(
            self.candidates
                .pairs
                .par_iter()
                .filter(|&&(a, b)| (a.min(b) as usize) < real)
                .filter_map(|&(a, b)| pair(a as usize, b as usize, true, true, true)),
        );
        let (member, border, slot) = (&self.member, &self.border, &self.slot);
        let bonded: Vec<CurrentPair> = self
            .current
            .par_iter()
            .filter(|&&i| border[i as usize])
            .flat_map_iter(|&i| {
                let i = i as usize;
                let row = reference.of(i);
                row.partner
                    .iter()
                    .zip(&bonds[i])
                    .filter(move |&(&j, &bond)| {
                        let j = j as usize;
                        // A pair of two border particles is taken from its lower index.
                        bond > 0.0 && active[j] && !member[j] && !(border[j] && j < i) && i.min(j) < real
                    })
                    .filter_map(move |(&j, _)| {
                        let j = j as usize;
                        let (a, b) = (i.min(j), i.max(j));
                        pair(a, b, slot[a] != u32::MAX, slot[b] != u32::MAX, false)
                    })
            })
            .collect();
        self.pairs.extend(bonded);
        self.rows.build(&self.pairs, &self.slot, self.current.len());
        let (pairs, rows, volume, corrected) = (&self.pairs, &self.rows, &self.volume, self.corrected);
        self.sums = (0..self.current.len())
            .into_par_iter()
            .map(|k| {
                let i = self.current[k] as usize;
                let mut sums = CurrentSums::default();
                if i >= real {
                    return sums;
                }
                for &n in rows.of(k) {
                    let p = &pairs[n as usize];
                    let other = if p.a as usize == i { p.b } else { p.a } as usize;
                    let dv = sub(velocity[p.b as usize], velocity[p.a as usize]);
                    sums.add(-volume[other] * p.slope / p.r, p.dx, dv);
                }
                sums
            })
            .collect();
        self.correction = (self.sums.par_iter(), self.current.par_iter())
            .into_par_iter()
            .map(|(s, &i)| if (i as usize) < real { s.correction(corrected) } else { Mat3::IDENTITY })
            .collect();
        // A ghost's neighbourhood is cut off at the band's edge: its sums are its source's.
        for (k, &(source, flip)) in self.images.iter().enumerate() {
            let (g, s) = (self.slot[self.real + k], self.slot[source as usize]);
            if g != u32::MAX && s != u32::MAX {
                let (g, s) = (g as usize, s as usize);
                let sums = self.sums[s];
                self.sums[g] = CurrentSums {
                    shape: flip.mat(&sums.shape),
                    velocity: flip.mat(&sums.velocity),
                    partners: sums.partners,
                };
                self.correction[g] = flip.mat(&self.correction[s]);
            }
        }
    }

    /// Slot k's velocity gradient L = G C of the last `assemble`.
    pub fn velocity_gradient(&self, k: usize) -> Mat3 {
        self.sums[k].velocity.matmul(&self.correction[k])
    }

    /// Slot k's partners in the last `assemble`.
    pub fn partners(&self, k: usize) -> usize {
        self.sums.get(k).map_or(0, |s| s.partners)
    }

    /// Slot k's smoothing length (m) in the last `assemble`, or kappa dx if it had no pair.
    pub fn smoothing(&self, k: usize) -> f64 {
        let h = self.smoothing[self.current[k] as usize];
        if h > 0.0 { h } else { self.smoothing_length }
    }

    /// sigma C of every slot, from the current-frame Cauchy stresses, and Balsara's switch of its
    /// velocity gradient (`add_forces`), for the forces; `wave_speed` is c0 (m/s).
    pub fn load_stresses(&mut self, stress: impl Fn(usize) -> Mat3 + Sync, wave_speed: f64) {
        self.stressed = (0..self.current.len())
            .into_par_iter()
            .map(|k| stress(self.current[k] as usize).matmul(&self.correction[k]))
            .collect();
        self.compression_share = (0..self.current.len())
            .into_par_iter()
            .map(|k| {
                let l = self.velocity_gradient(k);
                let spin = (l - l.transpose()) * 0.5;
                let (divergence, curl) = (l.trace().abs(), (2.0 * spin.contract(&spin)).sqrt());
                divergence / (divergence + curl + BALSARA_FLOOR * wave_speed / self.smoothing(k))
            })
            .collect();
    }

    /// Adds the current configuration's pair forces to `out`: the stress of every end that acts,
    /// f_a = -V_a V_b (W'/r) (sigma_a C_a + sigma_b C_b) x_ab, and on the pairs with a comminuted
    /// end the artificial viscosity of the total-Lagrangian pairs (`forces::viscous_pressure`)
    /// with the pair's current support and kernel, times the mean of its ends' Balsara switches
    /// |div v| / (|div v| + |curl v| + 1e-4 c0 / h) (Balsara, J. Comput. Phys. 121 (1995) 357): the
    /// viscosity is there for compression and shocks, and the crushed concrete's flow round a nose
    /// is shear, in which particles sliding past each other approach and part again, and an
    /// approach-only viscosity takes energy at every passing (on the coarse paper target it took
    /// 6.4 % of the rod's loss without the switch, and V_r did not change without any). Each pair's
    /// force is added to a and taken from b, in pair order whatever the thread count.
    pub fn add_forces(&self, input: &ZoneInputs, out: &mut [ParticleForce]) {
        let c = &input.constants;
        let (volume, slot, stressed, share) = (&self.volume, &self.slot, &self.stressed, &self.compression_share);
        let viscosity = c.viscosity_q1 > 0.0 || c.viscosity_q2 > 0.0;
        let forces: Vec<(Vec3, Vec3)> = self
            .pairs
            .par_iter()
            .map(|p| {
                let (a, b) = (p.a as usize, p.b as usize);
                let mut stress = Mat3::ZERO;
                if p.a_acts {
                    stress += stressed[slot[a] as usize];
                }
                if p.b_acts {
                    stress += stressed[slot[b] as usize];
                }
                let weight = -volume[a] * volume[b] * p.slope / p.r;
                let f = stress.mul_vec(p.dx);
                let mut total = [weight * f[0], weight * f[1], weight * f[2]];
                let mut viscous = [0.0; 3];
                if viscosity && p.comminuted {
                    let (h, inv_soft) = (p.support, 1.0 / (p.r + 0.1 * p.support));
                    let dv = sub(input.velocity[b], input.velocity[a]);
                    let mu = approach_rate(c, h, p.dx, dv, inv_soft);
                    let switch = 0.5 * (share[slot[a] as usize] + share[slot[b] as usize]);
                    let magnitude =
                        switch * (input.mass[a] * input.mass[b]) * viscous_pressure(c, mu) * p.slope / (p.r + 0.01 * h);
                    viscous = [magnitude * p.dx[0], magnitude * p.dx[1], magnitude * p.dx[2]];
                    total = [0, 1, 2].map(|k| total[k] + viscous[k]);
                }
                (total, viscous)
            })
            .collect();
        for (p, (total, viscous)) in self.pairs.iter().zip(forces) {
            let a = &mut out[p.a as usize];
            for k in 0..3 {
                a.total[k] += total[k];
                a.viscous[k] += viscous[k];
            }
            let b = &mut out[p.b as usize];
            for k in 0..3 {
                b.total[k] -= total[k];
                b.viscous[k] -= viscous[k];
            }
        }
    }
}
