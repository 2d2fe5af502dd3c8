//! heterosph: stochastic ensembles of total-Lagrangian SPH impact simulations on heterogeneous
//! concrete (after Hušek et al., AiMT 2018).
//!
//! Data flow (docs: `../shared/docs/DESIGN.md`); the modules marked *later* arrive with their issues:
//!
//! ```text
//! scene file (TOML) -> scene::Scene::load     parse, validate once          [errors name file, key, expected]
//!                   -> Scene::setup           lattice, weights, boundary sets
//!                   -> solver::Simulation     TLSPH time loop -> RunSummary (history, energy, timings)
//!                   -> cli::simulate          result.json, history.csv (atomic writes)
//! later: campaign (plan, store, resume), heterogeneity (mass fields), metrics, stats, export (polars)
//! ```
//!
//! `run` holds the thread budget: one rayon pool per command, shared by the loops inside a run.

pub mod cli;
pub mod run;
pub mod scene;
pub mod solver;
