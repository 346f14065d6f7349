//! `--rerun FILE.rrd` of `demo` and `simulate`: a Rerun recording of the robot, its
//! inertia ellipsoids at the tool and the runs just written as CSV — made by the Python
//! package's `opspace.viz` (the Rerun SDK), with the first Python found that has it:
//! `OPSPACE_PYTHON`, the Python beside the executable, the active virtual environment's,
//! a `.venv` above the executable, `python3` (never one relative to the working
//! directory).

use std::path::Path;

use crate::error::{CliError, CliResult};

/// Writes `file`: the robot of `robot` (a URDF or an MJCF file: `opspace.viz` reads it
/// by its root element, with its visual shapes) at mid-range, the ellipsoids at `frame`
/// for the split `split`, and every run of `runs/*.csv`; returns the line to print.
pub fn record(
    robot: &Path,
    frame: &str,
    split: &str,
    runs: &Path,
    file: &Path,
) -> CliResult<String> {
    // The file must be writable before the recording is made (one line, exit 1).
    std::fs::File::create(file)
        .map_err(CliError::io(format!("cannot write '{}'", file.display())))?;
    let Some(py) = crate::plots::python_with("opspace.viz, rerun") else {
        return Err(CliError::Usage(
            "--rerun needs the Python package with its viz extra (pip install 'opspace[viz]'), or OPSPACE_PYTHON pointing to a Python that has it".into(),
        ));
    };
    let out = crate::plots::python_command(&py)
        .arg("-c")
        .arg(crate::plots::run_module("opspace.viz"))
        .arg(robot)
        .arg("--out")
        .arg(file)
        .args(["--frame", frame, "--split", split, "--runs"])
        .arg(runs)
        .output()
        .map_err(CliError::io(format!("cannot run {py}")))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
    } else {
        // Python's last line is the error itself (a traceback's lines above it are not
        // for the user of a command).
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err
            .trim()
            .lines()
            .last()
            .unwrap_or("no message")
            .to_string();
        Err(CliError::Io {
            what: "the recording failed".into(),
            source: std::io::Error::other(last),
        })
    }
}
