//! The basic Jacobian `J_O` of an operational point and its bias acceleration `J̇ q̇`.
//!
//! `J_O` maps joint rates to `[v; ω]`: the linear velocity of the operational point
//! and the angular velocity of its body (paper §2; Pinocchio's `LOCAL_WORLD_ALIGNED`).

pub(crate) mod x4;

use nalgebra::{DMatrix, Vector3, Vector6};

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::{
    fk_support_unchecked, fk_unchecked, frame_unchecked, velocities_unchecked,
};
use crate::error::{check_vector, Error, Result};
use crate::math::spatial::Motion;
use crate::model::{Model, NO_PARENT};

/// An operational point: a frame plus an offset expressed in that frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpPoint {
    /// Frame index ([`Model::frame_id`]).
    pub frame: usize,
    /// Offset of the point from the frame origin, in the frame's axes.
    pub offset: Vector3<f64>,
}

impl OpPoint {
    /// The origin of frame `frame`.
    pub fn frame_origin(frame: usize) -> Self {
        Self {
            frame,
            offset: Vector3::zeros(),
        }
    }
}

impl Model {
    /// The operational point at `offset` (in the frame's axes) from frame `name`.
    pub fn op_point(&self, name: &str, offset: [f64; 3]) -> Result<OpPoint> {
        Ok(OpPoint {
            frame: self.frame_id(name)?,
            offset: Vector3::from(offset),
        })
    }
}

/// The frame in which a Jacobian's rows are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceFrame {
    /// `[v; ω]` of the point in world axes: the basic Jacobian `J_O` of the paper
    /// (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    #[default]
    LocalWorldAligned,
    /// `[Rᵀ v; Rᵀ ω]`, `R` the rotation of the point's frame (Pinocchio's `LOCAL`).
    Local,
    /// The spatial twist `[v₀; ω]` at the world origin (Pinocchio's `WORLD`).
    World,
}

/// The frame's world rotation and the operational point's world position, from the
/// body poses in `data` (after [`crate::forward_kinematics`] or an algorithm that runs
/// it). Errors on a `Data` of another model, an unknown frame or a non-finite offset.
pub fn op_point_position(
    model: &Model,
    data: &Data,
    point: &OpPoint,
) -> Result<(nalgebra::Matrix3<f64>, Vector3<f64>)> {
    data.check(model)?;
    check_point(model, point)?;
    Ok(op_point_unchecked(model, data, point))
}

/// [`op_point_position`] for a point already checked.
#[inline]
pub(crate) fn op_point_unchecked(
    model: &Model,
    data: &Data,
    point: &OpPoint,
) -> (nalgebra::Matrix3<f64>, Vector3<f64>) {
    let (r, p) = frame_unchecked(model, data, point.frame);
    (r, p + r * point.offset)
}

fn check_out(model: &Model, out: &DMatrix<f64>) -> Result<()> {
    if out.nrows() != 6 || out.ncols() != model.dof() {
        return Err(Error::Dimension {
            argument: "out",
            expected: format!("6×{}", model.dof()),
            actual: format!("{}×{}", out.nrows(), out.ncols()),
        });
    }
    Ok(())
}

pub(crate) fn check_point(model: &Model, point: &OpPoint) -> Result<()> {
    if point.frame >= model.frames.len() {
        return Err(Error::UnknownName {
            kind: "frame",
            name: format!("#{}", point.frame),
        });
    }
    // NaN, ±inf and offsets beyond ±MAX_INPUT (1e9 m) alike.
    check_vector("offset", point.offset.as_slice(), 3)
}

/// Computes the kinematics of the point's support chain at `q` and writes the 6×n
/// Jacobian of `point` in `reference` into `out`. Columns of joints that do not move the
/// point are zero. Only the bodies between the base and the point get their poses
/// updated in `data`. No dynamic memory allocation.
pub fn frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut DMatrix<f64>,
) -> Result<()> {
    data.check(model)?;
    model.check_q(q)?;
    check_point(model, point)?;
    check_out(model, out)?;
    frame_jacobian_into(model, data, q, point, reference, out.as_mut_slice());
    Ok(())
}

/// [`frame_jacobian`] without its checks, into the 6 × n column-major numbers of `out`
/// (also a batch row's single call).
#[inline]
pub(crate) fn frame_jacobian_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut [f64],
) {
    if let Some(b) = model.frames[point.frame].body {
        fk_support_unchecked(model, data, q, b);
    }
    jacobian_into(model, data, point, reference, out);
}

/// The Jacobian from the kinematics already in `data` (call
/// [`crate::forward_kinematics`] first). No dynamic memory allocation.
pub fn get_frame_jacobian(
    model: &Model,
    data: &Data,
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut DMatrix<f64>,
) -> Result<()> {
    data.check(model)?;
    check_point(model, point)?;
    check_out(model, out)?;
    jacobian_unchecked(model, data, point, reference, out);
    Ok(())
}

#[inline]
pub(crate) fn jacobian_unchecked(
    model: &Model,
    data: &Data,
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut DMatrix<f64>,
) {
    jacobian_into(model, data, point, reference, out.as_mut_slice());
}

/// [`jacobian_unchecked`] into the 6 × n column-major numbers of `out`.
#[inline]
pub(crate) fn jacobian_into(
    model: &Model,
    data: &Data,
    point: &OpPoint,
    reference: ReferenceFrame,
    out: &mut [f64],
) {
    let (r, p) = op_point_unchecked(model, data, point);
    let Some(body) = model.frames[point.frame].body else {
        out.fill(0.0);
        return;
    };
    let chain = &model.supports()[body];
    zero_off_chain(out, chain);
    // One loop per frame, the column's expression inlined in each.
    match reference {
        ReferenceFrame::World => columns(out, chain, data, |s| (s.v, s.w)),
        ReferenceFrame::LocalWorldAligned => {
            columns(out, chain, data, |s| (s.linear_at(&p), s.w));
        }
        ReferenceFrame::Local => columns(out, chain, data, |s| {
            (r.tr_mul(&s.linear_at(&p)), r.tr_mul(&s.w))
        }),
    }
}

/// Zeroes the columns of `out` (6 × n, column-major) of the joints not in `chain`
/// (ascending: root first), whose columns the caller writes, each once.
#[inline]
pub(crate) fn zero_off_chain(out: &mut [f64], chain: &[usize]) {
    let mut next = 0;
    for &k in chain {
        out[6 * next..6 * k].fill(0.0);
        next = k + 1;
    }
    out[6 * next..].fill(0.0);
}

/// Column `k` of `out` (6 × n, column-major) for every joint `k` of `chain`: the linear
/// then the angular part of `column(Sₖ)`.
#[inline(always)]
fn columns(
    out: &mut [f64],
    chain: &[usize],
    data: &Data,
    column: impl Fn(&Motion) -> (Vector3<f64>, Vector3<f64>),
) {
    let (cols, _) = out.as_chunks_mut::<6>();
    for &k in chain {
        let (lin, ang) = column(&data.s[k]);
        cols[k] = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
    }
}

/// `J̇ q̇` of `point` in world axes: the classical acceleration `[p̈; ω̇]` of the point
/// when `q̈ = 0`, so that `[p̈; ω̇] = J_O q̈ + J̇_O q̇`. Computes kinematics at `(q, q̇)`.
/// No dynamic memory allocation.
pub fn frame_bias_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    point: &OpPoint,
) -> Result<Vector6<f64>> {
    data.check(model)?;
    model.check_q(q)?;
    check_vector("v", v, model.dof())?;
    check_point(model, point)?;
    fk_unchecked(model, data, q);
    velocities_unchecked(model, data, v);
    Ok(bias_acceleration_unchecked(model, data, v, point))
}

/// `J̇ q̇` from the kinematics and velocities already in `data`.
pub(crate) fn bias_acceleration_unchecked(
    model: &Model,
    data: &Data,
    v: &[f64],
    point: &OpPoint,
) -> Vector6<f64> {
    let (_, p) = op_point_unchecked(model, data, point);
    let Some(body) = model.frames[point.frame].body else {
        return Vector6::zeros();
    };
    // Spatial acceleration with q̈ = 0: sum of vₖ ×ₘ Sₖ q̇ₖ along the support.
    let mut acc = Motion::zero();
    let mut k = body;
    while k != NO_PARENT {
        acc = acc.add(&data.v[k].cross_motion(&data.s[k].scale(v[k])));
        if let Some(c) = crate::algorithms::kinematics::multi_axis_correction(model, data, k, v) {
            acc = acc.add(&c);
        }
        k = model.bodies[k].parent;
    }
    let tw = &data.v[body];
    let vp = tw.linear_at(&p);
    let lin = acc.linear_at(&p) + tw.w.cross(&vp);
    Vector6::new(lin.x, lin.y, lin.z, acc.w.x, acc.w.y, acc.w.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An offset that is NaN, infinite or beyond ±1e9 m is refused, naming it, by every
    /// call that takes a point (before, 1e300 was accepted and gave entries of 1e299).
    #[test]
    fn extreme_offsets_are_refused() {
        let (_, model) = crate::testing::bundled_robots().swap_remove(0);
        let mut data = Data::new(&model);
        let q = model.mid_range();
        let mut out = DMatrix::zeros(6, model.dof());
        for bad in [f64::NAN, f64::INFINITY, 1e300, -2e9] {
            let point = OpPoint {
                frame: model.frames().len() - 1,
                offset: nalgebra::Vector3::new(0.0, bad, 0.0),
            };
            let e = frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::Local,
                &mut out,
            )
            .unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::NonFinite {
                        argument: "offset",
                        index: 1
                    }
                ),
                "{bad}: {e}"
            );
            let v = vec![0.0; model.dof()];
            assert!(frame_bias_acceleration(&model, &mut data, &q, &v, &point).is_err());
        }
        let fine = OpPoint {
            frame: 0,
            offset: nalgebra::Vector3::new(1e9, 0.0, 0.0),
        };
        frame_jacobian(
            &model,
            &mut data,
            &q,
            &fine,
            ReferenceFrame::Local,
            &mut out,
        )
        .unwrap();
    }

    /// Every entry is written: an `out` full of NaN gives the Jacobian a zeroed one gives,
    /// for every frame of every kernel-test robot (trees whose chains skip whole
    /// branches, floating and planar bases), in every reference.
    #[test]
    fn every_entry_is_written() {
        for (name, model) in crate::testing::vector_kernel_robots() {
            let mut data = Data::new(&model);
            let q = model.mid_range();
            let n = model.dof();
            let (mut a, mut b) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
            for f in 0..model.frames().len() {
                let point = OpPoint {
                    frame: f,
                    offset: nalgebra::Vector3::new(0.01, 0.02, 0.03),
                };
                for reference in [
                    ReferenceFrame::World,
                    ReferenceFrame::LocalWorldAligned,
                    ReferenceFrame::Local,
                ] {
                    a.fill(f64::NAN);
                    b.fill(0.0);
                    frame_jacobian(&model, &mut data, &q, &point, reference, &mut a).unwrap();
                    frame_jacobian(&model, &mut data, &q, &point, reference, &mut b).unwrap();
                    assert_eq!(a, b, "{name}: frame {f}, {reference:?}");
                }
            }
        }
    }
}
