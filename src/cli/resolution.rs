//! `heterosph resolution DIR`: a resolution study of a rod's perforation, written into a Markdown
//! file with a picture (see export::resolution).

use super::Outcome;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory (e.g. results/hanchak1992-quarter-resolution).
    dir: PathBuf,
    /// The Markdown file to write the table into (between its markers; created if missing).
    #[arg(long, default_value = "docs/VALIDATION.md")]
    out: PathBuf,
    /// The picture (PNG), and how the Markdown file links it.
    #[arg(long, default_value = "docs/images/hanchak-resolution.png")]
    picture: PathBuf,
    #[arg(long, default_value = "images/hanchak-resolution.png")]
    picture_link: String,
}

pub fn run(args: Args) -> Result<Outcome> {
    crate::export::resolution::write_resolution(&args.dir, &args.out, &args.picture, &args.picture_link)?;
    eprintln!("wrote {} and {}", args.out.display(), args.picture.display());
    Ok(Outcome::Ok)
}
