//! heterosph: stochastic ensembles of total-Lagrangian SPH impact simulations on heterogeneous
//! concrete (after Hušek et al., AiMT 2018).
//!
//! Data flow (docs: `../shared/docs/DESIGN.md`); the modules marked *later* arrive with their issues:
//!
//! ```text
//! scene file (TOML) -> scene::Scene::load     parse, validate once          [errors name file, key, expected]
//!                   -> Scene::setup           lattice, weights, boundary sets
//!                   -> solver::Simulation     TLSPH time loop -> RunSummary (history, energy, timings)
//!                   -> metrics::evaluate      residual velocity, damage, cracks, symmetry
//!                   -> cli::simulate          result.json, history.csv (atomic writes), damage.png (export)
//! later: campaign (plan, store, resume), heterogeneity (mass fields), stats, export (polars)
//! ```
//!
//! `run` holds the thread budget: one rayon pool per command, shared by the loops inside a run.

pub mod campaign;
pub mod cli;
pub mod export;
pub mod heterogeneity;
pub mod lattice;
pub mod metrics;
pub mod record;
pub mod run;
pub mod scene;
pub mod solver;
pub mod stats;
