//! Frames: every URDF link keeps a named frame, placed rigidly on the body that moves
//! it (or on the fixed base), so that operational points can be named by link.

use nalgebra::{Matrix3, Vector3};

/// A named frame rigidly attached to a body (or to the fixed base).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame (link) name.
    pub name: String,
    /// The body the frame moves with; `None` for the fixed base.
    pub body: Option<usize>,
    /// Rotation of the frame in the body frame.
    pub(crate) rot: Matrix3<f64>,
    /// Position of the frame origin in the body frame.
    pub(crate) pos: Vector3<f64>,
}
