//! The thread budget: one `--threads` count that the work of a command runs under; jobs and the
//! loops inside a job share the same rayon pool (`pool` runs a campaign's jobs on it). Does not know
//! about file formats.

pub mod frames;
pub mod interrupt;
pub mod job;
pub mod log;
pub mod memory;
pub mod pool;
pub mod progress;

/// Runs `work` on a rayon pool of `threads` workers (all cores when `None`).
pub fn with_threads<R: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> R + Send,
) -> Result<R, rayon::ThreadPoolBuildError> {
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    Ok(pool.install(work))
}
