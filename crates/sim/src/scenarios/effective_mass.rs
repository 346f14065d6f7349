//! Scenario 3 — reduced effective inertia, measured (paper §3, Theorem 1, Figure 1): a
//! known force pushes the end effector of the macro/mini system from rest for one
//! rapier step; the measured acceleration gives the effective mass `f / (u · p̈)`,
//! compared with `1/(uᵀΛ_O⁻¹u)` of the whole, with the mini's alone (its base held
//! fixed) and with the macro carrying the mini locked rigid.

use nalgebra::Vector3;
use opspace::control::{OpSpace, Task};
use opspace::{forward_kinematics, frame_rotation_position, gravity_forces, Data, Model, OpPoint};
use serde::Serialize;

use super::{err, Outcome};
use crate::bridge::{Testbed, TestbedOptions};
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The operational frame (default `tool`).
    pub frame: String,
    /// The first joint of the mini (default `mini_joint1`).
    pub first_mini_joint: String,
    /// The configuration (default: the model's mid-range configuration).
    pub q: Option<Vec<f64>>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            first_mini_joint: "mini_joint1".into(),
            q: None,
        }
    }
}

/// The effective masses along one base axis (kg).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMasses {
    /// Measured in rapier on the whole system.
    pub measured_kg: f64,
    /// `1/(uᵀΛ_O⁻¹u)` of the whole system.
    pub predicted_whole_kg: f64,
    /// `1/(uᵀΛ_m⁻¹u)` of the mini alone (`u` in its base axes).
    pub mini_alone_kg: f64,
    /// `1/(uᵀΛ⁻¹u)` of the macro carrying the mini locked rigid at `q_m`.
    pub macro_with_rigid_mini_kg: f64,
}

/// What the scenario shows, along the base axes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Along x.
    pub x: AxisMasses,
    /// Along y.
    pub y: AxisMasses,
    /// Along z.
    pub z: AxisMasses,
}

/// The effective mass measured by pushing: from rest at `q` under gravity compensation,
/// a force `f u` at the operational point for one rapier step of `dt`; returns
/// `f / (u · p̈)` with `p̈ = J_v Δq̇/dt`.
pub fn measured_effective_mass(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
    u: &Vector3<f64>,
    f: f64,
    dt: f64,
) -> Result<f64, SimError> {
    let n = model.dof();
    let mut data = Data::new(model);
    let g = gravity_forces(model, &mut data, q).map_err(err)?.clone();
    let mut tb = Testbed::new(model, TestbedOptions::free(dt))?;
    tb.set_state(q, &vec![0.0; n])?;
    let mut os = OpSpace::new(model, Task::position(*point)).map_err(err)?;
    os.compute_lambda(model, &mut data, q).map_err(err)?;
    let (_, p) = os.pose(0);
    let body = model.frames()[point.frame]
        .body
        .ok_or_else(|| SimError::Build("the operational point is on the fixed base".into()))?;
    let u = u.normalize();
    tb.step_with_force(model, g.as_slice(), body, u * f, *p)?;
    let qdd = nalgebra::DVector::from_column_slice(tb.v()) / dt;
    let acc = os.jacobian() * qdd;
    Ok(f / u.dot(&Vector3::new(acc[0], acc[1], acc[2])))
}

/// `1/(uᵀΛ⁻¹u)` of the position task at `point`.
pub(crate) fn predicted_pushed(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
    u: &Vector3<f64>,
) -> Result<f64, SimError> {
    let mut data = Data::new(model);
    let mut os = OpSpace::new(model, Task::position(*point)).map_err(err)?;
    os.compute_lambda(model, &mut data, q).map_err(err)?;
    os.effective_mass_pushed_along(u.as_slice()).map_err(err)
}

/// Runs the scenario on `model` (any joints: `q` has length `nq`; the mini's must be
/// one-axis, as they are locked one by one for the rigid-mini comparison).
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    let point = model.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let s = model.idx_v(&options.first_mini_joint).map_err(err)?;
    let q = options.q.clone().unwrap_or_else(|| model.mid_range());
    if q.len() != model.nq() {
        return Err(SimError::Dimension {
            argument: "q",
            expected: model.nq(),
            actual: q.len(),
        });
    }
    model.check_q(&q).map_err(err)?;
    let mini = model.subtree_model(s).map_err(err)?;
    let mini_point = mini.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let range = model.subtree_q_range(s);
    // The macro with the mini locked at q_m: lock every mini joint in a copy.
    let mut rigid = model.to_builder().map_err(err)?;
    for k in s..=model.subtree_end(s) {
        let j = model.velocity_joint(k);
        if j.kind.nv() > 1 {
            return Err(SimError::Model(opspace::Error::Assumption {
                name: j.name.clone(),
                reason: "a mini joint with several axes cannot be locked at one value".into(),
            }));
        }
        let x = model.joint_position(&q, k).expect("a one-axis joint");
        rigid = rigid.lock_joint(&j.name, x);
    }
    let rigid = rigid.build().map_err(err)?;
    let rigid_point = rigid.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let q_rigid: Vec<f64> = q[..range.start]
        .iter()
        .chain(&q[range.end..])
        .copied()
        .collect();
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &q).map_err(err)?;
    let base_frame = model
        .frame_id(&model.velocity_joint(s).parent_link)
        .map_err(err)?;
    let base_rot = frame_rotation_position(model, &data, base_frame)
        .map_err(err)?
        .0;
    let along = |u: Vector3<f64>| -> Result<AxisMasses, SimError> {
        Ok(AxisMasses {
            measured_kg: measured_effective_mass(model, &point, &q, &u, 1.0, 1e-5)?,
            predicted_whole_kg: predicted_pushed(model, &point, &q, &u)?,
            mini_alone_kg: predicted_pushed(
                &mini,
                &mini_point,
                &q[range.clone()],
                &(base_rot.transpose() * u),
            )?,
            macro_with_rigid_mini_kg: predicted_pushed(&rigid, &rigid_point, &q_rigid, &u)?,
        })
    };
    Ok(Outcome {
        name: "effective_mass",
        runs: Vec::new(),
        summary: Summary {
            x: along(Vector3::x())?,
            y: along(Vector3::y())?,
            z: along(Vector3::z())?,
        },
    })
}
