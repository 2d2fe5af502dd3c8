//! Output files beside the solver's own: pictures of fields. (Parquet summaries arrive with the
//! campaign issue.) Does not compute physics.

pub mod damage_map;
