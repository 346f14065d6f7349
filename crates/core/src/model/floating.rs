//! The floating base: a free-flyer joint `root_joint` (Pinocchio's `JointModelFreeFlyer`:
//! `q = [x, y, z, qx, qy, qz, qw]`, `v = [v; ω]` in the root link's frame) from a new
//! fixed link `floating_base_origin` (the world frame) to the root link, so that the
//! root's own inertia enters the dynamics — with no singular orientation.

use super::builder::{Base, ModelBuilder};
use super::joint::JointSpec;
use crate::error::{Error, Result};

/// The reserved names of the floating base.
const ORIGIN: &str = "floating_base_origin";
const JOINT: &str = "root_joint";

/// The description with a free-flyer in front of the root link.
pub(super) fn with_floating_root(mut b: ModelBuilder) -> Result<ModelBuilder> {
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
    if b.links.iter().any(|(l, _)| l == ORIGIN) {
        return Err(Error::InvalidElement {
            kind: "link",
            name: ORIGIN.to_string(),
            reason: "the name is reserved by the floating base".into(),
        });
    }
    if b.joints.iter().any(|j| j.name == JOINT) {
        return Err(Error::InvalidElement {
            kind: "joint",
            name: JOINT.to_string(),
            reason: "the name is reserved by the floating base".into(),
        });
    }
    let root = root.clone();
    b.links.insert(0, (ORIGIN.to_string(), None));
    b.joints
        .insert(0, JointSpec::floating(JOINT, ORIGIN, &root));
    b.base = Base::Fixed;
    Ok(b)
}
