//! AVX2/FMA kernels of the two sweeps the mass matrix is made of: forward kinematics with
//! the bodies' world inertias, and the composite-inertia sweep of CRBA.
//!
//! Chosen at run time (`is_x86_feature_detected!`) on x86-64 for models whose joints are
//! all one-axis (`nq = nv`); everything else, and every other CPU, runs the scalar code of
//! [`crate::kinematics`] and [`crate::crba`], which computes the same quantities in the
//! same order of operations up to the rounding of fused multiply-adds (≲ 1e-15 relative).
//! `OPSPACE_SIMD=0` in the environment (read once) forces the scalar code.
//!
//! The tricks, each with its reason:
//! - A 3-vector is one 256-bit register, `[x, y, z, 0]`; a 3×3 matrix is three column
//!   registers. Lane 3 is kept exactly zero throughout (loads zero it), so a dot product is
//!   a sum of all four lanes and a cross product of two such vectors is zero in lane 3.
//! - Matrix products are columns times broadcast scalars (`R·T`: column `j` is
//!   `Σᵢ Rᵢ Tᵢⱼ`), one FMA per scalar, instead of 27 multiplies and 18 adds.
//! - The rotated inertia `R I_c Rᵀ` broadcasts the entries of `R` from memory (a load,
//!   not a shuffle) out of an aligned copy of the rotation just stored.
//! - The cross product `a × b` is `(a ⊙ b.yzx − a.yzx ⊙ b).yzx`: three lane permutations.
//!
//! The reference formulas are those of the scalar code (Featherstone 2008, §2.13 for the
//! inertia about the world origin, §6.2 for CRBA).

// The kernels call `core::arch` intrinsics, which are `unsafe`: their only requirement is
// the CPU feature, checked by `enabled` before any kernel runs, plus in-bounds pointers,
// which every load and store below takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::sync::OnceLock;

use crate::data::Data;
use crate::model::Model;

/// An aligned copy of a rotation's three columns, each `[x, y, z, 0]`.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Columns(pub [[f64; 4]; 3]);

fn detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::env::var_os("OPSPACE_SIMD").is_none_or(|v| v != "0")
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `true` on an x86-64 CPU with AVX2 and FMA, unless `OPSPACE_SIMD` is `0` (read once).
#[inline]
fn available() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(detected)
}

/// `true` when the vector kernels run for this model: [`available`], and one-axis joints
/// only (revolute, prismatic and continuous; no floating or planar joint).
#[inline]
pub(crate) fn enabled(model: &Model) -> bool {
    model.one_axis && available()
}

/// Runs `f` compiled for AVX2 and FMA when [`available`], else as it is: for loops that
/// are elementwise over slices of a length known at compile time, which the compiler then
/// vectorizes four numbers wide instead of the baseline's two. Elementwise vectorization
/// changes no rounding and Rust never fuses a multiply and an add on its own, so both
/// builds give the same bits. `f` must be a closure marked `#[inline(always)]`, so that
/// its loops are compiled inside the AVX2 function.
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if available() {
        // SAFETY: `available` checked AVX2 and FMA.
        return unsafe { avx::wide(f) };
    }
    f()
}

/// One body's step of the propagator route over the task columns `c0..c1`
/// ([`crate::control::propagators`]): `rₖ = Sₖᵀ Φ` into `r`, `Λ⁻¹ += rₖᵀ rₖ / Dₖ` (the
/// block's lower triangle, by columns of `lam`, m×m), `Φ ← Φ − Uₖ rₖ / Dₖ` (`phi`
/// row-major, 6×m). Vectorized along the columns when [`available`] (any model: the
/// work is per column, not per joint type), the scalar loops otherwise.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn propagate_body(
    phi: &mut [f64],
    r: &mut [f64],
    lam: &mut [f64],
    m: usize,
    cols: (usize, usize),
    s: &[f64; 6],
    u: &[f64; 6],
    inv_d: f64,
) {
    assert!(cols.0 <= cols.1 && cols.1 <= m && phi.len() >= 6 * m && r.len() >= m);
    assert!(lam.len() >= m * m);
    #[cfg(target_arch = "x86_64")]
    if available() {
        // SAFETY: `available` checked AVX2 and FMA; the bounds were checked above.
        unsafe { avx::propagate_body(phi, r, lam, m, cols, s, u, inv_d) };
        return;
    }
    crate::control::propagators::body_update(phi, r, lam, m, cols, s, u, inv_d);
}

/// An articulated-body inertia (6×6, world frame, acting on `[ω; v₀]`) in lanes: its six
/// columns, each as rows 0–2 and rows 3–5 (`[x, y, z, 0]` each).
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Articulated(pub [[f64; 4]; 12]);

/// The articulated-inertia sweep of the propagator route over `active` (decreasing body
/// order, closed under taking children): `data.uu[k] = Iᴬₖ Sₖ`, `data.dd[k] = Sₖᵀ Iᴬₖ Sₖ`
/// plus armature, each body's `Iᴬ − U Uᵀ/D` added to its parent's. `Err(k)` for the first
/// body whose `D` is not positive. Call only when [`enabled`] is `true`.
#[inline]
pub(crate) fn articulated_sweep(
    model: &Model,
    data: &mut Data,
    active: &[usize],
) -> Result<(), usize> {
    debug_assert!(enabled(model));
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `enabled` checked AVX2 and FMA.
    unsafe {
        avx::articulated_sweep(model, data, active)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (model, data, active);
        unreachable!("the vector kernels are x86-64 only")
    }
}

/// Forward kinematics (and with `WITH_INERTIAS` the world inertias `data.y`): the vector
/// twin of `kinematics::fk_unchecked` (+ `update_inertias`). Call only when
/// [`enabled`] is `true`.
#[inline]
pub(crate) fn forward<const WITH_INERTIAS: bool>(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert!(enabled(model) && q.len() == model.nq);
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `enabled` checked AVX2 and FMA.
    unsafe {
        avx::forward::<WITH_INERTIAS>(model, data, q)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (model, data, q);
        unreachable!("the vector kernels are x86-64 only")
    }
}

/// The composite-inertia sweep of CRBA from `data.y` and `data.s`: the vector twin of
/// `crba::crba_impl`. Call only when [`enabled`] is `true`.
#[inline]
pub(crate) fn crba_sweep(model: &Model, data: &mut Data) {
    debug_assert!(enabled(model));
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `enabled` checked AVX2 and FMA.
    unsafe {
        avx::crba_sweep(model, data)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (model, data);
        unreachable!("the vector kernels are x86-64 only")
    }
}

/// The vector `(sin, cos)` of every angle of `q` (tests only).
#[cfg(all(test, target_arch = "x86_64"))]
fn avx_test_sin_cos(q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    // SAFETY: the caller checked AVX2 and FMA.
    unsafe { avx::sin_cos_all(q, sin, cos) }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use nalgebra::{Matrix3, Vector3};

    use super::Columns;
    use crate::data::Data;
    use crate::model::{Model, NO_PARENT};
    use crate::spatial::{Motion, SpatialInertia};

    type V = __m256d;

    /// `f` compiled with AVX2 and FMA ([`super::wide`]).
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn wide<R>(f: impl FnOnce() -> R) -> R {
        f()
    }

    /// Lanes `0..k` on (`k` ≤ 4).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn first_lanes(k: usize) -> __m256i {
        _mm256_cmpgt_epi64(_mm256_set1_epi64x(k as i64), _mm256_setr_epi64x(0, 1, 2, 3))
    }

    /// [`super::propagate_body`], four columns at a time: per group, `r` is six FMAs of
    /// the rows of `Φ` (kept in registers for the update that follows), and `Λ⁻¹`'s
    /// columns are FMAs along `r`. The last group of a range is masked (loads and stores
    /// of masked lanes touch no memory). The caller checked that `c1 ≤ m`,
    /// `phi.len() ≥ 6m`, `r.len() ≥ m`, `lam.len() ≥ m²`.
    #[target_feature(enable = "avx2,fma")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn propagate_body(
        phi: &mut [f64],
        r: &mut [f64],
        lam: &mut [f64],
        m: usize,
        (c0, c1): (usize, usize),
        s: &[f64; 6],
        u: &[f64; 6],
        inv_d: f64,
    ) {
        let sv = s.map(|x| _mm256_set1_pd(x));
        let fv = u.map(|x| _mm256_set1_pd(-x * inv_d));
        let (pp, rp, lp) = (phi.as_mut_ptr(), r.as_mut_ptr(), lam.as_mut_ptr());
        unsafe {
            let mut c = c0;
            while c < c1 {
                let mask = first_lanes(c1 - c);
                let rows: [V; 6] =
                    std::array::from_fn(|i| _mm256_maskload_pd(pp.add(i * m + c), mask));
                let mut acc = _mm256_mul_pd(sv[0], rows[0]);
                for i in 1..6 {
                    acc = _mm256_fmadd_pd(sv[i], rows[i], acc);
                }
                _mm256_maskstore_pd(rp.add(c), mask, acc);
                for i in 0..6 {
                    let x = _mm256_fmadd_pd(fv[i], acc, rows[i]);
                    _mm256_maskstore_pd(pp.add(i * m + c), mask, x);
                }
                c += 4;
            }
            for b in c0..c1 {
                let rb = _mm256_set1_pd(*rp.add(b) * inv_d);
                let col = lp.add(b * m);
                let mut a = b;
                while a < c1 {
                    let mask = first_lanes(c1 - a);
                    let x = _mm256_maskload_pd(col.add(a), mask);
                    let ra = _mm256_maskload_pd(rp.add(a), mask);
                    _mm256_maskstore_pd(col.add(a), mask, _mm256_fmadd_pd(ra, rb, x));
                    a += 4;
                }
            }
        }
    }

    /// Lanes 0–2 on, lane 3 off.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn mask3() -> __m256i {
        _mm256_setr_epi64x(-1, -1, -1, 0)
    }

    /// `[p₀, p₁, p₂, 0]` from three consecutive numbers.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn load3(p: *const f64) -> V {
        unsafe { _mm256_maskload_pd(p, mask3()) }
    }

    /// Writes lanes 0–2 to three consecutive numbers.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn store3(p: *mut f64, x: V) {
        unsafe { _mm256_maskstore_pd(p, mask3(), x) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn vec3(v: &Vector3<f64>) -> V {
        // SAFETY: a Vector3 is three contiguous numbers.
        unsafe { load3(v.as_ptr()) }
    }

    /// The columns of a column-major 3×3 matrix (the first two loads read one number
    /// past their column, which the blend drops).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn mat3(m: &Matrix3<f64>) -> [V; 3] {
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
    fn store_mat3(m: &mut Matrix3<f64>, c: &[V; 3]) {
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
    fn store_vec3(v: &mut Vector3<f64>, x: V) {
        // SAFETY: a Vector3 is three contiguous numbers.
        unsafe { store3(v.as_mut_ptr(), x) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn splat(x: f64) -> V {
        _mm256_set1_pd(x)
    }

    /// `[y, z, x, w]`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn yzx(a: V) -> V {
        _mm256_permute4x64_pd(a, 0b11_00_10_01)
    }

    /// `a × b` in lanes 0–2 (lane 3: `a₃b₃ − a₃b₃`, zero for finite lanes).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn cross(a: V, b: V) -> V {
        yzx(_mm256_fmsub_pd(a, yzx(b), _mm256_mul_pd(yzx(a), b)))
    }

    /// `Σᵢ cᵢ tᵢ` for the columns `c` and three scalars `t`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn combine(c: &[V; 3], t0: f64, t1: f64, t2: f64) -> V {
        _mm256_fmadd_pd(
            c[2],
            splat(t2),
            _mm256_fmadd_pd(c[1], splat(t1), _mm256_mul_pd(c[0], splat(t0))),
        )
    }

    /// `R · T` for the columns of `R` and a constant `T`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn mat_mul(r: &[V; 3], t: &Matrix3<f64>) -> [V; 3] {
        [
            combine(r, t[(0, 0)], t[(1, 0)], t[(2, 0)]),
            combine(r, t[(0, 1)], t[(1, 1)], t[(2, 1)]),
            combine(r, t[(0, 2)], t[(1, 2)], t[(2, 2)]),
        ]
    }

    /// `k_sin` of [`crate::sincos`], lane by lane, the same operations in the same order
    /// (no fused multiply-adds), so the same bits.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn k_sin4(x: V, y: V) -> V {
        use crate::sincos::{S1, S2, S3, S4, S5, S6};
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

    /// `k_cos` of [`crate::sincos`], lane by lane (see [`k_sin4`]).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn k_cos4(x: V, y: V) -> V {
        use crate::sincos::{C1, C2, C3, C4, C5, C6};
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

    /// `(sin, cos)` of four angles, the same bits as [`crate::sincos::sin_cos`] of each:
    /// its first Cody–Waite step and polynomials. `None` when a lane needs more (an angle
    /// within 2⁻¹⁶ relative of a nonzero multiple of π/2, ≥ 1,647,099 or NaN); the caller
    /// then takes the scalar code for the four.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn sin_cos4(x: V) -> Option<(V, V)> {
        use crate::sincos::{INVPIO2, PIO2_1, PIO2_1T, TOINT};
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
    pub(super) fn sin_cos_all(q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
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
                        (s[j], c[j]) = crate::sincos::sin_cos(x(j));
                    }
                }
            }
        }
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn forward<const WITH_INERTIAS: bool>(
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) {
        // One position per body: `q` itself when every joint has one coordinate, else
        // gathered (continuous joints' (cos, sin) pairs are read as they are, below).
        let x: &[f64] = if model.nq == model.bodies.len() {
            q
        } else {
            for (k, b) in model.bodies.iter().enumerate() {
                data.angles[k] = if b.continuous { 0.0 } else { q[b.q_index] };
            }
            &data.angles
        };
        sin_cos_all(x, &mut data.sin, &mut data.cos);
        if model.nq != model.bodies.len() {
            for (k, b) in model.bodies.iter().enumerate() {
                if b.continuous {
                    (data.cos[k], data.sin[k]) =
                        crate::spatial::unit_pair(q[b.q_index], q[b.q_index + 1]);
                }
            }
        }
        let zero = _mm256_setzero_pd();
        // The previous body's pose stays in registers: in a chain it is the parent.
        let mut prev_rot = [zero; 3];
        let mut prev_pos = zero;
        for (k, b) in model.bodies.iter().enumerate() {
            let (m, p0) = if b.parent == NO_PARENT {
                (mat3(&b.tree_rot), vec3(&b.tree_pos))
            } else {
                let (rp, pp) = if b.parent + 1 == k {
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
            let (rot, pos, w, v) = if b.prismatic {
                (m, _mm256_fmadd_pd(axis, splat(x[k]), p0), zero, axis)
            } else {
                // Rz(q) turns the first two columns; the axis column stays.
                let (s, c) = (splat(data.sin[k]), splat(data.cos[k]));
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
                let y = world_inertia(b.mass, &b.com, &b.inertia, &rot, &data.rot4[k], pos);
                store_inertia(&mut data.y[k], &y);
            }
            prev_rot = rot;
            prev_pos = pos;
        }
    }

    /// A spatial inertia in registers: the columns of `I₀`, `h` and `m` (splatted).
    struct Inertia {
        i: [V; 3],
        h: V,
        m: V,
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

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn store_inertia(y: &mut SpatialInertia, x: &Inertia) {
        y.m = _mm256_cvtsd_f64(x.m);
        store_vec3(&mut y.h, x.h);
        store_mat3(&mut y.i, &x.i);
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn load_inertia(y: &SpatialInertia) -> Inertia {
        Inertia {
            i: mat3(&y.i),
            h: vec3(&y.h),
            m: splat(y.m),
        }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn add(a: &Inertia, b: &Inertia) -> Inertia {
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
    fn hsum(x: V) -> f64 {
        let s = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn articulated_sweep(
        model: &Model,
        data: &mut Data,
        active: &[usize],
    ) -> Result<(), usize> {
        let zero = _mm256_setzero_pd();
        let ld = |x: &[f64; 4]| unsafe { _mm256_load_pd(x.as_ptr()) };
        // Iᴬ starts as the body's own [[I₀, [h]×], [−[h]×, m 1]]: column j of [h]× is
        // h × eⱼ.
        for &k in active {
            let y = &data.y[k];
            let i0 = mat3(&y.i);
            let hx = [
                _mm256_setr_pd(0.0, y.h.z, -y.h.y, 0.0),
                _mm256_setr_pd(-y.h.z, 0.0, y.h.x, 0.0),
                _mm256_setr_pd(y.h.y, -y.h.x, 0.0, 0.0),
            ];
            let m = y.m;
            let mcol = [
                _mm256_setr_pd(m, 0.0, 0.0, 0.0),
                _mm256_setr_pd(0.0, m, 0.0, 0.0),
                _mm256_setr_pd(0.0, 0.0, m, 0.0),
            ];
            let a = &mut data.ia4[k].0;
            for j in 0..3 {
                // SAFETY: `Articulated` is 32-byte aligned.
                unsafe {
                    _mm256_store_pd(a[2 * j].as_mut_ptr(), i0[j]);
                    _mm256_store_pd(a[2 * j + 1].as_mut_ptr(), _mm256_sub_pd(zero, hx[j]));
                    _mm256_store_pd(a[2 * (j + 3)].as_mut_ptr(), hx[j]);
                    _mm256_store_pd(a[2 * (j + 3) + 1].as_mut_ptr(), mcol[j]);
                }
            }
        }
        for &k in active {
            let a = data.ia4[k].0;
            let s = &data.s[k];
            let (w, v) = (vec3(&s.w), vec3(&s.v));
            let sc = [s.w.x, s.w.y, s.w.z, s.v.x, s.v.y, s.v.z];
            // U = Iᴬ S, column by column, summed as a tree (three FMAs deep, not six: the
            // sweep is a chain of dependent bodies, so latency is what it costs).
            let term = |c: usize, half: usize| _mm256_mul_pd(ld(&a[2 * c + half]), splat(sc[c]));
            let fma = |c: usize, half: usize, acc: V| {
                _mm256_fmadd_pd(ld(&a[2 * c + half]), splat(sc[c]), acc)
            };
            let ut = _mm256_add_pd(
                fma(1, 0, term(0, 0)),
                _mm256_add_pd(fma(3, 0, term(2, 0)), fma(5, 0, term(4, 0))),
            );
            let ub = _mm256_add_pd(
                fma(1, 1, term(0, 1)),
                _mm256_add_pd(fma(3, 1, term(2, 1)), fma(5, 1, term(4, 1))),
            );
            let d = hsum(_mm256_fmadd_pd(ut, w, _mm256_mul_pd(ub, v))) + model.bodies[k].armature;
            data.dd[k] = d;
            if d.is_nan() || d <= 0.0 {
                return Err(k);
            }
            let mut u = [0.0; 8];
            // SAFETY: eight numbers.
            unsafe {
                _mm256_storeu_pd(u.as_mut_ptr(), ut);
                _mm256_storeu_pd(u.as_mut_ptr().add(3), ub);
            }
            data.uu[k] = nalgebra::Vector6::new(u[0], u[1], u[2], u[3], u[4], u[5]);
            let p = model.bodies[k].parent;
            if p != NO_PARENT {
                let inv_d = 1.0 / d;
                let pa = &mut data.ia4[p].0;
                for c in 0..6 {
                    let f = splat(inv_d * u[c]);
                    let top = _mm256_add_pd(ld(&pa[2 * c]), _mm256_fnmadd_pd(f, ut, ld(&a[2 * c])));
                    let bot = _mm256_add_pd(
                        ld(&pa[2 * c + 1]),
                        _mm256_fnmadd_pd(f, ub, ld(&a[2 * c + 1])),
                    );
                    // SAFETY: `Articulated` is 32-byte aligned.
                    unsafe {
                        _mm256_store_pd(pa[2 * c].as_mut_ptr(), top);
                        _mm256_store_pd(pa[2 * c + 1].as_mut_ptr(), bot);
                    }
                }
            }
        }
        Ok(())
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn crba_sweep(model: &Model, data: &mut Data) {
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
        let sum =
            |a: [V; 4], b: [V; 4]| std::array::from_fn::<V, 4, _>(|c| _mm256_add_pd(a[c], b[c]));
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
            // [d₀ d₁ d₂ d₃]. A run of consecutive joints (a chain: all of a serial
            // arm's) is one vector store into column k (masked for a short run) and
            // four lane stores along row k, with no index to look up.
            let support = &supports[k];
            let reduce = |p0: V, p1: V, p2: V, p3: V| {
                let t0 = _mm256_hadd_pd(p0, p1);
                let t1 = _mm256_hadd_pd(p2, p3);
                _mm256_add_pd(
                    _mm256_permute2f128_pd(t0, t1, 0x20),
                    _mm256_permute2f128_pd(t0, t1, 0x31),
                )
            };
            for chunk in support.chunks(4) {
                let (j0, len) = (chunk[0], chunk.len());
                if chunk[len - 1] == j0 + len - 1 {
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
                    debug_assert!(j0 + len <= n && k < n);
                    // SAFETY: rows j0..j0 + len of column k, and columns j0..j0 + len of
                    // row k, lie inside the n × n matrix (support indices are < n);
                    // masked lanes are not written.
                    unsafe {
                        let col = a.as_mut_ptr().add(k * n + j0);
                        let row = a.as_mut_ptr().add(j0 * n + k);
                        let (lo, hi) = (_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1));
                        if len == 4 {
                            _mm256_storeu_pd(col, d);
                        } else {
                            _mm256_maskstore_pd(col, first_lanes(len), d);
                        }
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
                } else {
                    let p = |i: usize| chunk.get(i).map_or(zero4, |&j| product(j));
                    let d = reduce(p(0), p(1), p(2), p(3));
                    let mut out = [0.0; 4];
                    // SAFETY: four numbers.
                    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), d) };
                    for (&j, &x) in chunk.iter().zip(&out) {
                        debug_assert!(j < n && k < n);
                        // SAFETY: j, k < n and A is n × n.
                        unsafe {
                            *a.get_unchecked_mut(j * n + k) = x;
                            *a.get_unchecked_mut(k * n + j) = x;
                        }
                    }
                }
            }
            a[k * n + k] += b.armature;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::SpatialInertia;

    fn bundled(name: &str) -> Model {
        let path = format!("{}/../../robots/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
        Model::from_urdf_file(&path).unwrap()
    }

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a - b).abs() <= 1e-14 * scale.max(1.0)
    }

    /// The kernels against the scalar code they replace, on every bundled robot with
    /// one-axis joints: poses, motion subspaces, world inertias and `A`.
    #[test]
    fn kernels_match_the_scalar_sweeps() {
        if !enabled(&bundled("panda")) {
            eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
            return;
        }
        let mut robots = 0;
        for name in [
            "panda",
            "ur5",
            "talos",
            "kinova",
            "xarm7",
            "baxter",
            "icub",
            "tiago",
            "tiago_dual",
            "spatial_9dof",
            "artisan_10dof",
            "cartesian_macro_mini",
            "romeo_laas_small",
        ] {
            let model = bundled(name);
            assert!(enabled(&model), "{name}");
            robots += 1;
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(7);
            for seed in 0..20 {
                let mut q = model.random_configuration(&mut rng);
                if seed == 0 {
                    q = model.neutral();
                }
                forward::<true>(&model, &mut d1, &q);
                crba_sweep(&model, &mut d1);
                crate::kinematics::fk_scalar(&model, &mut d2, &q);
                crate::kinematics::update_inertias(&model, &mut d2);
                crate::crba::crba_scalar_from_inertias(&model, &mut d2);
                for k in 0..model.dof() {
                    let (r1, r2) = (&d1.rot[k], &d2.rot[k]);
                    assert!((r1 - r2).abs().max() < 1e-14, "{name} rot {k}");
                    assert!(
                        (d1.pos[k] - d2.pos[k]).abs().max() < 1e-14,
                        "{name} pos {k}"
                    );
                    let (s1, s2) = (d1.s[k].to_vector6(), d2.s[k].to_vector6());
                    assert!((s1 - s2).abs().max() < 1e-14, "{name} S {k}");
                    let (y1, y2): (&SpatialInertia, &SpatialInertia) = (&d1.y[k], &d2.y[k]);
                    let scale = y2.i.abs().max() + y2.m;
                    assert!(close(y1.m, y2.m, scale), "{name} m {k}");
                    assert!(
                        (y1.h - y2.h).abs().max() <= 1e-14 * scale.max(1.0),
                        "{name} h {k}"
                    );
                    assert!(
                        (y1.i - y2.i).abs().max() <= 1e-14 * scale.max(1.0),
                        "{name} I {k}"
                    );
                }
                let (a1, a2) = (&d1.mass_matrix, &d2.mass_matrix);
                let scale = a2.abs().max();
                assert!(
                    (a1 - a2).abs().max() <= 1e-14 * scale,
                    "{name} A, seed {seed}"
                );
                assert_eq!(a1, &a1.transpose(), "{name}: A symmetric");
            }
        }
        assert_eq!(robots, 13);
    }

    /// The propagator step against its scalar twin, on every range length from 0 to 13
    /// (full groups of four and each masked tail) at every offset that fits, with the
    /// numbers outside the range checked untouched.
    #[test]
    fn propagator_step_matches_the_scalar_one() {
        if !available() {
            eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
            return;
        }
        use rand::Rng;
        let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(11);
        let mut next = || rng.random_range(-0.5..0.5);
        let m = 17;
        for w in 0..=13 {
            for c0 in 0..=m - w {
                let cols = (c0, c0 + w);
                let s: [f64; 6] = std::array::from_fn(|_| next());
                let u: [f64; 6] = std::array::from_fn(|_| next());
                let inv_d = 0.5 + next().abs();
                let phi: Vec<f64> = (0..6 * m).map(|_| next()).collect();
                let lam: Vec<f64> = (0..m * m).map(|_| next()).collect();
                let r: Vec<f64> = (0..m).map(|_| next()).collect();
                let (mut p1, mut l1, mut r1) = (phi.clone(), lam.clone(), r.clone());
                let (mut p2, mut l2, mut r2) = (phi.clone(), lam.clone(), r.clone());
                // SAFETY: `available` checked AVX2 and FMA; the sizes are the contract's.
                unsafe { avx::propagate_body(&mut p1, &mut r1, &mut l1, m, cols, &s, &u, inv_d) };
                crate::control::propagators::body_update(
                    &mut p2, &mut r2, &mut l2, m, cols, &s, &u, inv_d,
                );
                for (name, a, b) in [("phi", &p1, &p2), ("lam", &l1, &l2), ("r", &r1, &r2)] {
                    for (i, (x, y)) in a.iter().zip(b.iter()).enumerate() {
                        assert!(
                            (x - y).abs() <= 1e-14 * y.abs().max(1.0),
                            "{name}[{i}] w={w} c0={c0}: {x} vs {y}"
                        );
                    }
                }
                // Outside the range nothing moved (bit for bit).
                for i in (0..m).filter(|&c| c < cols.0 || c >= cols.1) {
                    assert_eq!(r1[i], r[i], "r[{i}] outside");
                    for row in 0..6 {
                        assert_eq!(p1[row * m + i], phi[row * m + i], "phi outside");
                    }
                    for j in 0..m {
                        assert_eq!(l1[i * m + j], lam[i * m + j], "lam column outside");
                    }
                }
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod sincos_tests {
    /// Four lanes at a time give the scalar function's bits, on random angles, near
    /// multiples of π/2 (the scalar fallback) and on the special values.
    #[test]
    fn vector_sin_cos_is_the_scalar_one() {
        if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
            return;
        }
        let mut k = crate::test_rng::XorShift(0x2545_F491_4F6C_DD1D);
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-9,
            1e-8,
            std::f64::consts::FRAC_PI_4,
            -std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            -3.0 * std::f64::consts::FRAC_PI_2,
            1e6,
            -1_647_098.9,
            2e6,
            f64::NAN,
            f64::INFINITY,
            0.7853981633974484,
        ];
        for _ in 0..40_000 {
            let u = k.next_unit();
            xs.push((u - 0.5) * [8.0, 40.0, 2000.0][(k.0 % 3) as usize]);
        }
        let model_like = xs.len();
        let mut data_sin = vec![0.0; model_like.div_ceil(4) * 4];
        let mut data_cos = data_sin.clone();
        super::avx_test_sin_cos(&xs, &mut data_sin, &mut data_cos);
        for (i, &x) in xs.iter().enumerate() {
            let (s, c) = crate::sincos::sin_cos(x);
            assert!(
                s.to_bits() == data_sin[i].to_bits() || (s.is_nan() && data_sin[i].is_nan()),
                "sin {x}: {s} vs {}",
                data_sin[i]
            );
            assert!(
                c.to_bits() == data_cos[i].to_bits() || (c.is_nan() && data_cos[i].is_nan()),
                "cos {x}: {c} vs {}",
                data_cos[i]
            );
        }
    }
}
