//! Output files: pictures of per-particle fields and the time-history table. (Parquet summaries
//! arrive with the campaign aggregation.) Does not compute physics.

pub mod field_map;
pub mod history;
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod summary;
pub mod vtk;
