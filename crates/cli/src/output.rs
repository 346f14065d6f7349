//! Writing to standard output and files: every write is checked, so that a full disk is
//! an error line and a closed pipe a quiet exit, never a panic.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::error::{CliError, CliResult};

/// Standard output, locked once per command.
pub struct Out {
    inner: std::io::StdoutLock<'static>,
}

impl Out {
    /// Standard output.
    pub fn stdout() -> Self {
        Self {
            inner: std::io::stdout().lock(),
        }
    }

    /// Writes one line.
    pub fn line(&mut self, text: impl AsRef<str>) -> CliResult {
        writeln!(self.inner, "{}", text.as_ref()).map_err(CliError::io("writing the output"))
    }

    /// Writes `value` as pretty JSON.
    pub fn json(&mut self, value: &impl Serialize) -> CliResult {
        let text = serde_json::to_string_pretty(value).map_err(|e| CliError::Io {
            what: "formatting JSON".into(),
            source: e.into(),
        })?;
        self.line(text)
    }

    /// Flushes (errors of a full disk show here when stdout is a file).
    pub fn finish(mut self) -> CliResult {
        self.inner
            .flush()
            .map_err(CliError::io("writing the output"))
    }
}

/// Writes `text` to `path`.
pub fn write_file(path: &Path, text: &str) -> CliResult {
    std::fs::write(path, text).map_err(CliError::io(format!("cannot write '{}'", path.display())))
}

/// Creates directory `dir` and its parents.
pub fn create_dir(dir: &Path) -> CliResult {
    std::fs::create_dir_all(dir).map_err(CliError::io(format!("cannot create '{}'", dir.display())))
}
