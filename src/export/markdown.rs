//! Generated sections of hand-written Markdown files: a section lives between a begin and an end
//! marker, and a rerun replaces only it, so the discussion around it survives.

use crate::store::atomic::write_atomically;
use anyhow::{Context, Result, bail};
use std::path::Path;

/// Writes `section` (which starts with `begin` and ends with `end`) into `markdown` in place of the
/// text between the markers, or appends it where the file has neither (creating the file).
pub fn write_section(markdown: &Path, begin: &str, end: &str, section: &str) -> Result<()> {
    let old = match std::fs::read_to_string(markdown) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", markdown.display())),
    };
    let text = match (old.find(begin), old.find(end)) {
        (Some(b), Some(e)) if e > b => format!("{}{section}{}", &old[..b], &old[e + end.len()..]),
        (None, None) => format!("{old}{}{section}\n", if old.is_empty() { "" } else { "\n" }),
        _ => bail!("{}: the markers {begin:?} and {end:?} must both be there, in this order", markdown.display()),
    };
    write_atomically(markdown, text.as_bytes())
}
