//! The Jacobian of an operational point for four configurations at once (structure of
//! arrays, one lane per configuration, [`crate::math::simd::x4`]): the support chain's
//! forward kinematics in lanes, then each chain joint's column, the scalar code's
//! expressions of [`super`] lane by lane (the batch equality test is in
//! [`crate::algorithms::batch`]). Run only with AVX2 and FMA (the batch driver checks).

use nalgebra::{Matrix3, Vector3};

use super::{zero_off_chain, ReferenceFrame};
use crate::algorithms::kinematics::x4::{forward4_chain, Poses4};
use crate::math::simd::x4::*;
use crate::model::Model;

/// The 6 × n Jacobians (column-major, as [`super::frame_jacobian`] writes its `out`) of
/// the point at `offset` of the frame carried by `body` at placement `(f_rot, f_pos)`, in
/// `reference`, for the four configurations `qs` (each checked by the caller), into
/// `outs`: every entry written, the columns off `body`'s support chain zero.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian4(
    model: &Model,
    p: &mut Poses4,
    qs: [&[f64]; 4],
    body: usize,
    (f_rot, f_pos): (&Matrix3<f64>, &Vector3<f64>),
    offset: &Vector3<f64>,
    reference: ReferenceFrame,
    outs: [&mut [f64]; 4],
) {
    let chain = &model.supports()[body];
    forward4_chain(model, p, qs, chain);
    let mut outs = outs;
    for o in outs.iter_mut() {
        zero_off_chain(o, chain);
    }
    columns4(
        p,
        chain,
        body,
        (f_rot, f_pos),
        offset,
        reference,
        #[inline(always)]
        |k, lin, ang| {
            // Lane l's column k: [l₀ l₁ l₂ a₀] and [a₁ a₂], by two transposes.
            let lo = transpose4([lin[0], lin[1], lin[2], ang[0]]);
            let hi = transpose4([ang[1], ang[2], X4::zero(), X4::zero()]);
            for (l, o) in outs.iter_mut().enumerate() {
                let c = &mut o[6 * k..6 * k + 6];
                c[..4].copy_from_slice(&lo[l].to_array());
                c[4..].copy_from_slice(&hi[l].to_array()[..2]);
            }
        },
    );
}

/// The Jacobian's column of every joint `k` of `chain` (`body`'s support chain, whose
/// poses and motion subspaces are in `p`), handed to `put(k, linear, angular)` in
/// lanes: the point at `offset` of the frame at placement `(f_rot, f_pos)` on `body`, in
/// `reference`. `put` must be marked `#[inline(always)]`.
#[inline(always)]
pub(crate) fn columns4(
    p: &Poses4,
    chain: &[usize],
    body: usize,
    (f_rot, f_pos): (&Matrix3<f64>, &Vector3<f64>),
    offset: &Vector3<f64>,
    reference: ReferenceFrame,
    mut put: impl FnMut(usize, &V3, &V3),
) {
    // The frame's world rotation R = R_body R_f and the point p = p_body + R_body (p_f +
    // R_f offset), as `op_point_unchecked`.
    let b = &p.body[body];
    let r = mat_mat_const(&b.rot, f_rot);
    let point = add3(&b.pos, &mat_vec_const(&b.rot, &(f_pos + f_rot * offset)));
    // Rᵀ x: the dots with R's columns.
    let tr_mul = |x: &V3| arr3(|i| dot3(&r[i], x));
    for &k in chain {
        let [w, v] = &p.body[k].s;
        let (lin, ang) = match reference {
            ReferenceFrame::World => (*v, *w),
            ReferenceFrame::LocalWorldAligned => (add3(v, &cross3(w, &point)), *w),
            ReferenceFrame::Local => (tr_mul(&add3(v, &cross3(w, &point))), tr_mul(w)),
        };
        put(k, &lin, &ang);
    }
}
