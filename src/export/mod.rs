//! Output files: pictures of per-particle fields, the time-history table, the campaign tables
//! (CSV, Parquet), ParaView frames (`vtk`) and the campaign report (`report`, drawn by `plot`).
//! Does not compute physics.

pub mod field_map;
pub mod history;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod plot;
pub mod report;
pub mod summary;
pub mod validation;
pub mod vtk;
