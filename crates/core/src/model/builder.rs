//! [`ModelBuilder`]: the description of a robot, link by link and joint by joint (by
//! hand or by the URDF loader), with the edits made to it before it is compiled (locked
//! joints, armature, payloads, inertia edits, policies, the base, gravity). Compiling
//! it into a [`Model`](super::Model) (`ModelBuilder::build`) is `compile`'s.

use nalgebra::Vector3;

use super::inertia::{InertiaPolicy, LinkInertia, MAX_INERTIA};
use super::joint::{JointSpec, MimicPolicy};
use crate::error::{invalid, Error, Result};

/// How the root link is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Base {
    /// The root link is fixed and defines the world frame (its inertia is reported by
    /// [`Model::base_mass`](super::Model::base_mass) but does not enter the dynamics).
    #[default]
    Fixed,
    /// The root link is carried by a free-flyer joint `root_joint` (Pinocchio's
    /// `JointModelFreeFlyer`: `q = [x, y, z, qx, qy, qz, qw]`, `v = [v; ω]` in the root
    /// link's frame) from a new fixed link `floating_base_origin` (the world frame); the
    /// root link's own inertia then enters the dynamics. No orientation is singular.
    Floating,
}

/// The order of the coordinates: a depth-first pre-order walk of the tree from the root,
/// each link's children taken in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointOrder {
    /// Children sorted by joint name (byte-wise), as Pinocchio (through urdfdom's
    /// name-ordered joint map) numbers them: `q`, `v` and `τ` pass between the two
    /// unchanged.
    #[default]
    ByName,
    /// Children in the order their joints are declared (in the file or to the builder).
    Declared,
}

/// A configuration given joint by joint: each joint's name and its `q` entries.
pub type JointValues = Vec<(String, Vec<f64>)>;

/// Programmatic construction of a [`Model`](super::Model), also used by the URDF loader.
///
/// ```
/// # use opspace_core as opspace;
/// use opspace::{ModelBuilder, JointSpec, LinkInertia, Limits};
/// use opspace::nalgebra::Vector3;
/// let model = ModelBuilder::new("pendulum")
///     .link("base", None)
///     .link("arm", Some(LinkInertia::point_mass(1.0, Vector3::new(0.0, 0.0, -1.0))))
///     .joint(JointSpec::revolute("hinge", "base", "arm").axis([0.0, 1.0, 0.0])
///         .limits(Limits::position(-1.0, 1.0)))
///     .build()?;
/// assert_eq!(model.dof(), 1);
/// # Ok::<(), opspace::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ModelBuilder {
    pub(super) name: String,
    pub(super) links: Vec<(String, Option<LinkInertia>)>,
    pub(super) joints: Vec<JointSpec>,
    pub(super) locked: Vec<(String, f64)>,
    pub(super) armature: Vec<(String, f64)>,
    pub(super) payloads: Vec<String>,
    pub(super) link_edits: Vec<(String, LinkEdit)>,
    pub(super) mimic_policy: MimicPolicy,
    pub(super) inertia_policy: InertiaPolicy,
    pub(super) gravity: Option<Vector3<f64>>,
    pub(super) base: Base,
    pub(super) order: JointOrder,
    pub(super) warnings: Vec<String>,
    /// Named configurations: per joint, its `q` entries.
    pub(super) named: Vec<(String, JointValues)>,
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

    /// The link names, in the order they were added.
    pub fn link_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.links.iter().map(|(n, _)| n.as_str())
    }

    /// The inertia of link `name` as given, before this builder's pending scalings and
    /// replacements (a model's [`Model::to_builder`](super::Model::to_builder) has them applied); `None` for a
    /// massless or unknown link.
    pub fn link_inertia(&self, name: &str) -> Option<&LinkInertia> {
        self.links
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, li)| li.as_ref())
    }

    /// Locks a moving joint at `value` (an angle, for a continuous joint too, or a
    /// displacement): it becomes a fixed joint at that position (the way to drop gripper
    /// fingers, say). Unknown names, a value outside the joint's position limits and a
    /// joint locked twice are errors at build time. An
    /// armature set on the joint before is dropped (a locked rotor does not move); one
    /// set after is an error.
    pub fn lock_joint(mut self, name: &str, value: f64) -> Self {
        self.armature.retain(|(n, _)| n != name);
        self.locked.push((name.to_string(), value));
        self
    }

    /// Sets the armature of moving joint `name`: the reflected inertia of its actuator's
    /// rotor, `I_rotor · ratio²` (kg·m², or kg for a prismatic joint), added to `A`'s
    /// diagonal, to the joint's articulated inertia in ABA and to `τ` in RNEA
    /// (Pinocchio's `model.armature`). Later calls for the same joint replace earlier
    /// ones; an unknown, fixed or locked joint, or a negative, non-finite or larger than
    /// 1e6 value, is an error at build time.
    pub fn armature(mut self, name: &str, value: f64) -> Self {
        self.armature.retain(|(n, _)| n != name);
        self.armature.push((name.to_string(), value));
        self
    }

    /// Attaches a payload (a held object, a tool) named `name` rigidly to link `frame`:
    /// a new link `name` with mass properties `inertia` (centre of mass and inertia in
    /// `frame`'s axes and origin) on a fixed joint `{name}_joint`. It merges into the
    /// body carrying `frame` like any fixed link, becomes a frame of its own, and is
    /// checked like a URDF inertia at build time (as are its names: unique, `frame`
    /// existing).
    pub fn attach_payload(mut self, name: &str, frame: &str, inertia: LinkInertia) -> Self {
        self.links.push((name.to_string(), Some(inertia)));
        self.joints
            .push(JointSpec::fixed(&format!("{name}_joint"), frame, name));
        self.payloads.push(name.to_string());
        self
    }

    /// Detaches payload `name` (attached by [`ModelBuilder::attach_payload`]); an error
    /// names it when no such payload is attached.
    pub fn detach_payload(mut self, name: &str) -> Result<Self> {
        let Some(i) = self.payloads.iter().position(|p| p == name) else {
            return Err(Error::UnknownName {
                kind: "payload",
                name: name.to_string(),
            });
        };
        self.payloads.remove(i);
        self.links.retain(|(n, _)| n != name);
        self.joints.retain(|j| j.child != name);
        self.link_edits.retain(|(n, _)| n != name);
        Ok(self)
    }

    /// The names of the attached payloads, in the order they were attached.
    pub fn payload_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.payloads.iter().map(String::as_str)
    }

    /// Multiplies the mass and rotational inertia of link `name` by `factor` (its centre
    /// of mass unchanged) — a design variant without editing the URDF. Applied at build
    /// time, after any earlier scaling of the same link; an unknown link, a massless one
    /// or a negative or non-finite factor is an error then.
    pub fn scale_link_inertia(mut self, name: &str, factor: f64) -> Self {
        self.link_edits
            .push((name.to_string(), LinkEdit::Scale(factor)));
        self
    }

    /// Replaces the inertia of link `name` (`None`: massless) — another mass, centre of
    /// mass or inertia without editing the URDF. Applied at build time in order with
    /// [`ModelBuilder::scale_link_inertia`], and checked like a URDF inertia; an unknown
    /// link is an error then.
    pub fn set_link_inertia(mut self, name: &str, inertia: Option<LinkInertia>) -> Self {
        self.link_edits
            .push((name.to_string(), LinkEdit::Set(inertia)));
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

    /// Sets how the root link is held (default [`Base::Fixed`]).
    pub fn base(mut self, base: Base) -> Self {
        self.base = base;
        self
    }

    /// Sets the coordinate order (default [`JointOrder::ByName`], Pinocchio's).
    pub fn joint_order(mut self, order: JointOrder) -> Self {
        self.order = order;
        self
    }

    /// Sets gravity (default `(0, 0, −9.81)`).
    pub fn gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = Some(g);
        self
    }

    /// Names a configuration ([`Model::named_configuration`](super::Model::named_configuration)):
    /// for each joint listed, its `q` entries in the model's layout (an angle, a
    /// displacement, a continuous joint's `(cos θ, sin θ)`, a quaternion `[x, y, z, w]`);
    /// joints not listed, and listed joints that are locked, stay at their neutral.
    /// Checked at build time (lengths, finite values); a second call with the same
    /// name replaces the first.
    pub fn named_configuration(mut self, name: &str, joints: JointValues) -> Self {
        self.named.retain(|(n, _)| n != name);
        self.named.push((name.to_string(), joints));
        self
    }

    pub(crate) fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }
}

/// `Ok` for a finite armature in `[0, MAX_INERTIA]`.
pub(super) fn check_armature(name: &str, value: f64) -> Result<()> {
    if !(value.is_finite() && (0.0..=MAX_INERTIA).contains(&value)) {
        return Err(invalid(
            "joint",
            name,
            format!(
                "armature {} is not a finite value in [0, {MAX_INERTIA:e}]",
                crate::error::short(value)
            ),
        ));
    }
    Ok(())
}

/// An edit of a link's inertia, applied at build time.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum LinkEdit {
    /// [`ModelBuilder::scale_link_inertia`].
    Scale(f64),
    /// [`ModelBuilder::set_link_inertia`].
    Set(Option<LinkInertia>),
}
