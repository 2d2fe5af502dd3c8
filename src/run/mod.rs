//! Running jobs, one path for all: a job's scene, run and outcome (`job`: `simulate` runs a campaign
//! of one job through it), a campaign's jobs on the thread pool with their commits (`pool`), and
//! what a run needs around it: progress lines (`progress`), the campaign log (`log`), SIGINT/SIGTERM
//! (`interrupt`), the memory check before any work (`memory`) and ParaView frames (`frames`). One
//! `--threads` count is the budget: jobs and the loops inside a job share one rayon pool.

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
