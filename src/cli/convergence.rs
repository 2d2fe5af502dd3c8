//! `heterosph convergence DIR`: speed against error of a campaign that varies the particle spacing,
//! the time-step factor and the kernel of one scene, written into a Markdown file with a picture
//! (see export::convergence).

use super::Outcome;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory (e.g. results/convergence-paper).
    dir: PathBuf,
    /// The Markdown file to write the table into (between its markers; created if missing).
    #[arg(long, default_value = "docs/SPEED_VS_ERROR.md")]
    out: PathBuf,
    /// The picture (PNG), and how the Markdown file links it.
    #[arg(long, default_value = "docs/images/speed-vs-error.png")]
    picture: PathBuf,
    #[arg(long, default_value = "images/speed-vs-error.png")]
    picture_link: String,
}

pub fn run(args: Args) -> Result<Outcome> {
    crate::export::convergence::write_convergence(&args.dir, &args.out, &args.picture, &args.picture_link)?;
    eprintln!("wrote {} and {}", args.out.display(), args.picture.display());
    Ok(Outcome::Ok)
}
