//! The `meshlam` command line. Each subcommand's arguments and logic live in
//! `netbridge::cli::<name>`; this file only dispatches and turns errors into exit codes.

use clap::{Parser, Subcommand};
use netbridge::cli::{self, CliError};
use std::process::ExitCode;

/// Geometry engine for feed-forward animatable mesh head avatars.
#[derive(Parser)]
#[command(name = "meshlam", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    // Subcommands: one line each, in alphabetical order.
    /// Times one operation in-process and prints JSON.
    Bench(cli::bench::BenchArgs),
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        // Dispatch: one line each, in the same order as above.
        Command::Bench(args) => cli::bench::run(args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("meshlam: error: {e}");
            ExitCode::FAILURE
        }
    }
}
