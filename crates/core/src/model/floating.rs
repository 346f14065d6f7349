//! The moving base: a joint `root_joint` from a new fixed link `floating_base_origin`
//! (the world frame) to the root link, so that the root's own inertia enters the
//! dynamics — a free-flyer ([`Base::Floating`], Pinocchio's `JointModelFreeFlyer`:
//! `q = [x, y, z, qx, qy, qz, qw]`, `v = [v; ω]` in the root link's frame, with no
//! singular orientation) or a planar joint ([`Base::Planar`], Pinocchio's
//! `JointModelPlanar`, the plane normal to the world `z`: `q = [x, y, cos θ, sin θ]`,
//! `v = [vx, vy, ω]` in the root link's frame).

use super::builder::{Base, ModelBuilder};
use super::joint::JointSpec;
use crate::error::{Error, Result};

/// The reserved names of the moving base.
const ORIGIN: &str = "floating_base_origin";
const JOINT: &str = "root_joint";

/// The description with the joint of `base` (floating or planar) in front of the root
/// link; a fixed base leaves it as it is.
pub(super) fn with_moving_root(mut b: ModelBuilder) -> Result<ModelBuilder> {
    let kind = match b.base {
        Base::Fixed => return Ok(b),
        Base::Floating => "floating",
        Base::Planar => "planar",
    };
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
                "a {kind} base needs exactly one root link, found {}",
                roots.len()
            ),
        });
    };
    // A free-flyer (an MJCF free joint, a URDF floating joint) or a planar joint on the
    // massless root's child already moves it in those directions: a second moving base
    // would leave them (six, or the plane's three) with no inertia.
    use super::joint::{JointKind, JointSpecKind};
    if let Some(j) = b.joints.iter().find(|j| {
        j.parent == *root
            && matches!(
                j.kind,
                JointSpecKind::Moving(JointKind::Floating | JointKind::Planar)
            )
            && !b.links.iter().any(|(n, li)| n == root && li.is_some())
    }) {
        let there = if j.kind == JointSpecKind::Moving(JointKind::Planar) {
            "a planar joint"
        } else {
            "a free-flyer"
        };
        return Err(Error::InvalidElement {
            kind: "joint",
            name: j.name.clone(),
            reason: format!(
                "already {there} on the massless root '{root}': a {kind} base there would make A singular"
            ),
        });
    }
    if b.links.iter().any(|(l, _)| l == ORIGIN) {
        return Err(Error::InvalidElement {
            kind: "link",
            name: ORIGIN.to_string(),
            reason: format!("the name is reserved by the {kind} base"),
        });
    }
    if b.joints.iter().any(|j| j.name == JOINT) {
        return Err(Error::InvalidElement {
            kind: "joint",
            name: JOINT.to_string(),
            reason: format!("the name is reserved by the {kind} base"),
        });
    }
    let root = root.clone();
    b.links.insert(0, (ORIGIN.to_string(), None));
    let joint = if b.base == Base::Planar {
        JointSpec::planar(JOINT, ORIGIN, &root)
    } else {
        JointSpec::floating(JOINT, ORIGIN, &root)
    };
    b.joints.insert(0, joint);
    b.base = Base::Fixed;
    Ok(b)
}
