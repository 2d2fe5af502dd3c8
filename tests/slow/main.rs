//! The slow tier of the integration tests: whole runs of tens of seconds to minutes each (the Hertz
//! contact alone about 200 s on 2 cores). Built and run only with the feature `slow-tests`:
//! `cargo test --release --features slow-tests` runs both tiers, as `.ci/run` does; the fast tier,
//! `cargo test --release`, is tests/it.

// Shared with the fast tier, which uses the rest of it.
#[allow(dead_code)]
#[path = "../it/support.rs"]
mod support;

mod campaign;
mod compression;
mod contact;
mod convergence;
mod metrics;
mod symmetry;
