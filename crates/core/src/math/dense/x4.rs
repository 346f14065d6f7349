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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dense::sym_eigenvalues_lanes;
    use nalgebra::Matrix6;

    /// Four symmetric matrices of size m from `f(lane, i, j)` (i ≥ j), as lanes and as
    /// matrices.
    fn lanes_of(
        m: usize,
        f: impl Fn(usize, usize, usize) -> f64,
    ) -> ([[X4; 6]; 6], [Matrix6<f64>; 4]) {
        let mats: [Matrix6<f64>; 4] = std::array::from_fn(|l| {
            Matrix6::from_fn(|i, j| {
                if i < m && j < m {
                    f(l, i.max(j), i.min(j))
                } else {
                    0.0
                }
            })
        });
        let x = std::array::from_fn(|i| {
            std::array::from_fn(|j| X4::from_array(std::array::from_fn(|l| mats[l][(i, j)])))
        });
        (x, mats)
    }

    /// Against the scalar tridiagonal QL on every size, random, graded (eigenvalues
    /// from 1 to 1e-12), repeated, diagonal, zero and huge or tiny matrices: every
    /// eigenvalue within 1e-14 of the largest; NaN and infinite entries refused.
    #[test]
    fn jacobi_lanes_are_the_scalar_eigenvalues() {
        if !crate::math::simd::available() {
            return;
        }
        let mut seed = 7u64;
        let mut rand = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut cases: Vec<(usize, Vec<f64>)> = Vec::new();
        for m in 0..=6 {
            for kind in 0..6 {
                let mut entries = vec![0.0; 4 * 36];
                for l in 0..4 {
                    // A random orthogonal-ish mix of a chosen spectrum: B Bᵀ for random B,
                    // scaled rows for the graded case.
                    let b: Vec<f64> = (0..36).map(|_| rand()).collect();
                    for i in 0..m {
                        for j in 0..=i {
                            let mut s = 0.0;
                            for k in 0..m {
                                let g = match kind {
                                    1 => 10f64.powi(-2 * k as i32), // graded
                                    _ => 1.0,
                                };
                                s += b[i * 6 + k] * b[j * 6 + k] * g;
                            }
                            entries[l * 36 + i * 6 + j] = match kind {
                                2 => {
                                    if i == j {
                                        2.0
                                    } else {
                                        0.0
                                    }
                                } // repeated
                                3 => {
                                    if i == j {
                                        rand()
                                    } else {
                                        0.0
                                    }
                                } // diagonal
                                4 => 0.0,
                                5 => s * if l % 2 == 0 { 1e290 } else { 1e-290 },
                                _ => s,
                            };
                        }
                    }
                }
                cases.push((m, entries));
            }
        }
        for (m, e) in cases {
            let (x, mats) = lanes_of(m, |l, i, j| e[l * 36 + i * 6 + j]);
            let got = crate::math::simd::wide(
                #[inline(always)]
                || sym_eigenvalues4([&x], [m]),
            )
            .expect("converged")[0];
            for (l, a) in mats.iter().enumerate() {
                let want = sym_eigenvalues_lanes([(a, m)])[0];
                let scale = want.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                for k in 0..6 {
                    let g = got[k].to_array()[l];
                    assert!(
                        (g - want[k]).abs() <= 1e-14 * scale,
                        "m {m} lane {l} eigenvalue {k}: {g:e} against {:e}",
                        want[k]
                    );
                }
            }
        }
        for bad in [f64::NAN, f64::INFINITY] {
            let (x, _) = lanes_of(
                3,
                |l, i, j| if l == 2 && i == 1 && j == 0 { bad } else { 1.0 },
            );
            let got = crate::math::simd::wide(
                #[inline(always)]
                || sym_eigenvalues4([&x], [3]),
            );
            assert!(got.is_none(), "{bad}");
        }
    }
}
