//! Crack symmetry of a normal impact on a square plate (docs/ENSEMBLE.md §2): the normalised asymmetry
//! A_g = Σ|D - D∘g| / Σ(D + D∘g) for each element g of the plate's symmetry group, and the angular
//! spectrum of the damage around the impact axis. Both are sampled at the particles' reference
//! positions, not at the lattice's sites: on a jittered or turned packing the sites are where the
//! particles are not, and a measure taken there would see the lattice, not the damage.

use crate::nan;
use crate::scene::Lattice;
use crate::solver::tensor::Vec3;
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

/// The plate's group besides the identity, as maps of (u, v), the in-plane offset from the plate's
/// centre: D2's three elements, then D4's four more on a square plate.
/// A map of the plane's offsets from the plate's centre.
type Element = fn(f64, f64) -> (f64, f64);

const ELEMENTS: [Element; 7] =
    [|u, v| (-u, v), |u, v| (u, -v), |u, v| (-u, -v), |u, v| (v, u), |u, v| (-v, -u), |u, v| (v, -u), |u, v| (-v, u)];

fn indices_from(a: [Option<f64>; 7]) -> SymmetryIndices {
    let all: Vec<f64> = a.iter().flatten().copied().collect();
    SymmetryIndices {
        mirror_x: a[0].unwrap_or(f64::NAN),
        mirror_y: a[1].unwrap_or(f64::NAN),
        rotation_180: a[2].unwrap_or(f64::NAN),
        mirror_diagonal: a[3],
        mirror_antidiagonal: a[4],
        rotation_90: a[5],
        rotation_270: a[6],
        asymmetry_index: all.iter().sum::<f64>() / all.len() as f64,
    }
}

fn ratio(diff: f64, sum: f64) -> f64 {
    if sum > 0.0 { diff / sum } else { 0.0 }
}

/// A_g of the particle damage `damage` at the reference positions `positions` of a block on
/// `lattice`: D∘g at particle i is the damage of the particle nearest g(x_i), the plate's symmetry
/// acting in the plane about its centre. On the regular lattice that is the site's mirror image.
pub fn indices(lattice: &Lattice, positions: &[Vec3], damage: &[f64]) -> SymmetryIndices {
    let [nx, ny, _] = lattice.counts;
    if positions.len() != damage.len() || positions.is_empty() {
        return indices_from([None; 7]);
    }
    let nearest = Nearest::new(lattice, positions);
    let centre = [0, 1].map(|a| lattice.origin[a] + 0.5 * lattice.counts[a] as f64 * lattice.spacing);
    let elements = if nx == ny { 7 } else { 3 };
    let mut a = [None; 7];
    for (k, g) in ELEMENTS.iter().enumerate().take(elements) {
        let (mut diff, mut sum) = (0.0, 0.0);
        for (x, &d) in positions.iter().zip(damage) {
            let (u, v) = g(x[0] - centre[0], x[1] - centre[1]);
            let dg = damage[nearest.particle([centre[0] + u, centre[1] + v, x[2]])];
            diff += (d - dg).abs();
            sum += d + dg;
        }
        a[k] = Some(ratio(diff, sum));
    }
    indices_from(a)
}

/// A_g of a map on an nx x ny grid of cells (cell ix + nx iy), the group acting on the cells.
fn grid_indices(nx: usize, ny: usize, map: &[f64]) -> SymmetryIndices {
    let cell_of = |g: Element, ix: usize, iy: usize| {
        // Offsets from the centre in half cells are whole numbers, so the image is exact.
        let (u, v) = g(2.0 * ix as f64 + 1.0 - nx as f64, 2.0 * iy as f64 + 1.0 - ny as f64);
        let (jx, jy) = (((u + nx as f64 - 1.0) / 2.0).round() as usize, ((v + ny as f64 - 1.0) / 2.0).round() as usize);
        jx + nx * jy
    };
    let elements = if nx == ny { 7 } else { 3 };
    let mut a = [None; 7];
    for (k, &g) in ELEMENTS.iter().enumerate().take(elements) {
        let (mut diff, mut sum) = (0.0, 0.0);
        for iy in 0..ny {
            for ix in 0..nx {
                let (d, dg) = (map[ix + nx * iy], map[cell_of(g, ix, iy)]);
                diff += (d - dg).abs();
                sum += d + dg;
            }
        }
        a[k] = Some(ratio(diff, sum));
    }
    indices_from(a)
}

/// The particle nearest a point, found among the particles bucketed on the lattice's cells.
struct Nearest<'a> {
    lattice: &'a Lattice,
    positions: &'a [Vec3],
    bucket: Vec<Vec<usize>>,
}

impl<'a> Nearest<'a> {
    fn new(lattice: &'a Lattice, positions: &'a [Vec3]) -> Self {
        let mut bucket = vec![Vec::new(); lattice.len()];
        for (i, &x) in positions.iter().enumerate() {
            bucket[lattice.index(lattice.cell_containing(x))].push(i);
        }
        Nearest { lattice, positions, bucket }
    }

    /// Within two cells in the plane and one through the depth: a jittered particle stays within a
    /// quarter spacing of its site, a turned packing has one within 2.12 spacings of any point
    /// (`Packing::site_particles`). Beyond them, all particles (a point off the block).
    fn particle(&self, x: Vec3) -> usize {
        let c = self.lattice.cell_containing(x);
        let dist2 = |i: usize| (0..3).map(|k| (self.positions[i][k] - x[k]).powi(2)).sum::<f64>();
        let near = |a: usize, r: usize| c[a].saturating_sub(r)..(c[a] + r + 1).min(self.lattice.counts[a]);
        let best = near(2, 1)
            .flat_map(|iz| near(1, 2).flat_map(move |iy| near(0, 2).map(move |ix| [ix, iy, iz])))
            .flat_map(|cell| self.bucket[self.lattice.index(cell)].iter().copied())
            .min_by(|&i, &j| dist2(i).total_cmp(&dist2(j)).then(i.cmp(&j)));
        best.unwrap_or_else(|| (0..self.positions.len()).min_by(|&i, &j| dist2(i).total_cmp(&dist2(j))).unwrap_or(0))
    }
}

/// The asymmetry index A of the damage at the scale of the crack pattern rather than of the particles:
/// each particle's damage spread in the plane by a Gaussian of standard deviation `sigma_cells`
/// spacings (the projectile's radius in `evaluate`) about its reference position, divided by the
/// layers (the average through the depth), summed at the centres of the plate's nx x ny cells, then A
/// over the plate's group on those cells. Particle-scale noise in a random field breaks the
/// particle-level symmetry at once and then says nothing about the cracks; this index sees only what
/// is wider than the projectile's radius. The kernel is cut at ceil(3 sigma) cells per axis from the
/// particle's nearest cell (a whole number of cells, so that round-off in the positions cannot move
/// the cut), and the cells are symmetric: on the regular lattice the smoothing commutes with the group.
pub fn coarse_asymmetry_index(lattice: &Lattice, positions: &[Vec3], damage: &[f64], sigma_cells: f64) -> f64 {
    let [nx, ny, nz] = lattice.counts;
    if positions.len() != damage.len()
        || nx == 0
        || ny == 0
        || nz == 0
        || !(sigma_cells.is_finite() && sigma_cells > 0.0)
    {
        return f64::NAN;
    }
    let h = lattice.spacing;
    let reach = (3.0 * sigma_cells).ceil() as isize;
    let mut map = vec![0.0; nx * ny];
    for (x, &d) in positions.iter().zip(damage) {
        if d == 0.0 {
            continue;
        }
        // The particle's offsets from the cell centres around it, in spacings.
        let at = [0, 1].map(|a| (x[a] - lattice.origin[a]) / h - 0.5);
        let weights = |a: usize| {
            let c = at[a].round() as isize;
            (c - reach..=c + reach)
                .filter(|&k| (0..lattice.counts[a] as isize).contains(&k))
                .map(|k| (k as usize, (-0.5 * ((k as f64 - at[a]) / sigma_cells).powi(2)).exp()))
                .collect::<Vec<_>>()
        };
        let (wx, wy) = (weights(0), weights(1));
        for &(jy, vy) in &wy {
            for &(jx, vx) in &wx {
                map[jx + nx * jy] += d / nz as f64 * vx * vy;
            }
        }
    }
    grid_indices(nx, ny, &map).asymmetry_index
}

/// Bins of the angular damage profile.
pub const ANGULAR_BINS: usize = 72;

/// The damage around the impact axis in the annulus [d, 6d] (d the projectile diameter), all
/// particles of the annulus, whatever their depth: the amplitude of the profile's 4-fold term over
/// its mean, the share of its power (Fourier modes k >= 1) in the lowest modes, and the radial cracks
/// (peaks above 0.5 of the rear layer's profile).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AngularSpectrum {
    #[serde(deserialize_with = "nan::f64")]
    pub inner_radius_m: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub outer_radius_m: f64,
    /// a_4 / a_0 of the profile a_0 + Σ a_k cos(k θ - φ_k): 0 for damage that does not vary with
    /// the angle, 1 for damage that swings between 0 and twice its mean four times around. Not the
    /// share of the power in the 4-fold modes, which is 1 for an isotropic crater on the regular
    /// lattice (all its tiny variation is the lattice's) and says nothing of how strong the 4-fold
    /// pattern is. Its floor is the sampling's: the null group measures it (docs/ENSEMBLE.md §2).
    #[serde(deserialize_with = "nan::f64")]
    pub fourfold_amplitude_1: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mode1_fraction_1: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub mode2_fraction_1: f64,
    pub radial_crack_count: usize,
    /// Mean damage per angular bin, all layers, from the +x axis counter-clockwise.
    #[serde(deserialize_with = "nan::vec")]
    pub profile: Vec<f64>,
}

/// `rear_below_m`: the particles whose reference z lies below it are the rear layer.
pub fn angular_spectrum(
    positions: &[Vec3],
    damage: &[f64],
    centre: [f64; 2],
    diameter: f64,
    rear_below_m: f64,
) -> AngularSpectrum {
    let (inner, outer) = (diameter, 6.0 * diameter);
    let profile_of = |rear_only: bool| {
        let (mut sum, mut count) = (vec![0.0; ANGULAR_BINS], vec![0usize; ANGULAR_BINS]);
        for (p, &d) in positions.iter().zip(damage) {
            if rear_only && p[2] >= rear_below_m {
                continue;
            }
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
    let profile = profile_of(false);
    // C_k = Σ_b f_b e^{-i k θ_b}: a_0 = C_0 / N, a_k = 2 |C_k| / N for 0 < k < N/2.
    let coefficient = |k: usize| {
        let (mut re, mut im) = (0.0, 0.0);
        for (b, &v) in profile.iter().enumerate() {
            let phase = std::f64::consts::TAU * (k * b) as f64 / ANGULAR_BINS as f64;
            re += v * phase.cos();
            im += v * phase.sin();
        }
        (re, im)
    };
    let power: Vec<f64> = (0..=ANGULAR_BINS / 2)
        .map(|k| {
            let (re, im) = coefficient(k);
            re * re + im * im
        })
        .collect();
    let total: f64 = power[1..].iter().sum();
    let share = |k: usize| if total > 0.0 { power[k] / total } else { 0.0 };
    let mean = coefficient(0).0;
    let fourfold_amplitude_1 = if mean > 0.0 { 2.0 * power[4].sqrt() / mean } else { 0.0 };
    // Radial cracks: peaks of the rear layer's profile above 0.5 (circular neighbours).
    let rear = profile_of(true);
    let radial_crack_count = (0..ANGULAR_BINS)
        .filter(|&b| {
            let (prev, next) = (rear[(b + ANGULAR_BINS - 1) % ANGULAR_BINS], rear[(b + 1) % ANGULAR_BINS]);
            rear[b] > 0.5 && rear[b] > prev && rear[b] >= next
        })
        .count();
    AngularSpectrum {
        inner_radius_m: inner,
        outer_radius_m: outer,
        fourfold_amplitude_1,
        mode1_fraction_1: share(1),
        mode2_fraction_1: share(2),
        radial_crack_count,
        profile,
    }
}
