//! Output files beside the solver's own: pictures of per-particle fields. (Parquet summaries arrive
//! with the campaign issue.) Does not compute physics.

pub mod field_map;
