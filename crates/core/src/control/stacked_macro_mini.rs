//! The macro/mini decomposition of paper §3 for several operational points at once: both
//! hands of a humanoid whose arms ride on a floating trunk, or two tools of a dual-arm
//! mini on a mobile base.
//!
//! With the tasks stacked (`m = Σ mᵢ` rows, each a pose, `mᵢ = 6`, or a position,
//! `mᵢ = 3`) and one split (the mini is the subtree of its first joint and carries every
//! point), the paper's derivation goes through unchanged: `A₂₂ = A_m` (Eq. 3), and with
//! `Ω = blockdiag(Ωᵢ)` (`Ωᵢ = diag(S_M, S_M)` or `S_M`),
//!
//! * Eq. 5: `Λ_O⁻¹ = Ω Λ_m⁻¹ Ωᵀ + Λ̄_C`, `Λ̄_C = J Ā_C Jᵀ ⪰ 0`, `Ā_C = A⁻¹ − diag(0, A_m⁻¹)`;
//! * Theorem 1: `1/(1 + ‖Λ̄_C‖ λ_k(Λ_m)) ≤ λ_k(Λ_O)/λ_k(Λ_m) ≤ 1`, `k = 1..m` (Weyl's
//!   inequalities on `Λ_O⁻¹ ⪰ Ω Λ_m⁻¹ Ωᵀ` and `Λ_O⁻¹ ⪯ Ω Λ_m⁻¹ Ωᵀ + ‖Λ̄_C‖ 1`),
//!
//! where `Λ_m` is the mini's stacked task inertia with its base held fixed. It needs the
//! mini's stacked Jacobian of full row rank (`n_m ≥ m`).

use nalgebra::DMatrix;

use super::decomposition::{outputs_of, Decomposition};
use super::macro_mini::{mini_body, resolve_split, task_rows, Split};
use super::regularization::Regularization;
use super::stacked_op_space::{LambdaRoute, StackedOpSpace};
use super::task::Task;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::OpPoint;
use crate::error::{Error, Result};
use crate::model::Model;

/// The results of [`StackedMacroMini::analyze`] at one configuration (world axes unless
/// named otherwise; eigenvalues largest first).
#[derive(Debug, Clone)]
pub struct StackedMacroMiniAnalysis {
    /// `Λ_O` of the whole system for the stacked task (m×m).
    pub lambda_o: DMatrix<f64>,
    /// `Λ_m` of the mini alone, base fixed, in the mini base's axes (m×m).
    pub lambda_m: DMatrix<f64>,
    /// `Ω Λ_m Ωᵀ`: the same in world axes.
    pub lambda_m_world: DMatrix<f64>,
    /// `Ω = blockdiag(Ωᵢ)` (m×m).
    pub omega: DMatrix<f64>,
    /// `Λ̄_C = J Ā_C Jᵀ` (m×m).
    pub lambda_bar_c: DMatrix<f64>,
    /// `‖Λ̄_C‖ = λ₁(Λ̄_C)`.
    pub lambda_bar_c_norm: f64,
    /// `λ_k(Λ_O)`.
    pub eig_o: Vec<f64>,
    /// `λ_k(Λ_m)`.
    pub eig_m: Vec<f64>,
    /// `λ_k(Λ_O) / λ_k(Λ_m)`.
    pub ratios: Vec<f64>,
    /// Theorem 1's lower bounds `1 / (1 + ‖Λ̄_C‖ λ_k(Λ_m))`.
    pub lower_bounds: Vec<f64>,
    /// `‖Λ_O⁻¹ − (Ω Λ_m⁻¹ Ωᵀ + Λ̄_C)‖ / ‖Λ_O⁻¹‖` (max-norm): Eq. 5 to rounding.
    pub eq5_residual: f64,
    /// `‖A₂₂ − A_m‖ / ‖A_m‖` (Eq. 3).
    pub a22_residual: f64,
}

/// The macro/mini analysis of a stacked task: the workspaces of the whole system and of
/// the mini alone ([`StackedMacroMini::new`] once, [`StackedMacroMini::analyze`] per
/// configuration, which allocates nothing). The same decomposition as
/// [`MacroMini`](super::MacroMini), whose one point is the case `m ≤ 6`.
#[derive(Debug, Clone)]
pub struct StackedMacroMini {
    core: Decomposition<StackedOpSpace>,
    result: StackedMacroMiniAnalysis,
    analyzed: bool,
}

impl StackedMacroMini {
    /// Sets up the analysis of `model` for the stack of `tasks` — each [`Task::pose`]
    /// or [`Task::position`] at a point carried by the mini — split at `split`. Checks
    /// the assumptions as [`MacroMini::new`](super::MacroMini::new) does, over the
    /// union of the chains to the points: `n_M ≥ 1`, every joint either a macro joint
    /// (an ancestor of the split) or a mini joint on the chain to some point, and
    /// `n_m ≥ m`.
    pub fn new(model: &Model, tasks: &[Task], split: Split) -> Result<Self> {
        if tasks.is_empty() {
            return Err(Error::Dimension {
                argument: "tasks",
                expected: "at least one task".into(),
                actual: "0".into(),
            });
        }
        let (s, n_macro) = resolve_split(model, &split)?;
        let split_name = model.velocity_name(s).to_string();
        let mut dims = Vec::with_capacity(tasks.len());
        let mut on_chain = vec![false; model.dof()];
        let mut mini_tasks = Vec::with_capacity(tasks.len());
        for t in tasks {
            t.validate(model)?;
            let point = *t.point();
            let dim = task_rows(t, "tasks")?;
            dims.push(dim);
            let body = mini_body(model, &point, s)?;
            let frame = &model.frames()[point.frame];
            for &k in model.support(body) {
                on_chain[k] = true;
            }
            mini_tasks.push((frame.name.clone(), point.offset, dim));
        }
        if let Some(k) = (0..model.dof()).find(|&k| !on_chain[k]) {
            return Err(Error::Assumption {
                name: model.velocity_name(k).to_string(),
                reason: "neither a macro joint (an ancestor of the split) nor a mini joint on the chain to one of the points: the analysis needs a macro carrying a mini tree that reaches every point".into(),
            });
        }
        let m: usize = dims.iter().sum();
        let n_mini = model.dof() - n_macro;
        if n_mini < m {
            return Err(Error::Assumption {
                name: split_name,
                reason: format!(
                    "the mini has n_m = {n_mini} joints but the stacked task has m = {m}: the mini alone must span the operational space (n_m ≥ m)"
                ),
            });
        }
        let mini = model.subtree_model(s)?;
        let mini_tasks: Vec<Task> = mini_tasks
            .into_iter()
            .map(|(name, offset, dim)| {
                let p = OpPoint {
                    frame: mini.frame_id(&name)?,
                    offset,
                };
                Ok(if dim == 3 {
                    Task::position(p)
                } else {
                    Task::pose(p)
                })
            })
            .collect::<Result<_>>()?;
        // The analysis solves with A's factor: the sparse route, whatever `Auto` would take.
        let whole = StackedOpSpace::new(model, tasks)?.with_route(LambdaRoute::SparseFactor);
        let mini_os =
            StackedOpSpace::new(&mini, &mini_tasks)?.with_route(LambdaRoute::SparseFactor);
        let z = |r, c| DMatrix::zeros(r, c);
        Ok(Self {
            core: Decomposition::new(model, s, n_macro, mini, whole, mini_os, dims)?,
            result: StackedMacroMiniAnalysis {
                lambda_o: z(m, m),
                lambda_m: z(m, m),
                lambda_m_world: z(m, m),
                omega: z(m, m),
                lambda_bar_c: z(m, m),
                lambda_bar_c_norm: 0.0,
                eig_o: vec![0.0; m],
                eig_m: vec![0.0; m],
                ratios: vec![0.0; m],
                lower_bounds: vec![0.0; m],
                eq5_residual: 0.0,
                a22_residual: 0.0,
            },
            analyzed: false,
        })
    }

    /// The regularization of both `Λ_O` and `Λ_m`, as [`MacroMini::with_regularization`](super::MacroMini::with_regularization).
    pub fn with_regularization(mut self, r: Regularization) -> Self {
        self.core = self.core.with_regularization(r);
        self
    }

    /// Changes the regularization of both `Λ_O` and `Λ_m` in place (no allocation).
    pub fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        self.core.set_regularization(r)
    }

    /// `n_M`.
    pub fn n_macro(&self) -> usize {
        self.core.n_macro
    }

    /// `n_m`.
    pub fn n_mini(&self) -> usize {
        self.core.n_mini()
    }

    /// The stacked task dimension `m`.
    pub fn dim(&self) -> usize {
        self.core.dim()
    }

    /// Index of the first mini joint.
    pub fn split(&self) -> usize {
        self.core.split
    }

    /// The mini-manipulator alone, base fixed.
    pub fn mini_model(&self) -> &Model {
        &self.core.mini
    }

    /// The last analysis (`None` before the first [`StackedMacroMini::analyze`]).
    pub fn last(&self) -> Option<&StackedMacroMiniAnalysis> {
        self.analyzed.then_some(&self.result)
    }

    /// Computes every quantity of §3 for the stacked task at `q` (length `nq`) of
    /// `model` — the model this analysis was made for — with `data` its workspace.
    pub fn analyze(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<&StackedMacroMiniAnalysis> {
        self.analyzed = false;
        let r = &mut self.result;
        self.core.analyze(model, data, q, outputs_of!(r))?;
        self.analyzed = true;
        Ok(&self.result)
    }
}
