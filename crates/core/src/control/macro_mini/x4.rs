//! The macro/mini analysis of four configurations at once (structure of arrays, one
//! lane per configuration, [`crate::math::simd::x4`]): the whole system's and the
//! mini's kinematics, `A`, factor, `Λ⁻¹` and `Λ` in lanes, and `Λ̄_C` from the whole
//! system's factor alone. Run only with AVX2 and FMA (the batch driver checks); the
//! equality tests are in [`super::batch`].
//!
//! `Λ̄_C` without the Schur complement. The factor is `A = Lᵀ L` with the leaves
//! eliminated first (`algorithms/cholesky`), and the mini's coordinates come after the
//! macro's, so with `L = [[L₁₁, 0], [L₂₁, L₂₂]]`:
//!
//! * `A₂₂ = L₂₂ᵀ L₂₂` (Eq. 3: `L₂₂` is `A_m`'s factor), `A₂₁ = L₂₂ᵀ L₂₁`;
//! * the macro's Schur complement `S = A₁₁ − A₁₂ A₂₂⁻¹ A₂₁ = L₁₁ᵀ L₁₁`;
//! * `Ā_C = A⁻¹ − diag(0, A₂₂⁻¹) = Σ_{c < n_M} (L⁻¹e_c)(L⁻¹e_c)ᵀ`, the first `n_M`
//!   columns of `L⁻¹` (its last `n_m` columns are `[0; L₂₂⁻¹]`, whose outer products
//!   sum to `diag(0, A₂₂⁻¹)`).
//!
//! With `Y = L⁻ᵀ Jᵀ` (row `k` is `(J L⁻¹ e_k)ᵀ`), `Λ_O⁻¹ = YᵀY = Σₖ yₖ yₖᵀ` and Eq. 7's
//! `Λ̄_C = J Ā_C Jᵀ = Σ_{k < n_M} yₖ yₖᵀ`: the macro rows' share of the sum, and
//! `‖Λ̄_C‖` the largest eigenvalue of their Gram matrix `ZᵀZ` (`Z = Yᵀ` on those rows)
//! when `n_M < m`. The single call forms the same `Λ̄_C` as `(J W) S⁻¹ (J W)ᵀ` from the
//! mini's own factor; both are sums of positive semidefinite terms (no cancellation)
//! and agree to rounding magnified by `A`'s condition. Eq. 5's residual still compares
//! the whole system with the mini computed alone (`Λ_m⁻¹` from its own model).

use crate::algorithms::cholesky::x4::{factorize4, Solve4};
use crate::algorithms::crba::x4::{composite4, Composite4};
use crate::algorithms::kinematics::x4::{forward4, Poses4};
use crate::control::op_space::x4::{add_outer4, invert4, mirror4, task_rows4};
use crate::control::task::Task;
use crate::math::simd::x4::*;
use crate::model::Model;

/// The lanes of the mini's kinematics, `A` and factor (set-up sized, reused; the whole
/// system's are a [`crate::algorithms::batch::BatchData`]'s).
#[derive(Debug, Clone)]
pub(crate) struct Lanes {
    pub(crate) poses: Poses4,
    pub(crate) composite: Composite4,
    pub(crate) solve: Solve4,
}

impl Lanes {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        Self {
            poses: Poses4::new(model),
            composite: Composite4::new(model),
            solve: Solve4::new(model),
        }
    }
}

/// What an analysis of four configurations reads besides the lanes: the two models and
/// tasks, the split and the inverse's settings.
pub(crate) struct Setup<'a> {
    pub(crate) model: &'a Model,
    pub(crate) mini: &'a Model,
    pub(crate) whole_task: &'a Task,
    pub(crate) mini_task: &'a Task,
    /// `n_M`: the macro's coordinates are the first `n_M` velocity indices.
    pub(crate) n_macro: usize,
    /// The frame of the mini's base link.
    pub(crate) base_frame: usize,
    /// The mini's coordinates in `q`.
    pub(crate) q_range: std::ops::Range<usize>,
    /// δ² of the damped inverse (0: exact) and the reciprocal-condition bound.
    pub(crate) delta2: f64,
    pub(crate) rcond_min: f64,
}

/// The analysis of four configurations, lane `l` the `l`-th's (6 × 6 arrays: the
/// leading m × m block, zero beyond).
pub(crate) struct Group4 {
    pub(crate) lambda_o: [[X4; 6]; 6],
    pub(crate) lambda_o_inv: [[X4; 6]; 6],
    /// `Λ_m` and `Λ_m⁻¹` of the mini alone, in its base's axes.
    pub(crate) lambda_m: [[X4; 6]; 6],
    pub(crate) lambda_m_inv: [[X4; 6]; 6],
    /// `Λ̄_C` (m × m).
    pub(crate) lambda_bar_c: [[X4; 6]; 6],
    /// `ZᵀZ` (n_M × n_M) when `n_M < m` (the smaller matrix with `Λ̄_C`'s nonzero
    /// eigenvalues), else zero; `gram_size` its size (0: not formed).
    pub(crate) gram: [[X4; 6]; 6],
    pub(crate) gram_size: usize,
    /// The mini base's rotation `S_M`.
    pub(crate) sm: M3,
    /// Eq. 3's residual `‖A₂₂ − A_m‖ / ‖A_m‖`.
    pub(crate) a22_residual: X4,
}

/// The analysis of the four configurations `qs` (each of length nq, checked by the
/// caller), or `None` when a lane's factor or inverse is refused or near a bound
/// ([`factorize4`], [`invert4`]): the caller then analyzes the four one by one, which
/// decide and name a singular one. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn analyze4(
    s: &Setup<'_>,
    (poses, composite, solve): (&mut Poses4, &mut Composite4, &mut Solve4),
    mini: &mut Lanes,
    qs: [&[f64]; 4],
) -> Option<Group4> {
    let (model, mm) = (s.model, s.mini);
    let (n, nm, nmac) = (model.nv(), mm.nv(), s.n_macro);
    let qm = qs.map(|q| &q[s.q_range.clone()]);
    forward4(model, poses, qs);
    composite4(model, poses, composite);
    forward4(mm, &mut mini.poses, qm);
    composite4(mm, &mut mini.poses, &mut mini.composite);
    let (a, am) = (composite.lanes(), mini.composite.lanes());
    // Eq. 3 before the factorizations overwrite both.
    let (mut err, mut big) = (X4::zero(), X4::zero());
    for j in 0..nm {
        for i in 0..nm {
            let x = am[i + j * nm];
            err = err.max((a[(nmac + i) + (nmac + j) * n] - x).abs());
            big = big.max(x.abs());
        }
    }
    let a22_residual = err / big;
    if !factorize4(model, a, solve) || !factorize4(mm, am, &mut mini.solve) {
        return None;
    }
    let m = s.whole_task.selected_rows().len();
    // Λ_O⁻¹ = Σ over the chain, the macro's rows first: their share is Λ̄_C.
    let chain = task_rows4(model, poses, a, solve, s.whole_task)?;
    let (macro_rows, mini_rows) = chain.split_at(nmac);
    debug_assert!(macro_rows.iter().enumerate().all(|(i, &k)| i == k));
    let y = &solve.rows;
    let mut lambda_bar_c = [[X4::zero(); 6]; 6];
    add_outer4(y, macro_rows, m, &mut lambda_bar_c);
    let mut lambda_o_inv = lambda_bar_c;
    add_outer4(y, mini_rows, m, &mut lambda_o_inv);
    mirror4(&mut lambda_bar_c, m);
    mirror4(&mut lambda_o_inv, m);
    let mut gram = [[X4::zero(); 6]; 6];
    if nmac < m {
        for r in 0..nmac {
            for c in 0..=r {
                let mut g = X4::zero();
                for i in 0..m {
                    g = y[r][i].mul_add(y[c][i], g);
                }
                gram[r][c] = g;
                gram[c][r] = g;
            }
        }
    }
    let chain_m = task_rows4(mm, &mini.poses, am, &mut mini.solve, s.mini_task)?;
    let mut lambda_m_inv = [[X4::zero(); 6]; 6];
    add_outer4(&mini.solve.rows, chain_m, m, &mut lambda_m_inv);
    mirror4(&mut lambda_m_inv, m);
    let lambda_o = invert4(&lambda_o_inv, m, s.delta2, s.rcond_min)?;
    let lambda_m = invert4(&lambda_m_inv, m, s.delta2, s.rcond_min)?;
    let frame = &model.frames[s.base_frame];
    let sm = match frame.body {
        Some(b) => mat_mat_const(&poses.body[b].rot, &frame.rot),
        None => splat_m3(&frame.rot),
    };
    Some(Group4 {
        lambda_o,
        lambda_o_inv,
        lambda_m,
        lambda_m_inv,
        lambda_bar_c,
        gram,
        gram_size: if nmac < m { nmac } else { 0 },
        sm,
        a22_residual,
    })
}

impl Group4 {
    /// The matrix whose largest eigenvalue is `‖Λ̄_C‖` and its size: the n_M × n_M Gram
    /// matrix when it was formed (the smaller), else `Λ̄_C` itself (m × m), as the single
    /// call chooses.
    pub(crate) fn norm_problem(&self, m: usize) -> (&[[X4; 6]; 6], usize) {
        if self.gram_size > 0 {
            (&self.gram, self.gram_size)
        } else {
            (&self.lambda_bar_c, m)
        }
    }
}
