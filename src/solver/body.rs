//! What the solver is given: particles in their reference configuration, their weights, the
//! material, the numerics and the prescribed velocities. Built by `scene`; the solver never reads files.

use super::collision::CollisionLaw;
use super::kernel::KernelKind;
use super::layout::PairLayoutChoice;
use super::material::Material;
use super::projectile::{ContactLaw, Projectile};
use super::symmetry::Symmetry;
use super::tensor::Vec3;
use serde::{Deserialize, Serialize};

/// The particles of one deformable body, in the reference configuration.
///
/// Masses and volumes are per particle and independent: heterogeneity changes exactly these weights
/// (V_j = m_j / rho), so nothing in the solver assumes that they are equal.
#[derive(Clone, Debug)]
pub struct Body {
    /// Reference positions X_i (m).
    pub position: Vec<Vec3>,
    /// Particle masses m_i (kg).
    pub mass: Vec<f64>,
    /// Reference volumes V_i (m^3), the weights of the SPH sums.
    pub volume: Vec<f64>,
    /// Factor on the tensile strength, f_c and G_F of each particle (1 without heterogeneity).
    pub strength_factor: Vec<f64>,
    /// Initial velocities (m/s).
    pub velocity: Vec<Vec3>,
    /// Lattice spacing dx (m); the smoothing length is kappa * dx whatever the weights.
    pub spacing: f64,
    /// Velocity components held at prescribed values (boundary sets), one entry per particle at most.
    pub constraints: Vec<Constraint>,
}

/// Prescribed velocity components of one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    pub particle: u32,
    /// Which components (x, y, z) are prescribed.
    pub mask: [bool; 3],
    /// The prescribed values (m/s); only the masked components are used.
    pub velocity: Vec3,
}

/// Numerical parameters of a run, already validated (see `scene` for ranges).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Numerics {
    /// Smoothing kernel (default cubic B-spline).
    pub kernel: KernelKind,
    /// Smoothing length as a multiple of the lattice spacing, h = kappa dx; support 2h (default 1.2).
    pub kappa: f64,
    /// Correct the kernel gradient with the shape matrix K_i^-1 (default true).
    pub gradient_correction: bool,
    /// Linear artificial-viscosity coefficient Q1 (dimensionless; the scene's default 0.06, `scene::file`).
    pub viscosity_q1: f64,
    /// Quadratic artificial-viscosity coefficient Q2 (dimensionless; the scene's default 0).
    pub viscosity_q2: f64,
    /// Hourglass-control amplitude alpha (dimensionless, default 10, as in the LAMMPS SMD examples).
    pub hourglass_alpha: f64,
    /// Time-step safety factor C in dt = C H / (c + |v|max), H the support radius (default 0.1).
    pub dt_safety: f64,
    /// Simulated end time (s).
    pub end_time: f64,
    /// Interval between history samples (s).
    pub output_interval: f64,
    /// When a run may stop before its end time.
    pub stop: StopRule,
    /// How bonds separate: the rule that turns damage into cracks and debris.
    pub separation: Separation,
    /// The reference configuration is updated once a bonded pair has moved apart by this many
    /// supports H, (r - r0) / H (LAMMPS SMD's `*UPDATE_PAIRWISE`; docs/MODEL.md §1); 0 keeps the
    /// initial one (default 1).
    pub reference_update: f64,
    /// How the pairs are laid out: "auto" (default; the vector lanes where the body is a lattice) or
    /// "rows" (the scalar path whatever the body). Same physics; the sums' order differs (`layout`).
    pub pair_layout: PairLayoutChoice,
    /// What becomes of a particle that leaves the total-Lagrangian continuum.
    pub comminution: Comminution,
}

/// What becomes of a particle that leaves the total-Lagrangian continuum (docs/MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Comminution {
    /// It becomes an updated-Lagrangian particle of the comminuted zone (`solver::comminuted`): it
    /// keeps its mass, momentum, stress and history, and flows as crushed concrete.
    #[default]
    UpdatedLagrangian,
    /// It is deleted: it keeps its mass and momentum and acts only through particle contact (the
    /// model before the comminuted zone, kept to compare against).
    Debris,
}

/// How the bonds between particles separate (docs/MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Separation {
    /// Bonds stay whole, damage acting on the stress alone, until a bond's own stretch reaches the
    /// strain at which the crack band of either particle carries 1 % of its tensile strength; then it
    /// is cut (LAMMPS SMD's maximum pairwise strain, with the limit taken from G_F and the particle
    /// size). No particle fails by damage; one left with fewer than half its bonds is debris
    /// (concrete only).
    Stretch,
    /// Bonds never separate: damage acts on the stress alone, and only the det F bounds and
    /// degenerate neighbourhoods delete particles.
    Never,
    /// Concrete separates only where it has opened: a bond is cut once its stretch reaches the crack
    /// band's failure strain while the crack band of one of its particles has opened (it carries at
    /// most 1 % of f_t) and nothing holds it shut (the pair's nominal pressure is at most f_t), or
    /// where it passes through the projectile. Compressed and confined material keeps every bond
    /// however far it flows; damage acts on the stress alone (docs/MODEL.md). A particle whose
    /// remaining bonds span space worse than the intact body's corners do is debris.
    #[default]
    Opening,
}

/// When a run has answered its question and may stop before the end time (checked at every history
/// sample, over the last `SETTLING_SAMPLES` samples).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// The projectile has left (beyond the rear or moving back), is out of contact, and the summed
    /// damage no longer changes: the damage field is final.
    #[default]
    DamageSettled,
    /// The residual velocity is known: the projectile left and its velocity no longer changes, or it
    /// stopped moving forward in the target (embedded or rebounding). The damage may still grow.
    ResidualVelocity,
}

/// Everything one simulation needs.
#[derive(Clone, Debug)]
pub struct Setup {
    pub body: Body,
    pub material: Material,
    pub numerics: Numerics,
    /// The rigid projectile and its contact law, if the scene has one.
    pub projectile: Option<(Projectile, ContactLaw)>,
    /// Particle-particle contact, if the scene has it.
    pub collision: Option<CollisionLaw>,
    /// The mirror planes the body is cut at (`symmetry`): the body given is the part on their
    /// positive sides, and every result is the whole body's.
    pub symmetry: Symmetry,
}
