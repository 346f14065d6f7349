//! The factorization `A = Lᵀ L` of [`super`] and its half-solve for four configurations
//! at once (structure of arrays, one lane per configuration,
//! [`crate::math::simd::x4`]): the scalar code's expressions lane by lane, with fused
//! multiply-adds; run only with AVX2 and FMA (the batch driver checks). The batch
//! equality tests are in [`crate::control::op_space::batch`].

/// The lanes leave to the single calls a group with a pivot below this fraction of its
/// diagonal entry, far above [`super::PIVOT_RTOL`]: such an `A` is within 1e8 of singular, its
/// solves magnify the rounding that tells the lanes from the single call by as much
/// (1e-4 of `Λ` on iCub at its neutral configuration, pivot 1.4e-11 of its diagonal),
/// and near [`super::PIVOT_RTOL`] the two could decide differently. Those rows are then the
/// single call's, bit for bit.
pub(crate) const LANES_PIVOT_RTOL: f64 = 1e-8;
use crate::math::simd::x4::*;
use crate::model::Model;

/// The lanes of a factorization's pivots and of a six-column half-solve (set-up sized,
/// reused).
#[derive(Debug, Clone)]
pub(crate) struct Solve4 {
    /// `Aₖₖ` before the factorization, against which each pivot is judged.
    diag: Vec<X4>,
    /// `1 / Lₖₖ` of the factorization, for its divisions and the half-solve's: a
    /// division's latency is what a column waits on, a product's a quarter of it.
    inv: Vec<X4>,
    /// Row `k` of a right-hand side of six columns (`Y = L⁻ᵀ Jᵀ`), n rows.
    pub(crate) rows: Vec<[X4; 6]>,
}

impl Solve4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nv();
        Self {
            diag: vec![X4::zero(); n],
            inv: vec![X4::zero(); n],
            rows: vec![[X4::zero(); 6]; n],
        }
    }
}

/// `A = Lᵀ L` of four configurations in place: `h` holds the four `A`s (column-major,
/// entry `(r, c)` at `r + c n`) and gets `L` where [`super::factorize`] writes it (the
/// entries between a joint and its supports). `false`, with `h` part-factored, when a
/// pivot of any lane is not positive, not finite, or below [`LANES_PIVOT_RTOL`] of its
/// diagonal entry: the caller then redoes the four configurations one by one, which
/// decide and name a singular joint. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn factorize4(model: &Model, h: &mut [X4], s: &mut Solve4) -> bool {
    let n = model.nv();
    let supports = model.supports();
    for k in 0..n {
        s.diag[k] = h[k + k * n];
    }
    for k in (0..n).rev() {
        let d = h[k + k * n];
        let (dl, al) = (d.to_array(), s.diag[k].to_array());
        if (0..4)
            .any(|l| dl[l].is_nan() || dl[l] <= LANES_PIVOT_RTOL * al[l] || dl[l].is_infinite())
        {
            return false;
        }
        let lkk = d.sqrt();
        h[k + k * n] = lkk;
        let inv = X4::splat(1.0) / lkk;
        s.inv[k] = inv;
        let support = &supports[k];
        let ancestors = &support[..support.len() - 1];
        for &i in ancestors {
            h[k + i * n] = h[k + i * n] * inv;
        }
        // H[i, j] −= L[k, i] L[k, j] for j ⪯ i ≺ k.
        for (ii, &i) in ancestors.iter().enumerate() {
            let lki = -h[k + i * n];
            for &j in &ancestors[..=ii] {
                h[i + j * n] = lki.mul_add(h[k + j * n], h[i + j * n]);
            }
        }
    }
    true
}

/// `Y ← L⁻ᵀ Y` on `chain` (a support chain, root first) for the first `m` columns of
/// `s.rows`, `L` the lanes [`factorize4`] left in `l` (and its `1 / Lₖₖ` in `s`): the
/// rows off the chain are neither read nor written (they vanish for a right-hand side
/// zero off the chain).
#[inline(always)]
pub(crate) fn half_solve4_chain(
    model: &Model,
    l: &[X4],
    chain: &[usize],
    m: usize,
    s: &mut Solve4,
) {
    let n = model.nv();
    let rows = &mut s.rows;
    for (pos, &k) in chain.iter().enumerate().rev() {
        let inv = s.inv[k];
        let mut yk = rows[k];
        for y in &mut yk[..m] {
            *y = *y * inv;
        }
        rows[k] = yk;
        for &i in &chain[..pos] {
            let lki = -l[k + i * n];
            for c in 0..m {
                rows[i][c] = yk[c].mul_add(lki, rows[i][c]);
            }
        }
    }
}
