//! The store: the files of a results directory, below campaign and export. Atomic, durable writes
//! (`atomic`), the one record of a run, result.json (`record`), and the committed records read back
//! by job id and plan hash (`records`). Imports no campaign, run, export or cli: a job is its id, a
//! plan its hash, so that every layer above reads and writes the same files one way.

pub mod atomic;
pub mod record;
pub mod records;
