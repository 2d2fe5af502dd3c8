//! The results directory of a campaign (its layout: README.md): the campaign copy, the plan, the
//! manifest, and one directory per job whose `result.json` is the commit point. Files are the truth:
//! a job is done when its result.json is there, parses and carries the plan's hash. Every write is
//! atomic and durable (temporary file in the same directory, fsync, rename, fsync of the directory).

use super::plan::{Job, Plan};
use super::shard::Shard;
pub use crate::record::JobStatus;
use crate::record::RunRecord;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// Writes a temporary file beside `path`, syncs it and renames it over `path`, so that a reader
/// sees the old file or the whole new one, never a part. The temporary's name is random, so
/// concurrent writers (shards on a shared filesystem) never share one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically_with(path, |tmp| {
        std::fs::write(tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))
    })
}

/// Writes `path` through `write` on a temporary file beside it, then renames it into place; the
/// temporary is removed if anything fails (a full disk leaves nothing behind). Durable once it
/// returns: the file's bytes are synced before the rename (whoever wrote them: polars, the PNG
/// encoder), and the directory after it, so that a crash or a power cut cannot leave the new name
/// pointing at an empty file, or lose a committed job.
pub fn write_atomically_with(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = temporary(path)?;
    write(tmp.path())?;
    // fsync syncs the file, whichever handle wrote it.
    tmp.as_file().sync_all().with_context(|| format!("cannot sync {}", tmp.path().display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot rename a temporary to {}", path.display()))?;
    sync_directory_of(path)
}

/// Syncs the directory that holds `path`, so that a rename or a link into it survives a crash.
fn sync_directory_of(path: &Path) -> Result<()> {
    File::open(directory_of(path))
        .and_then(|d| d.sync_all())
        .with_context(|| format!("cannot sync the directory {}", directory_of(path).display()))
}

fn directory_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `path` only if it does not exist yet, atomically and race-free: the whole file is written
/// under a temporary name and moved into place without replacing, which fails if another writer got
/// there first. Returns whether this call created it.
pub fn create_atomically(path: &Path, bytes: &[u8]) -> Result<bool> {
    let tmp = write_temporary(path, bytes)?;
    match tmp.persist_noclobber(path) {
        Ok(_) => sync_directory_of(path).map(|()| true),
        Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e.error).with_context(|| format!("cannot move a temporary to {}", path.display())),
    }
}

/// A new, empty temporary file beside `path`, hidden, `.NAME.RANDOM.tmp.EXT` (keeping the extension
/// for writers that choose the format by it: PNG); removed when dropped unless persisted. Its mode
/// is that of a file the user creates (0666 less the umask), not tempfile's private 0600: results
/// on a shared filesystem stay readable by the group.
fn temporary(path: &Path) -> Result<NamedTempFile> {
    use std::os::unix::fs::PermissionsExt;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let ext = path.extension().and_then(|e| e.to_str()).map_or(String::new(), |e| format!(".{e}"));
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(&format!(".tmp{ext}"))
        .permissions(std::fs::Permissions::from_mode(0o666))
        .tempfile_in(directory_of(path))
        .with_context(|| format!("cannot create a temporary file beside {}", path.display()))
}

/// Whether a file name is one of `temporary`'s.
fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp")
}

/// A synced temporary file beside `path` holding `bytes`; none is left if the write fails.
fn write_temporary(path: &Path, bytes: &[u8]) -> Result<NamedTempFile> {
    let mut tmp = temporary(path)?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", tmp.path().display()))?;
    Ok(tmp)
}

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
        committed(&self.dir, job, plan_hash)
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
        status_of_jobs(&self.dir, &plan.hash, self.jobs(plan))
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

/// Reads the record of `job`. A record must name the job's id, which is the digest of its resolved
/// scene and seed, so a copy of another job's result is refused.
pub fn record(dir: &Path, job: &Job, plan_hash: &str) -> Record {
    let path = dir.join("jobs").join(&job.id).join("result.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Record::Missing,
        Err(e) => return Record::Corrupt(path, format!("cannot be read ({e})")),
    };
    let record = match crate::record::parse(&text) {
        Ok(r) => r,
        Err(why) => return Record::Corrupt(path, why),
    };
    if record.job_id != job.id {
        return Record::Corrupt(path, format!("is the record of job {}, not of {}", record.job_id, job.id));
    }
    if record.plan_hash != plan_hash {
        return Record::Missing;
    }
    Record::Committed(Box::new(record))
}

/// A job's committed status under `dir`, if its result.json is a sound record of it under the plan.
pub fn committed(dir: &Path, job: &Job, plan_hash: &str) -> Option<JobStatus> {
    match record(dir, job, plan_hash) {
        Record::Committed(r) => Some(r.status),
        Record::Missing | Record::Corrupt(..) => None,
    }
}

/// Counts done, failed and pending jobs of `plan` from the files under `dir` (no lock needed): every
/// shard's results, since they all live in the same job directories.
pub fn status_of(dir: &Path, plan: &Plan) -> Status {
    status_of_jobs(dir, &plan.hash, plan.jobs.iter())
}

/// Counts over some of a plan's jobs (one shard's).
pub fn status_of_jobs<'a>(dir: &Path, plan_hash: &str, jobs: impl IntoIterator<Item = &'a Job>) -> Status {
    let mut s = Status::default();
    for job in jobs {
        s.total += 1;
        match record(dir, job, plan_hash) {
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
