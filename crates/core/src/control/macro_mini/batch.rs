//! [`MacroMini::analyze_bounds`] and [`MacroMini::effective_masses`] over many
//! configurations, four at a time side by side (the batch driver of
//! [`crate::algorithms::batch`]; the lanes in `macro_mini/x4.rs`). A group near a
//! singular bound (a pivot of either `A`, the reciprocal condition of either `Λ⁻¹`) is
//! analyzed row by row, so a row is decided singular exactly as the single call decides
//! it; the rows left over by four are single calls too.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::x4::{analyze4, Group4, Setup};
use super::{MacroMini, MacroMiniBounds};
use crate::algorithms::batch::{by_fours_with, rows, BatchData};
use crate::control::decomposition::check_regularization;
use crate::control::op_space::batch::OnSingular;
use crate::control::op_space::{moving_mass, pushed_mass, scaled_direction};
use crate::control::regularization::{Regularization, DEFAULT_RCOND_MIN};
use crate::error::{Error, Result};
use crate::math::dense::sym_eigenvalues_lanes;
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
    /// says why that is Eq. 7's), the eigenvalues of the four rows' twelve matrices in
    /// one call. A row agrees with the single call to rounding magnified by the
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
        let (delta2, rcond_min) = match self.core.whole.regularization() {
            Regularization::Damped { delta } => (delta * delta, DEFAULT_RCOND_MIN),
            Regularization::None { rcond_min } => (0.0, rcond_min),
            // Refused above (Theorem 1 compares exact eigenvalues).
            _ => unreachable!("a truncated or selective regularization was refused"),
        };
        // The tasks for the lanes, read while the single rows work in `self`.
        let (whole_task, mini_task) = (
            self.core.whole.task().clone(),
            self.core.mini_os.task().clone(),
        );
        by_fours_with(
            self,
            batch,
            out,
            (count, width),
            |r| model.check_q(row(r)).is_err(),
            |mm, data, r, dst| match mm.analyze_bounds(model, data, row(r)) {
                Ok(b) => {
                    write_bounds(dst, &b, 0.0);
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
                let Some(g) = crate::math::simd::wide(
                    #[inline(always)]
                    || analyze4(&setup, (poses, composite, solve), mini, qs4),
                ) else {
                    return false; // a refused or near-singular lane: the rows one by one
                };
                finish(&g, m, mm.core.n_macro, directions, outs);
                true
            },
        )
    }
}

/// Row `dst`'s entries of `b` (all but the effective masses), `singular` its flag.
fn write_bounds(dst: &mut [f64], b: &MacroMiniBounds, singular: f64) {
    let m = b.m;
    dst[..m].copy_from_slice(&b.ratios[..m]);
    dst[m..2 * m].copy_from_slice(&b.lower_bounds[..m]);
    dst[2 * m..3 * m].copy_from_slice(&b.eig_o[..m]);
    dst[3 * m..4 * m].copy_from_slice(&b.eig_m[..m]);
    dst[4 * m] = b.eq5_residual;
    dst[4 * m + 1] = b.lambda_bar_c_norm;
    dst[4 * m + 2] = b.a22_residual;
    dst[4 * m + 3] = singular;
}

/// Lane `l` of a 6 × 6 array of lanes, as a matrix.
fn lane6(x: &[[crate::math::simd::x4::X4; 6]; 6], l: usize) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| x[i][j].to_array()[l])
}

/// The four rows of `g` into `outs`: the eigenvalues of the twelve matrices in one
/// call, then what [`crate::control::decomposition`] computes from them, and the
/// effective masses, with the single call's expressions.
fn finish(
    g: &Group4,
    m: usize,
    n_macro: usize,
    directions: &[Vector3<f64>],
    outs: [&mut [f64]; 4],
) {
    let lanes = |x: &[[crate::math::simd::x4::X4; 6]; 6]| [0, 1, 2, 3].map(|l| lane6(x, l));
    let (lo, loi, lm, lmi) = (
        lanes(&g.lambda_o),
        lanes(&g.lambda_o_inv),
        lanes(&g.lambda_m),
        lanes(&g.lambda_m_inv),
    );
    let small_norm = n_macro < m;
    let c = if small_norm {
        lanes(&g.gram)
    } else {
        lanes(&g.lambda_bar_c)
    };
    let nc = if small_norm { n_macro } else { m };
    let vals = sym_eigenvalues_lanes([
        (&lo[0], m),
        (&lm[0], m),
        (&c[0], nc),
        (&lo[1], m),
        (&lm[1], m),
        (&c[1], nc),
        (&lo[2], m),
        (&lm[2], m),
        (&c[2], nc),
        (&lo[3], m),
        (&lm[3], m),
        (&c[3], nc),
    ]);
    let a22 = g.a22_residual.to_array();
    for (l, dst) in outs.into_iter().enumerate() {
        let sm = Matrix3::from_fn(|i, j| g.sm[j][i].to_array()[l]);
        let bar_c = lane6(&g.lambda_bar_c, l);
        let (vo, vm, vc) = (&vals[3 * l], &vals[3 * l + 1], &vals[3 * l + 2]);
        // Eq. 5: ‖Λ_O⁻¹ − (Ω Λ_m⁻¹ Ωᵀ + Λ̄_C)‖ / ‖Λ_O⁻¹‖, Ω one S_M per three rows.
        let (mut err, mut big) = (0.0f64, 0.0f64);
        for a in 0..m / 3 {
            for b in 0..m / 3 {
                let x: Matrix3<f64> = lmi[l].fixed_view::<3, 3>(3 * a, 3 * b).into_owned();
                let r = sm * x * sm.transpose();
                for i in 0..3 {
                    for j in 0..3 {
                        let (ii, jj) = (3 * a + i, 3 * b + j);
                        let rhs = bar_c[(ii, jj)] + r[(i, j)];
                        err = err.max((loi[l][(ii, jj)] - rhs).abs());
                        big = big.max(loi[l][(ii, jj)].abs());
                    }
                }
            }
        }
        let norm = vc[0].max(0.0);
        let mut b = MacroMiniBounds {
            m,
            ratios: [0.0; 6],
            lower_bounds: [0.0; 6],
            eig_o: *vo,
            eig_m: *vm,
            lambda_bar_c_norm: norm,
            eq5_residual: err / big,
            a22_residual: a22[l],
        };
        for k in 0..m {
            b.ratios[k] = vo[k] / vm[k];
            b.lower_bounds[k] = 1.0 / (1.0 + norm * vm[k]);
        }
        write_bounds(dst, &b, 0.0);
        for (d, u) in directions.iter().enumerate() {
            // As `MacroMini::effective_masses`: the whole's along u, the mini's along
            // S_Mᵀ u, each direction scaled by its largest entry (checked nonzero and
            // finite by the caller; S_Mᵀ u of a nonzero u is nonzero).
            let ul: Vector3<f64> = sm.transpose() * u;
            let pad = |x: &Vector3<f64>| {
                let mut p = [0.0; 6];
                p[..3].copy_from_slice(x.as_slice());
                p
            };
            let (dw, dl) = (pad(u), pad(&ul));
            let scaled = |x: &[f64; 6]| scaled_direction(&x[..m], m).unwrap_or([f64::NAN; 6]);
            let (uw, um) = (scaled(&dw), scaled(&dl));
            let e = [
                moving_mass(&lo[l], &uw[..m]),
                pushed_mass(&loi[l], &uw[..m]),
                moving_mass(&lm[l], &um[..m]),
                pushed_mass(&lmi[l], &um[..m]),
            ];
            dst[4 * m + 4 + 4 * d..4 * m + 8 + 4 * d].copy_from_slice(&e);
        }
    }
}
