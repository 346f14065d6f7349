//! Scenario 6 — a mobile manipulator (paper §3 on the systems people build): the
//! bundled Panda on a planar base and a lifting torso (`robots/mobile_panda.urdf`). A
//! known force pushes the tool from rest for one rapier step, as in
//! [`effective_mass`]; the measured effective mass is set against
//! the arm alone (the mini, its base held) and against the base and torso pushed with
//! the arm locked rigid (the macro carrying the mini) — and all of it again with a heavy
//! armature on the macro's axes (geared wheels and a geared lift): the macro carrying
//! the locked arm gets heavier by that armature, the tool does not.

use opspace::control::{MacroMini, Split, Task};
use opspace::{Data, Model};
use serde::Serialize;

use super::effective_mass;
use super::{err, Outcome};
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The operational frame (default `tool`).
    pub frame: String,
    /// The first joint of the arm (default `panda_joint1`).
    pub first_mini_joint: String,
    /// The configuration (`nq`; default: the model's mid-range configuration).
    pub q: Option<Vec<f64>>,
    /// The armature added to every macro axis in the geared run (kg on translations,
    /// kg·m² on rotations; default 100).
    pub macro_armature: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            first_mini_joint: "panda_joint1".into(),
            q: None,
            macro_armature: 100.0,
        }
    }
}

/// One run: the effective masses along the world axes and Theorem 1's ratios.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// The effective masses at the tool along x, y, z (measured in rapier and predicted).
    pub effective_mass: effective_mass::Summary,
    /// `λ_k(Λ_O)/λ_k(Λ_m(O))` of the pose task (m = 6), largest eigenvalue first.
    pub theorem1_ratios: Vec<f64>,
    /// Theorem 1's lower bounds on them.
    pub theorem1_lower_bounds: Vec<f64>,
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Moving mass of the macro (base and torso) and of the mini (the arm), kg.
    pub macro_mass_kg: f64,
    /// The mini's mass (kg).
    pub mini_mass_kg: f64,
    /// The macro armature of the geared run.
    pub macro_armature: f64,
    /// Without armature.
    pub plain: Run,
    /// With `macro_armature` on every macro axis.
    pub geared: Run,
}

fn run_one(model: &Model, options: &Options, q: &[f64]) -> Result<Run, SimError> {
    let em = effective_mass::run(
        model,
        &effective_mass::Options {
            frame: options.frame.clone(),
            first_mini_joint: options.first_mini_joint.clone(),
            q: Some(q.to_vec()),
        },
    )?
    .summary;
    let point = model.op_point(&options.frame, [0.0; 3]).map_err(err)?;
    let mut mm = MacroMini::new(
        model,
        Task::pose(point),
        Split::Joint(options.first_mini_joint.clone()),
    )
    .map_err(err)?;
    let mut data = Data::new(model);
    let a = mm.analyze(model, &mut data, q).map_err(err)?;
    Ok(Run {
        effective_mass: em,
        theorem1_ratios: a.ratios.clone(),
        theorem1_lower_bounds: a.lower_bounds.clone(),
    })
}

/// Runs the scenario on `model` (by default the bundled `mobile_panda`).
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    if !(options.macro_armature.is_finite() && options.macro_armature >= 0.0) {
        return Err(SimError::Option {
            name: "macro_armature",
            reason: format!(
                "must be finite and non-negative, got {}",
                options.macro_armature
            ),
        });
    }
    let s = model.idx_v(&options.first_mini_joint).map_err(err)?;
    let q = options.q.clone().unwrap_or_else(|| model.mid_range());
    let mini_mass = model.subtree_model(s).map_err(err)?.moving_mass();
    let mut arm: Vec<f64> = model.armature().collect();
    // The macro: every axis before the arm's first joint (the arm is last in the
    // coordinate order of a serial macro/mini system; MacroMini checks the structure).
    for a in arm.iter_mut().take(s) {
        *a += options.macro_armature;
    }
    let geared = model.clone().with_armature(&arm).map_err(err)?;
    Ok(Outcome {
        name: "mobile",
        runs: Vec::new(),
        summary: Summary {
            macro_mass_kg: model.moving_mass() - mini_mass,
            mini_mass_kg: mini_mass,
            macro_armature: options.macro_armature,
            plain: run_one(model, options, &q)?,
            geared: run_one(&geared, options, &q)?,
        },
    })
}
