//! The vector twins of the propagator route's two loops (AVX2 and FMA, x86-64): the
//! articulated-inertia sweep, and one body's step over the task columns. The same
//! quantities as the scalar code of [`super`] up to the rounding of fused multiply-adds
//! (the equality tests are in [`super`]).

// `core::arch` intrinsics are `unsafe`: their only requirement is the CPU feature, which
// the dispatch point checks before calling in, plus in-bounds pointers, which every load
// and store takes from a reference to the data it reads or writes.
#![allow(unsafe_code)]

use std::arch::x86_64::*;

use crate::algorithms::data::Data;
use crate::math::simd::lanes::*;
use crate::model::{Model, NO_PARENT};

/// [`super::propagate_body`], four columns at a time: per group, `r` is six FMAs of
/// the rows of `Φ` (kept in registers for the update that follows), and `Λ⁻¹`'s
/// columns are FMAs along `r`. The last group of a range is masked (masked loads and
/// partial stores touch no memory past the range). The caller checked that `c1 ≤ m`,
/// `phi.len() ≥ 6m`, `r.len() ≥ m`, `lam.len() ≥ m²`.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn propagate_body(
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
            let rows: [V; 6] = std::array::from_fn(|i| _mm256_maskload_pd(pp.add(i * m + c), mask));
            let mut acc = _mm256_mul_pd(sv[0], rows[0]);
            for i in 1..6 {
                acc = _mm256_fmadd_pd(sv[i], rows[i], acc);
            }
            store_first(rp.add(c), acc, c1 - c);
            for i in 0..6 {
                let x = _mm256_fmadd_pd(fv[i], acc, rows[i]);
                store_first(pp.add(i * m + c), x, c1 - c);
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
                store_first(col.add(a), _mm256_fmadd_pd(ra, rb, x), c1 - a);
                a += 4;
            }
        }
    }
}

/// The articulated-inertia sweep over `active` (see [`super::articulated_sweep`]).
///
/// # Safety
/// The CPU has AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn articulated_sweep(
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
