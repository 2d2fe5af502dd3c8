//! The command line: one file per subcommand, and the exit codes of all of them (`EXIT_CODES`).

mod convergence;
mod export;
mod fields;
mod plan;
mod report;
mod resolution;
mod resume;
mod run_flags;
mod simulate;
mod slurm;
mod status;
mod submit;
mod validate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "heterosph",
    version,
    about = "Stochastic ensembles of SPH impact simulations on concrete",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scene and write result.json, history.csv and damage.png.
    Simulate(simulate::Args),
    /// Sample a scene's heterogeneity field and write its mass-factor maps.
    Fields(fields::Args),
    /// Print a campaign's expansion and job ids; runs nothing.
    Plan(plan::Args),
    /// Plan and run a campaign (jobs without a committed result).
    Submit(submit::Args),
    /// Continue an interrupted campaign from its results directory.
    Resume(resume::Args),
    /// Done / failed / pending counts of a results directory.
    Status(status::Args),
    /// Write the summary, statistics and histories of a results directory (Parquet, or CSV).
    Export(export::Args),
    /// Write (and with --submit, submit) Slurm batch scripts that run a campaign as a job array.
    Slurm(slurm::Args),
    /// Pictures and report.md of a results directory, in DIR/report/.
    Report(report::Args),
    /// Residual velocities of a campaign against a perforation experiment, into a Markdown file.
    Validate(validate::Args),
    /// Speed against error of a campaign that varies spacing, time step and kernel, into a Markdown file.
    Convergence(convergence::Args),
    /// A resolution study of a rod's perforation: V_r, the tunnelling force, the energy partition
    /// and the cost per spacing, and V_r extrapolated to zero spacing (into docs/VALIDATION.md)
    Resolution(resolution::Args),
}

/// Every command's exit codes, as `--help` prints them (README.md "Exit codes" quotes it).
pub const EXIT_CODES: &str = "\
Exit codes (every command):
  0  done: every run or job asked for finished and is committed
  1  finished, but a run failed (diverged, or past its deadline); its record says why
  2  error: bad input, an I/O error or a held lock; the message names the file
  3  incomplete: interrupted, or jobs still to run; `heterosph resume DIR` goes on
A campaign with jobs still to run and others failed is incomplete (3).";

/// What a command ended with (an error is exit code 2); see `EXIT_CODES`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Exit code 0.
    Ok,
    /// Exit code 1.
    Failed,
    /// Exit code 3.
    Incomplete,
}

impl Outcome {
    /// The outcome of a campaign's jobs: incomplete while any is to run, failed if any failed.
    pub fn of_jobs(failed: usize, pending: usize) -> Outcome {
        if pending > 0 {
            Outcome::Incomplete
        } else if failed > 0 {
            Outcome::Failed
        } else {
            Outcome::Ok
        }
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Fields(args) => fields::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Submit(args) => submit::run(args),
        Command::Resume(args) => resume::run(args),
        Command::Status(args) => status::run(args),
        Command::Export(args) => export::run(args),
        Command::Slurm(args) => slurm::run(args),
        Command::Report(args) => report::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Convergence(args) => convergence::run(args),
        Command::Resolution(args) => resolution::run(args),
    };
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Ok(Outcome::Incomplete) => ExitCode::from(3),
        Err(e) => {
            crate::run::log::line(&format!("error: {e:#}"));
            ExitCode::from(2)
        }
    }
}
