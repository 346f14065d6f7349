//! The floating base: six joints in front of the root link, so that the root's own
//! inertia enters the dynamics.
//!
//! The root is carried by `floating_base_x`, `_y`, `_z` (prismatic along the world
//! axes) and `floating_base_yaw`, `_pitch`, `_roll` (continuous, about z, y′, x″: ZYX
//! Euler angles of the root in the world), through five massless links
//! `floating_base_link_1..5`, from a new fixed link `floating_base_origin` (the world
//! frame). Minimal coordinates: the representation is singular at pitch = ±π/2 (gimbal
//! lock), where `A(q)` loses rank.

use super::builder::{Base, ModelBuilder};
use super::{JointSpec, LinkInertia};
use crate::error::{Error, Result};

/// The description with a six-joint floating base in front of the root link.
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
    b.base = Base::Fixed;
    Ok(b)
}
