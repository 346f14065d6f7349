//! The eigenvalues of four symmetric matrices at once (one lane each,
//! [`crate::math::simd::x4`]): the lanes' twin of [`super::sym_eigenvalues_lanes`] for
//! the batches. The scalar code's tridiagonal QL deflates each matrix at its own pace,
//! which lanes cannot follow; cyclic Jacobi rotations treat every matrix alike (the same
//! rotations in the same order, each matrix its own angles) and are as accurate (every
//! eigenvalue within a few ε·‖a‖, Demmel and Veselić 1992). Run only with AVX2 and FMA
//! (the batch driver checks); the equality tests are in `control/macro_mini/batch.rs`'s
//! callers (`tests/macro_mini.rs`).

use crate::math::simd::x4::X4;

/// Sweeps after which the lanes give up (a 6 × 6 matrix takes five to seven; the
/// caller then computes the four rows one by one).
const MAX_SWEEPS: usize = 16;

/// The eigenvalues of the leading blocks (sizes `m[k]` ≤ 6) of `K` sets of four
/// symmetric matrices `a[k]` (both triangles read), largest first, zero beyond the
/// size; `None` when a lane's entries are not finite or its rotations have not
/// converged after [`MAX_SWEEPS`] sweeps.
///
/// Each matrix is scaled by its largest entry first (no square overflows), then swept
/// by cyclic Jacobi rotations in the round-robin order: each round's pairs are
/// disjoint, so their rotations commute, their angles are computed from the round's
/// start, and the `K` matrices' rounds side by side are that many independent chains of
/// square roots and divisions. The sweeps stop when the off-diagonal sum of squares of
/// every lane is below `(ε/4)²` of its diagonal's: the eigenvalues are then the
/// diagonal to within `ε/4·‖a‖_F`. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn sym_eigenvalues4<const K: usize>(
    a: [&[[X4; 6]; 6]; K],
    m: [usize; K],
) -> Option<[[X4; 6]; K]> {
    let mut vals = [[X4::zero(); 6]; K];
    let mut scale = [X4::zero(); K];
    let mut w = [[[X4::zero(); 6]; 6]; K];
    for k in 0..K {
        for row in &a[k][..m[k]] {
            for x in &row[..m[k]] {
                // Not finite: refused (`max` would pass a NaN over).
                if x.to_array().iter().any(|v| !v.is_finite()) {
                    return None;
                }
                scale[k] = scale[k].max(x.abs());
            }
        }
        // A zero matrix has zero eigenvalues: scaled by 1/MIN_POSITIVE, not 1/0.
        scale[k] = scale[k].max(X4::splat(f64::MIN_POSITIVE));
        let inv = X4::splat(1.0) / scale[k];
        for i in 0..m[k] {
            for j in 0..m[k] {
                w[k][i][j] = a[k][i][j] * inv;
            }
        }
    }
    let rounds = m.map(round_robin);
    let tol = X4::splat((f64::EPSILON / 4.0) * (f64::EPSILON / 4.0));
    let (one, tiny) = (X4::splat(1.0), X4::splat(f64::MIN_POSITIVE));
    let mut done = [false; K];
    for _ in 0..MAX_SWEEPS {
        for k in 0..K {
            let (mut off, mut diag) = (X4::zero(), X4::zero());
            for p in 0..m[k] {
                diag = w[k][p][p].mul_add(w[k][p][p], diag);
                for q in p + 1..m[k] {
                    off = w[k][p][q].mul_add(w[k][p][q], off);
                }
            }
            done[k] = m[k] < 2
                || off.to_array() == [0.0; 4]
                || !tol.mul_add(diag, -off).any_not_positive();
        }
        if done.iter().all(|&d| d) {
            break;
        }
        let top = rounds.iter().map(|r| r.1).max().unwrap_or(0);
        for round in 0..top {
            // The angles of every pair of the round, every matrix, from the round's start.
            let mut rot = [[(X4::zero(), X4::zero()); 3]; K];
            for k in 0..K {
                if done[k] || round >= rounds[k].1 {
                    continue;
                }
                for (i, &(p, q)) in rounds[k].0[round].iter().enumerate() {
                    if q >= m[k] {
                        continue; // the odd size's idle index
                    }
                    // The rotation that zeroes w[p][q]: tan θ = t = N / D with
                    // N = 2 a_pq sgn(d), D = |d| + √(d² + 4 a_pq²), d = a_qq − a_pp
                    // (|t| ≤ 1; N = 0 when a_pq = 0, the tiny term keeps D off 0), so
                    // (c, s) = (D, N) / √(D² + N²): two square roots and one division
                    // (the divider is what a sweep waits on).
                    let (app, aqq, apq) = (w[k][p][p], w[k][q][q], w[k][p][q]);
                    let d = aqq - app;
                    let two = apq + apq;
                    let r = two.mul_add(two, d * d).sqrt();
                    let (num, den) = (two * one.copysign(d), d.abs() + r + tiny);
                    let inv = one / num.mul_add(num, den * den).sqrt();
                    rot[k][i] = (den * inv, num * inv);
                }
            }
            for k in 0..K {
                if done[k] || round >= rounds[k].1 {
                    continue;
                }
                let wk = &mut w[k];
                for (i, &(p, q)) in rounds[k].0[round].iter().enumerate() {
                    if q >= m[k] {
                        continue;
                    }
                    let (c, s) = rot[k][i];
                    // a_pp' = c² a_pp − 2cs a_pq + s² a_qq, a_qq' = s² a_pp + 2cs a_pq
                    // + c² a_qq.
                    let (app, aqq, apq) = (wk[p][p], wk[q][q], wk[p][q]);
                    let (cc, ss, cs2) = (c * c, s * s, (c + c) * s);
                    wk[p][p] = ss.mul_add(aqq, cc.mul_add(app, -(cs2 * apq)));
                    wk[q][q] = cc.mul_add(aqq, ss.mul_add(app, cs2 * apq));
                    wk[p][q] = X4::zero();
                    wk[q][p] = X4::zero();
                    for j in 0..m[k] {
                        if j == p || j == q {
                            continue;
                        }
                        let (g, h) = (wk[j][p], wk[j][q]);
                        let jp = c.mul_add(g, -(s * h));
                        let jq = s.mul_add(g, c * h);
                        wk[j][p] = jp;
                        wk[p][j] = jp;
                        wk[j][q] = jq;
                        wk[q][j] = jq;
                    }
                }
            }
        }
    }
    if !done.iter().all(|&d| d) {
        return None;
    }
    for k in 0..K {
        let v = &mut vals[k];
        for (i, x) in v.iter_mut().enumerate().take(m[k]) {
            *x = w[k][i][i];
        }
        // Largest first: a bubble network of compare-exchanges, every lane at once.
        for i in 0..m[k] {
            for j in 0..m[k] - 1 - i {
                let (x, y) = (v[j], v[j + 1]);
                v[j] = x.max(y);
                v[j + 1] = x.min(y);
            }
        }
        for x in &mut v[..m[k]] {
            *x = *x * scale[k];
        }
    }
    Some(vals)
}

/// The round-robin schedule of the pairs of `m` ≤ 6 indices (the circle method, `m`
/// rounded up to even): up to five rounds of three disjoint pairs `(p, q)`, `p < q`, a
/// pair with `q = m` idle for odd `m`; and the number of rounds.
#[inline(always)]
fn round_robin(m: usize) -> ([[(usize, usize); 3]; 5], usize) {
    let n = m + m % 2;
    let mut out = [[(0, 0); 3]; 5];
    if n < 2 {
        return (out, 0);
    }
    // Index 0 fixed, the others turning: round r pairs 0 with 1 + r and, for i ≥ 1,
    // the indices i steps either side of it.
    let ring = |i: usize, r: usize| 1 + (r + i) % (n - 1);
    for (r, round) in out.iter_mut().enumerate().take(n - 1) {
        let mut pairs = idle_pairs();
        pairs[0] = (0, ring(0, r));
        for i in 1..n / 2 {
            let (a, b) = (ring(i, r), ring(n - 1 - i, r));
            pairs[i] = (a.min(b), a.max(b));
        }
        *round = pairs;
    }
    (out, n - 1)
}

/// Three idle pairs (`q` past every size).
#[inline(always)]
fn idle_pairs() -> [(usize, usize); 3] {
    [(0, usize::MAX); 3]
}
