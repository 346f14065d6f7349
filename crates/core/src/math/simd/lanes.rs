//! The register forms the AVX2 kernels are written in (x86-64 only): a 3-vector is one
//! 256-bit register `[x, y, z, 0]`, a 3×3 matrix three column registers, a spatial
//! inertia ([`Inertia`]) the columns of `I₀`, `h` and the mass.
//!
//! The tricks, each with its reason:
//! - Lane 3 is kept exactly zero throughout (loads zero it), so a dot product is a sum
//!   of all four lanes and a cross product of two such vectors is zero in lane 3.
//! - Matrix products are columns times broadcast scalars (`R·T`: column `j` is
//!   `Σᵢ Rᵢ Tᵢⱼ`), one FMA per scalar, instead of 27 multiplies and 18 adds.
//! - The cross product `a × b` is `(a ⊙ b.yzx − a.yzx ⊙ b).yzx`: three lane permutations.
//!
//! Every function needs AVX2 and FMA (`#[target_feature]`): callers are kernels compiled
//! with them, reached only when [`super::available`] is `true`.

use std::arch::x86_64::*;

use nalgebra::{Matrix3, Vector3};

use crate::math::spatial::SpatialInertia;

/// One 256-bit register of four numbers.
pub(crate) type V = __m256d;

/// Lanes `0..k` on (`k` ≤ 4).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn first_lanes(k: usize) -> __m256i {
    _mm256_cmpgt_epi64(_mm256_set1_epi64x(k as i64), _mm256_setr_epi64x(0, 1, 2, 3))
}

/// Writes lanes `0..len` (all four for `len ≥ 4`) to consecutive numbers from `p`,
/// touching nothing past them: by a full store, a pair, a single or [`store3`] (a
/// masked store is microcoded on AMD's cores, several times slower).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn store_first(p: *mut f64, x: V, len: usize) {
    unsafe {
        match len {
            0 => {}
            1 => _mm_store_sd(p, _mm256_castpd256_pd128(x)),
            2 => _mm_storeu_pd(p, _mm256_castpd256_pd128(x)),
            3 => store3(p, x),
            _ => _mm256_storeu_pd(p, x),
        }
    }
}

/// `[p₀, p₁, p₂, 0]` from three consecutive numbers: a pair and a single (a masked load
/// would do, but its masked-store twin is microcoded on AMD's cores, so both go by
/// halves).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn load3(p: *const f64) -> V {
    unsafe {
        _mm256_insertf128_pd(
            _mm256_castpd128_pd256(_mm_loadu_pd(p)),
            _mm_load_sd(p.add(2)),
            1,
        )
    }
}

/// Writes lanes 0–2 to three consecutive numbers: a pair and a single (a masked store
/// is microcoded on AMD's cores, several times slower).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn store3(p: *mut f64, x: V) {
    unsafe {
        _mm_storeu_pd(p, _mm256_castpd256_pd128(x));
        _mm_store_sd(p.add(2), _mm256_extractf128_pd(x, 1));
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn vec3(v: &Vector3<f64>) -> V {
    // SAFETY: a Vector3 is three contiguous numbers.
    unsafe { load3(v.as_ptr()) }
}

/// The columns of a column-major 3×3 matrix (the first two loads read one number
/// past their column, which the blend drops).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn mat3(m: &Matrix3<f64>) -> [V; 3] {
    let p = m.as_ptr();
    let z = _mm256_setzero_pd();
    // SAFETY: offsets 0..4 and 3..7 lie inside the nine numbers; the third is masked.
    unsafe {
        [
            _mm256_blend_pd(_mm256_loadu_pd(p), z, 0b1000),
            _mm256_blend_pd(_mm256_loadu_pd(p.add(3)), z, 0b1000),
            load3(p.add(6)),
        ]
    }
}

/// Writes three columns into a column-major 3×3 matrix: the first two stores write
/// one number past their column, which the next store overwrites.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn store_mat3(m: &mut Matrix3<f64>, c: &[V; 3]) {
    let p = m.as_mut_ptr();
    // SAFETY: offsets 0..4 and 3..7 lie inside the nine numbers; the third is masked.
    unsafe {
        _mm256_storeu_pd(p, c[0]);
        _mm256_storeu_pd(p.add(3), c[1]);
        store3(p.add(6), c[2]);
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn store_vec3(v: &mut Vector3<f64>, x: V) {
    // SAFETY: a Vector3 is three contiguous numbers.
    unsafe { store3(v.as_mut_ptr(), x) }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn splat(x: f64) -> V {
    _mm256_set1_pd(x)
}

/// `[y, z, x, w]`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn yzx(a: V) -> V {
    _mm256_permute4x64_pd(a, 0b11_00_10_01)
}

/// `a × b` in lanes 0–2 (lane 3: `a₃b₃ − a₃b₃`, zero for finite lanes).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn cross(a: V, b: V) -> V {
    yzx(_mm256_fmsub_pd(a, yzx(b), _mm256_mul_pd(yzx(a), b)))
}

/// `Σᵢ cᵢ tᵢ` for the columns `c` and three scalars `t`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn combine(c: &[V; 3], t0: f64, t1: f64, t2: f64) -> V {
    _mm256_fmadd_pd(
        c[2],
        splat(t2),
        _mm256_fmadd_pd(c[1], splat(t1), _mm256_mul_pd(c[0], splat(t0))),
    )
}

/// `R · T` for the columns of `R` and a constant `T`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn mat_mul(r: &[V; 3], t: &Matrix3<f64>) -> [V; 3] {
    [
        combine(r, t[(0, 0)], t[(1, 0)], t[(2, 0)]),
        combine(r, t[(0, 1)], t[(1, 1)], t[(2, 1)]),
        combine(r, t[(0, 2)], t[(1, 2)], t[(2, 2)]),
    ]
}

/// A spatial inertia in registers: the columns of `I₀`, `h` and `m` (splatted).
pub(crate) struct Inertia {
    pub(crate) i: [V; 3],
    pub(crate) h: V,
    pub(crate) m: V,
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn store_inertia(y: &mut SpatialInertia, x: &Inertia) {
    y.m = _mm256_cvtsd_f64(x.m);
    store_vec3(&mut y.h, x.h);
    store_mat3(&mut y.i, &x.i);
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn load_inertia(y: &SpatialInertia) -> Inertia {
    Inertia {
        i: mat3(&y.i),
        h: vec3(&y.h),
        m: splat(y.m),
    }
}

#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn add(a: &Inertia, b: &Inertia) -> Inertia {
    Inertia {
        i: [
            _mm256_add_pd(a.i[0], b.i[0]),
            _mm256_add_pd(a.i[1], b.i[1]),
            _mm256_add_pd(a.i[2], b.i[2]),
        ],
        h: _mm256_add_pd(a.h, b.h),
        m: _mm256_add_pd(a.m, b.m),
    }
}

/// The sum of the four lanes.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(crate) fn hsum(x: V) -> f64 {
    let s = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
    _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
}
