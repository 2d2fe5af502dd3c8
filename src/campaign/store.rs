//! The results directory of a campaign (DESIGN.md "Results layout"): the campaign copy, the plan, the
//! manifest, and one directory per job whose `result.json` is the commit point. Files are the truth:
//! a job is done when its result.json is there, parses and carries the plan's hash. Every write is
//! atomic (temporary file in the same directory, fsync, rename).

use super::plan::{Job, Plan};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes a temporary file beside `path`, syncs it and renames it over `path`, so that a reader
/// sees the old file or the whole new one, never a part.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("{}.tmp", path.extension().and_then(|e| e.to_str()).unwrap_or("")));
    let mut file = File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    file.write_all(bytes).and_then(|_| file.sync_all()).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
}

/// How a job ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Ok,
    Failed,
}

/// The part of a job's result.json that status and resume read.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CommitHeader {
    pub job_id: String,
    pub plan_hash: String,
    pub index: usize,
    pub status: JobStatus,
    pub reason: Option<String>,
}

/// A campaign's results directory, with the lock that keeps a second `submit` or `resume` out.
pub struct Store {
    pub dir: PathBuf,
    _lock: File,
}

/// What the directory holds, counted from the result files alone.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Status {
    pub done: usize,
    pub failed: usize,
    pub pending: usize,
    pub total: usize,
}

impl Store {
    /// Opens (creating) the directory and takes its lock; refuses if another process holds it.
    pub fn open(dir: &Path) -> Result<Store> {
        std::fs::create_dir_all(dir.join("jobs")).with_context(|| format!("cannot create {}", dir.display()))?;
        let lock_path = dir.join("campaign.lock");
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .with_context(|| format!("cannot open {}", lock_path.display()))?;
        if lock.try_lock().is_err() {
            bail!("{}: another submit or resume holds this campaign's lock ({})", dir.display(), lock_path.display());
        }
        Ok(Store { dir: dir.into(), _lock: lock })
    }

    pub fn job_dir(&self, job: &Job) -> PathBuf {
        self.dir.join("jobs").join(&job.id)
    }

    /// Records the campaign and its plan. If the directory already has a plan, it must be the same
    /// plan; otherwise the campaign file changed and the error says how.
    pub fn record_plan(&self, campaign_text: &str, plan: &Plan) -> Result<()> {
        let plan_path = self.dir.join("plan.json");
        if let Ok(existing) = std::fs::read_to_string(&plan_path) {
            let old: serde_json::Value =
                serde_json::from_str(&existing).with_context(|| format!("{} does not parse", plan_path.display()))?;
            let old_hash = old["hash"].as_str().unwrap_or("");
            if old_hash != plan.hash {
                let old_ids: std::collections::BTreeSet<&str> =
                    old["jobs"].as_array().into_iter().flatten().filter_map(|j| j["id"].as_str()).collect();
                let new_ids: std::collections::BTreeSet<&str> = plan.jobs.iter().map(|j| j.id.as_str()).collect();
                bail!(
                    "{}: the campaign changed since its plan was written ({}; now {}): {} jobs dropped, {} added. \
                     Use a new output directory, or restore the campaign file",
                    self.dir.display(),
                    old["description"].as_str().unwrap_or("?"),
                    plan.description,
                    old_ids.difference(&new_ids).count(),
                    new_ids.difference(&old_ids).count()
                );
            }
            return Ok(());
        }
        write_atomically(&self.dir.join("campaign.toml"), campaign_text.as_bytes())?;
        write_atomically(&plan_path, serde_json::to_string_pretty(plan)?.as_bytes())
    }

    /// The committed header of a job, if its result.json is there, parses and belongs to this plan.
    pub fn committed(&self, job: &Job, plan_hash: &str) -> Option<CommitHeader> {
        let text = std::fs::read_to_string(self.job_dir(job).join("result.json")).ok()?;
        let header: CommitHeader = serde_json::from_str(&text).ok()?;
        (header.plan_hash == plan_hash && header.job_id == job.id).then_some(header)
    }

    /// Commits a job: its other files first, result.json last (the commit point).
    pub fn commit(&self, job: &Job, files: &[(&str, Vec<u8>)], result: &[u8]) -> Result<()> {
        let dir = self.job_dir(job);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, bytes) in files {
            write_atomically(&dir.join(name), bytes)?;
        }
        write_atomically(&dir.join("result.json"), result)
    }

    pub fn status(&self, plan: &Plan) -> Status {
        status_of(&self.dir, plan)
    }
}

/// The plan recorded in a results directory.
pub fn read_plan(dir: &Path) -> Result<Plan> {
    let path = dir.join("plan.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} does not parse", path.display()))
}

/// Counts done, failed and pending jobs of `plan` from the files under `dir` (no lock needed).
pub fn status_of(dir: &Path, plan: &Plan) -> Status {
    let mut s = Status { total: plan.jobs.len(), ..Status::default() };
    for job in &plan.jobs {
        let header = std::fs::read_to_string(dir.join("jobs").join(&job.id).join("result.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<CommitHeader>(&t).ok())
            .filter(|h| h.plan_hash == plan.hash && h.job_id == job.id);
        match header.map(|h| h.status) {
            Some(JobStatus::Ok) => s.done += 1,
            Some(JobStatus::Failed) => s.failed += 1,
            None => s.pending += 1,
        }
    }
    s
}
