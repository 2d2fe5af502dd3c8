//! The command line: one file per subcommand. Exit codes: 0 all ok, 1 a run failed (its result is
//! still written), 2 bad input or an I/O error.

mod convergence;
mod export;
mod fields;
mod plan;
mod report;
mod resume;
mod simulate;
mod slurm;
mod status;
mod submit;
mod validate;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "heterosph", version, about = "Stochastic ensembles of SPH impact simulations on concrete")]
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
    /// Write summary.csv and stats.csv of a results directory.
    Export(export::Args),
    /// Write (and with --submit, submit) Slurm batch scripts that run a campaign as a job array.
    Slurm(slurm::Args),
    /// Pictures and report.md of a results directory, in DIR/report/.
    Report(report::Args),
    /// Residual velocities of a campaign against a perforation experiment, into a Markdown file.
    Validate(validate::Args),
    /// Speed against error of a campaign that varies spacing, time step and kernel, into a Markdown file.
    Convergence(convergence::Args),
}

/// What a command ended with.
pub enum Outcome {
    Ok,
    Failed,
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
    };
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Err(e) => {
            crate::run::log::line(&format!("error: {e:#}"));
            ExitCode::from(2)
        }
    }
}
