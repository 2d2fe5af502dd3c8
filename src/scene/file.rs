//! The scene file as written (TOML, unknown keys rejected, units in the key names). Only the shape
//! of the file: `scene::Scene::try_from` validates it once.

use crate::solver::{Comminution, KernelKind, PairLayoutChoice, Separation, StopRule};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// A short name for reports (default: the file stem).
    pub name: Option<String>,
    pub block: BlockFile,
    pub material: MaterialFile,
    #[serde(default)]
    pub initial: InitialFile,
    #[serde(default)]
    pub boundary: Vec<BoundaryFile>,
    pub projectile: Option<super::projectile::ProjectileFile>,
    pub heterogeneity: Option<super::heterogeneity::HeterogeneityFile>,
    #[serde(default)]
    pub contact: super::projectile::ContactFile,
    pub numerics: NumericsFile,
}

/// A rectangular block on a regular cubic lattice, particles at cell centres.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BlockFile {
    /// Edge lengths along x, y, z (m).
    pub size_m: [f64; 3],
    /// Particle counts along x, y, z; give this or `spacing_m`.
    pub particles: Option<[u32; 3]>,
    /// Lattice spacing (m); give this or `particles`.
    pub spacing_m: Option<f64>,
    /// Position of the block's lower corner (m, default the origin).
    #[serde(default)]
    pub origin_m: [f64; 3],
    /// Largest move of a particle off its lattice site, per coordinate, in spacings (default 0: on
    /// the sites). An irregular packing has no planes of particles and no column on an axis.
    #[serde(default)]
    pub jitter_spacings: f64,
    /// Seed of the jitter's random moves (default 0); the same seed gives the same packing.
    pub jitter_seed: Option<u64>,
    /// Turn of the lattice about the impact axis (z) through the block's centre, in degrees (default
    /// 0: the lattice's axes along the block's edges). The turned lattice is cut to the block.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lattice_angle_deg: Option<f64>,
    /// Mirror planes through the impact axis, "x" (x = 0) and "y" (y = 0): the block given is the
    /// part on their positive sides, its min faces on the planes, and the results are the whole
    /// body's (docs/MODEL.md §8). Default none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub symmetry_planes: Vec<Axis>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    pub density_kg_m3: f64,
    pub bulk_modulus_pa: f64,
    pub shear_modulus_pa: f64,
    /// Concrete strength, damage and EOS (`[material.concrete]`); without it the body is elastic.
    pub concrete: Option<super::concrete::ConcreteFile>,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Uniform initial velocity of the block (m/s, default at rest).
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Face {
    XMin,
    XMax,
    YMin,
    YMax,
    ZMin,
    ZMax,
}

impl Face {
    pub fn axis(self) -> usize {
        match self {
            Face::XMin | Face::XMax => 0,
            Face::YMin | Face::YMax => 1,
            Face::ZMin | Face::ZMax => 2,
        }
    }

    pub fn is_min(self) -> bool {
        matches!(self, Face::XMin | Face::YMin | Face::ZMin)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

/// A boundary set: the particles within `layers` lattice layers of the named faces have the named
/// velocity components held at `velocity_m_s`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryFile {
    pub name: Option<String>,
    pub faces: Vec<Face>,
    /// Particle layers from each face (default 1).
    #[serde(default = "one")]
    pub layers: u32,
    /// Prescribed velocity (m/s, default zero: a fixed face).
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    /// Which components are prescribed (default all three).
    #[serde(default = "all_axes")]
    pub components: Vec<Axis>,
}

fn one() -> u32 {
    1
}

fn all_axes() -> Vec<Axis> {
    vec![Axis::X, Axis::Y, Axis::Z]
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsFile {
    #[serde(default)]
    pub kernel: KernelKind,
    /// h = kappa * spacing, support 2h (default 1.2, as in the paper).
    #[serde(default = "default_kappa")]
    pub kappa: f64,
    #[serde(default = "yes")]
    pub gradient_correction: bool,
    #[serde(default = "default_q1")]
    pub viscosity_q1: f64,
    #[serde(default = "default_q2")]
    pub viscosity_q2: f64,
    #[serde(default = "default_alpha")]
    pub hourglass_alpha: f64,
    #[serde(default = "default_dt_safety")]
    pub dt_safety: f64,
    pub end_time_s: f64,
    /// History sampling interval (s, default end_time_s / 100).
    pub output_interval_s: Option<f64>,
    /// When the run may stop early: "damage_settled" (default; the damage field is final) or
    /// "residual_velocity" (the projectile's fate is known).
    #[serde(default)]
    pub stop: StopRule,
    /// How bonds separate: "opening" (default; a bond goes where its crack band has opened and
    /// nothing holds it shut, docs/MODEL.md), "stretch" (at the failure strain alone, also in
    /// compression; concrete only) or "never" (damage acts on the stress alone).
    #[serde(default)]
    pub separation: Separation,
    /// Update the reference configuration once a bonded pair has moved apart by this many supports
    /// (default 1; 0 keeps the initial reference: a pure total-Lagrangian run).
    #[serde(default = "default_reference_update")]
    pub reference_update: f64,
    /// How the solver lays out the pairs: "auto" (default; the vector lanes where the body is a
    /// lattice) or "rows" (the plain scalar path, whatever the body).
    #[serde(default)]
    pub pair_layout: PairLayoutChoice,
    /// What becomes of concrete the total-Lagrangian continuum can no longer follow:
    /// "updated_lagrangian" (default; it flows on as crushed concrete, docs/MODEL.md §3) or "debris"
    /// (it is deleted and acts only through particle contact: the model before, to compare against).
    #[serde(default)]
    pub comminution: Comminution,
}

fn default_kappa() -> f64 {
    1.2
}
fn yes() -> bool {
    true
}
/// The published practice for impact on solids, a linear pair dashpot of q1 c0 on approaching
/// pairs: Q1 = 0.06, Q2 = 0 in LAMMPS SMD's TLSPH impact example (`examples/PACKAGES/machdyn/
/// rubber_rings_3d`; its quasi-static strip pull uses 0.56 and 0 too), and 0.06 is LS-DYNA's default
/// linear bulk-viscosity coefficient. With q1 = 0.5 the viscous stress in the flow around a
/// penetrating rod, q1 rho0 c0 h |grad v|, reaches the concrete's strength (docs/MODEL.md).
fn default_q1() -> f64 {
    0.06
}
fn default_q2() -> f64 {
    0.0
}
fn default_alpha() -> f64 {
    10.0
}
fn default_dt_safety() -> f64 {
    0.1
}
/// One support: a bonded pair that has moved apart by H has left each other's current kernel
/// support, so the reference neighbourhood no longer describes the deformation around them. It is
/// the scale of LAMMPS SMD's default threshold (its ghost cutoff, the support plus the skin).
fn default_reference_update() -> f64 {
    1.0
}
