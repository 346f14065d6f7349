//! The one error type of the testbed, and the bound past which a simulation has
//! diverged.

/// A joint position (rad, m) or velocity (rad/s, m/s) beyond this means the simulated
/// motion has diverged ([`SimError::Diverged`]; a scenario's run stops there and says
/// so, `Series::diverged_at`). Rapier itself keeps integrating such states, or freezes.
pub const DIVERGED: f64 = 1e6;

/// Errors of the testbed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// An error of the model side.
    Model(opspace::Error),
    /// A vector of the wrong length.
    Dimension {
        /// The argument.
        argument: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// Rapier refused the structure.
    Build(String),
    /// The simulated state has left the representable range after a step (a joint
    /// position or velocity beyond ±[`DIVERGED`], or not finite).
    Diverged {
        /// The first such joint.
        joint: String,
        /// The simulated time of the step (s).
        time: f64,
    },
    /// An option out of its range (a time step, a duration, ...).
    Option {
        /// The option's name.
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Model(e) => write!(f, "{e}"),
            SimError::Dimension {
                argument,
                expected,
                actual,
            } => {
                write!(
                    f,
                    "argument '{argument}' has length {actual}, expected {expected}"
                )
            }
            SimError::Build(m) => write!(f, "cannot build the rapier multibody: {m}"),
            SimError::Option { name, reason } => write!(f, "option '{name}': {reason}"),
            SimError::Diverged { joint, time } => write!(
                f,
                "the simulation diverged at t = {time} s: joint '{joint}' is beyond ±{DIVERGED:e} or not finite"
            ),
        }
    }
}

impl std::error::Error for SimError {}

impl From<opspace::Error> for SimError {
    fn from(e: opspace::Error) -> Self {
        SimError::Model(e)
    }
}
