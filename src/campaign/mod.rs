//! Campaigns: the campaign file (`spec`), its expansion into jobs with stable ids (`plan`), and the
//! results directory that makes finished jobs durable and resumable (`store`). Does not run physics.

pub mod plan;
pub mod spec;
pub mod store;

pub use plan::{Job, Plan};
pub use spec::{Campaign, CampaignError};
