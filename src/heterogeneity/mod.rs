//! Heterogeneity fields (Hušek et al. 2018 §3-6, docs/ENSEMBLE.md §1): a factor xi per particle
//! that oscillates the particle masses (the SPH weights, at constant density) or the strengths, with
//! the total mass kept exact. Pure functions of (field spec, seed, lattice): every purpose (selection
//! noise, factors, pores, grains) has its own ChaCha stream. Does not touch solver state.

pub mod distribution;
pub mod transition_layer;

use crate::lattice::Lattice;
pub use distribution::FactorDistribution;
use noise::{Fbm, MultiFractal, NoiseFn, OpenSimplex, Perlin, Worley};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
pub use transition_layer::{GrainReport, GrainShape, GrainSpec};

/// Where the oscillation applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldType {
    /// No oscillation: the baseline.
    Homogeneous,
    /// Paper type a: every particle draws its own factor.
    Random,
    /// Paper type b: columns through the depth, selected by 2-D noise over the face; one factor per
    /// column, so the field is constant along the depth.
    DepthProjection,
    /// Paper type c: "regions extending laminarly along the surface of the target" that lie side by
    /// side (Hušek et al. 2018 §5): cells of the section perpendicular to the struck face, selected
    /// by 2-D noise over that section and extruded along one in-plane axis (`LaminarAxis`); one
    /// factor per extruded cell, so the field is constant along that axis and its interfaces cross
    /// the target in the plane.
    LaminarProjection,
    /// The paper's proposal (§6): the particles of the transition layer around aggregate grains,
    /// each with its own factor.
    TransitionLayer,
}

/// What the factor scales.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// The particle masses and volumes V = m / rho, the weights of the SPH sums (the paper's method).
    Weights,
    /// The tensile strength, f_c and G_F of each particle.
    Strength,
    Both,
}

/// The in-plane axis along which the laminar projection is extruded (constant).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaminarAxis {
    X,
    #[default]
    Y,
}

/// The noise generator that selects the regions of the projections.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseKind {
    Fbm,
    Perlin,
    OpenSimplex,
    Worley,
}

/// A validated field specification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FieldSpec {
    pub field: FieldType,
    pub distribution: FactorDistribution,
    pub channel: Channel,
    /// Fraction of the lattice units (columns, or the laminar projection's extruded cells) the
    /// projections select (exact).
    pub selected_fraction: f64,
    /// Feature size of the selection noise (m).
    pub feature_size: f64,
    pub noise: NoiseKind,
    /// Octaves of the Fbm noise.
    pub octaves: usize,
    /// The axis the laminar projection is constant along.
    pub laminar_axis: LaminarAxis,
    /// The grains of the transition layer (its field type only; `GrainSpec::coarse` when absent).
    pub grains: Option<GrainSpec>,
    pub seed: u64,
}

/// Summary moments of a set of factors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Moments {
    pub count: usize,
    pub mean: f64,
    pub std_dev: f64,
    pub min: f64,
    pub max: f64,
}

impl Moments {
    pub fn of(values: &[f64]) -> Moments {
        let n = values.len().max(1) as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        Moments {
            count: values.len(),
            mean,
            std_dev: var.sqrt(),
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A sampled field.
#[derive(Clone, Debug, Serialize)]
pub struct Field {
    /// The factor of every particle after renormalisation (lattice order).
    #[serde(skip)]
    pub factor: Vec<f64>,
    /// Whether each particle lies in a selected region.
    #[serde(skip)]
    pub selected: Vec<bool>,
    /// The raw draws, one per selected unit (particle, column or extruded cell), before renormalisation.
    #[serde(skip)]
    pub draws: Vec<f64>,
    /// The constant all factors were multiplied by so that the mean factor (the total mass) is exact.
    pub renormalisation: f64,
    pub selected_particle_fraction: f64,
    pub draws_moments: Moments,
    /// Moments of the final factor over the selected particles.
    pub selected_moments: Moments,
    /// The grains, for the transition layer.
    pub grains: Option<GrainReport>,
    /// Paste (0), transition layer (1) or grain (2) per particle, for the transition layer.
    #[serde(skip)]
    pub phase: Vec<u8>,
}

/// Random streams, one per purpose.
const SELECTION_STREAM: u64 = 1;
const FACTOR_STREAM: u64 = 2;
const PORE_STREAM: u64 = 3;
const GRAIN_STREAM: u64 = 4;

fn stream(seed: u64, purpose: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(purpose);
    rng
}

/// The in-plane lattice axis the laminar projection varies along (the other one it is constant along).
fn laminar_across(axis: LaminarAxis) -> usize {
    match axis {
        LaminarAxis::X => 1,
        LaminarAxis::Y => 0,
    }
}

/// The unit (particle, column or extruded cell) each particle belongs to, and the number of units.
fn units(spec: &FieldSpec, lattice: &Lattice) -> (Vec<usize>, usize) {
    let [nx, ny, nz] = lattice.counts;
    let n = lattice.len();
    match spec.field {
        FieldType::Homogeneous | FieldType::Random | FieldType::TransitionLayer => ((0..n).collect(), n),
        FieldType::DepthProjection => ((0..n).map(|i| lattice.cell(i)).map(|c| c[0] + nx * c[1]).collect(), nx * ny),
        FieldType::LaminarProjection => {
            let a = laminar_across(spec.laminar_axis);
            let across = lattice.counts[a];
            ((0..n).map(|i| lattice.cell(i)).map(|c| c[a] + across * c[2]).collect(), across * nz)
        }
    }
}

/// The selection noise at a unit's centre (columns: in the face plane; the laminar projection's
/// cells: in the section perpendicular to the face and to its extrusion axis).
fn noise_values(spec: &FieldSpec, lattice: &Lattice, count: usize) -> Vec<f64> {
    let seed = stream(spec.seed, SELECTION_STREAM).next_u32();
    let [nx, _, _] = lattice.counts;
    let point = |u: usize| -> [f64; 2] {
        let scale = |v: f64| v / spec.feature_size;
        match spec.field {
            FieldType::DepthProjection => {
                let p = lattice.position([u % nx, u / nx, 0]);
                [scale(p[0]), scale(p[1])]
            }
            _ => {
                let a = laminar_across(spec.laminar_axis);
                let across = lattice.counts[a];
                let mut cell = [0, 0, u / across];
                cell[a] = u % across;
                let p = lattice.position(cell);
                [scale(p[a]), scale(p[2])]
            }
        }
    };
    let sample = |f: &dyn NoiseFn<f64, 2>| (0..count).map(|u| f.get(point(u))).collect();
    match spec.noise {
        NoiseKind::Fbm => sample(&Fbm::<Perlin>::new(seed).set_octaves(spec.octaves)),
        NoiseKind::Perlin => sample(&Perlin::new(seed)),
        NoiseKind::OpenSimplex => sample(&OpenSimplex::new(seed)),
        NoiseKind::Worley => sample(&Worley::new(seed)),
    }
}

/// Samples the field of `spec` on `lattice`: selection, draws, then renormalisation so that the mean
/// factor over all particles is 1 (the total mass is exact when all base masses are equal).
pub fn sample(spec: &FieldSpec, lattice: &Lattice) -> Field {
    let n = lattice.len();
    let (unit_of, count) = units(spec, lattice);
    let mut grains = None;
    let mut phase = Vec::new();
    let selected_units: Vec<bool> = match spec.field {
        FieldType::Homogeneous => vec![false; count],
        FieldType::TransitionLayer => {
            let grain_spec = spec.grains.unwrap_or_else(|| GrainSpec::coarse(lattice.spacing));
            let (p, report) = transition_layer::generate(
                &grain_spec,
                lattice,
                &mut transition_layer::grain_stream(spec.seed, GRAIN_STREAM),
            );
            grains = Some(report);
            phase = p;
            phase.iter().map(|&p| p == transition_layer::ITZ).collect()
        }
        FieldType::Random => vec![true; count],
        FieldType::DepthProjection | FieldType::LaminarProjection => {
            // The threshold is the quantile that selects exactly round(fraction * count) units; ties
            // go to the lower index, so the selection is deterministic.
            let values = noise_values(spec, lattice, count);
            let mut order: Vec<usize> = (0..count).collect();
            order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
            let take = (spec.selected_fraction * count as f64).round() as usize;
            let mut chosen = vec![false; count];
            order.iter().take(take).for_each(|&u| chosen[u] = true);
            chosen
        }
    };
    let chosen: Vec<usize> = (0..count).filter(|&u| selected_units[u]).collect();
    let mut unit_factor = vec![1.0; count];
    let mut draws = Vec::with_capacity(chosen.len());
    match spec.distribution {
        FactorDistribution::Pores { fraction, factor } => {
            // An exact number of pores, placed by a seeded Fisher-Yates shuffle of the selected units.
            let mut order = chosen.clone();
            let mut rng = stream(spec.seed, PORE_STREAM);
            for k in (1..order.len()).rev() {
                order.swap(k, rng.random_range(0..=k));
            }
            let pores = (fraction * order.len() as f64).round() as usize;
            order.iter().take(pores).for_each(|&u| unit_factor[u] = factor);
            draws.extend(chosen.iter().map(|&u| unit_factor[u]));
        }
        distribution => {
            let mut rng = stream(spec.seed, FACTOR_STREAM);
            for &u in &chosen {
                let xi = distribution.quantile(rng.random::<f64>());
                unit_factor[u] = xi;
                draws.push(xi);
            }
        }
    }
    let raw: Vec<f64> = (0..n).map(|i| unit_factor[unit_of[i]]).collect();
    // Renormalise with a compensated sum, so that the total is exact to round-off of one division.
    let total = kahan_sum(&raw);
    let renormalisation = n as f64 / total;
    let factor: Vec<f64> = raw.iter().map(|f| f * renormalisation).collect();
    let selected: Vec<bool> = (0..n).map(|i| selected_units[unit_of[i]]).collect();
    let on_selected: Vec<f64> = factor.iter().zip(&selected).filter(|(_, s)| **s).map(|(f, _)| *f).collect();
    Field {
        renormalisation,
        selected_particle_fraction: on_selected.len() as f64 / n as f64,
        draws_moments: Moments::of(&draws),
        selected_moments: Moments::of(&on_selected),
        factor,
        selected,
        draws,
        grains,
        phase,
    }
}

/// Σ values with Kahan compensation.
pub fn kahan_sum(values: &[f64]) -> f64 {
    let (mut sum, mut carry) = (0.0f64, 0.0f64);
    for &v in values {
        let y = v - carry;
        let t = sum + y;
        carry = (t - sum) - y;
        sum = t;
    }
    sum
}
