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

use crate::math::dense::{cholesky_dyn, cholesky_inverse_dyn, small_gemm, sym_eigen};

use super::quantities::OpSpace;
use super::regularization::Regularization;
use super::task::Task;
use crate::algorithms::cholesky::solve_matrix_in_place;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{get_frame_jacobian, OpPoint, ReferenceFrame};
use crate::algorithms::kinematics::frame_unchecked;
use crate::error::{Error, Result};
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
            name: model.velocity_name(s).to_string(),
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
/// derived from it, is held here with its own workspace).
#[derive(Debug, Clone)]
pub struct MacroMini {
    mini: Model,
    mini_data: Data,
    whole: OpSpace,
    mini_os: OpSpace,
    dof: usize,
    split: usize,
    n_macro: usize,
    base_frame: usize,
    m: usize,
    /// `S_M` at the last analyzed configuration (`None` before the first).
    base_rotation: Option<Matrix3<f64>>,
    result: MacroMiniAnalysis,
    a_inv: DMatrix<f64>,
    am_inv: DMatrix<f64>,
    jm_base: DMatrix<f64>,
    scratch: Scratch,
}

/// The intermediate products of [`MacroMini::analyze`], sized once: the analysis
/// allocates nothing.
#[derive(Debug, Clone)]
struct Scratch {
    /// `A_m⁻¹ A₂₁` (n_m×n_M).
    x: DMatrix<f64>,
    /// `S = A₁₁ − A₁₂ A_m⁻¹ A₂₁`, its factor and inverse (n_M×n_M).
    schur: DMatrix<f64>,
    schur_l: DMatrix<f64>,
    schur_inv: DMatrix<f64>,
    /// `W = [1; −A_m⁻¹A₂₁]` (n×n_M), its transpose, and `W S⁻¹`.
    w: DMatrix<f64>,
    wt: DMatrix<f64>,
    ws: DMatrix<f64>,
    /// `J W` (m×n_M), its transpose, and `J W S⁻¹`.
    jw: DMatrix<f64>,
    jwt: DMatrix<f64>,
    jws: DMatrix<f64>,
    /// `Ωᵀ`, an m×m product, and the right-hand side of Eq. 5 (m×m).
    omega_t: DMatrix<f64>,
    mm: DMatrix<f64>,
    rhs: DMatrix<f64>,
}

impl Scratch {
    fn new(n: usize, n_macro: usize, m: usize) -> Self {
        let z = DMatrix::zeros;
        let nm = n - n_macro;
        Self {
            x: z(nm, n_macro),
            schur: z(n_macro, n_macro),
            schur_l: z(n_macro, n_macro),
            schur_inv: z(n_macro, n_macro),
            w: z(n, n_macro),
            wt: z(n_macro, n),
            ws: z(n, n_macro),
            jw: z(m, n_macro),
            jwt: z(n_macro, m),
            jws: z(m, n_macro),
            omega_t: z(m, m),
            mm: z(m, m),
            rhs: z(m, m),
        }
    }
}

/// A singular-task error said of `what` (the whole system's `Λ_O` or the mini's
/// `Λ_m`); other errors unchanged.
fn which(what: &str, e: Error) -> Error {
    match e {
        Error::Singular { what: w } => Error::Singular {
            what: format!("{what}: {w}"),
        },
        other => other,
    }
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
        let base_frame = model.frame_id(&model.velocity_joint(s).parent_link)?;
        let n = model.dof();
        let z = |r, c| DMatrix::zeros(r, c);
        Ok(Self {
            mini_data: Data::new(&mini),
            whole,
            mini_os,
            dof: n,
            split: s,
            n_macro,
            base_frame,
            m,
            base_rotation: None,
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
            scratch: Scratch::new(n, n_macro, m),
            mini,
        })
    }

    /// The regularization of both `Λ_O` (the whole system's) and `Λ_m` (the mini's
    /// alone), as [`OpSpace::with_regularization`] (default: none, a singular task is an
    /// error naming which of the two is singular).
    pub fn with_regularization(mut self, r: Regularization) -> Self {
        self.whole = self.whole.with_regularization(r);
        self.mini_os = self.mini_os.with_regularization(r);
        self
    }

    /// Changes the regularization of both `Λ_O` and `Λ_m` in place (no allocation).
    pub fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        self.whole.set_regularization(r)?;
        self.mini_os.set_regularization(r)
    }

    /// `n_M`.
    pub fn n_macro(&self) -> usize {
        self.n_macro
    }

    /// `n_m` (≥ m; > m for a redundant mini).
    pub fn n_mini(&self) -> usize {
        self.dof - self.n_macro
    }

    /// The task dimension m.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// Index of the first mini joint.
    pub fn split(&self) -> usize {
        self.split
    }

    /// The mini-manipulator alone, base fixed.
    pub fn mini_model(&self) -> &Model {
        &self.mini
    }

    /// The last analysis (`None` before the first [`MacroMini::analyze`]).
    pub fn last(&self) -> Option<&MacroMiniAnalysis> {
        self.base_rotation.map(|_| &self.result)
    }

    /// Computes every quantity of §3 at `q` (length n) of `model` — the model this
    /// analysis was made for — with `data` its workspace.
    pub fn analyze(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<&MacroMiniAnalysis> {
        // Another model than this analysis was made for is refused by the whole task's
        // `OpSpace` (its model stamp), with `data` checked there too.
        let n = self.dof;
        model.check_q(q)?;
        self.base_rotation = None;
        let (m, s, nm) = (self.dim(), self.split, self.n_mini());
        let r = &mut self.result;
        // The whole system: Λ_O (and A, its factor, J_O).
        self.whole
            .compute_lambda(model, data, q)
            .map_err(|e| which("the whole system's Λ_O", e))?;
        // The mini alone at q_m.
        self.mini_os
            .compute_lambda(
                &self.mini,
                &mut self.mini_data,
                &q[model.subtree_q_range(s)],
            )
            .map_err(|e| which("the mini's Λ_m (the mini alone, its base fixed)", e))?;
        let lam_o = self.whole.lambda6();
        let lam_m = self.mini_os.lambda6();
        for i in 0..m {
            for j in 0..m {
                r.lambda_o[(i, j)] = lam_o[(i, j)];
                r.lambda_m[(i, j)] = lam_m[(i, j)];
            }
        }
        r.mass_matrix.copy_from(data.mass_matrix());
        r.mass_matrix_mini.copy_from(self.mini_data.mass_matrix());
        // Ω and V.
        let (sm, e) = frame_unchecked(model, data, self.base_frame);
        let o = *self.whole.point_pose().1;
        let mut omega6 = Matrix6::zeros();
        omega6.fixed_view_mut::<3, 3>(0, 0).copy_from(&sm);
        omega6.fixed_view_mut::<3, 3>(3, 3).copy_from(&sm);
        r.omega.copy_from(&omega6.view((0, 0), (m, m)));
        let mut v6 = Matrix6::identity();
        v6.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-skew(&(o - e))));
        r.v_shift.copy_from(&v6);
        let sc = &mut self.scratch;
        r.omega.transpose_to(&mut sc.omega_t);
        small_gemm(&r.omega, &r.lambda_m, 0.0, &mut sc.mm);
        small_gemm(&sc.mm, &sc.omega_t, 0.0, &mut r.lambda_m_world);
        // Eq. 3: A₂₂ = A_m.
        let mut a22_err: f64 = 0.0;
        for i in 0..nm {
            for j in 0..nm {
                let d = r.mass_matrix[(s + i, s + j)] - r.mass_matrix_mini[(i, j)];
                a22_err = a22_err.max(d.abs());
            }
        }
        r.a22_residual = a22_err / r.mass_matrix_mini.amax();
        // Eq. 1 on the six rows.
        let j_o = self.whole.full_jacobian();
        let j_m = self.mini_os.full_jacobian();
        get_frame_jacobian(
            model,
            data,
            &OpPoint::frame_origin(self.base_frame),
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
        // Ā_C = A⁻¹ − diag(0, A_m⁻¹), formed as the Schur-complement product
        // W S⁻¹ Wᵀ with W = [1; −A_m⁻¹A₂₁] and S = A₁₁ − A₁₂ A_m⁻¹ A₂₁: positive
        // semidefinite of rank n_M by construction, without the cancellation of the
        // difference (A is ill-conditioned when the mini is light). `a_bar_c_difference`
        // keeps the plain difference for comparison.
        let nmac = self.n_macro;
        let a = &r.mass_matrix;
        sc.x.copy_from(&a.view((s, 0), (nm, nmac)));
        solve_matrix_in_place(&self.mini, &self.mini_data, &mut sc.x)?;
        sc.schur.copy_from(&a.view((0, 0), (nmac, nmac)));
        sc.schur.gemm(-1.0, &a.view((0, s), (nmac, nm)), &sc.x, 1.0);
        if !cholesky_dyn(&sc.schur, &mut sc.schur_l) {
            return Err(Error::Singular {
                what: "Ā_C (for Λ̄_C, Eq. 7): the Schur complement A₁₁ − A₁₂A₂₂⁻¹A₂₁ of the macro is not positive definite".into(),
            });
        }
        cholesky_inverse_dyn(&sc.schur_l, &mut sc.schur_inv);
        sc.w.as_mut_slice().fill(0.0);
        sc.w.view_mut((0, 0), (nmac, nmac)).fill_with_identity();
        let mut lower = sc.w.view_mut((s, 0), (nm, nmac));
        lower.copy_from(&sc.x);
        lower.neg_mut();
        sc.w.transpose_to(&mut sc.wt);
        sc.w.mul_to(&sc.schur_inv, &mut sc.ws);
        sc.ws.mul_to(&sc.wt, &mut r.a_bar_c);
        self.whole.jacobian().mul_to(&sc.w, &mut sc.jw);
        sc.jw.transpose_to(&mut sc.jwt);
        sc.jw.mul_to(&sc.schur_inv, &mut sc.jws);
        sc.jws.mul_to(&sc.jwt, &mut r.lambda_bar_c);
        self.a_inv.fill_with_identity();
        solve_matrix_in_place(model, data, &mut self.a_inv)?;
        self.am_inv.fill_with_identity();
        solve_matrix_in_place(&self.mini, &self.mini_data, &mut self.am_inv)?;
        r.a_bar_c_difference.copy_from(&self.a_inv);
        let mut blk = r.a_bar_c_difference.view_mut((s, s), (nm, nm));
        blk -= &self.am_inv;
        // Eq. 5 residual.
        let lam_inv_o = self.whole.lambda_inv();
        let lam_inv_m = self.mini_os.lambda_inv();
        let sc = &mut self.scratch;
        small_gemm(&r.omega, &lam_inv_m, 0.0, &mut sc.mm);
        sc.rhs.copy_from(&r.lambda_bar_c);
        small_gemm(&sc.mm, &sc.omega_t, 1.0, &mut sc.rhs);
        let mut eq5_err: f64 = 0.0;
        for i in 0..m {
            for j in 0..m {
                eq5_err = eq5_err.max((lam_inv_o[(i, j)] - sc.rhs[(i, j)]).abs());
            }
        }
        r.eq5_residual = eq5_err / lam_inv_o.amax();
        // Eigenvalues and Theorem 1.
        let eig = |x: &DMatrix<f64>| {
            let mut a = Matrix6::zeros();
            a.view_mut((0, 0), (m, m)).copy_from(x);
            let mut vals = [0.0; 6];
            let mut vecs = Matrix6::zeros();
            sym_eigen(&a, m, &mut vals, &mut vecs);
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
        self.base_rotation = Some(sm);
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
            self.whole.effective_mass_moving_along(&dw[..m])?,
            self.whole.effective_mass_pushed_along(&dw[..m])?,
            self.mini_os.effective_mass_moving_along(&dl[..m])?,
            self.mini_os.effective_mass_pushed_along(&dl[..m])?,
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
