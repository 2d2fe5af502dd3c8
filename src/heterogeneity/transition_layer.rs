//! Aggregate grains and the interfacial transition zone (Hušek et al. 2018 §6, docs/ENSEMBLE.md §1):
//! grain diameters from a Fuller grading, rounded (ellipsoids) or sharp (the same ellipsoids cut by
//! random planes) shapes, placed largest first without overlap; the transition layer is the
//! one-particle shell of cement paste around the grains (paste particles with a lattice face
//! neighbour inside a grain). Pure function of (spec, seed, lattice).

use crate::lattice::Lattice;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GrainShape {
    /// Ellipsoids with axis ratios in [1, 1.5], randomly oriented.
    Rounded,
    /// The same ellipsoids cut by 8 to 20 random planes at 0.75 to 1 of their extent in the plane's
    /// direction: angular, faceted grains.
    Sharp,
}

/// How the grains are made.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GrainSpec {
    /// Diameter range of the grading (m); the smallest must be resolvable (>= 3 spacings).
    pub min_diameter: f64,
    pub max_diameter: f64,
    /// Target volume fraction of the grains in the block.
    pub volume_fraction: f64,
    pub shape: GrainShape,
}

impl GrainSpec {
    /// The default grains: coarse (6 to 8 spacings), rounded, 35 % by volume.
    pub fn coarse(spacing: f64) -> GrainSpec {
        GrainSpec {
            min_diameter: 6.0 * spacing,
            max_diameter: 8.0 * spacing,
            volume_fraction: 0.35,
            shape: GrainShape::Rounded,
        }
    }
}

/// Placement attempts per grain before it is dropped.
pub const PLACEMENT_TRIES: usize = 200;

/// One placed grain.
#[derive(Clone, Debug)]
struct Grain {
    centre: [f64; 3],
    /// Radius of the circumscribed sphere (m).
    radius: f64,
    /// Rotation (rows: the grain's axes) and semi-axes, for ellipsoids.
    axes: [[f64; 3]; 3],
    semi_axes: [f64; 3],
    /// Cutting planes (unit normal, distance from the centre), for sharp grains.
    planes: Vec<([f64; 3], f64)>,
}

impl Grain {
    fn contains(&self, x: [f64; 3]) -> bool {
        let d = [0, 1, 2].map(|a| x[a] - self.centre[a]);
        let q = self.axes.map(|row| row[0] * d[0] + row[1] * d[1] + row[2] * d[2]);
        (0..3).map(|a| (q[a] / self.semi_axes[a]).powi(2)).sum::<f64>() <= 1.0
            && self.planes.iter().all(|(n, h)| n[0] * d[0] + n[1] * d[1] + n[2] * d[2] <= *h)
    }

    /// Distance from the centre to the ellipsoid's tangent plane with normal n (its support function).
    fn extent(&self, n: [f64; 3]) -> f64 {
        (0..3)
            .map(|k| (self.semi_axes[k] * (0..3).map(|a| self.axes[k][a] * n[a]).sum::<f64>()).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

/// What the generator produced.
#[derive(Clone, Debug, Serialize)]
pub struct GrainReport {
    pub grains_placed: usize,
    pub grains_dropped: usize,
    /// Diameters of the placed grains, largest first (m).
    pub diameters_m: Vec<f64>,
    /// Volume fraction of the particles inside grains, and of the transition layer.
    pub grain_particle_fraction: f64,
    pub itz_particle_fraction: f64,
    /// Transition-layer particles per grain particle: a surface-to-volume measure of the shapes.
    pub itz_per_grain_particle: f64,
    /// Fraction of the grain volume finer than the quarter points of [d_min, d_max] (the grading).
    pub passing_fraction: Vec<(f64, f64)>,
}

/// Particle phases: paste, transition layer, grain.
pub const PASTE: u8 = 0;
pub const ITZ: u8 = 1;
pub const GRAIN: u8 = 2;

fn unit_vector(rng: &mut ChaCha8Rng) -> [f64; 3] {
    loop {
        let v = [0, 1, 2].map(|_| 2.0 * rng.random::<f64>() - 1.0);
        let r2: f64 = v.iter().map(|c| c * c).sum();
        if r2 > 1e-6 && r2 <= 1.0 {
            let r = r2.sqrt();
            return v.map(|c| c / r);
        }
    }
}

/// Generates the grains and classifies every particle as paste, transition layer or grain.
pub fn generate(spec: &GrainSpec, lattice: &Lattice, rng: &mut ChaCha8Rng) -> (Vec<u8>, GrainReport) {
    let dx = lattice.spacing;
    let size = lattice.counts.map(|c| c as f64 * dx);
    let block_volume: f64 = size.iter().product();
    // Diameters by number from the Fuller curve P(d) = (d / d_max)^0.5 (a volume fraction), whose
    // number density goes as d^-3.5: inverse transform of its CDF.
    let (lo, hi) = (spec.min_diameter.powf(-2.5), spec.max_diameter.powf(-2.5));
    let mut diameters = Vec::new();
    let mut volume = 0.0;
    while volume < spec.volume_fraction * block_volume {
        let d = (lo - rng.random::<f64>() * (lo - hi)).powf(-0.4);
        volume += std::f64::consts::PI / 6.0 * d * d * d;
        diameters.push(d);
    }
    diameters.sort_by(|a, b| b.total_cmp(a));
    let mut grains: Vec<Grain> = Vec::new();
    let mut dropped = 0;
    for &d in &diameters {
        let r = 0.5 * d;
        let grain = (0..PLACEMENT_TRIES).find_map(|_| {
            let centre = [0, 1, 2].map(|a| lattice.origin[a] + r + rng.random::<f64>() * (size[a] - 2.0 * r).max(0.0));
            // Minimum gap of one spacing between circumscribed spheres.
            let free = grains.iter().all(|g| {
                let dist2: f64 = (0..3).map(|a| (g.centre[a] - centre[a]).powi(2)).sum();
                dist2 >= (g.radius + r + dx).powi(2)
            });
            free.then_some(centre)
        });
        let Some(centre) = grain else {
            dropped += 1;
            continue;
        };
        // An ellipsoid of semi-axes r, r / q1, r / q2 with q in [1, 1.5], randomly oriented: the
        // circumscribed radius stays r. Both shapes draw it, so that they differ only by the cuts.
        let semi_axes = [r, r / (1.0 + 0.5 * rng.random::<f64>()), r / (1.0 + 0.5 * rng.random::<f64>())];
        let a = unit_vector(rng);
        let helper = if a[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        };
        let b = cross(a, helper);
        let nb = b.iter().map(|c| c * c).sum::<f64>().sqrt();
        let b = b.map(|c| c / nb);
        let mut grain = Grain { centre, radius: r, axes: [a, b, cross(a, b)], semi_axes, planes: Vec::new() };
        if spec.shape == GrainShape::Sharp {
            let count = 8 + (rng.random::<f64>() * 13.0) as usize;
            grain.planes = (0..count)
                .map(|_| {
                    let n = unit_vector(rng);
                    (n, grain.extent(n) * (0.75 + 0.25 * rng.random::<f64>()))
                })
                .collect();
        }
        grains.push(grain);
    }
    let n = lattice.len();
    let mut phase = vec![PASTE; n];
    for (i, p) in phase.iter_mut().enumerate() {
        let x = lattice.position(lattice.cell(i));
        if grains.iter().any(|g| {
            let d2: f64 = (0..3).map(|a| (x[a] - g.centre[a]).powi(2)).sum();
            d2 <= g.radius * g.radius && g.contains(x)
        }) {
            *p = GRAIN;
        }
    }
    let in_grain = phase.clone();
    for (i, p) in phase.iter_mut().enumerate() {
        if *p != PASTE {
            continue;
        }
        let c = lattice.cell(i);
        let touches = (0..3).any(|a| {
            let below = c[a] > 0
                && in_grain[lattice.index({
                    let mut m = c;
                    m[a] -= 1;
                    m
                })] == GRAIN;
            let above = c[a] + 1 < lattice.counts[a]
                && in_grain[lattice.index({
                    let mut m = c;
                    m[a] += 1;
                    m
                })] == GRAIN;
            below || above
        });
        if touches {
            *p = ITZ;
        }
    }
    let count = |k: u8| phase.iter().filter(|&&p| p == k).count();
    let (grain_particles, itz_particles) = (count(GRAIN), count(ITZ));
    let placed: Vec<f64> = grains.iter().map(|g| 2.0 * g.radius).collect();
    let placed_volume: f64 = placed.iter().map(|d| d * d * d).sum();
    let passing_fraction = (1..=3)
        .map(|q| {
            let d = spec.min_diameter + 0.25 * q as f64 * (spec.max_diameter - spec.min_diameter);
            let finer: f64 = placed.iter().filter(|&&x| x <= d).map(|x| x * x * x).sum();
            (d, if placed_volume > 0.0 { finer / placed_volume } else { 0.0 })
        })
        .collect();
    let report = GrainReport {
        grains_placed: grains.len(),
        grains_dropped: dropped,
        diameters_m: placed,
        grain_particle_fraction: grain_particles as f64 / n as f64,
        itz_particle_fraction: itz_particles as f64 / n as f64,
        itz_per_grain_particle: itz_particles as f64 / grain_particles.max(1) as f64,
        passing_fraction,
    };
    (phase, report)
}

/// A ChaCha stream for the grains.
pub fn grain_stream(seed: u64, purpose: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(purpose);
    rng
}
