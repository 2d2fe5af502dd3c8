//! The projectile and contact sections of a scene file, their validation, and the rigid projectile
//! they place in front of the block. The projectile strikes the block's z_max face (the front face),
//! flying in -z when the obliquity is zero.

use super::{Invalid, Lattice, invalid};
use crate::solver::{CollisionLaw, ContactLaw, LinearElastic, Nose, Projectile, ProjectileShape};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoseFile {
    Flat,
    Hemispherical,
    Ogive,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectileFile {
    pub nose: NoseFile,
    /// Calibre radius head S/d of an ogive nose (ogive only; >= 0.5).
    pub crh: Option<f64>,
    pub diameter_m: f64,
    /// Overall length, tip to rear face (m).
    pub length_m: f64,
    pub mass_kg: f64,
    pub speed_m_s: f64,
    /// Angle between the flight direction and the face normal, tilted towards +x (degrees, default 0).
    #[serde(default)]
    pub obliquity_deg: f64,
    /// Aim point on the front face relative to its centre, (x, y) (m, default the centre).
    #[serde(default)]
    pub aim_offset_m: [f64; 2],
    /// Gap between the tip and the face at t = 0, along the flight direction (m, default 0).
    #[serde(default)]
    pub standoff_m: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Penalty stiffness k = penalty_factor * K * spacing for a particle of the lattice mass, scaled
    /// with each particle's mass (dimensionless, default 1).
    #[serde(default = "one")]
    pub penalty_factor: f64,
    /// Coulomb friction coefficient between projectile and particles (default 0).
    #[serde(default)]
    pub friction: f64,
    /// A particle touches the projectile when its centre comes within this many spacings of the
    /// surface, in [0, 1] (default 0: a rod displaces the mass of its own cross-section, rho pi a^2
    /// a length on any lattice; with 0.5, the sphere filling a lattice cell, a rod of radius a
    /// clears a hole of a + dx/2 in the particle centres, 1.8 times its area at 8.9 mm on the
    /// Hanchak slab; docs/MODEL.md).
    #[serde(default)]
    pub radius_spacings: f64,
    /// Whether loose particles (deleted, or with a broken bond) touch each other and the body, with
    /// the same penalty per unit mass (default true; false lets debris pass through matter).
    #[serde(default = "yes")]
    pub particles: bool,
    /// Their dashpot as a fraction of critical damping, in [0, 1] (default 1: fragments do not
    /// bounce; 0 is elastic, as LAMMPS SMD's Hertz contact).
    #[serde(default = "one")]
    pub particle_damping_ratio: f64,
    /// Coulomb friction coefficient between touching loose particles (default 0: frictionless debris).
    #[serde(default)]
    pub particle_friction: f64,
}

impl Default for ContactFile {
    fn default() -> Self {
        ContactFile {
            penalty_factor: 1.0,
            friction: 0.0,
            radius_spacings: 0.0,
            particles: true,
            particle_damping_ratio: 1.0,
            particle_friction: 0.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

/// The particle-particle contact of `[contact]`: radius spacing / 2 and the projectile contact's
/// frequency sqrt(k / m) = sqrt(penalty_factor K / rho) / spacing.
pub fn collision_law(
    contact: &ContactFile,
    lattice: &Lattice,
    material: &LinearElastic,
) -> Result<Option<CollisionLaw>, Invalid> {
    if !contact.particles {
        return Ok(None);
    }
    check_penalty(contact)?;
    let damping_ratio = contact.particle_damping_ratio;
    if !(0.0..=1.0).contains(&damping_ratio) {
        return Err(invalid("[contact] particle_damping_ratio", damping_ratio, "must be within [0, 1]"));
    }
    let friction = contact.particle_friction;
    if !(friction.is_finite() && friction >= 0.0) {
        return Err(invalid("[contact] particle_friction", friction, "must be zero or positive, and finite"));
    }
    let dx = lattice.spacing;
    let frequency = (contact.penalty_factor * material.bulk_modulus / material.density).sqrt() / dx;
    Ok(Some(CollisionLaw { radius: 0.5 * dx, frequency, damping_ratio, friction }))
}

fn check_penalty(contact: &ContactFile) -> Result<(), Invalid> {
    if !(contact.penalty_factor.is_finite() && contact.penalty_factor > 0.0) {
        return Err(invalid("[contact] penalty_factor", contact.penalty_factor, "must be positive and finite"));
    }
    Ok(())
}

/// A validated projectile, still in the scene's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectileSpec {
    pub shape: ProjectileShape,
    pub mass: f64,
    pub speed: f64,
    pub obliquity_rad: f64,
    pub aim_offset: [f64; 2],
    pub standoff: f64,
    pub penalty_factor: f64,
    pub friction: f64,
    /// The particles' contact radius in spacings.
    pub radius_spacings: f64,
}

pub fn validate(p: &ProjectileFile, contact: &ContactFile, lattice: &Lattice) -> Result<ProjectileSpec, Invalid> {
    let key = |k: &str| format!("[projectile] {k}");
    let positive = |k: &str, v: f64| super::positive(key(k), v);
    let radius = 0.5 * positive("diameter_m", p.diameter_m)?;
    let nose = match (p.nose, p.crh) {
        (NoseFile::Flat, None) => Nose::Flat,
        (NoseFile::Hemispherical, None) => Nose::Ogive { crh: 0.5 },
        (NoseFile::Ogive, Some(crh)) if crh.is_finite() && crh >= 0.5 => Nose::Ogive { crh },
        (NoseFile::Ogive, Some(crh)) => {
            return Err(invalid(key("crh"), crh, "must be at least 0.5 (0.5 is the hemisphere)"));
        }
        (NoseFile::Ogive, None) => {
            return Err(invalid(key("crh"), "missing", "an ogive nose needs its calibre radius head, e.g. crh = 3.0"));
        }
        (nose, Some(crh)) => {
            return Err(invalid(
                key("crh"),
                crh,
                format!("applies to an ogive nose only, not to nose = {}", super::file_value(&nose)),
            ));
        }
    };
    let shape = ProjectileShape { nose, radius, length: positive("length_m", p.length_m)? };
    if shape.length < shape.nose_length() {
        return Err(invalid(
            key("length_m"),
            p.length_m,
            format!("must be at least the nose length {:.6} m", shape.nose_length()),
        ));
    }
    let mass = positive("mass_kg", p.mass_kg)?;
    if !(p.speed_m_s.is_finite() && p.speed_m_s >= 0.0) {
        return Err(invalid(key("speed_m_s"), p.speed_m_s, "must be zero or positive, and finite"));
    }
    if !(0.0..=80.0).contains(&p.obliquity_deg) {
        return Err(invalid(key("obliquity_deg"), p.obliquity_deg, "must be within [0, 80] degrees"));
    }
    let half = [0, 1].map(|a| 0.5 * lattice.counts[a] as f64 * lattice.spacing);
    if (0..2).any(|a| !p.aim_offset_m[a].is_finite() || p.aim_offset_m[a].abs() >= half[a]) {
        return Err(invalid(
            key("aim_offset_m"),
            p.aim_offset_m,
            format!("must lie on the front face, within ±{half:?} m"),
        ));
    }
    if !(p.standoff_m.is_finite() && p.standoff_m >= 0.0) {
        return Err(invalid(key("standoff_m"), p.standoff_m, "must be zero or positive, and finite"));
    }
    check_penalty(contact)?;
    if !(contact.friction.is_finite() && contact.friction >= 0.0) {
        return Err(invalid("[contact] friction", contact.friction, "must be zero or positive, and finite"));
    }
    if !(0.0..=1.0).contains(&contact.radius_spacings) {
        return Err(invalid("[contact] radius_spacings", contact.radius_spacings, "must be within [0, 1] spacings"));
    }
    Ok(ProjectileSpec {
        shape,
        mass,
        speed: p.speed_m_s,
        obliquity_rad: p.obliquity_deg.to_radians(),
        aim_offset: p.aim_offset_m,
        standoff: p.standoff_m,
        penalty_factor: contact.penalty_factor,
        friction: contact.friction,
        radius_spacings: contact.radius_spacings,
    })
}

impl ProjectileSpec {
    /// The projectile with its tip on the front face at the aim point (less the standoff), and the
    /// contact law for particles of the contact radius on this lattice and material.
    pub fn build(&self, lattice: &Lattice, material: &LinearElastic) -> (Projectile, ContactLaw) {
        let dx = lattice.spacing;
        let (sin, cos) = self.obliquity_rad.sin_cos();
        let axis = [sin, 0.0, -cos];
        let face = [0, 1, 2].map(|a| lattice.origin[a] + lattice.counts[a] as f64 * dx);
        let centre = [0, 1].map(|a| lattice.origin[a] + 0.5 * lattice.counts[a] as f64 * dx + self.aim_offset[a]);
        let aim = [centre[0], centre[1], face[2]];
        let tip = [0, 1, 2].map(|a| aim[a] - self.standoff * axis[a]);
        let projectile =
            Projectile { shape: self.shape, mass: self.mass, axis, tip, velocity: axis.map(|c| self.speed * c) };
        let contact = ContactLaw {
            particle_radius: self.radius_spacings * dx,
            stiffness: self.penalty_factor * material.bulk_modulus * dx,
            reference_mass: material.density * dx * dx * dx,
            friction: self.friction,
        };
        (projectile, contact)
    }
}
