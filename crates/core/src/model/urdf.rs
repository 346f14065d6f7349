//! URDF loading (through `urdf-rs`) into a [`ModelBuilder`].
//!
//! What the URDF says is applied as the URDF specification means it:
//! * `<inertial><origin xyz rpy>` places the centre of mass and **rotates** the inertia
//!   tensor into the link frame (`R I Rᵀ`); a link without `<inertial>` is massless.
//! * `<axis>` is normalized (default `1 0 0`); a zero axis is an error.
//! * `<limit>` gives position, velocity and effort limits; continuous joints are unbounded.
//! * `<dynamics damping friction>` gives the joint's [`JointDynamics`](super::JointDynamics)
//!   (viscous damping, Coulomb friction; 0 when absent), checked at build time.
//! * `<mimic>` follows [`MimicPolicy`](super::MimicPolicy); a `floating`, `planar` or
//!   `spherical` joint (the ball joint pybullet's files use) is a
//!   [`JointKind::Floating`], [`JointKind::Planar`] or [`JointKind::Spherical`], and
//!   cannot be a mimic (a floating root can also be asked for with
//!   [`Base::Floating`](super::Base::Floating)).

use nalgebra::Vector3;

use super::{JointKind, JointSpec, JointSpecKind, Limits, LinkInertia, Mimic, Model, ModelBuilder};
use crate::error::{Error, Result};
use crate::math::spatial::rpy_to_matrix;

impl ModelBuilder {
    /// A builder holding the robot described by URDF `text`; set options (locked joints,
    /// policies, gravity) on it, then [`ModelBuilder::build`].
    pub fn from_urdf_str(text: &str) -> Result<ModelBuilder> {
        if let Ok(super::format::Format::Mjcf) = super::format::Format::of_text(text) {
            return Err(Error::UrdfParse {
                message: "the root element is <mujoco>: an MJCF document (load it with from_mjcf, or from_file)".into(),
            });
        }
        let text = super::xml::prepare(text)?;
        let robot = urdf_rs::read_from_string(&text).map_err(|e| Error::UrdfParse {
            message: e.to_string(),
        })?;
        from_robot(&robot)
    }

    /// A builder holding the robot of the URDF file at `path`.
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<ModelBuilder> {
        let text = super::xml::read_bounded(path.as_ref())?;
        Self::from_urdf_str(&text)
    }
}

impl Model {
    /// Loads a URDF string with the default options.
    ///
    /// ```
    /// let urdf = r#"<robot name="r"><link name="base"/><link name="l1">
    ///   <inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
    ///   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    ///   <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint></robot>"#;
    /// # use opspace_core as opspace;
    /// let model = opspace::Model::from_urdf_str(urdf)?;
    /// assert_eq!(model.joint_names().collect::<Vec<_>>(), ["j1"]);
    /// # Ok::<(), opspace::Error>(())
    /// ```
    pub fn from_urdf_str(text: &str) -> Result<Model> {
        ModelBuilder::from_urdf_str(text)?.build()
    }

    /// Loads a URDF file with the default options.
    pub fn from_urdf_file(path: impl AsRef<std::path::Path>) -> Result<Model> {
        ModelBuilder::from_urdf_file(path)?.build()
    }
}

fn v3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn from_robot(robot: &urdf_rs::Robot) -> Result<ModelBuilder> {
    let mut b = ModelBuilder::new(&robot.name);
    // urdf-rs fills a missing <inertial> with zeros: a massless link, as URDF means.
    for link in &robot.links {
        let i = &link.inertial;
        let li = LinkInertia::from_urdf(
            i.mass.value,
            v3(&i.origin.xyz),
            v3(&i.origin.rpy),
            i.inertia.ixx,
            i.inertia.ixy,
            i.inertia.ixz,
            i.inertia.iyy,
            i.inertia.iyz,
            i.inertia.izz,
        );
        let empty = li.mass == 0.0 && li.inertia.iter().all(|x| *x == 0.0);
        b = b.link(&link.name, (!empty).then_some(li));
    }
    for j in &robot.joints {
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointSpecKind::Moving(JointKind::Revolute),
            urdf_rs::JointType::Continuous => JointSpecKind::Moving(JointKind::Continuous),
            urdf_rs::JointType::Prismatic => JointSpecKind::Moving(JointKind::Prismatic),
            urdf_rs::JointType::Fixed => JointSpecKind::Fixed,
            urdf_rs::JointType::Floating => JointSpecKind::Moving(JointKind::Floating),
            urdf_rs::JointType::Planar => JointSpecKind::Moving(JointKind::Planar),
            urdf_rs::JointType::Spherical => JointSpecKind::Moving(JointKind::Spherical),
        };
        let lim = &j.limit;
        // urdf-rs reports a missing bound as 0 (URDF < 1.2) or as ±inf (URDF ≥ 1.2).
        let limits = Limits {
            lower: lim.lower,
            upper: lim.upper,
            velocity: if lim.velocity > 0.0 {
                lim.velocity
            } else {
                f64::INFINITY
            },
            effort: if lim.effort > 0.0 {
                lim.effort
            } else {
                f64::INFINITY
            },
        };
        let spec = JointSpec {
            name: j.name.clone(),
            kind,
            parent: j.parent.link.clone(),
            child: j.child.link.clone(),
            origin_rot: rpy_to_matrix(j.origin.rpy[0], j.origin.rpy[1], j.origin.rpy[2]),
            origin_pos: v3(&j.origin.xyz),
            axis: v3(&j.axis.xyz),
            limits,
            dynamics: j
                .dynamics
                .as_ref()
                .map(|d| super::JointDynamics {
                    damping: d.damping,
                    friction: d.friction,
                    ..Default::default()
                })
                .unwrap_or_default(),
            mimic: j.mimic.as_ref().map(|m| Mimic {
                joint: m.joint.clone(),
                multiplier: m.multiplier.unwrap_or(1.0),
                offset: m.offset.unwrap_or(0.0),
            }),
        };
        b = b.joint(spec);
    }
    if let Some(j) = robot.joints.iter().find(|j| {
        j.mimic
            .as_ref()
            .is_some_and(|m| !robot.joints.iter().any(|o| o.name == m.joint))
    }) {
        let m = j
            .mimic
            .as_ref()
            .map(|m| m.joint.clone())
            .unwrap_or_default();
        b.warn(format!(
            "joint '{}': mimics '{}', which does not exist",
            j.name, m
        ));
    }
    Ok(b)
}
