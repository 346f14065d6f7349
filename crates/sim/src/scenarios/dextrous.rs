//! Scenario 2 — dextrous dynamic coordination (paper §4, Eq. 14–16): the end effector
//! of a macro/mini system follows a straight line longer than the mini's reach, the
//! mini's joint limits enforced by rapier. Two runs: damping only in the null space, and
//! with the dextrous potential `V_dextrous` of gain `k_d` pulling the mini to
//! mid-range through `Nᵀ`, so that the macro carries the motion.

use nalgebra::{Vector3, Vector6};
use opspace::control::{
    Actuation, Controller, Gains, NullSpaceObjective, Regularization, Target, Task,
};
use opspace::Model;
use serde::Serialize;

use super::{err, min_jerk, pose_at, step_count, Loop, Outcome};
use crate::bridge::TestbedOptions;
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The operational frame (default `tool`).
    pub frame: String,
    /// The first joint of the mini (default `mini_joint1`); it and every later joint
    /// are the mini's.
    pub first_mini_joint: String,
    /// The straight-line displacement of the end effector, world axes (m; default
    /// `(0.5, 0.3, −0.2)`).
    pub displacement: Vector3<f64>,
    /// Duration of the (minimum-jerk) motion (s; default 3); the run holds the end
    /// point for one more second.
    pub duration: f64,
    /// Gain `k_d` of the dextrous potential (default 100).
    pub k_d: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            first_mini_joint: "mini_joint1".into(),
            displacement: Vector3::new(0.5, 0.3, -0.2),
            duration: 3.0,
            k_d: 100.0,
        }
    }
}

/// The numbers of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Largest normalized distance of a mini joint from mid-range (1 = at a limit).
    pub max_mid_range_distance: f64,
    /// Mean normalized distance of the mini joints from mid-range at the end.
    pub final_mean_mid_range_distance: f64,
    /// Share of the steps with a mini joint within 2 % of a limit.
    pub time_share_at_a_limit: f64,
    /// Largest tracking error (m).
    pub max_tracking_error_m: f64,
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Damping only.
    pub without_dextrous: RunSummary,
    /// With `V_dextrous`.
    pub with_dextrous: RunSummary,
}

/// The longest straight-line path the scenario takes (m): ten metres, beyond the reach
/// of any arm it is meant for.
pub const MAX_DISPLACEMENT: f64 = 10.0;

/// Runs the scenario on `model`.
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    run_with_progress(model, options, &mut |_| {})
}

/// [`run`], reporting its progress (0 to 1) to `progress`.
pub fn run_with_progress(
    model: &Model,
    options: &Options,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome<Summary>, SimError> {
    let dt = 1e-3;
    let Options {
        ref frame,
        ref first_mini_joint,
        displacement,
        duration,
        k_d,
    } = *options;
    step_count(duration, dt)?;
    let steps = step_count(duration + 1.0, dt)?;
    if !(displacement.iter().all(|x| x.is_finite())
        && displacement.norm() <= MAX_DISPLACEMENT
        && k_d.is_finite()
        && (0.0..=1e6).contains(&k_d))
    {
        return Err(SimError::Option {
            name: "displacement, k_d",
            reason: format!(
                "must be finite, the displacement at most {MAX_DISPLACEMENT} m long and 0 ≤ k_d ≤ 1e6, got displacement {:?} and k_d {}",
                displacement.as_slice(),
                super::short(k_d)
            ),
        });
    }
    let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
    let s0 = model.idx_v(first_mini_joint).map_err(err)?;
    let mini: Vec<usize> = (s0..model.dof()).collect();
    let q0 = model.mid_range();
    let (r0, p0) = pose_at(model, &point, &q0)?;
    let target = move |t: f64| {
        let (s, sd, sdd) = min_jerk(t, duration);
        let d = displacement;
        Target {
            position: p0 + d * s,
            rotation: r0,
            velocity: Vector6::new(d.x * sd, d.y * sd, d.z * sd, 0.0, 0.0, 0.0),
            acceleration: Vector6::new(d.x * sdd, d.y * sdd, d.z * sdd, 0.0, 0.0, 0.0),
        }
    };
    let mut results = Vec::new();
    let mut runs = Vec::new();
    for (run_index, (label, dextrous)) in [("without_dextrous", false), ("with_dextrous", true)]
        .into_iter()
        .enumerate()
    {
        let mut ctl = Controller::new(model, Task::pose(point))
            .map_err(err)?
            // Every coordinate driven, a free-flyer too (a simulated actuated base): the
            // paper's setting (see the scenarios' module docs).
            .with_actuation(model, Actuation::full(model))
            .map_err(err)?
            .with_gains(Gains::critically_damped(15.0, 15.0))
            .with_regularization(Regularization::Damped { delta: 1e-3 })
            .with_objective(NullSpaceObjective::damping(10.0).mass_weighted())
            .monitor_joints(model, &mini)
            .map_err(err)?;
        if dextrous {
            ctl = ctl.with_objective(NullSpaceObjective::dextrous(model, &mini, k_d).map_err(err)?);
        }
        let mut lp = Loop::new(model, ctl, TestbedOptions::with_limits(dt), &q0)?;
        let s = lp.run(steps, target, |_| None, &mut |f| {
            progress((run_index as f64 + f) / 2.0)
        })?;
        let final_mean = {
            let q = s.q.last().cloned().unwrap_or_default();
            // The monitored joints are bounded one-axis joints (`monitor_joints` checks).
            mini.iter()
                .map(|&k| {
                    let l = model.velocity_joint(k).limits;
                    let x = model.joint_position(&q, k).unwrap_or(f64::NAN);
                    (x - 0.5 * (l.lower + l.upper)).abs() / (0.5 * (l.upper - l.lower))
                })
                .sum::<f64>()
                / mini.len() as f64
        };
        results.push(RunSummary {
            max_mid_range_distance: s.mid_range.iter().cloned().fold(0.0, f64::max),
            final_mean_mid_range_distance: final_mean,
            time_share_at_a_limit: s.mid_range.iter().filter(|&&d| d > 0.98).count() as f64
                / s.t.len() as f64,
            max_tracking_error_m: s.task_error.iter().cloned().fold(0.0, f64::max),
        });
        runs.push((label.to_string(), s));
    }
    let with_dextrous = results.pop().expect("two runs");
    let without_dextrous = results.pop().expect("two runs");
    Ok(Outcome {
        name: "dextrous_coordination",
        runs,
        summary: Summary {
            without_dextrous,
            with_dextrous,
        },
    })
}
