//! The one error type of the core.

use std::fmt;

/// Everything that can go wrong when building a model or running an algorithm.
///
/// Every variant names the offending element (link, joint, frame or argument) so that
/// the message alone tells the user what to fix.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// Row `row` of a batch is refused, for `source`.
    InRow {
        /// The row (from 0).
        row: usize,
        /// What is wrong with it.
        source: Box<Error>,
    },
    /// The URDF text is not well-formed XML or does not follow the URDF schema.
    UrdfParse {
        /// The message of the XML/URDF parser.
        message: String,
    },
    /// The MJCF text is not well-formed XML, or an element of it cannot be read.
    MjcfParse {
        /// The file (or `<string>`).
        file: String,
        /// The line of the element.
        line: u32,
        /// What is wrong, naming the element.
        message: String,
    },
    /// A model file could not be read.
    Io {
        /// The path that was asked for.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A link, joint or frame is described inconsistently.
    InvalidElement {
        /// `"link"`, `"joint"` or `"frame"`.
        kind: &'static str,
        /// The element's name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The links and joints do not form a single tree.
    InvalidTree {
        /// What is wrong with the structure.
        reason: String,
    },
    /// A URDF feature this library does not model (a mimic joint refused by
    /// `MimicPolicy::Refuse`, ...).
    Unsupported {
        /// The joint (or link) that uses it.
        name: String,
        /// What is not supported, and what to do instead.
        reason: String,
    },
    /// A name that does not exist in the model.
    UnknownName {
        /// `"frame"`, `"joint"` or `"link"`.
        kind: &'static str,
        /// The name that was asked for.
        name: String,
    },
    /// A vector or matrix argument has the wrong size.
    Dimension {
        /// The argument's name (`"q"`, `"v"`, `"tau"`, ...).
        argument: &'static str,
        /// Expected size, e.g. `"7"` or `"6×7"`.
        expected: String,
        /// Actual size.
        actual: String,
    },
    /// An argument holds NaN, an infinity, or a value beyond ±[`MAX_INPUT`].
    NonFinite {
        /// The argument's name.
        argument: &'static str,
        /// The index of the first bad entry.
        index: usize,
    },
    /// A matrix that must be positive definite is not (e.g. `A(q)` of a robot whose
    /// leaf link has no mass, or a singular operational-space task).
    Singular {
        /// What is singular, naming the joint or task.
        what: String,
    },
    /// A call made in the wrong order (a result asked for before it was computed) or an
    /// option out of its range.
    InvalidState {
        /// What is wrong and what to call first.
        what: String,
    },
    /// The limits a controller keeps cannot all be met at this state (its QP is
    /// infeasible): names the limit that could not be added and the level.
    Infeasible {
        /// Which constraint, of which joint.
        what: String,
    },
    /// The model or task does not meet the assumptions of an analysis (the macro/mini
    /// analysis: `n_M ≥ 1`, `n_m = m`, a serial macro/mini chain carrying the point).
    Assumption {
        /// The element concerned (a joint or frame name, or the task).
        name: String,
        /// Which assumption fails, and why.
        reason: String,
    },
    /// A glob pattern of joint names (a locked or a kept joint's) that matches no moving
    /// joint.
    NoMatch {
        /// Where the pattern was given: `"locked joints"` or `"kept joints"`.
        option: &'static str,
        /// The pattern.
        pattern: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InRow { row, source } => write!(f, "row {row}: {source}"),
            Error::UrdfParse { message } => write!(f, "malformed URDF: {message}"),
            Error::MjcfParse {
                file,
                line,
                message,
            } => write!(f, "malformed MJCF at {file}:{line}: {message}"),
            Error::Io { path, message } => write!(f, "cannot read '{path}': {message}"),
            Error::InvalidElement { kind, name, reason } => write!(f, "{kind} '{name}': {reason}"),
            Error::InvalidTree { reason } => write!(f, "invalid kinematic tree: {reason}"),
            Error::Unsupported { name, reason } => write!(f, "joint '{name}': {reason}"),
            Error::UnknownName { kind, name } => write!(f, "unknown {kind} '{name}'"),
            Error::Dimension {
                argument,
                expected,
                actual,
            } => write!(
                f,
                "argument '{argument}' has size {actual}, expected {expected}"
            ),
            Error::NonFinite { argument, index } => write!(
                f,
                "argument '{argument}' has a non-finite or out-of-range entry (NaN, inf or beyond ±{MAX_INPUT:e}) at index {index}"
            ),
            Error::Singular { what } => write!(f, "singular: {what}"),
            Error::InvalidState { what } => write!(f, "{what}"),
            Error::Infeasible { what } => write!(f, "infeasible: {what}"),
            Error::Assumption { name, reason } => write!(f, "'{name}': {reason}"),
            Error::NoMatch { option, pattern } => {
                write!(f, "{option}: pattern '{pattern}' matches no moving joint")
            }
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::InRow { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

/// The result type of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// The largest magnitude accepted in an input vector (`q`, `v`, `a`, `τ`, …): within it,
/// every algorithm on a model that loaded returns finite numbers.
pub const MAX_INPUT: f64 = 1e9;

/// `true` when every entry of `x` is finite and within ±[`MAX_INPUT`]: the test of
/// [`check_vector`], for the batches' groups of rows at once. A fold without an early
/// exit: the compares vectorize.
#[inline]
pub(crate) fn within(x: &[f64]) -> bool {
    x.iter().fold(true, |ok, v| ok & (v.abs() <= MAX_INPUT))
}

/// Checks that a slice has length `n` and only finite entries within ±[`MAX_INPUT`].
/// The test is inlined where it runs; the error is made apart ([`vector_error`]), so
/// that a check that passes costs its compares alone.
#[inline]
pub(crate) fn check_vector(argument: &'static str, x: &[f64], n: usize) -> Result<()> {
    // NaN, ±inf and out-of-range values alike fail `|v| ≤ MAX_INPUT`; the index is
    // searched for only when one does.
    if x.len() == n && within(x) {
        return Ok(());
    }
    Err(vector_error(argument, x, n))
}

/// The error of a slice [`check_vector`] refuses: its length, or the first entry out.
#[cold]
#[inline(never)]
fn vector_error(argument: &'static str, x: &[f64], n: usize) -> Error {
    if x.len() != n {
        return Error::Dimension {
            argument,
            expected: n.to_string(),
            actual: x.len().to_string(),
        };
    }
    let index = x
        .iter()
        .position(|v| v.is_nan() || v.abs() > MAX_INPUT)
        .unwrap_or(0);
    Error::NonFinite { argument, index }
}

/// A number as a person reads it in a message: plain between 1e-3 and 1e6, in exponent
/// form outside (1e308 is not printed with 300 digits).
pub fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The error of a link, joint or frame described inconsistently.
pub(crate) fn invalid(kind: &'static str, name: &str, reason: impl Into<String>) -> Error {
    Error::InvalidElement {
        kind,
        name: name.to_string(),
        reason: reason.into(),
    }
}
