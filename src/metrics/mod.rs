//! Per-run measures computed from a finished run (docs/ENSEMBLE.md §2): the projectile's residual
//! velocity, the damage field and its statistics, crater and spall areas, the crack count and the
//! crack symmetry. Pure functions of the final state; no I/O.

pub mod columns;
pub mod cracks;
mod symmetry;

use crate::nan;
use crate::scene::{Lattice, Scene};
use crate::solver::tensor::{dot, sub};
use crate::solver::{BodyView, RunSummary, Simulation};
use serde::{Deserialize, Serialize};
pub use symmetry::{
    AngularSpectrum, SymmetryIndices, angular_spectrum, coarse_asymmetry_index, indices as symmetry_indices,
};

/// A particle counts as cracked at this damage (or when deleted).
pub const CRACKED_DAMAGE: f64 = 0.9;
/// Smallest connected set of cracked particles counted as a crack.
pub const MIN_CRACK_PARTICLES: usize = 5;

/// How the projectile's flight ended, by the end of the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fate {
    /// Its tip passed the rear face still moving forward.
    Perforated,
    /// It no longer moves forward (it came to rest or bounced back) without having perforated.
    Stopped,
    /// Still moving forward with its tip inside or before the target when the run ended: its fate,
    /// and so its residual velocity, are not known.
    InsideAtEndTime,
}

impl Fate {
    /// The words the logs print.
    pub fn describe(self) -> &'static str {
        match self {
            Fate::Perforated => "perforated",
            Fate::Stopped => "stopped in the target",
            Fate::InsideAtEndTime => "still inside at the end time",
        }
    }
}

/// What the projectile did.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ProjectileOutcome {
    #[serde(deserialize_with = "nan::f64")]
    pub impact_velocity_m_s: f64,
    pub outcome: Fate,
    /// Speed along the flight axis at the end (negative when it bounced back).
    #[serde(deserialize_with = "nan::f64")]
    pub final_axial_velocity_m_s: f64,
    /// Whether the tip passed the rear layer of particles (their centres) still moving forward.
    pub perforated: bool,
    /// The final axial speed if perforated, 0 if stopped, NaN (null in JSON) if still inside at the
    /// end time: not known.
    #[serde(deserialize_with = "nan::f64")]
    pub residual_velocity_m_s: f64,
    /// Last time the contact force was non-zero, if the projectile left the block (s).
    #[serde(deserialize_with = "nan::present")]
    pub exit_time_s: Option<f64>,
    /// Largest deceleration along the axis (m/s^2).
    #[serde(deserialize_with = "nan::f64")]
    pub peak_deceleration_m_s2: f64,
}

/// Damage statistics of the block at the output time.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct DamageMeasures {
    /// Volume fraction of cracked particles (D >= 0.9 or deleted).
    #[serde(deserialize_with = "nan::f64")]
    pub damaged_fraction_1: f64,
    /// Volume-weighted mean damage.
    #[serde(deserialize_with = "nan::f64")]
    pub mean_damage_1: f64,
    /// Cracked volume fraction per particle layer, front (impact face) to rear.
    #[serde(deserialize_with = "nan::vec")]
    pub layer_damaged_fraction_1: Vec<f64>,
    /// Projected area of front-face columns that are cracked or ejected (m^2), and its diameter.
    #[serde(deserialize_with = "nan::f64")]
    pub front_crater_area_m2: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub front_crater_diameter_m: f64,
    /// The same on the rear face (spall, scab).
    #[serde(deserialize_with = "nan::f64")]
    pub rear_spall_area_m2: f64,
    #[serde(deserialize_with = "nan::f64")]
    pub rear_spall_diameter_m: f64,
    /// Connected sets (6-neighbour lattice) of cracked particles with at least MIN_CRACK_PARTICLES.
    pub crack_count: usize,
    pub largest_crack_particles: usize,
    pub deleted_particles: usize,
}

/// Everything `result.json` reports about one run besides the solver's own summary.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct Metrics {
    #[serde(deserialize_with = "nan::present")]
    pub projectile: Option<ProjectileOutcome>,
    pub damage: DamageMeasures,
    pub symmetry: SymmetryIndices,
    /// The asymmetry index of the damage smoothed over the projectile's radius (`coarse_asymmetry_index`).
    #[serde(deserialize_with = "nan::f64")]
    pub coarse_asymmetry_index: f64,
    #[serde(deserialize_with = "nan::present")]
    pub angular_spectrum: Option<AngularSpectrum>,
    /// The measures of the paper's crack claims (`cracks.rs`); none without a projectile, or in a
    /// record older than schema version 3.
    #[serde(deserialize_with = "nan::present")]
    pub cracks: Option<cracks::CrackClaims>,
    /// The damage field D at the output time on the lattice's cells, in cell order (see
    /// `lattice_counts`): each cell's particle, or on a turned lattice the particle nearest its site.
    #[serde(deserialize_with = "nan::vec")]
    pub damage_field: Vec<f64>,
    /// Cells along x, y, z; cell (ix, iy, iz) is index ix + nx (iy + ny iz).
    pub lattice_counts: [usize; 3],
}

/// The metrics of the whole body: a model cut at mirror planes is unfolded first (docs/MODEL.md §8).
pub fn evaluate(scene: &Scene, sim: &Simulation, summary: &RunSummary) -> Metrics {
    let lattice = &scene.whole_lattice();
    let images = scene.images();
    let body = sim.whole_body(images.as_deref());
    // The damage on the lattice's cells, each the particle's nearest its site (a turned lattice's
    // particles do not sit on the cells): the crack measures and pictures work on the cells.
    let sites = scene.packing.site_particles(lattice, &body.reference_position);
    let particle_damage = &body.damage;
    let damage: Vec<f64> = sites.iter().map(|&i| particle_damage[i]).collect();
    // The rear face as the solver's stop rule sees it: the lowest particle's centre.
    let rear = body.reference_position.iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
    let projectile = projectile_outcome(scene, summary, rear);
    let centre = impact_centre(scene);
    // The symmetry measures sample the particles where they are (`symmetry.rs`); the rear layer is
    // the particles within half a spacing of the lowest centre.
    let positions = &body.reference_position;
    Metrics {
        projectile,
        damage: damage_measures(lattice, &sites, particle_damage, &body),
        symmetry: symmetry_indices(lattice, positions, particle_damage),
        coarse_asymmetry_index: coarse_asymmetry_index(
            lattice,
            positions,
            particle_damage,
            scene.projectile.map_or(f64::NAN, |p| p.shape.radius / lattice.spacing),
        ),
        angular_spectrum: scene.projectile.map(|p| {
            angular_spectrum(positions, particle_damage, centre, 2.0 * p.shape.radius, rear + 0.5 * lattice.spacing)
        }),
        cracks: scene.projectile.map(|p| {
            let cracked: Vec<bool> = damage.iter().map(|&d| d >= CRACKED_DAMAGE).collect();
            // The field's selected cells on the whole lattice: each cell takes its source's.
            let selected = scene.field().map(|f| match &images {
                Some(images) => images.iter().map(|&(i, _)| f.selected[i]).collect(),
                None => f.selected,
            });
            cracks::claims(lattice, &cracked, 2.0 * p.shape.radius, selected.as_deref())
        }),
        damage_field: damage,
        lattice_counts: lattice.counts,
    }
}

/// Where the projectile's axis meets the front face, in (x, y) (m).
fn impact_centre(scene: &Scene) -> [f64; 2] {
    let l = &scene.lattice;
    let offset = scene.projectile.map_or([0.0; 2], |p| p.aim_offset);
    [0, 1].map(|a| l.origin[a] + 0.5 * l.counts[a] as f64 * l.spacing + offset[a])
}

fn projectile_outcome(scene: &Scene, summary: &RunSummary, rear_face: f64) -> Option<ProjectileOutcome> {
    let spec = scene.projectile?;
    let axis = {
        let (s, c) = spec.obliquity_rad.sin_cos();
        [s, 0.0, -c]
    };
    let samples: Vec<_> = summary.history.iter().filter_map(|h| h.projectile.map(|p| (h.time_s, p))).collect();
    let (_, last) = *samples.last()?;
    let axial = dot(last.velocity_m_s, axis);
    let perforated = axial > 0.0 && last.tip_m[2] < rear_face;
    let exit_time_s = samples.iter().rev().find(|(_, p)| p.contact_force_n != [0.0; 3]).map(|(t, _)| *t);
    let peak_deceleration_m_s2 =
        samples.iter().map(|(_, p)| -dot(p.contact_force_n, axis) / spec.mass).fold(0.0, f64::max);
    let left = perforated || axial < 0.0;
    let outcome = if perforated {
        Fate::Perforated
    } else if axial <= 0.0 {
        Fate::Stopped
    } else {
        Fate::InsideAtEndTime
    };
    Some(ProjectileOutcome {
        impact_velocity_m_s: spec.speed,
        outcome,
        final_axial_velocity_m_s: axial,
        perforated,
        residual_velocity_m_s: match outcome {
            Fate::Perforated => axial,
            Fate::Stopped => 0.0,
            Fate::InsideAtEndTime => f64::NAN,
        },
        exit_time_s: if left { exit_time_s } else { None },
        peak_deceleration_m_s2,
    })
}

/// `sites`: the particle each lattice cell reads (`Packing::site_particles`); `damage` per particle.
fn damage_measures(lattice: &Lattice, sites: &[usize], damage: &[f64], body: &BodyView) -> DamageMeasures {
    let [nx, ny, nz] = lattice.counts;
    let cracked: Vec<bool> = damage.iter().map(|&d| d >= CRACKED_DAMAGE).collect();
    let volume = &body.initial_volume;
    let total: f64 = volume.iter().sum();
    // A fold from +0.0, not `sum`: the sum of no terms is -0.0, which an undamaged block would report.
    let damaged_fraction_1 = cracked.iter().zip(volume).filter(|(c, _)| **c).fold(0.0, |sum, (_, v)| sum + v) / total;
    let mean_damage_1 = damage.iter().zip(volume).map(|(d, v)| d * v).sum::<f64>() / total;
    // Layers from the front (z_max, struck) to the rear (z_min).
    let layer_damaged_fraction_1 = (0..nz)
        .map(|k| {
            let iz = nz - 1 - k;
            let (mut hit, mut all) = (0.0, 0.0);
            for iy in 0..ny {
                for ix in 0..nx {
                    let i = sites[lattice.index([ix, iy, iz])];
                    all += volume[i];
                    if cracked[i] {
                        hit += volume[i];
                    }
                }
            }
            hit / all
        })
        .collect();
    // A face column is cratered when its face particle is cracked or has moved off by a spacing.
    let (reference, position) = (&body.reference_position, &body.position);
    let face_area = |iz: usize| {
        let mut columns = 0;
        for iy in 0..ny {
            for ix in 0..nx {
                let i = sites[lattice.index([ix, iy, iz])];
                let u = sub(position[i], reference[i]);
                if cracked[i] || dot(u, u) > lattice.spacing * lattice.spacing {
                    columns += 1;
                }
            }
        }
        columns as f64 * lattice.spacing * lattice.spacing
    };
    let diameter = |area: f64| (4.0 * area / std::f64::consts::PI).sqrt();
    let (front, rear) = (face_area(nz - 1), face_area(0));
    let cracked_cells: Vec<bool> = sites.iter().map(|&i| cracked[i]).collect();
    let (crack_count, largest_crack_particles) = crack_components(lattice, &cracked_cells);
    DamageMeasures {
        damaged_fraction_1,
        mean_damage_1,
        layer_damaged_fraction_1,
        front_crater_area_m2: front,
        front_crater_diameter_m: diameter(front),
        rear_spall_area_m2: rear,
        rear_spall_diameter_m: diameter(rear),
        crack_count,
        largest_crack_particles,
        deleted_particles: body.deleted.iter().filter(|&&d| d).count(),
    }
}

/// Connected components of cracked cells on the 6-neighbour lattice (`cracked` in cell order): the
/// number of components with at least MIN_CRACK_PARTICLES cells, and the largest size.
pub fn crack_components(lattice: &Lattice, cracked: &[bool]) -> (usize, usize) {
    let mut size = vec![0usize; cracked.len()];
    for root in cracks::components(lattice, cracked).into_iter().flatten() {
        size[root] += 1;
    }
    (size.iter().filter(|&&s| s >= MIN_CRACK_PARTICLES).count(), size.iter().copied().max().unwrap_or(0))
}
