//! The committed records of a results directory, read back: what a job's `jobs/<id>/result.json` is
//! (missing, committed, corrupt) and the counts over a plan's jobs. Files are the truth: a job is done
//! when its result.json is there, parses and carries the plan's hash. Knows jobs by id and plans by
//! hash, so that export and campaign read records alike without the store knowing either.

use super::record::{self, JobStatus, RunRecord};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What a job's result.json under `dir` is, as every reader sees it.
pub enum Record {
    /// None there, or one committed under an earlier plan (a changed campaign): the job is to run.
    Missing,
    /// The record as read (`record::parse`), so that no reader reads it twice.
    Committed(Box<RunRecord>),
    /// A file that cannot be this job's result (truncated, garbage, another job's, a version or a
    /// field this build cannot read, an ok result without its metrics): the file, and why. The job is
    /// to run again.
    Corrupt(PathBuf, String),
}

/// Reads the record of the job `job_id`. A record must name the job's id, which is the digest of its
/// resolved scene and seed, so a copy of another job's result is refused.
pub fn record(dir: &Path, job_id: &str, plan_hash: &str) -> Record {
    let path = dir.join("jobs").join(job_id).join("result.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Record::Missing,
        Err(e) => return Record::Corrupt(path, format!("cannot be read ({e})")),
    };
    let record = match record::parse(&text) {
        Ok(r) => r,
        Err(why) => return Record::Corrupt(path, why),
    };
    if record.job_id != job_id {
        return Record::Corrupt(path, format!("is the record of job {}, not of {job_id}", record.job_id));
    }
    if record.plan_hash != plan_hash {
        return Record::Missing;
    }
    Record::Committed(Box::new(record))
}

/// A job's committed status under `dir`, if its result.json is a sound record of it under the plan.
pub fn committed(dir: &Path, job_id: &str, plan_hash: &str) -> Option<JobStatus> {
    match record(dir, job_id, plan_hash) {
        Record::Committed(r) => Some(r.status),
        Record::Missing | Record::Corrupt(..) => None,
    }
}

/// What the directory holds, counted from the result files alone.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Status {
    pub done: usize,
    pub failed: usize,
    /// The jobs to run: none committed yet, or a corrupt record.
    pub pending: usize,
    pub total: usize,
    /// The corrupt records among the pending, each "FILE: why" (`Record::Corrupt`).
    pub corrupt: Vec<String>,
}

/// Counts done, failed and pending jobs among `job_ids` of the plan `plan_hash` from the files under
/// `dir` (no lock needed): every shard's results, since they all live in the same job directories.
pub fn status_of_jobs<'a>(dir: &Path, plan_hash: &str, job_ids: impl IntoIterator<Item = &'a str>) -> Status {
    let mut s = Status::default();
    for job_id in job_ids {
        s.total += 1;
        match record(dir, job_id, plan_hash) {
            Record::Committed(r) if r.status == JobStatus::Ok => s.done += 1,
            Record::Committed(..) => s.failed += 1,
            Record::Missing => s.pending += 1,
            Record::Corrupt(path, why) => {
                s.pending += 1;
                s.corrupt.push(format!("{}: {why}", path.display()));
            }
        }
    }
    s
}
