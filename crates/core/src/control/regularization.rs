//! The control layer's policy for `Λ = (J A⁻¹ Jᵀ)⁻¹` when `Λ⁻¹` is ill-conditioned
//! (near a kinematic singularity): [`Regularization`] and the one function that applies
//! it to a `Λ⁻¹` of any size (`regularized_inverse`).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::math::dense::{cholesky_dyn, cholesky_inverse_dyn, damp, pivot_range, sym_eigen_dyn};

/// The largest damping `δ` accepted: `δ² = 10¹²` in the units of `Λ⁻¹` (1/kg on linear
/// rows) already makes `Λ` a millionth of a milligram; beyond it `δ²` only moves `Λ`
/// towards zero (and overflows past 1e154).
pub const MAX_DELTA: f64 = 1e6;

/// How `Λ = (J A⁻¹ Jᵀ)⁻¹` is formed when `Λ⁻¹` is ill-conditioned (near a kinematic
/// singularity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regularization {
    /// The exact inverse; a task whose `Λ⁻¹` has a reciprocal condition estimate below
    /// `rcond_min` is refused with [`Error::Singular`] instead of returning inf or NaN.
    None {
        /// Smallest accepted `λ_min/λ_max` estimate of `Λ⁻¹` (from its Cholesky pivots).
        rcond_min: f64,
    },
    /// Damped least squares: `Λ = (Λ⁻¹ + δ² I)⁻¹`. Always defined; biased by `δ²`
    /// everywhere (units of `Λ⁻¹`: 1/kg on linear rows, 1/(kg·m²) on angular rows).
    Damped {
        /// The damping `δ`.
        delta: f64,
    },
    /// Damping in the singular directions only: `Λ = Σ vᵢvᵢᵀ φ(σᵢ)` over the eigenpairs
    /// of `Λ⁻¹`, with `φ(σ) = 1/σ` (exact) for `σ ≥ τ = threshold · σ_max` and
    /// `φ(σ) = (2τ − σ)/τ²` below — continuous with its slope at `τ`, at most `2/τ`, so
    /// that `Λ`, the force and the torque stay bounded through a singularity while the
    /// well-conditioned directions keep their exact inertia (the strategy of damped
    /// least squares applied per direction, as sai2-primitives' singularity handler damps
    /// the singular directions).
    Selective {
        /// `τ / σ_max`, in `[1e-12, 1)`.
        threshold: f64,
    },
    /// Eigenvalue truncation: `Λ = Σ vᵢvᵢᵀ/σᵢ` over the eigenpairs of `Λ⁻¹` with
    /// `σᵢ > rel_tol · σ_max`; directions beyond are given zero inertia (not controlled).
    Truncated {
        /// Relative eigenvalue threshold.
        rel_tol: f64,
    },
}

/// The reciprocal condition below which [`Regularization::default`] refuses a `Λ⁻¹`.
pub const DEFAULT_RCOND_MIN: f64 = 1e-12;

impl Default for Regularization {
    fn default() -> Self {
        Regularization::None {
            rcond_min: DEFAULT_RCOND_MIN,
        }
    }
}

impl Regularization {
    /// `Ok` when the parameter is in range: `rcond_min` in `[0, 1)`, `delta` finite and
    /// positive, `rel_tol` in `(0, 1)`, `threshold` in `[1e-12, 1)` (below, `2/τ` would
    /// leave the range of the numbers).
    pub fn check(&self) -> Result<()> {
        let (name, x, ok) = match *self {
            Regularization::None { rcond_min } => {
                ("rcond_min", rcond_min, (0.0..1.0).contains(&rcond_min))
            }
            Regularization::Damped { delta } => (
                "delta",
                delta,
                delta.is_finite() && delta > 0.0 && delta <= MAX_DELTA,
            ),
            Regularization::Truncated { rel_tol } => {
                ("rel_tol", rel_tol, rel_tol > 0.0 && rel_tol < 1.0)
            }
            Regularization::Selective { threshold } => {
                ("threshold", threshold, (1e-12..1.0).contains(&threshold))
            }
        };
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidState {
                what: format!(
                    "regularization {name} = {} is out of range (rcond_min in [0, 1), delta in (0, {MAX_DELTA:e}], rel_tol in (0, 1), threshold in [1e-12, 1))",
                    crate::error::short(x)
                ),
            })
        }
    }
}

impl Regularization {
    /// The eigenvalue of `Λ` an eigenvalue `sigma` of `Λ⁻¹` gets under an eigenvalue
    /// regularization (truncated or selective), `size` being `σ_max` (or the larger scale
    /// a priority level passes); `1/σ` for the others.
    pub(crate) fn eigen_inverse(&self, sigma: f64, size: f64) -> f64 {
        match *self {
            Regularization::Truncated { rel_tol } => {
                if sigma > rel_tol * size && sigma > 0.0 {
                    1.0 / sigma
                } else {
                    0.0
                }
            }
            Regularization::Selective { threshold } => {
                let tau = threshold * size;
                if tau.is_nan() || tau <= 0.0 {
                    0.0
                } else if sigma >= tau {
                    1.0 / sigma
                } else {
                    (2.0 * tau - sigma.max(0.0)) / (tau * tau)
                }
            }
            _ => 1.0 / sigma,
        }
    }
}

/// The workspace of [`regularized_inverse`] for m×m matrices.
#[derive(Debug, Clone)]
pub(crate) struct InverseScratch {
    chol: DMatrix<f64>,
    work: DMatrix<f64>,
    vals: Vec<f64>,
    order: Vec<usize>,
}

impl InverseScratch {
    pub(crate) fn new(m: usize) -> Self {
        Self {
            chol: DMatrix::zeros(m, m),
            work: DMatrix::zeros(m, m),
            vals: vec![0.0; m],
            order: vec![0; m],
        }
    }
}

/// Why [`regularized_inverse`] gave no inverse.
pub(crate) enum InverseFailure {
    /// `Regularization::None`: the reciprocal-condition estimate (0 when not positive
    /// definite) fell below `rcond_min`.
    Singular(f64),
    /// `Regularization::Damped`: `Λ⁻¹ + δ²I` is not positive definite.
    DampedNotPositive,
}

/// The factor `chol` of `a + δ² I` (formed in `work`); `false` when it is not positive
/// definite. No allocation.
pub(crate) fn damped_cholesky(
    a: &DMatrix<f64>,
    delta: f64,
    work: &mut DMatrix<f64>,
    chol: &mut DMatrix<f64>,
) -> bool {
    damp(a, delta, work);
    cholesky_dyn(work, chol)
}

/// `out = Λ` from `Λ⁻¹` (`lambda_inv`, m×m of any size) under `reg`, returning the
/// reciprocal-condition estimate of `Λ⁻¹` (`min(Lᵢᵢ)²/max(Lᵢᵢ)²` of its Cholesky factor,
/// or `λ_min/λ_max` when truncating; 0 when not positive definite). No allocation.
///
/// `scale`: the size the truncation is relative to, when larger than `Λ⁻¹`'s own largest
/// eigenvalue (a priority level passes its unprojected `J A⁻¹ Jᵀ`'s, so that a level the
/// levels above block entirely — whose `Λ⁻¹` is rounding noise — gets no force instead of
/// the inverse of noise); 0 for none.
pub(crate) fn regularized_inverse(
    lambda_inv: &DMatrix<f64>,
    reg: Regularization,
    out: &mut DMatrix<f64>,
    s: &mut InverseScratch,
    scale: f64,
) -> std::result::Result<f64, InverseFailure> {
    let m = lambda_inv.nrows();
    let pivots = |l: &DMatrix<f64>| {
        let (lo, hi) = pivot_range(l);
        if m == 0 {
            1.0
        } else {
            lo / hi
        }
    };
    match reg {
        Regularization::None { rcond_min } => {
            let ok = cholesky_dyn(lambda_inv, &mut s.chol);
            let rcond = if ok { pivots(&s.chol) } else { 0.0 };
            if !ok || rcond < rcond_min {
                return Err(InverseFailure::Singular(rcond));
            }
            cholesky_inverse_dyn(&s.chol, out);
            // The exact 1 / (‖Λ⁻¹‖₁ ‖Λ‖₁): the pivot ratio can miss a Λ⁻¹ singular to
            // rounding, whose inverse is noise.
            let norm1 = |a: &DMatrix<f64>| {
                a.column_iter()
                    .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
                    .fold(0.0f64, f64::max)
            };
            let k = norm1(lambda_inv) * norm1(out);
            let exact = if k.is_finite() && k > 0.0 {
                1.0 / k
            } else {
                0.0
            };
            if exact < rcond_min {
                return Err(InverseFailure::Singular(exact));
            }
            Ok(rcond)
        }
        Regularization::Damped { delta } => {
            let rcond = if cholesky_dyn(lambda_inv, &mut s.chol) {
                pivots(&s.chol)
            } else {
                0.0
            };
            if !damped_cholesky(lambda_inv, delta, &mut s.work, &mut s.chol) {
                return Err(InverseFailure::DampedNotPositive);
            }
            cholesky_inverse_dyn(&s.chol, out);
            Ok(rcond)
        }
        Regularization::Truncated { .. } | Regularization::Selective { .. } => {
            s.work.copy_from(lambda_inv);
            sym_eigen_dyn(&mut s.work, &mut s.vals, &mut s.chol, &mut s.order);
            let smax = s.vals.first().copied().unwrap_or(0.0).max(0.0);
            let rcond = if smax > 0.0 {
                s.vals[m - 1].max(0.0) / smax
            } else {
                0.0
            };
            out.as_mut_slice().fill(0.0);
            let size = smax.max(scale);
            for k in 0..m {
                let w = reg.eigen_inverse(s.vals[k], size);
                if w != 0.0 {
                    for c in 0..m {
                        for r in 0..m {
                            out[(r, c)] += s.chol[(r, k)] * s.chol[(c, k)] * w;
                        }
                    }
                }
            }
            Ok(rcond)
        }
    }
}
