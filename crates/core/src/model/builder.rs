//! [`ModelBuilder`]: a robot described link by link and joint by joint (by hand or by
//! the URDF loader), validated and turned into a [`Model`] in named steps:
//!
//! 0. `apply_link_edits`: the scaled and replaced link inertias;
//! 1. `index_links`: unique link names, each inertia checked (`check_inertia`);
//! 2. `connect_joints`: unique joint names, existing parent and child links, one
//!    parent per link, finite origins; locked joints exist and move;
//! 3. `find_root`: exactly one link that is no joint's child;
//! 4. `TreeWalk`: a depth-first pre-order walk from the root that numbers the bodies,
//!    welds fixed (and locked) joints into their parent body, aligns each body frame
//!    with its joint axis, places every link's frame and sums the inertias;
//! 5. `Model::assemble`: the derived tables.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

use super::floating::with_floating_root;
use super::inertia::{check_inertia, BodyInertiaSum, MAX_INERTIA, MAX_LENGTH};
use super::topology::{align_z_to, Axis, Body, ModelParts, NO_PARENT};
use super::{
    invalid, iso, Frame, InertiaPolicy, Joint, JointKind, JointSpec, JointSpecKind, Limits,
    LinkInertia, MimicPolicy, Model,
};
use crate::error::{Error, Result};
use crate::spatial::axis_angle;

/// How the root link is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Base {
    /// The root link is fixed and defines the world frame (its inertia is reported by
    /// [`Model::base_mass`] but does not enter the dynamics).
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

/// Programmatic construction of a [`Model`], also used by the URDF loader.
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
    /// replacements (a model's [`Model::to_builder`] has them applied); `None` for a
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

    pub(crate) fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// Validates the description and builds the model.
    pub fn build(self) -> Result<Model> {
        // The description kept for `Model::to_builder`, its link edits applied: what
        // `link_inertia` reads there is the model's.
        let mut source = Box::new(self.clone());
        apply_link_edits(&mut source)?;
        source.link_edits.clear();
        let b = match self.base {
            Base::Floating => with_floating_root(self)?,
            Base::Fixed => self,
        };
        let mut model = build_tree(b)?;
        model.source = Some(source);
        Ok(model)
    }
}

/// Steps 1–5 on a description whose base is fixed.
fn build_tree(mut b: ModelBuilder) -> Result<Model> {
    if let Some(g) = &b.gravity {
        super::check_gravity(g)?;
    }
    let mut warnings = std::mem::take(&mut b.warnings);
    apply_link_edits(&mut b)?;
    let link_index = index_links(&b, &mut warnings)?;
    let conn = connect_joints(&b, &link_index)?;
    let root = find_root(&b, &conn.parent_joint)?;
    let mut walk = TreeWalk::run(&b, &link_index, &conn.children, root, &mut warnings)?;
    apply_armature(&b, &walk.joints, &walk.axes, &mut walk.bodies)?;
    check_velocity_names(&walk.joints, &walk.axes)?;
    let unlimited: Vec<&str> = walk
        .joints
        .iter()
        .filter(|j| j.kind.nv() == 1 && !j.limits.has_effort())
        .map(|j| j.name.as_str())
        .collect();
    if !unlimited.is_empty() {
        warnings.push(format!(
            "no effort limit (treated as unlimited) on {} joint{}: {}",
            unlimited.len(),
            if unlimited.len() == 1 { "" } else { "s" },
            unlimited.join(", ")
        ));
    }
    Ok(Model::assemble(ModelParts {
        name: b.name,
        joints: walk.joints,
        axes: walk.axes,
        bodies: walk.bodies,
        frames: walk.frames,
        gravity: b.gravity.unwrap_or(Vector3::new(0.0, 0.0, -9.81)),
        warnings,
        base_mass: walk.base_mass,
        root_link: b.links[root].0.clone(),
    }))
}

/// Sets each body's armature from [`ModelBuilder::armature`]: by velocity name
/// (`root_joint.wz`), or by joint name for every axis of the joint.
fn apply_armature(
    b: &ModelBuilder,
    joints: &[Joint],
    axes: &[Axis],
    bodies: &mut [Body],
) -> Result<()> {
    for (name, value) in &b.armature {
        check_armature(name, *value)?;
        if let Some(ji) = joints.iter().position(|j| j.name == *name) {
            for (k, a) in axes.iter().enumerate() {
                if a.joint == ji {
                    bodies[k].armature = *value;
                }
            }
            continue;
        }
        let Some(k) = axes.iter().position(|a| a.name == *name) else {
            if b.joints.iter().any(|j| j.name == *name) {
                return Err(invalid(
                    "joint",
                    name,
                    "is fixed or locked: an armature needs a moving joint",
                ));
            }
            return Err(Error::UnknownName {
                kind: "joint",
                name: name.clone(),
            });
        };
        bodies[k].armature = *value;
    }
    Ok(())
}

/// `Ok` when every velocity name is unique and names no other joint: a joint named
/// `f.vx` beside a floating joint `f` would make `f.vx` mean two coordinates.
fn check_velocity_names(joints: &[Joint], axes: &[Axis]) -> Result<()> {
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(axes.len());
    for a in axes {
        if let Some(&other) = seen.get(a.name.as_str()) {
            if other != a.joint {
                return Err(invalid(
                    "joint",
                    &joints[a.joint].name,
                    format!(
                        "its velocity coordinate '{}' has the name of a coordinate of joint '{}'; rename one of them",
                        a.name, joints[other].name
                    ),
                ));
            }
        }
        seen.insert(&a.name, a.joint);
    }
    for (ji, j) in joints.iter().enumerate() {
        if let Some(&other) = seen.get(j.name.as_str()) {
            if other != ji {
                return Err(invalid(
                    "joint",
                    &j.name,
                    format!(
                        "its name is that of a velocity coordinate of joint '{}'; rename one of them",
                        joints[other].name
                    ),
                ));
            }
        }
    }
    Ok(())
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

/// Applies the [`LinkEdit`]s to the link list, in order.
fn apply_link_edits(b: &mut ModelBuilder) -> Result<()> {
    for (name, edit) in &b.link_edits {
        let Some((_, li)) = b.links.iter_mut().find(|(n, _)| n == name) else {
            return Err(Error::UnknownName {
                kind: "link",
                name: name.clone(),
            });
        };
        match (edit, li) {
            (LinkEdit::Set(new), li) => *li = *new,
            (LinkEdit::Scale(factor), _) if !factor.is_finite() || *factor < 0.0 => {
                return Err(invalid(
                    "link",
                    name,
                    format!("inertia scale factor {factor} is negative or not finite"),
                ))
            }
            (LinkEdit::Scale(factor), Some(li)) => *li = li.scaled(*factor),
            (LinkEdit::Scale(_), None) => {
                return Err(invalid("link", name, "is massless: nothing to scale"))
            }
        }
    }
    Ok(())
}

/// Step 1: link names → indices (each once), every inertia checked.
fn index_links(b: &ModelBuilder, warnings: &mut Vec<String>) -> Result<HashMap<String, usize>> {
    if b.links.is_empty() {
        return Err(Error::InvalidTree {
            reason: "the robot has no links".into(),
        });
    }
    let mut link_index: HashMap<String, usize> = HashMap::new();
    let names = b
        .links
        .iter()
        .map(|(n, _)| ("link", n))
        .chain(b.joints.iter().map(|j| ("joint", &j.name)));
    for (kind, name) in names {
        if name.is_empty() || name.chars().any(|c| c.is_control()) {
            return Err(invalid(
                kind,
                &name.escape_debug().to_string(),
                "a name must be non-empty, without control characters (NUL, newline, …)",
            ));
        }
    }
    for (i, (name, _)) in b.links.iter().enumerate() {
        if link_index.insert(name.clone(), i).is_some() {
            return Err(invalid("link", name, "declared more than once"));
        }
    }
    for (name, li) in &b.links {
        if let Some(li) = li {
            check_inertia(name, li, b.inertia_policy, warnings)?;
        }
    }
    Ok(link_index)
}

/// The joints as edges of the link graph.
struct Connections {
    /// The joint whose child each link is.
    parent_joint: Vec<Option<usize>>,
    /// The joints whose parent each link is, in declaration order.
    children: Vec<Vec<usize>>,
}

/// Step 2: every joint connects two existing, distinct links; no link has two parents;
/// every locked joint exists and moves.
fn connect_joints(b: &ModelBuilder, link_index: &HashMap<String, usize>) -> Result<Connections> {
    let mut seen_joint: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; b.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); b.links.len()];
    for (ji, j) in b.joints.iter().enumerate() {
        if seen_joint.insert(&j.name, ji).is_some() {
            return Err(invalid("joint", &j.name, "declared more than once"));
        }
        let link = |name: &str, role: &str| {
            link_index.get(name).copied().ok_or_else(|| {
                invalid(
                    "joint",
                    &j.name,
                    format!("{role} link '{name}' does not exist"),
                )
            })
        };
        let p = link(&j.parent, "parent")?;
        let c = link(&j.child, "child")?;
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
        if j.origin_pos.abs().max() > MAX_LENGTH {
            return Err(invalid(
                "joint",
                &j.name,
                format!("origin farther than {MAX_LENGTH:e} m from the parent link's frame"),
            ));
        }
        if let Some(m) = &j.mimic {
            if !(m.multiplier.is_finite() && m.offset.is_finite()) {
                return Err(invalid(
                    "joint",
                    &j.name,
                    "mimic multiplier or offset is not finite",
                ));
            }
        }
    }
    for (name, value) in &b.locked {
        if !value.is_finite() || value.abs() > MAX_LENGTH {
            return Err(invalid(
                "joint",
                name,
                format!(
                    "locked at {}, which is not a finite position within ±{MAX_LENGTH:e}",
                    crate::error::short(*value)
                ),
            ));
        }
        match seen_joint.get(name.as_str()) {
            None => {
                return Err(Error::UnknownName {
                    kind: "joint",
                    name: name.clone(),
                })
            }
            Some(&ji) if b.joints[ji].kind == JointSpecKind::Fixed => {
                return Err(invalid("joint", name, "cannot lock a fixed joint"))
            }
            Some(&ji) => {
                // A locked joint must sit where it can be: within its position limits
                // (a continuous joint has none).
                let j = &b.joints[ji];
                let l = &j.limits;
                let bounded = matches!(
                    j.kind,
                    JointSpecKind::Moving(JointKind::Revolute | JointKind::Prismatic)
                ) && l.lower.is_finite()
                    && l.upper.is_finite()
                    && l.lower < l.upper;
                let tol = 1e-9 * (1.0 + l.upper.abs().max(l.lower.abs()));
                if bounded && (*value < l.lower - tol || *value > l.upper + tol) {
                    return Err(invalid(
                        "joint",
                        name,
                        format!(
                            "locked at {value}, outside its limits [{}, {}]",
                            l.lower, l.upper
                        ),
                    ));
                }
            }
        }
        if b.locked.iter().filter(|(n, _)| n == name).count() > 1 {
            return Err(invalid(
                "joint",
                name,
                "is locked more than once; give each joint one value",
            ));
        }
    }
    if b.order == JointOrder::ByName {
        for c in &mut children {
            c.sort_by(|&x, &y| b.joints[x].name.cmp(&b.joints[y].name));
        }
    }
    Ok(Connections {
        parent_joint,
        children,
    })
}

/// Step 3: the one link that is no joint's child.
fn find_root(b: &ModelBuilder, parent_joint: &[Option<usize>]) -> Result<usize> {
    let roots: Vec<usize> = (0..b.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    match roots.as_slice() {
        [root] => Ok(*root),
        [] => Err(Error::InvalidTree {
            reason: "no root link: the joints form a cycle".into(),
        }),
        _ => {
            let names: Vec<&str> = roots.iter().map(|&l| b.links[l].0.as_str()).collect();
            Err(Error::InvalidTree {
                reason: format!(
                    "several root links (links that are no joint's child): {}",
                    names.join(", ")
                ),
            })
        }
    }
}

/// A joint as the walk uses it: what it becomes once the policies are applied.
enum Resolved {
    /// A rigid connection (a fixed joint, or a moving one locked), with its origin.
    Weld {
        rot: Matrix3<f64>,
        pos: Vector3<f64>,
    },
    /// A moving joint that starts a new body.
    Moving {
        kind: JointKind,
        axis: Vector3<f64>,
        limits: Limits,
    },
}

/// Applies the lock list and the mimic policy to joint `j`, normalizes its axis and
/// checks its limits.
fn resolve_joint(b: &ModelBuilder, j: &JointSpec, warnings: &mut Vec<String>) -> Result<Resolved> {
    let JointSpecKind::Moving(kind) = j.kind else {
        return Ok(Resolved::Weld {
            rot: j.origin_rot,
            pos: j.origin_pos,
        });
    };
    let locked = b.locked.iter().find(|(n, _)| *n == j.name).map(|x| x.1);
    if kind.nv() > 1 {
        if locked.is_some() || j.mimic.is_some() {
            return Err(invalid(
                "joint",
                &j.name,
                format!(
                    "a {} joint can be neither locked nor a mimic",
                    kind.as_str()
                ),
            ));
        }
        let n = j.axis.norm();
        let axis = if n.is_finite() && n > 1e-12 {
            j.axis / n
        } else if kind == JointKind::Floating {
            Vector3::x()
        } else {
            return Err(invalid("joint", &j.name, "axis is zero or not finite"));
        };
        return Ok(Resolved::Moving {
            kind,
            axis,
            limits: Limits::unbounded(),
        });
    }
    let mut lock_value = locked;
    if let Some(m) = &j.mimic {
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
    let n = j.axis.norm();
    if !n.is_finite() || n < 1e-12 {
        return Err(invalid("joint", &j.name, "axis is zero or not finite"));
    }
    let axis = j.axis / n;
    match lock_value {
        Some(v) if kind.is_prismatic() => Ok(Resolved::Weld {
            rot: j.origin_rot,
            pos: j.origin_pos + j.origin_rot * axis * v,
        }),
        Some(v) => Ok(Resolved::Weld {
            rot: j.origin_rot * axis_angle(&axis, v),
            pos: j.origin_pos,
        }),
        None => Ok(Resolved::Moving {
            kind,
            axis,
            limits: checked_limits(j, kind, warnings)?,
        }),
    }
}

/// A link waiting on the walk's stack: the body it hangs on, its frame's placement in
/// that body's frame, and the moving joint that connects it (if any).
struct Pending {
    link: usize,
    parent_body: usize,
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
    moving: Option<(usize, JointKind, Vector3<f64>, Limits)>,
}

/// Step 4: the depth-first pre-order walk.
struct TreeWalk {
    joints: Vec<Joint>,
    axes: Vec<Axis>,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    base_mass: f64,
}

impl TreeWalk {
    fn run(
        b: &ModelBuilder,
        link_index: &HashMap<String, usize>,
        children: &[Vec<usize>],
        root: usize,
        warnings: &mut Vec<String>,
    ) -> Result<Self> {
        let mut walk = TreeWalk {
            joints: Vec::new(),
            axes: Vec::new(),
            bodies: Vec::new(),
            frames: Vec::new(),
            base_mass: 0.0,
        };
        let mut sums: Vec<BodyInertiaSum> = Vec::new();
        let mut visited = vec![false; b.links.len()];
        let mut stack = vec![Pending {
            link: root,
            parent_body: NO_PARENT,
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
            moving: None,
        }];
        // Bodies are numbered when popped, so that the numbering is a pre-order.
        while let Some(p) = stack.pop() {
            visited[p.link] = true;
            let (body, rot, pos) = match p.moving {
                None => (p.parent_body, p.rot, p.pos),
                Some((ji, kind, axis, limits)) => {
                    let c = walk.start_body(b, &p, ji, kind, axis, limits);
                    for _ in 0..kind.nv() {
                        sums.push(BodyInertiaSum::default());
                    }
                    (walk.bodies.len() - 1, c.transpose(), Vector3::zeros())
                }
            };
            if pos.abs().max() > MAX_LENGTH {
                return Err(invalid(
                    "link",
                    &b.links[p.link].0,
                    format!("frame farther than {MAX_LENGTH:e} m from the frame of the body it is welded to"),
                ));
            }
            let (lname, li) = &b.links[p.link];
            walk.frames.push(Frame {
                name: lname.clone(),
                body: (body != NO_PARENT).then_some(body),
                rot,
                pos,
            });
            if let Some(li) = li {
                if body == NO_PARENT {
                    walk.base_mass += li.mass;
                } else {
                    sums[body].add(li, &rot, &pos);
                }
            }
            // Push children in reverse so that the first declared is visited first.
            for &ji in children[p.link].iter().rev() {
                let j = &b.joints[ji];
                let child = link_index[&j.child];
                let (orot, opos, moving) = match resolve_joint(b, j, warnings)? {
                    Resolved::Weld { rot, pos } => (rot, pos, None),
                    Resolved::Moving { kind, axis, limits } => {
                        (j.origin_rot, j.origin_pos, Some((ji, kind, axis, limits)))
                    }
                };
                stack.push(Pending {
                    link: child,
                    parent_body: body,
                    rot: rot * orot,
                    pos: pos + rot * opos,
                    moving,
                });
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
        for (body, sum) in walk.bodies.iter_mut().zip(&sums) {
            (body.mass, body.com, body.inertia) = sum.finish();
        }
        Ok(walk)
    }

    /// Numbers a new body for moving joint `ji`; returns the rotation `C` that aligns
    /// the body frame's `z` with the joint axis (the link frame is `Cᵀ` in the body).
    fn start_body(
        &mut self,
        b: &ModelBuilder,
        p: &Pending,
        ji: usize,
        kind: JointKind,
        axis: Vector3<f64>,
        limits: Limits,
    ) -> Matrix3<f64> {
        let j = &b.joints[ji];
        // A free-flyer's axes are its child frame's; a planar joint's plane is normal to
        // its axis, which the body's z follows (as a revolute joint's).
        let c = if kind == JointKind::Floating {
            Matrix3::identity()
        } else {
            align_z_to(&axis)
        };
        let tree_rot = p.rot * c;
        let multi = kind.nv() > 1;
        self.joints.push(Joint {
            name: j.name.clone(),
            kind,
            axis,
            limits,
            parent_link: j.parent.clone(),
            child_link: j.child.clone(),
            origin: iso(&j.origin_rot, &j.origin_pos),
            mimic: j.mimic.clone(),
            // Set by `Model::assemble`.
            idx_q: 0,
            nq: kind.nq(),
            idx_v: 0,
            nv: kind.nv(),
        });
        for (i, &(prismatic, local)) in kind.axes().iter().enumerate() {
            let name = if multi {
                format!("{}.{}", j.name, kind.axis_names()[i])
            } else {
                j.name.clone()
            };
            self.axes.push(Axis {
                name,
                joint: self.joints.len() - 1,
            });
            // Later axes sit on the previous axis body, at its origin and in its axes.
            let (parent, rot, pos) = if i == 0 {
                (p.parent_body, tree_rot, p.pos)
            } else {
                (self.bodies.len() - 1, Matrix3::identity(), Vector3::zeros())
            };
            let mut body = Body {
                parent,
                tree_rot: rot,
                tree_rot_identity: false,
                tree_pos: pos,
                prismatic,
                continuous: kind == JointKind::Continuous,
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                armature: 0.0,
                axis: local,
                multi: multi.then_some((kind, i as u8)),
                q_index: 0,
            };
            body.set_tree_placement(rot, pos);
            self.bodies.push(body);
        }
        c
    }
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
    // Limits beyond the input range (URDFs write ±1e308 for "none") are no limits: a
    // configuration between them could not be passed to an algorithm anyway.
    for (side, x) in [("lower", &mut limits.lower), ("upper", &mut limits.upper)] {
        if x.is_finite() && x.abs() > crate::error::MAX_INPUT {
            warnings.push(format!(
                "joint '{}': {side} limit {x:e} is beyond ±{:e}; treated as unbounded",
                j.name,
                crate::error::MAX_INPUT
            ));
            *x = if *x > 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
        }
    }
    if limits.velocity <= 0.0 || limits.velocity.is_nan() {
        limits.velocity = f64::INFINITY;
    }
    if limits.effort <= 0.0 || limits.effort.is_nan() {
        limits.effort = f64::INFINITY;
    }
    Ok(limits)
}
