//! PNG plots of the CSV time series, drawn by the Python package's own plotting module
//! (`python/opspace/plot.py`, whose `main` renders a directory of CSV files). Its source
//! is compiled into the binary and run with the first Python that has numpy and
//! matplotlib, so the plots need neither the compiled extension nor an installed
//! package. The same search finds the Python of the commands that run the package
//! (`study`, `--rerun`).

use std::path::Path;
use std::process::{Command, Stdio};

const PLOT_MODULE: &str = include_str!("../assets/plot.py");

/// The Pythons tried, in order — never a path relative to the working directory, so a
/// directory a user `cd`s into cannot run code:
///
/// 1. `OPSPACE_PYTHON`, when set;
/// 2. the Python beside the executable (`bin/python3` or `bin/python` of the environment
///    the command is installed in);
/// 3. the activated virtual environment's (`$VIRTUAL_ENV/bin/python`);
/// 4. `.venv/bin/python` in a directory above the executable (a checkout's environment,
///    for `cargo run` from it), else in the checkout the binary was built from (an
///    absolute path fixed at build time: `cargo run` with a `CARGO_TARGET_DIR` outside
///    the checkout);
/// 5. `python3` on `PATH`.
fn candidates() -> impl Iterator<Item = String> {
    let mut out: Vec<String> = std::env::var("OPSPACE_PYTHON").into_iter().collect();
    let exe = std::env::current_exe().ok();
    if let Some(dir) = exe.as_deref().and_then(Path::parent) {
        for name in ["python3", "python"] {
            out.push(dir.join(name).display().to_string());
        }
    }
    if let Some(venv) = std::env::var_os("VIRTUAL_ENV") {
        let p = Path::new(&venv).join("bin/python");
        if p.is_absolute() {
            out.push(p.display().to_string());
        }
    }
    let built_from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    let above = exe.as_deref().and_then(Path::parent).and_then(|dir| {
        dir.ancestors()
            .skip(1)
            .take(4)
            .map(|up| up.join(".venv/bin/python"))
            .find(|p| p.exists())
    });
    if let Some(p) = above.or_else(|| built_from.exists().then_some(built_from)) {
        out.push(p.display().to_string());
    }
    out.push("python3".to_string());
    out.into_iter()
}

/// What every Python run starts with: the working directory (which `-c` and `-m` put
/// first on `sys.path`) removed from the module search path, so that a `numpy.py` in the
/// directory a user runs the command from is not imported (Python ≥ 3.11 also honours
/// `PYTHONSAFEPATH`, set by [`python_command`]).
pub const SAFE_PATH: &str =
    "import os, sys\nif sys.path and sys.path[0] in ('', os.getcwd()): del sys.path[0]\n";

/// A command running `py` with the safe-path setting; run code with `-c`, prefixed by
/// [`SAFE_PATH`], or a module with [`run_module`].
pub fn python_command(py: &str) -> Command {
    let mut c = Command::new(py);
    c.env("PYTHONSAFEPATH", "1");
    c
}

/// The `-c` code that runs module `name` as `python -m name` would, after [`SAFE_PATH`].
pub fn run_module(name: &str) -> String {
    format!("{SAFE_PATH}import runpy\nrunpy.run_module('{name}', run_name='__main__', alter_sys=True)\n")
}

/// The first Python of [`candidates`] that runs `python -c CODE ARGS…` successfully.
fn first_python(code: &str, args: &[&std::ffi::OsStr], env: &[(&str, &str)]) -> Option<String> {
    candidates().find(|py| {
        python_command(py)
            .arg("-c")
            .arg(format!(
                "{SAFE_PATH}exec(compile(os.environ['OPSPACE_CODE'], '<opspace>', 'exec'))"
            ))
            .env("OPSPACE_CODE", code)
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
/// [`candidates`]; returns a sentence saying which one, or why the plots were skipped.
pub fn render(dir: &Path) -> String {
    match first_python(PLOT_MODULE, &[dir.as_os_str()], &[("MPLBACKEND", "Agg")]) {
        Some(py) => format!("PNG plots written next to the CSV files (with {py})"),
        None => "PNG plots skipped: no Python with numpy and matplotlib found (pip install 'opspace[plot]', or set OPSPACE_PYTHON)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checkout's environment is among the Pythons tried whatever the executable's
    /// place (a test binary under any `CARGO_TARGET_DIR`), when the checkout has one.
    #[test]
    fn the_checkouts_environment_is_tried() {
        let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
        let tried: Vec<String> = candidates().collect();
        if venv.exists() {
            let venv = venv.canonicalize().unwrap();
            assert!(
                tried
                    .iter()
                    .any(|p| Path::new(p).canonicalize().ok().as_ref() == Some(&venv)),
                "{tried:?}"
            );
        }
        assert_eq!(tried.last().map(String::as_str), Some("python3"));
    }
}
