//! [`MacroMini::analyze_bounds`] and [`MacroMini::effective_masses`] over many
//! configurations, four at a time side by side (the batch driver of
//! [`crate::algorithms::batch`]; the lanes in `macro_mini/x4.rs`). A group near a
//! singular bound (a pivot of either `A`, the reciprocal condition of either `Λ⁻¹`) is
//! analyzed row by row, so a row is decided singular exactly as the single call decides
//! it; the rows left over by four are single calls too.

use nalgebra::Vector3;

use super::x4::{analyze4, Group4, Setup};
use super::{MacroMini, MacroMiniBounds};
use crate::algorithms::batch::{by_fours_with, rows, BatchData};
use crate::control::decomposition::check_regularization;
use crate::control::op_space::batch::OnSingular;
use crate::control::op_space::scaled_direction;
use crate::control::op_space::x4::invert4_settings;
use crate::error::{Error, Result};
use crate::math::dense::x4::sym_eigenvalues4;
use crate::math::simd::x4::{arr3, dot3, mat_mat, scatter, splat3, M3, X4};
use crate::model::Model;

impl MacroMini {
    /// The numbers in one row of [`MacroMini::analyze_batch`]'s output with `directions`
    /// directions: `4 m + 4 + 4 D`.
    pub fn batch_width(&self, directions: usize) -> usize {
        4 * self.dim() + 4 + 4 * directions
    }

    /// Theorem 1, Eq. 3 and Eq. 5 ([`MacroMini::analyze_bounds`]) and the effective
    /// masses along each of `directions` ([`MacroMini::effective_masses`]) for every row
    /// of `qs` (N rows of nq) into `out` (N rows of [`MacroMini::batch_width`] numbers,
    /// every number written). Row `r` of `out`, with m the task dimension and D the
    /// number of directions:
    ///
    /// | entries | |
    /// |---|---|
    /// | `0..m` | `λ_k(Λ_O) / λ_k(Λ_m(O))`, largest eigenvalue first |
    /// | `m..2m` | Theorem 1's lower bounds |
    /// | `2m..3m`, `3m..4m` | `λ_k(Λ_O)`, `λ_k(Λ_m(O))` |
    /// | `4m`, `4m + 1`, `4m + 2` | Eq. 5's residual, `‖Λ̄_C‖`, Eq. 3's residual |
    /// | `4m + 3` | 1 for a singular row (`OnSingular::Nan`: every other entry NaN), else 0 |
    /// | `4m + 4 + 4d ..` | along direction d: whole moving, whole pushed, mini moving, mini pushed |
    ///
    /// Four rows are computed side by side: the kinematics, `A`, its factor, `Λ_O`
    /// and `Λ_m` in lanes, `Λ̄_C` as the macro rows' share of `Λ_O⁻¹` (`macro_mini/x4.rs`
    /// says why that is Eq. 7's), the eigenvalues by Jacobi rotations in lanes
    /// (`math/dense/x4.rs`; the single call's are a tridiagonal QL). A row agrees with the single call to rounding magnified by the
    /// conditions of `A` and of the two `Λ`s (tested in this module), not bit for bit; a
    /// group near a singular bound and the last N mod 4 rows are single calls. After
    /// the call [`MacroMini::last`] is `None` and the state of no particular row
    /// remains. No dynamic memory allocation.
    ///
    /// Errors: a `batch` of another model than this analysis was made for
    /// (`Error::InvalidState`), `qs` not a whole number of rows (`Error::InvalidState`),
    /// a zero or non-finite direction (`Error::Dimension` naming it), `out` of another
    /// length (`Error::Dimension`), a row the single call refuses ([`Error::InRow`];
    /// every row before it written), a singular row's [`Error::Singular`] unless
    /// `on_singular` is [`OnSingular::Nan`].
    ///
    /// ```
    /// use opspace_core::control::{MacroMini, Split, Task};
    /// use opspace_core::nalgebra::Vector3;
    /// use opspace_core::{BatchData, Model, OnSingular};
    /// let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/spatial_9dof.urdf"))?;
    /// let tool = model.op_point("tool", [0.0; 3])?;
    /// let mut mm = MacroMini::new(&model, Task::pose(tool), Split::Joint("mini_joint1".into()))?;
    /// let mut batch = BatchData::new(&model); // once per model (and per thread)
    /// let rows = 8;
    /// let qs: Vec<f64> = (0..rows * model.nq()).map(|i| 0.3 + (i as f64 * 0.7).sin()).collect();
    /// let x = [Vector3::x()];
    /// let width = mm.batch_width(x.len()); // 4·6 + 4 + 4
    /// let mut out = vec![0.0; rows * width];
    /// mm.analyze_batch(&model, &mut batch, &qs, &x, OnSingular::Nan, &mut out)?;
    /// for row in out.chunks(width) {
    ///     let (ratios, bounds) = (&row[..6], &row[6..12]);
    ///     assert!((0..6).all(|k| bounds[k] <= ratios[k] + 1e-9 && ratios[k] <= 1.0 + 1e-9));
    /// }
    /// # Ok::<(), opspace_core::Error>(())
    /// ```
    pub fn analyze_batch(
        &mut self,
        model: &Model,
        batch: &mut BatchData,
        qs: &[f64],
        directions: &[Vector3<f64>],
        on_singular: OnSingular,
        out: &mut [f64],
    ) -> Result<()> {
        self.base_rotation = None;
        self.full = false;
        self.core.whole.check(model, &batch.data)?;
        check_regularization(self.core.whole.regularization())?;
        let (nq, m, nd) = (model.nq(), self.dim(), directions.len());
        let count = rows("qs", qs, nq, "nq")?;
        for (d, u) in directions.iter().enumerate() {
            scaled_direction(u.as_slice(), 3).map_err(|e| Error::Dimension {
                argument: "directions",
                expected: "nonzero finite 3-vectors".into(),
                actual: format!("direction {d}: {e}"),
            })?;
        }
        let width = self.batch_width(nd);
        if out.len() != count * width {
            return Err(Error::Dimension {
                argument: "out",
                expected: format!("{count}×{width} = {}", count * width),
                actual: out.len().to_string(),
            });
        }
        let nan = on_singular == OnSingular::Nan;
        let row = |r: usize| &qs[r * nq..(r + 1) * nq];
        // None or damped (the others refused above: Theorem 1 compares exact eigenvalues).
        let (delta2, rcond_min) = invert4_settings(self.core.whole.regularization())
            .expect("a truncated or selective regularization was refused");
        // The tasks for the lanes, read while the single rows work in `self`.
        let (whole_task, mini_task) = (
            self.core.whole.task().clone(),
            self.core.mini_os.task().clone(),
        );
        let done = by_fours_with(
            self,
            batch,
            out,
            (count, width),
            |rows| !model.q_rows_valid(&qs[rows.start * nq..rows.end * nq]),
            |mm, data, r, dst| match mm.analyze_bounds(model, data, row(r)) {
                Ok(b) => {
                    write_bounds(dst, &b);
                    for (d, u) in directions.iter().enumerate() {
                        let e = mm.effective_masses(u)?;
                        dst[4 * m + 4 + 4 * d..4 * m + 8 + 4 * d].copy_from_slice(&e);
                    }
                    Ok(())
                }
                Err(Error::Singular { .. }) if nan => {
                    dst.fill(f64::NAN);
                    dst[4 * m + 3] = 1.0;
                    Ok(())
                }
                Err(e) => Err(e),
            },
            |mm, batch, r0, outs| {
                let setup = Setup {
                    model,
                    mini: &mm.core.mini,
                    whole_task: &whole_task,
                    mini_task: &mini_task,
                    n_macro: mm.core.n_macro,
                    base_frame: mm.core.base_frame,
                    q_range: mm.core.q_range.clone(),
                    delta2,
                    rcond_min,
                };
                let BatchData {
                    poses,
                    composite,
                    solve,
                    ..
                } = batch;
                let mini = &mut mm.mini_lanes;
                let qs4 = [row(r0), row(r0 + 1), row(r0 + 2), row(r0 + 3)];
                let [o0, o1, o2, o3] = outs;
                crate::math::simd::wide(
                    #[inline(always)]
                    || {
                        let Some(g) = analyze4(&setup, (poses, composite, solve), mini, qs4) else {
                            return false;
                        };
                        let (c, nc) = g.norm_problem(m);
                        let Some(eig) = sym_eigenvalues4([&g.lambda_o, &g.lambda_m, c], [m, m, nc])
                        else {
                            return false;
                        };
                        rows4(&g, &eig, m, directions, [o0, o1, o2, o3]);
                        true
                    },
                )
                // `false`: a refused or near-singular lane, the rows one by one.
            },
        );
        // The single rows' `analyze_bounds` set the state of their configuration.
        self.base_rotation = None;
        self.full = false;
        done
    }
}

/// Row `dst`'s entries of `b` (all but the effective masses), its singular flag 0.
fn write_bounds(dst: &mut [f64], b: &MacroMiniBounds) {
    let m = b.m;
    dst[..m].copy_from_slice(&b.ratios[..m]);
    dst[m..2 * m].copy_from_slice(&b.lower_bounds[..m]);
    dst[2 * m..3 * m].copy_from_slice(&b.eig_o[..m]);
    dst[3 * m..4 * m].copy_from_slice(&b.eig_m[..m]);
    dst[4 * m] = b.eq5_residual;
    dst[4 * m + 1] = b.lambda_bar_c_norm;
    dst[4 * m + 2] = b.a22_residual;
    dst[4 * m + 3] = 0.0;
}

/// The four rows of `g` into `outs`, with `eig` the eigenvalues of `Λ_O`, `Λ_m` and
/// `Λ̄_C` (or its Gram matrix): what [`crate::control::decomposition`] computes from
/// them, and the effective masses along `dirs`, with the single call's expressions
/// lane by lane. Runs inside the lanes' AVX2 function (no closure does lane arithmetic).
#[inline(always)]
fn rows4(g: &Group4, eig: &[[X4; 6]; 3], m: usize, dirs: &[Vector3<f64>], outs: [&mut [f64]; 4]) {
    let [eo, em, ec] = eig;
    let one = X4::splat(1.0);
    let mut fixed = [X4::zero(); 4 * 6 + 4];
    let norm = ec[0].max(X4::zero());
    for k in 0..m {
        fixed[k] = eo[k] / em[k];
        fixed[m + k] = one / norm.mul_add(em[k], one);
        fixed[2 * m + k] = eo[k];
        fixed[3 * m + k] = em[k];
    }
    // Eq. 5: ‖Λ_O⁻¹ − (Ω Λ_m⁻¹ Ωᵀ + Λ̄_C)‖ / ‖Λ_O⁻¹‖, Ω one S_M per three rows.
    let sm = &g.sm;
    let smt = transpose3(sm);
    let (mut err, mut big) = (X4::zero(), X4::zero());
    for a in 0..m / 3 {
        for b in 0..m / 3 {
            let x: M3 = arr3(
                #[inline(always)]
                |j| {
                    arr3(
                        #[inline(always)]
                        |i| g.lambda_m_inv[3 * a + i][3 * b + j],
                    )
                },
            );
            let r = mat_mat(&mat_mat(sm, &x), &smt);
            for i in 0..3 {
                for j in 0..3 {
                    let (ii, jj) = (3 * a + i, 3 * b + j);
                    let o = g.lambda_o_inv[ii][jj];
                    err = err.max((o - (g.lambda_bar_c[ii][jj] + r[j][i])).abs());
                    big = big.max(o.abs());
                }
            }
        }
    }
    fixed[4 * m] = err / big;
    fixed[4 * m + 1] = norm;
    fixed[4 * m + 2] = g.a22_residual;
    fixed[4 * m + 3] = X4::zero();
    let [o0, o1, o2, o3] = outs;
    scatter(
        &fixed[..4 * m + 4],
        [&mut *o0, &mut *o1, &mut *o2, &mut *o3],
    );
    for (d, u) in dirs.iter().enumerate() {
        // As `MacroMini::effective_masses`: the whole's along u, the mini's along
        // S_Mᵀ u, each scaled by its largest entry (u checked nonzero and finite by the
        // caller; S_Mᵀ u of a nonzero u is nonzero).
        let big = u[0].abs().max(u[1].abs()).max(u[2].abs());
        let mut uw = [X4::zero(); 6];
        for i in 0..3 {
            uw[i] = X4::splat(u[i] / big);
        }
        let uu = splat3(u);
        let ul = arr3(
            #[inline(always)]
            |i| dot3(&sm[i], &uu),
        );
        let lbig = ul[0].abs().max(ul[1].abs()).max(ul[2].abs());
        let mut um = [X4::zero(); 6];
        for i in 0..3 {
            um[i] = ul[i] / lbig;
        }
        let masses = [
            moving4(&g.lambda_o, &uw, m),
            pushed4(&g.lambda_o_inv, &uw, m),
            moving4(&g.lambda_m, &um, m),
            pushed4(&g.lambda_m_inv, &um, m),
        ];
        let at = 4 * m + 4 + 4 * d;
        scatter(
            &masses,
            [
                &mut o0[at..at + 4],
                &mut o1[at..at + 4],
                &mut o2[at..at + 4],
                &mut o3[at..at + 4],
            ],
        );
    }
}

/// `mᵀ`.
#[inline(always)]
fn transpose3(m: &M3) -> M3 {
    arr3(
        #[inline(always)]
        |j| {
            arr3(
                #[inline(always)]
                |i| m[i][j],
            )
        },
    )
}

/// `uᵀ a u` on the leading m × m block, as the single call's `quad`.
#[inline(always)]
fn quad4(a: &[[X4; 6]; 6], u: &[X4; 6], m: usize) -> X4 {
    let mut s = X4::zero();
    for i in 0..m {
        for j in 0..m {
            s += u[i] * a[i][j] * u[j];
        }
    }
    s
}

/// `uᵀu` on the first m entries.
#[inline(always)]
fn norm2(u: &[X4; 6], m: usize) -> X4 {
    let mut s = X4::zero();
    for x in &u[..m] {
        s += *x * *x;
    }
    s
}

/// `uᵀ Λ u / uᵀu` (`op_space::moving_mass`'s lanes).
#[inline(always)]
fn moving4(lambda: &[[X4; 6]; 6], u: &[X4; 6], m: usize) -> X4 {
    quad4(lambda, u, m) / norm2(u, m)
}

/// `uᵀu / uᵀ Λ⁻¹ u` (`op_space::pushed_mass`'s lanes).
#[inline(always)]
fn pushed4(lambda_inv: &[[X4; 6]; 6], u: &[X4; 6], m: usize) -> X4 {
    norm2(u, m) / quad4(lambda_inv, u, m)
}
