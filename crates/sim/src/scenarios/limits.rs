//! Scenario 7 — within the limits: the same aggressive step of the tool (a 40 cm step at
//! natural frequency 40 rad/s by default) run in rapier twice: **clipped** — the paper's
//! law, each torque clipped to its effort limit, as a user would do by hand (dynamic
//! consistency is lost) — and **qp** — the controller's hierarchical QP keeping the
//! effort, velocity and position limits. Rapier does not enforce the joint limits here,
//! so a violation shows.
//!
//! Both runs use the same objectives: a mass-weighted posture (gain 10, towards the
//! start) and mass-weighted damping (5), the law's `Λ` damped (`δ = 1e-3`); the QP's limits
//! are tightened by `margin` (0.5 %) because rapier integrates its own multibody model,
//! whose velocity after a step differs from ours by about 2e-4 of the limit.
//!
//! Reported per run: the tool's error (largest over the second half, and at the end),
//! the peak `|τ|/τ_max` the controller asked for and the peak it applied, the smallest
//! distance of a joint to its position limits (negative: beyond), the counts of steps
//! with a position, velocity or effort limit exceeded, and on a macro/mini system the
//! mean `|τ|/τ_max` of the macro's and of the mini's joints (which arm takes the load
//! when the mini saturates).

use nalgebra::Vector3;
use opspace::control::{
    Actuation, ControlLimits, Controller, Gains, NullSpaceObjective, Target, Task,
};
use opspace::{forward_kinematics, frame_jacobian, op_point_position, Data, Model, ReferenceFrame};
use serde::Serialize;

use super::{err, step_count, Outcome, Series};
use crate::bridge::{Testbed, TestbedOptions};
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The controlled frame (default `tool`).
    pub frame: String,
    /// The first mini joint (`None`: no macro/mini split is reported).
    pub first_mini_joint: Option<String>,
    /// The step of the tool from its start, world axes (m; default `(0, 0.4, 0)`).
    pub step: [f64; 3],
    /// The task's natural frequency (rad/s; default 40).
    pub omega: f64,
    /// Duration of each run (s; default 2).
    pub duration: f64,
    /// Control and simulation period (s; default 1 ms).
    pub dt: f64,
    /// The QP's [`ControlLimits::margin`] (default 0.005).
    pub margin: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            first_mini_joint: Some("mini_joint1".into()),
            step: [0.0, 0.4, 0.0],
            omega: 40.0,
            duration: 2.0,
            dt: 1e-3,
            margin: 0.005,
        }
    }
}

/// One run's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Largest tool position error over the second half of the run (m).
    pub max_tool_error_second_half_m: f64,
    /// Tool position error at the end (m).
    pub final_tool_error_m: f64,
    /// Largest `|τᵢ|/τᵢ,max` the controller asked for.
    pub peak_requested_effort_ratio: f64,
    /// Largest `|τᵢ|/τᵢ,max` applied.
    pub peak_applied_effort_ratio: f64,
    /// Smallest distance of a joint to its position limits over the run (rad or m;
    /// negative: beyond a limit).
    pub min_position_margin: f64,
    /// Steps with a joint beyond a position limit.
    pub position_violations: usize,
    /// Steps with a joint faster than its velocity limit (1e-6 relative).
    pub velocity_violations: usize,
    /// Largest `|q̇ᵢ|/q̇ᵢ,max` over the run.
    pub peak_velocity_ratio: f64,
    /// Steps with an applied torque beyond its effort limit.
    pub effort_violations: usize,
    /// Mean `|τᵢ|/τᵢ,max` over the macro's joints and the run (`None` without a split).
    pub macro_mean_effort_ratio: Option<f64>,
    /// The same over the mini's joints.
    pub mini_mean_effort_ratio: Option<f64>,
    /// Steps where the controller returned an error and the documented fallback
    /// (gravity compensation plus joint damping) was sent instead.
    pub fallback_steps: usize,
    /// When the run diverged (s; `None`: it did not).
    pub diverged_at_s: Option<f64>,
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The paper's law with its torques clipped to the effort limits.
    pub clipped: RunSummary,
    /// The hierarchical QP within the limits.
    pub qp: RunSummary,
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
    if !(options.omega.is_finite() && options.omega > 0.0 && options.omega <= 1e3)
        || options
            .step
            .iter()
            .any(|x| !x.is_finite() || x.abs() > 10.0)
    {
        return Err(SimError::Option {
            name: "limits",
            reason: "omega must be in (0, 1000] rad/s and each step entry within ±10 m".into(),
        });
    }
    let n = model.dof();
    let tool = model.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let split = match &options.first_mini_joint {
        Some(j) => Some(model.idx_v(j).map_err(err)?),
        None => None,
    };
    let effort = model.effort_limits();
    let q0 = model.mid_range();
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &q0).map_err(err)?;
    let (r0, p0) = op_point_position(model, &data, &tool).map_err(err)?;
    let s = options.step;
    let target = Target::at_rest(p0 + Vector3::new(s[0], s[1], s[2]), r0);
    let mut limits = ControlLimits::from_model(model);
    limits.dt = options.dt;
    // Rapier integrates its own multibody model, not ours: at a velocity bound the two
    // differ by about 2e-4 of the limit, which this margin absorbs.
    limits.margin = options.margin;
    let mut runs = Vec::new();
    let mut sums = Vec::new();
    for (index, label) in ["clipped", "qp"].into_iter().enumerate() {
        let mut ctl = Controller::new(model, Task::pose(tool))
            .map_err(err)?
            // Every coordinate driven, a free-flyer too (a simulated actuated base): the
            // paper's setting (see the scenarios' module docs).
            .with_actuation(model, Actuation::full(model))
            .map_err(err)?
            .with_gains(Gains::critically_damped(options.omega, options.omega));
        if label == "clipped" {
            // Through a singularity the law needs a regularized Λ; the QP forms none.
            ctl = ctl.with_regularization(opspace::control::Regularization::Damped { delta: 1e-3 });
        }
        ctl = ctl
            .with_objective(
                NullSpaceObjective::posture(model, &q0, 10.0)
                    .map_err(err)?
                    .mass_weighted(),
            )
            .with_objective(NullSpaceObjective::damping(5.0).mass_weighted());
        if label == "qp" {
            ctl = ctl.with_limits(model, limits.clone()).map_err(err)?;
        }
        let mut tb = Testbed::new(model, TestbedOptions::free(options.dt))?;
        tb.set_state(&q0, &vec![0.0; n])?;
        let mut series = Series::default();
        let mut sum = RunSummary {
            max_tool_error_second_half_m: 0.0,
            final_tool_error_m: 0.0,
            peak_requested_effort_ratio: 0.0,
            peak_applied_effort_ratio: 0.0,
            min_position_margin: f64::INFINITY,
            position_violations: 0,
            velocity_violations: 0,
            peak_velocity_ratio: 0.0,
            effort_violations: 0,
            // None without a split, or with an empty macro.
            macro_mean_effort_ratio: split.filter(|&s| s > 0).map(|_| 0.0),
            mini_mean_effort_ratio: split.map(|_| 0.0),
            fallback_steps: 0,
            diverged_at_s: None,
        };
        let mut tau = vec![0.0; n];
        let mut j6 = nalgebra::DMatrix::zeros(6, n);
        let mut recorded = 0usize;
        for i in 0..steps {
            if i % 100 == 0 {
                progress((index as f64 + i as f64 / steps as f64) / 2.0);
            }
            let (q, v) = (tb.q().to_vec(), tb.v().to_vec());
            let mut computed = true;
            let asked = match ctl.step(model, &mut data, &q, &v, &target) {
                Ok(t) => t.as_slice().to_vec(),
                // A step that cannot be computed sends the documented fallback.
                Err(_) => {
                    computed = false;
                    sum.fallback_steps += 1;
                    ctl.fallback(model, &mut data, &q, &v, 1.0)
                        .map_err(err)?
                        .as_slice()
                        .to_vec()
                }
            };
            let (mut pos_bad, mut vel_bad, mut eff_bad) = (false, false, false);
            let (mut macro_sum, mut mini_sum) = (0.0, 0.0);
            for k in 0..n {
                tau[k] = asked[k].clamp(-effort[k], effort[k]);
                let ratio = tau[k].abs() / effort[k];
                sum.peak_requested_effort_ratio = sum
                    .peak_requested_effort_ratio
                    .max(asked[k].abs() / effort[k]);
                sum.peak_applied_effort_ratio = sum.peak_applied_effort_ratio.max(ratio);
                eff_bad |= asked[k].abs() > effort[k] && label == "qp";
                if let Some(x) = model.joint_position(&q, k) {
                    let (lo, hi) = (model.lower_limits()[k], model.upper_limits()[k]);
                    let margin = (x - lo).min(hi - x);
                    sum.min_position_margin = sum.min_position_margin.min(margin);
                    pos_bad |= margin < -1e-9;
                }
                let vr = v[k].abs() / model.velocity_limits()[k];
                sum.peak_velocity_ratio = sum.peak_velocity_ratio.max(vr);
                vel_bad |= vr > 1.0 + 1e-6;
                match split {
                    Some(s) if k >= s => mini_sum += ratio / (n - s) as f64,
                    Some(s) => macro_sum += ratio / s as f64,
                    None => {}
                }
            }
            sum.position_violations += pos_bad as usize;
            sum.velocity_violations += vel_bad as usize;
            sum.effort_violations += eff_bad as usize;
            if let Some(a) = sum.macro_mean_effort_ratio.as_mut() {
                *a += macro_sum;
            }
            if let Some(b) = sum.mini_mean_effort_ratio.as_mut() {
                *b += mini_sum;
            }
            // The tool's pose and twist: the controller's, from the step it computed at
            // this state; after a fallback, computed here.
            let (r, p, xd) = if computed {
                let os = ctl.opspace();
                let (r, p) = os.pose(0);
                let x = os.task_velocity();
                (*r, *p, [x[0], x[1], x[2], x[3], x[4], x[5]])
            } else {
                forward_kinematics(model, &mut data, &q).map_err(err)?;
                let (r, p) = op_point_position(model, &data, &tool).map_err(err)?;
                frame_jacobian(
                    model,
                    &mut data,
                    &q,
                    &tool,
                    ReferenceFrame::LocalWorldAligned,
                    &mut j6,
                )
                .map_err(err)?;
                let x = &j6 * nalgebra::DVector::from_column_slice(&v);
                (r, p, [x[0], x[1], x[2], x[3], x[4], x[5]])
            };
            let e = (target.position - p).norm();
            if 2 * i >= steps {
                sum.max_tool_error_second_half_m = sum.max_tool_error_second_half_m.max(e);
            }
            sum.final_tool_error_m = e;
            let mid = ctl.diagnostics().max_mid_range_distance;
            series.record(tb.time(), &r, &p, xd, e, mid, q, v, tau.clone());
            recorded += 1;
            match tb.step(&tau) {
                Err(SimError::Diverged { time, .. }) => {
                    series.diverged_at = Some(time);
                    sum.diverged_at_s = Some(time);
                    break;
                }
                r => r?,
            }
        }
        let count = recorded.max(1) as f64;
        for x in [
            sum.macro_mean_effort_ratio.as_mut(),
            sum.mini_mean_effort_ratio.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            *x /= count;
        }
        runs.push((label.to_string(), series));
        sums.push(sum);
    }
    let qp = sums.pop().expect("two runs");
    let clipped = sums.pop().expect("two runs");
    Ok(Outcome {
        name: "limits",
        runs,
        summary: Summary { clipped, qp },
    })
}
