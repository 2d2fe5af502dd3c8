//! heterosph: stochastic ensembles of total-Lagrangian SPH impact simulations on heterogeneous
//! concrete (after Hušek et al., AiMT 2018).
//!
//! Data flow (the commands and the results layout: README.md; the model: docs/MODEL.md):
//!
//! ```text
//! campaign file -> campaign::Campaign       grid, zip and [sample] points, replicates  (spec, sample)
//!               -> campaign::Plan           jobs with stable ids and seeds              (plan, shard)
//! scene file    -> scene::Scene             parse, validate once   [errors name file, key, expected]
//!               -> Scene::setup             lattice and packing, heterogeneity field (heterogeneity),
//!                                           masses or strengths, boundary sets, projectile
//!               -> solver::Simulation       TLSPH time loop -> RunSummary (history, energy, timings)
//!               -> metrics::evaluate        residual velocity, damage, cracks, symmetry
//!               -> run::job                 one job's run, the one path of simulate and campaigns
//!               -> run::pool                the jobs on one rayon pool, each isolated; every finished
//!                                           job's store::record::RunRecord committed to the
//!                                           campaign's results (result.json, atomic, versioned)
//!               -> export, stats            summary, stats and histories (CSV, Parquet), the report,
//!                                           ParaView frames, the validation and convergence sections
//! ```
//!
//! `cli` has one file per command (`simulate` runs one scene as a campaign of one job). `run` holds the
//! thread budget: one rayon pool per command, shared by the jobs and the loops inside a job.

pub mod campaign;
pub mod cli;
pub mod export;
pub mod heterogeneity;
pub mod lattice;
pub mod metrics;
pub mod nan;
pub mod run;
pub mod scene;
pub mod solver;
pub mod stats;
pub mod store;
