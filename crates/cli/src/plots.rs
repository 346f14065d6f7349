//! PNG plots of the CSV time series, drawn by the Python package's own plotting module
//! (`python/opspace/plot.py`, whose `main` renders a directory of CSV files). Its source
//! is compiled into the binary and run with the first Python that has numpy and
//! matplotlib, so the plots need neither the compiled extension nor an installed
//! package. The same search finds the Python of the commands that run the package
//! (`study`, `--rerun`).

use std::path::Path;
use std::process::{Command, Stdio};

const PLOT_MODULE: &str = include_str!("../assets/plot.py");

/// The Pythons tried, in order: `OPSPACE_PYTHON`, `.venv/bin/python`, `python3`.
fn candidates() -> impl Iterator<Item = String> {
    std::env::var("OPSPACE_PYTHON")
        .into_iter()
        .chain([".venv/bin/python".to_string(), "python3".to_string()])
}

/// The first Python of [`candidates`] that runs `python -c CODE ARGS…` successfully.
fn first_python(code: &str, args: &[&std::ffi::OsStr], env: &[(&str, &str)]) -> Option<String> {
    candidates().find(|py| {
        Command::new(py)
            .arg("-c")
            .arg(code)
            .args(args)
            .envs(env.iter().copied())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false)
    })
}

/// The first Python that can import `modules` (a comma-separated list), for the
/// commands that run the Python package (`study`, `--rerun`).
pub fn python_with(modules: &str) -> Option<String> {
    first_python(&format!("import {modules}"), &[], &[])
}

/// Renders a PNG next to every CSV in `dir` with the first Python found of
/// `OPSPACE_PYTHON`, `.venv/bin/python`, `python3`; returns a sentence saying which one,
/// or why the plots were skipped.
pub fn render(dir: &Path) -> String {
    match first_python(PLOT_MODULE, &[dir.as_os_str()], &[("MPLBACKEND", "Agg")]) {
        Some(py) => format!("PNG plots written next to the CSV files (with {py})"),
        None => "PNG plots skipped: no Python with numpy and matplotlib found (pip install 'opspace[plot]', or set OPSPACE_PYTHON)".into(),
    }
}
