//! # opspace-sim
//!
//! A [rapier](https://rapier.rs) (`rapier3d-f64`) testbed for opspace: the same
//! [`Model`](opspace::Model) is built as a rapier reduced-coordinate multibody, stepped under joint
//! torques computed by the controller, and read back in the model's coordinates. It is
//! the evidence that the mathematics of opspace works on a physical body it did not
//! write.
//!
//! Users reach it as `opspace::sim` (the `sim` feature of the `opspace` crate). Inside
//! this crate the core is a dependency renamed `opspace`, so that the code here reads
//! as users' code does (`opspace::Model`, `opspace::control::Controller`).

#![deny(missing_docs)]

mod bridge;
pub mod contacts;
mod error;
pub mod scenarios;

pub use bridge::{JointLimits, Testbed, TestbedOptions, MAX_DOF};
pub use contacts::{CollisionShape, ContactOptions, ContactReading, Geometry};
pub use error::{SimError, DIVERGED};
pub use scenarios::{Outcome, Series, MAX_STEPS};
