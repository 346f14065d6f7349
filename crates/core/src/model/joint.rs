//! Joints: the kinds of moving joint, their limits and `<mimic>` relations, the joints
//! of a built [`Model`](super::Model) and the joint descriptions given to the
//! [`ModelBuilder`](super::ModelBuilder).

use nalgebra::{Isometry3, Matrix3, Vector3};

/// The kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis without position limits: two coordinates
    /// `q = [cos θ, sin θ]` and one velocity (Pinocchio's `JointModelRUBZ`, the unbounded
    /// revolute joint), so that configurations pass unchanged between the two.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// A free-flyer (URDF `floating`; Pinocchio's `JointModelFreeFlyer`): seven
    /// coordinates `q = [x, y, z, qx, qy, qz, qw]` (the child frame's position and unit
    /// quaternion in the parent frame) and six velocities `v = [v; ω]` in the child frame.
    /// It occupies six consecutive velocity indices, named `{name}.vx` … `{name}.wz`.
    Floating,
    /// Planar motion (URDF `planar`, the plane normal to its axis; Pinocchio's
    /// `JointModelPlanar`): `q = [x, y, cos θ, sin θ]`, `v = [vx, vy, ω]` in the child
    /// frame; three velocity indices `{name}.vx`, `.vy`, `.wz`.
    Planar,
    /// A ball joint (URDF `spherical` as pybullet writes it, MJCF `ball`; Pinocchio's
    /// `JointModelSpherical`): four coordinates `q = [qx, qy, qz, qw]` (the child frame's
    /// unit quaternion in the joint's placement frame) and three velocities `ω` in the
    /// child frame, named `{name}.wx`, `.wy`, `.wz`.
    Spherical,
}

impl JointKind {
    /// Where a joint's configuration holds positions and a unit block: `(positions, at,
    /// len)`, its first `positions` numbers positions, its numbers `at..at + len` of unit
    /// norm (`len` 0: none).
    #[inline]
    pub(crate) fn q_blocks(self) -> (usize, usize, usize) {
        match self {
            JointKind::Floating => (3, 3, 4),
            JointKind::Spherical => (0, 0, 4),
            JointKind::Planar => (2, 2, 2),
            JointKind::Continuous => (0, 0, 2),
            _ => (0, 0, 0),
        }
    }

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
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
        }
    }

    /// Number of configuration coordinates (7 floating, 4 planar or spherical, 2
    /// continuous, 1 revolute or prismatic).
    pub fn nq(self) -> usize {
        match self {
            JointKind::Floating => 7,
            JointKind::Planar | JointKind::Spherical => 4,
            JointKind::Continuous => 2,
            _ => 1,
        }
    }

    /// Number of velocity coordinates (6 floating, 3 planar or spherical, 1 otherwise).
    pub fn nv(self) -> usize {
        match self {
            JointKind::Floating => 6,
            JointKind::Planar | JointKind::Spherical => 3,
            _ => 1,
        }
    }

    /// The velocity axes of a multi-axis joint, in order: `(prismatic, local axis)`.
    pub(crate) fn axes(self) -> &'static [(bool, u8)] {
        match self {
            JointKind::Floating => &[
                (true, 0),
                (true, 1),
                (true, 2),
                (false, 0),
                (false, 1),
                (false, 2),
            ],
            JointKind::Planar => &[(true, 0), (true, 1), (false, 2)],
            JointKind::Spherical => &[(false, 0), (false, 1), (false, 2)],
            JointKind::Prismatic => &[(true, 2)],
            _ => &[(false, 2)],
        }
    }

    /// The suffixes of a multi-axis joint's velocity names.
    pub(crate) fn axis_names(self) -> &'static [&'static str] {
        match self {
            JointKind::Floating => &["vx", "vy", "vz", "wx", "wy", "wz"],
            JointKind::Planar => &["vx", "vy", "wz"],
            JointKind::Spherical => &["wx", "wy", "wz"],
            _ => &[],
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
    /// Velocity limit (`+inf` when not given: [`Limits::has_velocity`]).
    pub velocity: f64,
    /// Effort limit (`+inf` when not given: [`Limits::has_effort`]; a model lists the
    /// joints without one in [`Model::warnings`](super::Model::warnings)).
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

    /// `true` when an effort limit was given (`effort` is finite).
    pub fn has_effort(&self) -> bool {
        self.effort.is_finite()
    }

    /// `true` when a velocity limit was given (`velocity` is finite).
    pub fn has_velocity(&self) -> bool {
        self.velocity.is_finite()
    }
}

/// A joint's passive dynamics as the model file gives them (URDF `<dynamics damping
/// friction>`, MJCF `damping`, `frictionloss`, `stiffness`, `springref`), in SI units
/// per velocity coordinate. They are description, not rigid-body dynamics: `A`, `b`,
/// `g`, RNEA and ABA do not include them; the testbed applies the damping and the dry
/// friction, and a controller may compensate them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping coefficient (N·m·s/rad or N·s/m): a torque `−damping · q̇`.
    pub damping: f64,
    /// Dry (Coulomb) friction (N·m or N): a torque opposing motion, of at most this.
    pub friction: f64,
    /// Joint spring stiffness (N·m/rad or N/m; MJCF `stiffness`, 0 in URDF).
    pub stiffness: f64,
    /// The spring's rest position (MJCF `springref`, in the joint's coordinate).
    pub spring_reference: f64,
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
    /// by default). A warning naming the joint is recorded in [`Model::warnings`](super::Model::warnings).
    #[default]
    Independent,
    /// Treat the mimic joint as fixed at `offset` (its value when the master is at 0).
    Lock,
    /// Refuse the model with an error naming the joint.
    Refuse,
}

/// A moving joint of the model, as declared in the URDF, and where its coordinates sit
/// in `q` and `v` (Pinocchio's `idx_q`, `nq`, `idx_v`, `nv`).
///
/// ```
/// # use opspace_core as opspace;
/// let model = opspace::Model::from_urdf_file(
///     concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/kinova.urdf"))?;
/// let j = &model.joints()[0]; // a continuous joint: q = (cos θ, sin θ)
/// assert_eq!((j.kind, j.nq, j.nv), (opspace::JointKind::Continuous, 2, 1));
/// assert_eq!(model.nq(), 9);
/// # Ok::<(), opspace::Error>(())
/// ```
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
    /// Passive dynamics (damping, friction, spring) from the model file.
    pub dynamics: JointDynamics,
    /// Index of the joint's first configuration coordinate in `q`.
    pub idx_q: usize,
    /// Number of configuration coordinates ([`JointKind::nq`]).
    pub nq: usize,
    /// Index of the joint's first velocity coordinate in `v` (and `τ`, and the rows and
    /// columns of `A`).
    pub idx_v: usize,
    /// Number of velocity coordinates ([`JointKind::nv`]).
    pub nv: usize,
}

/// The kind of a joint given to the builder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointSpecKind {
    /// A moving joint.
    Moving(JointKind),
    /// A rigid connection.
    Fixed,
}

/// A joint as given to [`ModelBuilder::joint`](super::ModelBuilder::joint).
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
    /// Passive dynamics (damping, friction, spring).
    pub dynamics: JointDynamics,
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
            dynamics: JointDynamics::default(),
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

    /// A floating joint (a free-flyer: see [`JointKind::Floating`]).
    pub fn floating(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Floating),
            parent,
            child,
        )
    }

    /// A planar joint, its plane normal to the axis (see [`JointKind::Planar`]).
    pub fn planar(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Planar),
            parent,
            child,
        )
        .axis([0.0, 0.0, 1.0])
    }

    /// Sets the origin from a translation and URDF roll–pitch–yaw angles.
    pub fn origin(mut self, xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        self.origin_pos = Vector3::from(xyz);
        self.origin_rot = crate::math::spatial::rpy_to_matrix(rpy[0], rpy[1], rpy[2]);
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

    /// A spherical (ball) joint (see [`JointKind::Spherical`]).
    pub fn spherical(name: &str, parent: &str, child: &str) -> Self {
        Self::new(
            name,
            JointSpecKind::Moving(JointKind::Spherical),
            parent,
            child,
        )
    }

    /// Sets the passive dynamics.
    pub fn dynamics(mut self, dynamics: JointDynamics) -> Self {
        self.dynamics = dynamics;
        self
    }

    /// Sets the mimic relation.
    pub fn mimic(mut self, mimic: Mimic) -> Self {
        self.mimic = Some(mimic);
        self
    }
}
