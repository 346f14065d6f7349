//! The macro/mini decomposition of paper §3.
//!
//! A serial robot `q = [q_M; q_m]` is split at the first mini joint. With `O` the
//! operational point and `m` the task dimension (6 for pose, 3 for position):
//!
//! * Eq. 1: `J_O = [V J_M(E)   Ω J_m(O)]`, `E` the origin of the mini's base link,
//!   `V = [[1, −[r]×], [0, 1]]` with `r = O − E`, `Ω = diag(S_M, S_M)` (`S_M` the mini
//!   base's rotation), `J_m(O)` the mini's own Jacobian in its base frame;
//! * Eq. 3: `A₂₂ = A_m(q_m)`, the mini's mass matrix with its base held fixed;
//! * Eq. 5–7: `Λ_O⁻¹ = Ω Λ_m(O)⁻¹ Ωᵀ + Λ̄_C`, `Λ̄_C = J_O Ā_C J_Oᵀ`,
//!   `Ā_C = A⁻¹ − diag(0, A_m⁻¹)` (positive semidefinite, rank `n_M`);
//! * Theorem 1: `1/(1 + ‖Λ̄_C‖ λ_k(Λ_m(O))) ≤ λ_k(Λ_O)/λ_k(Λ_m(O)) ≤ 1` (the text's
//!   Eq. 8 prints `λ_k(Λ_O L)` where `λ_k(Λ_m(O))` is meant).
//!
//! `A⁻¹` and `A_m⁻¹` are formed explicitly here because `Ā_C` *is* their difference;
//! the control path never forms them.

use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};

pub mod batch;
pub(crate) mod x4;

use super::decomposition::{outputs_of, Decomposition};
use super::op_space::OpSpace;
use super::regularization::Regularization;
use super::task::Task;
use crate::algorithms::cholesky::solve_matrix_in_place;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{get_frame_jacobian, OpPoint, ReferenceFrame};
use crate::error::{Error, Result};
use crate::math::dense::gemm_nn;
use crate::math::spatial::skew;
use crate::model::Model;

/// Where the mini-manipulator starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Split {
    /// The first mini joint, by name.
    Joint(String),
    /// The mini's base link (the macro's last link), by name: the moving joint whose
    /// parent it is starts the mini.
    BaseLink(String),
}

/// The results of [`MacroMini::analyze`] at one configuration. Eigenvalues are sorted
/// largest first; matrices are in world axes unless named otherwise.
#[derive(Debug, Clone)]
pub struct MacroMiniAnalysis {
    /// `Λ_O` of the whole system (m×m).
    pub lambda_o: DMatrix<f64>,
    /// `Λ_m(O)` of the mini alone with its base fixed, in the mini base's axes (m×m).
    pub lambda_m: DMatrix<f64>,
    /// `Ω Λ_m(O) Ωᵀ`: the same in world axes.
    pub lambda_m_world: DMatrix<f64>,
    /// `Ω` (m×m).
    pub omega: DMatrix<f64>,
    /// `V` (6×6).
    pub v_shift: DMatrix<f64>,
    /// `A(q)` (n×n).
    pub mass_matrix: DMatrix<f64>,
    /// `A_m(q_m)` (n_m×n_m), computed on the mini alone.
    pub mass_matrix_mini: DMatrix<f64>,
    /// `Ā_C = A⁻¹ − diag(0, A_m⁻¹)` (n×n), as `W S⁻¹ Wᵀ` (Schur complement).
    pub a_bar_c: DMatrix<f64>,
    /// `A⁻¹ − diag(0, A_m⁻¹)` as a plain difference of the two inverses (for comparison
    /// with `a_bar_c`; it carries the rounding of the cancellation).
    pub a_bar_c_difference: DMatrix<f64>,
    /// `Λ̄_C = J_O Ā_C J_Oᵀ` (m×m).
    pub lambda_bar_c: DMatrix<f64>,
    /// `‖Λ̄_C‖ = λ₁(Λ̄_C)`.
    pub lambda_bar_c_norm: f64,
    /// `λ_k(Λ_O)`.
    pub eig_o: Vec<f64>,
    /// `λ_k(Λ_m(O))`.
    pub eig_m: Vec<f64>,
    /// `λ_k(Λ_O) / λ_k(Λ_m(O))`.
    pub ratios: Vec<f64>,
    /// Theorem 1's lower bounds `1 / (1 + ‖Λ̄_C‖ λ_k(Λ_m(O)))`.
    pub lower_bounds: Vec<f64>,
    /// `‖Λ_O⁻¹ − (Ω Λ_m⁻¹ Ωᵀ + Λ̄_C)‖ / ‖Λ_O⁻¹‖` (max-norm): Eq. 5 to rounding.
    pub eq5_residual: f64,
    /// `‖A₂₂ − A_m‖ / ‖A_m‖` (Eq. 3).
    pub a22_residual: f64,
    /// `‖J_O − [V J_M(E)  Ω J_m(O)]‖ / ‖J_O‖` on the 6 rows (Eq. 1).
    pub eq1_residual: f64,
}

/// The results of [`MacroMini::analyze_bounds`] at one configuration: the numbers of
/// Theorem 1 and the residuals, no matrix. Each array holds the task's `m` entries
/// (largest eigenvalue first), zero beyond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MacroMiniBounds {
    /// The task dimension m (3 or 6).
    pub m: usize,
    /// `λ_k(Λ_O) / λ_k(Λ_m(O))`.
    pub ratios: [f64; 6],
    /// Theorem 1's lower bounds `1 / (1 + ‖Λ̄_C‖ λ_k(Λ_m(O)))`.
    pub lower_bounds: [f64; 6],
    /// `λ_k(Λ_O)`.
    pub eig_o: [f64; 6],
    /// `λ_k(Λ_m(O))`.
    pub eig_m: [f64; 6],
    /// `‖Λ̄_C‖ = λ₁(Λ̄_C)`.
    pub lambda_bar_c_norm: f64,
    /// Eq. 5's residual, as [`MacroMiniAnalysis::eq5_residual`].
    pub eq5_residual: f64,
    /// Eq. 3's residual, as [`MacroMiniAnalysis::a22_residual`].
    pub a22_residual: f64,
}

/// The first mini joint `split` names and `n_M`, its number of ancestors: checks that
/// the split exists, starts exactly one joint (the axes of one multi-axis joint count
/// once) and has a macro (`n_M ≥ 1`).
pub(crate) fn resolve_split(model: &Model, split: &Split) -> Result<(usize, usize)> {
    let s =
        match split {
            Split::Joint(name) => model.idx_v(name)?,
            Split::BaseLink(link) => {
                model.frame_id(link)?;
                // The axes of one multi-axis joint share a parent link and a `q` index.
                let mut starts: Vec<usize> = (0..model.dof())
                    .filter(|&k| model.velocity_joint(k).parent_link == *link)
                    .collect();
                starts.dedup_by_key(|k| model.q_index(*k));
                match starts.as_slice() {
                    [k] => *k,
                    [] => return Err(Error::InvalidElement {
                        kind: "link",
                        name: link.clone(),
                        reason:
                            "no moving joint has this link as its parent, so no mini starts here"
                                .into(),
                    }),
                    _ => return Err(Error::InvalidElement {
                        kind: "link",
                        name: link.clone(),
                        reason:
                            "several moving joints start here; name the first mini joint instead"
                                .into(),
                    }),
                }
            }
        };
    let n_macro = model.support(s).len() - 1;
    if n_macro == 0 {
        return Err(Error::Assumption {
            // The joint, not its first coordinate (`base_joint`, not `base_joint.vx`).
            name: model.velocity_joint(s).name.clone(),
            reason: "no macro joint: the mini would be attached to the fixed base (the paper assumes n_M ≥ 1)".into(),
        });
    }
    Ok((s, n_macro))
}

/// The rows of a pose task (6) or a position task (3), the tasks the analysis takes;
/// `argument` names the argument in the error.
pub(crate) fn task_rows(task: &Task, argument: &'static str) -> Result<usize> {
    if task.has_position() && task.dim() == 3 {
        Ok(3)
    } else if task.dim() == 6 {
        Ok(6)
    } else {
        Err(Error::Dimension {
            argument,
            expected: "a pose task (m = 6) or a position task (m = 3)".into(),
            actual: format!("rows {:?}", task.selected_rows()),
        })
    }
}

/// Body carrying the operational point `point`, which must lie on the mini starting
/// at joint `s`.
pub(crate) fn mini_body(model: &Model, point: &OpPoint, s: usize) -> Result<usize> {
    let frame = model
        .frames()
        .get(point.frame)
        .ok_or_else(|| Error::UnknownName {
            kind: "frame",
            name: format!("#{}", point.frame),
        })?;
    match frame.body {
        Some(b) if (s..=model.subtree_end(s)).contains(&b) => Ok(b),
        _ => Err(Error::Assumption {
            name: frame.name.clone(),
            reason: format!(
                "the operational point is not carried by the mini-manipulator starting at joint '{}'",
                model.velocity_name(s)
            ),
        }),
    }
}

/// A macro/mini system: the workspaces of the whole system's task and of the mini
/// alone. Made once per model, task and split ([`MacroMini::new`]); each
/// [`MacroMini::analyze`] takes the whole model and its [`Data`] (the mini, a sub-model
/// derived from it, is held here with its own workspace). The one-point case of the
/// decomposition [`StackedMacroMini`](super::StackedMacroMini) makes for several points
/// (the same code), with the quantities only one point has: `V`, Eq. 1, `A`, `A_m`, `Ā_C`.
#[derive(Debug, Clone)]
pub struct MacroMini {
    core: Decomposition<OpSpace>,
    /// `S_M` at the last analyzed configuration (`None` before the first).
    base_rotation: Option<Matrix3<f64>>,
    /// Whether `result` is whole: the last call was a successful [`MacroMini::analyze`]
    /// (not [`MacroMini::analyze_bounds`], which leaves the n×n matrices as they were).
    full: bool,
    result: MacroMiniAnalysis,
    a_inv: DMatrix<f64>,
    am_inv: DMatrix<f64>,
    jm_base: DMatrix<f64>,
    /// `Wᵀ` (n_M×n) and `W S⁻¹` (n×n_M), for `Ā_C`.
    wt: DMatrix<f64>,
    ws: DMatrix<f64>,
    /// The mini's lanes for [`MacroMini::analyze_batch`].
    mini_lanes: x4::Lanes,
}

impl MacroMini {
    /// Sets up the analysis of `model` for `task` — [`Task::pose`] (`m = 6`) or
    /// [`Task::position`] (`m = 3`) at a point carried by the mini — split at `split`.
    ///
    /// Checks the paper's assumptions and says which one fails: `n_M ≥ 1`, `n_m ≥ m`
    /// (the paper's `n_m = m`, or a redundant mini: Eq. 5 and Theorem 1 need only
    /// `A₂₂ = A_m` and `J_m` of full row rank),
    /// the macro joints are exactly the ancestors of the mini's first joint, and every
    /// joint of the model is either a macro joint or a mini joint on the chain to `O`.
    pub fn new(model: &Model, task: Task, split: Split) -> Result<Self> {
        let point = *task.point();
        task.validate(model)?;
        let m = task_rows(&task, "task")?;
        let (s, n_macro) = resolve_split(model, &split)?;
        let split_name = model.velocity_name(s).to_string();
        let body = mini_body(model, &point, s)?;
        let frame = &model.frames()[point.frame];
        let chain = model.support(body);
        let n_mini = chain.len() - n_macro;
        if n_mini < m {
            return Err(Error::Assumption {
                name: split_name,
                reason: format!(
                    "the mini has n_m = {n_mini} joints on the chain to '{}' but the task has m = {m}: the mini alone must span the operational space (n_m ≥ m)",
                    frame.name
                ),
            });
        }
        if let Some(k) = (0..model.dof()).find(|k| !chain.contains(k)) {
            return Err(Error::Assumption {
                name: model.velocity_name(k).to_string(),
                reason: format!(
                    "neither a macro joint (an ancestor of '{split_name}') nor a mini joint on the chain to '{}': the analysis needs a serial macro/mini chain",
                    frame.name
                ),
            });
        }
        let mini = model.subtree_model(s)?;
        let mini_lanes = x4::Lanes::new(&mini);
        let mini_point = OpPoint {
            frame: mini.frame_id(&frame.name)?,
            offset: point.offset,
        };
        let task = |p: OpPoint| {
            if m == 3 {
                Task::position(p)
            } else {
                Task::pose(p)
            }
        };
        let whole = OpSpace::new(model, task(point))?;
        let mini_os = OpSpace::new(&mini, task(mini_point))?;
        let n = model.dof();
        let z = |r, c| DMatrix::zeros(r, c);
        Ok(Self {
            core: Decomposition::new(model, s, n_macro, mini, whole, mini_os, vec![m])?,
            base_rotation: None,
            full: false,
            result: MacroMiniAnalysis {
                lambda_o: z(m, m),
                lambda_m: z(m, m),
                lambda_m_world: z(m, m),
                omega: z(m, m),
                v_shift: z(6, 6),
                mass_matrix: z(n, n),
                mass_matrix_mini: z(n_mini, n_mini),
                a_bar_c: z(n, n),
                a_bar_c_difference: z(n, n),
                lambda_bar_c: z(m, m),
                lambda_bar_c_norm: 0.0,
                eig_o: vec![0.0; m],
                eig_m: vec![0.0; m],
                ratios: vec![0.0; m],
                lower_bounds: vec![0.0; m],
                eq5_residual: 0.0,
                a22_residual: 0.0,
                eq1_residual: 0.0,
            },
            a_inv: z(n, n),
            am_inv: z(n_mini, n_mini),
            jm_base: z(6, n),
            wt: z(n_macro, n),
            ws: z(n, n_macro),
            mini_lanes,
        })
    }

    /// The regularization of both `Λ_O` (the whole system's) and `Λ_m` (the mini's
    /// alone), as [`OpSpace::with_regularization`] (default: none, a singular task is an
    /// error naming which of the two is singular).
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

    /// `n_m` (≥ m; > m for a redundant mini).
    pub fn n_mini(&self) -> usize {
        self.core.n_mini()
    }

    /// The task dimension m.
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

    /// The last analysis (`None` before the first [`MacroMini::analyze`], after a failed
    /// one, and after [`MacroMini::analyze_bounds`]).
    pub fn last(&self) -> Option<&MacroMiniAnalysis> {
        (self.full && self.base_rotation.is_some()).then_some(&self.result)
    }

    /// Theorem 1 and Eq. 5 at `q` (length nq) without the n×n matrices of
    /// [`MacroMini::analyze`] (`A`, `A_m`, `A⁻¹`, `Ā_C`, `V`, Eq. 1): what a sweep over
    /// many configurations keeps (one row of [`MacroMini::analyze_batch`]). The same code as
    /// [`MacroMini::analyze`] up to those matrices, so every number it returns is bit for
    /// bit the one `analyze` gives. [`MacroMini::effective_masses`] and
    /// [`MacroMini::mini_base_rotation`] then refer to `q`; [`MacroMini::last`] is `None`
    /// until the next `analyze`. Allocates nothing.
    pub fn analyze_bounds(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<MacroMiniBounds> {
        self.base_rotation = None;
        self.full = false;
        let r = &mut self.result;
        let (sm, _) = self.core.analyze(model, data, q, outputs_of!(r))?;
        self.base_rotation = Some(sm);
        let m = r.ratios.len();
        let mut b = MacroMiniBounds {
            m,
            ratios: [0.0; 6],
            lower_bounds: [0.0; 6],
            eig_o: [0.0; 6],
            eig_m: [0.0; 6],
            lambda_bar_c_norm: r.lambda_bar_c_norm,
            eq5_residual: r.eq5_residual,
            a22_residual: r.a22_residual,
        };
        b.ratios[..m].copy_from_slice(&r.ratios);
        b.lower_bounds[..m].copy_from_slice(&r.lower_bounds);
        b.eig_o[..m].copy_from_slice(&r.eig_o);
        b.eig_m[..m].copy_from_slice(&r.eig_m);
        Ok(b)
    }

    /// Computes every quantity of §3 at `q` (length n) of `model` — the model this
    /// analysis was made for — with `data` its workspace.
    pub fn analyze(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<&MacroMiniAnalysis> {
        self.base_rotation = None;
        self.full = false;
        let r = &mut self.result;
        let (sm, e) = self.core.analyze(model, data, q, outputs_of!(r))?;
        let core = &self.core;
        let (n, s) = (model.dof(), core.split);
        r.mass_matrix.copy_from(data.mass_matrix());
        r.mass_matrix_mini.copy_from(core.mini_data.mass_matrix());
        // V = [[1, −[O − E]×], [0, 1]], E the origin of the mini's base link.
        let o = *core.whole.pose(0).1;
        let mut v6 = Matrix6::identity();
        v6.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(o - e))));
        r.v_shift.copy_from(&v6);
        let mut omega6 = Matrix6::zeros();
        omega6.fixed_view_mut::<3, 3>(0, 0).copy_from(&sm);
        omega6.fixed_view_mut::<3, 3>(3, 3).copy_from(&sm);
        // Eq. 1 on the six rows.
        let j_o = core.whole.full_jacobian();
        let j_m = core.mini_os.full_jacobian();
        get_frame_jacobian(
            model,
            data,
            &OpPoint::frame_origin(core.base_frame),
            ReferenceFrame::LocalWorldAligned,
            &mut self.jm_base,
        )?;
        let mut err: f64 = 0.0;
        for c in 0..n {
            let col: nalgebra::Vector6<f64> = if c < s {
                v6 * nalgebra::Vector6::from_iterator(self.jm_base.column(c).iter().copied())
            } else {
                omega6 * nalgebra::Vector6::from_iterator(j_m.column(c - s).iter().copied())
            };
            for k in 0..6 {
                err = err.max((j_o[(k, c)] - col[k]).abs());
            }
        }
        r.eq1_residual = err / j_o.amax();
        // Ā_C = W S⁻¹ Wᵀ (the decomposition's W and S⁻¹); `a_bar_c_difference` keeps the
        // plain difference A⁻¹ − diag(0, A_m⁻¹) for comparison.
        let nm = core.n_mini();
        core.sc.w.transpose_to(&mut self.wt);
        gemm_nn(1.0, &core.sc.w, &core.sc.schur_inv, 0.0, &mut self.ws);
        gemm_nn(1.0, &self.ws, &self.wt, 0.0, &mut r.a_bar_c);
        self.a_inv.fill_with_identity();
        solve_matrix_in_place(model, data, &mut self.a_inv)?;
        self.am_inv.fill_with_identity();
        solve_matrix_in_place(&core.mini, &core.mini_data, &mut self.am_inv)?;
        r.a_bar_c_difference.copy_from(&self.a_inv);
        let mut blk = r.a_bar_c_difference.view_mut((s, s), (nm, nm));
        blk -= &self.am_inv;
        self.base_rotation = Some(sm);
        self.full = true;
        Ok(&self.result)
    }

    /// Effective masses at `O` along the world unit direction `u` (translational):
    /// `(whole, mini alone)`, each as `uᵀΛu` (moving along `u`, paper Figure 1) and
    /// `1/(uᵀΛ⁻¹u)` (pushed along `u`), at the configuration of the last
    /// [`MacroMini::analyze`] (an error before the first). The mini's are taken with `u`
    /// expressed in its base axes.
    pub fn effective_masses(&self, u: &Vector3<f64>) -> Result<[f64; 4]> {
        let sm = self.mini_base_rotation()?;
        let ul: Vector3<f64> = sm.transpose() * u;
        let pad = |x: &Vector3<f64>| {
            let mut d = [0.0; 6];
            d[..3].copy_from_slice(x.as_slice());
            d
        };
        let m = self.dim();
        let (dw, dl) = (pad(u), pad(&ul));
        Ok([
            self.core.whole.effective_mass_moving_along(&dw[..m])?,
            self.core.whole.effective_mass_pushed_along(&dw[..m])?,
            self.core.mini_os.effective_mass_moving_along(&dl[..m])?,
            self.core.mini_os.effective_mass_pushed_along(&dl[..m])?,
        ])
    }

    /// Rotation `S_M` of the mini's base in the world at the last analyzed configuration
    /// (an error before the first [`MacroMini::analyze`]).
    pub fn mini_base_rotation(&self) -> Result<Matrix3<f64>> {
        self.base_rotation.ok_or_else(|| Error::InvalidState {
            what: "no configuration analyzed yet: call MacroMini::analyze first".into(),
        })
    }
}
