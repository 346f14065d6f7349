//! # opspace-sim
//!
//! A [rapier](https://rapier.rs) (`rapier3d-f64`) testbed for opspace: the same
//! [`Model`] is built as a rapier reduced-coordinate multibody, stepped under joint
//! torques computed by the controller, and read back in the model's coordinates. It is
//! the evidence that the mathematics of `opspace-core` works on a physical body it did
//! not write.

#![deny(missing_docs)]

mod bridge;
pub mod scenarios;

pub use bridge::{SimError, Testbed};
pub use scenarios::{ScenarioResult, Series};
