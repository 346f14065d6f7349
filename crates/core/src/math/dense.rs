//! Dense linear algebra without allocation: Cholesky factors, inverses and symmetric
//! eigendecompositions of small symmetric positive-definite matrices — fixed at most
//! 6×6 in the top-left corner of a stack `Matrix6` (one task), or of any size in a
//! preallocated `DMatrix` (`*_dyn`, stacked tasks) — the sweep inverse, and the small
//! products the control layer needs. The control layer's policy for an ill-conditioned
//! `Λ⁻¹` is in `control::regularization`.

use nalgebra::{DMatrix, Matrix6, Vector6};

/// Cholesky `a = L Lᵀ` of the leading m×m block, `L` into the lower triangle of `l`.
/// Returns the ratio `min(Lᵢᵢ)² / max(Lᵢᵢ)²` (a cheap reciprocal-condition estimate),
/// or `None` when a pivot is not positive.
pub(crate) fn cholesky(a: &Matrix6<f64>, m: usize, l: &mut Matrix6<f64>) -> Option<f64> {
    *l = Matrix6::zeros();
    let (mut dmin, mut dmax) = (f64::INFINITY, 0.0f64);
    for j in 0..m {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let ljj = d.sqrt();
        l[(j, j)] = ljj;
        dmin = dmin.min(d);
        dmax = dmax.max(d);
        for i in j + 1..m {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / ljj;
        }
    }
    Some(if m == 0 { 1.0 } else { dmin / dmax })
}

/// `out = (L Lᵀ)⁻¹` on the leading m×m block.
pub(crate) fn cholesky_inverse(l: &Matrix6<f64>, m: usize, out: &mut Matrix6<f64>) {
    *out = Matrix6::zeros();
    for c in 0..m {
        let mut x = Vector6::zeros();
        x[c] = 1.0;
        for i in 0..m {
            let mut s = x[i];
            for k in 0..i {
                s -= l[(i, k)] * x[k];
            }
            x[i] = s / l[(i, i)];
        }
        for i in (0..m).rev() {
            let mut s = x[i];
            for k in i + 1..m {
                s -= l[(k, i)] * x[k];
            }
            x[i] = s / l[(i, i)];
        }
        for r in 0..m {
            out[(r, c)] = x[r];
        }
    }
}

/// Eigen-decomposition of the symmetric leading m×m block by cyclic Jacobi rotations:
/// eigenvalues sorted from largest to smallest in `vals[..m]`, unit eigenvectors in the
/// matching columns of `vecs`.
pub(crate) fn sym_eigen(a: &Matrix6<f64>, m: usize, vals: &mut [f64; 6], vecs: &mut Matrix6<f64>) {
    let mut w = *a;
    *vecs = Matrix6::identity();
    for _sweep in 0..60 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..m {
            diag += w[(i, i)] * w[(i, i)];
            for j in i + 1..m {
                off += w[(i, j)] * w[(i, j)];
            }
        }
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = w[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (w[(q, q)] - w[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let (wkp, wkq) = (w[(k, p)], w[(k, q)]);
                    w[(k, p)] = c * wkp - s * wkq;
                    w[(k, q)] = s * wkp + c * wkq;
                }
                for k in 0..m {
                    let (wpk, wqk) = (w[(p, k)], w[(q, k)]);
                    w[(p, k)] = c * wpk - s * wqk;
                    w[(q, k)] = s * wpk + c * wqk;
                }
                for k in 0..m {
                    let (vkp, vkq) = (vecs[(k, p)], vecs[(k, q)]);
                    vecs[(k, p)] = c * vkp - s * vkq;
                    vecs[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut order = [0usize, 1, 2, 3, 4, 5];
    order[..m].sort_by(|&i, &j| w[(j, j)].total_cmp(&w[(i, i)]));
    let v0 = *vecs;
    for (dst, &src) in order[..m].iter().enumerate() {
        vals[dst] = w[(src, src)];
        for k in 0..6 {
            vecs[(k, dst)] = v0[(k, src)];
        }
    }
    for v in vals.iter_mut().skip(m) {
        *v = 0.0;
    }
}

/// The lower Cholesky factor `L` of a symmetric positive definite `a` (`a = L Lᵀ`, upper
/// triangle of `l` zero); `false` when `a` is not positive definite. No allocation.
///
/// Column by column (left-looking), each update an `axpy` on a contiguous column of the
/// column-major storage: n³/6 multiply-adds that vectorize.
pub(crate) fn cholesky_dyn(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    l.copy_from(a);
    let ls = l.as_mut_slice();
    // The common sizes (a position or pose task, two poses) compiled with their size
    // known, so the short loops are unrolled instead of paying a loop set-up each.
    match n {
        3 => cholesky_in_place(ls, 3),
        6 => cholesky_in_place(ls, 6),
        12 => cholesky_in_place(ls, 12),
        _ => cholesky_in_place(ls, n),
    }
}

#[inline(always)]
fn cholesky_in_place(ls: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let (done, rest) = ls.split_at_mut(j * n);
        let col = &mut rest[..n];
        col[..j].fill(0.0);
        for k in 0..j {
            let lk = &done[k * n..k * n + n];
            let f = lk[j];
            if f != 0.0 {
                for (x, &y) in col[j..].iter_mut().zip(&lk[j..]) {
                    *x -= f * y;
                }
            }
        }
        let d = col[j];
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let ljj = d.sqrt();
        col[j] = ljj;
        let inv = 1.0 / ljj;
        for x in &mut col[j + 1..] {
            *x *= inv;
        }
    }
    true
}

/// `out = (L Lᵀ)⁻¹` for the factor of [`cholesky_dyn`]. No allocation.
///
/// In place in `out`: `X = L⁻¹` column by column from the last (LAPACK's `dtrti2`: a
/// column is the inverse's trailing block times the column, one `axpy` per entry), then
/// `Xᵀ X` by dot products of contiguous column segments, the strict upper triangle
/// first (it reads only `X`'s lower triangle and diagonal), then the diagonal in order,
/// then the mirror: n³/3 multiply-adds in all.
pub(crate) fn cholesky_inverse_dyn(l: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = l.nrows();
    out.copy_from(l);
    let x = out.as_mut_slice();
    match n {
        3 => inverse_in_place(x, 3),
        6 => inverse_in_place(x, 6),
        12 => inverse_in_place(x, 12),
        _ => inverse_in_place(x, n),
    }
}

#[inline(always)]
fn inverse_in_place(x: &mut [f64], n: usize) {
    for j in (0..n).rev() {
        let d = 1.0 / x[j * n + j];
        x[j * n + j] = d;
        // Column j below the diagonal: −d · X[j+1.., j+1..] · L[j+1.., j].
        let (head, tail) = x.split_at_mut((j + 1) * n);
        let col = &mut head[j * n..];
        for k in (j + 1..n).rev() {
            let t = col[k];
            if t != 0.0 {
                let xk = &tail[(k - j - 1) * n..(k - j) * n];
                for (y, &v) in col[k + 1..].iter_mut().zip(&xk[k + 1..]) {
                    *y += t * v;
                }
                col[k] = t * xk[k];
            }
        }
        for y in &mut col[j + 1..] {
            *y *= -d;
        }
    }
    let dot = |x: &[f64], i: usize, j: usize| -> f64 {
        // Σ_{k ≥ max(i, j)} X[k, i] X[k, j], four partial sums (so that it vectorizes).
        let s = i.max(j);
        let (a, b) = (&x[i * n + s..i * n + n], &x[j * n + s..j * n + n]);
        let mut acc = [0.0; 4];
        let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
        let tail: f64 = ca
            .remainder()
            .iter()
            .zip(cb.remainder())
            .map(|(p, q)| p * q)
            .sum();
        for (p, q) in ca.zip(cb) {
            for t in 0..4 {
                acc[t] += p[t] * q[t];
            }
        }
        (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
    };
    for j in 0..n {
        for i in 0..j {
            x[j * n + i] = dot(x, i, j);
        }
    }
    for i in 0..n {
        x[i * n + i] = dot(x, i, i);
    }
    for j in 0..n {
        for i in j + 1..n {
            x[j * n + i] = x[i * n + j];
        }
    }
}

/// `out = a⁻¹` of a symmetric positive definite `a` by the symmetric sweep operator
/// (Gauss–Jordan elimination without pivoting, kept symmetric; J. H. Goodnight, *A
/// tutorial on the SWEEP operator*, The American Statistician 33(3), 1979), returning the
/// smallest and largest pivot; `None` when a pivot is not positive (`a` is not positive
/// definite). No allocation.
///
/// Pivot `k` is the `k`-th Schur complement, i.e. `Lₖₖ²` of the Cholesky factor, so the
/// range is [`pivot_range`]'s. One pass of n rank-one updates of the whole matrix (n³
/// multiply-adds, each column an axpy of the pivot column), against the factor, the
/// triangular inverse and the product of [`cholesky_dyn`] + [`cholesky_inverse_dyn`]:
/// the same work, but its only chain is one division per pivot, where those are
/// latency-bound on a square root, a division and a dot product per column.
pub(crate) fn sweep_inverse(a: &DMatrix<f64>, out: &mut DMatrix<f64>) -> Option<(f64, f64)> {
    let n = a.nrows();
    out.copy_from(a);
    let x = out.as_mut_slice();
    crate::math::simd::wide(
        #[inline(always)]
        || match n {
            3 => sweep_fixed::<3>(x),
            6 => sweep_fixed::<6>(x),
            12 => sweep_fixed::<12>(x),
            _ => sweep_in_place(x, n),
        },
    )
}

/// [`sweep_in_place`] for a size known at compile time: the pivot column copied out (so
/// that the column loop is a plain indexed loop), every column update unrolled.
#[inline(always)]
fn sweep_fixed<const N: usize>(x: &mut [f64]) -> Option<(f64, f64)> {
    let x = &mut x[..N * N];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..N {
        let d = x[k * N + k];
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        lo = lo.min(d);
        hi = hi.max(d);
        let inv = 1.0 / d;
        let mut c = [0.0; N];
        c.copy_from_slice(&x[k * N..k * N + N]);
        for j in 0..N {
            if j != k {
                let col = &mut x[j * N..j * N + N];
                let f = c[j] * inv;
                for i in 0..N {
                    col[i] -= f * c[i];
                }
                col[k] = f;
            }
        }
        let col = &mut x[k * N..k * N + N];
        for i in 0..N {
            col[i] = c[i] * inv;
        }
        col[k] = -inv;
    }
    mirror_negated(x, N);
    Some((lo, hi))
}

#[inline(always)]
fn sweep_in_place(x: &mut [f64], n: usize) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..n {
        let d = x[k * n + k];
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        lo = lo.min(d);
        hi = hi.max(d);
        let inv = 1.0 / d;
        // Every column j ≠ k: a_ij −= a_ik a_kj / d, then a_kj ← a_kj / d; column k is
        // read, not written, until all of them are done.
        let (before, rest) = x.split_at_mut(k * n);
        let (c, after) = rest.split_at_mut(n);
        for col in before.chunks_exact_mut(n).chain(after.chunks_exact_mut(n)) {
            let f = col[k] * inv;
            for (y, &ci) in col.iter_mut().zip(c.iter()) {
                *y -= f * ci;
            }
            col[k] = f;
        }
        // Column k: a_ik ← a_ik / d, a_kk ← −1/d.
        for y in c.iter_mut() {
            *y *= inv;
        }
        c[k] = -inv;
    }
    mirror_negated(x, n);
    Some((lo, hi))
}

/// The sweep of every pivot leaves `−a⁻¹`: its lower triangle, negated and mirrored, is
/// the result (the two triangles' roundings differ: `(a_kj/d)·a_ik` against
/// `(a_ki/d)·a_jk`).
#[inline(always)]
fn mirror_negated(x: &mut [f64], n: usize) {
    for j in 0..n {
        for i in j..n {
            let v = -x[j * n + i];
            x[j * n + i] = v;
            x[i * n + j] = v;
        }
    }
}

/// `out = a b + beta·out` by the plain triple loop, for the small (m ≤ 6) products where
/// the blocked kernel behind nalgebra's `gemm` would allocate its packing buffer.
pub(crate) fn small_gemm<SA, SB>(
    a: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SA>,
    b: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SB>,
    beta: f64,
    out: &mut DMatrix<f64>,
) where
    SA: nalgebra::RawStorage<f64, nalgebra::Dyn, nalgebra::Dyn>,
    SB: nalgebra::RawStorage<f64, nalgebra::Dyn, nalgebra::Dyn>,
{
    let (r, k, c) = (a.nrows(), a.ncols(), b.ncols());
    for i in 0..r {
        for j in 0..c {
            let mut s = 0.0;
            for t in 0..k {
                s += a[(i, t)] * b[(t, j)];
            }
            out[(i, j)] = s + beta * out[(i, j)];
        }
    }
}

/// Eigen-decomposition of a symmetric matrix of any size by cyclic Jacobi rotations,
/// in place: `w` (a copy of the matrix, overwritten), eigenvalues largest first into
/// `vals`, unit eigenvectors into the matching columns of `vecs` (`order` is scratch of
/// the same length). No allocation.
pub(crate) fn sym_eigen_dyn(
    w: &mut DMatrix<f64>,
    vals: &mut [f64],
    vecs: &mut DMatrix<f64>,
    order: &mut [usize],
) {
    let m = w.nrows();
    vecs.fill_with_identity();
    for _sweep in 0..100 {
        let (mut off, mut diag) = (0.0, 0.0);
        for i in 0..m {
            diag += w[(i, i)] * w[(i, i)];
            for j in i + 1..m {
                off += w[(i, j)] * w[(i, j)];
            }
        }
        if off <= 1e-32 * diag || off == 0.0 {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = w[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (w[(q, q)] - w[(p, p)]) / (2.0 * apq);
                let t = if theta == 0.0 {
                    1.0
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let (wkp, wkq) = (w[(k, p)], w[(k, q)]);
                    w[(k, p)] = c * wkp - s * wkq;
                    w[(k, q)] = s * wkp + c * wkq;
                }
                for k in 0..m {
                    let (wpk, wqk) = (w[(p, k)], w[(q, k)]);
                    w[(p, k)] = c * wpk - s * wqk;
                    w[(q, k)] = s * wpk + c * wqk;
                }
                for k in 0..m {
                    let (vkp, vkq) = (vecs[(k, p)], vecs[(k, q)]);
                    vecs[(k, p)] = c * vkp - s * vkq;
                    vecs[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (i, o) in order.iter_mut().enumerate() {
        *o = i;
    }
    order.sort_unstable_by(|&i, &j| w[(j, j)].total_cmp(&w[(i, i)]));
    // Permute the columns of `vecs` in place through `w`'s storage (no longer needed).
    for (dst, &src) in order.iter().enumerate() {
        vals[dst] = w[(src, src)];
    }
    for (dst, &src) in order.iter().enumerate() {
        for k in 0..m {
            w[(k, dst)] = vecs[(k, src)];
        }
    }
    vecs.copy_from(w);
}

/// `out = αaᵀb + β·out` by plain loops (no packing buffer, so no allocation).
pub(crate) fn gemm_tn(
    alpha: f64,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    beta: f64,
    out: &mut DMatrix<f64>,
) {
    let (k, r, c) = (a.nrows(), a.ncols(), b.ncols());
    for j in 0..c {
        for i in 0..r {
            let (ai, bj) = (a.column(i), b.column(j));
            let mut s = 0.0;
            for t in 0..k {
                s += ai[t] * bj[t];
            }
            out[(i, j)] = alpha * s + if beta == 0.0 { 0.0 } else { beta * out[(i, j)] };
        }
    }
}

/// `out = αab + β·out` by plain loops (no allocation).
pub(crate) fn gemm_nn(
    alpha: f64,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    beta: f64,
    out: &mut DMatrix<f64>,
) {
    let (r, k, c) = (a.nrows(), a.ncols(), b.ncols());
    for j in 0..c {
        for i in 0..r {
            out[(i, j)] = if beta == 0.0 { 0.0 } else { beta * out[(i, j)] };
        }
        for t in 0..k {
            let btj = alpha * b[(t, j)];
            if btj == 0.0 {
                continue;
            }
            for i in 0..r {
                out[(i, j)] += a[(i, t)] * btj;
            }
        }
    }
}

/// The smallest and largest squared pivot `Lᵢᵢ²` of a factor of [`cholesky_dyn`]
/// (`(inf, 0)` for an empty one): the reciprocal-condition estimate is their ratio.
pub(crate) fn pivot_range(l: &DMatrix<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..l.nrows() {
        let d = l[(i, i)] * l[(i, i)];
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

/// `work = a + δ² I`. No allocation.
pub(crate) fn damp(a: &DMatrix<f64>, delta: f64, work: &mut DMatrix<f64>) {
    work.copy_from(a);
    for i in 0..a.nrows() {
        work[(i, i)] += delta * delta;
    }
}

/// `a·b`, in four interleaved partial sums (which the compiler keeps in vector
/// registers).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The any-size Cholesky factor and inverse against nalgebra's, from 1×1 to 40×40,
    /// on well- and ill-conditioned matrices; a matrix that is not positive definite is
    /// refused.
    #[test]
    fn dynamic_cholesky_and_inverse_agree_with_nalgebra() {
        let mut k = crate::testing::XorShift(0x9E37_79B9_7F4A_7C15);
        let mut next = || k.next_unit() - 0.5;
        for n in 1..=40 {
            for spread in [1.0f64, 1e6] {
                let b = DMatrix::from_fn(n, n, |_, _| next());
                let d = DMatrix::from_fn(n, n, |i, j| {
                    if i == j {
                        spread.powf(i as f64 / n as f64)
                    } else {
                        0.0
                    }
                });
                let a = &b * &d * b.transpose() + DMatrix::identity(n, n) * 1e-3;
                let mut l = DMatrix::zeros(n, n);
                assert!(cholesky_dyn(&a, &mut l));
                let reference = nalgebra::Cholesky::new(a.clone()).unwrap();
                let lr = reference.l();
                // Both factors carry rounding of about cond(a)·ε.
                let ev = a.clone().symmetric_eigenvalues();
                let cond = ev.max() / ev.min();
                let err = (&l - &lr).amax() / lr.amax();
                assert!(err < 10.0 * f64::EPSILON * cond, "n={n}: L off by {err:e}");
                let mut inv = DMatrix::zeros(n, n);
                cholesky_inverse_dyn(&l, &mut inv);
                let ir = reference.inverse();
                let err = (&inv - &ir).amax() / ir.amax();
                assert!(
                    err < 10.0 * f64::EPSILON * cond,
                    "n={n} spread={spread}: inverse off by {err:e} (cond {cond:.1e})"
                );
                assert_eq!(inv, inv.transpose(), "n={n}: symmetric");
                // The sweep: the same inverse, and the squared pivots of the factor.
                let mut sw = DMatrix::zeros(n, n);
                let (lo, hi) = sweep_inverse(&a, &mut sw).expect("positive definite");
                let err = (&sw - &ir).amax() / ir.amax();
                assert!(
                    err < 10.0 * f64::EPSILON * cond,
                    "n={n} spread={spread}: sweep off by {err:e} (cond {cond:.1e})"
                );
                assert_eq!(sw, sw.transpose(), "n={n}: sweep symmetric");
                let (plo, phi) = pivot_range(&l);
                assert!(
                    (lo - plo).abs() <= 1e-12 * cond * plo,
                    "n={n}: smallest pivot"
                );
                assert!((hi - phi).abs() <= 1e-12 * phi, "n={n}: largest pivot");
            }
            let mut bad = DMatrix::identity(n, n);
            bad[(n - 1, n - 1)] = -1.0;
            let mut l = DMatrix::zeros(n, n);
            assert!(!cholesky_dyn(&bad, &mut l));
            assert!(sweep_inverse(&bad, &mut l).is_none());
            bad[(n - 1, n - 1)] = f64::NAN;
            assert!(sweep_inverse(&bad, &mut l).is_none());
        }
    }

    #[test]
    fn kernels_agree_with_nalgebra() {
        let mut a = Matrix6::<f64>::zeros();
        for i in 0..6 {
            for j in 0..6 {
                a[(i, j)] = ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 3.0 } else { 0.0 };
            }
        }
        let a = (a + a.transpose()) * 0.5;
        for m in 1..=6 {
            let am = a.view((0, 0), (m, m)).clone_owned();
            let mut l = Matrix6::zeros();
            assert!(cholesky(&a, m, &mut l).is_some());
            let mut inv = Matrix6::zeros();
            cholesky_inverse(&l, m, &mut inv);
            let prod = &am * inv.view((0, 0), (m, m));
            assert!((prod - nalgebra::DMatrix::<f64>::identity(m, m)).amax() < 1e-12);
            let mut vals = [0.0; 6];
            let mut vecs = Matrix6::zeros();
            sym_eigen(&a, m, &mut vals, &mut vecs);
            let reference = nalgebra::SymmetricEigen::new(am.clone()).eigenvalues;
            let mut r: Vec<f64> = reference.iter().copied().collect();
            r.sort_by(|x, y| y.total_cmp(x));
            for k in 0..m {
                assert!((vals[k] - r[k]).abs() < 1e-12, "m={m} k={k}");
                let v = vecs.view((0, k), (m, 1)).clone_owned();
                assert!((&am * &v - &v * vals[k]).amax() < 1e-11);
            }
        }
    }
}
