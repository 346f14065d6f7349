//! The vector twin of ABA's second pass, the articulated inertias from the leaves
//! (AVX2 and FMA, x86-64): the same quantities in the same order as the scalar pass of
//! [`super`] up to the rounding of fused multiply-adds (the equality test is in
//! [`super`]). A 6-vector is a register of its first four numbers and a half register
//! of the last two; a 6×6 matrix (column-major) six such columns.

// `core::arch` intrinsics are `unsafe`: their only requirement is the CPU feature, which
// the dispatch point checks before calling in, plus in-bounds pointers, which every load
// and store takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use nalgebra::Matrix6;

use super::singular_pivot;
use crate::algorithms::data::Data;
use crate::model::{Model, NO_PARENT};

/// A 6-vector in registers: numbers 0–3 and 4–5.
#[derive(Clone, Copy)]
struct V6 {
    lo: __m256d,
    hi: __m128d,
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn load6(p: &[f64; 6]) -> V6 {
    // SAFETY: six numbers.
    unsafe {
        V6 {
            lo: _mm256_loadu_pd(p.as_ptr()),
            hi: _mm_loadu_pd(p.as_ptr().add(4)),
        }
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn store6(p: &mut [f64; 6], x: V6) {
    // SAFETY: six numbers.
    unsafe {
        _mm256_storeu_pd(p.as_mut_ptr(), x.lo);
        _mm_storeu_pd(p.as_mut_ptr().add(4), x.hi);
    }
}

/// `a + x b`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn axpy(a: V6, x: f64, b: V6) -> V6 {
    V6 {
        lo: _mm256_fmadd_pd(_mm256_set1_pd(x), b.lo, a.lo),
        hi: _mm_fmadd_pd(_mm_set1_pd(x), b.hi, a.hi),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn add6(a: V6, b: V6) -> V6 {
    V6 {
        lo: _mm256_add_pd(a.lo, b.lo),
        hi: _mm_add_pd(a.hi, b.hi),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
fn dot6(a: V6, b: V6) -> f64 {
    let p = _mm256_mul_pd(a.lo, b.lo);
    let s = _mm_add_pd(_mm256_castpd256_pd128(p), _mm256_extractf128_pd(p, 1));
    let s = _mm_fmadd_pd(a.hi, b.hi, s);
    _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
}

/// The columns of a 6×6 matrix.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn columns(m: &Matrix6<f64>) -> [V6; 6] {
    let c = |j: usize| {
        let col: &[f64; 6] = m.as_slice()[6 * j..6 * j + 6].try_into().expect("six");
        load6(col)
    };
    [c(0), c(1), c(2), c(3), c(4), c(5)]
}

/// `M x` from the columns of `M`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn mul(m: &[V6; 6], x: &[f64; 6]) -> V6 {
    let mut r = V6 {
        lo: _mm256_mul_pd(_mm256_set1_pd(x[0]), m[0].lo),
        hi: _mm_mul_pd(_mm_set1_pd(x[0]), m[0].hi),
    };
    for j in 1..6 {
        r = axpy(r, x[j], m[j]);
    }
    r
}

/// [`super`]'s pass 2: `data.uu`, `data.dd`, `data.u` of every joint, and each body's
/// articulated inertia and bias force handed to its parent. `Err(k)` names the joint
/// whose pivot is singular ([`singular_pivot`]), with `d` its value.
///
/// # Safety
/// The CPU has AVX2 and FMA; `tau` has `model.dof()` entries.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn articulated_pass(
    model: &Model,
    data: &mut Data,
    tau: &[f64],
) -> Result<(), (usize, f64)> {
    for k in (0..model.dof()).rev() {
        let s: [f64; 6] = data.s[k].to_vector6().into();
        let ia = columns(&data.ia[k]);
        let u = mul(&ia, &s);
        let sv = load6(&s);
        // The armature adds to the joint's own inertia, not to the body's.
        let d = dot6(sv, u) + model.bodies[k].armature;
        if singular_pivot(d, &data.ia[k]) {
            return Err((k, d));
        }
        let pa = load6(data.pa[k].as_slice().try_into().expect("six"));
        let uk = tau[k] - dot6(sv, pa);
        store6(data.uu[k].as_mut_slice().try_into().expect("six"), u);
        data.dd[k] = d;
        data.u[k] = uk;
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            let inv_d = 1.0 / d;
            // Iᴬ − u uᵀ/d, column by column (column j less u · u_j/d), into the
            // parent's, and the bias force handed up: pᴬ + (Iᴬ − u uᵀ/d) c + u uₖ/d.
            let mut uj = [0.0; 6];
            store6(&mut uj, u);
            let c: [f64; 6] = data.c[k].to_vector6().into();
            let mut pa_up = axpy(pa, uk * inv_d, u);
            let parent: &mut [f64] = data.ia[p].as_mut_slice();
            for j in 0..6 {
                let col = axpy(ia[j], -uj[j] * inv_d, u);
                pa_up = axpy(pa_up, c[j], col);
                let dst: &mut [f64; 6] = (&mut parent[6 * j..6 * j + 6]).try_into().expect("six");
                let sum = add6(load6(dst), col);
                store6(dst, sum);
            }
            let dst: &mut [f64; 6] = data.pa[p].as_mut_slice().try_into().expect("six");
            let sum = add6(load6(dst), pa_up);
            store6(dst, sum);
        }
    }
    Ok(())
}
