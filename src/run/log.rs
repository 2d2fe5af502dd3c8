//! A campaign's log lines: to stderr while anyone reads it, and to the campaign's log file
//! (`DIR/campaign.log`) whatever happens to stderr. A closed stderr (`submit ... 2>&1 | head -1`) is a
//! terminal that went away: the line is lost there and the campaign goes on, where `eprintln!` would
//! panic and lose the running job.

use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

/// The log file of the campaign being run, once `to_file` opened it.
static FILE: Mutex<Option<std::fs::File>> = Mutex::new(None);

/// Appends the lines from now on to `path` too.
pub fn to_file(path: &Path) -> std::io::Result<()> {
    let file = std::fs::OpenOptions::new().create(true).append(true).open(path)?;
    *FILE.lock().unwrap_or_else(|p| p.into_inner()) = Some(file);
    Ok(())
}

/// Writes one line to the log file, if one is open, and to stderr, if anyone reads it (no error
/// of either stops the caller: the record of a job is its committed result, not its line).
pub fn line(text: &str) {
    line_to_file(text);
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// Writes one line to the log file only (where stderr shows it otherwise: the progress bar's own).
pub fn line_to_file(text: &str) {
    if let Some(file) = FILE.lock().unwrap_or_else(|p| p.into_inner()).as_mut() {
        let _ = writeln!(file, "{text}");
    }
}
