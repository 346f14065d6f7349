//! Scenario 4 — Corollary 2 in motion: for the six-prismatic structure of Figure 3 the
//! effective mass at the tool is the mini's whatever the macro weighs. The macro links'
//! masses and inertias are scaled by each factor (through the model's builder) and the
//! effective mass is measured by pushing, as in [`super::effective_mass`].

use nalgebra::Vector3;
use opspace::Model;
use serde::Serialize;

use super::effective_mass::{measured_effective_mass, predicted_pushed};
use super::{err, Outcome};
use crate::error::SimError;

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The operational frame (default `tool`).
    pub frame: String,
    /// The first joint of the mini (default `mini_x_joint`).
    pub first_mini_joint: String,
    /// The links whose name starts with this prefix are the macro's (default `macro_`).
    pub macro_prefix: String,
    /// The factors applied to the macro links' masses and inertias (default 0.01, 1, 100).
    pub factors: Vec<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            frame: "tool".into(),
            first_mini_joint: "mini_x_joint".into(),
            macro_prefix: "macro_".into(),
            factors: vec![0.01, 1.0, 100.0],
        }
    }
}

/// Measured and predicted effective masses along one axis (kg).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMasses {
    /// Measured in rapier on the whole system.
    pub measured_kg: f64,
    /// `1/(uᵀΛ_m⁻¹u)` of the mini alone.
    pub mini_alone_kg: f64,
}

/// The numbers at one macro scale factor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FactorSummary {
    /// The factor.
    pub factor: f64,
    /// The macro's moving mass at this factor (kg).
    pub macro_mass_kg: f64,
    /// Along x.
    pub x: AxisMasses,
    /// Along y.
    pub y: AxisMasses,
    /// Along z.
    pub z: AxisMasses,
}

/// What the scenario shows: one entry per factor, in the order given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Per factor.
    pub factors: Vec<FactorSummary>,
}

/// Runs the scenario on `model` (which must keep its description:
/// [`Model::to_builder`]).
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    let builder = model.to_builder().map_err(err)?;
    let macro_links: Vec<String> = builder
        .link_names()
        .filter(|n| n.starts_with(&options.macro_prefix))
        .map(String::from)
        .collect();
    let mut factors = Vec::new();
    for &f in &options.factors {
        if !(f.is_finite() && f > 0.0) {
            return Err(SimError::Option {
                name: "factors",
                reason: format!("every factor must be finite and positive, got {f}"),
            });
        }
        let mut b = builder.clone();
        for l in &macro_links {
            // Massless links (frames) have nothing to scale.
            if builder.link_inertia(l).is_some() {
                b = b.scale_link_inertia(l, f);
            }
        }
        let model = b.build().map_err(err)?;
        let point = model.op_point(&options.frame, [0.0; 3]).map_err(err)?;
        let q = model.mid_range();
        let s = model.idx_v(&options.first_mini_joint).map_err(err)?;
        let mini = model.subtree_model(s).map_err(err)?;
        let mini_point = mini.op_point(&options.frame, [0.0; 3]).map_err(err)?;
        let along = |u: Vector3<f64>| -> Result<AxisMasses, SimError> {
            Ok(AxisMasses {
                measured_kg: measured_effective_mass(&model, &point, &q, &u, 1.0, 1e-4)?,
                mini_alone_kg: predicted_pushed(
                    &mini,
                    &mini_point,
                    &q[model.subtree_q_range(s)],
                    &u,
                )?,
            })
        };
        factors.push(FactorSummary {
            factor: f,
            macro_mass_kg: model.moving_mass() - mini.moving_mass(),
            x: along(Vector3::x())?,
            y: along(Vector3::y())?,
            z: along(Vector3::z())?,
        });
    }
    Ok(Outcome {
        name: "prismatic_sweep",
        runs: Vec::new(),
        summary: Summary { factors },
    })
}
