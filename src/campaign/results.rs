//! A campaign's results directory (its layout: README.md): the campaign copy, the plan, the manifest,
//! and one directory per job, written through the store (`crate::store`: atomic writes, the records)
//! under the locks that keep a second run of the same jobs out. What is committed is read from the
//! files alone (`store::records`).

use super::plan::{Job, Plan};
use super::shard::Shard;
use crate::store::atomic::{create_atomically, is_temporary, write_atomically, write_temporary};
use crate::store::record::JobStatus;
use crate::store::records::{self, Status};
use anyhow::{Context, Result, bail};
use std::fs::File;
use std::path::{Path, PathBuf};

/// A campaign's results directory, with the locks that keep a second `submit` or `resume` of the same
/// jobs out: a whole-plan run holds `campaign.lock` alone; a shard holds it shared, beside the other
/// shards, and `shard-I-of-N.lock` alone, so that shards never wait on each other (they write
/// disjoint job directories) while a whole-plan run and a shard refuse each other. Shards of
/// different N are not kept apart: they may run a job twice, which costs time but is safe, since a
/// job's result depends only on its key and every commit is atomic.
pub struct Store {
    pub dir: PathBuf,
    pub shard: Option<Shard>,
    _locks: Vec<File>,
}

impl Store {
    /// Opens (creating) the directory and takes the lock of the whole plan, or of `shard`; refuses if
    /// another process holds it.
    pub fn open(dir: &Path, shard: Option<Shard>) -> Result<Store> {
        std::fs::create_dir_all(dir.join("jobs")).with_context(|| format!("cannot create {}", dir.display()))?;
        let open = |name: String| {
            let path = dir.join(name);
            File::options()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map(|file| (file, path.clone()))
                .with_context(|| format!("cannot open {}", path.display()))
        };
        let (campaign, campaign_path) = open("campaign.lock".into())?;
        let Some(shard) = shard else {
            if campaign.try_lock().is_err() {
                bail!(
                    "{}: another submit or resume holds this campaign's lock, or a shard runs ({})",
                    dir.display(),
                    campaign_path.display()
                );
            }
            return Ok(Store { dir: dir.into(), shard: None, _locks: vec![campaign] });
        };
        if campaign.try_lock_shared().is_err() {
            bail!(
                "{}: a whole-campaign submit or resume holds this campaign's lock ({}); shard {shard} would run its jobs again",
                dir.display(),
                campaign_path.display()
            );
        }
        let (own, own_path) = open(shard.file_stem() + ".lock")?;
        if own.try_lock().is_err() {
            bail!(
                "{}: another submit or resume holds the lock of shard {shard} ({})",
                dir.display(),
                own_path.display()
            );
        }
        Ok(Store { dir: dir.into(), shard: Some(shard), _locks: vec![campaign, own] })
    }

    pub fn job_dir(&self, job: &Job) -> PathBuf {
        self.dir.join("jobs").join(&job.id)
    }

    /// Records the campaign and its plan. If the directory already has a plan, it must be the same
    /// plan; otherwise the campaign file changed and the error says how. Race-free: of several shards
    /// starting at once, one creates plan.json and the others compare against it.
    pub fn record_plan(&self, campaign_text: &str, plan: &Plan) -> Result<()> {
        record_plan(&self.dir, campaign_text, plan)
    }

    /// The committed status of a job, if its result.json is there, reads and belongs to this plan.
    pub fn committed(&self, job: &Job, plan_hash: &str) -> Option<JobStatus> {
        records::committed(&self.dir, &job.id, plan_hash)
    }

    /// The jobs this store runs: the whole plan, or the store's shard of it.
    pub fn jobs<'a>(&self, plan: &'a Plan) -> Vec<&'a Job> {
        self.shard.map_or_else(|| plan.jobs.iter().collect(), |s| s.jobs(plan))
    }

    /// The provenance file of this store's runs: manifest.json, or manifest-shard-I-of-N.json.
    pub fn manifest_path(&self) -> PathBuf {
        self.dir.join(self.shard.map_or("manifest.json".into(), |s| format!("manifest-{}.json", s.file_stem())))
    }

    /// Commits a job: its other files first, result.json last (the commit point). If a write fails,
    /// the files this call wrote go again, so that a job is committed whole or not at all.
    pub fn commit(&self, job: &Job, files: &[(&str, Vec<u8>)], result: &[u8]) -> Result<()> {
        let dir = self.job_dir(job);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let mut written = Vec::new();
        let all = files.iter().map(|(name, bytes)| (*name, bytes.as_slice())).chain([("result.json", result)]);
        for (name, bytes) in all {
            let path = dir.join(name);
            if let Err(e) = write_atomically(&path, bytes) {
                written.iter().for_each(|p: &PathBuf| drop(std::fs::remove_file(p)));
                return Err(e);
            }
            written.push(path);
        }
        Ok(())
    }

    /// Fails, naming the path and the cause, unless a file can be written in jobs/: checked before
    /// any job runs, so that an unwritable store runs none.
    pub fn check_writable(&self) -> Result<()> {
        // A temporary of its own: shards starting at once each probe their own file.
        write_temporary(&self.dir.join("jobs").join("write-check"), b"heterosph\n")
            .and_then(|probe| {
                probe.close().with_context(|| format!("cannot remove a temporary in {}", self.dir.display()))
            })
            .with_context(|| format!("{}: the results store is not writable", self.dir.display()))
    }

    /// Removes the temporary files an earlier run of this store's jobs left (killed while writing):
    /// this store holds their lock, so no other writer owns them.
    pub fn remove_stale_temporaries(&self, plan: &Plan) {
        for job in self.jobs(plan) {
            let Ok(entries) = std::fs::read_dir(self.job_dir(job)) else { continue };
            for entry in entries.flatten() {
                if entry.file_name().to_str().is_some_and(is_temporary) {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
    }

    /// Counts over this store's jobs (its shard's, when it has one).
    pub fn status(&self, plan: &Plan) -> Status {
        records::status_of_jobs(&self.dir, &plan.hash, self.jobs(plan).into_iter().map(|j| j.id.as_str()))
    }
}

/// The plan recorded in a results directory.
pub fn read_plan(dir: &Path) -> Result<Plan> {
    let path = dir.join("plan.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} does not parse", path.display()))
}

/// See [`Store::record_plan`]; needs no lock, so `slurm` records the plan before any shard runs.
pub fn record_plan(dir: &Path, campaign_text: &str, plan: &Plan) -> Result<()> {
    let plan_path = dir.join("plan.json");
    if create_atomically(&plan_path, serde_json::to_string_pretty(plan)?.as_bytes())? {
        return write_atomically(&dir.join("campaign.toml"), campaign_text.as_bytes());
    }
    let existing =
        std::fs::read_to_string(&plan_path).with_context(|| format!("cannot read {}", plan_path.display()))?;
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
            dir.display(),
            old["description"].as_str().unwrap_or("?"),
            plan.description,
            old_ids.difference(&new_ids).count(),
            new_ids.difference(&old_ids).count()
        );
    }
    Ok(())
}

/// Counts done, failed and pending jobs of `plan` from the files under `dir` (no lock needed): every
/// shard's results, since they all live in the same job directories.
pub fn status_of(dir: &Path, plan: &Plan) -> Status {
    records::status_of_jobs(dir, &plan.hash, plan.jobs.iter().map(|j| j.id.as_str()))
}
