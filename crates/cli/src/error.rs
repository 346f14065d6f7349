//! The command line's one error type and its exit codes.

use std::fmt;

use opspace::sim::SimError;

/// Everything a sub-command can fail with.
#[derive(Debug)]
pub enum CliError {
    /// A model, URDF or analysis error of the library (exit 1).
    Model(opspace::Error),
    /// An error of the rapier testbed (exit 1).
    Sim(SimError),
    /// An argument the parser accepted but the command cannot use (exit 2).
    Usage(String),
    /// Reading or writing a file, or writing the output (exit 1; a closed output pipe
    /// ends the program quietly instead).
    Io {
        /// What was being read or written.
        what: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The Python study run failed with this exit status, its error already printed
    /// (exit 1).
    Study(i32),
}

/// The result of a sub-command.
pub type CliResult<T = ()> = Result<T, CliError>;

impl CliError {
    /// An I/O error while doing `what`.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> CliError {
        let what = what.into();
        move |source| CliError::Io { what, source }
    }

    /// The process exit status: 1 for errors of the model, the analysis or the files, 2
    /// for usage errors, 141 (128 + SIGPIPE, what a shell reports for a program killed
    /// by a closed pipe) when the output pipe was closed early.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            e if e.is_broken_pipe() => 141,
            _ => 1,
        }
    }

    /// `true` when the output's reader went away (`opspace inspect … | head`).
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, CliError::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Model(e) => write!(f, "{e}"),
            CliError::Sim(e) => write!(f, "{e}"),
            CliError::Usage(m) => write!(f, "{m}"),
            CliError::Io { what, source } => write!(f, "{what}: {source}"),
            CliError::Study(code) => write!(f, "the study stopped (exit status {code})"),
        }
    }
}

impl From<opspace::Error> for CliError {
    fn from(e: opspace::Error) -> Self {
        CliError::Model(e)
    }
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Model(e) => CliError::Model(e),
            e => CliError::Sim(e),
        }
    }
}
