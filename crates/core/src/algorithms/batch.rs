//! Batches: one algorithm over many configurations, four at a time side by side
//! (structure of arrays: lane `l` of every number is configuration `l`'s,
//! `math/simd/x4.rs`), the rows left over by single calls.
//!
//! A single call is a chain of bodies, each waiting on its parent's pose: its cost is
//! latency. Four configurations are four independent chains in the lanes of one
//! register, so the batch runs at the CPU's throughput instead. The lanes compute the
//! scalar code's expressions with fused multiply-adds, so a batch row agrees with the
//! single call to rounding (≲ 1e-15 relative; tested to 1e-13 on every bundled robot
//! and on floating, planar, spherical and continuous-joint models), not bit for bit.
//! The lanes need AVX2 and FMA (`OPSPACE_SIMD=0` turns them off): without them every
//! row is a single call. Rows `4g..4g + 4` are one group and the last N mod 4 rows are
//! single calls, so a row's last bits may depend on its place in the batch.
//!
//! Inputs and outputs are row-major: row `r` of `qs` is `qs[r·nq..(r+1)·nq]`, row `r` of
//! the result the single call's result (`A` as nv × nv). Every row is checked as the
//! single call checks it, and a bad row is named: [`Error::InRow`].

use crate::algorithms::aba::aba;
use crate::algorithms::aba::x4::{aba4, Aba4};
use crate::algorithms::cholesky::x4::Solve4;
use crate::algorithms::crba::crba;
use crate::algorithms::crba::x4::{crba4, Composite4};
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::x4::jacobian4;
use crate::algorithms::jacobian::{check_point, frame_jacobian_into, OpPoint, ReferenceFrame};
use crate::algorithms::kinematics::x4::{forward4, Poses4};
use crate::algorithms::rnea::rnea;
use crate::algorithms::rnea::x4::{rnea4, Rnea4};
use crate::error::{within, Error, Result};
use crate::model::Model;
use std::ops::Range;

/// The workspace of the batch calls for one model: the single call's [`Data`] and the
/// lanes of four configurations. Made once; no batch call allocates.
#[derive(Debug, Clone)]
pub struct BatchData {
    pub(crate) data: Data,
    pub(crate) poses: Poses4,
    pub(crate) composite: Composite4,
    rnea: Rnea4,
    aba: Aba4,
    pub(crate) solve: Solve4,
}

impl BatchData {
    /// The workspace for `model` (dense `A`: at most [`crate::MAX_DENSE_DOF`] velocity
    /// coordinates, as [`Data`]).
    pub fn new(model: &Model) -> Self {
        Self {
            data: Data::new(model),
            poses: Poses4::new(model),
            composite: Composite4::new(model),
            rnea: Rnea4::new(model),
            aba: Aba4::new(model),
            solve: Solve4::new(model),
        }
    }
}

/// The number of rows of `values`, each `width` long.
pub(crate) fn rows(name: &str, values: &[f64], width: usize, what: &str) -> Result<usize> {
    if width == 0 {
        return Err(Error::InvalidState {
            what: format!("{name}: a batch needs a model with {what} ≥ 1"),
        });
    }
    if !values.len().is_multiple_of(width) {
        return Err(Error::InvalidState {
            what: format!(
                "{name} has {} numbers, not a whole number of rows of {width} ({what})",
                values.len()
            ),
        });
    }
    Ok(values.len() / width)
}

/// `A(q)` of every row of `qs` (N rows of nq) into `out` (N rows of nv × nv, every
/// number written): the batch of [`crate::crba()`]. No dynamic memory allocation.
///
/// Errors: a `batch` of another model (`Error::InvalidState`), `qs` not a whole number
/// of rows (`Error::InvalidState`), `out` of another length (`Error::Dimension`), or a
/// row the single call refuses ([`Error::InRow`], the first such row; every row before
/// it is written). A model without joints has nothing to compute: `Ok`, nothing written.
pub fn crba_batch(model: &Model, batch: &mut BatchData, qs: &[f64], out: &mut [f64]) -> Result<()> {
    batch.data.check(model)?;
    Data::check_dense(model)?;
    let (nq, n) = (model.nq(), model.nv());
    if nq == 0 {
        return Ok(()); // no joint: every row's A is empty
    }
    let count = rows("qs", qs, nq, "nq")?;
    if out.len() != count * n * n {
        return Err(Error::Dimension {
            argument: "out",
            expected: format!("{count}×{n}×{n} = {}", count * n * n),
            actual: out.len().to_string(),
        });
    }
    let row = |r: usize| &qs[r * nq..(r + 1) * nq];
    by_fours(
        batch,
        out,
        (count, n * n),
        |rows| !model.q_rows_valid(&qs[rows.start * nq..rows.end * nq]),
        |data, r, dst| {
            dst.copy_from_slice(crba(model, data, row(r))?.as_slice());
            Ok(())
        },
        |batch, r0, outs| {
            let BatchData {
                poses, composite, ..
            } = batch;
            let qs4 = [row(r0), row(r0 + 1), row(r0 + 2), row(r0 + 3)];
            crate::math::simd::wide(
                #[inline(always)]
                || {
                    forward4(model, poses, qs4);
                    crba4(model, poses, composite, outs);
                },
            );
            true
        },
    )
}

/// The 6 × nv Jacobian of `point` in `reference` of every row of `qs` (N rows of nq) into
/// `out` (N rows of 6 × nv, each column-major as [`crate::frame_jacobian`]'s `out`, every
/// number written): the batch of [`crate::frame_jacobian`]. No dynamic memory
/// allocation.
///
/// Errors: as [`crba_batch`], and an unknown frame or a bad offset (as the single call).
pub fn jacobian_batch(
    model: &Model,
    batch: &mut BatchData,
    qs: &[f64],
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut [f64],
) -> Result<()> {
    batch.data.check(model)?;
    check_point(model, point)?;
    let (nq, n) = (model.nq(), model.nv());
    if nq == 0 {
        return Ok(()); // no joint: every row's J is empty
    }
    let count = rows("qs", qs, nq, "nq")?;
    if out.len() != count * 6 * n {
        return Err(Error::Dimension {
            argument: "out",
            expected: format!("{count}×6×{n} = {}", count * 6 * n),
            actual: out.len().to_string(),
        });
    }
    let row = |r: usize| &qs[r * nq..(r + 1) * nq];
    let frame = &model.frames[point.frame];
    by_fours(
        batch,
        out,
        (count, 6 * n),
        |rows| !model.q_rows_valid(&qs[rows.start * nq..rows.end * nq]),
        |data, r, dst| {
            model.check_q(row(r))?;
            frame_jacobian_into(model, data, row(r), point, reference, dst);
            Ok(())
        },
        |batch, r0, outs| {
            let Some(body) = frame.body else {
                // A frame on the fixed root: nothing moves it.
                for o in outs {
                    o.fill(0.0);
                }
                return true;
            };
            let qs4 = [row(r0), row(r0 + 1), row(r0 + 2), row(r0 + 3)];
            let poses = &mut batch.poses;
            crate::math::simd::wide(
                #[inline(always)]
                || {
                    jacobian4(
                        model,
                        poses,
                        qs4,
                        body,
                        (&frame.rot, &frame.pos),
                        &point.offset,
                        reference,
                        outs,
                    )
                },
            );
            true
        },
    )
}

/// `τ = A q̈ + b + g` of every row of `qs`, `vs`, `accs` (N rows of nq, nv, nv) into `out`
/// (N rows of nv): the batch of [`crate::rnea()`]. No dynamic memory allocation.
///
/// Errors: as [`crba_batch`], and `vs` or `accs` not of N rows.
pub fn rnea_batch(
    model: &Model,
    batch: &mut BatchData,
    qs: &[f64],
    vs: &[f64],
    accs: &[f64],
    out: &mut [f64],
) -> Result<()> {
    rows_qvx::<false>(model, batch, (qs, vs, accs), "accs", out)
}

/// `q̈ = A⁻¹(τ − b − g)` of every row of `qs`, `vs`, `taus` (N rows of nq, nv, nv) into
/// `out` (N rows of nv): the batch of [`crate::aba()`]. No dynamic memory allocation.
///
/// Errors: as [`crba_batch`], `vs` or `taus` not of N rows, and a row whose articulated
/// inertia about a joint axis is not positive (`Error::Singular` naming the joint, in
/// [`Error::InRow`]).
pub fn aba_batch(
    model: &Model,
    batch: &mut BatchData,
    qs: &[f64],
    vs: &[f64],
    taus: &[f64],
    out: &mut [f64],
) -> Result<()> {
    rows_qvx::<true>(model, batch, (qs, vs, taus), "taus", out)
}

/// The rows of `(qs, vs, xs)` into `out` ([`by_fours`]): with `ABA`, `xs` are torques
/// and `out` accelerations (ABA), else `xs` accelerations and `out` torques (RNEA).
/// `name` is `xs`' name in the batch.
fn rows_qvx<const ABA: bool>(
    model: &Model,
    batch: &mut BatchData,
    (qs, vs, xs): (&[f64], &[f64], &[f64]),
    name: &'static str,
    out: &mut [f64],
) -> Result<()> {
    batch.data.check(model)?;
    let (nq, n) = (model.nq(), model.nv());
    if nq == 0 {
        return Ok(()); // no joint: every row's result is empty
    }
    let count = rows("qs", qs, nq, "nq")?;
    for (name, x) in [("vs", vs), (name, xs), ("out", out as &[f64])] {
        if x.len() != count * n {
            return Err(Error::Dimension {
                argument: name,
                expected: format!("{count}×{n} = {}", count * n),
                actual: x.len().to_string(),
            });
        }
    }
    let q = |r: usize| &qs[r * nq..(r + 1) * nq];
    let v = |r: usize| &vs[r * n..(r + 1) * n];
    let x = |r: usize| &xs[r * n..(r + 1) * n];
    by_fours(
        batch,
        out,
        (count, n),
        |rows: Range<usize>| {
            !(model.q_rows_valid(&qs[rows.start * nq..rows.end * nq])
                && within(&vs[rows.start * n..rows.end * n])
                && within(&xs[rows.start * n..rows.end * n]))
        },
        |data, r, dst| {
            let y = if ABA {
                aba(model, data, q(r), v(r), x(r))
            } else {
                rnea(model, data, q(r), v(r), x(r))
            }?;
            dst.copy_from_slice(y.as_slice());
            Ok(())
        },
        |batch, r0, outs| {
            let BatchData {
                poses, rnea, aba, ..
            } = batch;
            let vs4 = [v(r0), v(r0 + 1), v(r0 + 2), v(r0 + 3)];
            let xs4 = [x(r0), x(r0 + 1), x(r0 + 2), x(r0 + 3)];
            crate::math::simd::wide(
                #[inline(always)]
                || {
                    forward4(model, poses, [q(r0), q(r0 + 1), q(r0 + 2), q(r0 + 3)]);
                    if ABA {
                        aba4(model, poses, aba, vs4, xs4, outs).is_ok()
                    } else {
                        rnea4(model, poses, rnea, vs4, xs4, outs);
                        true
                    }
                },
            )
        },
    )
}

/// The rows `0..count` of a batch, `width` numbers each of `out`. With the lanes'
/// instructions (AVX2 and FMA), four rows at a time by `lanes(batch, first_row, rows)`,
/// which returns `false` when the lanes refuse the group (a singular pivot in one of
/// them): the group is then redone row by row. `refused(rows)` is `true` when the
/// single call's checks refuse a row among `rows` (asked of a group at once, then of
/// each of its rows when it is `true`). A group holding a refused row computes the rows
/// before it and that row by `single`, whose error is then returned, so every row
/// before a refused one is written. The rows left over, and every row without the
/// lanes, by `single(data, row, row_out)`. The errors of `single` are named by row
/// ([`Error::InRow`]).
#[inline(always)]
pub(crate) fn by_fours(
    batch: &mut BatchData,
    out: &mut [f64],
    shape: (usize, usize),
    refused: impl Fn(Range<usize>) -> bool,
    mut single: impl FnMut(&mut Data, usize, &mut [f64]) -> Result<()>,
    mut lanes: impl FnMut(&mut BatchData, usize, [&mut [f64]; 4]) -> bool,
) -> Result<()> {
    by_fours_with(
        &mut (),
        batch,
        out,
        shape,
        refused,
        |(), data, r, dst| single(data, r, dst),
        |(), batch, r0, outs| lanes(batch, r0, outs),
    )
}

/// [`by_fours`] with a `state` both `single` and `lanes` work in (one of them at a
/// time), for a batch whose single rows and lanes share a workspace.
#[inline(always)]
pub(crate) fn by_fours_with<S>(
    state: &mut S,
    batch: &mut BatchData,
    out: &mut [f64],
    (count, width): (usize, usize),
    refused: impl Fn(Range<usize>) -> bool,
    mut single: impl FnMut(&mut S, &mut Data, usize, &mut [f64]) -> Result<()>,
    mut lanes: impl FnMut(&mut S, &mut BatchData, usize, [&mut [f64]; 4]) -> bool,
) -> Result<()> {
    let mut one = |state: &mut S, batch: &mut BatchData, out: &mut [f64], r: usize| {
        single(
            state,
            &mut batch.data,
            r,
            &mut out[r * width..(r + 1) * width],
        )
        .map_err(|e| Error::InRow {
            row: r,
            source: Box::new(e),
        })
    };
    let groups = if crate::math::simd::available() {
        count / 4
    } else {
        0
    };
    for g in 0..groups {
        let r0 = 4 * g;
        if refused(r0..r0 + 4) {
            if let Some(bad) = (r0..r0 + 4).find(|&r| refused(r..r + 1)) {
                for r in r0..=bad {
                    one(state, batch, out, r)?;
                }
            }
        }
        let (o, _) = out[r0 * width..].split_at_mut(4 * width);
        let (o0, rest) = o.split_at_mut(width);
        let (o1, rest) = rest.split_at_mut(width);
        let (o2, o3) = rest.split_at_mut(width);
        if !lanes(state, batch, r0, [o0, o1, o2, o3]) {
            for r in r0..r0 + 4 {
                one(state, batch, out, r)?;
            }
        }
    }
    for r in 4 * groups..count {
        one(state, batch, out, r)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every robot the vector kernels are tested on (fixed, floating, planar, spherical,
    /// continuous joints): the batch of 4·k + 3 rows against the single calls, to 1e-13
    /// relative to the largest entry of `A`.
    #[test]
    fn crba_batch_is_the_single_call() {
        for (name, model, mut qs) in crate::testing::vector_kernel_states() {
            qs.truncate(19);
            let n = model.nv();
            let flat: Vec<f64> = qs.iter().flatten().copied().collect();
            let mut out = vec![f64::NAN; qs.len() * n * n];
            let mut batch = BatchData::new(&model);
            crba_batch(&model, &mut batch, &flat, &mut out).unwrap();
            let mut data = Data::new(&model);
            for (r, q) in qs.iter().enumerate() {
                let a = crba(&model, &mut data, q).unwrap();
                let scale = a.abs().max();
                let got = &out[r * n * n..(r + 1) * n * n];
                let err = got
                    .iter()
                    .zip(a.as_slice())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(err <= 1e-13 * scale, "{name} row {r}: {err:e} of {scale:e}");
            }
        }
    }

    /// A group of rows is tested at once (`Model::q_rows_valid`): on every model with
    /// unit blocks or base positions, a row whose quaternion or `(cos θ, sin θ)` pair is
    /// off unit norm, whose base is too far, or with a NaN, in a group of four or among
    /// the rows left over, is refused by each batch as the single call refuses it, named
    /// by its row; the group test agrees with `check_q` row by row.
    #[test]
    fn batches_refuse_a_bad_unit_block_or_base_position_by_row() {
        let mut tried = 0;
        for (name, model, qs) in crate::testing::every_joint_kind_states() {
            let (nq, n) = (model.nq(), model.nv());
            let blocks: Vec<_> = model
                .checked_joints
                .iter()
                .map(|&j| &model.joints[j])
                .collect();
            if blocks.is_empty() {
                continue;
            }
            let rows: Vec<f64> = qs[..7].iter().flatten().copied().collect();
            assert!(model.q_rows_valid(&rows), "{name}");
            let mut batch = BatchData::new(&model);
            let point = OpPoint {
                frame: model.frames.len() - 1,
                offset: nalgebra::Vector3::zeros(),
            };
            let (mut big, mut small) = (vec![0.0; 7 * n * n], vec![0.0; 7 * n]);
            let v = vec![0.1; 7 * n];
            for j in blocks {
                let (positions, at, len) = j.kind.q_blocks();
                // (what, index in the row, value put there)
                let mut spoil = vec![("unit", j.idx_q + at, 1.7), ("nan", j.idx_q + at, f64::NAN)];
                if positions > 0 {
                    spoil.push(("far", j.idx_q, 2e3));
                }
                assert!(len > 0);
                for &(what, i, x) in &spoil {
                    for bad in [1, 6] {
                        let mut q = rows.clone();
                        q[bad * nq + i] = x;
                        let expected = model.check_q(&q[bad * nq..(bad + 1) * nq]).unwrap_err();
                        assert!(
                            !model.q_rows_valid(&q[..4 * nq]) || bad >= 4,
                            "{name} {what}"
                        );
                        for r in 0..7 {
                            let row = &q[r * nq..(r + 1) * nq];
                            assert_eq!(model.q_rows_valid(row), model.check_q(row).is_ok());
                        }
                        let results = [
                            crba_batch(&model, &mut batch, &q, &mut big),
                            jacobian_batch(
                                &model,
                                &mut batch,
                                &q,
                                &point,
                                ReferenceFrame::World,
                                &mut big[..7 * 6 * n],
                            ),
                            rnea_batch(&model, &mut batch, &q, &v, &v, &mut small),
                            aba_batch(&model, &mut batch, &q, &v, &v, &mut small),
                        ];
                        for e in results {
                            let e = e.unwrap_err();
                            let Error::InRow { row, source } = &e else {
                                panic!("{name} {what}: {e}");
                            };
                            assert_eq!(*row, bad, "{name} {what}: {e}");
                            assert_eq!(source.to_string(), expected.to_string(), "{name}");
                        }
                        tried += 1;
                    }
                }
            }
        }
        assert!(tried >= 10, "{tried} cases");
    }

    /// Bad input: the row that fails is named, in a group of four and among the rows
    /// left over; wrong lengths and another model's workspace are refused.
    #[test]
    fn crba_batch_names_the_bad_row() {
        let (_, model) = crate::testing::bundled_robots()
            .into_iter()
            .find(|(name, _)| name == "panda")
            .unwrap();
        let (nq, n) = (model.nq(), model.nv());
        let mut batch = BatchData::new(&model);
        let mut qs = vec![0.1; 6 * nq];
        let mut out = vec![0.0; 6 * n * n];
        for bad in [2, 5] {
            let mut q = qs.clone();
            q[bad * nq + 3] = f64::NAN;
            out.fill(f64::NAN);
            let e = crba_batch(&model, &mut batch, &q, &mut out).unwrap_err();
            assert!(matches!(e, Error::InRow { row, .. } if row == bad), "{e}");
            assert!(e.to_string().starts_with(&format!("row {bad}: ")), "{e}");
            // Every row before it is written, whether in its group or not.
            assert!(
                out[..bad * n * n].iter().all(|x| x.is_finite()),
                "row {bad}"
            );
            assert!(out[bad * n * n..].iter().all(|x| x.is_nan()), "row {bad}");
        }
        // A model without joints: nothing to compute.
        let none =
            crate::model::Model::from_urdf_str(r#"<robot name="z"><link name="a"/></robot>"#)
                .unwrap();
        assert!(crba_batch(&none, &mut BatchData::new(&none), &[], &mut []).is_ok());
        let e = crba_batch(&model, &mut batch, &qs[1..], &mut out).unwrap_err();
        assert!(e.to_string().contains("whole number of rows"), "{e}");
        let e = crba_batch(&model, &mut batch, &qs, &mut out[1..]).unwrap_err();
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
        let other = crate::model::Model::from_urdf_str(
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        )
        .unwrap();
        qs.truncate(4);
        assert!(crba_batch(&other, &mut batch, &qs, &mut out[..4]).is_err());
    }

    /// `jacobian_batch` against `frame_jacobian` on every robot of the kernel tests, 4·k +
    /// 3 rows, for a frame on the root, frames deep in the tree (with an offset) and one
    /// on the fixed root, in every reference: to 1e-13 relative to the largest entry, and
    /// the columns off the chain exactly zero.
    #[test]
    fn jacobian_batch_is_the_single_call() {
        use crate::algorithms::jacobian::frame_jacobian;
        for (name, model, mut qs) in crate::testing::vector_kernel_states() {
            qs.truncate(11);
            let n = model.nv();
            let flat: Vec<f64> = qs.iter().flatten().copied().collect();
            let mut out = vec![f64::NAN; qs.len() * 6 * n];
            let mut batch = BatchData::new(&model);
            let mut data = Data::new(&model);
            let mut j = nalgebra::DMatrix::zeros(6, n);
            let frames = model.frames().len();
            for f in [0, 1, frames / 2, frames - 1] {
                let point = OpPoint {
                    frame: f,
                    offset: nalgebra::Vector3::new(0.03, -0.02, 0.05),
                };
                for reference in [
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                    ReferenceFrame::Local,
                ] {
                    out.fill(f64::NAN);
                    jacobian_batch(&model, &mut batch, &flat, &point, reference, &mut out).unwrap();
                    let chain: &[usize] = match model.frames[f].body {
                        Some(b) => &model.supports()[b],
                        None => &[],
                    };
                    for (r, q) in qs.iter().enumerate() {
                        frame_jacobian(&model, &mut data, q, &point, reference, &mut j).unwrap();
                        let got = &out[r * 6 * n..(r + 1) * 6 * n];
                        let scale = j.amax().max(1e-300);
                        for (i, (x, y)) in got.iter().zip(j.as_slice()).enumerate() {
                            let on_chain = chain.contains(&(i / 6));
                            assert!(
                                (x - y).abs() <= 1e-13 * scale && (on_chain || *x == 0.0),
                                "{name} frame {f} {reference:?} row {r}: {x} against {y}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// A bad row of `jacobian_batch` is named, every row before it written; a bad point is
    /// refused before any row.
    #[test]
    fn jacobian_batch_names_the_bad_row() {
        let (_, model) = crate::testing::bundled_robots().swap_remove(0);
        let (nq, n) = (model.nq(), model.nv());
        let mut batch = BatchData::new(&model);
        let point = OpPoint::frame_origin(model.frames().len() - 1);
        let qs: Vec<f64> = (0..6).flat_map(|_| model.mid_range()).collect();
        let mut out = vec![0.0; 6 * 6 * n];
        for bad in [1, 4] {
            let mut q = qs.clone();
            q[bad * nq] = f64::INFINITY;
            out.fill(f64::NAN);
            let rf = ReferenceFrame::LocalWorldAligned;
            let e = jacobian_batch(&model, &mut batch, &q, &point, rf, &mut out).unwrap_err();
            assert!(matches!(e, Error::InRow { row, .. } if row == bad), "{e}");
            assert!(
                out[..bad * 6 * n].iter().all(|x| x.is_finite()),
                "row {bad}"
            );
        }
        let far = OpPoint {
            frame: 0,
            offset: nalgebra::Vector3::new(2e9, 0.0, 0.0),
        };
        let rf = ReferenceFrame::World;
        assert!(jacobian_batch(&model, &mut batch, &qs, &far, rf, &mut out).is_err());
        let unknown = OpPoint::frame_origin(model.frames().len());
        assert!(jacobian_batch(&model, &mut batch, &qs, &unknown, rf, &mut out).is_err());
        assert!(jacobian_batch(&model, &mut batch, &qs, &point, rf, &mut out[1..]).is_err());
    }

    /// `rnea_batch` against the single calls on every robot of the kernel tests, 4·k + 3
    /// rows, random rates and accelerations: τ to 1e-13 relative to its largest entry
    /// (and to the largest of its force terms' scale, for rows where τ is small).
    #[test]
    fn rnea_batch_is_the_single_call() {
        let mut rng = crate::testing::XorShift(99);
        for (name, model, mut qs) in crate::testing::vector_kernel_states() {
            qs.truncate(19);
            let n = model.nv();
            let mut rand = || 2.0 * rng.next_unit() - 1.0;
            let vs: Vec<f64> = (0..qs.len() * n).map(|_| rand()).collect();
            let accs: Vec<f64> = (0..qs.len() * n).map(|_| rand()).collect();
            let flat: Vec<f64> = qs.iter().flatten().copied().collect();
            let mut out = vec![f64::NAN; qs.len() * n];
            let mut batch = BatchData::new(&model);
            rnea_batch(&model, &mut batch, &flat, &vs, &accs, &mut out).unwrap();
            let mut data = Data::new(&model);
            for (r, q) in qs.iter().enumerate() {
                let scale_a = crba(&model, &mut data, q).unwrap().abs().max();
                let t = rnea(
                    &model,
                    &mut data,
                    q,
                    &vs[r * n..(r + 1) * n],
                    &accs[r * n..(r + 1) * n],
                )
                .unwrap()
                .clone();
                let scale = t.abs().max().max(scale_a);
                let got = &out[r * n..(r + 1) * n];
                let err = got
                    .iter()
                    .zip(t.as_slice())
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(err <= 1e-13 * scale, "{name} row {r}: {err:e} of {scale:e}");
            }
        }
    }

    /// `rnea_batch` names the bad row of `qs`, `vs` or `accs`, and refuses lengths.
    #[test]
    fn rnea_batch_names_the_bad_row() {
        let (_, model) = crate::testing::bundled_robots()
            .into_iter()
            .find(|(name, _)| name == "panda")
            .unwrap();
        let (nq, n) = (model.nq(), model.nv());
        let mut batch = BatchData::new(&model);
        let qs = vec![0.1; 6 * nq];
        let vs = vec![0.2; 6 * n];
        let mut out = vec![0.0; 6 * n];
        for bad in [1, 5] {
            let mut a = vec![0.3; 6 * n];
            a[bad * n + 2] = f64::INFINITY;
            let e = rnea_batch(&model, &mut batch, &qs, &vs, &a, &mut out).unwrap_err();
            assert!(e.to_string().starts_with(&format!("row {bad}: ")), "{e}");
        }
        let a = vec![0.3; 6 * n];
        let e = rnea_batch(&model, &mut batch, &qs, &vs[1..], &a, &mut out).unwrap_err();
        assert!(matches!(e, Error::Dimension { argument: "vs", .. }), "{e}");
    }

    /// `aba_batch` against the single calls on every robot of the kernel tests, 4·k + 3
    /// rows, random rates and torques, in the equation of motion: the torque of the
    /// difference, `A (q̈_batch − q̈)`, to 1e-13 relative to `max|A| · max|q̈|` (at least 1).
    /// Forward dynamics amplifies rounding by `A`'s condition number, so the q̈ themselves
    /// can differ by more (printed: the worst plain relative difference).
    #[test]
    fn aba_batch_is_the_single_call() {
        let mut rng = crate::testing::XorShift(17);
        let mut worst = 0.0f64;
        for (name, model, mut qs) in crate::testing::vector_kernel_states() {
            qs.truncate(19);
            let n = model.nv();
            let mut rand = || 2.0 * rng.next_unit() - 1.0;
            let vs: Vec<f64> = (0..qs.len() * n).map(|_| rand()).collect();
            let taus: Vec<f64> = (0..qs.len() * n).map(|_| rand()).collect();
            let flat: Vec<f64> = qs.iter().flatten().copied().collect();
            let mut out = vec![f64::NAN; qs.len() * n];
            let mut batch = BatchData::new(&model);
            let mut data = Data::new(&model);
            // A model with a massless subtree: the batch names the first row the single
            // call refuses.
            let refused = (0..qs.len()).find(|&r| {
                let (v, t) = (&vs[r * n..(r + 1) * n], &taus[r * n..(r + 1) * n]);
                aba(&model, &mut data, &qs[r], v, t).is_err()
            });
            let res = aba_batch(&model, &mut batch, &flat, &vs, &taus, &mut out);
            if let Some(bad) = refused {
                assert!(
                    matches!(res, Err(Error::InRow { row, .. }) if row == bad),
                    "{name}: {res:?}"
                );
                continue;
            }
            res.unwrap();
            for (r, q) in qs.iter().enumerate() {
                let (v, t) = (&vs[r * n..(r + 1) * n], &taus[r * n..(r + 1) * n]);
                let qdd = aba(&model, &mut data, q, v, t).unwrap().clone();
                let got = nalgebra::DVector::from_column_slice(&out[r * n..(r + 1) * n]);
                let d = &got - &qdd;
                let scale = qdd.abs().max().max(1.0);
                worst = worst.max(d.abs().max() / scale);
                let a = crba(&model, &mut data, q).unwrap();
                let torque = (a * &d).abs().max();
                let bound = 1e-13 * a.abs().max() * scale;
                assert!(torque <= bound, "{name} row {r}: {torque:e} of {bound:e}");
            }
        }
        eprintln!("aba_batch: worst relative difference {worst:e}");
    }

    /// A row of a massless subtree (a singular articulated inertia) in a group of four
    /// is named, with the joint, as the single call names it.
    #[test]
    fn aba_batch_names_a_singular_row() {
        let model = crate::model::Model::from_urdf_str(
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        )
        .unwrap();
        let mut batch = BatchData::new(&model);
        let qs = vec![0.1; 5];
        let mut out = vec![0.0; 5];
        let e = aba_batch(&model, &mut batch, &qs, &qs, &qs, &mut out).unwrap_err();
        assert!(
            matches!(&e, Error::InRow { row: 0, source } if matches!(**source, Error::Singular { .. })),
            "{e}"
        );
        assert!(e.to_string().contains("'j'"), "{e}");
    }

    /// A pivot within rounding of the singular bound: the lanes round it differently from
    /// the single call, so a group with such a pivot is left to the single calls, and
    /// the batch refuses exactly the rows they refuse (before, it returned 1e12 for a
    /// row the single call refuses).
    #[test]
    fn aba_batch_decides_a_borderline_pivot_as_the_single_call() {
        let model = crate::model::Model::from_urdf_str(
            r#"<robot name="t"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="9.999715621688876e-13" ixy="0" ixz="0" iyz="0"/></inertial></link><joint name="j" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.1 0.2 0.3" rpy="0.5 0.4 0.3"/><axis xyz="0 0 1"/></joint></robot>"#,
        )
        .unwrap();
        let angles = [
            -1.615214117128776,
            -2.8614663955799067,
            -2.7495631650801493,
            -0.22540923158757886,
        ];
        let qs: Vec<f64> = angles
            .iter()
            .flat_map(|t: &f64| [t.cos(), t.sin()])
            .collect();
        let (vs, taus) = (vec![0.0; 4], vec![1.0; 4]);
        let mut data = Data::new(&model);
        let single: Vec<bool> = (0..4)
            .map(|r| aba(&model, &mut data, &qs[2 * r..2 * r + 2], &[0.0], &[1.0]).is_ok())
            .collect();
        let mut out = vec![f64::NAN; 4];
        let res = aba_batch(
            &model,
            &mut BatchData::new(&model),
            &qs,
            &vs,
            &taus,
            &mut out,
        );
        match single.iter().position(|&ok| !ok) {
            Some(bad) => assert!(
                matches!(res, Err(Error::InRow { row, .. }) if row == bad),
                "single calls {single:?}, batch {res:?}"
            ),
            None => assert!(res.is_ok(), "{res:?}"),
        }
    }

    /// A floating base over a massless root whose first joint moves along a base axis
    /// (the 9-DoF macro/mini system on a free-flyer) has no inertia in that direction:
    /// the single call and the batch both refuse every row, whatever the sign the
    /// rounding gives the pivot (before, about half the rows passed with meaningless q̈).
    #[test]
    fn aba_refuses_a_singular_floating_base_on_both_paths() {
        let root = format!("{}/../..", env!("CARGO_MANIFEST_DIR"));
        let model =
            crate::model::ModelBuilder::from_urdf_file(format!("{root}/robots/spatial_9dof.urdf"))
                .and_then(|b| b.base(crate::model::Base::Floating).build())
                .unwrap();
        let n = model.nv();
        let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(1);
        let mut data = Data::new(&model);
        let mut batch = BatchData::new(&model);
        let (v, t) = (vec![0.0; n], vec![1.0; n]);
        for _ in 0..50 {
            let q = model.random_configuration(&mut rng);
            let e = aba(&model, &mut data, &q, &v, &t).unwrap_err();
            assert!(matches!(e, Error::Singular { .. }), "{e}");
            let qs: Vec<f64> = (0..4).flat_map(|_| q.iter().copied()).collect();
            let (vs, ts) = (vec![0.0; 4 * n], vec![1.0; 4 * n]);
            let mut out = vec![0.0; 4 * n];
            let e = aba_batch(&model, &mut batch, &qs, &vs, &ts, &mut out).unwrap_err();
            assert!(matches!(e, Error::InRow { row: 0, .. }), "{e}");
        }
    }
}
