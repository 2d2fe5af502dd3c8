//! Constitutive models in the unrotated (corotational) frame: hypoelastic linear elasticity with a
//! linear equation of state, or concrete (`concrete`), and the state they carry per particle
//! (`MaterialPoint`). Pure per-particle functions; no neighbours, no time loop.

pub mod concrete;

use super::tensor::Mat3;
use concrete::Concrete;

/// The material of the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    LinearElastic(LinearElastic),
    Concrete(Concrete),
}

impl Material {
    /// The elastic constants (the concrete's initial, undamaged ones).
    pub fn elastic(&self) -> LinearElastic {
        match self {
            Material::LinearElastic(e) => *e,
            Material::Concrete(c) => {
                LinearElastic { density: c.density, bulk_modulus: c.bulk_modulus, shear_modulus: c.shear_modulus }
            }
        }
    }

    /// The longitudinal wave speed of a particle in its state (m/s): sqrt((K_t + 4G/3) J / rho0),
    /// with K_t the EOS's stiffest slope from the state (`Concrete::tangent_bulk_modulus`; K for
    /// the linear law), and J = det F, so that rho = rho0 / J.
    pub fn wave_speed_of(&self, point: &MaterialPoint, det_f: f64, strength: f64) -> f64 {
        let tangent = |c: &Concrete| c.tangent_bulk_modulus(point.volumetric_strain, point.max_compression);
        let (bulk, shear, density) = match self {
            Material::LinearElastic(e) => (e.bulk_modulus, e.shear_modulus, e.density),
            // The strength factor moves the crush point, and with it the EOS's branches.
            Material::Concrete(c) if strength == 1.0 => (tangent(c), c.shear_modulus, c.density),
            Material::Concrete(c) => (tangent(&c.scaled(strength)), c.shear_modulus, c.density),
        };
        ((bulk + 4.0 / 3.0 * shear) * det_f / density).sqrt()
    }

    /// The elastic energy a particle stores per unit reference volume (J/m^3).
    pub fn strain_energy_density(&self, point: &MaterialPoint, det_f: f64, strength: f64) -> f64 {
        match self {
            Material::LinearElastic(e) => {
                let sigma = &point.stress;
                let strain =
                    sigma.deviator() * (0.5 / e.shear_modulus) + Mat3::diagonal(sigma.trace() / (9.0 * e.bulk_modulus));
                0.5 * det_f * sigma.contract(&strain)
            }
            Material::Concrete(c) if strength == 1.0 => c.strain_energy_density(point, det_f),
            Material::Concrete(c) => c.scaled(strength).strain_energy_density(point, det_f),
        }
    }

    /// Advances a comminuted particle's stress over dt (`Concrete::update_comminuted`; the linear
    /// law is its own comminuted law, for verification). `rate` is the rate of deformation in the
    /// frame the stress is held in; the objective rotation is the caller's (`comminuted::kinematics`).
    pub fn update_comminuted(&self, point: &mut MaterialPoint, rate: &Mat3, det_f: f64, dt: f64, strength: f64) {
        match self {
            Material::LinearElastic(_) => self.update(point, rate, det_f, dt, f64::INFINITY, strength),
            Material::Concrete(c) if strength == 1.0 => c.update_comminuted(point, rate, det_f, dt),
            Material::Concrete(c) => c.scaled(strength).update_comminuted(point, rate, det_f, dt),
        }
    }

    /// Advances one particle's stress over dt; `rate` is the unrotated rate of deformation,
    /// `band_width` the crack-band width (m), `strength` the particle's strength factor.
    pub fn update(&self, point: &mut MaterialPoint, rate: &Mat3, det_f: f64, dt: f64, band_width: f64, strength: f64) {
        match self {
            Material::LinearElastic(e) => {
                point.stress = e.update_stress(&point.stress, rate, dt);
                point.effective_stress = point.stress;
                // The linear law needs no J; a comminuted particle's volume does (`comminuted`).
                point.log_volume += rate.trace() * dt;
            }
            Material::Concrete(c) if strength == 1.0 => c.update(point, rate, det_f, dt, band_width),
            Material::Concrete(c) => c.scaled(strength).update(point, rate, det_f, dt, band_width),
        }
    }
}

/// Isotropic linear elasticity, parameterised as the paper's Tab. 1 gives it (K and G).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearElastic {
    /// Reference mass density rho_0 (kg/m^3).
    pub density: f64,
    /// Bulk modulus K (Pa).
    pub bulk_modulus: f64,
    /// Shear modulus G (Pa).
    pub shear_modulus: f64,
}

impl LinearElastic {
    /// P-wave modulus M = K + 4G/3 (Pa).
    pub fn p_wave_modulus(&self) -> f64 {
        self.bulk_modulus + 4.0 / 3.0 * self.shear_modulus
    }

    /// Young's modulus E = 9KG / (3K + G) (Pa).
    pub fn youngs_modulus(&self) -> f64 {
        9.0 * self.bulk_modulus * self.shear_modulus / (3.0 * self.bulk_modulus + self.shear_modulus)
    }

    /// Poisson's ratio (3K - 2G) / (2(3K + G)).
    pub fn poisson_ratio(&self) -> f64 {
        let (k, g) = (self.bulk_modulus, self.shear_modulus);
        (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g))
    }

    /// Reference longitudinal wave speed c_p = sqrt(M / rho_0) (m/s).
    pub fn wave_speed(&self) -> f64 {
        (self.p_wave_modulus() / self.density).sqrt()
    }

    /// Longitudinal wave speed at the current density rho_0 / J (m/s).
    pub fn wave_speed_at(&self, det_f: f64) -> f64 {
        (self.p_wave_modulus() * det_f / self.density).sqrt()
    }

    /// Advances the unrotated Cauchy stress over dt with the unrotated rate of deformation d:
    /// sigma += dt (K tr(d) I + 2G dev(d)).
    pub fn update_stress(&self, stress: &Mat3, rate: &Mat3, dt: f64) -> Mat3 {
        let increment = Mat3::diagonal(self.bulk_modulus * rate.trace()) + rate.deviator() * (2.0 * self.shear_modulus);
        *stress + increment * dt
    }
}

/// The state a particle carries from step to step.
#[derive(Clone, Copy, Debug, Default)]
pub struct MaterialPoint {
    /// Unrotated Cauchy stress sigma-hat (Pa), tension positive, damage included.
    pub stress: Mat3,
    /// The undamaged (effective) stress the material integrates; equal to `stress` when elastic.
    pub effective_stress: Mat3,
    /// Internal (stress) energy of the particle (J), integrated from the stress power.
    pub internal_energy: f64,
    /// ln J integrated from the rate of deformation, the EOS's measure of the volume: unlike det F it
    /// does not jump when a particle's bonds change (which would book a compaction the stress power
    /// never did).
    pub log_volume: f64,
    /// Volumetric strain mu = rho/rho0 - 1 = 1/J - 1 at the last update, and its largest value so far.
    pub volumetric_strain: f64,
    pub max_compression: f64,
    /// Equivalent plastic strain.
    pub plastic_strain: f64,
    /// HJC shear/compaction damage D_c and the crack band's tensile damage D_t, in [0, 1].
    pub shear_damage: f64,
    pub tensile_damage: f64,
    /// Largest equivalent tensile strain so far (the crack band's history variable).
    pub tensile_history: f64,
    /// The work the material has dissipated, per unit reference volume (J/m^3): in plastic shear
    /// (the nominal stress on the plastic strain of the return), in compaction (the volumetric work
    /// on the EOS's loading curve less the change of what its unloading line gives back), and in
    /// cracking (the crack band's energy release rate times the growth of D_t). With the elastic
    /// energy (`Material::strain_energy_density`) they make up the internal energy, up to the
    /// integration's error.
    pub plastic_work: f64,
    pub compaction_work: f64,
    pub fracture_work: f64,
    /// Comminuted: the particle has left the total-Lagrangian continuum and flows as an
    /// updated-Lagrangian one (`solver::comminuted`), on HJC's fractured surface and without
    /// tension; its stress is held in the current frame, not the unrotated one.
    pub comminuted: bool,
}

impl MaterialPoint {
    /// Combined damage D = 1 - (1 - D_c)(1 - D_t).
    pub fn damage(&self) -> f64 {
        1.0 - (1.0 - self.shear_damage) * (1.0 - self.tensile_damage)
    }
}
