//! `Λ` of one task over many configurations, four at a time side by side (the batch
//! driver of [`crate::algorithms::batch`]): the kinematics, `A`, its factor, `Λ⁻¹` and
//! the exact or damped inverse in lanes (`op_space/x4.rs`). A group near a singular bound
//! (a pivot of `A`, the reciprocal condition of `Λ⁻¹`) and every row of the truncated
//! and selective regularizations are single calls, so a row is decided singular exactly
//! as [`OpSpace::compute_lambda`] decides it.

use super::OpSpace;
use crate::algorithms::batch::{by_fours, rows, BatchData};
use crate::algorithms::cholesky::x4::factorize4;
use crate::algorithms::crba::x4::composite4;
use crate::algorithms::kinematics::x4::forward4;
use crate::error::{Error, Result};
use crate::math::simd::x4::{scatter, X4};
use crate::model::Model;

/// What a batch does with a row whose task is singular (a `Λ⁻¹` the regularization
/// refuses, or a singular `A`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnSingular {
    /// The batch stops with the row's [`Error::Singular`] in [`Error::InRow`] (every
    /// row before it written).
    #[default]
    Raise,
    /// The row is filled with NaN and the batch goes on.
    Nan,
}

/// `Λ` of the task of `os`, with its regularization, for every row of `qs` (N rows of
/// nq) into `out` (N rows of m × m, row-major, every number written): the batch of
/// [`OpSpace::compute_lambda`], each row agreeing with the single call to rounding
/// magnified by the conditions of `Λ⁻¹` and `A` (tested to `κ_Λ (1e-13 + ε κ_A)` of
/// the largest entry; the truncated and selective regularizations, and the rows near a
/// singular bound, are the single call's bit for bit). `os` is the workspace of the rows
/// computed singly;
/// after the call its results are those of no particular row. No dynamic memory
/// allocation.
///
/// Errors: a `batch` or `os` of another model, or a regularization out of range
/// (`Error::InvalidState`), `qs` not a whole number of rows (`Error::InvalidState`),
/// `out` of another length (`Error::Dimension`), a row the single call refuses
/// ([`Error::InRow`]; every row before it written), a singular row's
/// [`Error::Singular`] unless `on_singular` is [`OnSingular::Nan`]. A model without
/// joints has nothing to compute: `Ok`, nothing written.
///
/// ```
/// use opspace_core::control::{OpSpace, Regularization, Task};
/// use opspace_core::{task_inertia_batch, BatchData, Model, OnSingular};
/// let model = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5.urdf"))?;
/// let tool = model.op_point("tool0", [0.0; 3])?;
/// let mut os = OpSpace::new(&model, Task::pose(tool))?
///     .with_regularization(Regularization::Damped { delta: 1e-3 }); // checked by the call
/// let mut batch = BatchData::new(&model); // once per model (and per thread)
/// let rows = 8;
/// let qs: Vec<f64> = (0..rows * model.nq()).map(|i| (i as f64 * 0.7).sin()).collect();
/// let m = os.dim(); // 6
/// let mut lambdas = vec![0.0; rows * m * m]; // row r: Λ of row r, row-major
/// task_inertia_batch(&model, &mut batch, &mut os, &qs, OnSingular::Nan, &mut lambdas)?;
/// assert!(lambdas.iter().all(|x| x.is_finite())); // damped: no singular row
/// # Ok::<(), opspace_core::Error>(())
/// ```
pub fn task_inertia_batch(
    model: &Model,
    batch: &mut BatchData,
    os: &mut OpSpace,
    qs: &[f64],
    on_singular: OnSingular,
    out: &mut [f64],
) -> Result<()> {
    os.check(model, &batch.data)?;
    let (nq, m) = (model.nq(), os.dim());
    if nq == 0 {
        return Ok(()); // no joint: nothing moves the point
    }
    let count = rows("qs", qs, nq, "nq")?;
    if out.len() != count * m * m {
        return Err(Error::Dimension {
            argument: "out",
            expected: format!("{count}×{m}×{m} = {}", count * m * m),
            actual: out.len().to_string(),
        });
    }
    let nan = on_singular == OnSingular::Nan;
    let row = |r: usize| &qs[r * nq..(r + 1) * nq];
    // The exact and the damped inverse have lanes; the truncated and the selective ones
    // take single calls, every row the single call's.
    let settings = super::x4::invert4_settings(os.regularization);
    // The lanes read the task alone; the single calls work in `os`.
    let task = os.task().clone();
    by_fours(
        batch,
        out,
        (count, m * m),
        |rows| !model.q_rows_valid(&qs[rows.start * nq..rows.end * nq]),
        // `Λ` into `dst`, row-major; a refused one as `on_singular` says.
        |data, r, dst| match os.compute_lambda(model, data, row(r)) {
            Ok(()) => {
                let lambda = os.lambda();
                for i in 0..m {
                    for j in 0..m {
                        dst[i * m + j] = lambda[(i, j)];
                    }
                }
                Ok(())
            }
            Err(Error::Singular { .. }) if nan => {
                dst.fill(f64::NAN);
                Ok(())
            }
            Err(e) => Err(e),
        },
        |batch, r0, outs| {
            let Some((d2, rcond_min)) = settings else {
                return false;
            };
            let BatchData {
                poses,
                composite,
                solve,
                ..
            } = batch;
            let qs4 = [row(r0), row(r0 + 1), row(r0 + 2), row(r0 + 3)];
            let task = &task;
            // One vector region: the lanes of `Λ⁻¹` and `Λ` stay in it, not returned by
            // value from one region to the next.
            crate::math::simd::wide(
                #[inline(always)]
                || {
                    forward4(model, poses, qs4);
                    composite4(model, poses, composite);
                    let l = composite.lanes();
                    if !factorize4(model, l, solve) {
                        return false; // a refused pivot: the rows one by one name it
                    }
                    let li = super::x4::lambda_inv4(model, poses, l, solve, task);
                    // The exact and the damped inverse in lanes, a group they leave by
                    // single calls (every decision near the singular bound the single
                    // call's).
                    let Some(lambda) = super::x4::invert4(&li, m, d2, rcond_min) else {
                        return false;
                    };
                    // Row-major, then into the four rows by 4 × 4 transposes.
                    let mut entries = [X4::zero(); 36];
                    for i in 0..m {
                        entries[i * m..(i + 1) * m].copy_from_slice(&lambda[i][..m]);
                    }
                    scatter(&entries[..m * m], outs);
                    true
                },
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::cholesky::structural_singularity;
    use crate::algorithms::data::Data;
    use crate::algorithms::jacobian::OpPoint;
    use crate::control::regularization::Regularization;
    use crate::control::task::Task;

    /// `Λ` of every row of `flat` through the batch, with a workspace of its own and a
    /// copy of `os`.
    fn lambdas(model: &Model, os: &OpSpace, flat: &[f64], on: OnSingular) -> Result<Vec<f64>> {
        let m = os.dim();
        let mut out = vec![0.0; flat.len() / model.nq() * m * m];
        let (mut batch, mut os) = (BatchData::new(model), os.clone());
        task_inertia_batch(model, &mut batch, &mut os, flat, on, &mut out).map(|()| out)
    }

    /// The rows of `qs` through the batch and one by one through
    /// [`OpSpace::compute_lambda`]: the same rows singular (NaN), the others within
    /// `κ_Λ (1e-13 + ε κ_A)` of the largest entry of `Λ`, `κ_Λ` the condition of `Λ⁻¹`
    /// and `κ_A` of `A` (the solves magnify the rounding that tells the lanes from the
    /// single call by both; most rows have κ_A below 1e3, where the bound is about
    /// 1e-13 κ_Λ). Returns the number of regular rows and the worst error in units of
    /// `κ_Λ`.
    fn check_rows(name: &str, model: &Model, os: &OpSpace, qs: &[Vec<f64>]) -> (usize, f64) {
        let m = os.dim();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let out = lambdas(model, os, &flat, OnSingular::Nan).unwrap();
        let (mut single, mut data) = (os.clone(), Data::new(model));
        let (mut regular, mut worst) = (0, 0.0f64);
        for (r, q) in qs.iter().enumerate() {
            let got = &out[r * m * m..(r + 1) * m * m];
            match single.compute_lambda(model, &mut data, q) {
                Err(e @ Error::Singular { .. }) => {
                    assert!(got.iter().all(|x| x.is_nan()), "{name} row {r}: {got:?}");
                    // A regularized Λ is refused only for a singular A.
                    let exact = os.regularization() == Regularization::default();
                    assert!(
                        exact || e.to_string().contains("mass matrix"),
                        "{name}: {e}"
                    );
                }
                Err(e) => panic!("{name} row {r}: {e}"),
                Ok(()) => {
                    regular += 1;
                    let want = single.lambda();
                    let ev = data.mass_matrix().clone().symmetric_eigenvalues();
                    let kappa_a = ev.max() / ev.min();
                    let kappa = single.condition_number().max(1.0);
                    let bound = kappa * (1e-13 + f64::EPSILON * kappa_a) * want.amax();
                    for i in 0..m {
                        for j in 0..m {
                            let (x, y) = (got[i * m + j], want[(i, j)]);
                            let e = (x - y).abs();
                            let eigen = matches!(
                                os.regularization(),
                                Regularization::Truncated { .. } | Regularization::Selective { .. }
                            );
                            assert!(
                                x == y || (!eigen && e <= bound),
                                "{name} row {r} ({i}, {j}): {x} against {y} (κ_Λ {kappa:.1e}, κ_A {kappa_a:.1e})"
                            );
                            if x != y {
                                worst = worst.max(e / (kappa * want.amax()));
                            }
                        }
                    }
                }
            }
        }
        (regular, worst)
    }

    /// Every robot the vector kernels are tested on (fixed, floating, planar, spherical,
    /// continuous joints), a frame deep in the tree and the last one, pose and position
    /// tasks with an offset, all three regularizations: the batch of 4·k + 3 rows is the
    /// single call, and most rows are regular.
    #[test]
    fn task_inertia_batch_is_the_single_call() {
        let mut worst = 0.0f64;
        for (name, model, mut qs) in crate::testing::vector_kernel_states() {
            qs.truncate(19);
            let frames = model.frames().len();
            for f in [frames / 2, frames - 1] {
                let point = OpPoint {
                    frame: f,
                    offset: nalgebra::Vector3::new(0.03, -0.02, 0.05),
                };
                for task in [Task::position(point), Task::pose(point)] {
                    for reg in [
                        Regularization::default(),
                        Regularization::Damped { delta: 0.05 },
                        Regularization::Truncated { rel_tol: 1e-4 },
                    ] {
                        let os = OpSpace::new(&model, task.clone())
                            .unwrap()
                            .with_regularization(reg);
                        let (regular, w) = check_rows(&name, &model, &os, &qs);
                        if w > 1e-13 {
                            eprintln!("{name} frame {f} m {} {reg:?}: {w:.1e}", task.dim());
                        }
                        worst = worst.max(w);
                        // Damped, Λ exists wherever A is regular.
                        let regular_a = structural_singularity(&model).is_none();
                        if regular_a && matches!(reg, Regularization::Damped { .. }) {
                            assert!(2 * regular >= qs.len(), "{name} frame {f}: {regular}");
                        }
                    }
                }
            }
        }
        eprintln!("task_inertia_batch: worst difference {worst:.1e} κ_Λ of the largest entry");
    }

    /// Bad input: a bad row is named with every row before it written, in a group of
    /// four and among the rows left over; a singular row stops the batch (named) or is
    /// NaN; wrong lengths and another model's workspaces are refused.
    #[test]
    fn task_inertia_batch_names_the_bad_row() {
        let (_, model) = crate::testing::bundled_robots()
            .into_iter()
            .find(|(name, _)| name == "panda")
            .unwrap();
        let nq = model.nq();
        let point = OpPoint::frame_origin(model.frames().len() - 1);
        let mut os = OpSpace::new(&model, Task::position(point)).unwrap();
        let mut batch = BatchData::new(&model);
        let qs: Vec<f64> = (0..6).flat_map(|_| model.mid_range()).collect();
        let mut out = vec![0.0; 6 * 9];
        for bad in [2, 5] {
            let mut q = qs.clone();
            q[bad * nq + 1] = f64::NAN;
            out.fill(f64::NAN);
            let e = task_inertia_batch(&model, &mut batch, &mut os, &q, OnSingular::Nan, &mut out)
                .unwrap_err();
            assert!(matches!(e, Error::InRow { row, .. } if row == bad), "{e}");
            assert!(out[..bad * 9].iter().all(|x| x.is_finite()), "row {bad}");
            assert!(out[bad * 9..].iter().all(|x| x.is_nan()), "row {bad}");
        }
        // A pose task at the Panda's singular zero configuration (wrist axes aligned) in
        // row 1: named, or NaN with the rows about it computed.
        let mut pose = OpSpace::new(&model, Task::pose(point)).unwrap();
        let mut q = qs.clone();
        q[nq..2 * nq].fill(0.0);
        let mut out = vec![f64::NAN; 6 * 36];
        let e = task_inertia_batch(
            &model,
            &mut batch,
            &mut pose,
            &q,
            OnSingular::Raise,
            &mut out,
        )
        .unwrap_err();
        assert!(
            matches!(&e, Error::InRow { row: 1, source } if matches!(**source, Error::Singular { .. })),
            "{e}"
        );
        assert!(out[..36].iter().all(|x| x.is_finite()));
        task_inertia_batch(&model, &mut batch, &mut pose, &q, OnSingular::Nan, &mut out).unwrap();
        assert!(out[36..72].iter().all(|x| x.is_nan()));
        assert!(out[..36].iter().chain(&out[72..]).all(|x| x.is_finite()));
        // A point on the fixed root: nothing moves it, every row singular.
        let root = OpSpace::new(&model, Task::position(OpPoint::frame_origin(0))).unwrap();
        assert!(model.frames()[0].body.is_none());
        let mut root = root;
        let mut out = vec![0.0; 6 * 9];
        task_inertia_batch(
            &model,
            &mut batch,
            &mut root,
            &qs,
            OnSingular::Nan,
            &mut out,
        )
        .unwrap();
        assert!(out.iter().all(|x| x.is_nan()));
        // Lengths and workspaces.
        let e = task_inertia_batch(
            &model,
            &mut batch,
            &mut os,
            &qs[1..],
            OnSingular::Nan,
            &mut out,
        )
        .unwrap_err();
        assert!(e.to_string().contains("whole number of rows"), "{e}");
        let e = task_inertia_batch(
            &model,
            &mut batch,
            &mut os,
            &qs,
            OnSingular::Nan,
            &mut out[1..],
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::Dimension {
                    argument: "out",
                    ..
                }
            ),
            "{e}"
        );
        let (_, other) = crate::testing::bundled_robots().swap_remove(0);
        let e = task_inertia_batch(
            &model,
            &mut BatchData::new(&other),
            &mut os,
            &qs,
            OnSingular::Nan,
            &mut out,
        )
        .unwrap_err();
        assert!(matches!(e, Error::InvalidState { .. }), "{e}");
        let mut foreign = OpSpace::new(&other, Task::position(OpPoint::frame_origin(1))).unwrap();
        let e = task_inertia_batch(
            &model,
            &mut batch,
            &mut foreign,
            &qs,
            OnSingular::Nan,
            &mut out,
        )
        .unwrap_err();
        assert!(matches!(e, Error::InvalidState { .. }), "{e}");
    }

    /// Rows approaching the Panda's singular zero configuration along a line, across the
    /// bound where `Λ⁻¹`'s reciprocal condition passes 1e-12: every row decided singular
    /// or regular as the single call decides it, in both modes (before, rounding near
    /// the bound decided about one row in a hundred the other way, and the two modes
    /// disagreed). A damped δ so small that δ² is lost gives no infinite Λ.
    #[test]
    fn task_inertia_batch_decides_the_singular_bound_as_the_single_call() {
        let (_, model) = crate::testing::bundled_robots()
            .into_iter()
            .find(|(name, _)| name == "panda")
            .unwrap();
        let point = OpPoint::frame_origin(model.frame_id("panda_hand_tcp").unwrap());
        let q0: Vec<f64> = [0.7, 0.05, 1.3, -1.9, -0.4, -1.2, 1.5, 0.02, -0.6]
            .iter()
            .map(|x| x * 1e-6)
            .collect();
        let rows = 203;
        let mut qs: Vec<Vec<f64>> = (0..rows - 1)
            .map(|r| {
                let t = 10f64.powf(-2.0 + 2.5 * r as f64 / rows as f64);
                q0.iter().map(|x| x * t).collect()
            })
            .collect();
        qs.push(vec![0.0; model.nq()]); // the singular configuration itself, last
        qs.swap(0, rows - 1); // ... and first, in a group of four
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let mut data = Data::new(&model);
        for reg in [
            Regularization::default(),
            Regularization::Damped { delta: 1e-160 },
        ] {
            let os = OpSpace::new(&model, Task::pose(point))
                .unwrap()
                .with_regularization(reg);
            let mut single = os.clone();
            let regular: Vec<bool> = qs
                .iter()
                .map(|q| single.compute_lambda(&model, &mut data, q).is_ok())
                .collect();
            // Both kinds of rows, and for the exact inverse, the bound crossed on the line.
            assert!(regular.iter().any(|&r| r) && !regular[0], "{reg:?}");
            if reg == Regularization::default() {
                assert!(regular[1..].iter().any(|&r| !r), "{reg:?}");
            }
            let out = lambdas(&model, &os, &flat, OnSingular::Nan).unwrap();
            for (r, &ok) in regular.iter().enumerate() {
                let row = &out[36 * r..36 * (r + 1)];
                assert_eq!(row.iter().all(|x| x.is_finite()), ok, "{reg:?} row {r}");
                assert!(ok || row.iter().all(|x| x.is_nan()), "{reg:?} row {r}");
            }
            let first = regular.iter().position(|&ok| !ok).unwrap();
            let e = lambdas(&model, &os, &flat, OnSingular::Raise).unwrap_err();
            assert!(
                matches!(e, Error::InRow { row, .. } if row == first),
                "{reg:?}: {e}"
            );
        }
    }
}
