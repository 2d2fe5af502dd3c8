//! The flags of a command that runs jobs (`simulate`, `submit`, `resume`), one set for all, and the
//! value parsers that check them: clap refuses a bad value (exit 2) before anything touches the disk.

/// How jobs run: threads, the wall-clock limit of a job, the memory a job may use.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct RunFlags {
    /// Worker threads, shared by the jobs and the loops inside them (default: all cores).
    #[arg(long, value_name = "N", value_parser = at_least_one)]
    pub threads: Option<usize>,
    /// Wall-clock limit of a job (s): a job past it fails with that reason.
    #[arg(long, value_name = "S", value_parser = positive_seconds)]
    pub job_deadline_s: Option<f64>,
    /// The memory a job may use (16G, 512M, bytes; default the machine's, or its Slurm allocation's):
    /// a job estimated above it is refused before any runs.
    #[arg(long, value_name = "SIZE", value_parser = crate::run::memory::parse_size)]
    pub memory: Option<u64>,
}

/// A count of at least 1.
pub fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("{text:?} is not a whole number (expected 1 or more)")),
    }
}

/// A positive, finite number of seconds.
pub fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        Ok(_) => Err("must be a positive number of seconds".into()),
        Err(_) => Err(format!("{text:?} is not a number (expected seconds, e.g. 3600)")),
    }
}
