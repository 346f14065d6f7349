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

use super::macro_mini::{mini_body, resolve_split, task_rows, Split};
use super::stacked::{LambdaRoute, StackedOpSpace};
use super::task::Task;
use crate::algorithms::cholesky::solve_matrix_in_place;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::OpPoint;
use crate::algorithms::kinematics::frame_unchecked;
use crate::error::{Error, Result};
use crate::math::dense::{cholesky_dyn, cholesky_inverse_dyn, sym_eigen_dyn};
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
/// configuration).
#[derive(Debug, Clone)]
pub struct StackedMacroMini {
    mini: Model,
    mini_data: Data,
    whole: StackedOpSpace,
    mini_os: StackedOpSpace,
    /// Rows of each task (3 or 6).
    dims: Vec<usize>,
    split: usize,
    n_macro: usize,
    base_frame: usize,
    /// The mini's coordinates in `q`.
    q_range: std::ops::Range<usize>,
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
        let base_frame = model.frame_id(&model.velocity_joint(s).parent_link)?;
        let z = |r, c| DMatrix::zeros(r, c);
        Ok(Self {
            mini_data: Data::new(&mini),
            mini,
            whole,
            mini_os,
            dims,
            split: s,
            n_macro,
            base_frame,
            q_range: model.subtree_q_range(s),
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

    /// `n_M`.
    pub fn n_macro(&self) -> usize {
        self.n_macro
    }

    /// `n_m`.
    pub fn n_mini(&self) -> usize {
        self.mini.dof()
    }

    /// The stacked task dimension `m`.
    pub fn dim(&self) -> usize {
        self.dims.iter().sum()
    }

    /// Index of the first mini joint.
    pub fn split(&self) -> usize {
        self.split
    }

    /// The mini-manipulator alone, base fixed.
    pub fn mini_model(&self) -> &Model {
        &self.mini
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
        model.check_q(q)?;
        let (m, s, nmac) = (self.dim(), self.split, self.n_macro);
        let nm = self.mini.dof();
        self.whole.compute_lambda(model, data, q)?;
        self.mini_os
            .compute_lambda(&self.mini, &mut self.mini_data, &q[self.q_range.clone()])?;
        let r = &mut self.result;
        r.lambda_o.copy_from(self.whole.lambda());
        r.lambda_m.copy_from(self.mini_os.lambda());
        // Ω = blockdiag(Ωᵢ), Ωᵢ = diag(S_M, S_M) or S_M.
        let (sm, _) = frame_unchecked(model, data, self.base_frame);
        r.omega.as_mut_slice().fill(0.0);
        let mut row = 0;
        for &d in &self.dims {
            for b in 0..d / 3 {
                r.omega
                    .fixed_view_mut::<3, 3>(row + 3 * b, row + 3 * b)
                    .copy_from(&sm);
            }
            row += d;
        }
        r.lambda_m_world = &r.omega * &r.lambda_m * r.omega.transpose();
        // Eq. 3.
        let a = data.mass_matrix();
        let am = self.mini_data.mass_matrix();
        let mut a22: f64 = 0.0;
        for i in 0..nm {
            for j in 0..nm {
                a22 = a22.max((a[(s + i, s + j)] - am[(i, j)]).abs());
            }
        }
        r.a22_residual = a22 / am.amax();
        // Ā_C = W S⁻¹ Wᵀ, W = [1; −A_m⁻¹A₂₁], S = A₁₁ − A₁₂A_m⁻¹A₂₁ (as in MacroMini), so
        // Λ̄_C = (J W) S⁻¹ (J W)ᵀ.
        let mut x = a.view((s, 0), (nm, nmac)).into_owned();
        solve_matrix_in_place(&self.mini, &self.mini_data, &mut x)?;
        let schur = a.view((0, 0), (nmac, nmac)) - a.view((0, s), (nmac, nm)) * &x;
        let mut l = DMatrix::zeros(nmac, nmac);
        if !cholesky_dyn(&schur, &mut l) {
            return Err(Error::Singular {
                what: "the Schur complement A₁₁ − A₁₂A₂₂⁻¹A₂₁ is not positive definite".into(),
            });
        }
        let mut schur_inv = DMatrix::zeros(nmac, nmac);
        cholesky_inverse_dyn(&l, &mut schur_inv);
        let j = self.whole.jacobian();
        let jw = j.columns(0, nmac) - j.columns(s, nm) * &x;
        r.lambda_bar_c = &jw * &schur_inv * jw.transpose();
        // Eq. 5.
        let rhs = &r.omega * self.mini_os.lambda_inv() * r.omega.transpose() + &r.lambda_bar_c;
        let lam_inv = self.whole.lambda_inv();
        r.eq5_residual = (lam_inv - rhs).amax() / lam_inv.amax();
        // Eigenvalues and Theorem 1.
        let eig = |x: &DMatrix<f64>| {
            let mut w = x.clone();
            let mut vals = vec![0.0; m];
            let mut vecs = DMatrix::zeros(m, m);
            let mut order = vec![0; m];
            sym_eigen_dyn(&mut w, &mut vals, &mut vecs, &mut order);
            vals
        };
        let (eo, em, ec) = (eig(&r.lambda_o), eig(&r.lambda_m), eig(&r.lambda_bar_c));
        r.lambda_bar_c_norm = ec[0].max(0.0);
        for k in 0..m {
            r.eig_o[k] = eo[k];
            r.eig_m[k] = em[k];
            r.ratios[k] = eo[k] / em[k];
            r.lower_bounds[k] = 1.0 / (1.0 + r.lambda_bar_c_norm * em[k]);
        }
        self.analyzed = true;
        Ok(&self.result)
    }
}
