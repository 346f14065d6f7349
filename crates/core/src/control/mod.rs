//! Operational-space control (paper §2–4): task quantities, the macro/mini analysis,
//! null-space objectives and the dextrous dynamic coordination controller (within the
//! robot's limits through a hierarchical QP, [`ControlLimits`]); several
//! operational points stacked into one task ([`StackedOpSpace`]) and tasks in a strict
//! priority hierarchy ([`PriorityController`]).

pub mod actuation;
pub mod contact;
pub mod contact_macro_mini;
pub mod controller;
mod decomposition;
pub use decomposition::check_regularization as check_macro_mini_regularization;
pub mod limits;
pub mod macro_mini;
pub mod null_space_objective;
pub mod op_space;
pub mod priority_controller;
pub(crate) mod propagators;
pub mod regularization;
pub mod sampling;
pub mod stacked_macro_mini;
pub mod stacked_op_space;
pub mod task;
pub mod whole_body;

pub use actuation::Actuation;
pub use contact::{wrench_cone, Contact, ContactShape, FRICTION_FACES};
pub use contact_macro_mini::{ContactMacroMini, ContactMacroMiniAnalysis};
pub use controller::{Controller, Diagnostics, Gains, GravityCompensation, Projector, Target};
pub use limits::{ActiveConstraint, ConstraintKind, ControlLimits};
pub use macro_mini::{MacroMini, MacroMiniAnalysis, MacroMiniBounds, Split};
pub use null_space_objective::{NullSpaceObjective, ObjectiveKind};
pub use op_space::batch::{task_inertia_batch, OnSingular};
pub use op_space::{BlockView, Ellipsoid, InertiaBlock, OpSpace};
pub use priority_controller::PriorityController;
pub use regularization::Regularization;
pub use sampling::{RatioStatistics, Theorem1Statistics};
pub use stacked_macro_mini::{StackedMacroMini, StackedMacroMiniAnalysis};
pub use stacked_op_space::{LambdaRoute, StackedOpSpace, MAX_TASKS};
pub use task::Task;
pub use whole_body::{TaskKind, WholeBodyController};

// The modules' earlier names, kept for one release.
#[doc(hidden)]
pub use null_space_objective as potentials;
#[doc(hidden)]
pub use op_space as quantities;
#[doc(hidden)]
pub use priority_controller as priority;
#[doc(hidden)]
pub use stacked_op_space as stacked;
