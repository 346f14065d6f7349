//! The macro/mini decomposition of paper §3, once for any task dimension: the one core
//! behind [`MacroMini`](super::MacroMini) (one point, `m ≤ 6`) and
//! [`StackedMacroMini`](super::StackedMacroMini) (several points stacked, `m = Σ mᵢ`).
//!
//! With `q = [q_M; q_m]` split at the first mini joint, `Λ_m` the mini's task inertia with
//! its base held fixed and `Ω = blockdiag(S_M, …)` (the mini base's rotation once per
//! three task rows):
//!
//! * Eq. 3: `A₂₂ = A_m`;
//! * Eq. 5–7: `Λ_O⁻¹ = Ω Λ_m⁻¹ Ωᵀ + Λ̄_C`, `Λ̄_C = J Ā_C Jᵀ`, formed as
//!   `(J W) S⁻¹ (J W)ᵀ` with `W = [1; −A_m⁻¹A₂₁]` and the macro's Schur complement
//!   `S = A₁₁ − A₁₂A_m⁻¹A₂₁` (positive semidefinite by construction, without the
//!   cancellation of `A⁻¹ − diag(0, A_m⁻¹)` when the mini is light);
//! * Theorem 1: `1/(1 + ‖Λ̄_C‖ λ_k(Λ_m)) ≤ λ_k(Λ_O)/λ_k(Λ_m) ≤ 1`.
//!
//! Every buffer is sized at construction: [`Decomposition::analyze`] allocates nothing.

use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3};

use super::op_space::{BlockView, OpSpace, SINGULAR_HINT};
use super::regularization::Regularization;
use super::stacked_op_space::StackedOpSpace;
use crate::algorithms::cholesky::solve_matrix_in_place;
use crate::algorithms::data::Data;
use crate::algorithms::kinematics::frame_unchecked;
use crate::error::{Error, Result};
use crate::math::dense::{
    cholesky_dyn, cholesky_inverse_dyn, gemm_nn, rotate_blocks, sym_eigen_dyn, sym_eigenvalues,
    sym_eigenvalues_lanes,
};
use crate::model::Model;

/// What the decomposition reads of a task's operational-space workspace: the one task of
/// [`OpSpace`] or the stack of [`StackedOpSpace`] (the same accessors on both).
pub(crate) trait TaskSpace {
    /// `A`, its factor, `J` and `Λ` at `q`.
    fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()>;
    /// `Λ` (m×m).
    fn lambda(&self) -> BlockView<'_>;
    /// `Λ⁻¹` (m×m).
    fn lambda_inv(&self) -> BlockView<'_>;
    /// `J` on the task rows (m×n).
    fn jacobian(&self) -> &DMatrix<f64>;
    /// Changes how `Λ` is formed from `Λ⁻¹`.
    fn set_regularization(&mut self, r: Regularization) -> Result<()>;
    /// The same, by value.
    fn with_regularization(self, r: Regularization) -> Self;
    /// The current regularization.
    fn regularization(&self) -> Regularization;
}

impl TaskSpace for OpSpace {
    fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        OpSpace::compute_lambda(self, model, data, q)
    }
    fn lambda(&self) -> BlockView<'_> {
        OpSpace::lambda(self)
    }
    fn lambda_inv(&self) -> BlockView<'_> {
        OpSpace::lambda_inv(self)
    }
    fn jacobian(&self) -> &DMatrix<f64> {
        OpSpace::jacobian(self)
    }
    fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        OpSpace::set_regularization(self, r)
    }
    fn with_regularization(self, r: Regularization) -> Self {
        OpSpace::with_regularization(self, r)
    }
    fn regularization(&self) -> Regularization {
        OpSpace::regularization(self)
    }
}

impl TaskSpace for StackedOpSpace {
    fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        StackedOpSpace::compute_lambda(self, model, data, q)
    }
    fn lambda(&self) -> BlockView<'_> {
        StackedOpSpace::lambda(self)
    }
    fn lambda_inv(&self) -> BlockView<'_> {
        StackedOpSpace::lambda_inv(self)
    }
    fn jacobian(&self) -> &DMatrix<f64> {
        StackedOpSpace::jacobian(self)
    }
    fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        StackedOpSpace::set_regularization(self, r)
    }
    fn with_regularization(self, r: Regularization) -> Self {
        StackedOpSpace::with_regularization(self, r)
    }
    fn regularization(&self) -> Regularization {
        StackedOpSpace::regularization(self)
    }
}

/// The quantities every macro/mini analysis computes, borrowed from its result struct
/// (the fields of the same names).
pub(crate) struct Outputs<'a> {
    pub(crate) lambda_o: &'a mut DMatrix<f64>,
    pub(crate) lambda_m: &'a mut DMatrix<f64>,
    pub(crate) lambda_m_world: &'a mut DMatrix<f64>,
    pub(crate) omega: &'a mut DMatrix<f64>,
    pub(crate) lambda_bar_c: &'a mut DMatrix<f64>,
    pub(crate) lambda_bar_c_norm: &'a mut f64,
    pub(crate) eig_o: &'a mut [f64],
    pub(crate) eig_m: &'a mut [f64],
    pub(crate) ratios: &'a mut [f64],
    pub(crate) lower_bounds: &'a mut [f64],
    pub(crate) eq5_residual: &'a mut f64,
    pub(crate) a22_residual: &'a mut f64,
}

/// The [`Outputs`] of a result struct that has fields of those names (the analyses of
/// `MacroMini` and `StackedMacroMini`).
macro_rules! outputs_of {
    ($r:expr) => {
        $crate::control::decomposition::Outputs {
            lambda_o: &mut $r.lambda_o,
            lambda_m: &mut $r.lambda_m,
            lambda_m_world: &mut $r.lambda_m_world,
            omega: &mut $r.omega,
            lambda_bar_c: &mut $r.lambda_bar_c,
            lambda_bar_c_norm: &mut $r.lambda_bar_c_norm,
            eig_o: &mut $r.eig_o,
            eig_m: &mut $r.eig_m,
            ratios: &mut $r.ratios,
            lower_bounds: &mut $r.lower_bounds,
            eq5_residual: &mut $r.eq5_residual,
            a22_residual: &mut $r.a22_residual,
        }
    };
}
pub(crate) use outputs_of;

/// The intermediate products of [`Decomposition::analyze`], sized once.
#[derive(Debug, Clone)]
pub(crate) struct Scratch {
    /// `A_m⁻¹ A₂₁` (n_m×n_M).
    pub(crate) x: DMatrix<f64>,
    /// `S = A₁₁ − A₁₂ A_m⁻¹ A₂₁`, its factor and inverse (n_M×n_M).
    pub(crate) schur: DMatrix<f64>,
    /// `A₁₂` (n_M×n_m), copied out of `A`.
    a12: DMatrix<f64>,
    pub(crate) schur_l: DMatrix<f64>,
    pub(crate) schur_inv: DMatrix<f64>,
    /// `W = [1; −A_m⁻¹A₂₁]` (n×n_M).
    pub(crate) w: DMatrix<f64>,
    /// `J W` (m×n_M), its transpose, and `J W S⁻¹`.
    jw: DMatrix<f64>,
    jwt: DMatrix<f64>,
    jws: DMatrix<f64>,
    /// The right-hand side of Eq. 5 (m×m).
    rhs: DMatrix<f64>,
    /// The symmetric eigendecomposition's workspace beyond six rows (m×m, m, m×m, m).
    eig_w: DMatrix<f64>,
    eig_vals: Vec<f64>,
    eig_vecs: DMatrix<f64>,
    eig_order: Vec<usize>,
}

/// The workspaces of the whole system's task and of the mini alone, and the products
/// between them.
#[derive(Debug, Clone)]
pub(crate) struct Decomposition<T> {
    /// The mini-manipulator alone, base fixed, and its workspace.
    pub(crate) mini: Model,
    pub(crate) mini_data: Data,
    /// The task on the whole system, and on the mini alone.
    pub(crate) whole: T,
    pub(crate) mini_os: T,
    /// Rows of each point's task (3 or 6), in stacking order.
    dims: Vec<usize>,
    /// Index of the first mini joint, and `n_M`.
    pub(crate) split: usize,
    pub(crate) n_macro: usize,
    /// The frame of the mini's base link.
    pub(crate) base_frame: usize,
    /// The mini's coordinates in `q`.
    pub(crate) q_range: std::ops::Range<usize>,
    pub(crate) sc: Scratch,
}

/// `Ok` for no regularization or a damped one: Theorem 1 compares the eigenvalues of
/// `Λ_O` and `Λ_m`, a truncated `Λ` has zeros where the directions are dropped (their
/// ratios 0/0), and the selective one replaces the smallest eigenvalues.
pub fn check_regularization(r: Regularization) -> Result<()> {
    match r {
        Regularization::Truncated { .. } => Err(Error::InvalidState {
            what: "the macro/mini analysis takes no truncated regularization: Theorem 1 compares the eigenvalues of Λ_O and Λ_m, and truncation sets some to zero (their ratios would be 0/0); use none or damped".into(),
        }),
        Regularization::Selective { .. } => Err(Error::InvalidState {
            what: "the macro/mini analysis takes no selective regularization: Theorem 1 compares the eigenvalues of Λ_O and Λ_m, and the selective one replaces the smallest of them (a bound of 0.454 becomes 0.962 on the nine-DoF system); use none or damped".into(),
        }),
        _ => Ok(()),
    }
}

/// A singular-task error said of `what` (the whole system's `Λ_O` or the mini's
/// `Λ_m`); other errors unchanged.
fn which(what: &str, e: Error) -> Error {
    match e {
        // The one regularization an analysis takes (Theorem 1 compares exact
        // eigenvalues: the selective and truncated ones are refused at construction).
        Error::Singular { what: w } => Error::Singular {
            what: format!(
                "{what}: {}",
                w.replace(SINGULAR_HINT, "use Regularization::Damped")
            ),
        },
        other => other,
    }
}

impl<T: TaskSpace> Decomposition<T> {
    /// The decomposition of `model` split at velocity index `split` (`n_macro` macro
    /// joints), with `mini` the subtree model from there, `whole` and `mini_os` the same
    /// tasks on both and `dims` their row counts.
    pub(crate) fn new(
        model: &Model,
        split: usize,
        n_macro: usize,
        mini: Model,
        whole: T,
        mini_os: T,
        dims: Vec<usize>,
    ) -> Result<Self> {
        let base_frame = model.frame_id(&model.velocity_joint(split).parent_link)?;
        let (n, m) = (model.dof(), dims.iter().sum::<usize>());
        let nm = n - n_macro;
        let z = DMatrix::zeros;
        let big = if m > 6 { m } else { 0 };
        Ok(Self {
            mini_data: Data::new(&mini),
            mini,
            whole,
            mini_os,
            dims,
            split,
            n_macro,
            base_frame,
            q_range: model.subtree_q_range(split),
            sc: Scratch {
                x: z(nm, n_macro),
                schur: z(n_macro, n_macro),
                a12: z(n_macro, nm),
                schur_l: z(n_macro, n_macro),
                schur_inv: z(n_macro, n_macro),
                w: z(n, n_macro),
                jw: z(m, n_macro),
                jwt: z(n_macro, m),
                jws: z(m, n_macro),
                rhs: z(m, m),
                eig_w: z(big, big),
                eig_vals: vec![0.0; big],
                eig_vecs: z(big, big),
                eig_order: vec![0; big],
            },
        })
    }

    /// The task dimension `m`.
    pub(crate) fn dim(&self) -> usize {
        self.sc.rhs.nrows()
    }

    /// `n_m`.
    pub(crate) fn n_mini(&self) -> usize {
        self.mini.dof()
    }

    /// The same regularization of `Λ_O` and `Λ_m`, by value.
    pub(crate) fn with_regularization(mut self, r: Regularization) -> Self {
        self.whole = self.whole.with_regularization(r);
        self.mini_os = self.mini_os.with_regularization(r);
        self
    }

    /// The same regularization of `Λ_O` and `Λ_m`; truncation and the selective one are refused
    /// ([`check_regularization`]).
    pub(crate) fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        check_regularization(r)?;
        self.whole.set_regularization(r)?;
        self.mini_os.set_regularization(r)
    }

    /// Every quantity of §3 at `q` (length nq) into `out`; returns the pose of the mini's
    /// base link, `(S_M, E)` (its rotation and origin, world). Allocates nothing.
    pub(crate) fn analyze(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        out: Outputs<'_>,
    ) -> Result<(Matrix3<f64>, Vector3<f64>)> {
        // Another model than this analysis was made for is refused by the whole task's
        // workspace (its model stamp), with `data` checked there too.
        check_regularization(self.whole.regularization())?;
        model.check_q(q)?;
        let (m, s, nmac, nm) = (self.dim(), self.split, self.n_macro, self.n_mini());
        self.whole
            .compute_lambda(model, data, q)
            .map_err(|e| which("the whole system's Λ_O", e))?;
        self.mini_os
            .compute_lambda(&self.mini, &mut self.mini_data, &q[self.q_range.clone()])
            .map_err(|e| which("the mini's Λ_m (the mini alone, its base fixed)", e))?;
        out.lambda_o.copy_from(&self.whole.lambda());
        out.lambda_m.copy_from(&self.mini_os.lambda());
        // Ω = blockdiag(S_M, …), one block per three task rows.
        let (sm, e) = frame_unchecked(model, data, self.base_frame);
        out.omega.as_mut_slice().fill(0.0);
        let mut row = 0;
        for &d in &self.dims {
            for b in 0..d / 3 {
                out.omega
                    .fixed_view_mut::<3, 3>(row + 3 * b, row + 3 * b)
                    .copy_from(&sm);
            }
            row += d;
        }
        let sc = &mut self.sc;
        rotate_blocks(&sm, out.lambda_m, 0.0, out.lambda_m_world);
        // Eq. 3: A₂₂ = A_m.
        let (a, am) = (data.mass_matrix(), self.mini_data.mass_matrix());
        let mut a22_err: f64 = 0.0;
        for i in 0..nm {
            for j in 0..nm {
                a22_err = a22_err.max((a[(s + i, s + j)] - am[(i, j)]).abs());
            }
        }
        *out.a22_residual = a22_err / am.amax();
        // Λ̄_C = (J W) S⁻¹ (J W)ᵀ.
        sc.x.copy_from(&a.view((s, 0), (nm, nmac)));
        solve_matrix_in_place(&self.mini, &self.mini_data, &mut sc.x)?;
        sc.schur.copy_from(&a.view((0, 0), (nmac, nmac)));
        sc.a12.copy_from(&a.view((0, s), (nmac, nm)));
        gemm_nn(-1.0, &sc.a12, &sc.x, 1.0, &mut sc.schur);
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
        // The products by the loops of `dense` (nalgebra's larger products allocate a
        // packing buffer).
        gemm_nn(1.0, self.whole.jacobian(), &sc.w, 0.0, &mut sc.jw);
        sc.jw.transpose_to(&mut sc.jwt);
        gemm_nn(1.0, &sc.jw, &sc.schur_inv, 0.0, &mut sc.jws);
        gemm_nn(1.0, &sc.jws, &sc.jwt, 0.0, out.lambda_bar_c);
        // Eq. 5: ‖Λ_O⁻¹ − (Ω Λ_m⁻¹ Ωᵀ + Λ̄_C)‖ / ‖Λ_O⁻¹‖.
        let (lam_inv_o, lam_inv_m) = (self.whole.lambda_inv(), self.mini_os.lambda_inv());
        sc.rhs.copy_from(out.lambda_bar_c);
        rotate_blocks(&sm, &lam_inv_m, 1.0, &mut sc.rhs);
        let mut eq5_err: f64 = 0.0;
        for i in 0..m {
            for j in 0..m {
                eq5_err = eq5_err.max((lam_inv_o[(i, j)] - sc.rhs[(i, j)]).abs());
            }
        }
        *out.eq5_residual = eq5_err / lam_inv_o.amax();
        // Eigenvalues (largest first) and Theorem 1. ‖Λ̄_C‖ = λ₁(Z Zᵀ) with
        // Z = (J W) L⁻ᵀ (S = L Lᵀ): when the macro has fewer joints than the task has
        // rows, the same nonzero eigenvalues come from the smaller ZᵀZ (n_M × n_M).
        let small_norm = nmac < m && nmac <= 6;
        let mut ztz = Matrix6::zeros();
        if small_norm {
            // Row by row: L z = (J W)ᵢᵀ, ZᵀZ = Σᵢ z zᵀ (lower triangle).
            let l = &sc.schur_l;
            for i in 0..m {
                let mut z = [0.0; 6];
                for r in 0..nmac {
                    let mut x = sc.jw[(i, r)];
                    for c in 0..r {
                        x -= l[(r, c)] * z[c];
                    }
                    z[r] = x / l[(r, r)];
                }
                for r in 0..nmac {
                    for c in 0..=r {
                        ztz[(r, c)] += z[r] * z[c];
                    }
                }
            }
        }
        let norm = if m <= 6 {
            // The three problems in one call: their QL steps overlap.
            let (lo, lm) = (stack6(out.lambda_o), stack6(out.lambda_m));
            let (c, nc) = if small_norm {
                (ztz, nmac)
            } else {
                (stack6(out.lambda_bar_c), m)
            };
            let [vo, vm, vc] = sym_eigenvalues_lanes([(&lo, m), (&lm, m), (&c, nc)]);
            out.eig_o.copy_from_slice(&vo[..m]);
            out.eig_m.copy_from_slice(&vm[..m]);
            vc[0]
        } else {
            eigenvalues(out.lambda_o, sc, out.eig_o);
            eigenvalues(out.lambda_m, sc, out.eig_m);
            let mut v = [0.0; 6];
            if small_norm {
                sym_eigenvalues(&ztz, nmac, &mut v);
            } else {
                eigenvalues(out.lambda_bar_c, sc, &mut v[..1]);
            }
            v[0]
        };
        *out.lambda_bar_c_norm = norm.max(0.0);
        for k in 0..m {
            out.ratios[k] = out.eig_o[k] / out.eig_m[k];
            out.lower_bounds[k] = 1.0 / (1.0 + *out.lambda_bar_c_norm * out.eig_m[k]);
        }
        Ok((sm, e))
    }
}

/// The m×m `x` (m ≤ 6) in the corner of a stack 6×6 matrix.
fn stack6(x: &DMatrix<f64>) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    a.view_mut((0, 0), x.shape()).copy_from(x);
    a
}

/// The largest `vals.len()` eigenvalues of the symmetric `x` (m×m, more than six rows:
/// fewer take `sym_eigenvalues_lanes`), largest first, in the scratch's buffers.
fn eigenvalues(x: &DMatrix<f64>, sc: &mut Scratch, vals: &mut [f64]) {
    debug_assert!(x.nrows() > 6);
    sc.eig_w.copy_from(x);
    sym_eigen_dyn(
        &mut sc.eig_w,
        &mut sc.eig_vals,
        &mut sc.eig_vecs,
        &mut sc.eig_order,
    );
    vals.copy_from_slice(&sc.eig_vals[..vals.len()]);
}
