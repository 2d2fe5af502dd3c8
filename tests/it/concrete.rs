//! Material-point tests of the concrete model, without SPH (docs/MODEL.md §2): the crack band
//! dissipates G_F per unit area whatever the particle size, uniaxial compression peaks at f_c, and
//! hydrostatic compression follows the EOS branches.

use crate::support::scene;
use heterosph::solver::material::MaterialPoint;
use heterosph::solver::tensor::Mat3;
use heterosph::solver::{Concrete, Material};

/// The paper's concrete (Tab. 1) with rate effects off, so that a quasi-static test is rate-free.
fn paper_concrete() -> Concrete {
    let s = scene(
        "
        [block]
        size_m = [0.01, 0.01, 0.01]
        spacing_m = 0.005
        [material]
        density_kg_m3 = 2207.0
        bulk_modulus_pa = 14.15e9
        shear_modulus_pa = 12.92e9
        [material.concrete]
        compressive_strength_pa = 43.1e6
        fracture_energy_j_m2 = 83.25
        rate_effects = false
        [numerics]
        end_time_s = 1e-5
        ",
    );
    match s.material {
        Material::Concrete(c) => c,
        other => panic!("not concrete: {other:?}"),
    }
}

const DT: f64 = 1e-6;

/// One update with principal stretches 1 + e (no rotation) reached from `from` over DT.
fn update(c: &Concrete, point: &MaterialPoint, from: [f64; 3], to: [f64; 3], band: f64) -> MaterialPoint {
    let mut next = *point;
    // Logarithmic rate over the step, d = ln(1 + e) / dt, the rate the stretch history implies.
    let r = [0, 1, 2].map(|a| ((1.0 + to[a]) / (1.0 + from[a])).ln() / DT);
    let rate = Mat3([[r[0], 0.0, 0.0], [0.0, r[1], 0.0], [0.0, 0.0, r[2]]]);
    let det_f = (1.0 + to[0]) * (1.0 + to[1]) * (1.0 + to[2]);
    c.update(&mut next, &rate, det_f, DT, band);
    next
}

/// Uniaxial stress: axial strain steps, the lateral strain found by secant iteration so that the
/// lateral stress vanishes. Returns (axial strain, axial stress) pairs.
fn uniaxial(c: &Concrete, axial_step: f64, steps: usize, band: f64) -> Vec<(f64, f64)> {
    let nu = (3.0 * c.bulk_modulus - 2.0 * c.shear_modulus) / (2.0 * (3.0 * c.bulk_modulus + c.shear_modulus));
    let mut point = MaterialPoint::default();
    let mut e = [0.0; 3];
    let mut curve = vec![(0.0, 0.0)];
    for _ in 0..steps {
        let axial = e[0] + axial_step;
        let lateral_stress = |lat: f64| update(c, &point, e, [axial, lat, lat], band).stress.0[1][1];
        let (mut x0, mut x1) = (e[1], e[1] - nu * axial_step);
        let (mut f0, mut f1) = (lateral_stress(x0), lateral_stress(x1));
        for _ in 0..60 {
            // Converged at 1e-9 of f_t: far below any tolerance below.
            if f1.abs() < 1e-9 * c.tensile_strength || f1 == f0 {
                break;
            }
            let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
            (x0, f0) = (x1, f1);
            x1 = x2;
            f1 = lateral_stress(x1);
        }
        let next = [axial, x1, x1];
        point = update(c, &point, e, next, band);
        e = next;
        curve.push((e[0], point.stress.0[0][0]));
    }
    curve
}

#[test]
fn crack_band_dissipates_the_fracture_energy_for_two_particle_sizes() {
    let c = paper_concrete();
    let e_mod = c.youngs_modulus();
    for band in [0.005, 0.010] {
        let onset = c.tensile_strength / e_mod;
        let softening = c.softening_strain(band, c.tensile_strength);
        // To 14 softening scales past the peak: the exponential tail left is e^-14 ~ 1e-6 of G_F.
        let end = onset + 14.0 * softening;
        let steps = 7000;
        let curve = uniaxial(&c, end / steps as f64, steps, band);
        let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
        let work: f64 = curve.windows(2).map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0)).sum();
        let dissipated = work * band;
        println!(
            "band {band} m: peak {peak:.4e} Pa, dissipated {dissipated:.3} J/m^2 (G_F 83.25), end stress {:.3e}",
            curve.last().unwrap().1
        );
        // 5 % (the bound); what remains is finite-strain nonlinearity in the EOS and the
        // logarithmic deviator at strains of a few 1e-3, under 1 %.
        assert!((dissipated - c.fracture_energy).abs() < 0.05 * c.fracture_energy, "band {band}: {dissipated} J/m^2");
        // The peak is f_t to within the strain step (7000 steps over the whole curve).
        assert!((peak - c.tensile_strength).abs() < 0.01 * c.tensile_strength, "peak {peak} Pa");
        assert!(curve.last().unwrap().1 < 1e-4 * c.tensile_strength);
    }
}

#[test]
fn at_the_failure_strain_the_crack_band_carries_one_percent_of_the_tensile_strength() {
    // The strain at which the separation rules cut a bond: by then the crack band's stress must
    // have fallen to 1 % of f_t, whatever the band width.
    let c = paper_concrete();
    for band in [0.005, 0.010] {
        let failure = c.failure_strain(band);
        let steps = 4000;
        // To just short of the failure strain, a logarithmic one as the equivalent strain (the
        // effective stress over E integrates the log strain rate): from there on the crack is open
        // and carries nothing.
        let reach = (failure * (1.0 - 1e-6)).exp_m1();
        let curve = uniaxial(&c, reach / steps as f64, steps, band);
        let (strain, stress) = *curve.last().unwrap();
        println!(
            "band {band} m: failure strain {failure:.4e} (reached {strain:.4e}), stress there {:.4} f_t",
            stress / c.tensile_strength
        );
        // The strain steps sum to their end up to their rounding.
        assert!((strain - reach).abs() < 1e-9 * reach);
        // 5e-4 f_t, 5 % of the 1 % value: the closed form is that of small strains, and the
        // uniaxial curve at strains of a few 1e-2 differs from it by the finite-strain
        // nonlinearity of the EOS and the logarithmic deviator (the dissipation test above).
        assert!((stress / c.tensile_strength - 0.01).abs() < 5e-4, "band {band}: {stress} Pa");
        // Beyond it the crack is open: the band keeps no tension. 5 % beyond, as the equivalent
        // strain, the effective stress over E, lags the log strain by the EOS's finite-strain
        // nonlinearity (it carried 1.003 % of f_t at 0.1 % beyond).
        let beyond = uniaxial(&c, (failure * 1.05).exp_m1() / steps as f64, steps, band);
        assert_eq!(beyond.last().unwrap().1, 0.0, "band {band}: an open crack carries tension");
    }
}

#[test]
fn uniaxial_compression_peaks_at_the_compressive_strength() {
    let c = paper_concrete();
    let curve = uniaxial(&c, -2e-6, 2500, 0.005);
    let (strain_at_peak, peak) = curve.iter().fold((0.0, 0.0), |best, p| if -p.1 > -best.1 { *p } else { best });
    println!(
        "compression: peak {:.4e} Pa at strain {strain_at_peak:.3e}; end {:.4e} Pa",
        -peak,
        -curve.last().unwrap().1
    );
    // 1 %: the surface passes through (P* = 1/3, sigma* = 1) by construction of A; the rest is the
    // overshoot of one strain step and the EOS nonlinearity.
    assert!((-peak - c.compressive_strength).abs() < 0.01 * c.compressive_strength, "peak {} Pa", -peak);
    // It softens after the peak (shear damage lowers the cohesion).
    assert!(-curve.last().unwrap().1 < -peak);
}

#[test]
fn hydrostatic_compression_follows_the_eos_branches() {
    let c = paper_concrete();
    let k = c.bulk_modulus;
    let mu_crush = c.crush_pressure / k;
    // The dense branch's start, by bisection (independent of the model's Newton iteration).
    let dense = |mu: f64| {
        let x = (mu - c.lock_compression) / (1.0 + c.lock_compression);
        c.k1 * x + c.k2 * x * x + c.k3 * x * x * x
    };
    let (mut lo, mut hi) = (c.lock_compression, c.lock_compression + 0.2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if dense(mid) < c.lock_pressure { lo = mid } else { hi = mid }
    }
    let mu_dense = 0.5 * (lo + hi);
    let expected = |mu: f64| {
        if mu <= mu_crush {
            k * mu
        } else if mu < mu_dense {
            c.crush_pressure + (c.lock_pressure - c.crush_pressure) * (mu - mu_crush) / (mu_dense - mu_crush)
        } else {
            dense(mu)
        }
    };
    let mut point = MaterialPoint::default();
    let mut e = 0.0;
    let mut checked = 0;
    // Load to mu = 0.35 (past the lock), then unload to mu = 0.2, into tension beyond f_t.
    let target = |mu: f64| (1.0 / (1.0 + mu)).cbrt() - 1.0;
    let path: Vec<f64> = (1..=350).map(|k| k as f64 * 1e-3).chain((200..350).rev().map(|k| k as f64 * 1e-3)).collect();
    let mut mu_max: f64 = 0.0;
    for mu in path {
        let next = target(mu);
        point = update(&c, &point, [e; 3], [next; 3], 0.005);
        e = next;
        let pressure = -point.stress.trace() / 3.0;
        let mu_actual = 1.0 / (1.0 + e).powi(3) - 1.0;
        let want = if mu_actual >= mu_max - 1e-12 {
            mu_max = mu_actual;
            expected(mu_actual)
        } else {
            let phi = ((mu_max - mu_crush) / (mu_dense - mu_crush)).clamp(0.0, 1.0);
            expected(mu_max) - ((1.0 - phi) * k + phi * c.k1) * (mu_max - mu_actual)
        };
        let tolerance = 1e-9 * want.abs().max(c.crush_pressure);
        if point.tensile_damage == 0.0 {
            // 1e-9 relative: the same closed forms, evaluated on the cube root's round-off.
            assert!((pressure - want).abs() < tolerance, "mu {mu_actual}: p {pressure} vs {want}");
        } else {
            // The unloading line continues into tension; beyond f_t the concrete cracks (Rankine),
            // and the crack relaxes the tension the undamaged line would carry.
            assert!(want < -(1.0 - 1e-9) * c.tensile_strength, "cracked at mu {mu_actual}, p {want} Pa");
            assert!(pressure > want - tolerance && pressure <= 0.0, "mu {mu_actual}: p {pressure} vs {want}");
        }
        // Hydrostatic: no deviator, whatever the crack band does (its part of an isotropic stress is
        // isotropic).
        assert!(point.stress.deviator().norm() < 1e-6 * pressure.abs().max(c.tensile_strength));
        checked += 1;
    }
    assert!(mu_max > mu_dense && checked == 500);
    assert!(point.tensile_damage > 0.0, "the unloading never reached f_t: the path tests no cracking");
}

#[test]
fn strength_channel_scales_strength_and_fracture_energy_together() {
    let c = paper_concrete();
    let s = 0.6;
    let scaled = c.scaled(s);
    let band = 0.005;
    let end = scaled.tensile_strength / scaled.youngs_modulus()
        + 14.0 * scaled.softening_strain(band, scaled.tensile_strength);
    let curve = uniaxial(&scaled, end / 7000.0, 7000, band);
    let peak = curve.iter().map(|p| p.1).fold(0.0, f64::max);
    let dissipated: f64 = curve.windows(2).map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0)).sum::<f64>() * band;
    // The same bounds as for the unscaled concrete, on s f_t and s G_F.
    assert!((peak - s * c.tensile_strength).abs() < 0.01 * s * c.tensile_strength, "peak {peak}");
    assert!((dissipated - s * c.fracture_energy).abs() < 0.05 * s * c.fracture_energy, "G_F {dissipated}");
    let compression = uniaxial(&scaled, -2e-6, 2500, band);
    let peak_c = compression.iter().map(|p| -p.1).fold(0.0, f64::max);
    assert!((peak_c - s * c.compressive_strength).abs() < 0.01 * s * c.compressive_strength, "f_c {peak_c}");
}

/// `scaled` keeps the dense branch's start (no scaled constant enters it) and derives the rest
/// again: the same constants as deriving the scaled concrete from scratch.
#[test]
fn scaled_concrete_has_the_derived_constants_of_a_fresh_one() {
    let c = Concrete { rate_effects: true, ..paper_concrete() };
    for s in [0.3, 0.6, 1.0, 1.7] {
        let scaled = c.scaled(s);
        assert_eq!(scaled, scaled.with_derived(), "strength factor {s}");
    }
}

/// The update takes the rate factors only where the quasi-static strength does not already rule
/// out yield and cracking. That skips nothing the full update would do only because both factors
/// are at least 1 at every strain rate, which this checks from rest to beyond the caps (and for a
/// NaN rate, which must not weaken the concrete either).
#[test]
fn the_rate_factors_never_weaken_the_concrete() {
    let c = Concrete { rate_effects: true, ..paper_concrete() };
    let rates = (-9..=9).flat_map(|e| [1.0, 3.0].map(|m| m * 10f64.powi(e))).chain([0.0, f64::INFINITY, f64::NAN]);
    for rate in rates {
        for (name, factor) in
            [("compressive", c.compressive_rate_factor(rate)), ("tensile", c.tensile_rate_factor(rate))]
        {
            assert!(factor >= 1.0, "{name} rate factor {factor} at {rate:e} 1/s");
        }
    }
}
