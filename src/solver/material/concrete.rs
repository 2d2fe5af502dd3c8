//! Concrete, "HJC plus crack band" (docs/MODEL.md §2): the Holmquist-Johnson-Cook (1993) compaction
//! equation of state, pressure-dependent strength with shear/compaction damage and radial return, and
//! a Rankine crack band in tension regularised by the fracture energy and the particle size, with
//! capped strain-rate factors. Pure per-particle update in the unrotated frame; no neighbours.
//!
//! Known approximations: the HJC surface yields only under non-negative effective pressure (tension is
//! the crack band's); the tensile damage acts on the tensile principal part of the effective stress,
//! so cracks close in compression; the equivalent tensile strain is Rankine's, the largest principal
//! effective stress over E.

use super::MaterialPoint;
use crate::solver::tensor::{Mat3, max_eigenvalue_bound, positive_part, symmetric_eigen};

/// Validated constants of the concrete model (SI units; pressures positive in compression).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Concrete {
    pub density: f64,
    /// Elastic bulk modulus K_e (Pa).
    pub bulk_modulus: f64,
    pub shear_modulus: f64,
    /// Uniaxial compressive strength f_c (Pa).
    pub compressive_strength: f64,
    /// Uniaxial tensile strength f_t (Pa).
    pub tensile_strength: f64,
    /// Fracture energy G_F (J/m^2).
    pub fracture_energy: f64,
    /// HJC normalised cohesion A, hardening B and exponent N, rate coefficient C, cap S_max.
    pub a: f64,
    pub b: f64,
    pub n: f64,
    pub c: f64,
    pub s_max: f64,
    /// HJC damage constants D1, D2 and the minimum plastic strain to fracture EF_min.
    pub d1: f64,
    pub d2: f64,
    pub ef_min: f64,
    /// Crush point (Pa, volumetric strain mu = rho/rho0 - 1) and lock point of the compaction EOS.
    pub crush_pressure: f64,
    pub lock_pressure: f64,
    pub lock_compression: f64,
    /// Dense-branch polynomial K1, K2, K3 (Pa).
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    /// Whether strain-rate factors apply, the HJC reference rate (1/s) and the caps of the
    /// compressive and tensile dynamic increase factors.
    pub rate_effects: bool,
    pub reference_strain_rate: f64,
    pub compressive_dif_max: f64,
    pub tensile_dif_max: f64,
    /// What follows from the constants above, set by `with_derived`.
    pub derived: Derived,
}

/// Constants that follow from the validated ones, computed once instead of per particle and step:
/// the EOS's crush and dense-branch compressions (the latter a Newton solve, which ran 3 to 5 times
/// a particle a step) and the Malvar-Ross exponents of the tensile rate factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derived {
    crush_compression: f64,
    dense_compression: f64,
    tensile_delta: f64,
    tensile_beta: f64,
}

impl Derived {
    /// Before `Concrete::with_derived`: NaN, never used by a run, since `Simulation::new` derives
    /// them again from the constants it is given (a concrete changed after deriving cannot go stale).
    pub const UNSET: Derived = Derived {
        crush_compression: f64::NAN,
        dense_compression: f64::NAN,
        tensile_delta: f64::NAN,
        tensile_beta: f64::NAN,
    };
}

/// What one step's volume change did (`Concrete::advance_volume`): J, mu = 1/J - 1 and the pressure
/// now and at the step's start, the compaction before it, and the plastic volumetric strain.
struct VolumeStep {
    volume: f64,
    mu: f64,
    old_mu: f64,
    old_max: f64,
    old_pressure: f64,
    pressure: f64,
    plastic_volumetric: f64,
}

impl Concrete {
    /// Young's modulus E = 9KG/(3K+G) (Pa).
    pub fn youngs_modulus(&self) -> f64 {
        9.0 * self.bulk_modulus * self.shear_modulus / (3.0 * self.bulk_modulus + self.shear_modulus)
    }

    /// The same constants with their derived ones set.
    pub fn with_derived(self) -> Concrete {
        let dense_compression = self.solve_dense_compression();
        Concrete { derived: self.derive(dense_compression), ..self }
    }

    /// The derived constants, given the dense-branch compression (which `scaled` does not change).
    fn derive(&self, dense_compression: f64) -> Derived {
        let tensile_delta = 1.0 / (1.0 + 8.0 * self.compressive_strength / 10e6);
        Derived {
            crush_compression: self.crush_pressure / self.bulk_modulus,
            dense_compression,
            tensile_delta,
            tensile_beta: 10f64.powf(6.0 * tensile_delta - 2.0),
        }
    }

    /// Volumetric strain at the crush point, P_crush / K_e.
    pub fn crush_compression(&self) -> f64 {
        self.derived.crush_compression
    }

    /// Volumetric strain where the dense branch reaches P_lock (its start).
    pub fn dense_compression(&self) -> f64 {
        self.derived.dense_compression
    }

    fn solve_dense_compression(&self) -> f64 {
        // Newton on K1 x + K2 x^2 + K3 x^3 = P_lock from x = P_lock / K1; the polynomial is monotone
        // there for the validated constants, and 50 iterations are far more than it needs.
        let mut x = self.lock_pressure / self.k1;
        for _ in 0..50 {
            let f = self.k1 * x + self.k2 * x * x + self.k3 * x * x * x - self.lock_pressure;
            let df = self.k1 + 2.0 * self.k2 * x + 3.0 * self.k3 * x * x;
            let step = f / df;
            x -= step;
            if step.abs() <= 1e-15 * x.abs() {
                break;
            }
        }
        self.lock_compression + x * (1.0 + self.lock_compression)
    }

    /// Pressure on the loading curve (Pa) at volumetric strain mu.
    pub fn loading_pressure(&self, mu: f64) -> f64 {
        let (mu_crush, mu_dense) = (self.crush_compression(), self.dense_compression());
        if mu <= mu_crush {
            self.bulk_modulus * mu
        } else if mu < mu_dense {
            self.crush_pressure + (self.lock_pressure - self.crush_pressure) * (mu - mu_crush) / (mu_dense - mu_crush)
        } else {
            let x = (mu - self.lock_compression) / (1.0 + self.lock_compression);
            self.k1 * x + self.k2 * x * x + self.k3 * x * x * x
        }
    }

    /// Unloading modulus after compaction to mu_max: K_e before crushing, K1 once fully dense,
    /// interpolated in between (docs/MODEL.md §2).
    pub fn unloading_modulus(&self, mu_max: f64) -> f64 {
        let (mu_crush, mu_dense) = (self.crush_compression(), self.dense_compression());
        let phi = ((mu_max - mu_crush) / (mu_dense - mu_crush)).clamp(0.0, 1.0);
        (1.0 - phi) * self.bulk_modulus + phi * self.k1
    }

    /// The stiffest slope dP/dmu the EOS can take from a state at mu after a largest compression
    /// mu_max (Pa): the loading curve's at the larger of the two (the elastic K_e, the crush branch's
    /// secant, or the dense polynomial's K1 + 2 K2 x + 3 K3 x^2 over 1 + mu_lock, which grows with
    /// x), or the unloading line's. The time step's wave speed (`Material::wave_speed_of`).
    pub fn tangent_bulk_modulus(&self, mu: f64, mu_max: f64) -> f64 {
        let (mu_crush, mu_dense) = (self.crush_compression(), self.dense_compression());
        let at = mu.max(mu_max);
        let loading = if at <= mu_crush {
            self.bulk_modulus
        } else if at < mu_dense {
            (self.lock_pressure - self.crush_pressure) / (mu_dense - mu_crush)
        } else {
            let x = (at - self.lock_compression) / (1.0 + self.lock_compression);
            (self.k1 + 2.0 * self.k2 * x + 3.0 * self.k3 * x * x) / (1.0 + self.lock_compression)
        };
        loading.max(self.unloading_modulus(mu_max))
    }

    /// Pressure (Pa) at mu after a largest compression mu_max: on the loading curve or on the
    /// unloading line below it (which continues into tension).
    pub fn pressure(&self, mu: f64, mu_max: f64) -> f64 {
        if mu >= mu_max {
            self.loading_pressure(mu)
        } else {
            self.loading_pressure(mu_max) - self.unloading_modulus(mu_max) * (mu_max - mu)
        }
    }

    /// The energy the EOS gives back unloading from mu, after a largest compression mu_max, to zero
    /// pressure, per unit reference volume (J/m^3): the integral of p dJ along the unloading line
    /// p = P_m - K (mu_m - mu), mu = 1/J - 1, which is (P_m - K (1 + mu_m)) (J0 - J) + K ln(J0 / J)
    /// with 1/J0 = 1 + mu_m - P_m / K. Exact, so that compaction, the volumetric work less its
    /// change, is not negative while the loading curve is less steep than the unloading line.
    pub fn recoverable_energy(&self, mu: f64, mu_max: f64) -> f64 {
        let (p_max, k) = (self.loading_pressure(mu_max), self.unloading_modulus(mu_max));
        let (j, j0) = (1.0 / (1.0 + mu), 1.0 / (1.0 + mu_max - p_max / k));
        (p_max - k * (1.0 + mu_max)) * (j0 - j) + k * (j0 / j).ln()
    }

    /// The pressure of comminuted concrete (Pa): the EOS's, on its loading curve or its unloading
    /// line, but never negative: crushed concrete takes no tension, and below the unloading line's
    /// zero its grains part without load.
    pub fn comminuted_pressure(&self, mu: f64, mu_max: f64) -> f64 {
        self.pressure(mu, mu_max).max(0.0)
    }

    /// `recoverable_energy` of comminuted concrete: zero where its pressure is (the line's energy
    /// beyond its zero is that of tension, which it does not take).
    pub fn comminuted_recoverable_energy(&self, mu: f64, mu_max: f64) -> f64 {
        if self.pressure(mu, mu_max) > 0.0 { self.recoverable_energy(mu, mu_max) } else { 0.0 }
    }

    /// HJC's rate factor on the strength, 1 + C ln(rate / rate0), capped.
    pub fn compressive_rate_factor(&self, strain_rate: f64) -> f64 {
        if !self.rate_effects {
            return 1.0;
        }
        (1.0 + self.c * (strain_rate / self.reference_strain_rate).max(1.0).ln()).min(self.compressive_dif_max)
    }

    /// Malvar & Ross (1998) tensile dynamic increase factor, capped.
    pub fn tensile_rate_factor(&self, strain_rate: f64) -> f64 {
        if !self.rate_effects {
            return 1.0;
        }
        let (delta, beta) = (self.derived.tensile_delta, self.derived.tensile_beta);
        let ratio = (strain_rate / 1e-6).max(1.0);
        // A NaN rate counts as quasi-static, so that the factor is at least 1 at every rate (the
        // update's shortcut in the crack band relies on it).
        let dif = if strain_rate > 1.0 { beta * ratio.cbrt() } else { ratio.powf(delta) };
        dif.min(self.tensile_dif_max)
    }

    /// Normalised yield strength sigma*_y for normalised pressure P* >= 0 and shear damage D_c.
    pub fn normalised_strength(&self, p_star: f64, shear_damage: f64, rate_factor: f64) -> f64 {
        ((self.a * (1.0 - shear_damage) + self.b * p_star.max(0.0).powf(self.n)) * rate_factor).min(self.s_max)
    }

    /// Softening scale eps_s of the exponential crack band for band width h (m) and strength f_t:
    /// G_F / h = f_t eps0 / 2 + f_t eps_s. Positive while h < 2 E G_F / f_t^2 (no snap-back).
    pub fn softening_strain(&self, band_width: f64, strength: f64) -> f64 {
        let eps0 = strength / self.youngs_modulus();
        self.fracture_energy / (band_width * strength) - 0.5 * eps0
    }

    /// The strain at which the crack band of width h (m) carries 1 % of the quasi-static f_t,
    /// eps0 + ln(100) eps_s (the band's stress is f_t exp(-(kappa - eps0) / eps_s)). It is the largest
    /// such strain at any rate: a rate factor r gives -1.30 r eps0 + ln(100) G_F / (h r f_t), so a
    /// bond cut there takes no stress the crack band would still carry.
    pub fn failure_strain(&self, band_width: f64) -> f64 {
        let eps0 = self.tensile_strength / self.youngs_modulus();
        eps0 + 100f64.ln() * self.softening_strain(band_width, self.tensile_strength)
    }

    /// The elastic strain of the effective stress: s / 2G, and the pressure over the unloading
    /// modulus of the compaction history, the EOS's elastic line.
    pub fn elastic_strain(&self, point: &MaterialPoint) -> Mat3 {
        let sigma = &point.effective_stress;
        let bulk = self.unloading_modulus(point.max_compression);
        sigma.deviator() * (0.5 / self.shear_modulus) + Mat3::diagonal(sigma.trace() / (9.0 * bulk))
    }

    /// The elastic energy stored in a particle per unit reference volume (J/m^3): the effective
    /// deviator's J s : s / 4G and the EOS's recoverable energy (the compaction books' own measure),
    /// less, where it is cracked, the share D_t of its tensile part J/2 sigma+ : eps_e that the
    /// crack has released (psi = psi- + (1 - D_t) psi+, whose release rate the fracture books;
    /// continuous at the crack's onset, and under compression, where the crack is shut, the EOS's
    /// energy whatever the pressure). Comminuted, the same without tension (`update_comminuted`).
    pub fn strain_energy_density(&self, point: &MaterialPoint, det_f: f64) -> f64 {
        let s = point.effective_stress.deviator();
        let shear = det_f * s.contract(&s) * (0.25 / self.shear_modulus);
        if point.comminuted {
            return shear + self.comminuted_recoverable_energy(point.volumetric_strain, point.max_compression);
        }
        let (mu, mu_max) = (point.volumetric_strain, point.max_compression);
        if point.tensile_damage == 0.0 {
            return shear + self.recoverable_energy(mu, mu_max);
        }
        // A cracked particle in tension holds less than the EOS's line into tension: its crack has
        // cut the effective stress (`crack`), whose pressure on the unloading modulus is what it stores.
        let volumetric = if self.pressure(mu, mu_max) >= 0.0 {
            self.recoverable_energy(mu, mu_max)
        } else {
            let p = point.effective_stress.trace() / 3.0;
            det_f * p * p / (2.0 * self.unloading_modulus(mu_max))
        };
        let stored = shear + volumetric;
        let tensile = positive_part(&point.effective_stress);
        stored - point.tensile_damage * 0.5 * det_f * tensile.contract(&self.elastic_strain(point))
    }

    /// The same concrete with f_t, f_c and G_F scaled by `factor` (the strength channel of the
    /// heterogeneity); the crush pressure follows f_c.
    pub fn scaled(&self, factor: f64) -> Concrete {
        let scaled = Concrete {
            compressive_strength: self.compressive_strength * factor,
            tensile_strength: self.tensile_strength * factor,
            fracture_energy: self.fracture_energy * factor,
            crush_pressure: self.crush_pressure * factor,
            ..*self
        };
        Concrete { derived: scaled.derive(self.derived.dense_compression), ..scaled }
    }

    /// Advances one particle: `rate` is the unrotated rate of deformation, `det_f` = det F (the
    /// current volume per reference volume of its books), `band_width` the crack-band width h_c (m).
    /// Sets the nominal stress.
    pub fn update(&self, point: &mut MaterialPoint, rate: &Mat3, det_f: f64, dt: f64, band_width: f64) {
        let strain_rate = (2.0 / 3.0 * rate.contract(rate)).sqrt();
        let fc = self.compressive_strength;

        // (a) Compaction EOS, on J integrated from the rate (exact for a constant rate over the step);
        // the plastic volumetric strain feeds the damage.
        let VolumeStep { volume, mu, old_mu, old_max, old_pressure, pressure, plastic_volumetric } =
            self.advance_volume(point, rate, dt, Concrete::pressure);
        if plastic_volumetric > 0.0 {
            // Compaction dissipates the volumetric work -p dJ that the unloading line does not give back
            // (its modulus stiffens as the pores close, so the energy stored at a pressure falls).
            let work = 0.5 * (old_pressure + pressure) * (1.0 / (1.0 + old_mu) - volume);
            let recovered =
                self.recoverable_energy(mu, point.max_compression) - self.recoverable_energy(old_mu, old_max);
            point.compaction_work += work - recovered;
        }

        // (b) Deviatoric trial and radial return on the HJC surface (compression only).
        let old_deviator = point.effective_stress.deviator();
        let mut deviator = old_deviator + rate.deviator() * (2.0 * self.shear_modulus * dt);
        let mut plastic_shear = 0.0;
        // The deviatoric plastic strain of the return, (s_trial - s) / 2G.
        let mut plastic_deviator = Mat3::ZERO;
        if pressure >= 0.0 {
            let q = (1.5 * deviator.contract(&deviator)).sqrt();
            // The strength is at least f_c min(A (1 - D_c), S_max), as the pressure term and the rate
            // factor only raise it: below that nothing yields, and the rate factor's logarithm and
            // the pressure's power are not taken (most particles, most steps).
            if q > fc * (self.a * (1.0 - point.shear_damage)).min(self.s_max) {
                let p_star = pressure / fc;
                let rate_factor = self.compressive_rate_factor(strain_rate);
                let yield_stress = fc * self.normalised_strength(p_star, point.shear_damage, rate_factor);
                if q > yield_stress {
                    let trial = deviator;
                    deviator = deviator * (yield_stress / q);
                    plastic_deviator = (trial - deviator) * (0.5 / self.shear_modulus);
                    plastic_shear = (q - yield_stress) / (3.0 * self.shear_modulus);
                    point.plastic_strain += plastic_shear;
                }
            }
        }
        // (c) HJC damage from plastic shear and compaction.
        self.accumulate_damage(point, plastic_shear + plastic_volumetric, pressure);
        point.effective_stress = deviator - Mat3::diagonal(pressure);

        // (d) Crack band: exponential softening in Rankine's equivalent strain, the largest principal
        // effective stress over E (Jirásek & Bažant 2002, "Inelastic analysis of structures",
        // ch. 25), acting on the tensile part of the effective stress. Driven by the stress, not by
        // the total strain: the hoop strain of concrete flowing plastically under confinement
        // opens no crack while the stress across it is compressive. In uniaxial tension it is the
        // strain, so G_F and the failure strain are as before. Skipped where no principal stress can
        // exceed the history and the onset and nothing is cracked yet; the onset is at least the
        // quasi-static f_t / E (the rate factor is at least 1), so the rate factor's power waits for
        // that test.
        self.crack(point, strain_rate, det_f, band_width);
        // (e) What the plastic shear dissipated, at the nominal stress that does the work (inside an
        // open crack the effective stress is far larger than what the particle carries): sigma : de_p.
        if plastic_shear > 0.0 {
            point.plastic_work += det_f * point.stress.contract(&plastic_deviator);
        }
    }

    /// Advances a comminuted particle (docs/MODEL.md §3): the concrete crushed into a granular
    /// continuum, as LS-DYNA's eroded-to-SPH particles keep their EOS (`*CONTROL_SPH` IEROD = 3).
    /// `rate` is the rate of deformation in the frame the stress is held in (the caller rotates it).
    ///
    /// - The EOS of `update`, its compaction history and unloading line, with the pressure never
    ///   negative (`comminuted_pressure`).
    /// - The deviator returns radially onto HJC's fractured surface, f_c min(B P*^N r, S_max), r
    ///   the rate factor: the strength of `update` at D_c = 1, whatever damage the particle had
    ///   reached (it is comminuted).
    /// - No principal stress is tensile: where -p + s_1 > 0 the deviator is scaled towards the
    ///   hydrostatic axis until s_1 = p (a tension cut-off in the deviatoric plane that keeps the
    ///   EOS's pressure and the Lode angle). Both returns are plastic flow.
    /// - No crack band: the particle is fractured already.
    pub fn update_comminuted(&self, point: &mut MaterialPoint, rate: &Mat3, det_f: f64, dt: f64) {
        let strain_rate = (2.0 / 3.0 * rate.contract(rate)).sqrt();
        let fc = self.compressive_strength;
        let (old_deviator, old_stress_pressure) = (point.stress.deviator(), -point.stress.trace() / 3.0);
        let VolumeStep { volume, mu, old_mu, old_max, pressure, plastic_volumetric, .. } =
            self.advance_volume(point, rate, dt, Concrete::comminuted_pressure);
        let trial = old_deviator + rate.deviator() * (2.0 * self.shear_modulus * dt);
        let mut deviator = trial;
        let q = (1.5 * trial.contract(&trial)).sqrt();
        let yield_stress = fc * self.normalised_strength(pressure / fc, 1.0, self.compressive_rate_factor(strain_rate));
        if q > yield_stress {
            deviator = trial * (yield_stress / q);
        }
        // The tension cut-off; the Gershgorin bound spares the eigenvalues where nothing can be tensile.
        if max_eigenvalue_bound(&deviator) > pressure {
            let (principal, _) = symmetric_eigen(&deviator);
            let largest = principal.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if largest > pressure {
                deviator = deviator * (pressure / largest);
            }
        }
        let plastic_deviator = (trial - deviator) * (0.5 / self.shear_modulus);
        // The equivalent plastic strain of the returns, sqrt(2/3) |de_p| ((q - sigma_y) / 3G for the
        // radial return alone, as in `update`).
        let plastic_shear = (2.0 / 3.0 * plastic_deviator.contract(&plastic_deviator)).sqrt();
        point.plastic_strain += plastic_shear;
        self.accumulate_damage(point, plastic_shear + plastic_volumetric, pressure);
        point.stress = deviator - Mat3::diagonal(pressure);
        point.effective_stress = point.stress;
        // The books, per initial volume, as what the step's stress power (J sigma_mid : d dt, J at
        // the step's start, as the caller books it) does beyond the change of the elastic energy the
        // particle stores (`strain_energy_density`): the deviator's plastic work, the volume's
        // compaction. Where the surface collapses with the pressure (crushed concrete has no
        // cohesion), a step returns the whole stored deviator, which the end-of-step stress of
        // `update`'s book would miss.
        let (j0, j1) = (det_f, volume);
        let shear_power = j0 * 0.5 * (old_deviator + deviator).contract(&rate.deviator()) * dt;
        let stored = |j: f64, s: &Mat3| j * s.contract(s) * (0.25 / self.shear_modulus);
        point.plastic_work += shear_power - (stored(j1, &deviator) - stored(j0, &old_deviator));
        let volume_power = -j0 * 0.5 * (old_stress_pressure + pressure) * rate.trace() * dt;
        let recovered = self.comminuted_recoverable_energy(mu, point.max_compression)
            - self.comminuted_recoverable_energy(old_mu, old_max);
        point.compaction_work += volume_power - recovered;
    }

    /// (a) of `update` and `update_comminuted`: J from the rate (ln J += tr d dt), the EOS's pressure
    /// before and after (`pressure_of`, intact or comminuted), the compaction reached, and the plastic
    /// volumetric strain, the part of the step's d mu the unloading line does not give back.
    fn advance_volume(
        &self,
        point: &mut MaterialPoint,
        rate: &Mat3,
        dt: f64,
        pressure_of: fn(&Concrete, f64, f64) -> f64,
    ) -> VolumeStep {
        point.log_volume += rate.trace() * dt;
        let volume = point.log_volume.exp();
        let mu = 1.0 / volume - 1.0;
        let (old_mu, old_max) = (point.volumetric_strain, point.max_compression);
        let old_pressure = pressure_of(self, old_mu, old_max);
        point.max_compression = point.max_compression.max(mu);
        let pressure = pressure_of(self, mu, point.max_compression);
        let plastic_volumetric =
            ((mu - old_mu) - (pressure - old_pressure) / self.unloading_modulus(point.max_compression)).max(0.0);
        point.volumetric_strain = mu;
        VolumeStep { volume, mu, old_mu, old_max, old_pressure, pressure, plastic_volumetric }
    }

    /// (c) HJC's damage: D_c grows by the step's plastic strain (shear and volumetric) over the strain
    /// to fracture max(D1 (P* + T*)^D2, EF_min), up to 1.
    fn accumulate_damage(&self, point: &mut MaterialPoint, plastic: f64, pressure: f64) {
        if plastic > 0.0 {
            let fc = self.compressive_strength;
            let t_star = self.tensile_strength / fc;
            let strain_to_fracture = (self.d1 * (pressure / fc + t_star).max(0.0).powf(self.d2)).max(self.ef_min);
            point.shear_damage = (point.shear_damage + plastic / strain_to_fracture).min(1.0);
        }
    }

    /// (d) of `update`: the crack band's damage from the effective stress just found, and the
    /// nominal stress.
    fn crack(&self, point: &mut MaterialPoint, strain_rate: f64, det_f: f64, band_width: f64) {
        let youngs_modulus = self.youngs_modulus();
        let bound = max_eigenvalue_bound(&point.effective_stress) / youngs_modulus;
        let below = |onset: f64| !(bound > point.tensile_history.max(onset) || point.tensile_damage > 0.0);
        if below(self.tensile_strength / youngs_modulus) {
            point.stress = point.effective_stress;
            return;
        }
        let strength = self.tensile_strength * self.tensile_rate_factor(strain_rate);
        let onset = strength / youngs_modulus;
        if !below(onset) {
            let (principal, _) = symmetric_eigen(&point.effective_stress);
            let equivalent = principal.iter().copied().fold(0.0, f64::max) / youngs_modulus;
            point.tensile_history = point.tensile_history.max(equivalent);
            let kappa = point.tensile_history;
            if kappa > onset {
                let softening = self.softening_strain(band_width, strength);
                let damage = 1.0 - (onset / kappa) * (-(kappa - onset) / softening).exp();
                if damage > point.tensile_damage {
                    // The energy release rate Y = 1/2 sigma+ : eps_e of the damage acting on the
                    // tensile part of the effective stress, per unit current volume.
                    let release = 0.5 * positive_part(&point.effective_stress).contract(&self.elastic_strain(point));
                    point.fracture_work += det_f * release * (damage - point.tensile_damage);
                    point.tensile_damage = damage;
                }
            }
        }
        if point.tensile_history >= self.failure_strain(band_width) {
            // An open crack: the band carries at most 1 % of f_t, and its effective stress keeps no
            // tension either. Otherwise the opening would load it elastically without bound, and
            // the compressive directions of a tension-dominated effective state escape HJC's
            // surface, which yields only under a compressive effective pressure. What the cut
            // releases of the stored energy is the crack's: booked as fracture.
            let tensile = positive_part(&point.effective_stress);
            if tensile != Mat3::ZERO {
                let before = self.strain_energy_density(point, det_f);
                point.effective_stress = point.effective_stress - tensile;
                point.fracture_work += before - self.strain_energy_density(point, det_f);
            }
            point.stress = point.effective_stress;
            return;
        }
        point.stress = if point.tensile_damage > 0.0 {
            point.effective_stress - positive_part(&point.effective_stress) * point.tensile_damage
        } else {
            point.effective_stress
        };
    }
}
