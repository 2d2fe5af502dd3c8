//! The command line: one file per subcommand. Exit codes: 0 all ok, 1 a run failed (its result is
//! still written), 2 bad input or an I/O error.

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
    /// Run one scene and write result.json and history.csv.
    Simulate(simulate::Args),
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
