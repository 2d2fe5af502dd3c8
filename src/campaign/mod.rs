//! Campaigns: the campaign file (`spec`), its declared analysis (`analysis`) and its drawn parameter points (`sample`), its expansion into
//! jobs with stable ids (`plan`), the slices of a plan that shards run (`shard`), and the results
//! directory of a plan, with the locks of its shards, written and read through `crate::store`
//! (`results`). Does not run physics.

pub mod analysis;
pub mod plan;
pub mod results;
pub mod sample;
pub mod shard;
pub mod spec;

pub use plan::{Job, Plan};
pub use shard::Shard;
pub use spec::{Campaign, CampaignError};
