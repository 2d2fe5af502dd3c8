//! The `[material.concrete]` section: HJC constants (Holmquist, Johnson & Cook 1993, normalised by
//! f_c), the crack band's f_t and G_F, and the rate caps; validated into `solver::Concrete`.
//!
//! The elastic constants come from `[material]` as K and G. The paper's Tab. 1 lists K = 14.15 GPa,
//! G = 12.92 GPa and nu = 0.18, which are inconsistent: K and G imply nu = (3K - 2G) / (2(3K + G)) =
//! 0.150 (nu = 0.18 with this G would need K = 15.88 GPa). We take K and G as given, since they fix
//! the wave speeds, so the paper's concrete here has nu = 0.15 and E = 29.72 GPa.

use super::{Invalid, invalid};
use crate::solver::concrete::Derived;
use crate::solver::{Concrete, LinearElastic};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConcreteFile {
    /// Uniaxial compressive strength f_c (Pa).
    pub compressive_strength_pa: f64,
    /// Uniaxial tensile strength f_t (Pa, default fib MC2010 0.3 f_c^(2/3) with f_c in MPa).
    pub tensile_strength_pa: Option<f64>,
    /// Fracture energy G_F (J/m^2).
    pub fracture_energy_j_m2: f64,
    /// Normalised cohesion A (default 1 - B (1/3)^N, so that the surface passes through uniaxial
    /// compression at f_c; HJC 1993's 0.79 would put it at 1.61 f_c).
    pub hjc_a: Option<f64>,
    #[serde(default = "d_b")]
    pub hjc_b: f64,
    #[serde(default = "d_n")]
    pub hjc_n: f64,
    #[serde(default = "d_c")]
    pub hjc_c: f64,
    #[serde(default = "d_smax")]
    pub hjc_s_max: f64,
    #[serde(default = "d_d1")]
    pub hjc_d1: f64,
    #[serde(default = "d_d2")]
    pub hjc_d2: f64,
    #[serde(default = "d_efmin")]
    pub hjc_ef_min: f64,
    /// Crush pressure (Pa, default f_c / 3).
    pub crush_pressure_pa: Option<f64>,
    #[serde(default = "d_plock")]
    pub lock_pressure_pa: f64,
    /// Volumetric strain at full compaction (default 2650 / rho0 - 1: the pores closed, quartz grains).
    pub lock_compression: Option<f64>,
    #[serde(default = "d_k1")]
    pub hjc_k1_pa: f64,
    #[serde(default = "d_k2")]
    pub hjc_k2_pa: f64,
    #[serde(default = "d_k3")]
    pub hjc_k3_pa: f64,
    #[serde(default = "yes")]
    pub rate_effects: bool,
    #[serde(default = "d_rate")]
    pub reference_strain_rate_1_s: f64,
    /// Cap of the compressive rate factor (default 2).
    #[serde(default = "d_difc")]
    pub compressive_dif_max: f64,
    /// Cap of the Malvar-Ross tensile rate factor (default 5).
    #[serde(default = "d_dift")]
    pub tensile_dif_max: f64,
}

fn d_b() -> f64 {
    1.6
}
fn d_n() -> f64 {
    0.61
}
fn d_c() -> f64 {
    0.007
}
fn d_smax() -> f64 {
    7.0
}
fn d_d1() -> f64 {
    0.04
}
fn d_d2() -> f64 {
    1.0
}
fn d_efmin() -> f64 {
    0.01
}
fn d_plock() -> f64 {
    0.8e9
}
fn d_k1() -> f64 {
    85e9
}
fn d_k2() -> f64 {
    -171e9
}
fn d_k3() -> f64 {
    208e9
}
fn yes() -> bool {
    true
}
fn d_rate() -> f64 {
    1.0
}
fn d_difc() -> f64 {
    2.0
}
fn d_dift() -> f64 {
    5.0
}

/// Grain density that sets the default lock compression (kg/m^3).
const GRAIN_DENSITY: f64 = 2650.0;

pub fn validate(c: &ConcreteFile, elastic: &LinearElastic) -> Result<Concrete, Invalid> {
    let key = |k: &str| format!("[material.concrete] {k}");
    let positive = |k: &str, v: f64| super::positive(key(k), v);
    let non_negative = |k: &str, v: f64| super::non_negative(key(k), v);
    let fc = positive("compressive_strength_pa", c.compressive_strength_pa)?;
    let ft = c.tensile_strength_pa.unwrap_or(0.3 * (fc / 1e6).powf(2.0 / 3.0) * 1e6);
    if !(ft.is_finite() && ft > 0.0 && ft < fc) {
        return Err(invalid(key("tensile_strength_pa"), ft, format!("must be within (0, f_c = {fc:e})")));
    }
    let b = non_negative("hjc_b", c.hjc_b)?;
    if !(c.hjc_n > 0.0 && c.hjc_n <= 1.0) {
        return Err(invalid(key("hjc_n"), c.hjc_n, "must be within (0, 1]"));
    }
    let a = match c.hjc_a {
        Some(a) => non_negative("hjc_a", a)?,
        None => {
            let a = 1.0 - b * (1.0f64 / 3.0).powf(c.hjc_n);
            if a < 0.0 {
                return Err(invalid(
                    key("hjc_b"),
                    b,
                    format!("puts uniaxial compression above f_c even with A = 0 (B (1/3)^N = {:.3})", 1.0 - a),
                ));
            }
            a
        }
    };
    if !(c.hjc_s_max.is_finite() && c.hjc_s_max >= 1.0) {
        return Err(invalid(key("hjc_s_max"), c.hjc_s_max, "must be at least 1 (normalised by f_c)"));
    }
    let crush_pressure = positive("crush_pressure_pa", c.crush_pressure_pa.unwrap_or(fc / 3.0))?;
    let lock_pressure = positive("lock_pressure_pa", c.lock_pressure_pa)?;
    if lock_pressure <= crush_pressure {
        return Err(invalid(
            key("lock_pressure_pa"),
            lock_pressure,
            format!("must exceed the crush pressure {crush_pressure:e} Pa"),
        ));
    }
    let lock_compression =
        positive("lock_compression", c.lock_compression.unwrap_or(GRAIN_DENSITY / elastic.density - 1.0))?;
    if lock_compression <= crush_pressure / elastic.bulk_modulus {
        return Err(invalid(
            key("lock_compression"),
            lock_compression,
            format!("must exceed the crush compression P_crush / K = {:.4e}", crush_pressure / elastic.bulk_modulus),
        ));
    }
    let k1 = positive("hjc_k1_pa", c.hjc_k1_pa)?;
    let (k2, k3) = (c.hjc_k2_pa, c.hjc_k3_pa);
    // The dense branch must stiffen monotonically: K1 + 2 K2 x + 3 K3 x^2 > 0 for every x >= 0.
    let monotone = k2.is_finite() && k3.is_finite() && k3 >= 0.0 && (k2 >= 0.0 || 4.0 * k2 * k2 < 12.0 * k3 * k1);
    if !monotone {
        return Err(invalid(
            key("hjc_k2_pa"),
            k2,
            "with hjc_k1_pa and hjc_k3_pa the dense branch must rise monotonically",
        ));
    }
    if !(c.reference_strain_rate_1_s.is_finite() && c.reference_strain_rate_1_s > 0.0) {
        return Err(invalid(
            key("reference_strain_rate_1_s"),
            c.reference_strain_rate_1_s,
            "must be positive and finite",
        ));
    }
    for (k, v) in [("compressive_dif_max", c.compressive_dif_max), ("tensile_dif_max", c.tensile_dif_max)] {
        if !(v.is_finite() && v >= 1.0) {
            return Err(invalid(key(k), v, "must be at least 1"));
        }
    }
    Ok(Concrete {
        density: elastic.density,
        bulk_modulus: elastic.bulk_modulus,
        shear_modulus: elastic.shear_modulus,
        compressive_strength: fc,
        tensile_strength: ft,
        fracture_energy: positive("fracture_energy_j_m2", c.fracture_energy_j_m2)?,
        a,
        b,
        n: c.hjc_n,
        c: non_negative("hjc_c", c.hjc_c)?,
        s_max: c.hjc_s_max,
        d1: positive("hjc_d1", c.hjc_d1)?,
        d2: non_negative("hjc_d2", c.hjc_d2)?,
        ef_min: positive("hjc_ef_min", c.hjc_ef_min)?,
        crush_pressure,
        lock_pressure,
        lock_compression,
        k1,
        k2,
        k3,
        rate_effects: c.rate_effects,
        reference_strain_rate: c.reference_strain_rate_1_s,
        compressive_dif_max: c.compressive_dif_max,
        tensile_dif_max: c.tensile_dif_max,
        derived: Derived::UNSET,
    }
    .with_derived())
}
