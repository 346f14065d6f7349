//! The tree's structure as the algorithms read it: the bodies in depth-first pre-order
//! with their fixed placements and merged inertias, and the tables derived from the
//! parent array once at build time (subtree ranges, depths, branch points, name
//! look-ups), all O(n); the support chains are derived on first use
//! (`Model::supports`).

use nalgebra::{Matrix3, Vector3};

use super::frame::Frame;
use super::joint::Joint;
use crate::math::spatial::axis_angle;

/// Marker for "no parent body": the fixed base.
pub(crate) const NO_PARENT: usize = usize::MAX;

/// A body without a sine/cosine slot (`Model::trig_slot`).
pub(crate) const NO_SLOT: u32 = u32::MAX;

/// A velocity coordinate: its name and its joint (an index in `Model::joints`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub name: String,
    pub joint: usize,
}

/// Per-body constant data used by the algorithms.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Body {
    /// Parent body, or [`NO_PARENT`].
    pub parent: usize,
    /// Rotation of this body's frame in the parent body's frame at `q = 0`.
    pub tree_rot: Matrix3<f64>,
    /// `true` when `tree_rot` is the identity (skips a product).
    pub tree_rot_identity: bool,
    /// Position of this body's frame in the parent body's frame.
    pub tree_pos: Vector3<f64>,
    /// Prismatic (`true`) or revolute.
    pub prismatic: bool,
    /// A continuous joint: its configuration is `(cos θ, sin θ)` at `q_index`.
    pub continuous: bool,
    /// Mass.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body frame.
    pub inertia: Matrix3<f64>,
    /// `true` when `mass` and `inertia` are zero (all but the last axis body of a
    /// multi-axis joint, a massless link): its world inertia is zero, not computed.
    pub massless: bool,
    /// Reflected rotor inertia of the joint (kg·m² or kg), added to `A`'s diagonal.
    pub armature: f64,
    /// The body frame's axis this body's velocity coordinate moves along (`z` = 2 for a
    /// revolute or prismatic joint; any for the axes of a multi-axis joint).
    pub axis: u8,
    /// For the axes of a multi-axis joint: the joint's kind and this axis' position in
    /// it (the axis bodies are consecutive; only the last carries mass and frames).
    pub multi: Option<(super::joint::JointKind, u8)>,
    /// The index of this body's (first) configuration coordinate in `q` (set by
    /// `Model::assemble`).
    pub q_index: usize,
}

impl Body {
    /// Sets the fixed placement, keeping the identity flag in step with it.
    pub(crate) fn set_tree_placement(&mut self, rot: Matrix3<f64>, pos: Vector3<f64>) {
        self.tree_rot = rot;
        self.tree_rot_identity = (rot - Matrix3::identity()).abs().max() == 0.0;
        self.tree_pos = pos;
    }
}

/// Rotation `C` with `C ẑ = a` for a unit `a`: the body frame of a joint with axis `a`
/// (every joint then turns about, or slides along, its body's local `z`).
pub(crate) fn align_z_to(a: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    let d = a.dot(&z);
    let c = z.cross(a);
    let s = c.norm();
    // Only an axis exactly along ±z takes the shortcut: one 1e-8 off it (MJCF files
    // have such axes) is turned to exactly, as MuJoCo turns about it.
    if s == 0.0 {
        return if d > 0.0 {
            Matrix3::identity()
        } else {
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
        };
    }
    axis_angle(&(c / s), s.atan2(d))
}

/// Everything a model is made of, before the derived tables.
pub(crate) struct ModelParts {
    pub name: String,
    /// One per joint (`idx_q`, `idx_v` set by `Model::assemble`).
    pub joints: Vec<Joint>,
    /// One per velocity coordinate.
    pub axes: Vec<Axis>,
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    pub gravity: Vector3<f64>,
    pub warnings: Vec<String>,
    pub base_mass: f64,
    pub root_link: String,
}
