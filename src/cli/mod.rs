//! The command line: one file per subcommand. Exit codes: 0 all ok, 1 a run failed (its result is
//! still written), 2 bad input or an I/O error.

mod fields;
mod simulate;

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
    };
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
