//! The immutable robot description: a kinematic tree of moving joints (revolute,
//! continuous, prismatic, and the multi-axis floating, planar and spherical joints) with
//! fixed links merged into their moving parent.
//!
//! * **Coordinates.** Each joint has `nq` configuration and `nv` velocity coordinates
//!   ([`Joint`]'s `idx_q`, `nq`, `idx_v`, `nv`): revolute and prismatic 1 and 1,
//!   continuous 2 (`cos θ, sin θ`) and 1, planar 4 and 3, spherical 4 (a quaternion) and
//!   3, floating 7 and 6 — Pinocchio's layouts. The joints are ordered by a depth-first pre-order walk of the tree from the
//!   root link, each link's children sorted by joint name — Pinocchio's order, so
//!   configurations, velocities and torques pass between the two unchanged
//!   ([`JointOrder::Declared`] keeps the declaration order instead). A parent joint
//!   therefore always comes before its children, and each subtree is a contiguous index
//!   range of `q` and of `v`.
//! * **Velocity axes.** Velocity coordinate `k` has a name ([`Model::velocity_names`]):
//!   the joint's own for a one-axis joint, `{joint}.vx` … `{joint}.wz` for the axes of a
//!   floating or planar joint, `{joint}.wx`, `.wy`, `.wz` for a spherical one.
//!   [`Model::velocity_joint`] gives its joint.
//! * **Bodies.** Body `k` is the rigid body moved by joint `k`: its child link plus every
//!   link attached to it through fixed joints, with their inertias merged exactly
//!   (parallel-axis theorem, rotated tensors).
//! * **Frames.** Every link keeps a named frame, placed rigidly on its body (or on the
//!   base). Operational points are frames plus an optional offset.
//! * **Base.** By default the root link is fixed and defines the world frame; its own
//!   inertia does not enter the dynamics (it is reported by [`Model::base_mass`]). With
//!   [`Base::Floating`] the root is carried by six joints instead and its inertia enters
//!   the dynamics (see [`ModelBuilder::base`]).
//!
//! One concept per file: [`joint`] (joint kinds, limits, mimic relations,
//! builder joint descriptions), [`frame`], [`inertia`] (link
//! inertias, their checks, merging), `topology` (bodies and the tables derived from the
//! parent array), [`builder`] (validation and the tree walk, step by
//! step), `floating` (the floating base), `submodel` (a subtree as a robot of its own),
//! `configuration` (neutral and random configurations) and `urdf` (the URDF mapping).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::math::spatial::iso;

pub mod builder;
mod compile;
mod configuration;
mod floating;
pub mod format;
pub mod frame;
// MuJoCo's mass properties of primitive geoms and meshes, for the MJCF loader.
pub(crate) mod geom_inertia;
mod glob;
pub mod inertia;
pub mod joint;
mod locking;
pub(crate) mod mesh;
pub mod mjcf;
pub(crate) mod mujoco_eig;
mod submodel;
pub(crate) mod topology;
mod urdf;
pub mod xml;

pub use builder::{Base, JointOrder, JointValues, ModelBuilder};
pub use frame::Frame;
pub use inertia::{InertiaPolicy, LinkInertia};
pub use joint::{
    Joint, JointDynamics, JointKind, JointSpec, JointSpecKind, Limits, Mimic, MimicPolicy,
};
pub(crate) use topology::{Axis, Body, NO_PARENT, NO_SLOT};

/// The immutable model. Build it with [`Model::from_urdf_file`],
/// [`Model::from_urdf_str`] or [`ModelBuilder`], then make a
/// [`Data`](crate::Data) workspace from it.
///
/// Internally each body frame has its joint axis along its local `z`; joint motion is
/// `Rz(q)` or a translation along `z`. Link frames keep the URDF orientation.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) name: String,
    /// A process-unique identity, given at assembly and kept by clones (what
    /// [`Data::check`](crate::Data::check) compares).
    pub(crate) id: u64,
    /// The moving joints, in tree order.
    pub(crate) joints: Vec<Joint>,
    /// The velocity coordinates: name and joint of each (`nv` entries).
    pub(crate) axes: Vec<Axis>,
    pub(crate) bodies: Vec<Body>,
    /// Number of configuration coordinates (`≥ nv`: 7 per floating joint, 4 per planar
    /// or spherical, 2 per continuous).
    pub(crate) nq: usize,
    /// The joints whose coordinates [`Model::check_q`] checks beyond their finiteness
    /// (floating, planar, spherical, continuous), in tree order.
    pub(crate) checked_joints: Vec<usize>,
    /// The vector kernels' sine/cosine slot of each body when `nq ≠ nv` (`NO_SLOT` for a
    /// multi-axis joint's axis bodies, whose pose reads `q` itself): the one-axis bodies
    /// in tree order, so that a free-flyer's six axes take no lanes of the sine sweep.
    pub(crate) trig_slot: Vec<u32>,
    /// Each slot's coordinate in `q` (a continuous joint's cosine, read as a pair).
    pub(crate) trig_q: Vec<u32>,
    /// The slots of continuous joints, with their `q` index.
    pub(crate) trig_continuous: Vec<(u32, u32)>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) frame_index: HashMap<String, usize>,
    /// Joint name → index in `joints`.
    pub(crate) joint_index: HashMap<String, usize>,
    /// Velocity name (and joint name, for its first axis) → velocity index.
    pub(crate) velocity_index: HashMap<String, usize>,
    /// Last body of each body's subtree (pre-order makes subtrees contiguous).
    pub(crate) subtree_end: Vec<usize>,
    /// Support chain of each body, root first, inclusive.
    pub(crate) supports: std::sync::OnceLock<Vec<Vec<usize>>>,
    /// Depth of each body (the number of its ancestors).
    pub(crate) depth: Vec<usize>,
    /// `true` for bodies with a child other than the next body (branch points).
    pub(crate) branches: Vec<bool>,
    /// Position, velocity and effort limits per velocity coordinate (`∓inf` or `+inf`
    /// where there is none).
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    pub(crate) velocity_limits: Vec<f64>,
    pub(crate) effort_limits: Vec<f64>,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) warnings: Vec<String>,
    pub(crate) base_mass: f64,
    pub(crate) root_link: String,
    /// Named configurations (`q`, `nq` entries each), in the order given.
    pub(crate) named_configurations: Vec<(String, Vec<f64>)>,
    /// The description the model was built from (`None` for derived sub-models).
    pub(crate) source: Option<Box<ModelBuilder>>,
}

impl Model {
    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of configuration coordinates (`q`; `≥ nv`).
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocity coordinates (`v`, `τ`; the dimension of `A`).
    pub fn nv(&self) -> usize {
        self.bodies.len()
    }

    /// Index in `q` of the first configuration coordinate of the joint of velocity
    /// coordinate `k` (the axes of a multi-axis joint share their joint's).
    ///
    /// # Panics
    /// If `k ≥ nv`.
    pub fn q_index(&self, k: usize) -> usize {
        self.bodies[k].q_index
    }

    /// `true` when the vector kernels of the sweeps over bodies (forward kinematics, CRBA,
    /// the articulated inertias) run: the CPU has them (`math::simd::available`). They
    /// take every joint kind.
    #[inline]
    pub(crate) fn vector_kernels(&self) -> bool {
        crate::math::simd::available()
    }

    /// Number of degrees of freedom (= [`Model::nv`]).
    pub fn dof(&self) -> usize {
        self.bodies.len()
    }

    /// The moving joints in tree order, each with its coordinates' place in `q` and `v`
    /// (Pinocchio's `model.joints` without the universe).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Joint names in tree order (Pinocchio's `model.names[1:]`).
    pub fn joint_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// The names of the `nv` velocity coordinates: a one-axis joint's name, or
    /// `{joint}.vx`, `.vy`, `.vz`, `.wx`, `.wy`, `.wz` for a floating joint's axes
    /// (`.vx`, `.vy`, `.wz` for a planar one's, `.wx`, `.wy`, `.wz` for a spherical
    /// one's).
    pub fn velocity_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.axes.iter().map(|a| a.name.as_str())
    }

    /// The names of the `nq` configuration coordinates: a revolute or prismatic joint's
    /// name, `{joint}.cos`, `{joint}.sin` for a continuous joint, `{joint}.x`, `.y`,
    /// `.z`, `.qx`, `.qy`, `.qz`, `.qw` for a floating one, `{joint}.x`, `.y`, `.cos`,
    /// `.sin` for a planar one and `{joint}.qx`, `.qy`, `.qz`, `.qw` for a spherical one
    /// (allocates).
    pub fn configuration_names(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(self.nq);
        for j in &self.joints {
            let parts = configuration_parts(j.kind);
            if parts.is_empty() {
                out.push(j.name.clone());
            } else {
                out.extend(parts.iter().map(|p| format!("{}.{p}", j.name)));
            }
        }
        out
    }

    /// The name of velocity coordinate `k`.
    ///
    /// # Panics
    /// If `k ≥ nv`.
    pub fn velocity_name(&self, k: usize) -> &str {
        &self.axes[k].name
    }

    /// The joint of velocity coordinate `k`.
    ///
    /// # Panics
    /// If `k ≥ nv`.
    pub fn velocity_joint(&self, k: usize) -> &Joint {
        &self.joints[self.axes[k].joint]
    }

    /// The index in [`Model::joints`] of the joint `name` (Pinocchio's `getJointId`,
    /// minus the universe).
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        self.joint_index
            .get(name)
            .copied()
            .ok_or_else(|| self.unknown_joint(name))
    }

    /// The velocity index (`idx_v`) of joint `name` (its first axis), or of the velocity
    /// coordinate `name` (`root_joint.wz`).
    pub fn idx_v(&self, name: &str) -> Result<usize> {
        self.velocity_index
            .get(name)
            .copied()
            .ok_or_else(|| self.unknown_joint(name))
    }

    /// The configuration index (`idx_q`) of joint `name`, of the configuration
    /// coordinate `name` (one of [`Model::configuration_names`]: `"root_joint.qw"` is
    /// the quaternion's last entry), or of the first coordinate of the joint of velocity
    /// coordinate `name` (`"root_joint.wz"`: the joint's `idx_q`).
    pub fn idx_q(&self, name: &str) -> Result<usize> {
        match self.idx_v(name) {
            Ok(k) => Ok(self.bodies[k].q_index),
            Err(e) => name
                .rsplit_once('.')
                .and_then(|(joint, part)| {
                    let j = self.joints.iter().find(|j| j.name == joint)?;
                    let at = configuration_parts(j.kind)
                        .iter()
                        .position(|p| *p == part)?;
                    Some(j.idx_q + at)
                })
                .ok_or(e),
        }
    }

    /// The velocity index of a joint or velocity coordinate: [`Model::idx_v`].
    #[deprecated(note = "joint_index returns a velocity index: use idx_v (or idx_q, joint_id)")]
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.idx_v(name)
    }

    fn unknown_joint(&self, name: &str) -> Error {
        Error::UnknownName {
            kind: "joint",
            name: name.to_string(),
        }
    }

    /// All frames (one per URDF link), in declaration order of the tree walk.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Frame names, in the order of [`Model::frames`].
    pub fn frame_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.frames.iter().map(|f| f.name.as_str())
    }

    /// The index of a frame (link) by name.
    pub fn frame_id(&self, name: &str) -> Result<usize> {
        self.frame_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownName {
                kind: "frame",
                name: name.to_string(),
            })
    }

    /// Placement of frame `id` in its body's frame (identity-free: includes the
    /// internal axis alignment).
    ///
    /// # Panics
    /// If `id` is out of range (`id ≥ frames().len()`).
    pub fn frame_placement(&self, id: usize) -> Isometry3<f64> {
        let f = &self.frames[id];
        iso(&f.rot, &f.pos)
    }

    /// Parent body of body `k` (`None` for the base). Body `k` is moved by joint `k`.
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn parent(&self, k: usize) -> Option<usize> {
        let p = self.bodies[k].parent;
        (p != NO_PARENT).then_some(p)
    }

    /// Fixed placement of body `k`'s frame in its parent body's frame (or in the world
    /// for a root body) at `q = 0`: rotation and position. Body frames have their joint
    /// axis along local `z`.
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn body_tree_placement(&self, k: usize) -> (Matrix3<f64>, Vector3<f64>) {
        let b = &self.bodies[k];
        (b.tree_rot, b.tree_pos)
    }

    /// The description this model was built from, to derive variants (another gravity,
    /// more joints locked, ...): `model.to_builder()?.lock_joint("j", 0.3).build()`.
    /// Sub-models made by [`Model::subtree_model`] have none.
    pub fn to_builder(&self) -> Result<ModelBuilder> {
        self.source
            .as_deref()
            .cloned()
            .ok_or_else(|| Error::InvalidTree {
                reason: format!(
                    "model '{}' is derived and keeps no description to rebuild from",
                    self.name
                ),
            })
    }

    /// The chain of joints from the base to joint `k`, inclusive, root first.
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn support(&self, k: usize) -> &[usize] {
        &self.supports()[k]
    }

    /// The support chains of every body, built on first use: O(n·depth) numbers, which a
    /// model that is only loaded and inspected never pays for (`Data::new` builds them;
    /// the algorithms' workspace is O(n²) anyway).
    pub(crate) fn supports(&self) -> &[Vec<usize>] {
        self.supports.get_or_init(|| {
            (0..self.bodies.len())
                .map(|k| {
                    let mut chain = Vec::with_capacity(self.depth[k] + 1);
                    let mut i = k;
                    while i != NO_PARENT {
                        chain.push(i);
                        i = self.bodies[i].parent;
                    }
                    chain.reverse();
                    chain
                })
                .collect()
        })
    }

    /// The number of ancestors of joint `k` (0 for a joint on the base).
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn depth(&self, k: usize) -> usize {
        self.depth[k]
    }

    /// `true` when joint `a` is joint `b` or one of its ancestors.
    ///
    /// # Panics
    /// If `a` is out of range (`a` or `b` `≥ nv`).
    pub fn is_ancestor(&self, a: usize, b: usize) -> bool {
        a <= b && b <= self.subtree_end[a]
    }

    /// Last joint index of the subtree rooted at joint `k` (subtrees are contiguous).
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn subtree_end(&self, k: usize) -> usize {
        self.subtree_end[k]
    }

    /// Gravity acceleration in the world frame (m/s², default `(0, 0, −9.81)`): the
    /// gravity vector, as Python's `Model.gravity_vector` (the joint torques it causes
    /// are [`gravity_forces`](crate::rnea::gravity_forces)).
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The gravity vector: the old name of [`Model::gravity_vector`].
    #[deprecated(
        since = "0.1.0",
        note = "use `Model::gravity_vector` (the torques g(q) are `gravity_forces`)"
    )]
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity_vector()
    }

    /// A copy of the model with another gravity vector (kept by [`Model::to_builder`]).
    /// Each component must be finite and within ±[`MAX_GRAVITY`] m/s².
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Result<Self> {
        check_gravity(&g)?;
        self.gravity = g;
        if let Some(src) = self.source.as_deref_mut() {
            src.gravity = Some(g);
        }
        Ok(self)
    }

    /// The armature of each velocity coordinate (reflected rotor inertia, kg·m² or
    /// kg; 0 unless set by [`ModelBuilder::armature`] or [`Model::with_armature`]).
    pub fn armature(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.bodies.iter().map(|b| b.armature)
    }

    /// The viscous damping coefficient of each velocity coordinate (`nv`; N·m·s/rad or
    /// N·s/m, URDF `<dynamics damping>`, 0 where none is given; a multi-axis joint's
    /// value on each of its axes): [`JointDynamics::damping`]. Description only: `A`,
    /// `b`, `g`, RNEA and ABA are rigid-body and ignore it; the testbed applies it with
    /// `TestbedOptions::joint_dynamics`.
    pub fn damping(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.axes
            .iter()
            .map(|a| self.joints[a.joint].dynamics.damping)
    }

    /// The dry (Coulomb) friction of each velocity coordinate (`nv`; N·m or N, URDF
    /// `<dynamics friction>`, 0 where none is given): [`JointDynamics::friction`],
    /// ignored by the rigid-body algorithms as [`Model::damping`] is.
    pub fn friction(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.axes
            .iter()
            .map(|a| self.joints[a.joint].dynamics.friction)
    }

    /// A copy of the model with armature `values` (one per velocity coordinate; kept
    /// by [`Model::to_builder`]). Each must be finite, in `[0, 1e6]`.
    pub fn with_armature(mut self, values: &[f64]) -> Result<Self> {
        if values.len() != self.dof() {
            return Err(Error::Dimension {
                argument: "armature",
                expected: self.dof().to_string(),
                actual: values.len().to_string(),
            });
        }
        for (k, &x) in values.iter().enumerate() {
            builder::check_armature(&self.axes[k].name, x)?;
        }
        for (b, &x) in self.bodies.iter_mut().zip(values) {
            b.armature = x;
        }
        if let Some(src) = self.source.as_deref_mut() {
            src.armature = self
                .axes
                .iter()
                .zip(values)
                .map(|(a, &x)| (a.name.clone(), x))
                .collect();
        }
        Ok(self)
    }

    /// A new model with payload `name` attached to link `frame` (see
    /// [`ModelBuilder::attach_payload`]): rebuilt from this model's description, so it
    /// allocates; not for a control loop's hot path.
    pub fn with_payload(&self, name: &str, frame: &str, inertia: LinkInertia) -> Result<Model> {
        self.to_builder()?
            .attach_payload(name, frame, inertia)
            .build()
    }

    /// A new model with payload `name` detached.
    pub fn without_payload(&self, name: &str) -> Result<Model> {
        self.to_builder()?.detach_payload(name)?.build()
    }

    /// The attached payloads' names.
    pub fn payload_names(&self) -> Vec<String> {
        self.source
            .as_deref()
            .map(|s| s.payloads.clone())
            .unwrap_or_default()
    }

    /// Velocity limits, one per velocity coordinate (`nv`; `+inf` where the URDF gives
    /// none, and on the axes of floating, planar and spherical joints).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }

    /// Effort (force or torque) limits, one per velocity coordinate (`nv`; `+inf` where
    /// none is given — [`Model::missing_effort_limits`] lists those joints, and a
    /// warning of [`Model::warnings`] names them).
    pub fn effort_limits(&self) -> &[f64] {
        &self.effort_limits
    }

    /// The one-axis joints (revolute, continuous, prismatic) that have no effort limit.
    pub fn missing_effort_limits(&self) -> impl Iterator<Item = &str> + '_ {
        self.joints
            .iter()
            .filter(|j| j.nv == 1 && !j.limits.has_effort())
            .map(|j| j.name.as_str())
    }

    /// Lower position limits, one per velocity coordinate (`nv`): the joint angle's or
    /// displacement's (`-inf` for continuous joints and the axes of floating, planar and
    /// spherical joints, which have no bound).
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    /// Upper position limits, one per velocity coordinate (`nv`; `+inf` where unbounded).
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    /// Mass and centre-of-mass position (body frame) of body `k`, and its rotational
    /// inertia about the centre of mass in the body frame.
    ///
    /// # Panics
    /// If `k` is out of range (`k ≥ nv`).
    pub fn body_inertia(&self, k: usize) -> LinkInertia {
        let b = &self.bodies[k];
        LinkInertia::new(b.mass, b.com, b.inertia)
    }

    /// Total mass of the moving bodies.
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Mass of the links rigidly attached to the fixed base (not in the dynamics).
    pub fn base_mass(&self) -> f64 {
        self.base_mass
    }

    /// Name of the root link (the fixed base, which defines the world frame).
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// The named configuration `name` (`nq` entries): an MJCF keyframe, MJCF's `qpos0`,
    /// or one given to [`ModelBuilder::named_configuration`].
    pub fn named_configuration(&self, name: &str) -> Result<&[f64]> {
        self.named_configurations
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, q)| q.as_slice())
            .ok_or_else(|| Error::UnknownName {
                kind: "named configuration",
                name: name.to_string(),
            })
    }

    /// The names of the named configurations, in the order given.
    pub fn named_configuration_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.named_configurations.iter().map(|(n, _)| n.as_str())
    }

    /// Problems found while loading that did not prevent it (each names the element).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// The largest position of a floating or planar joint accepted in `q` (m): the algorithms
/// work about the world origin, so they lose accuracy as the square of the distance
/// from it; within this bound `A`, `J` and `g` keep 1e-9 relative accuracy
/// (`tests/hostile.rs` measures it at the bound).
pub const MAX_BASE_POSITION: f64 = 1e3;

/// The largest gravity component accepted (m/s²): a thousand times the Sun's surface
/// gravity; beyond it `g(q)`, ABA and the potential energy overflow on heavy robots.
pub const MAX_GRAVITY: f64 = 1e6;

/// `Ok` for a finite gravity vector within ±[`MAX_GRAVITY`].
pub(crate) fn check_gravity(g: &Vector3<f64>) -> Result<()> {
    if let Some(i) = g
        .iter()
        .position(|x| !(x.is_finite() && x.abs() <= MAX_GRAVITY))
    {
        return Err(Error::InvalidState {
            what: format!(
                "gravity component {i} is {}, not a finite value within ±{MAX_GRAVITY:e} m/s²",
                crate::error::short(g[i])
            ),
        });
    }
    Ok(())
}

/// The suffixes of a joint's configuration coordinates' names (none for a one-number
/// joint, named by the joint alone).
fn configuration_parts(kind: JointKind) -> &'static [&'static str] {
    match kind {
        JointKind::Floating => &["x", "y", "z", "qx", "qy", "qz", "qw"],
        JointKind::Planar => &["x", "y", "cos", "sin"],
        JointKind::Spherical => &["qx", "qy", "qz", "qw"],
        JointKind::Continuous => &["cos", "sin"],
        JointKind::Revolute | JointKind::Prismatic => &[],
    }
}
