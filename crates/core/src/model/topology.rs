//! The tree's structure as the algorithms read it: the bodies in depth-first pre-order
//! with their fixed placements and merged inertias, and the tables derived from the
//! parent array once at build time (subtree ranges, depths, branch points, name
//! look-ups), all O(n); the support chains are derived on first use
//! (`Model::supports`).

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

use super::{Frame, Joint, Model};
use crate::spatial::axis_angle;

/// Marker for "no parent body": the fixed base.
pub(crate) const NO_PARENT: usize = usize::MAX;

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
    /// Reflected rotor inertia of the joint (kg·m² or kg), added to `A`'s diagonal.
    pub armature: f64,
    /// The body frame's axis this body's velocity coordinate moves along (`z` = 2 for a
    /// revolute or prismatic joint; any for the axes of a multi-axis joint).
    pub axis: u8,
    /// For the axes of a multi-axis joint: the joint's kind and this axis' position in
    /// it (the axis bodies are consecutive; only the last carries mass and frames).
    pub multi: Option<(super::JointKind, u8)>,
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

impl Model {
    /// Derives the look-up tables of a model from its bodies, joints and frames.
    pub(crate) fn assemble(parts: ModelParts) -> Model {
        let ModelParts {
            name,
            mut joints,
            axes,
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
        let joint_index = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect::<HashMap<_, _>>();
        let mut velocity_index = HashMap::with_capacity(n + joints.len());
        for (k, a) in axes.iter().enumerate() {
            velocity_index.entry(a.name.clone()).or_insert(k);
        }
        // The configuration index of every body (the axes of a multi-axis joint share
        // their joint's), and each joint's place in q and v.
        let mut bodies = bodies;
        let mut nq = 0;
        for k in 0..n {
            let ji = axes[k].joint;
            if k == 0 || axes[k - 1].joint != ji {
                let j = &mut joints[ji];
                (j.idx_q, j.nq, j.idx_v, j.nv) = (nq, j.kind.nq(), k, j.kind.nv());
                velocity_index.entry(j.name.clone()).or_insert(k);
                nq += j.kind.nq();
            }
            bodies[k].q_index = joints[ji].idx_q;
        }
        let lower = axes.iter().map(|a| joints[a.joint].limits.lower).collect();
        let upper = axes.iter().map(|a| joints[a.joint].limits.upper).collect();
        let velocity_limits = axes
            .iter()
            .map(|a| joints[a.joint].limits.velocity)
            .collect();
        let effort_limits = axes.iter().map(|a| joints[a.joint].limits.effort).collect();
        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Model {
            nq,
            one_axis: bodies.iter().all(|b| b.multi.is_none()),
            name,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            joints,
            axes,
            bodies,
            frames,
            frame_index,
            joint_index,
            velocity_index,
            subtree_end,
            supports: std::sync::OnceLock::new(),
            depth,
            branches,
            lower,
            upper,
            velocity_limits,
            effort_limits,
            gravity,
            warnings,
            base_mass,
            root_link,
            source: None,
        }
    }
}
