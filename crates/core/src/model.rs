//! The immutable robot description: a kinematic tree of one-degree-of-freedom joints
//! (revolute, continuous, prismatic) with fixed links merged into their moving parent.
//!
//! * **Coordinates.** One coordinate per moving joint. The order is a depth-first
//!   pre-order walk of the tree from the root link, children taken in the order their
//!   joints are declared (in the URDF file or to the builder). A parent joint therefore
//!   always comes before its children, and each subtree is a contiguous index range.
//! * **Bodies.** Body `k` is the rigid body moved by joint `k`: its child link plus every
//!   link attached to it through fixed joints, with their inertias merged exactly
//!   (parallel-axis theorem, rotated tensors).
//! * **Frames.** Every link keeps a named frame, placed rigidly on its body (or on the
//!   fixed base). Operational points are frames plus an optional offset.
//! * **Base.** The root link is the fixed base and defines the world frame; its own
//!   inertia does not enter the dynamics (it is reported by [`Model::base_mass`]).

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::spatial::axis_angle;

/// Marker for "no parent body": the fixed base.
pub(crate) const NO_PARENT: usize = usize::MAX;

/// The kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis without position limits (one angle coordinate).
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// `true` for prismatic joints.
    pub fn is_prismatic(self) -> bool {
        matches!(self, JointKind::Prismatic)
    }

    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// Joint limits, in SI units (rad, m, rad/s, m/s, N·m, N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower position limit (`-inf` when unbounded).
    pub lower: f64,
    /// Upper position limit (`+inf` when unbounded).
    pub upper: f64,
    /// Velocity limit (`+inf` when not given).
    pub velocity: f64,
    /// Effort limit (`+inf` when not given).
    pub effort: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self::unbounded()
    }
}

impl Limits {
    /// No limit of any kind.
    pub fn unbounded() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }

    /// Position limits only.
    pub fn position(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            ..Self::unbounded()
        }
    }

    /// `true` when both position limits are finite.
    pub fn is_bounded(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }
}

/// A URDF `<mimic>` relation: `q = multiplier · q_master + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The name of the joint mimicked.
    pub joint: String,
    /// Multiplier (URDF default 1).
    pub multiplier: f64,
    /// Offset (URDF default 0).
    pub offset: f64,
}

/// What to do with joints that carry a `<mimic>` tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MimicPolicy {
    /// Give the mimic joint its own coordinate, ignoring the coupling (as Pinocchio does
    /// by default). A warning naming the joint is recorded in [`Model::warnings`].
    #[default]
    Independent,
    /// Treat the mimic joint as fixed at `offset` (its value when the master is at 0).
    Lock,
    /// Refuse the model with an error naming the joint.
    Refuse,
}

/// What to do with inertia tensors that are positive semidefinite but violate the
/// triangle inequality of principal moments (`I₁ + I₂ ≥ I₃`), which no physical body
/// has but many published URDFs do. Tensors with a negative eigenvalue are always refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertiaPolicy {
    /// Accept, and record a warning naming the link in [`Model::warnings`].
    #[default]
    Warn,
    /// Refuse the model with an error naming the link.
    Refuse,
}

/// A moving joint of the model, as declared in the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Joint kind.
    pub kind: JointKind,
    /// Unit axis in the child link's frame.
    pub axis: Vector3<f64>,
    /// Limits.
    pub limits: Limits,
    /// Parent link name.
    pub parent_link: String,
    /// Child link name.
    pub child_link: String,
    /// Placement of the child link frame in the parent link frame at `q = 0`.
    pub origin: Isometry3<f64>,
    /// The `<mimic>` relation, when the URDF gives one (see [`MimicPolicy`]).
    pub mimic: Option<Mimic>,
}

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

/// Mass properties of a link in its own frame: URDF's `<inertial>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the link frame (kg·m²).
    pub inertia: Matrix3<f64>,
}

impl LinkInertia {
    /// A point mass at `com`.
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia: Matrix3::zeros(),
        }
    }

    /// Mass, centre of mass and inertia about the centre of mass in the link frame.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self { mass, com, inertia }
    }

    /// URDF form: `<origin xyz rpy>` of the inertial frame and the six tensor entries
    /// in that frame. The tensor is rotated into the link frame: `R I Rᵀ`.
    pub fn from_urdf(
        mass: f64,
        xyz: Vector3<f64>,
        rpy: Vector3<f64>,
        ixx: f64,
        ixy: f64,
        ixz: f64,
        iyy: f64,
        iyz: f64,
        izz: f64,
    ) -> Self {
        let r = crate::spatial::rpy_to_matrix(rpy.x, rpy.y, rpy.z);
        let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        Self {
            mass,
            com: xyz,
            inertia: r * i * r.transpose(),
        }
    }

    /// A solid box of `size` (full edge lengths) centred at `com`, axes along the link's.
    pub fn solid_box(mass: f64, com: Vector3<f64>, size: Vector3<f64>) -> Self {
        let (a, b, c) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let k = mass / 12.0;
        Self {
            mass,
            com,
            inertia: Matrix3::from_diagonal(&Vector3::new(k * (b + c), k * (a + c), k * (a + b))),
        }
    }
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
    /// Mass.
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body frame.
    pub inertia: Matrix3<f64>,
}

/// The immutable model. Build it with [`Model::from_urdf_file`],
/// [`Model::from_urdf_str`] or [`ModelBuilder`], then make a
/// [`Data`](crate::Data) workspace from it.
///
/// Internally each body frame has its joint axis along its local `z`; joint motion is
/// `Rz(q)` or a translation along `z`. Link frames keep the URDF orientation.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) frame_index: HashMap<String, usize>,
    pub(crate) joint_index: HashMap<String, usize>,
    /// Last body of each body's subtree (pre-order makes subtrees contiguous).
    pub(crate) subtree_end: Vec<usize>,
    /// Support chain of each body, root first, inclusive.
    pub(crate) supports: Vec<Vec<usize>>,
    /// `true` for bodies with a child other than the next body (branch points).
    pub(crate) branches: Vec<bool>,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) warnings: Vec<String>,
    pub(crate) base_mass: f64,
    pub(crate) root_link: String,
    /// The description the model was built from (`None` for derived sub-models).
    pub(crate) source: Option<Box<ModelBuilder>>,
}

impl Model {
    /// The robot's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of degrees of freedom `n` (one coordinate per moving joint).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints in coordinate order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Joint names in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The coordinate index of a moving joint.
    pub fn joint_index(&self, name: &str) -> Result<usize> {
        self.joint_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownName {
                kind: "joint",
                name: name.to_string(),
            })
    }

    /// All frames (one per URDF link), in declaration order of the tree walk.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Frame names.
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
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
    pub fn frame_placement(&self, id: usize) -> Isometry3<f64> {
        let f = &self.frames[id];
        iso(&f.rot, &f.pos)
    }

    /// Parent body of body `k` (`None` for the base). Body `k` is moved by joint `k`.
    pub fn parent(&self, k: usize) -> Option<usize> {
        let p = self.bodies[k].parent;
        (p != NO_PARENT).then_some(p)
    }

    /// Fixed placement of body `k`'s frame in its parent body's frame (or in the world
    /// for a root body) at `q = 0`: rotation and position. Body frames have their joint
    /// axis along local `z`.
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
    pub fn support(&self, k: usize) -> &[usize] {
        &self.supports[k]
    }

    /// `true` when joint `a` is joint `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, b: usize) -> bool {
        a <= b && b <= self.subtree_end[a]
    }

    /// Last joint index of the subtree rooted at joint `k` (subtrees are contiguous).
    pub fn subtree_end(&self, k: usize) -> usize {
        self.subtree_end[k]
    }

    /// Gravity acceleration in the world frame (default `(0, 0, −9.81)`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// A copy of the model with another gravity vector.
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = g;
        self
    }

    /// Lower position limits in coordinate order (`-inf` for continuous joints).
    pub fn lower_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.lower).collect()
    }

    /// Upper position limits in coordinate order (`+inf` for continuous joints).
    pub fn upper_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.upper).collect()
    }

    /// Mass and centre-of-mass position (body frame) of body `k`, and its rotational
    /// inertia about the centre of mass in the body frame.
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

    /// Problems found while loading that did not prevent it (each names the element).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// A configuration in the middle of the joint limits (0 for unbounded joints).
    pub fn neutral(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                if j.limits.is_bounded() {
                    0.5 * (j.limits.lower + j.limits.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

pub(crate) fn iso(r: &Matrix3<f64>, p: &Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    Isometry3::from_parts(Translation3::from(*p), rot)
}

/// The kind of a joint given to the builder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointSpecKind {
    /// A moving joint.
    Moving(JointKind),
    /// A rigid connection.
    Fixed,
}

/// A joint as given to [`ModelBuilder::joint`].
#[derive(Debug, Clone)]
pub struct JointSpec {
    /// Joint name.
    pub name: String,
    /// Moving kind or fixed.
    pub kind: JointSpecKind,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Rotation of the child link frame in the parent link frame at `q = 0`.
    pub origin_rot: Matrix3<f64>,
    /// Position of the child link frame in the parent link frame.
    pub origin_pos: Vector3<f64>,
    /// Axis in the child frame (normalized at build time; zero is an error).
    pub axis: Vector3<f64>,
    /// Limits (ignored for fixed joints; position limits ignored for continuous ones).
    pub limits: Limits,
    /// Mimic relation.
    pub mimic: Option<Mimic>,
}

impl JointSpec {
    fn new(name: &str, kind: JointSpecKind, parent: &str, child: &str) -> Self {
        Self {
            name: name.to_string(),
            kind,
            parent: parent.to_string(),
            child: child.to_string(),
            origin_rot: Matrix3::identity(),
            origin_pos: Vector3::zeros(),
            axis: Vector3::z(),
            limits: Limits::unbounded(),
            mimic: None,
        }
    }

    /// A revolute joint about `z` with no limits (set them with [`JointSpec::limits`]).
    pub fn revolute(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Revolute),
            parent,
            child,
        )
    }

    /// A continuous joint about `z`.
    pub fn continuous(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Continuous),
            parent,
            child,
        )
    }

    /// A prismatic joint along `z`.
    pub fn prismatic(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Prismatic),
            parent,
            child,
        )
    }

    /// A fixed joint.
    pub fn fixed(name: &str, parent: &str, child: &str) -> Self {
        Self::new(name, JointSpecKind::Fixed, parent, child)
    }

    /// Sets the origin from a translation and URDF roll–pitch–yaw angles.
    pub fn origin(mut self, xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        self.origin_pos = Vector3::from(xyz);
        self.origin_rot = crate::spatial::rpy_to_matrix(rpy[0], rpy[1], rpy[2]);
        self
    }

    /// Sets the joint axis (in the child frame).
    pub fn axis(mut self, axis: [f64; 3]) -> Self {
        self.axis = Vector3::from(axis);
        self
    }

    /// Sets the limits.
    pub fn limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }

    /// Sets the mimic relation.
    pub fn mimic(mut self, mimic: Mimic) -> Self {
        self.mimic = Some(mimic);
        self
    }
}

/// Programmatic construction of a [`Model`], also used by the URDF loader.
///
/// ```
/// use opspace_core::{ModelBuilder, JointSpec, LinkInertia, Limits};
/// use nalgebra::Vector3;
/// let model = ModelBuilder::new("pendulum")
///     .link("base", None)
///     .link("arm", Some(LinkInertia::point_mass(1.0, Vector3::new(0.0, 0.0, -1.0))))
///     .joint(JointSpec::revolute("hinge", "base", "arm").axis([0.0, 1.0, 0.0])
///         .limits(Limits::position(-1.0, 1.0)))
///     .build()
///     .unwrap();
/// assert_eq!(model.dof(), 1);
/// ```
#[derive(Debug, Clone, Default)]
pub struct ModelBuilder {
    name: String,
    links: Vec<(String, Option<LinkInertia>)>,
    joints: Vec<JointSpec>,
    locked: Vec<(String, f64)>,
    mimic_policy: MimicPolicy,
    inertia_policy: InertiaPolicy,
    gravity: Option<Vector3<f64>>,
    floating: bool,
    warnings: Vec<String>,
}

impl ModelBuilder {
    /// An empty robot.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            ..Default::default()
        }
    }

    /// Adds a link; `None` is a massless link (URDF: no `<inertial>`).
    pub fn link(mut self, name: &str, inertia: Option<LinkInertia>) -> Self {
        self.links.push((name.to_string(), inertia));
        self
    }

    /// Adds a joint.
    pub fn joint(mut self, joint: JointSpec) -> Self {
        self.joints.push(joint);
        self
    }

    /// Locks a moving joint at `value`: it becomes a fixed joint at that position (the
    /// way to drop gripper fingers, say). Unknown names are an error at build time.
    pub fn lock_joint(mut self, name: &str, value: f64) -> Self {
        self.locked.push((name.to_string(), value));
        self
    }

    /// Sets the mimic-joint policy (default [`MimicPolicy::Independent`]).
    pub fn mimic_policy(mut self, policy: MimicPolicy) -> Self {
        self.mimic_policy = policy;
        self
    }

    /// Sets the inertia policy (default [`InertiaPolicy::Warn`]).
    pub fn inertia_policy(mut self, policy: InertiaPolicy) -> Self {
        self.inertia_policy = policy;
        self
    }

    /// Gives the root link a floating base (default: fixed). The root is then carried by
    /// six joints in front of all others, in this order: `floating_base_x`, `_y`, `_z`
    /// (prismatic along the world axes) and `floating_base_yaw`, `_pitch`, `_roll`
    /// (continuous, about z, y′, x″: ZYX Euler angles of the root in the world), through
    /// five massless links `floating_base_link_1..5` from a new fixed link
    /// `floating_base_origin` (the world frame). The
    /// root link's own inertia then enters the dynamics. Minimal coordinates: the
    /// representation is singular at pitch = ±π/2 (gimbal lock), where `A(q)` loses rank.
    pub fn floating_base(mut self, floating: bool) -> Self {
        self.floating = floating;
        self
    }

    /// Sets gravity (default `(0, 0, −9.81)`).
    pub fn gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = Some(g);
        self
    }

    pub(crate) fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// Validates the description and builds the model.
    pub fn build(self) -> Result<Model> {
        build(self)
    }
}

fn invalid(kind: &'static str, name: &str, reason: impl Into<String>) -> Error {
    Error::InvalidElement {
        kind,
        name: name.to_string(),
        reason: reason.into(),
    }
}

fn check_inertia(
    name: &str,
    li: &LinkInertia,
    policy: InertiaPolicy,
    warnings: &mut Vec<String>,
) -> Result<()> {
    if !li.mass.is_finite() || li.com.iter().any(|x| !x.is_finite()) {
        return Err(invalid(
            "link",
            name,
            "mass or centre of mass is not finite",
        ));
    }
    if li.mass < 0.0 {
        return Err(invalid("link", name, format!("negative mass {}", li.mass)));
    }
    if li.inertia.iter().any(|x| !x.is_finite()) {
        return Err(invalid("link", name, "inertia tensor is not finite"));
    }
    let sym = (li.inertia - li.inertia.transpose()).abs().max();
    let scale = li.inertia.abs().max();
    if sym > 1e-9 * scale.max(1e-300) {
        return Err(invalid("link", name, "inertia tensor is not symmetric"));
    }
    let eig = nalgebra::SymmetricEigen::new(li.inertia).eigenvalues;
    let tol = 1e-12 + 1e-9 * scale;
    let (emin, emax) = (eig.min(), eig.max());
    if emin < -tol {
        return Err(invalid(
            "link",
            name,
            format!(
                "inertia tensor is not positive semidefinite (principal moments {:.6e}, {:.6e}, {:.6e})",
                eig[0], eig[1], eig[2]
            ),
        ));
    }
    let sum = eig[0] + eig[1] + eig[2];
    if emax > 0.5 * sum + tol {
        let msg = format!(
            "inertia violates the triangle inequality: principal moments {:.6e}, {:.6e}, {:.6e} (largest exceeds the sum of the other two)",
            eig[0], eig[1], eig[2]
        );
        match policy {
            InertiaPolicy::Refuse => return Err(invalid("link", name, msg)),
            InertiaPolicy::Warn => warnings.push(format!("link '{name}': {msg}")),
        }
    }
    if li.mass == 0.0 && scale > 0.0 {
        warnings.push(format!(
            "link '{name}': zero mass with a nonzero rotational inertia"
        ));
    }
    Ok(())
}

/// Rotation `C` with `C ẑ = a` for a unit `a`.
fn align_z_to(a: &Vector3<f64>) -> Matrix3<f64> {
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

#[derive(Clone, Default)]
struct Accum {
    m: f64,
    h: Vector3<f64>,
    i: Matrix3<f64>,
}

fn checked_limits(j: &JointSpec, k: JointKind, warnings: &mut Vec<String>) -> Result<Limits> {
    let mut limits = j.limits;
    if k == JointKind::Continuous {
        limits.lower = f64::NEG_INFINITY;
        limits.upper = f64::INFINITY;
    } else if limits.lower.is_nan() || limits.upper.is_nan() {
        return Err(invalid("joint", &j.name, "position limit is NaN"));
    } else if limits.lower > limits.upper {
        return Err(invalid(
            "joint",
            &j.name,
            format!(
                "lower limit {} is above upper limit {}",
                limits.lower, limits.upper
            ),
        ));
    } else if limits.lower == limits.upper {
        warnings.push(format!(
            "joint '{}': lower and upper limits are equal ({}); treated as unbounded",
            j.name, limits.lower
        ));
        limits.lower = f64::NEG_INFINITY;
        limits.upper = f64::INFINITY;
    }
    if limits.velocity <= 0.0 || limits.velocity.is_nan() {
        limits.velocity = f64::INFINITY;
    }
    if limits.effort <= 0.0 || limits.effort.is_nan() {
        limits.effort = f64::INFINITY;
    }
    Ok(limits)
}

fn build(b: ModelBuilder) -> Result<Model> {
    let source = Box::new(b.clone());
    let b = if b.floating {
        with_floating_root(b)?
    } else {
        b
    };
    let mut model = build_from(b)?;
    model.source = Some(source);
    Ok(model)
}

/// The description with a six-joint floating base in front of the root link.
fn with_floating_root(mut b: ModelBuilder) -> Result<ModelBuilder> {
    let children: std::collections::HashSet<&str> =
        b.joints.iter().map(|j| j.child.as_str()).collect();
    let roots: Vec<String> = b
        .links
        .iter()
        .map(|(n, _)| n.clone())
        .filter(|n| !children.contains(n.as_str()))
        .collect();
    let [root] = roots.as_slice() else {
        return Err(Error::InvalidTree {
            reason: format!(
                "a floating base needs exactly one root link, found {}",
                roots.len()
            ),
        });
    };
    let names = [
        "floating_base_origin",
        "floating_base_link_1",
        "floating_base_link_2",
        "floating_base_link_3",
        "floating_base_link_4",
        "floating_base_link_5",
    ];
    for n in names {
        if b.links.iter().any(|(l, _)| l == n) {
            return Err(Error::InvalidElement {
                kind: "link",
                name: n.to_string(),
                reason: "the name is reserved by the floating base".into(),
            });
        }
    }
    let mut links: Vec<(String, Option<LinkInertia>)> =
        names.iter().map(|n| (n.to_string(), None)).collect();
    links.append(&mut b.links);
    b.links = links;
    let chain = [
        names[0],
        names[1],
        names[2],
        names[3],
        names[4],
        names[5],
        root.as_str(),
    ];
    let specs = [
        JointSpec::prismatic("floating_base_x", chain[0], chain[1]).axis([1.0, 0.0, 0.0]),
        JointSpec::prismatic("floating_base_y", chain[1], chain[2]).axis([0.0, 1.0, 0.0]),
        JointSpec::prismatic("floating_base_z", chain[2], chain[3]).axis([0.0, 0.0, 1.0]),
        JointSpec::continuous("floating_base_yaw", chain[3], chain[4]).axis([0.0, 0.0, 1.0]),
        JointSpec::continuous("floating_base_pitch", chain[4], chain[5]).axis([0.0, 1.0, 0.0]),
        JointSpec::continuous("floating_base_roll", chain[5], chain[6]).axis([1.0, 0.0, 0.0]),
    ];
    for j in &specs {
        if b.joints.iter().any(|o| o.name == j.name) {
            return Err(Error::InvalidElement {
                kind: "joint",
                name: j.name.clone(),
                reason: "the name is reserved by the floating base".into(),
            });
        }
    }
    let mut joints: Vec<JointSpec> = specs.into_iter().collect();
    joints.append(&mut b.joints);
    b.joints = joints;
    b.floating = false;
    Ok(b)
}

fn build_from(mut b: ModelBuilder) -> Result<Model> {
    if b.links.is_empty() {
        return Err(Error::InvalidTree {
            reason: "the robot has no links".into(),
        });
    }
    let mut link_index: HashMap<String, usize> = HashMap::new();
    for (i, (name, _)) in b.links.iter().enumerate() {
        if link_index.insert(name.clone(), i).is_some() {
            return Err(invalid("link", name, "declared more than once"));
        }
    }
    let mut warnings = std::mem::take(&mut b.warnings);
    for (name, li) in &b.links {
        if let Some(li) = li {
            check_inertia(name, li, b.inertia_policy, &mut warnings)?;
        }
    }
    let mut seen_joint: HashMap<String, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; b.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); b.links.len()];
    for (ji, j) in b.joints.iter().enumerate() {
        if seen_joint.insert(j.name.clone(), ji).is_some() {
            return Err(invalid("joint", &j.name, "declared more than once"));
        }
        let p = *link_index.get(&j.parent).ok_or_else(|| {
            invalid(
                "joint",
                &j.name,
                format!("parent link '{}' does not exist", j.parent),
            )
        })?;
        let c = *link_index.get(&j.child).ok_or_else(|| {
            invalid(
                "joint",
                &j.name,
                format!("child link '{}' does not exist", j.child),
            )
        })?;
        if p == c {
            return Err(invalid(
                "joint",
                &j.name,
                "parent and child are the same link",
            ));
        }
        if let Some(other) = parent_joint[c] {
            return Err(Error::InvalidTree {
                reason: format!(
                    "link '{}' is the child of several joints ('{}' and '{}')",
                    j.child, b.joints[other].name, j.name
                ),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
        if j.origin_pos.iter().any(|x| !x.is_finite())
            || j.origin_rot.iter().any(|x| !x.is_finite())
        {
            return Err(invalid("joint", &j.name, "origin is not finite"));
        }
    }
    for (name, _) in &b.locked {
        match seen_joint.get(name) {
            None => {
                return Err(Error::UnknownName {
                    kind: "joint",
                    name: name.clone(),
                })
            }
            Some(&ji) if b.joints[ji].kind == JointSpecKind::Fixed => {
                return Err(invalid("joint", name, "cannot lock a fixed joint"))
            }
            _ => {}
        }
    }
    let roots: Vec<usize> = (0..b.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    if roots.is_empty() {
        return Err(Error::InvalidTree {
            reason: "no root link: the joints form a cycle".into(),
        });
    }
    if roots.len() > 1 {
        let names: Vec<&str> = roots.iter().map(|&l| b.links[l].0.as_str()).collect();
        return Err(Error::InvalidTree {
            reason: format!(
                "several root links (links that are no joint's child): {}",
                names.join(", ")
            ),
        });
    }
    let root = roots[0];

    // Depth-first pre-order walk.
    let mut joints: Vec<Joint> = Vec::new();
    let mut bodies: Vec<Body> = Vec::new();
    let mut accum: Vec<Accum> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut visited = vec![false; b.links.len()];
    let mut base_mass = 0.0;
    // Stack entries: (link, body it hangs on, rotation and position of the link frame in
    // that body's frame, the moving joint that connects it, if any). Bodies are numbered
    // when popped so that the numbering is a depth-first pre-order.
    struct Pending {
        joint: usize,
        kind: JointKind,
        axis: Vector3<f64>,
        limits: Limits,
    }
    type Entry = (usize, usize, Matrix3<f64>, Vector3<f64>, Option<Pending>);
    let mut stack: Vec<Entry> =
        vec![(root, NO_PARENT, Matrix3::identity(), Vector3::zeros(), None)];
    while let Some((link, parent_body, lrot, lpos, moving)) = stack.pop() {
        visited[link] = true;
        let (body, rot, pos) = match moving {
            None => (parent_body, lrot, lpos),
            Some(p) => {
                let j = &b.joints[p.joint];
                let c = align_z_to(&p.axis);
                let tree_rot = lrot * c;
                let id = bodies.len();
                joints.push(Joint {
                    name: j.name.clone(),
                    kind: p.kind,
                    axis: p.axis,
                    limits: p.limits,
                    parent_link: j.parent.clone(),
                    child_link: j.child.clone(),
                    origin: iso(&j.origin_rot, &j.origin_pos),
                    mimic: j.mimic.clone(),
                });
                bodies.push(Body {
                    parent: parent_body,
                    tree_rot,
                    tree_rot_identity: (tree_rot - Matrix3::identity()).abs().max() == 0.0,
                    tree_pos: lpos,
                    prismatic: p.kind.is_prismatic(),
                    mass: 0.0,
                    com: Vector3::zeros(),
                    inertia: Matrix3::zeros(),
                });
                accum.push(Accum::default());
                (id, c.transpose(), Vector3::zeros())
            }
        };
        let (lname, li) = &b.links[link];
        frames.push(Frame {
            name: lname.clone(),
            body: (body != NO_PARENT).then_some(body),
            rot,
            pos,
        });
        if let Some(li) = li {
            if body == NO_PARENT {
                base_mass += li.mass;
            } else {
                let c = pos + rot * li.com;
                let ic = rot * li.inertia * rot.transpose();
                let si = crate::spatial::SpatialInertia::from_com(li.mass, &c, &ic);
                let a = &mut accum[body];
                a.m += si.m;
                a.h += si.h;
                a.i += si.i;
            }
        }
        // Push children in reverse so that the first declared is visited first.
        for &ji in children[link].iter().rev() {
            let j = &b.joints[ji];
            let child = link_index[&j.child];
            let locked = b.locked.iter().find(|(n, _)| *n == j.name).map(|x| x.1);
            let mut lock_value = locked;
            if let (JointSpecKind::Moving(_), Some(m)) = (j.kind, &j.mimic) {
                match b.mimic_policy {
                    MimicPolicy::Refuse => {
                        return Err(Error::Unsupported {
                            name: j.name.clone(),
                            reason: format!(
                                "mimics joint '{}'; mimic couplings are not modelled (choose MimicPolicy::Independent or Lock)",
                                m.joint
                            ),
                        })
                    }
                    MimicPolicy::Lock => {
                        if lock_value.is_none() {
                            lock_value = Some(m.offset);
                        }
                    }
                    MimicPolicy::Independent => {
                        if locked.is_none() {
                            warnings.push(format!(
                                "joint '{}': mimics '{}'; given its own coordinate, the coupling is not enforced",
                                j.name, m.joint
                            ));
                        }
                    }
                }
            }
            let axis = if let JointSpecKind::Moving(_) = j.kind {
                let n = j.axis.norm();
                if !n.is_finite() || n < 1e-12 {
                    return Err(invalid("joint", &j.name, "axis is zero or not finite"));
                }
                j.axis / n
            } else {
                Vector3::z()
            };
            let (mut orot, mut opos) = (j.origin_rot, j.origin_pos);
            let mut kind = j.kind;
            if let (JointSpecKind::Moving(k), Some(v)) = (j.kind, lock_value) {
                if k.is_prismatic() {
                    opos += orot * axis * v;
                } else {
                    orot *= axis_angle(&axis, v);
                }
                kind = JointSpecKind::Fixed;
            }
            let crot = rot * orot;
            let cpos = pos + rot * opos;
            match kind {
                JointSpecKind::Fixed => stack.push((child, body, crot, cpos, None)),
                JointSpecKind::Moving(k) => {
                    let limits = checked_limits(j, k, &mut warnings)?;
                    stack.push((
                        child,
                        body,
                        crot,
                        cpos,
                        Some(Pending {
                            joint: ji,
                            kind: k,
                            axis,
                            limits,
                        }),
                    ));
                }
            }
        }
    }
    if let Some(l) = visited.iter().position(|v| !v) {
        return Err(Error::InvalidTree {
            reason: format!(
                "link '{}' is not connected to the root '{}' (the joints form a cycle)",
                b.links[l].0, b.links[root].0
            ),
        });
    }
    // Inertias: (m, h, I about body origin) → (m, c, I_c).
    for (body, a) in bodies.iter_mut().zip(accum.iter()) {
        body.mass = a.m;
        if a.m > 0.0 {
            let c = a.h / a.m;
            let cc = c.dot(&c);
            let mut ic = a.i;
            for r in 0..3 {
                for s in 0..3 {
                    ic[(r, s)] += a.m * c[r] * c[s];
                }
                ic[(r, r)] -= a.m * cc;
            }
            body.com = c;
            body.inertia = 0.5 * (ic + ic.transpose());
        } else {
            body.inertia = a.i;
        }
    }
    Ok(assemble(
        b.name,
        joints,
        bodies,
        frames,
        b.gravity.unwrap_or(Vector3::new(0.0, 0.0, -9.81)),
        warnings,
        base_mass,
        b.links[root].0.clone(),
    ))
}

/// Derives the lookup tables of a model from its bodies, joints and frames.
fn assemble(
    name: String,
    joints: Vec<Joint>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    gravity: Vector3<f64>,
    warnings: Vec<String>,
    base_mass: f64,
    root_link: String,
) -> Model {
    let n = bodies.len();
    let mut subtree_end: Vec<usize> = (0..n).collect();
    for k in (0..n).rev() {
        let p = bodies[k].parent;
        if p != NO_PARENT && subtree_end[k] > subtree_end[p] {
            subtree_end[p] = subtree_end[k];
        }
    }
    let supports: Vec<Vec<usize>> = (0..n)
        .map(|k| {
            let mut chain = vec![k];
            let mut i = bodies[k].parent;
            while i != NO_PARENT {
                chain.push(i);
                i = bodies[i].parent;
            }
            chain.reverse();
            chain
        })
        .collect();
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
        .collect();
    let joint_index = joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.clone(), i))
        .collect();
    Model {
        name,
        joints,
        bodies,
        frames,
        frame_index,
        joint_index,
        subtree_end,
        supports,
        branches,
        gravity,
        warnings,
        base_mass,
        root_link,
        source: None,
    }
}

impl Model {
    /// The subtree rooted at joint `k` as a robot of its own, its base held fixed: the
    /// parent link of joint `k` becomes the fixed base and its frame the world frame
    /// (for the macro/mini analysis, the mini-manipulator alone, paper §3). Joints
    /// `k..=subtree_end(k)` become joints `0..`, in the same order; frames carried by
    /// those bodies keep their names, and the base link is frame 0. Gravity keeps its
    /// world vector.
    pub fn subtree_model(&self, k: usize) -> Result<Model> {
        if k >= self.dof() {
            return Err(Error::UnknownName {
                kind: "joint",
                name: format!("#{k}"),
            });
        }
        let end = self.subtree_end[k];
        let base_link = self.joints[k].parent_link.clone();
        let base_frame = &self.frames[self.frame_index[&base_link]];
        // Placement of the old parent body frame in the base link frame: the inverse of
        // the base link's placement in its body.
        let (inv_rot, inv_pos) = (
            base_frame.rot.transpose(),
            -(base_frame.rot.transpose() * base_frame.pos),
        );
        let mut bodies = Vec::with_capacity(end + 1 - k);
        for i in k..=end {
            let mut b = self.bodies[i].clone();
            if i == k {
                b.parent = NO_PARENT;
                b.tree_pos = inv_pos + inv_rot * b.tree_pos;
                b.tree_rot = inv_rot * b.tree_rot;
                b.tree_rot_identity = (b.tree_rot - Matrix3::identity()).abs().max() == 0.0;
            } else {
                b.parent -= k;
            }
            bodies.push(b);
        }
        let mut frames = vec![Frame {
            name: base_link.clone(),
            body: None,
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }];
        for f in &self.frames {
            if let Some(b) = f.body {
                if (k..=end).contains(&b) {
                    let mut f = f.clone();
                    f.body = Some(b - k);
                    frames.push(f);
                }
            }
        }
        Ok(assemble(
            format!("{}[{}..]", self.name, self.joints[k].name),
            self.joints[k..=end].to_vec(),
            bodies,
            frames,
            self.gravity,
            Vec::new(),
            0.0,
            base_link,
        ))
    }
}
