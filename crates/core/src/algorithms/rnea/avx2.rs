//! The vector twin of RNEA's sweep (AVX2 and FMA, x86-64), on the kinematics and world
//! inertias already in `data`: the same quantities in the same order of operations as
//! the scalar sweep of [`super`] up to the rounding of fused multiply-adds (the equality
//! test is in [`super`]). A spatial vector is two registers, `[x, y, z, 0]` each; the
//! parent's twist and acceleration stay in registers along a chain (reading them back
//! right after storing them stalls on store forwarding), as does a child's force on the
//! way back.

// `core::arch` intrinsics are `unsafe`: their only requirement is the CPU feature, which
// the dispatch point checks before calling in, plus in-bounds pointers, which every load
// and store takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::multi_axis_correction;
use crate::math::simd::lanes::*;
use crate::math::spatial::{Force, Motion};
use crate::model::{Model, NO_PARENT};

/// A spatial vector in registers: a motion `(ω, v₀)` or a force `(n₀, f)`.
#[derive(Clone, Copy)]
struct Sv {
    a: V,
    b: V,
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn motion(m: &Motion) -> Sv {
    Sv {
        a: vec3(&m.w),
        b: vec3(&m.v),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn force(f: &Force) -> Sv {
    Sv {
        a: vec3(&f.n),
        b: vec3(&f.f),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn store_motion(m: &mut Motion, x: Sv) {
    store_vec3(&mut m.w, x.a);
    store_vec3(&mut m.v, x.b);
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn store_force(f: &mut Force, x: Sv) {
    store_vec3(&mut f.n, x.a);
    store_vec3(&mut f.f, x.b);
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn sum(x: Sv, y: Sv) -> Sv {
    Sv {
        a: _mm256_add_pd(x.a, y.a),
        b: _mm256_add_pd(x.b, y.b),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn scaled(x: Sv, t: f64) -> Sv {
    let t = splat(t);
    Sv {
        a: _mm256_mul_pd(x.a, t),
        b: _mm256_mul_pd(x.b, t),
    }
}

/// `m₁ ×ₘ m₂ = (ω₁×ω₂, ω₁×v₂ + v₁×ω₂)` (`Motion::cross_motion`).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cross_motion(x: Sv, y: Sv) -> Sv {
    Sv {
        a: cross(x.a, y.a),
        b: _mm256_add_pd(cross(x.a, y.b), cross(x.b, y.a)),
    }
}

/// `m ×* f = (ω×n + v×f, ω×f)` (`Motion::cross_force`).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn cross_force(m: Sv, f: Sv) -> Sv {
    Sv {
        a: _mm256_add_pd(cross(m.a, f.a), cross(m.b, f.b)),
        b: cross(m.a, f.b),
    }
}

/// `Y m = (I₀ω + h×v, m v − h×ω)` (`SpatialInertia::mul_motion`); the entries of `ω`
/// broadcast across the lanes.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn mul_motion(y: &Inertia, x: Sv) -> Sv {
    let w0 = _mm256_permute4x64_pd(x.a, 0x00);
    let w1 = _mm256_permute4x64_pd(x.a, 0x55);
    let w2 = _mm256_permute4x64_pd(x.a, 0xAA);
    let iw = _mm256_fmadd_pd(
        y.i[2],
        w2,
        _mm256_fmadd_pd(y.i[1], w1, _mm256_mul_pd(y.i[0], w0)),
    );
    Sv {
        a: _mm256_add_pd(iw, cross(y.h, x.b)),
        b: _mm256_fmsub_pd(x.b, y.m, cross(y.h, x.a)),
    }
}

/// `m · f`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn dot(m: Sv, f: Sv) -> f64 {
    hsum(_mm256_fmadd_pd(m.a, f.a, _mm256_mul_pd(m.b, f.b)))
}

/// [`super::rnea_sweep`]: `data.tau` (and the bodies' twists, accelerations and forces)
/// from the kinematics and world inertias in `data`.
///
/// # Safety
/// The CPU has AVX2 and FMA; `v` and `a`, when given, have `model.dof()` entries.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn rnea_sweep(
    model: &Model,
    data: &mut Data,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    with_gravity: bool,
) {
    let zero = _mm256_setzero_pd();
    let base_acc = Sv {
        a: zero,
        b: if with_gravity {
            vec3(&(-model.gravity))
        } else {
            zero
        },
    };
    let none = Sv { a: zero, b: zero };
    let one_axis = model.nq == model.bodies.len();
    let (mut prev, mut prev_v, mut prev_a) = (NO_PARENT, none, none);
    for (k, b) in model.bodies.iter().enumerate() {
        let (vp, ap) = if b.parent == NO_PARENT {
            (none, base_acc)
        } else if b.parent == prev {
            (prev_v, prev_a)
        } else {
            (motion(&data.v[b.parent]), motion(&data.a[b.parent]))
        };
        let s = motion(&data.s[k]);
        let (vel, mut acc) = match v {
            Some(v) => {
                let sv = scaled(s, v[k]);
                let vel = sum(vp, sv);
                (vel, sum(ap, cross_motion(vel, sv)))
            }
            None => (vp, ap),
        };
        store_motion(&mut data.v[k], vel);
        if let (false, Some(v)) = (one_axis, v) {
            if let Some(c) = multi_axis_correction(model, data, k, v) {
                acc = sum(acc, motion(&c));
            }
        }
        if let Some(a) = a {
            acc = sum(acc, scaled(s, a[k]));
        }
        store_motion(&mut data.a[k], acc);
        (prev, prev_v, prev_a) = (k, vel, acc);
        if b.massless {
            // No inertia, no force (the axis bodies of a multi-axis joint but its last).
            data.f[k] = Force::zero();
            continue;
        }
        let y = load_inertia(&data.y[k]);
        let mut f = mul_motion(&y, acc);
        if v.is_some() {
            f = sum(f, cross_force(vel, mul_motion(&y, vel)));
        }
        store_force(&mut data.f[k], f);
    }
    // From the leaves: τₖ = Sₖ · fₖ, the force handed to the parent — in registers to
    // the body just before, its parent in a chain.
    let (mut carry, mut carry_to) = (none, NO_PARENT);
    for k in (0..model.dof()).rev() {
        let mut f = force(&data.f[k]);
        if carry_to == k {
            f = sum(f, carry);
            store_force(&mut data.f[k], f);
        }
        let mut tau = dot(motion(&data.s[k]), f);
        if let Some(a) = a {
            // The rotor's reflected inertia (armature) acts on its joint alone.
            tau += model.bodies[k].armature * a[k];
        }
        data.tau[k] = tau;
        let p = model.bodies[k].parent;
        if p != NO_PARENT && p + 1 == k {
            (carry, carry_to) = (f, p);
        } else {
            carry_to = NO_PARENT;
            if p != NO_PARENT {
                let fp = sum(force(&data.f[p]), f);
                store_force(&mut data.f[p], fp);
            }
        }
    }
}
