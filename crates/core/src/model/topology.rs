//! The tree's structure as the algorithms read it: the bodies in depth-first pre-order
//! with their fixed placements and merged inertias, and the tables derived from the
//! parent array once at build time (subtree ranges, depths, branch points, name
//! look-ups), all O(n); the support chains are derived on first use
//! (`Model::supports`).

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

use super::JointKind;
use super::{Frame, Joint, Model};
use crate::spatial::axis_angle;

/// Marker for "no parent body": the fixed base.
pub(crate) const NO_PARENT: usize = usize::MAX;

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
    /// Mass.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body frame.
    pub inertia: Matrix3<f64>,
    /// Reflected rotor inertia of the joint (kg·m² or kg), added to `A`'s diagonal.
    pub armature: f64,
    /// The body frame's axis this body's velocity coordinate moves along (`z` = 2 for a
    /// revolute or prismatic joint; any for the axes of a multi-axis joint).
    pub axis: u8,
    /// For the axes of a multi-axis joint: the joint's kind and this axis' position in
    /// it (the axis bodies are consecutive; only the last carries mass and frames).
    pub multi: Option<(JointKind, u8)>,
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
    if d > 1.0 - 1e-15 {
        return Matrix3::identity();
    }
    if d < -1.0 + 1e-15 {
        return Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    }
    let axis = z.cross(a).normalize();
    axis_angle(&axis, d.clamp(-1.0, 1.0).acos())
}

/// Everything a model is made of, before the derived tables.
pub(crate) struct ModelParts {
    pub name: String,
    pub joints: Vec<Joint>,
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    pub gravity: Vector3<f64>,
    pub warnings: Vec<String>,
    pub base_mass: f64,
    pub root_link: String,
}

impl Model {
    /// Derives the look-up tables of a model from its bodies, joints and frames.
    pub(crate) fn assemble(parts: ModelParts) -> Model {
        let ModelParts {
            name,
            joints,
            bodies,
            frames,
            gravity,
            warnings,
            base_mass,
            root_link,
        } = parts;
        let n = bodies.len();
        // Pre-order numbering makes every subtree the index range k..=subtree_end[k].
        let mut subtree_end: Vec<usize> = (0..n).collect();
        for k in (0..n).rev() {
            let p = bodies[k].parent;
            if p != NO_PARENT && subtree_end[k] > subtree_end[p] {
                subtree_end[p] = subtree_end[k];
            }
        }
        // Parents come before children, so one forward pass gives every depth.
        let mut depth = vec![0usize; n];
        for k in 0..n {
            let p = bodies[k].parent;
            if p != NO_PARENT {
                depth[k] = depth[p] + 1;
            }
        }
        let mut branches = vec![false; n];
        for (k, b) in bodies.iter().enumerate() {
            if b.parent != NO_PARENT && b.parent + 1 != k {
                branches[b.parent] = true;
            }
        }
        let frame_index = frames
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect::<HashMap<_, _>>();
        let mut joint_index = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect::<HashMap<_, _>>();
        // The configuration index of every body: one per joint's first axis.
        let mut bodies = bodies;
        let mut nq = 0;
        for k in 0..n {
            match bodies[k].multi {
                Some((kind, 0)) => {
                    bodies[k].q_index = nq;
                    nq += kind.nq();
                    // The joint's own name refers to its first axis.
                    if let Some(base) = joints[k].name.rsplit_once('.').map(|(b, _)| b) {
                        joint_index.entry(base.to_string()).or_insert(k);
                    }
                }
                Some(_) => bodies[k].q_index = bodies[k - 1].q_index,
                None => {
                    bodies[k].q_index = nq;
                    nq += 1;
                }
            }
        }
        let lower = joints.iter().map(|j| j.limits.lower).collect();
        let upper = joints.iter().map(|j| j.limits.upper).collect();
        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Model {
            nq,
            name,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            joints,
            bodies,
            frames,
            frame_index,
            joint_index,
            subtree_end,
            supports: std::sync::OnceLock::new(),
            depth,
            branches,
            lower,
            upper,
            gravity,
            warnings,
            base_mass,
            root_link,
            source: None,
        }
    }
}
