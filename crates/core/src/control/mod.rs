//! Operational-space control (paper §2–4): task quantities, the macro/mini analysis,
//! null-space objectives and the dextrous dynamic coordination controller.

mod dense;
pub mod macro_mini;
pub mod opspace;
pub mod task;

pub use macro_mini::{MacroMini, MacroMiniAnalysis, Split};
pub use opspace::{Ellipsoid, OpSpace};
pub use task::{Regularization, Task};
