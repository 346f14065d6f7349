//! Dense linear algebra without allocation: Cholesky factors, inverses and symmetric
//! eigendecompositions of small symmetric positive-definite matrices — fixed at most
//! 6×6 in the top-left corner of a stack `Matrix6` (one task), or of any size in a
//! preallocated `DMatrix` (`*_dyn`, stacked tasks) — the sweep inverse, and the small
//! products the control layer needs. The control layer's policy for an ill-conditioned
//! `Λ⁻¹` is in `control::regularization`.

use nalgebra::{DMatrix, Matrix6};

pub(crate) mod x4;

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

/// `out = (L Lᵀ)⁻¹` on the leading m×m block (zero elsewhere): `L⁻¹` by forward
/// substitution, one division per pivot, then `L⁻ᵀ L⁻¹`, each entry once for both
/// triangles (so `out` is exactly symmetric).
pub(crate) fn cholesky_inverse(l: &Matrix6<f64>, m: usize, out: &mut Matrix6<f64>) {
    // The task sizes compiled with their size known (the loops unrolled).
    match m {
        6 => cholesky_inverse_in(l, 6, out),
        3 => cholesky_inverse_in(l, 3, out),
        _ => cholesky_inverse_in(l, m, out),
    }
}

#[inline(always)]
fn cholesky_inverse_in(l: &Matrix6<f64>, m: usize, out: &mut Matrix6<f64>) {
    *out = Matrix6::zeros();
    // li[i][j] = (L⁻¹)ᵢⱼ for j ≤ i.
    let mut li = [[0.0f64; 6]; 6];
    for j in 0..m {
        li[j][j] = 1.0 / l[(j, j)];
    }
    for j in 0..m {
        for i in j + 1..m {
            let mut s = 0.0;
            for k in j..i {
                s -= l[(i, k)] * li[k][j];
            }
            li[i][j] = s * li[i][i];
        }
    }
    for c in 0..m {
        for r in c..m {
            let mut s = 0.0;
            for row in &li[r..m] {
                s += row[r] * row[c];
            }
            out[(r, c)] = s;
            out[(c, r)] = s;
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

/// The eigenvalues of the symmetric leading m×m block, largest first, into `vals[..m]`
/// (zero beyond): [`sym_eigenvalues_lanes`] of one matrix.
pub(crate) fn sym_eigenvalues(a: &Matrix6<f64>, m: usize, vals: &mut [f64; 6]) {
    *vals = sym_eigenvalues_lanes([(a, m)])[0];
}

/// The eigenvalues of `K` symmetric matrices at once (each the leading m×m block of a
/// `Matrix6`), largest first, zero beyond m: Householder reduction to a tridiagonal
/// matrix, then implicit QL with Wilkinson-like shifts (the `tred2`/`tqli` pair of
/// Press et al., *Numerical Recipes* §11.2–11.3, without the eigenvectors) — about a
/// tenth of [`sym_eigen`]'s arithmetic on a 6×6 matrix, and backward stable: every
/// eigenvalue to a few ε·‖a‖. Only the lower triangles are read.
///
/// A QL step is a chain of square roots and divisions, each waiting on the last; the
/// `K` matrices' steps are interleaved so that their chains overlap (the analysis of
/// §3 takes the eigenvalues of `Λ_O`, `Λ_m` and `Λ̄_C` in one call). Each matrix is
/// scaled by its largest entry first, so no intermediate overflows; a NaN entry gives
/// NaN eigenvalues; one whose QL steps do not converge in 30 iterations per eigenvalue
/// (an infinite entry) falls back to the Jacobi rotations of [`sym_eigen`] on the lower
/// triangle mirrored.
pub(crate) fn sym_eigenvalues_lanes<const K: usize>(
    problems: [(&Matrix6<f64>, usize); K],
) -> [[f64; 6]; K] {
    let mut vals = [[0.0; 6]; K];
    let (mut d, mut e) = ([[0.0f64; 6]; K], [[0.0f64; 6]; K]);
    let mut scales = [0.0; K];
    let mut n = [0usize; K];
    let mut w = [[[0.0f64; 6]; 6]; K];
    for (k, &(a, m)) in problems.iter().enumerate() {
        // The largest |entry| of the lower triangle, NaN if one is NaN (`f64::max`
        // alone would pass it over).
        let scale = (0..m)
            .flat_map(|j| (j..m).map(move |i| (i, j)))
            .fold(0.0f64, |s, (i, j)| {
                let x = a[(i, j)].abs();
                if x.is_nan() || s.is_nan() {
                    f64::NAN
                } else {
                    s.max(x)
                }
            });
        scales[k] = scale;
        if scale.is_nan() {
            // A NaN entry gives NaN eigenvalues, not zeros.
            vals[k][..m].fill(f64::NAN);
            continue;
        }
        if m == 0 || scale == 0.0 {
            continue;
        }
        n[k] = m;
        // Row i holds row i of the lower triangle, scaled.
        for (i, row) in w[k].iter_mut().enumerate().take(m) {
            for (j, x) in row.iter_mut().enumerate().take(i + 1) {
                *x = a[(i, j)] / scale;
            }
        }
    }
    tridiagonalize_lanes(&mut w, n, &mut d, &mut e);
    let converged = tridiagonal_ql_lanes(&mut d, &mut e, n);
    for (k, &(a, m)) in problems.iter().enumerate() {
        if n[k] == 0 {
            continue;
        }
        if !converged[k] {
            // The Jacobi rotations read both triangles: the lower one mirrored.
            let mut full = *a;
            for j in 0..m {
                for i in j + 1..m {
                    full[(j, i)] = full[(i, j)];
                }
            }
            let mut vecs = Matrix6::zeros();
            sym_eigen(&full, m, &mut vals[k], &mut vecs);
            continue;
        }
        // Largest first by insertion (at most six numbers: the library sort's set-up
        // was a twelfth of a batch row of the macro/mini analysis).
        let dk = &mut d[k][..m];
        for i in 1..m {
            let x = dk[i];
            let mut j = i;
            while j > 0 && dk[j - 1].total_cmp(&x).is_lt() {
                dk[j] = dk[j - 1];
                j -= 1;
            }
            dk[j] = x;
        }
        for (v, x) in vals[k].iter_mut().zip(dk.iter()) {
            *v = x * scales[k];
        }
    }
    vals
}

/// Householder reduction of `K` symmetric matrices `w` (lower triangles, row-major, of
/// sizes `n`) to tridiagonal matrices with diagonals `d` and sub-diagonals `e[1..n]`
/// (`e[i]` couples rows i − 1 and i): row by row from the last, the matrices' steps for
/// one row side by side (independent chains that overlap).
#[inline(always)]
fn tridiagonalize_lanes<const K: usize>(
    w: &mut [[[f64; 6]; 6]; K],
    n: [usize; K],
    d: &mut [[f64; 6]; K],
    e: &mut [[f64; 6]; K],
) {
    let top = n.iter().copied().max().unwrap_or(0);
    for i in (1..top).rev() {
        for k in 0..K {
            if i < n[k] {
                householder_step(&mut w[k], i, &mut e[k]);
            }
        }
    }
    for k in 0..K {
        e[k][0] = 0.0;
        for i in 0..n[k] {
            d[k][i] = w[k][i][i];
        }
    }
}

/// The Householder step of row `i` ≥ 1: `e[i]`, and rows `..i` updated.
#[inline(always)]
fn householder_step(w: &mut [[f64; 6]; 6], i: usize, e: &mut [f64; 6]) {
    let l = i - 1;
    if l == 0 {
        e[i] = w[i][l];
        return;
    }
    let scale: f64 = w[i][..=l].iter().map(|x| x.abs()).sum();
    if scale == 0.0 {
        e[i] = w[i][l];
        return;
    }
    let mut h = 0.0;
    for x in &mut w[i][..=l] {
        *x /= scale;
        h += *x * *x;
    }
    let f = w[i][l];
    let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
    e[i] = scale * g;
    h -= f * g;
    w[i][l] = f - g;
    // p = A u / h into e[..=l], then K = uᵀp / 2h and A ← A − u qᵀ − q uᵀ with
    // q = p − K u (the lower triangle only). h ≥ 1/(l + 1) after the row's scaling,
    // so its reciprocal is safe.
    let inv_h = 1.0 / h;
    let mut f = 0.0;
    for j in 0..=l {
        let mut g = 0.0;
        for k in 0..=j {
            g += w[j][k] * w[i][k];
        }
        for k in j + 1..=l {
            g += w[k][j] * w[i][k];
        }
        e[j] = g * inv_h;
        f += e[j] * w[i][j];
    }
    let hh = f * (0.5 * inv_h);
    for j in 0..=l {
        let f = w[i][j];
        let g = e[j] - hh * f;
        e[j] = g;
        for k in 0..=j {
            w[j][k] -= f * e[k] + g * w[i][k];
        }
    }
}

/// The eigenvalues of `K` symmetric tridiagonal matrices of sizes `n` (`d`, `e` as
/// [`tridiagonalize_lanes`] leaves them) into `d`, unsorted, by implicit QL, the matrices'
/// steps interleaved; `false` for a matrix one of whose eigenvalues takes more than 30
/// iterations.
#[inline(always)]
fn tridiagonal_ql_lanes<const K: usize>(
    d: &mut [[f64; 6]; K],
    e: &mut [[f64; 6]; K],
    n: [usize; K],
) -> [bool; K] {
    for k in 0..K {
        if n[k] > 0 {
            for i in 1..n[k] {
                e[k][i - 1] = e[k][i];
            }
            e[k][n[k] - 1] = 0.0;
        }
    }
    let mut ok = [true; K];
    let (mut l, mut iter) = ([0usize; K], [0u32; K]);
    loop {
        // Each matrix's next unconverged block [l, m]: its first negligible
        // sub-diagonal entry at or after l splits it.
        let mut m = [0usize; K];
        let mut active = [false; K];
        for k in 0..K {
            while ok[k] && l[k] < n[k] {
                let mut mk = l[k];
                while mk + 1 < n[k] {
                    let dd = d[k][mk].abs() + d[k][mk + 1].abs();
                    if e[k][mk].abs() <= f64::EPSILON * dd {
                        break;
                    }
                    mk += 1;
                }
                if mk != l[k] {
                    m[k] = mk;
                    active[k] = true;
                    break;
                }
                l[k] += 1;
                iter[k] = 0;
            }
            if active[k] {
                iter[k] += 1;
                if iter[k] > 30 {
                    ok[k] = false;
                    active[k] = false;
                }
            }
        }
        if !active.iter().any(|&a| a) {
            return ok;
        }
        // One QL step on each active block, the K chains of rotations side by side.
        let (mut g, mut s, mut c, mut p) = ([0.0f64; K], [1.0f64; K], [1.0f64; K], [0.0f64; K]);
        let mut steps = 0;
        for k in 0..K {
            if active[k] {
                let (dk, ek, lk, mk) = (&d[k], &e[k], l[k], m[k]);
                let gg = (dk[lk + 1] - dk[lk]) / (2.0 * ek[lk]);
                let r = (gg * gg + 1.0).sqrt();
                g[k] = dk[mk] - dk[lk] + ek[lk] / (gg + r.copysign(gg));
                steps = steps.max(mk - lk);
            }
        }
        let mut rotating = active;
        let mut deflated = [false; K];
        for t in 0..steps {
            for k in 0..K {
                if !rotating[k] || t >= m[k] - l[k] {
                    continue;
                }
                let i = m[k] - 1 - t;
                let (dk, ek) = (&mut d[k], &mut e[k]);
                let f = s[k] * ek[i];
                let b = c[k] * ek[i];
                // |g| ≤ ~1/ε and |f| ≤ ~1 on the scaled matrix: no overflow.
                let r = (f * f + g[k] * g[k]).sqrt();
                ek[i + 1] = r;
                if r == 0.0 {
                    // Underflow: the rotation deflates; this block restarts at l.
                    dk[i + 1] -= p[k];
                    ek[m[k]] = 0.0;
                    rotating[k] = false;
                    deflated[k] = true;
                    continue;
                }
                s[k] = f / r;
                c[k] = g[k] / r;
                let gi = dk[i + 1] - p[k];
                let r = (dk[i] - gi) * s[k] + 2.0 * c[k] * b;
                p[k] = s[k] * r;
                dk[i + 1] = gi + p[k];
                g[k] = c[k] * r - b;
            }
        }
        for k in 0..K {
            if active[k] && !deflated[k] {
                d[k][l[k]] -= p[k];
                e[k][l[k]] = g[k];
                e[k][m[k]] = 0.0;
            }
        }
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

/// `out = Ω X Ωᵀ + β out` for the block-diagonal `Ω = blockdiag(S, S, …)`, one `S` per
/// three rows (`X` square, its size a multiple of 3): block by block, `S X_ab Sᵀ` (a
/// sixth of the work of two dense products on a 6×6 `X`).
pub(crate) fn rotate_blocks<SX>(
    sm: &nalgebra::Matrix3<f64>,
    x: &nalgebra::Matrix<f64, nalgebra::Dyn, nalgebra::Dyn, SX>,
    beta: f64,
    out: &mut DMatrix<f64>,
) where
    SX: nalgebra::RawStorage<f64, nalgebra::Dyn, nalgebra::Dyn>,
{
    let blocks = x.nrows() / 3;
    debug_assert_eq!(3 * blocks, x.nrows());
    let st = sm.transpose();
    for a in 0..blocks {
        for b in 0..blocks {
            let xab: nalgebra::Matrix3<f64> = x.fixed_view::<3, 3>(3 * a, 3 * b).into_owned();
            let r = sm * xab * st;
            let mut o = out.fixed_view_mut::<3, 3>(3 * a, 3 * b);
            if beta == 0.0 {
                o.copy_from(&r);
            } else {
                o *= beta;
                o += r;
            }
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
    use nalgebra::Vector6;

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

    /// The QL eigenvalues against the Jacobi rotations, on random symmetric matrices of
    /// every size 1..6 and conditioning up to 1e12, plus the degenerate cases: to
    /// 1e-13 of the largest eigenvalue.
    #[test]
    fn ql_eigenvalues_are_the_jacobi_ones() {
        let mut rng = crate::testing::XorShift(0x2545_f491_4f6c_dd1d);
        let mut rnd = || rng.next_unit() - 0.5;
        for trial in 0..400 {
            let m = 1 + trial % 6;
            // Q diag(λ) Qᵀ with λ spread over 10^{-k}, and some plain random ones.
            let mut a = Matrix6::zeros();
            for i in 0..m {
                for j in 0..=i {
                    a[(i, j)] = rnd();
                    a[(j, i)] = a[(i, j)];
                }
            }
            if trial % 3 != 0 {
                let mut vals = [0.0; 6];
                let mut q = Matrix6::zeros();
                sym_eigen(&a, m, &mut vals, &mut q);
                let spread = (trial % 13) as f64;
                let mut lam = Matrix6::zeros();
                for k in 0..m {
                    lam[(k, k)] = 10f64.powf(-spread * k as f64 / 6.0) * (1.0 + rnd());
                }
                a = q * lam * q.transpose();
                a = (a + a.transpose()) * 0.5;
            }
            let (mut v1, mut v2) = ([0.0; 6], [0.0; 6]);
            let mut vecs = Matrix6::zeros();
            sym_eigenvalues(&a, m, &mut v1);
            sym_eigen(&a, m, &mut v2, &mut vecs);
            let top = v2[..m].iter().fold(0.0f64, |s, x| s.max(x.abs()));
            for k in 0..6 {
                assert!(
                    (v1[k] - v2[k]).abs() <= 1e-13 * top,
                    "trial {trial}, m = {m}, k = {k}: {} against {}",
                    v1[k],
                    v2[k]
                );
            }
        }
        // Side by side, each matrix gives the bits it gives alone (its own operations in
        // its own order), whatever the others' sizes and iteration counts.
        let mut mats = vec![];
        for trial in 0..30 {
            let m = 1 + trial % 6;
            let mut a = Matrix6::zeros();
            for i in 0..m {
                for j in 0..=i {
                    a[(i, j)] = rnd() + if i == j { 2.0 * trial as f64 } else { 0.0 };
                    a[(j, i)] = a[(i, j)];
                }
            }
            mats.push((a, m));
        }
        for w in mats.windows(3) {
            let together =
                sym_eigenvalues_lanes([(&w[0].0, w[0].1), (&w[1].0, w[1].1), (&w[2].0, w[2].1)]);
            for (k, (a, m)) in w.iter().enumerate() {
                let mut alone = [0.0; 6];
                sym_eigenvalues(a, *m, &mut alone);
                assert_eq!(together[k], alone);
            }
        }
        // Zero, diagonal (already tridiagonal), a repeated eigenvalue, huge and tiny
        // magnitudes, and a non-finite entry (no hang: the Jacobi fallback).
        let mut v = [0.0; 6];
        sym_eigenvalues(&Matrix6::zeros(), 6, &mut v);
        assert_eq!(v, [0.0; 6]);
        let d = Matrix6::from_diagonal(&Vector6::new(3.0, -1.0, 2.0, 2.0, 0.0, 5.0));
        sym_eigenvalues(&d, 6, &mut v);
        assert_eq!(v, [5.0, 3.0, 2.0, 2.0, 0.0, -1.0]);
        for s in [1e-300, 1e300] {
            sym_eigenvalues(&(Matrix6::identity() * s), 6, &mut v);
            assert!(v.iter().all(|x| (x / s - 1.0).abs() < 1e-15), "{s}: {v:?}");
        }
        let mut bad = Matrix6::identity();
        bad[(3, 1)] = f64::NAN;
        bad[(1, 3)] = f64::NAN;
        sym_eigenvalues(&bad, 6, &mut v);
        assert!(v.iter().all(|x| x.is_nan()), "{v:?}");
        // A NaN alone (which `max` would pass over) is NaN too, not zero.
        let mut lone = Matrix6::zeros();
        lone[(0, 0)] = f64::NAN;
        sym_eigenvalues(&lone, 1, &mut v);
        assert!(v[0].is_nan());
        // An infinite entry: no hang, the Jacobi fallback.
        let mut inf = Matrix6::identity();
        inf[(2, 0)] = f64::INFINITY;
        sym_eigenvalues(&inf, 3, &mut v);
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
