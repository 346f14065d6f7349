//! The vector twin of CRBA's composite-inertia sweep (AVX2 and FMA, x86-64), from the
//! world inertias `data.y` and motion subspaces `data.s`: the same quantities in the same
//! order of operations as the scalar sweep of [`super`] up to the rounding of fused
//! multiply-adds (the equality test is in [`super`]). Every joint kind: the sweep reads
//! only the motion subspaces.

// `core::arch` intrinsics are `unsafe`: their only requirement is the CPU feature, which
// the dispatch point checks before calling in, plus in-bounds pointers, which every load
// and store takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use crate::algorithms::data::Data;
use crate::math::simd::lanes::*;
use crate::math::spatial::SpatialInertia;
use crate::model::{Model, NO_PARENT};

/// The composite-inertia sweep: `data.mass_matrix` from `data.y` and `data.s`.
///
/// # Safety
/// The CPU has AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn crba_sweep(model: &Model, data: &mut Data) {
    let n = model.dof();
    data.chol_valid = false;
    for (y, &branch) in data.yc.iter_mut().zip(&model.branches) {
        if branch {
            *y = SpatialInertia::zero();
        }
    }
    // As the scalar sweep: body k's composite is its own inertia plus what its
    // children left in yc[k]; the child k + 1 hands its composite over in registers.
    // A composite is four registers: I₀'s columns and [h, m] (the mass in h's spare
    // lane, one register fewer than `Inertia` for the sum carried between bodies).
    // The cross products below stay zero in lane 3: the other factor's lane 3 is.
    let packed = |y: &Inertia| [y.i[0], y.i[1], y.i[2], _mm256_blend_pd(y.h, y.m, 0b1000)];
    let sum = |a: [V; 4], b: [V; 4]| std::array::from_fn::<V, 4, _>(|c| _mm256_add_pd(a[c], b[c]));
    let zero = _mm256_setzero_pd();
    let mut carry = [zero; 4];
    let mut carry_to = NO_PARENT;
    let a = data.mass_matrix.as_mut_slice();
    let supports = model.supports();
    for k in (0..n).rev() {
        let b = &model.bodies[k];
        let mut yc = packed(&load_inertia(&data.y[k]));
        if model.branches[k] {
            yc = sum(yc, packed(&load_inertia(&data.yc[k])));
        }
        if carry_to == k {
            yc = sum(yc, carry);
        }
        // F = Iᶜₖ Sₖ: n = I₀ ω + h × v₀, f = m v₀ − h × ω.
        let s = &data.s[k];
        let (w, v) = (vec3(&s.w), vec3(&s.v));
        let (i0, hm) = ([yc[0], yc[1], yc[2]], yc[3]);
        let fn_ = _mm256_add_pd(combine(&i0, s.w.x, s.w.y, s.w.z), cross(hm, v));
        let ff = _mm256_fmsub_pd(_mm256_permute4x64_pd(hm, 0xFF), v, cross(hm, w));
        // Sⱼ · F for the six numbers [ω; v₀] of Sⱼ as two overlapping loads,
        // [ω₀ ω₁ ω₂ v₀] and [ω₂ v₀ v₁ v₂], against [n₀ n₁ n₂ f₀] and [0 0 f₁ f₂].
        let zero4 = _mm256_setzero_pd();
        let f_lo = _mm256_blend_pd(fn_, _mm256_permute4x64_pd(ff, 0), 0b1000);
        let f_hi = _mm256_blend_pd(zero4, _mm256_permute4x64_pd(ff, 0b10_01_00_00), 0b1100);
        let product = |j: usize| {
            debug_assert!(j < n);
            // SAFETY: j < n (a support chain's index) and a Motion is six numbers.
            unsafe {
                let p = (data.s.as_ptr().add(j)) as *const f64;
                _mm256_fmadd_pd(
                    _mm256_loadu_pd(p),
                    f_lo,
                    _mm256_mul_pd(_mm256_loadu_pd(p.add(2)), f_hi),
                )
            }
        };
        // A[j, k] = Sⱼ · F for the whole support chain (k itself last), four dots
        // reduced together: two horizontal adds and a cross-lane add give
        // [d₀ d₁ d₂ d₃]. A piece of consecutive joints is one vector store into
        // column k (by halves for a short piece) and up to four lane stores along
        // row k, with no index to look up.
        let support = &supports[k];
        let reduce = |p0: V, p1: V, p2: V, p3: V| {
            let t0 = _mm256_hadd_pd(p0, p1);
            let t1 = _mm256_hadd_pd(p2, p3);
            _mm256_add_pd(
                _mm256_permute2f128_pd(t0, t1, 0x20),
                _mm256_permute2f128_pd(t0, t1, 0x31),
            )
        };
        // The chain in runs of consecutive joints (a free-flyer's six axes, then a
        // leg's), each cut in pieces of at most four: every piece one vector store.
        let mut at = 0;
        while at < support.len() {
            let j0 = support[at];
            let mut len = 1;
            while len < 4 && at + len < support.len() && support[at + len] == j0 + len {
                len += 1;
            }
            at += len;
            let d = match len {
                4 => reduce(
                    product(j0),
                    product(j0 + 1),
                    product(j0 + 2),
                    product(j0 + 3),
                ),
                3 => reduce(product(j0), product(j0 + 1), product(j0 + 2), zero4),
                2 => reduce(product(j0), product(j0 + 1), zero4, zero4),
                _ => reduce(product(j0), zero4, zero4, zero4),
            };
            // The last piece ends on the diagonal A[k, k]: its armature is added in
            // the register (adding it after the store read one number back out of a
            // vector store just made, a store-forwarding stall: a tenth of the sweep).
            let d = if at == support.len() {
                let arm = _mm256_set1_pd(b.armature);
                _mm256_add_pd(
                    d,
                    match len {
                        1 => _mm256_blend_pd(zero4, arm, 0b0001),
                        2 => _mm256_blend_pd(zero4, arm, 0b0010),
                        3 => _mm256_blend_pd(zero4, arm, 0b0100),
                        _ => _mm256_blend_pd(zero4, arm, 0b1000),
                    },
                )
            } else {
                d
            };
            debug_assert!(j0 + len <= n && k < n);
            // SAFETY: rows j0..j0 + len of column k, and columns j0..j0 + len of
            // row k, lie inside the n × n matrix (support indices are < n);
            // lanes past the run are not written.
            unsafe {
                let col = a.as_mut_ptr().add(k * n + j0);
                let row = a.as_mut_ptr().add(j0 * n + k);
                let (lo, hi) = (_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1));
                store_first(col, d, len);
                _mm_storel_pd(row, lo);
                if len > 1 {
                    _mm_storeh_pd(row.add(n), lo);
                }
                if len > 2 {
                    _mm_storel_pd(row.add(2 * n), hi);
                }
                if len > 3 {
                    _mm_storeh_pd(row.add(3 * n), hi);
                }
            }
        }
        let p = b.parent;
        if p != NO_PARENT && p + 1 == k {
            carry = yc;
            carry_to = p;
        } else {
            carry_to = NO_PARENT;
            if p != NO_PARENT {
                let own = Inertia {
                    i: [yc[0], yc[1], yc[2]],
                    h: _mm256_blend_pd(yc[3], zero, 0b1000),
                    m: _mm256_permute4x64_pd(yc[3], 0xFF),
                };
                let total = add(&load_inertia(&data.yc[p]), &own);
                store_inertia(&mut data.yc[p], &total);
            }
        }
    }
}
