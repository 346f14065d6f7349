//! `opspace`: the command line of the opspace library.
//!
//! One module per sub-command under `commands/` (`inspect`, `inertia`, `simulate`,
//! `demo`, `study`), each with its clap `Args` and a `run(args) -> CliResult`; `error` holds the
//! one error type and its exit codes, `output` the checked writes to stdout and files,
//! `progress` the terminal progress bar, `plots` the PNG rendering, `robots` the loading
//! and the bundled URDFs (any URDF or MJCF file given).
//!
//! Exit codes: 0 success; 1 a model, URDF, analysis or file error (one line on stderr
//! naming the element); 2 a usage error; 141 when the output pipe is closed early.

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod commands;
mod error;
mod output;
mod plots;
mod progress;
mod rerun;
mod robots;

#[derive(Parser)]
#[command(
    name = "opspace",
    version,
    about = "Rigid-body dynamics, operational-space inertia and the macro/mini analysis of Khatib's reduced effective inertia paper"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The kinematic tree of a URDF or MJCF file: joints, limits, frames, masses and every
    /// problem found.
    Inspect(commands::inspect::Args),
    /// The macro/mini analysis (paper §3) at one or many configurations.
    Inertia(commands::inertia::Args),
    /// Run a testbed scenario in rapier: write its time series as CSV, print its summary.
    Simulate(commands::simulate::Args),
    /// The paper's claims on the bundled robots, each with the number that shows it.
    Demo(commands::demo::Args),
    /// A design study from a TOML spec: Parquet table, summary JSON and plots.
    Study(commands::study::Args),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Inspect(a) => commands::inspect::run(a),
        Command::Inertia(a) => commands::inertia::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Demo(a) => commands::demo::run(a),
        Command::Study(a) => commands::study::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if !e.is_broken_pipe() {
                // Not eprintln!: a closed standard error must not turn into a panic.
                let _ = writeln!(std::io::stderr(), "opspace: error: {e}");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
