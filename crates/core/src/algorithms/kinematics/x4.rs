//! Forward kinematics of four configurations at once (structure of arrays, one lane per
//! configuration, [`crate::math::simd::x4`]): the bodies' poses, motion subspaces and
//! world inertias, what the batch kernels start from. The scalar code's expressions
//! (`body_pose`, `multi_axis_pose`, `SpatialInertia::from_body` of [`super`]) lane by
//! lane, with fused multiply-adds; run only with AVX2 and FMA (`super::super::batch`
//! checks). The batch equality tests are in [`crate::algorithms::batch`].
//!
//! Four independent chains of bodies run side by side, so the sweep is bound by
//! throughput, not by the latency of one body's pose waiting on its parent's, which is
//! what bounds the single call.

use nalgebra::{Matrix3, Vector3};

use crate::math::simd::x4::*;
use crate::math::spatial::unit_pair;
use crate::model::{JointKind, Model, NO_PARENT};

/// A world spatial inertia of four computations: the symmetric `I₀` (entries `00, 01,
/// 02, 11, 12, 22`), `h = m c` and the mass.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Inertia4 {
    pub(crate) i: [X4; 6],
    pub(crate) h: V3,
    pub(crate) m: X4,
}

impl Inertia4 {
    /// `self + o`.
    #[inline(always)]
    pub(crate) fn add(&self, o: &Inertia4) -> Inertia4 {
        Inertia4 {
            i: [
                self.i[0] + o.i[0],
                self.i[1] + o.i[1],
                self.i[2] + o.i[2],
                self.i[3] + o.i[3],
                self.i[4] + o.i[4],
                self.i[5] + o.i[5],
            ],
            h: add3(&self.h, &o.h),
            m: self.m + o.m,
        }
    }

    /// `I₀ ω + h × v₀` and `m v₀ − h × ω` (`SpatialInertia::mul_motion`).
    #[inline(always)]
    pub(crate) fn mul_motion(&self, w: &V3, v: &V3) -> (V3, V3) {
        let i = &self.i;
        let iw = [
            i[2].mul_add(w[2], i[1].mul_add(w[1], i[0] * w[0])),
            i[4].mul_add(w[2], i[3].mul_add(w[1], i[1] * w[0])),
            i[5].mul_add(w[2], i[4].mul_add(w[1], i[2] * w[0])),
        ];
        let hv = cross3(&self.h, v);
        let hw = cross3(&self.h, w);
        (
            add3(&iw, &hv),
            [
                v[0].mul_add(self.m, -hw[0]),
                v[1].mul_add(self.m, -hw[1]),
                v[2].mul_add(self.m, -hw[2]),
            ],
        )
    }
}

/// One body's lanes: its world pose, the motion subspace of its joint axis and its
/// world inertia, side by side so that a sweep reads a body in one place.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Body4 {
    /// World rotation.
    pub(crate) rot: M3,
    /// World position of the origin.
    pub(crate) pos: V3,
    /// World motion subspace `(ω, v₀)` of the joint axis.
    pub(crate) s: Sv,
    /// World inertia.
    pub(crate) y: Inertia4,
}

/// The per-body lanes of four configurations' forward kinematics (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Poses4 {
    /// Each body's lanes, in the model's order.
    pub(crate) body: Vec<Body4>,
    /// The one-axis joints' angles (or prismatic positions) by sine/cosine slot
    /// (`Model::trig_slot`), four lanes each, then their sines and cosines.
    angles: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Poses4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nv();
        let slots = 4 * model.trig_q.len();
        Self {
            body: vec![Body4::default(); n],
            angles: vec![0.0; slots],
            sin: vec![0.0; slots],
            cos: vec![0.0; slots],
        }
    }
}

/// Forward kinematics and world inertias of the four configurations `qs` (each of length
/// `model.nq`, checked by the caller) into `p`. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn forward4(model: &Model, p: &mut Poses4, qs: [&[f64]; 4]) {
    let slots = &model.trig_q;
    let angles = &mut p.angles[..4 * slots.len()];
    if model.nq == slots.len() && slots.len() == model.bodies.len() {
        // One coordinate per body: slot `s` is `q[s]`, four rows turned into lanes.
        gather_rows(
            qs,
            slots.len(),
            #[inline(always)]
            |s, x| angles[4 * s..4 * s + 4].copy_from_slice(&x.to_array()),
        );
    } else {
        for (lanes, &i) in angles.chunks_exact_mut(4).zip(slots) {
            for l in 0..4 {
                lanes[l] = qs[l][i as usize];
            }
        }
    }
    sin_cos_lanes(p, 4 * slots.len());
    // Continuous joints: their (cos, sin) pairs as they are.
    for &(s, i) in &model.trig_continuous {
        let (s, i) = (4 * s as usize, i as usize);
        for l in 0..4 {
            (p.cos[s + l], p.sin[s + l]) = unit_pair(qs[l][i], qs[l][i + 1]);
        }
    }
    for k in 0..model.bodies.len() {
        let (rot, pos, w, v) = pose4(model, p, qs, k, model.trig_slot[k] as usize);
        let b = &model.bodies[k];
        let y = if b.massless {
            Inertia4::default()
        } else {
            world_inertia(b.mass, &b.com, &b.inertia, &rot, &pos)
        };
        p.body[k] = Body4 {
            rot,
            pos,
            s: [w, v],
            y,
        };
    }
}

/// Forward kinematics of the four configurations `qs` along `chain` only (a support
/// chain, root first: each body's parent before it), poses and motion subspaces, no
/// inertias: the lanes of `super::fk_support_unchecked`. The chain's one-axis positions
/// take the first slots of the sine/cosine lanes, in chain order, so a short chain of a
/// large tree computes only its own. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn forward4_chain(model: &Model, p: &mut Poses4, qs: [&[f64]; 4], chain: &[usize]) {
    let mut slots = 0;
    for &k in chain {
        let b = &model.bodies[k];
        if b.multi.is_none() {
            for l in 0..4 {
                p.angles[4 * slots + l] = qs[l][b.q_index];
            }
            slots += 1;
        }
    }
    sin_cos_lanes(p, 4 * slots);
    let mut slot = 0;
    for &k in chain {
        let b = &model.bodies[k];
        if b.multi.is_some() {
            let (rot, pos, w, v) = pose4(model, p, qs, k, 0);
            let body = &mut p.body[k];
            (body.rot, body.pos, body.s) = (rot, pos, [w, v]);
            continue;
        }
        if b.continuous {
            let s = 4 * slot;
            for l in 0..4 {
                (p.cos[s + l], p.sin[s + l]) = unit_pair(qs[l][b.q_index], qs[l][b.q_index + 1]);
            }
        }
        let (rot, pos, w, v) = pose4(model, p, qs, k, slot);
        let body = &mut p.body[k];
        (body.rot, body.pos, body.s) = (rot, pos, [w, v]);
        slot += 1;
    }
}

/// Body `k`'s world rotation, position and motion subspace `(ω, v₀)` in lanes, from its
/// parent's lanes in `p.body` and, for a one-axis joint, the sine, cosine and position
/// lanes of sine/cosine slot `slot` (not read for a multi-axis joint's axis bodies,
/// which read `qs`).
#[inline(always)]
fn pose4(model: &Model, p: &Poses4, qs: [&[f64]; 4], k: usize, slot: usize) -> (M3, V3, V3, V3) {
    let b = &model.bodies[k];
    let (m, p0) = if b.parent == NO_PARENT {
        (splat_m3(&b.tree_rot), splat3(&b.tree_pos))
    } else {
        let parent = &p.body[b.parent];
        let (rp, pp) = (&parent.rot, &parent.pos);
        let m = if b.tree_rot_identity {
            *rp
        } else {
            mat_mat_const(rp, &b.tree_rot)
        };
        (m, add3(pp, &mat_vec_const(rp, &b.tree_pos)))
    };
    if let Some((kind, at)) = b.multi {
        // An axis body of a multi-axis joint (`super::joint_transform`): the first
        // takes the joint's transform, each lane's own.
        let (rot, pos) = if at == 0 {
            let (r, t) = joint_local4(kind, qs, b.q_index);
            (mat_mat(&m, &r), add3(&p0, &mat_vec(&m, &t)))
        } else {
            (m, p0)
        };
        let a = rot[b.axis as usize];
        if b.prismatic {
            (rot, pos, [X4::zero(); 3], a)
        } else {
            (rot, pos, a, cross3(&pos, &a))
        }
    } else {
        let axis = m[2];
        let slot = 4 * slot;
        if b.prismatic {
            let x = X4::load(&p.angles, slot);
            let pos = arr3(
                #[inline(always)]
                |i| axis[i].mul_add(x, p0[i]),
            );
            (m, pos, [X4::zero(); 3], axis)
        } else {
            let (s, c) = (X4::load(&p.sin, slot), X4::load(&p.cos, slot));
            let c0 = arr3(
                #[inline(always)]
                |i| m[0][i].mul_add(c, m[1][i] * s),
            );
            let c1 = arr3(
                #[inline(always)]
                |i| m[1][i].mul_add(c, -(m[0][i] * s)),
            );
            ([c0, c1, axis], p0, axis, cross3(&p0, &axis))
        }
    }
}

/// `super::joint_transform::joint_local` lane by lane: the child frame `(R, t)` of a
/// floating, planar or spherical joint whose coordinates start at `q_index` of each
/// row, the quaternion (or the `(cos θ, sin θ)` pair) normalized as there.
#[inline(always)]
fn joint_local4(kind: JointKind, qs: [&[f64]; 4], q_index: usize) -> (M3, V3) {
    // Coordinate `i` of the four rows.
    #[inline(always)]
    fn lanes(qs: [&[f64]; 4], i: usize) -> X4 {
        X4::from_array([qs[0][i], qs[1][i], qs[2][i], qs[3][i]])
    }
    let g = |i| lanes(qs, i);
    let q = q_index;
    match kind {
        JointKind::Floating | JointKind::Spherical => {
            let (t, u) = if kind == JointKind::Floating {
                ([g(q), g(q + 1), g(q + 2)], q + 3)
            } else {
                ([X4::zero(); 3], q)
            };
            let (x, y, z, w) = (g(u), g(u + 1), g(u + 2), g(u + 3));
            // The usual products scaled by 2/|q|².
            let s = X4::splat(2.0) / w.mul_add(w, z.mul_add(z, y.mul_add(y, x * x)));
            let (xs, ys, zs) = (x * s, y * s, z * s);
            let (wx, wy, wz) = (w * xs, w * ys, w * zs);
            let (xx, xy, xz) = (x * xs, x * ys, x * zs);
            let (yy, yz, zz) = (y * ys, y * zs, z * zs);
            let one = X4::splat(1.0);
            let r = [
                [one - (yy + zz), xy + wz, xz - wy],
                [xy - wz, one - (xx + zz), yz + wx],
                [xz + wy, yz - wx, one - (xx + yy)],
            ];
            (r, t)
        }
        _ => {
            let (c, s) = (g(q + 2), g(q + 3));
            let n = c.mul_add(c, s * s).sqrt();
            let (c, s) = (c / n, s / n);
            let (zero, one) = (X4::zero(), X4::splat(1.0));
            (
                [[c, s, zero], [-s, c, zero], [zero, zero, one]],
                [g(q), g(q + 1), zero],
            )
        }
    }
}

/// The sines and cosines of the first `used` angle lanes (a multiple of 4): by the
/// vector sin/cos with AVX2 and FMA, else one by one.
#[inline(always)]
#[allow(unsafe_code)] // the call into the vector sin/cos (see its SAFETY)
fn sin_cos_lanes(p: &mut Poses4, used: usize) {
    let (angles, sin, cos) = (&p.angles[..used], &mut p.sin[..used], &mut p.cos[..used]);
    #[cfg(target_arch = "x86_64")]
    if crate::math::simd::available() {
        // SAFETY: `available` checked AVX2 and FMA; the three slices are `used` long,
        // a multiple of 4.
        unsafe { crate::math::sincos::avx2::sin_cos_all(angles, sin, cos) };
        return;
    }
    for ((&x, s), c) in angles.iter().zip(sin).zip(cos) {
        (*s, *c) = crate::math::sincos::sin_cos(x);
    }
}

/// `SpatialInertia::from_body` lane by lane: `c = p + R c_b`, `I₀ = R I_b Rᵀ + m(|c|² 1 −
/// c cᵀ)`, `h = m c`.
#[inline(always)]
fn world_inertia(mass: f64, com: &Vector3<f64>, ic: &Matrix3<f64>, r: &M3, p: &V3) -> Inertia4 {
    let rc = mat_vec_const(r, com);
    let c = add3(p, &rc);
    let t = mat_mat_const(r, ic);
    // (T Rᵀ)ᵢⱼ = Σₖ Tᵢₖ Rⱼₖ.
    #[inline(always)]
    fn e(t: &M3, r: &M3, i: usize, j: usize) -> X4 {
        t[2][i].mul_add(r[2][j], t[1][i].mul_add(r[1][j], t[0][i] * r[0][j]))
    }
    let (x, y, z) = (c[0], c[1], c[2]);
    let (mx, my, mz) = (x * mass, y * mass, z * mass);
    Inertia4 {
        i: [
            mz.mul_add(z, my.mul_add(y, e(&t, r, 0, 0))),
            e(&t, r, 0, 1) - mx * y,
            e(&t, r, 0, 2) - mx * z,
            mz.mul_add(z, mx.mul_add(x, e(&t, r, 1, 1))),
            e(&t, r, 1, 2) - my * z,
            my.mul_add(y, mx.mul_add(x, e(&t, r, 2, 2))),
        ],
        h: [mx, my, mz],
        m: X4::splat(mass),
    }
}
