//! Crack symmetry of a normal impact on a square plate (docs/ENSEMBLE.md §2): the normalised asymmetry
//! A_g = Σ|D - D∘g| / Σ(D + D∘g) for each element g of the lattice's symmetry group, and the angular
//! spectrum of the damage around the impact axis.

use crate::nan;
use crate::scene::Lattice;
use serde::{Deserialize, Serialize};

/// A_g per group element (0: perfectly symmetric, 1: no overlap at all) and their mean. On a square
/// plate the group is D4 (7 elements besides the identity); on a rectangular one D2 (3).
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct SymmetryIndices {
    #[serde(deserialize_with = "nan::f64")]
    pub mirror_x: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mirror_y: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub rotation_180: f64,
    #[serde(deserialize_with = "nan::present")]
    pub mirror_diagonal: Option<f64>,
    #[serde(deserialize_with = "nan::present")]
    pub mirror_antidiagonal: Option<f64>,
    #[serde(deserialize_with = "nan::present")]
    pub rotation_90: Option<f64>,
    #[serde(deserialize_with = "nan::present")]
    pub rotation_270: Option<f64>,
    /// Mean of the elements above: the asymmetry index A.
    #[serde(deserialize_with = "nan::f64")]
    pub asymmetry_index: f64,
}

pub fn indices(lattice: &Lattice, damage: &[f64]) -> SymmetryIndices {
    let [nx, ny, _] = lattice.counts;
    let index = |g: &dyn Fn(usize, usize) -> (usize, usize)| {
        let (mut diff, mut sum) = (0.0, 0.0);
        for (i, &d) in damage.iter().enumerate() {
            let [ix, iy, iz] = lattice.cell(i);
            let (gx, gy) = g(ix, iy);
            let dg = damage[lattice.index([gx, gy, iz])];
            diff += (d - dg).abs();
            sum += d + dg;
        }
        if sum > 0.0 { diff / sum } else { 0.0 }
    };
    let mirror_x = index(&|ix, iy| (nx - 1 - ix, iy));
    let mirror_y = index(&|ix, iy| (ix, ny - 1 - iy));
    let rotation_180 = index(&|ix, iy| (nx - 1 - ix, ny - 1 - iy));
    let square = nx == ny;
    let (mirror_diagonal, mirror_antidiagonal, rotation_90, rotation_270) = if square {
        (
            Some(index(&|ix, iy| (iy, ix))),
            Some(index(&|ix, iy| (nx - 1 - iy, nx - 1 - ix))),
            Some(index(&|ix, iy| (iy, nx - 1 - ix))),
            Some(index(&|ix, iy| (nx - 1 - iy, ix))),
        )
    } else {
        (None, None, None, None)
    };
    let all: Vec<f64> = [
        Some(mirror_x),
        Some(mirror_y),
        Some(rotation_180),
        mirror_diagonal,
        mirror_antidiagonal,
        rotation_90,
        rotation_270,
    ]
    .into_iter()
    .flatten()
    .collect();
    SymmetryIndices {
        mirror_x,
        mirror_y,
        rotation_180,
        mirror_diagonal,
        mirror_antidiagonal,
        rotation_90,
        rotation_270,
        asymmetry_index: all.iter().sum::<f64>() / all.len() as f64,
    }
}

/// The asymmetry index A of the damage at the scale of the crack pattern rather than of the particles:
/// the damage averaged through the depth and smoothed in the plane by a Gaussian of standard deviation
/// `sigma_cells` (lattice cells; the projectile's radius in `evaluate`), then A over the plate's group
/// as in `indices`. Particle-scale noise in a random field breaks the particle-level symmetry at once
/// and then says nothing about the cracks; this index sees only what is wider than the projectile's
/// radius. The smoothing is symmetric and zero outside the plate, so it commutes with the group.
pub fn coarse_asymmetry_index(counts: [usize; 3], damage: &[f64], sigma_cells: f64) -> f64 {
    let [nx, ny, nz] = counts;
    if nx * ny * nz != damage.len() || nx == 0 || ny == 0 || !sigma_cells.is_finite() || sigma_cells <= 0.0 {
        return f64::NAN;
    }
    let mut map = vec![0.0; nx * ny];
    for (i, &d) in damage.iter().enumerate() {
        map[i % (nx * ny)] += d / nz as f64;
    }
    let reach = (3.0 * sigma_cells).ceil() as isize;
    let weights: Vec<f64> = (-reach..=reach).map(|k| (-0.5 * (k as f64 / sigma_cells).powi(2)).exp()).collect();
    // Separable: along x, then along y.
    let smooth = |map: &[f64], along_x: bool| -> Vec<f64> {
        let mut out = vec![0.0; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let (at, len) = if along_x { (ix, nx) } else { (iy, ny) };
                let mut sum = 0.0;
                for (w, k) in weights.iter().zip(-reach..=reach) {
                    let c = at as isize + k;
                    if (0..len as isize).contains(&c) {
                        let (jx, jy) = if along_x { (c as usize, iy) } else { (ix, c as usize) };
                        sum += w * map[jx + nx * jy];
                    }
                }
                out[ix + nx * iy] = sum;
            }
        }
        out
    };
    let smoothed = smooth(&smooth(&map, true), false);
    let plane = crate::scene::Lattice { origin: [0.0; 3], counts: [nx, ny, 1], spacing: 1.0 };
    indices(&plane, &smoothed).asymmetry_index
}

/// Bins of the angular damage profile.
pub const ANGULAR_BINS: usize = 72;

/// The damage around the impact axis in the annulus [d, 6d] (d the projectile diameter), all layers
/// projected: the share of the profile's power (Fourier modes k >= 1) in the 4-fold modes
/// (k = 0 mod 4) and in the lowest modes, and the radial cracks (peaks above 0.5 on the rear face).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AngularSpectrum {
    #[serde(deserialize_with = "nan::f64")]
    pub inner_radius_m: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub outer_radius_m: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub fourfold_fraction_1: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mode1_fraction_1: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mode2_fraction_1: f64,
    pub radial_crack_count: usize,
    /// Mean damage per angular bin, all layers, from the +x axis counter-clockwise.
    #[serde(deserialize_with = "nan::vec")]
    pub profile: Vec<f64>,
}

pub fn angular_spectrum(lattice: &Lattice, damage: &[f64], centre: [f64; 2], diameter: f64) -> AngularSpectrum {
    let (inner, outer) = (diameter, 6.0 * diameter);
    let profile_of = |layers: std::ops::Range<usize>| {
        let (mut sum, mut count) = (vec![0.0; ANGULAR_BINS], vec![0usize; ANGULAR_BINS]);
        for (i, &d) in damage.iter().enumerate() {
            let c = lattice.cell(i);
            if !layers.contains(&c[2]) {
                continue;
            }
            let p = lattice.position(c);
            let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
            let r = (dx * dx + dy * dy).sqrt();
            if r < inner || r > outer {
                continue;
            }
            let angle = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
            let bin = ((angle / std::f64::consts::TAU * ANGULAR_BINS as f64) as usize).min(ANGULAR_BINS - 1);
            sum[bin] += d;
            count[bin] += 1;
        }
        sum.iter().zip(&count).map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 }).collect::<Vec<f64>>()
    };
    let profile = profile_of(0..lattice.counts[2]);
    let power: Vec<f64> = (0..=ANGULAR_BINS / 2)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (b, &v) in profile.iter().enumerate() {
                let phase = std::f64::consts::TAU * (k * b) as f64 / ANGULAR_BINS as f64;
                re += v * phase.cos();
                im += v * phase.sin();
            }
            re * re + im * im
        })
        .collect();
    let total: f64 = power[1..].iter().sum();
    let share = |modes: &dyn Fn(usize) -> bool| {
        if total > 0.0 { (1..power.len()).filter(|&k| modes(k)).map(|k| power[k]).sum::<f64>() / total } else { 0.0 }
    };
    // Radial cracks: peaks of the rear-face profile above 0.5 (circular neighbours).
    let rear = profile_of(0..1);
    let radial_crack_count = (0..ANGULAR_BINS)
        .filter(|&b| {
            let (prev, next) = (rear[(b + ANGULAR_BINS - 1) % ANGULAR_BINS], rear[(b + 1) % ANGULAR_BINS]);
            rear[b] > 0.5 && rear[b] > prev && rear[b] >= next
        })
        .count();
    AngularSpectrum {
        inner_radius_m: inner,
        outer_radius_m: outer,
        fourfold_fraction_1: share(&|k| k % 4 == 0),
        mode1_fraction_1: share(&|k| k == 1),
        mode2_fraction_1: share(&|k| k == 2),
        radial_crack_count,
        profile,
    }
}
