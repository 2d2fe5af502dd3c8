//! Output files: pictures of per-particle fields, the time-history table, the campaign tables
//! (CSV, Parquet), ParaView frames (`vtk`), the campaign report (`report`, drawn by `plot`) and the
//! generated sections of the validation and speed/accuracy documents (`validation`, `convergence`).
//! Does not compute physics.

pub mod convergence;
pub mod csv_text;
pub mod field_map;
pub mod history;
pub mod markdown;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod plot;
pub mod report;
pub mod report_stats;
pub mod resolution;
pub mod stats_table;
pub mod summary;
pub mod validation;
pub mod vtk;
