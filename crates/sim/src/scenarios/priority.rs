//! Scenario 5 — a task hierarchy (Khatib 1987; Sentis & Khatib 2005): the tool holds
//! its pose (level 1, m = 6) while the mini's third link is pulled toward a pose it
//! cannot reach with the tool held (level 2, m = 6: 12 rows for 9 joints).
//!
//! Two runs in rapier: **hierarchy** — level 2 acts in the dynamically consistent null
//! space of level 1, so the tool does not feel it; **flat** — the two tasks stacked at
//! equal priority (one 12-row task, its `Λ` truncated to the 9 directions the joints
//! can give), so the conflict is shared and the tool is pulled off its pose.
//!
//! The lower level's `Λ` is damped (`δ = 0.1`): near the directions level 1 blocks, a
//! truncated `Λ` is exact in continuous time but its large forces reach the tool through
//! the 1 ms step (4.5 mm with truncation at 1e-6, 0.7 mm damped).

use nalgebra::{Vector3, Vector6};
use opspace::control::{
    Gains, NullSpaceObjective, PriorityController, Regularization, Target, Task,
};
use opspace::spatial::{axis_angle, rotation_log};
use opspace::{forward_kinematics, op_point_position, Data, Model};
use serde::Serialize;

use super::{err, step_count, Outcome, Series};
use crate::bridge::{Testbed, TestbedOptions};
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The level-1 frame, whose pose is held (default `tool`).
    pub frame: String,
    /// The level-2 frame, pulled toward an unreachable pose (default `mini_link3`).
    pub secondary: String,
    /// Duration of each run (s; default 2).
    pub duration: f64,
    /// Control and simulation period (s; default 1 ms).
    pub dt: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            secondary: "mini_link3".into(),
            duration: 2.0,
            dt: 1e-3,
        }
    }
}

/// One run's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Largest distance of the tool from the pose it holds (m).
    pub max_tool_position_error_m: f64,
    /// Largest rotation of the tool away from it (rad).
    pub max_tool_orientation_error_rad: f64,
    /// Distance of the secondary frame from its target at the start and at the end (m).
    pub secondary_error_start_m: f64,
    /// See `secondary_error_start_m`.
    pub secondary_error_end_m: f64,
    /// When the run diverged (s; `None`: it did not).
    pub diverged_at_s: Option<f64>,
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Level 2 in the null space of level 1.
    pub hierarchy: RunSummary,
    /// Both tasks at equal priority.
    pub flat: RunSummary,
}

/// Runs the scenario on `model` (the bundled nine-DoF system by default).
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    run_with_progress(model, options, &mut |_| {})
}

/// [`run`], reporting its progress (0 to 1) to `progress`.
pub fn run_with_progress(
    model: &Model,
    options: &Options,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome<Summary>, SimError> {
    let steps = step_count(options.duration, options.dt)?;
    let tool = model.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let link = model.op_point(&options.secondary, [0.0; 3]).map_err(err)?;
    let n = model.dof();
    // Mid-range moved by 0.1 along every velocity coordinate (q + 0.1 on one-axis
    // joints; (cos, sin) pairs and quaternions turned, not offset).
    let q0 = model
        .integrate(&model.mid_range(), &vec![0.1; n], 1.0)
        .map_err(err)?;
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &q0).map_err(err)?;
    let (rt, pt) = op_point_position(model, &data, &tool).map_err(err)?;
    let (rl, pl) = op_point_position(model, &data, &link).map_err(err)?;
    let targets = [
        Target::at_rest(pt, rt),
        Target::at_rest(
            pl + Vector3::new(0.15, 0.15, -0.1),
            axis_angle(&Vector3::new(0.0, 1.0, 0.0), 0.4) * rl,
        ),
    ];
    let gains = Gains::critically_damped(15.0, 15.0);
    let truncated = Regularization::Truncated { rel_tol: 1e-6 };
    let mut runs = Vec::new();
    let mut sums = Vec::new();
    for (index, label) in ["hierarchy", "flat"].into_iter().enumerate() {
        let levels: Vec<(Vec<Task>, Gains)> = if label == "hierarchy" {
            vec![
                (vec![Task::pose(tool)], gains),
                (vec![Task::pose(link)], Gains::critically_damped(6.0, 6.0)),
            ]
        } else {
            vec![(vec![Task::pose(tool), Task::pose(link)], gains)]
        };
        let mut ctl = PriorityController::new(model, &levels)
            .map_err(err)?
            .with_first_regularization(if label == "flat" {
                truncated
            } else {
                Regularization::default()
            })
            .with_lower_regularization(Regularization::Damped { delta: 0.1 })
            .with_objective(NullSpaceObjective::damping(5.0).mass_weighted());
        let mut tb = Testbed::new(model, TestbedOptions::free(options.dt))?;
        tb.set_state(&q0, &vec![0.0; n])?;
        let mut s = Series::default();
        let mut sum = RunSummary {
            max_tool_position_error_m: 0.0,
            max_tool_orientation_error_rad: 0.0,
            secondary_error_start_m: (targets[1].position - pl).norm(),
            secondary_error_end_m: 0.0,
            diverged_at_s: None,
        };
        let mini_start = model.idx_v("mini_joint1").unwrap_or(0);
        for i in 0..steps {
            if i % 100 == 0 {
                progress((index as f64 + i as f64 / steps as f64) / 2.0);
            }
            let (q, qd) = (tb.q().to_vec(), tb.v().to_vec());
            let tau = ctl
                .step(model, &mut data, &q, &qd, &targets)
                .map_err(err)?
                .clone();
            forward_kinematics(model, &mut data, &q).map_err(err)?;
            let (r, p) = op_point_position(model, &data, &tool).map_err(err)?;
            let (_, p2) = op_point_position(model, &data, &link).map_err(err)?;
            let e_pos = (targets[0].position - p).norm();
            let e_rot = rotation_log(&(targets[0].rotation * r.transpose())).norm();
            sum.max_tool_position_error_m = sum.max_tool_position_error_m.max(e_pos);
            sum.max_tool_orientation_error_rad = sum.max_tool_orientation_error_rad.max(e_rot);
            sum.secondary_error_end_m = (targets[1].position - p2).norm();
            let j = ctl.jacobian(0);
            let mut xd = Vector6::<f64>::zeros();
            for r6 in 0..6 {
                for c in 0..n {
                    xd[r6] += j[(r6, c)] * qd[c];
                }
            }
            let mid = (mini_start..n)
                .map(|k| {
                    let l = &model.velocity_joint(k).limits;
                    if let (true, Some(x)) = (l.is_bounded(), model.joint_position(&q, k)) {
                        (x - 0.5 * (l.lower + l.upper)).abs() / (0.5 * (l.upper - l.lower))
                    } else {
                        0.0
                    }
                })
                .fold(0.0, f64::max);
            s.record(
                tb.time(),
                &r,
                &p,
                [xd[0], xd[1], xd[2], xd[3], xd[4], xd[5]],
                e_pos,
                mid,
                q,
                qd,
                tau.as_slice().to_vec(),
            );
            match tb.step(tau.as_slice()) {
                Err(SimError::Diverged { time, .. }) => {
                    s.diverged_at = Some(time);
                    sum.diverged_at_s = Some(time);
                    break;
                }
                r => r?,
            }
        }
        runs.push((label.to_string(), s));
        sums.push(sum);
    }
    let flat = sums.pop().expect("two runs");
    let hierarchy = sums.pop().expect("two runs");
    Ok(Outcome {
        name: "priority",
        runs,
        summary: Summary { hierarchy, flat },
    })
}
