//! Which velocity coordinates have motors: the selection matrix `S` of
//! `A q̈ + b + g = Sᵀ τ + Σ J_cᵀ f`.
//!
//! By default every coordinate is actuated except those of a free-flyer (URDF
//! `floating`, or `floating_base=True`): no motor pushes a humanoid's pelvis through the
//! air. A planar root counts as a holonomic mobile base and is actuated, a spherical
//! joint as a joint driven on its three axes (a shoulder, a hip). Both defaults
//! can be changed by joint name ([`Actuation::with_unactuated`],
//! [`Actuation::with_actuated`]): a joint's name stands for all its coordinates, a
//! coordinate's name (`root_joint.vx`) for one.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::model::{JointKind, Model};

/// The actuated velocity coordinates of a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Actuation {
    actuated: Vec<bool>,
    /// The actuated coordinates, in order (row `i` of `S` selects `indices[i]`).
    indices: Vec<usize>,
}

impl Actuation {
    /// The default: every coordinate but those of free-flyer joints.
    pub fn from_model(model: &Model) -> Self {
        let actuated = (0..model.dof())
            .map(|k| model.velocity_joint(k).kind != JointKind::Floating)
            .collect();
        Self::from_flags(actuated)
    }

    /// Every coordinate actuated (a fixed-base arm).
    pub fn full(model: &Model) -> Self {
        Self::from_flags(vec![true; model.dof()])
    }

    fn from_flags(actuated: Vec<bool>) -> Self {
        let indices = (0..actuated.len()).filter(|&k| actuated[k]).collect();
        Self { actuated, indices }
    }

    /// The coordinates a name stands for: a joint's (all of them) or one coordinate's.
    fn coordinates(model: &Model, name: &str) -> Result<Vec<usize>> {
        if let Ok(j) = model.joint_id(name) {
            let joint = &model.joints()[j];
            return Ok((joint.idx_v..joint.idx_v + joint.nv).collect());
        }
        Ok(vec![model.idx_v(name)?])
    }

    /// These joints (or coordinates) without motors.
    pub fn with_unactuated(self, model: &Model, names: &[&str]) -> Result<Self> {
        self.set(model, names, false)
    }

    /// These joints (or coordinates) with motors (e.g. a free-flyer driven as a
    /// simulated holonomic base).
    pub fn with_actuated(self, model: &Model, names: &[&str]) -> Result<Self> {
        self.set(model, names, true)
    }

    fn set(mut self, model: &Model, names: &[&str], on: bool) -> Result<Self> {
        self.check(model)?;
        for name in names {
            for k in Self::coordinates(model, name)? {
                self.actuated[k] = on;
            }
        }
        Ok(Self::from_flags(self.actuated))
    }

    /// `Ok` when this actuation is of `model`'s size.
    pub fn check(&self, model: &Model) -> Result<()> {
        if self.actuated.len() != model.dof() {
            return Err(Error::Dimension {
                argument: "actuation",
                expected: format!("{} velocity coordinates", model.dof()),
                actual: self.actuated.len().to_string(),
            });
        }
        Ok(())
    }

    /// `true` when coordinate `k` has a motor.
    pub fn is_actuated(&self, k: usize) -> bool {
        self.actuated[k]
    }

    /// One flag per velocity coordinate.
    pub fn flags(&self) -> &[bool] {
        &self.actuated
    }

    /// The actuated coordinates, in order.
    pub fn actuated_indices(&self) -> &[usize] {
        &self.indices
    }

    /// The coordinates without a motor, in order.
    pub fn unactuated_indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.actuated.len()).filter(|&k| !self.actuated[k])
    }

    /// The number of actuated coordinates `n_a`.
    pub fn n_actuated(&self) -> usize {
        self.indices.len()
    }

    /// `true` when every coordinate is actuated.
    pub fn is_full(&self) -> bool {
        self.indices.len() == self.actuated.len()
    }

    /// The selection matrix `S` (`n_a × n`): `τ = S Γ`, `Γ = Sᵀ τ`.
    pub fn selection_matrix(&self) -> DMatrix<f64> {
        let mut s = DMatrix::zeros(self.indices.len(), self.actuated.len());
        for (i, &k) in self.indices.iter().enumerate() {
            s[(i, k)] = 1.0;
        }
        s
    }
}
