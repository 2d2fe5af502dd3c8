//! A deterministic slice of a plan: shard I of N holds the jobs whose plan index is `I mod N`, so N
//! shards run every job exactly once whatever the scheduler does with them (Slurm array task I runs
//! shard I). The slice depends only on the plan, never on timing or on the other shards.

use super::plan::{Job, Plan};
use std::fmt;
use std::str::FromStr;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Shard `index` of `count`, or why not.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("the shard count N must be at least 1".into());
        }
        if index >= count {
            return Err(format!("the shard index {index} is not below the shard count {count}"));
        }
        Ok(Shard { index, count })
    }

    pub fn contains(&self, job: &Job) -> bool {
        job.index % self.count == self.index
    }

    /// The shard's jobs, in plan order.
    pub fn jobs<'a>(&self, plan: &'a Plan) -> Vec<&'a Job> {
        plan.jobs.iter().filter(|j| self.contains(j)).collect()
    }

    /// The name part of this shard's own files (lock, manifest): `shard-I-of-N`.
    pub fn file_stem(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `I/N`, as `--shard` takes it; the message says what was expected (clap names the flag).
impl FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Shard, String> {
        let expected = "expected I/N with whole numbers 0 <= I < N, e.g. 0/4";
        let (i, n) = text.split_once('/').ok_or_else(|| format!("no '/' in {text:?}: {expected}"))?;
        let number = |part: &str, what: &str| {
            part.parse::<usize>().map_err(|_| format!("{what} {part:?} is not a whole number: {expected}"))
        };
        Shard::new(number(i, "the shard index I")?, number(n, "the shard count N")?)
            .map_err(|e| format!("{e}: {expected}"))
    }
}
