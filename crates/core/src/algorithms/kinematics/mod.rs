//! Forward kinematics: the pose of every body and frame, and body velocities.
//!
//! Each one-axis joint moves its body by `Rz(qₖ)` (revolute; a continuous joint's
//! `(cos qₖ, sin qₖ)` pair is read directly) or a translation `qₖ ẑ` (prismatic) in
//! the body's own frame, whose `z` is the joint axis; a floating, planar or spherical
//! joint moves its first axis body by its whole transform (`joint_transform`).

#[cfg(target_arch = "x86_64")]
mod avx2;
mod joint_transform;
pub(crate) mod x4;

use joint_transform::multi_axis_pose;

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::algorithms::data::Data;
use crate::error::{check_vector, Result};
use crate::math::spatial::iso;
use crate::math::spatial::{Motion, SpatialInertia};
use crate::model::{Model, NO_PARENT};

/// Computes the world pose of every body and the world motion subspace of every joint
/// at configuration `q` (length n). No dynamic memory allocation.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    data.check(model)?;
    model.check_q(q)?;
    fk_unchecked(model, data, q);
    Ok(())
}

/// Pose and motion subspace of body `k` from its parent's, which must be current; `q`
/// is the whole configuration.
///
/// `ONE_AXIS`: the model has revolute and prismatic joints only (`nq = nv`,
/// `q_index(k) = k`), so the multi-axis and continuous branches and the coordinate index
/// are compiled out of the common case.
#[inline(always)]
fn body_pose<const ONE_AXIS: bool>(
    model: &Model,
    k: usize,
    q: &[f64],
    parent_pose: Option<(&Matrix3<f64>, &Vector3<f64>)>,
) -> (Matrix3<f64>, Vector3<f64>, Motion) {
    let b = &model.bodies[k];
    let (m, p0) = match parent_pose {
        None => (b.tree_rot, b.tree_pos),
        Some((rp, pp)) => {
            let m = if b.tree_rot_identity {
                *rp
            } else {
                rp * b.tree_rot
            };
            (m, pp + rp * b.tree_pos)
        }
    };
    if let (false, Some((kind, pos))) = (ONE_AXIS, b.multi) {
        return multi_axis_pose(b, kind, pos, q, &m, &p0);
    }
    let axis: Vector3<f64> = m.column(2).into();
    if b.prismatic {
        let q = if ONE_AXIS { q[k] } else { q[b.q_index] };
        return (
            m,
            p0 + axis * q,
            Motion {
                w: Vector3::zeros(),
                v: axis,
            },
        );
    }
    let (s, c) = if !ONE_AXIS && b.continuous {
        // (cos θ, sin θ) read directly (`Model::check_q` keeps it near unit length).
        let (c, s) = crate::math::spatial::unit_pair(q[b.q_index], q[b.q_index + 1]);
        (s, c)
    } else {
        crate::math::sincos::sin_cos(if ONE_AXIS { q[k] } else { q[b.q_index] })
    };
    let m0: Vector3<f64> = m.column(0).into();
    let m1: Vector3<f64> = m.column(1).into();
    (
        Matrix3::from_columns(&[m0 * c + m1 * s, m1 * c - m0 * s, axis]),
        p0,
        Motion {
            w: axis,
            v: p0.cross(&axis),
        },
    )
}

/// The velocity-product term that the chain of a multi-axis joint's axis bodies misses,
/// added at its last axis body `k` (zero for other bodies).
///
/// Each axis body's axis is fixed in its own (virtual) body, so the chain's recursion
/// adds `vⱼ × Sⱼq̇ⱼ` per axis; the joint's axes are all fixed in its child frame, whose
/// twist is `v_k`, so the true term is `v_k × Sⱼq̇ⱼ`. The difference,
/// `Σⱼ (v_k − vⱼ) × Sⱼq̇ⱼ`, makes the chain the joint (Featherstone 2008, §4.4: `cJ = 0`
/// for a joint whose motion subspace is constant in its child frame, as Pinocchio's
/// free-flyer, planar and spherical joints).
///
/// The test is inlined at every call site and the sum kept out of line: one-axis
/// bodies, the common case, pay a load and a branch, not a call.
#[inline(always)]
pub(crate) fn multi_axis_correction(
    model: &Model,
    data: &Data,
    k: usize,
    v: &[f64],
) -> Option<Motion> {
    match model.bodies[k].multi {
        Some((kind, pos)) if pos as usize + 1 == kind.nv() => {
            Some(multi_axis_sum(data, k - pos as usize, k, v))
        }
        _ => None,
    }
}

/// Body `k`'s twist and its acceleration at `q̈ = 0` without gravity — its parent's plus
/// the velocity product `vₖ ×ₘ Sₖq̇ₖ` (and the multi-axis correction) — from its parent's
/// in `data`: stored in `data.v[k]` and `data.a[k]`, and returned. The step of the sweeps
/// that need the bias accelerations (`b(q, q̇)` in RNEA, the centroidal bias).
#[inline(always)]
pub(crate) fn twist_and_bias_step(
    model: &Model,
    data: &mut Data,
    k: usize,
    v: &[f64],
) -> (Motion, Motion) {
    let parent = model.bodies[k].parent;
    let sv = data.s[k].scale(v[k]);
    let (vel, mut acc) = if parent == NO_PARENT {
        (sv, Motion::zero())
    } else {
        let vel = data.v[parent].add(&sv);
        (vel, data.a[parent].add(&vel.cross_motion(&sv)))
    };
    data.v[k] = vel;
    if let Some(c) = multi_axis_correction(model, data, k, v) {
        acc = acc.add(&c);
    }
    data.a[k] = acc;
    (vel, acc)
}

#[cold]
#[inline(never)]
fn multi_axis_sum(data: &Data, start: usize, k: usize, v: &[f64]) -> Motion {
    let vk = data.v[k];
    let mut c = Motion::zero();
    for j in start..k {
        let dv = vk.add(&data.v[j].scale(-1.0));
        c = c.add(&dv.cross_motion(&data.s[j].scale(v[j])));
    }
    c
}

/// Forward kinematics of the support chain of body `body` only (root first): what a
/// single operational point needs. Other bodies keep their previous poses.
#[inline]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
pub(crate) fn fk_support_unchecked(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        debug_assert!(q.len() == model.nq && body < model.nv());
        // SAFETY: `vector_kernels` checked AVX2 and FMA; every caller checked `q`'s
        // length and the body (a frame's).
        unsafe { avx2::forward_support(model, data, q, body) };
        return;
    }
    fk_support_scalar(model, data, q, body)
}

/// The scalar [`fk_support_unchecked`] whatever the CPU (the vector kernel's reference).
#[inline]
pub(crate) fn fk_support_scalar(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    if model.nq == model.bodies.len() {
        fk_support_impl::<true>(model, data, q, body)
    } else {
        fk_support_impl::<false>(model, data, q, body)
    }
}

#[inline(always)]
fn fk_support_impl<const ONE_AXIS: bool>(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    let mut prev: Option<(Matrix3<f64>, Vector3<f64>)> = None;
    for &k in &model.supports()[body] {
        let (rot, pos, s) = body_pose::<ONE_AXIS>(model, k, q, prev.as_ref().map(|(r, p)| (r, p)));
        data.rot[k] = rot;
        data.pos[k] = pos;
        data.s[k] = s;
        prev = Some((rot, pos));
    }
}

#[inline]
pub(crate) fn fk_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    if !vector_forward::<false>(model, data, q) {
        fk_scalar(model, data, q)
    }
}

/// The scalar forward kinematics whatever the CPU (the vector kernel's reference).
#[inline]
pub(crate) fn fk_scalar(model: &Model, data: &mut Data, q: &[f64]) {
    if model.nq == model.bodies.len() {
        fk_impl::<true>(model, data, q)
    } else {
        fk_impl::<false>(model, data, q)
    }
}

#[inline(always)]
fn fk_impl<const ONE_AXIS: bool>(model: &Model, data: &mut Data, q: &[f64]) {
    // The previous body's pose is kept in registers: in a chain it is the parent, and
    // reading it back from memory right after writing it stalls store forwarding.
    let mut prev_rot = Matrix3::identity();
    let mut prev_pos = Vector3::zeros();
    for k in 0..model.bodies.len() {
        let p = model.bodies[k].parent;
        let (rot, pos, s) = if p == NO_PARENT {
            body_pose::<ONE_AXIS>(model, k, q, None)
        } else if p + 1 == k {
            body_pose::<ONE_AXIS>(model, k, q, Some((&prev_rot, &prev_pos)))
        } else {
            let (rp, pp) = (data.rot[p], data.pos[p]);
            body_pose::<ONE_AXIS>(model, k, q, Some((&rp, &pp)))
        };
        data.rot[k] = rot;
        data.pos[k] = pos;
        data.s[k] = s;
        prev_rot = rot;
        prev_pos = pos;
    }
}

/// Forward kinematics and the world inertias `data.y` (what CRBA, RNEA and ABA start
/// from): one sweep with the vector kernels, else [`fk_unchecked`] then
/// [`update_inertias`].
#[inline]
pub(crate) fn fk_inertias_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    if !vector_forward::<true>(model, data, q) {
        fk_unchecked(model, data, q);
        update_inertias(model, data);
    }
}

/// The one dispatch point of the vector kernel: runs it (with `WITH_INERTIAS` the world
/// inertias too) and returns `true` when [`Model::vector_kernels`], else does nothing and
/// returns `false`.
#[inline(always)]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
fn vector_forward<const WITH_INERTIAS: bool>(model: &Model, data: &mut Data, q: &[f64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        debug_assert_eq!(q.len(), model.nq);
        // SAFETY: `vector_kernels` checked AVX2 and FMA; every caller
        // checked `q`'s length.
        unsafe { avx2::forward::<WITH_INERTIAS>(model, data, q) };
        return true;
    }
    let _ = (model, data, q);
    false
}

/// World inertias of all bodies from the current body poses.
#[inline]
pub(crate) fn update_inertias(model: &Model, data: &mut Data) {
    for (k, b) in model.bodies.iter().enumerate() {
        data.y[k] =
            SpatialInertia::from_body(b.mass, &b.com, &b.inertia, &data.rot[k], &data.pos[k]);
    }
}

/// Body twists from `v` (after forward kinematics).
#[inline]
pub(crate) fn velocities_unchecked(model: &Model, data: &mut Data, v: &[f64]) {
    for (k, b) in model.bodies.iter().enumerate() {
        let sv = data.s[k].scale(v[k]);
        data.v[k] = if b.parent == NO_PARENT {
            sv
        } else {
            data.v[b.parent].add(&sv)
        };
    }
}

/// Forward kinematics plus body twists at `(q, q̇)`.
pub fn forward_kinematics_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<()> {
    data.check(model)?;
    model.check_q(q)?;
    check_vector("v", v, model.dof())?;
    fk_unchecked(model, data, q);
    velocities_unchecked(model, data, v);
    Ok(())
}

/// World rotation and position of frame `frame` from the body poses in `data` (after
/// [`forward_kinematics`]). Errors on a `Data` of another model or an unknown frame.
pub fn frame_rotation_position(
    model: &Model,
    data: &Data,
    frame: usize,
) -> Result<(Matrix3<f64>, Vector3<f64>)> {
    data.check(model)?;
    check_frame(model, frame)?;
    Ok(frame_unchecked(model, data, frame))
}

fn check_frame(model: &Model, frame: usize) -> Result<()> {
    if frame >= model.frames.len() {
        return Err(crate::error::Error::UnknownName {
            kind: "frame",
            name: format!("#{frame}"),
        });
    }
    Ok(())
}

/// [`frame_rotation_position`] for a frame index already checked.
#[inline]
pub(crate) fn frame_unchecked(
    model: &Model,
    data: &Data,
    frame: usize,
) -> (Matrix3<f64>, Vector3<f64>) {
    let f = &model.frames[frame];
    match f.body {
        None => (f.rot, f.pos),
        Some(b) => {
            let r = &data.rot[b];
            (r * f.rot, data.pos[b] + r * f.pos)
        }
    }
}

/// World pose of frame `frame` after [`forward_kinematics`]. Errors on a `Data` of
/// another model or an unknown frame.
pub fn frame_pose(model: &Model, data: &Data, frame: usize) -> Result<Isometry3<f64>> {
    let (r, p) = frame_rotation_position(model, data, frame)?;
    Ok(iso(&r, &p))
}

/// Fills `data.frame_rot` / `data.frame_pos` for every frame (after
/// [`forward_kinematics`]). Errors on a `Data` of another model. No dynamic memory
/// allocation.
pub fn update_frame_placements(model: &Model, data: &mut Data) -> Result<()> {
    data.check(model)?;
    for i in 0..model.frames.len() {
        let (r, p) = frame_unchecked(model, data, i);
        data.frame_rot[i] = r;
        data.frame_pos[i] = p;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vector kernel against the scalar code, on every bundled robot it runs on:
    /// poses, motion subspaces and world inertias, at the neutral and 19 random
    /// configurations each.
    #[test]
    fn vector_kernel_is_the_scalar_code() {
        for (name, model, qs) in crate::testing::vector_kernel_states() {
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            for q in qs {
                fk_inertias_unchecked(&model, &mut d1, &q);
                fk_scalar(&model, &mut d2, &q);
                update_inertias(&model, &mut d2);
                for k in 0..model.dof() {
                    let tol = 1e-14;
                    assert!((d1.rot[k] - d2.rot[k]).abs().max() < tol, "{name} rot {k}");
                    assert!((d1.pos[k] - d2.pos[k]).abs().max() < tol, "{name} pos {k}");
                    let (s1, s2) = (d1.s[k].to_vector6(), d2.s[k].to_vector6());
                    assert!((s1 - s2).abs().max() < tol, "{name} S {k}");
                    let (y1, y2) = (&d1.y[k], &d2.y[k]);
                    let scale = (y2.i.abs().max() + y2.m).max(1.0);
                    assert!((y1.m - y2.m).abs() <= tol * scale, "{name} m {k}");
                    assert!((y1.h - y2.h).abs().max() <= tol * scale, "{name} h {k}");
                    assert!((y1.i - y2.i).abs().max() <= tol * scale, "{name} I {k}");
                }
            }
        }
    }

    /// The support-chain vector kernel against the scalar one, on every robot of the
    /// vector-kernel tests, for the chain of every body: poses and motion subspaces.
    #[test]
    fn support_vector_kernel_is_the_scalar_code() {
        for (name, model, qs) in crate::testing::vector_kernel_states() {
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            for q in qs.iter().take(5) {
                for body in 0..model.nv() {
                    fk_support_unchecked(&model, &mut d1, q, body);
                    fk_support_scalar(&model, &mut d2, q, body);
                    for &k in &model.supports()[body] {
                        let tol = 1e-14;
                        assert!((d1.rot[k] - d2.rot[k]).abs().max() < tol, "{name} rot {k}");
                        assert!((d1.pos[k] - d2.pos[k]).abs().max() < tol, "{name} pos {k}");
                        let (s1, s2) = (d1.s[k].to_vector6(), d2.s[k].to_vector6());
                        assert!((s1 - s2).abs().max() < tol, "{name} S {k}");
                    }
                }
            }
        }
    }
}
