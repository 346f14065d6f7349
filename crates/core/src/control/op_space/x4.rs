//! `Λ⁻¹ = J A⁻¹ Jᵀ` of one task for four configurations at once (structure of arrays,
//! one lane per configuration, [`crate::math::simd::x4`]): from the lanes of the
//! kinematics and of the factor `A = Lᵀ L`, the Jacobian's task rows on the point's
//! support chain, `Y = L⁻ᵀ Jᵀ` and `Λ⁻¹ = Yᵀ Y`, the expressions of
//! [`super::OpSpace`]'s `lambda_from_jacobian` lane by lane, with fused multiply-adds.
//! Run only with AVX2 and FMA (the batch driver checks); the equality tests are in
//! [`super::batch`].

use crate::algorithms::cholesky::x4::{half_solve4_chain, Solve4};
use crate::algorithms::jacobian::x4::columns4;
use crate::algorithms::jacobian::ReferenceFrame;
use crate::algorithms::kinematics::x4::Poses4;
use crate::control::regularization::{Regularization, DEFAULT_RCOND_MIN};
use crate::control::task::Task;
use crate::math::simd::x4::*;
use crate::model::Model;

/// `Λ⁻¹` (6 × 6, zero beyond the task's m rows and columns) of `task` for the four
/// configurations whose kinematics are in `p` and whose factor `L` is in `l`
/// ([`crate::algorithms::cholesky::x4::factorize4`]); `s.rows` is the workspace of `Y`.
/// A point on the fixed root has `Λ⁻¹ = 0`. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn lambda_inv4(
    model: &Model,
    p: &Poses4,
    l: &[X4],
    s: &mut Solve4,
    task: &Task,
) -> [[X4; 6]; 6] {
    let mut li = [[X4::zero(); 6]; 6];
    let m = task.selected_rows().len();
    if let Some(chain) = task_rows4(model, p, l, s, task) {
        add_outer4(&s.rows, chain, m, &mut li);
    }
    mirror4(&mut li, m);
    li
}

/// `Y = L⁻ᵀ Jᵀ` of `task` (row `k` of `Y` in `s.rows[k]`, its first m lanes-columns) on
/// the support chain of the task's point, which is returned (`None` for a point on the
/// fixed root: nothing moves it). No dynamic memory allocation.
#[inline(always)]
pub(crate) fn task_rows4<'a>(
    model: &'a Model,
    p: &Poses4,
    l: &[X4],
    s: &mut Solve4,
    task: &Task,
) -> Option<&'a [usize]> {
    let point = task.point();
    let frame = &model.frames[point.frame];
    let body = frame.body?;
    let chain = &model.supports()[body];
    let rows = task.selected_rows();
    let m = rows.len();
    {
        let y = &mut s.rows;
        columns4(
            p,
            chain,
            body,
            (&frame.rot, &frame.pos),
            &point.offset,
            ReferenceFrame::LocalWorldAligned,
            #[inline(always)]
            |k, lin, ang| {
                let col = [lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]];
                for (i, &r) in rows.iter().enumerate() {
                    y[k][i] = col[r];
                }
            },
        );
    }
    half_solve4_chain(model, l, chain, m, s);
    Some(chain)
}

/// `li += Σₖ yₖ yₖᵀ` over the rows `ks` of `Y` (upper triangle of the leading m × m
/// block only; [`mirror4`] fills the lower one).
#[inline(always)]
pub(crate) fn add_outer4(rows: &[[X4; 6]], ks: &[usize], m: usize, li: &mut [[X4; 6]; 6]) {
    for &k in ks {
        let y = &rows[k];
        for r in 0..m {
            for c in r..m {
                li[r][c] = y[r].mul_add(y[c], li[r][c]);
            }
        }
    }
}

/// The lower triangle of the leading m × m block from the upper one.
#[inline(always)]
pub(crate) fn mirror4(li: &mut [[X4; 6]; 6], m: usize) {
    for r in 0..m {
        for c in 0..r {
            li[r][c] = li[c][r];
        }
    }
}

/// `Λ = (Λ⁻¹ + δ² I)⁻¹` of four configurations on the leading m × m block (zero
/// elsewhere), `delta2` = δ² (0 for the exact inverse): the Cholesky factor and its
/// inverse of `math::dense`'s `cholesky` and `cholesky_inverse` lane by lane, with fused
/// multiply-adds. The single call's tests with a margin: `None` when a lane's pivot is
/// not positive, the factor's pivot ratio or the exact reciprocal condition
/// `1 / (‖Λ⁻¹ + δ²I‖₁ ‖Λ‖₁)` is below [`RCOND_MARGIN`] times `rcond_min` (for the damped
/// inverse, the default bound: a δ lost in `Λ⁻¹`'s rounding leaves a singular matrix
/// whose pivots' signs are that rounding's), or an entry of `Λ` is not finite; the
/// caller then computes the four rows by single calls (near the bound the lanes'
/// rounding of `Λ⁻¹`, magnified by the conditions of `A` and `Λ⁻¹`, could decide
/// differently).
/// `(δ², rcond_min)` of [`invert4`] for `r`: the exact inverse (δ² = 0) with its own
/// bound, the damped one with the default bound (the margin a δ lost in `Λ⁻¹`'s rounding
/// needs); `None` for the truncated and selective regularizations, which take single
/// calls (their eigenvalue threshold, relative to the largest, inverts a `Λ⁻¹` of
/// rounding noise one way or the other depending on that noise's last bits).
pub(crate) fn invert4_settings(r: Regularization) -> Option<(f64, f64)> {
    match r {
        Regularization::None { rcond_min } => Some((0.0, rcond_min)),
        Regularization::Damped { delta } => Some((delta * delta, DEFAULT_RCOND_MIN)),
        _ => None,
    }
}

/// How far above `rcond_min` a lane's reciprocal condition must be for the lanes to
/// decide a row regular: rows nearer the bound (rare in sampling, 1e-9 against 1e-12 by
/// default) are left to the single call, whose decision is the reference.
pub(crate) const RCOND_MARGIN: f64 = 1e3;

#[inline(always)]
pub(crate) fn invert4(
    li: &[[X4; 6]; 6],
    m: usize,
    delta2: f64,
    rcond_min: f64,
) -> Option<[[X4; 6]; 6]> {
    // The task sizes compiled with their size known (the loops unrolled).
    match m {
        6 => invert4_in(li, 6, delta2, rcond_min),
        3 => invert4_in(li, 3, delta2, rcond_min),
        _ => invert4_in(li, m, delta2, rcond_min),
    }
}

#[inline(always)]
fn invert4_in(li: &[[X4; 6]; 6], m: usize, delta2: f64, rcond_min: f64) -> Option<[[X4; 6]; 6]> {
    let mut a = *li;
    for (j, row) in a.iter_mut().enumerate().take(m) {
        row[j] += X4::splat(delta2);
    }
    let mut l = [[X4::zero(); 6]; 6];
    // inv[i][j] = (L⁻¹)ᵢⱼ for j ≤ i; its diagonal, 1 / Lⱼⱼ, is made with the column,
    // whose entries it then scales: one division a column, not one an entry (a column
    // waits on each division's latency).
    let mut inv = [[X4::zero(); 6]; 6];
    let (mut dmin, mut dmax) = (X4::splat(f64::INFINITY), X4::zero());
    for j in 0..m {
        let mut d = a[j][j];
        for k in 0..j {
            d = (-l[j][k]).mul_add(l[j][k], d);
        }
        if d.any_not_positive() {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        let r = X4::splat(1.0) / ljj;
        inv[j][j] = r;
        (dmin, dmax) = (dmin.min(d), dmax.max(d));
        for i in j + 1..m {
            let mut s = a[i][j];
            for k in 0..j {
                s = (-l[i][k]).mul_add(l[j][k], s);
            }
            l[i][j] = s * r;
        }
    }
    // The rest of L⁻¹, then Λ = L⁻ᵀ L⁻¹, each entry once for both triangles.
    for j in 0..m {
        for i in j + 1..m {
            let mut s = X4::zero();
            for k in j..i {
                s = (-l[i][k]).mul_add(inv[k][j], s);
            }
            inv[i][j] = s * inv[i][i];
        }
    }
    let mut lambda = [[X4::zero(); 6]; 6];
    for c in 0..m {
        for r in c..m {
            let mut s = X4::zero();
            for row in &inv[r..m] {
                s = row[r].mul_add(row[c], s);
            }
            lambda[r][c] = s;
            lambda[c][r] = s;
        }
    }
    let bound = X4::splat(RCOND_MARGIN * rcond_min);
    // A function, not a closure: a closure is compiled apart from the AVX2 function it
    // is written in, its every lane operation then a call.
    #[inline(always)]
    fn norm1(x: &[[X4; 6]; 6], m: usize) -> X4 {
        let mut worst = X4::zero();
        for c in 0..m {
            let mut s = X4::zero();
            for row in &x[..m] {
                s += row[c].abs();
            }
            worst = worst.max(s);
        }
        worst
    }
    let rc = X4::splat(1.0) / (norm1(&a, m) * norm1(&lambda, m));
    if (dmin / dmax - bound).any_not_positive() || (rc - bound).any_not_positive() {
        return None;
    }
    // A damped inverse of a δ lost to rounding: infinite entries the single call refuses.
    for row in &lambda[..m] {
        for x in &row[..m] {
            let x = x.to_array();
            if x.iter().any(|v| !v.is_finite()) {
                return None;
            }
        }
    }
    Some(lambda)
}
