//! Operational-space control (paper §2–4): task quantities, the macro/mini analysis,
//! null-space objectives and the dextrous dynamic coordination controller; several
//! operational points stacked into one task ([`StackedOpSpace`]) and tasks in a strict
//! priority hierarchy ([`PriorityController`]).

pub mod controller;
mod decomposition;
pub mod macro_mini;
pub mod potentials;
pub mod priority;
pub(crate) mod propagators;
pub mod quantities;
pub mod regularization;
pub mod sampling;
pub mod stacked;
pub mod stacked_macro_mini;
pub mod task;

pub use controller::{Controller, Diagnostics, Gains, Projector, Target};
pub use macro_mini::{MacroMini, MacroMiniAnalysis, Split};
pub use potentials::{NullSpaceObjective, ObjectiveKind};
pub use priority::PriorityController;
pub use quantities::{BlockView, Ellipsoid, InertiaBlock, OpSpace};
pub use regularization::Regularization;
pub use sampling::{RatioStatistics, Theorem1Statistics};
pub use stacked::{LambdaRoute, StackedOpSpace, MAX_TASKS};
pub use stacked_macro_mini::{StackedMacroMini, StackedMacroMiniAnalysis};
pub use task::Task;
