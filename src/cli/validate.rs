//! `heterosph validate DIR --experiment CSV`: the campaign's residual velocities against a
//! perforation experiment, written into a Markdown file with a picture (see export::validation).

use super::Outcome;
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The campaign's results directory; its jobs must vary projectile.speed_m_s.
    dir: PathBuf,
    /// The measured velocities: CSV with the header striking_velocity_m_s,residual_velocity_m_s.
    #[arg(long)]
    experiment: PathBuf,
    /// A finer campaign of the same scene (results directory), for the convergence table.
    #[arg(long)]
    convergence: Option<PathBuf>,
    /// The Markdown file to write the comparison into (between its markers; created if missing).
    #[arg(long, default_value = "docs/VALIDATION.md")]
    out: PathBuf,
    /// The picture (PNG), and how the Markdown file links it.
    #[arg(long, default_value = "docs/images/validation-hanchak1992.png")]
    picture: PathBuf,
    #[arg(long, default_value = "images/validation-hanchak1992.png")]
    picture_link: String,
}

pub fn run(args: Args) -> Result<Outcome> {
    crate::export::validation::write_validation(
        &args.dir,
        args.convergence.as_deref(),
        &args.experiment,
        &args.out,
        &args.picture,
        &args.picture_link,
    )?;
    eprintln!("wrote {} and {}", args.out.display(), args.picture.display());
    Ok(Outcome::Ok)
}
