//! The rigid projectile: a solid of revolution (flat, hemispherical or ogive nose on a cylinder) given
//! by its exact signed distance, and its translational state. Rotation is not modelled: the axis keeps
//! its initial direction, which is exact for normal impact and an approximation for oblique impact.
//! Its penalty contact law (`ContactLaw`) gives the force on one particle; the step applies it
//! (`simulation::step`).

use super::tensor::{Vec3, add, dot, norm, scale, sub};
use serde::Serialize;

/// Nose shape of the projectile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "nose", rename_all = "snake_case")]
pub enum Nose {
    /// A flat face.
    Flat,
    /// A tangent ogive of calibre-radius-head `crh` = S / d (S the arc radius, d the diameter);
    /// crh = 0.5 is the hemisphere.
    Ogive { crh: f64 },
}

/// The projectile's geometry in its own frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProjectileShape {
    pub nose: Nose,
    /// Shank radius R (m).
    pub radius: f64,
    /// Overall length, tip to rear face (m); at least the nose length.
    pub length: f64,
}

/// A signed distance and the outward surface normal at the closest point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Distance to the surface (m), negative inside.
    pub distance: f64,
    /// Outward unit normal.
    pub normal: Vec3,
    /// The distance's gradient is `gradient_weight` times the normal: 1, except on the axis inside
    /// an ogive nose (`surface_point`), where it is shorter.
    pub gradient_weight: f64,
}

impl ProjectileShape {
    /// Length of the nose along the axis (m): R sqrt(4 crh - 1) for an ogive, 0 for a flat nose.
    pub fn nose_length(&self) -> f64 {
        match self.nose {
            Nose::Flat => 0.0,
            Nose::Ogive { crh } => self.radius * (4.0 * crh - 1.0).sqrt(),
        }
    }

    /// Volume (m^3), for a density check of the given mass.
    pub fn volume(&self) -> f64 {
        let r = self.radius;
        let ln = self.nose_length();
        let nose = match self.nose {
            Nose::Flat => 0.0,
            Nose::Ogive { .. } => {
                // Simpson on pi r(s)^2 over the nose; r(s)^2 is smooth, 200 panels are exact to 1e-10.
                let n = 200;
                let h = ln / n as f64;
                let area = |s: f64| std::f64::consts::PI * self.profile_radius(s).powi(2);
                let inner: f64 = (1..n).map(|k| area(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum();
                h / 3.0 * (area(0.0) + inner + area(ln))
            }
        };
        nose + std::f64::consts::PI * r * r * (self.length - ln)
    }

    /// Radius of the profile at distance s behind the tip (m).
    pub fn profile_radius(&self, s: f64) -> f64 {
        match self.nose {
            Nose::Flat => self.radius,
            Nose::Ogive { crh } => {
                let ln = self.nose_length();
                if s >= ln {
                    return self.radius;
                }
                let arc = 2.0 * crh * self.radius;
                (self.radius - arc) + (arc * arc - (s - ln) * (s - ln)).max(0.0).sqrt()
            }
        }
    }

    /// Signed distance in the meridian half-plane: s behind the tip along the axis, rho >= 0 from the
    /// axis. Returns (distance, outward normal (n_s, n_rho)).
    fn meridian_distance(&self, s: f64, rho: f64) -> (f64, [f64; 2]) {
        let r = self.radius;
        let ln = self.nose_length();
        let p = [s, rho];
        let inside = s >= 0.0 && s <= self.length && rho <= self.profile_radius(s);
        let mut best = (f64::INFINITY, [0.0; 2], [0.0; 2]); // (distance, closest point, piece normal)
        let mut consider = |q: [f64; 2], piece_normal: [f64; 2]| {
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            if d < best.0 {
                best = (d, q, piece_normal);
            }
        };
        // Shank side, from the shoulder to the rear, and the rear face.
        consider([s.clamp(ln, self.length), r], [0.0, 1.0]);
        consider([self.length, rho.clamp(0.0, r)], [1.0, 0.0]);
        match self.nose {
            Nose::Flat => consider([0.0, rho.clamp(0.0, r)], [-1.0, 0.0]),
            Nose::Ogive { crh } => {
                let arc = 2.0 * crh * r;
                let centre = [ln, r - arc];
                let v = [p[0] - centre[0], p[1] - centre[1]];
                let tip = [-ln, arc - r]; // tip - centre
                // The arc runs counter-clockwise from the shoulder direction (0, 1) to the tip direction.
                let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
                let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
                if cross([0.0, 1.0], v) >= 0.0 && cross(v, tip) >= 0.0 && len > 0.0 {
                    let n = [v[0] / len, v[1] / len];
                    consider([centre[0] + arc * n[0], centre[1] + arc * n[1]], n);
                } else {
                    consider([0.0, 0.0], [-1.0, 0.0]);
                    consider([ln, r], [0.0, 1.0]);
                }
            }
        }
        let (d, q, piece_normal) = best;
        // The gradient of the distance is along p - q; on the surface itself use the piece's normal.
        let normal = if d > 1e-12 * r {
            let sign = if inside { -1.0 } else { 1.0 };
            [sign * (p[0] - q[0]) / d, sign * (p[1] - q[1]) / d]
        } else {
            piece_normal
        };
        (if inside { -d } else { d }, normal)
    }

    /// Signed distance of point `x` for a projectile with its tip at `tip` flying along unit `axis`.
    /// On the axis itself every direction round it is equally near, and the distance has a ridge
    /// there: its derivative along the axis, the mean of the ring's normals, is their axial part
    /// alone (shorter than 1 inside an ogive nose), so the normal is the axis, weighted by that part.
    /// A unit normal in one fixed direction pushed every particle on the axis the same way sideways,
    /// and broke the mirror symmetry of a centred impact on a lattice with a particle column there.
    pub fn surface_point(&self, tip: Vec3, axis: Vec3, x: Vec3) -> SurfacePoint {
        let rel = sub(x, tip);
        let s = -dot(rel, axis);
        let radial = add(rel, scale(s, axis));
        let rho = norm(radial);
        let (distance, [n_s, n_rho]) = self.meridian_distance(s, rho);
        if rho > 1e-12 * self.radius {
            let normal = add(scale(-n_s, axis), scale(n_rho, scale(1.0 / rho, radial)));
            SurfacePoint { distance, normal, gradient_weight: 1.0 }
        } else {
            SurfacePoint { distance, normal: scale(-n_s.signum(), axis), gradient_weight: n_s.abs() }
        }
    }

    /// Radius of the smallest sphere around the tip that holds the whole projectile (m).
    pub fn bounding_radius(&self) -> f64 {
        (self.length * self.length + self.radius * self.radius).sqrt()
    }
}

/// The rigid projectile: shape, mass and translational state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projectile {
    pub shape: ProjectileShape,
    /// Mass M (kg).
    pub mass: f64,
    /// Unit vector along the flight direction, from the rear to the tip (fixed).
    pub axis: Vec3,
    /// Tip position (m).
    pub tip: Vec3,
    /// Velocity (m/s).
    pub velocity: Vec3,
}

/// Penalty contact between the projectile and the particles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContactLaw {
    /// Contact radius of a particle (m): it touches the projectile when its centre is this close.
    pub particle_radius: f64,
    /// Penalty stiffness of a particle of the lattice mass (N/m); scaled by each particle's mass.
    pub stiffness: f64,
    /// The lattice mass the stiffness refers to (kg).
    pub reference_mass: f64,
    /// Coulomb friction coefficient (dimensionless).
    pub friction: f64,
}

impl ContactLaw {
    /// Slip speed above which friction has its full Coulomb value; below it the force is
    /// proportional to the slip (regularised Coulomb, so that sticking does not chatter).
    pub const SLIP_REGULARISATION_M_S: f64 = 1e-3;

    /// Angular frequency of a particle on its penalty spring (rad/s), the same for every particle
    /// because the stiffness is proportional to the mass.
    pub fn frequency(&self) -> f64 {
        (self.stiffness / self.reference_mass).sqrt()
    }

    /// The contact force on a particle of mass `mass` at `x` moving at `v` (N), with the
    /// projectile's surface point for that position; zero when not touching.
    pub fn force(&self, surface: SurfacePoint, mass: f64, relative_velocity: Vec3) -> Vec3 {
        self.force_parts(surface, mass, relative_velocity).0
    }

    /// `force`, and its friction part (N), which the energy ledger books apart from the spring's.
    pub fn force_parts(&self, surface: SurfacePoint, mass: f64, relative_velocity: Vec3) -> (Vec3, Vec3) {
        let overlap = self.particle_radius - surface.distance;
        if overlap <= 0.0 {
            return ([0.0; 3], [0.0; 3]);
        }
        let normal_force = self.stiffness * (mass / self.reference_mass) * overlap * surface.gradient_weight;
        let f = scale(normal_force, surface.normal);
        if self.friction > 0.0 {
            let slip = sub(relative_velocity, scale(dot(relative_velocity, surface.normal), surface.normal));
            let speed = norm(slip).max(Self::SLIP_REGULARISATION_M_S);
            let friction = scale(-(self.friction * normal_force / speed), slip);
            return (add(f, friction), friction);
        }
        (f, [0.0; 3])
    }
}
