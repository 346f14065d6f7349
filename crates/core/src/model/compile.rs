//! Compiling a [`ModelBuilder`] into a [`Model`] ([`ModelBuilder::build`]), in named
//! steps:
//!
//! 0. `apply_link_edits`: the scaled and replaced link inertias; the lock patterns and
//!    kept joints expanded into locks (`locking::resolve_locks`); a floating or planar
//!    base is put in front of the root link (`floating::with_moving_root`);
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

use super::builder::{check_armature, check_dynamics, JointOrder, LinkEdit, ModelBuilder};
use super::floating::with_moving_root;
use super::frame::Frame;
use super::inertia::{check_inertia, BodyInertiaSum, MAX_LENGTH};
use super::joint::{Joint, JointKind, JointSpec, JointSpecKind, Limits, MimicPolicy};
use super::locking::resolve_locks;
use super::topology::{align_z_to, Axis, Body, ModelParts, NO_PARENT};
use super::Model;
use crate::error::{invalid, Error, Result};
use crate::math::spatial::{axis_angle, iso};

impl ModelBuilder {
    /// Validates the description and builds the model.
    pub fn build(self) -> Result<Model> {
        // The description kept for `Model::to_builder`, its link edits applied: what
        // `link_inertia` reads there is the model's.
        let mut source = Box::new(self.clone());
        apply_link_edits(&mut source)?;
        source.link_edits.clear();
        let mut b = with_moving_root(resolve_locks(self)?)?;
        let named = std::mem::take(&mut b.named);
        let mut model = build_tree(b)?;
        model.named_configurations = named
            .iter()
            .map(|(name, values)| Ok((name.clone(), named_configuration(&model, name, values)?)))
            .collect::<Result<_>>()?;
        model.source = Some(source);
        Ok(model)
    }
}

/// The configuration `values` (joint name → its `q` entries) name, in the model's
/// layout: joints not given (or locked, or not in the model) at their neutral.
fn named_configuration(
    model: &Model,
    name: &str,
    values: &[(String, Vec<f64>)],
) -> Result<Vec<f64>> {
    let mut q = model.neutral();
    for (joint, v) in values {
        let Ok(ji) = model.joint_id(joint) else {
            continue;
        };
        let j = &model.joints[ji];
        if v.len() != j.nq {
            return Err(invalid(
                "named configuration",
                name,
                format!(
                    "joint '{joint}' has {} values, expected nq = {}",
                    v.len(),
                    j.nq
                ),
            ));
        }
        if let Some(x) = v
            .iter()
            .find(|x| !(x.is_finite() && x.abs() <= crate::error::MAX_INPUT))
        {
            return Err(invalid(
                "named configuration",
                name,
                format!("joint '{joint}' has the value {}", crate::error::short(*x)),
            ));
        }
        q[j.idx_q..j.idx_q + j.nq].copy_from_slice(v);
        // A quaternion given to a few digits, normalized.
        let quat = match j.kind {
            JointKind::Floating => Some(j.idx_q + 3..j.idx_q + 7),
            JointKind::Spherical => Some(j.idx_q..j.idx_q + 4),
            _ => None,
        };
        if let Some(r) = quat {
            let n = q[r.clone()].iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < 1e-6 {
                return Err(invalid(
                    "named configuration",
                    name,
                    format!("joint '{joint}' has a zero quaternion"),
                ));
            }
            q[r].iter_mut().for_each(|x| *x /= n);
        }
    }
    Ok(q)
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
        check_dynamics(&j.name, &j.dynamics)?;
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
        } else if matches!(kind, JointKind::Floating | JointKind::Spherical) {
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
        let c = if matches!(kind, JointKind::Floating | JointKind::Spherical) {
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
            dynamics: j.dynamics,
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
                massless: true,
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
        for b in &mut bodies {
            b.massless = b.mass == 0.0 && b.inertia == Matrix3::zeros();
        }
        let lower = axes.iter().map(|a| joints[a.joint].limits.lower).collect();
        let upper = axes.iter().map(|a| joints[a.joint].limits.upper).collect();
        let velocity_limits = axes
            .iter()
            .map(|a| joints[a.joint].limits.velocity)
            .collect();
        let effort_limits = axes.iter().map(|a| joints[a.joint].limits.effort).collect();
        static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        let checked_joints = (0..joints.len())
            .filter(|&j| !matches!(joints[j].kind, JointKind::Revolute | JointKind::Prismatic))
            .collect();
        let mut trig_slot = vec![super::NO_SLOT; bodies.len()];
        let (mut trig_q, mut trig_continuous) = (Vec::new(), Vec::new());
        for (k, b) in bodies.iter().enumerate() {
            if b.multi.is_none() {
                let slot = trig_q.len() as u32;
                trig_slot[k] = slot;
                trig_q.push(b.q_index as u32);
                if b.continuous {
                    trig_continuous.push((slot, b.q_index as u32));
                }
            }
        }
        Model {
            nq,
            checked_joints,
            trig_slot,
            trig_q,
            trig_continuous,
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
            named_configurations: Vec::new(),
            source: None,
        }
    }
}
