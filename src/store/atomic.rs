//! Atomic, durable file writes: a reader sees the old file or the whole new one, never a part, and a
//! written file survives a crash (temporary file in the same directory, fsync, rename, fsync of the
//! directory). Every file of a results directory, and every table, picture and report, goes through
//! here.

use anyhow::{Context, Result};
use std::fs::File;
use std::io::Write;
use std::path::Path;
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
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp")
}

/// A synced temporary file beside `path` holding `bytes`; none is left if the write fails.
pub fn write_temporary(path: &Path, bytes: &[u8]) -> Result<NamedTempFile> {
    let mut tmp = temporary(path)?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .with_context(|| format!("cannot write {}", tmp.path().display()))?;
    Ok(tmp)
}
