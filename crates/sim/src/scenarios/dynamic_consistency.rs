//! Scenario 1 — dynamic consistency (paper §4, Eq. 13): torques projected through
//! `Nᵀ = I − Jᵀ J̄ᵀ` do not move the end effector; through `I − Jᵀ J⁺ᵀ` they do.
//!
//! The end effector follows a 5 cm circle for `duration` s. Three runs: no null-space
//! torque; a large torque `Aₖₖ(q₀)·a·sin(…)` per joint (`a = amplitude` in rad/s², so
//! that light and heavy joints are disturbed alike) projected through `Nᵀ`; the same
//! through `I − Jᵀ J⁺ᵀ`. The consistency is instantaneous, so what remains of the
//! deviation through `Nᵀ` is the O(dt) coupling of a discrete step.

use nalgebra::{Vector3, Vector6};
use opspace::control::{Actuation, Controller, Gains, NullSpaceObjective, Projector, Target, Task};
use opspace::{crba, Data, Model};
use serde::Serialize;

use super::{err, pose_at, step_count, Loop, Outcome, Series};
use crate::bridge::TestbedOptions;
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The operational frame (default `tool`).
    pub frame: String,
    /// Duration of each run (s; default 2).
    pub duration: f64,
    /// Amplitude of the null-space disturbance in joint accelerations (rad/s²;
    /// default 20).
    pub amplitude: f64,
    /// Control and simulation period (s; default 1 ms).
    pub dt: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            duration: 2.0,
            amplitude: 2.0,
            dt: 1e-3,
        }
    }
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Largest tracking error of the undisturbed run (m).
    pub max_tracking_error_m: f64,
    /// Largest deviation of the path disturbed through `Nᵀ` from the undisturbed one (m).
    pub deviation_consistent_m: f64,
    /// The same through `I − Jᵀ J⁺ᵀ` (m).
    pub deviation_pseudoinverse_m: f64,
    /// The disturbance amplitude used (rad/s²).
    pub disturbance_amplitude_rad_s2: f64,
    /// When the run disturbed through `Nᵀ` diverged (s; `None`: it did not). The
    /// deviations are taken over the steps before.
    pub consistent_diverged_at_s: Option<f64>,
    /// When the run disturbed through `I − Jᵀ J⁺ᵀ` diverged (s; `None`: it did not).
    pub pseudoinverse_diverged_at_s: Option<f64>,
}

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
    let Options {
        ref frame,
        duration,
        amplitude,
        dt,
    } = *options;
    let steps = step_count(duration, dt)?;
    if !amplitude.is_finite() {
        return Err(SimError::Option {
            name: "amplitude",
            reason: format!("must be finite, got {amplitude}"),
        });
    }
    let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
    let q0 = model.mid_range();
    let (r0, p0) = pose_at(model, &point, &q0)?;
    let n = model.dof();
    let target = move |t: f64| {
        let w = 2.0 * std::f64::consts::PI / duration;
        let (s, c) = (w * t).sin_cos();
        let r = 0.05;
        Target {
            position: p0 + Vector3::new(0.0, r * s, r * (c - 1.0)),
            rotation: r0,
            velocity: Vector6::new(0.0, r * w * c, -r * w * s, 0.0, 0.0, 0.0),
            acceleration: Vector6::new(0.0, -r * w * w * s, -r * w * w * c, 0.0, 0.0, 0.0),
        }
    };
    let mut data = Data::new(model);
    let a0 = crba(model, &mut data, &q0).map_err(err)?.clone();
    let diag: Vec<f64> = (0..n).map(|k| a0[(k, k)]).collect();
    let disturbance = move |t: f64| {
        Some(
            (0..n)
                .map(|k| {
                    diag[k]
                        * amplitude
                        * (7.0 * t + 1.3 * k as f64).sin()
                        * (1.0 + 0.3 * (k % 3) as f64)
                })
                .collect(),
        )
    };
    let mut runs = Vec::new();
    for (run_index, (label, projector, disturbed)) in [
        ("undisturbed", Projector::DynamicallyConsistent, false),
        (
            "null_space_consistent",
            Projector::DynamicallyConsistent,
            true,
        ),
        ("null_space_pseudoinverse", Projector::Pseudoinverse, true),
    ]
    .into_iter()
    .enumerate()
    {
        let ctl = Controller::new(model, Task::pose(point))
            .map_err(err)?
            // Every coordinate driven, a free-flyer too (a simulated actuated base): the
            // paper's setting (see the scenarios' module docs).
            .with_actuation(model, Actuation::full(model))
            .map_err(err)?
            .with_gains(Gains::critically_damped(20.0, 20.0))
            .with_projector(projector)
            .with_objective(NullSpaceObjective::damping(5.0).mass_weighted());
        let mut lp = Loop::new(model, ctl, TestbedOptions::free(dt), &q0)?;
        let s = lp.run(
            steps,
            target,
            |t| if disturbed { disturbance(t) } else { None },
            &mut |f| progress((run_index as f64 + f) / 3.0),
        )?;
        runs.push((label.to_string(), s));
    }
    let dev = |a: &Series, b: &Series| {
        a.ee_position
            .iter()
            .zip(&b.ee_position)
            .map(|(x, y)| {
                ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    };
    let summary = Summary {
        max_tracking_error_m: runs[0].1.task_error.iter().cloned().fold(0.0, f64::max),
        deviation_consistent_m: dev(&runs[1].1, &runs[0].1),
        deviation_pseudoinverse_m: dev(&runs[2].1, &runs[0].1),
        disturbance_amplitude_rad_s2: amplitude,
        consistent_diverged_at_s: runs[1].1.diverged_at,
        pseudoinverse_diverged_at_s: runs[2].1.diverged_at,
    };
    Ok(Outcome {
        name: "dynamic_consistency",
        runs,
        summary,
    })
}
