//! `opspace study SPEC.toml --out DIR`: a design study from a spec file — run by the
//! Python package's `opspace.study` (its tables are Arrow and its files Parquet), with
//! the first Python found that has it: `OPSPACE_PYTHON`, the Python beside the
//! executable, the active virtual environment's, a `.venv` above the executable,
//! `python3` (never one relative to the working directory).

use std::path::PathBuf;

use crate::error::{CliError, CliResult};

/// Arguments of `study`.
#[derive(clap::Args)]
pub struct Args {
    /// The study's TOML spec (robot, frame, split, samples, seed, [grid], [directions];
    /// see `examples/studies/nine_dof.toml`).
    pub spec: PathBuf,
    /// Directory for `study.parquet`, `summary.json` and the plots.
    #[arg(long, default_value = "study-output")]
    pub out: PathBuf,
}

/// Runs `study`.
pub fn run(args: Args) -> CliResult {
    if !args.spec.is_file() {
        return Err(CliError::Usage(format!(
            "the spec '{}' is not a file",
            args.spec.display()
        )));
    }
    let Some(py) = crate::plots::python_with("opspace.study, pyarrow") else {
        return Err(CliError::Usage(
            "opspace study needs the Python package with its study extra (pip install 'opspace[study]'), or OPSPACE_PYTHON pointing to a Python that has it".into(),
        ));
    };
    let mut cmd = crate::plots::python_command(&py);
    cmd.arg("-c")
        .arg(crate::plots::run_module("opspace.study"))
        .arg(&args.spec)
        .arg("--out")
        .arg(&args.out)
        .env("RAY_USAGE_STATS_ENABLED", "0")
        .env("MPLBACKEND", "Agg");
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        cmd.arg("--progress");
    }
    let status = cmd
        .status()
        .map_err(CliError::io(format!("cannot run {py}")))?;
    if status.success() {
        Ok(())
    } else if status.code() == Some(141) {
        // The study's output pipe closed early: end as quietly as the other commands.
        Err(CliError::Io {
            what: "the output".into(),
            source: std::io::ErrorKind::BrokenPipe.into(),
        })
    } else {
        // The study printed its own one-line error.
        Err(CliError::Study(status.code().unwrap_or(1)))
    }
}
