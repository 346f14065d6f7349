//! PNG plots of the CSV time series, drawn by the Python package's own plotting module
//! (`python/opspace/plot.py`, whose `main` renders a directory of CSV files). Its source
//! is compiled into the binary and run with the first Python that has numpy and
//! matplotlib, so the plots need neither the compiled extension nor an installed
//! package.

use std::path::Path;
use std::process::{Command, Stdio};

const PLOT_MODULE: &str = include_str!("../assets/plot.py");

/// Renders a PNG next to every CSV in `dir` with the first Python found of
/// `OPSPACE_PYTHON`, `.venv/bin/python`, `python3`; returns a sentence saying which one,
/// or why the plots were skipped.
pub fn render(dir: &Path) -> String {
    let candidates: Vec<String> = std::env::var("OPSPACE_PYTHON")
        .into_iter()
        .chain([".venv/bin/python".to_string(), "python3".to_string()])
        .collect();
    for py in candidates {
        let ok = Command::new(&py)
            .args(["-c", PLOT_MODULE])
            .arg(dir)
            .env("MPLBACKEND", "Agg")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if ok {
            return format!("PNG plots written next to the CSV files (with {py})");
        }
    }
    "PNG plots skipped: no Python with numpy and matplotlib found (pip install 'opspace[plot]', or set OPSPACE_PYTHON)".into()
}
