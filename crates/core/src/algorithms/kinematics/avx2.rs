//! The vector twin of forward kinematics (AVX2 and FMA, x86-64): the bodies' poses and
//! motion subspaces and, with `WITH_INERTIAS`, their world inertias `data.y`, in one
//! sweep. The same quantities in the same order of operations as the scalar code of
//! [`super`] up to the rounding of fused multiply-adds (≲ 1e-15 relative; the equality
//! test is in [`super`]). Every joint kind: the axis bodies of a multi-axis joint
//! (floating, planar, spherical; a few per model, at the root for a floating base) take
//! their joint's transform from `super::joint_transform`, the rest the vector code.
//!
//! The rotated inertia `R I_c Rᵀ` broadcasts the entries of `R` from memory (a load, not
//! a shuffle) out of an aligned copy of the rotation just stored (`data.rot4`).

// `core::arch` intrinsics are `unsafe`: their only requirement is the CPU feature, which
// the dispatch point checks before calling in, plus in-bounds pointers, which every load
// and store takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use nalgebra::{Matrix3, Vector3};

use super::joint_transform::joint_local;
use crate::algorithms::data::Data;
use crate::math::simd::lanes::*;
use crate::math::simd::Columns;
use crate::math::sincos::avx2::sin_cos_all;
use crate::math::spatial::{Motion, SpatialInertia};
use crate::model::{Model, NO_PARENT};

/// Forward kinematics of `q` into `data` (poses, motion subspaces; with `WITH_INERTIAS`
/// also `data.rot4` and the world inertias `data.y`).
///
/// # Safety
/// The CPU has AVX2 and FMA; `q.len() == model.nq`.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward<const WITH_INERTIAS: bool>(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.bodies.len();
    if model.nq == n {
        // One coordinate per body: `q` itself.
        sin_cos_all(q, &mut data.sin, &mut data.cos);
        let (out, t) = Out::of(n, data);
        let (sin, cos) = (&t.sin[..n], &t.cos[..n]);
        sweep::<WITH_INERTIAS>(
            model,
            out,
            q,
            0..n,
            #[inline(always)]
            |_, k| (sin[k], cos[k], q[k]),
        );
        return;
    }
    // Else each one-axis body's position gathered into its slot (`Model::trig_slot`;
    // a multi-axis joint's axis bodies have none, their pose reads `q`), continuous
    // joints' (cos, sin) pairs read as they are.
    let slots = &model.trig_q;
    for (a, &i) in data.angles.iter_mut().zip(slots) {
        *a = q[i as usize];
    }
    sin_cos_all(&data.angles[..slots.len()], &mut data.sin, &mut data.cos);
    for &(s, i) in &model.trig_continuous {
        let (s, i) = (s as usize, i as usize);
        (data.cos[s], data.sin[s]) = crate::math::spatial::unit_pair(q[i], q[i + 1]);
    }
    let trig_slot = &model.trig_slot[..n];
    let (out, t) = Out::of(n, data);
    let (sin, cos, angles) = (t.sin, t.cos, t.angles);
    sweep::<WITH_INERTIAS>(
        model,
        out,
        q,
        0..n,
        #[inline(always)]
        |_, k| {
            let s = trig_slot[k] as usize;
            (sin[s], cos[s], angles[s])
        },
    );
}

/// What a sweep writes for each body (`Data`'s arrays of that name), each cut to the
/// model's bodies: a body index below that length, which the full sweep's `0..n` is, is
/// then seen to be in bounds without a check.
struct Out<'a> {
    rot: &'a mut [Matrix3<f64>],
    pos: &'a mut [Vector3<f64>],
    s: &'a mut [Motion],
    rot4: &'a mut [Columns],
    y: &'a mut [SpatialInertia],
}

impl<'a> Out<'a> {
    /// `data`'s arrays, the first `n` entries of each, beside what the sweep's `trig`
    /// reads.
    #[inline(always)]
    fn of(n: usize, data: &'a mut Data) -> (Self, Trig<'a>) {
        let Data {
            rot,
            pos,
            s,
            rot4,
            y,
            sin,
            cos,
            angles,
            chain_slot,
            ..
        } = data;
        let out = Self {
            rot: &mut rot[..n],
            pos: &mut pos[..n],
            s: &mut s[..n],
            rot4: &mut rot4[..n],
            y: &mut y[..n],
        };
        let trig = Trig {
            sin,
            cos,
            angles,
            chain_slot,
        };
        (out, trig)
    }
}

/// The sines, cosines, positions and chain slots a sweep's `trig` reads.
struct Trig<'a> {
    sin: &'a [f64],
    cos: &'a [f64],
    angles: &'a [f64],
    chain_slot: &'a [usize],
}

/// The poses (and with `WITH_INERTIAS` the world inertias) of `bodies` into `data`, in an
/// order where each body's parent comes before it, from the joint of the `i`-th, body `k`:
/// `trig(i, k) = (sin, cos, x)`, the sine and cosine of a revolute or continuous
/// joint, a prismatic joint's position (not asked for a multi-axis joint's axis bodies,
/// which read `q`).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn sweep<const WITH_INERTIAS: bool>(
    model: &Model,
    data: Out<'_>,
    q: &[f64],
    bodies: impl Iterator<Item = usize>,
    trig: impl Fn(usize, usize) -> (f64, f64, f64),
) {
    let model_bodies = &model.bodies[..data.rot.len()];
    let zero = _mm256_setzero_pd();
    // The previous body's pose stays in registers: in a chain it is the parent.
    let mut prev = NO_PARENT;
    let mut prev_rot = [zero; 3];
    let mut prev_pos = zero;
    for (i, k) in bodies.enumerate() {
        let b = &model_bodies[k];
        let (m, p0) = if b.parent == NO_PARENT {
            (mat3(&b.tree_rot), vec3(&b.tree_pos))
        } else {
            let (rp, pp) = if b.parent == prev {
                (prev_rot, prev_pos)
            } else {
                (mat3(&data.rot[b.parent]), vec3(&data.pos[b.parent]))
            };
            let m = if b.tree_rot_identity {
                rp
            } else {
                mat_mul(&rp, &b.tree_rot)
            };
            let t = &b.tree_pos;
            (m, _mm256_add_pd(pp, combine(&rp, t.x, t.y, t.z)))
        };
        let axis = m[2];
        let (rot, pos, w, v) = if let Some((kind, at)) = b.multi {
            // An axis body of a multi-axis joint (`super::joint_transform::multi_axis_pose`):
            // the first takes the joint's transform, applied here in registers (a round
            // trip of the placement through memory would stall on store forwarding).
            let (rot, pos) = if at == 0 {
                let (r, t) = joint_local(kind, &q[b.q_index..b.q_index + kind.nq()]);
                (
                    mat_mul(&m, &r),
                    _mm256_add_pd(p0, combine(&m, t.x, t.y, t.z)),
                )
            } else {
                (m, p0)
            };
            let a = rot[b.axis as usize];
            if b.prismatic {
                (rot, pos, zero, a)
            } else {
                (rot, pos, a, cross(pos, a))
            }
        } else if b.prismatic {
            let (_, _, x) = trig(i, k);
            (m, _mm256_fmadd_pd(axis, splat(x), p0), zero, axis)
        } else {
            // Rz(q) turns the first two columns; the axis column stays.
            let (sin, cos, _) = trig(i, k);
            let (s, c) = (splat(sin), splat(cos));
            let c0 = _mm256_fmadd_pd(m[0], c, _mm256_mul_pd(m[1], s));
            let c1 = _mm256_fmsub_pd(m[1], c, _mm256_mul_pd(m[0], s));
            ([c0, c1, axis], p0, axis, cross(p0, axis))
        };
        store_mat3(&mut data.rot[k], &rot);
        store_vec3(&mut data.pos[k], pos);
        let sk: &mut Motion = &mut data.s[k];
        store_vec3(&mut sk.w, w);
        store_vec3(&mut sk.v, v);
        if WITH_INERTIAS {
            let cols = &mut data.rot4[k];
            // SAFETY: `Columns` is 32-byte aligned, three times four numbers.
            unsafe {
                _mm256_store_pd(cols.0[0].as_mut_ptr(), rot[0]);
                _mm256_store_pd(cols.0[1].as_mut_ptr(), rot[1]);
                _mm256_store_pd(cols.0[2].as_mut_ptr(), rot[2]);
            }
            if b.massless {
                data.y[k] = SpatialInertia::zero();
            } else {
                let y = world_inertia(b.mass, &b.com, &b.inertia, &rot, &data.rot4[k], pos);
                store_inertia(&mut data.y[k], &y);
            }
        }
        prev = k;
        prev_rot = rot;
        prev_pos = pos;
    }
}

/// Forward kinematics of the support chain of `body` only (root first; poses and motion
/// subspaces): the vector twin of `super::fk_support_unchecked`.
///
/// # Safety
/// The CPU has AVX2 and FMA; `q.len() == model.nq`; `body < model.nv()`.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward_support(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    // The chain's one-axis positions, in chain order, through the vector sin/cos (a
    // free-flyer's six axis bodies take no lanes), continuous joints' (cos, sin) pairs
    // read as they are — as `forward` does; `data.chain_slot[i]` is the slot of the
    // chain's i-th body.
    let chain = &model.supports()[body];
    let mut slots = 0;
    for (i, &k) in chain.iter().enumerate() {
        let b = &model.bodies[k];
        if b.multi.is_none() {
            data.angles[slots] = q[b.q_index];
            data.chain_slot[i] = slots;
            slots += 1;
        }
    }
    sin_cos_all(&data.angles[..slots], &mut data.sin, &mut data.cos);
    if !model.trig_continuous.is_empty() {
        for (i, &k) in chain.iter().enumerate() {
            let b = &model.bodies[k];
            if b.continuous {
                let s = data.chain_slot[i];
                (data.cos[s], data.sin[s]) =
                    crate::math::spatial::unit_pair(q[b.q_index], q[b.q_index + 1]);
            }
        }
    }
    let (out, t) = Out::of(model.bodies.len(), data);
    sweep::<false>(
        model,
        out,
        q,
        chain.iter().copied(),
        #[inline(always)]
        |i, _| {
            let s = t.chain_slot[i];
            (t.sin[s], t.cos[s], t.angles[s])
        },
    );
}

/// `SpatialInertia::from_body`: `c = p + R c_b`, `I₀ = R I_b Rᵀ + m(|c|² 1 − c cᵀ)`,
/// `h = m c`. `rc` is the aligned copy of `r`, whose entries are broadcast from memory.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn world_inertia(
    mass: f64,
    com: &Vector3<f64>,
    ic: &Matrix3<f64>,
    r: &[V; 3],
    rc: &Columns,
    p: V,
) -> Inertia {
    let c = _mm256_add_pd(p, combine(r, com.x, com.y, com.z));
    // T = R I_b, then column j of T Rᵀ is Σᵢ Tᵢ R[j, i].
    let t = mat_mul(r, ic);
    let e = &rc.0;
    let rot = |j: usize| combine(&t, e[0][j], e[1][j], e[2][j]);
    let m = splat(mass);
    let h = _mm256_mul_pd(m, c);
    // m(|c|² 1 − c cᵀ): off the diagonal −(m cⱼ) cᵢ; on it m Σᵢ≠ⱼ cᵢ² (the sum of the
    // two other squares, as the scalar code: |c|² − cⱼ² would cancel when cⱼ
    // dominates).
    let d = _mm256_mul_pd(h, c);
    let diag = _mm256_add_pd(yzx(d), _mm256_permute4x64_pd(d, 0b11_01_00_10));
    let mut hc = [0.0; 4];
    // SAFETY: four numbers.
    unsafe { _mm256_storeu_pd(hc.as_mut_ptr(), h) };
    let col = |j: usize| {
        let r = rot(j);
        let off = _mm256_fnmadd_pd(splat(hc[j]), c, r);
        let on = _mm256_add_pd(r, diag);
        match j {
            0 => _mm256_blend_pd(off, on, 0b001),
            1 => _mm256_blend_pd(off, on, 0b010),
            _ => _mm256_blend_pd(off, on, 0b100),
        }
    };
    Inertia {
        i: [col(0), col(1), col(2)],
        h,
        m,
    }
}
