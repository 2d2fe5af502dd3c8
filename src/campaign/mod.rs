//! Campaigns: the campaign file (`spec`), its declared analysis (`analysis`) and its drawn parameter points (`sample`), its expansion into
//! jobs with stable ids (`plan`), the slices of a plan that shards run (`shard`), and the results
//! directory that makes finished jobs durable and resumable (`store`). Does not run physics.

pub mod analysis;
pub mod plan;
pub mod sample;
pub mod shard;
pub mod spec;
pub mod store;

pub use plan::{Job, Plan};
pub use shard::Shard;
pub use spec::{Campaign, CampaignError};
