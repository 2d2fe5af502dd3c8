//! `heterosph report DIR`: the campaign's pictures and report.md in DIR/report/, from the committed
//! result files.

use super::Outcome;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory.
    dir: PathBuf,
}

pub fn run(args: Args) -> Result<Outcome> {
    let pictures = crate::export::report::write_report(&args.dir)?;
    let out = args.dir.join("report");
    for p in &pictures {
        eprintln!("wrote {}", out.join(&p.file).display());
    }
    eprintln!("wrote {}", out.join("report.md").display());
    Ok(Outcome::Ok)
}
