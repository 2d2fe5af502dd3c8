//! The integration tests, in one binary (each extra test binary would link everything again).

mod campaign;
mod cli;
mod concrete;
mod contact;
mod convergence;
mod determinism;
mod elastic;
mod heterogeneity;
mod kernel;
mod layout;
mod metrics;
mod neighbours;
mod patch;
mod record;
mod report;
mod sample;
mod scene_files;
mod separation;
mod shard;
mod slurm;
mod stability;
mod stats;
mod stop_rule;
mod support;
mod validate;
mod vtk;
