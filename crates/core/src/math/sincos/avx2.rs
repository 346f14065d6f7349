//! The vector twin of [`super::sin_cos`] (AVX2 and FMA, x86-64): four angles a
//! register, the same operations in the same order as the scalar code, so the same bits
//! (its test is in [`super`]).

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use crate::math::simd::lanes::{first_lanes, splat, V};

/// `k_sin` of [`crate::math::sincos`], lane by lane, the same operations in the same order
/// (no fused multiply-adds), so the same bits.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn k_sin4(x: V, y: V) -> V {
    use crate::math::sincos::{S1, S2, S3, S4, S5, S6};
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let z = mul(x, x);
    let w = mul(z, z);
    let r = add(
        add(splat(S2), mul(z, add(splat(S3), mul(z, splat(S4))))),
        mul(mul(z, w), add(splat(S5), mul(z, splat(S6)))),
    );
    let v = mul(z, x);
    let inner = sub(mul(z, sub(mul(splat(0.5), y), mul(v, r))), y);
    sub(x, sub(inner, mul(v, splat(S1))))
}

/// `k_cos` of [`crate::math::sincos`], lane by lane (see [`k_sin4`]).
#[inline]
#[target_feature(enable = "avx2,fma")]
fn k_cos4(x: V, y: V) -> V {
    use crate::math::sincos::{C1, C2, C3, C4, C5, C6};
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let z = mul(x, x);
    let w = mul(z, z);
    let r = add(
        mul(z, add(splat(C1), mul(z, add(splat(C2), mul(z, splat(C3)))))),
        mul(
            mul(w, w),
            add(splat(C4), mul(z, add(splat(C5), mul(z, splat(C6))))),
        ),
    );
    let hz = mul(splat(0.5), z);
    let w = sub(splat(1.0), hz);
    add(
        w,
        add(sub(sub(splat(1.0), w), hz), sub(mul(z, r), mul(x, y))),
    )
}

/// The biased exponent of each lane.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn exponent4(x: V) -> __m256i {
    _mm256_and_si256(
        _mm256_srli_epi64(_mm256_castpd_si256(x), 52),
        _mm256_set1_epi64x(0x7ff),
    )
}

/// `(sin, cos)` of four angles, the same bits as [`crate::math::sincos::sin_cos`] of each:
/// its first Cody–Waite step and polynomials. `None` when a lane needs more (an angle
/// within 2⁻¹⁶ relative of a nonzero multiple of π/2, ≥ 1,647,099 or NaN); the caller
/// then takes the scalar code for the four.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn sin_cos4(x: V) -> Option<(V, V)> {
    use crate::math::sincos::{INVPIO2, PIO2_1, PIO2_1T, TOINT};
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let sign = splat(-0.0);
    let ax = _mm256_andnot_pd(sign, x);
    if _mm256_movemask_pd(_mm256_cmp_pd(ax, splat(1_647_099.0), _CMP_NLT_UQ)) != 0 {
        return None;
    }
    // |x| ≤ π/4 takes the polynomials directly: n = 0, y0 = x, y1 = 0.
    let small = _mm256_cmp_pd(ax, splat(std::f64::consts::FRAC_PI_4), _CMP_LE_OQ);
    let t = add(mul(x, splat(INVPIO2)), splat(TOINT));
    let f = _mm256_andnot_pd(small, sub(t, splat(TOINT)));
    // t = 1.5·2⁵² + n holds n mod 4 in its two lowest bits.
    let quadrant = _mm256_andnot_si256(
        _mm256_castpd_si256(small),
        _mm256_and_si256(_mm256_castpd_si256(t), _mm256_set1_epi64x(3)),
    );
    let r = sub(x, mul(f, splat(PIO2_1)));
    let w = mul(f, splat(PIO2_1T));
    let y0 = sub(r, w);
    let lost = _mm256_sub_epi64(exponent4(x), exponent4(y0));
    if _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpgt_epi64(
        lost,
        _mm256_set1_epi64x(16),
    ))) != 0
    {
        return None;
    }
    let y1 = sub(sub(r, y0), w);
    let tiny = _mm256_cmp_pd(ax, splat(1e-8), _CMP_LT_OQ);
    let s = _mm256_blendv_pd(k_sin4(y0, y1), x, tiny);
    let c = _mm256_blendv_pd(k_cos4(y0, y1), splat(1.0), tiny);
    // Quadrants 0..3: (s, c), (c, −s), (−s, −c), (−c, s).
    let one = _mm256_set1_epi64x(1);
    let two = _mm256_set1_epi64x(2);
    let odd = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(quadrant, one), one));
    let neg_s = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(quadrant, two), two));
    let q1 = _mm256_add_epi64(quadrant, one);
    let neg_c = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(q1, two), two));
    let (s, c) = (_mm256_blendv_pd(s, c, odd), _mm256_blendv_pd(c, s, odd));
    Some((
        _mm256_xor_pd(s, _mm256_and_pd(neg_s, sign)),
        _mm256_xor_pd(c, _mm256_and_pd(neg_c, sign)),
    ))
}

/// `sin[k]`, `cos[k]` for every joint coordinate, four at a time (`sin` and `cos` of
/// length `q.len()` rounded up to a multiple of 4).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn sin_cos_all(q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    for (i, chunk) in q.chunks(4).enumerate() {
        // A short last chunk is a masked load (the other lanes read as zero), not a
        // copy, which the compiler makes a call to `memcpy`.
        // SAFETY: the first `chunk.len()` lanes are the chunk's numbers; the others
        // are masked off and touch no memory.
        let v = unsafe {
            if chunk.len() == 4 {
                _mm256_loadu_pd(chunk.as_ptr())
            } else {
                _mm256_maskload_pd(chunk.as_ptr(), first_lanes(chunk.len()))
            }
        };
        let x = |j: usize| chunk.get(j).copied().unwrap_or(0.0);
        let (s, c) = (&mut sin[4 * i..4 * i + 4], &mut cos[4 * i..4 * i + 4]);
        match sin_cos4(v) {
            // SAFETY: four numbers each.
            Some((vs, vc)) => unsafe {
                _mm256_storeu_pd(s.as_mut_ptr(), vs);
                _mm256_storeu_pd(c.as_mut_ptr(), vc);
            },
            None => {
                for j in 0..4 {
                    (s[j], c[j]) = crate::math::sincos::sin_cos(x(j));
                }
            }
        }
    }
}
