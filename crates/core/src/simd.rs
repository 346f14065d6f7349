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

/// `true` when the vector kernels run for this model: an x86-64 CPU with AVX2 and FMA,
/// one-axis joints only, and `OPSPACE_SIMD` not `0`.
#[inline]
pub(crate) fn enabled(model: &Model) -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    model.nq == model.bodies.len() && *ON.get_or_init(detected)
}

/// Forward kinematics (and with `WITH_INERTIAS` the world inertias `data.y`): the vector
/// twin of `kinematics::fk_unchecked` (+ `update_inertias`). Call only when
/// [`enabled`] is `true`.
#[inline]
pub(crate) fn forward<const WITH_INERTIAS: bool>(model: &Model, data: &mut Data, q: &[f64]) {
    debug_assert!(enabled(model) && q.len() == model.bodies.len());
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

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use nalgebra::{Matrix3, Vector3};

    use super::Columns;
    use crate::data::Data;
    use crate::model::{Model, NO_PARENT};
    use crate::spatial::{Motion, SpatialInertia};

    type V = __m256d;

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

    /// The sum of the four lanes.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn hsum(x: V) -> f64 {
        let s = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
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

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn forward<const WITH_INERTIAS: bool>(
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) {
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
                (m, _mm256_fmadd_pd(axis, splat(q[k]), p0), zero, axis)
            } else {
                // Rz(q) turns the first two columns; the axis column stays.
                let (s, c) = crate::sincos::sin_cos(q[k]);
                let (s, c) = (splat(s), splat(c));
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
        let mc2 = splat(hsum(_mm256_mul_pd(h, c)));
        // Column j of m(|c|² 1 − c cᵀ) is m|c|² eⱼ − (m cⱼ) c.
        let mut hc = [0.0; 4];
        // SAFETY: four numbers.
        unsafe { _mm256_storeu_pd(hc.as_mut_ptr(), h) };
        let unit = [
            _mm256_setr_pd(1.0, 0.0, 0.0, 0.0),
            _mm256_setr_pd(0.0, 1.0, 0.0, 0.0),
            _mm256_setr_pd(0.0, 0.0, 1.0, 0.0),
        ];
        let col =
            |j: usize| _mm256_fnmadd_pd(splat(hc[j]), c, _mm256_fmadd_pd(unit[j], mc2, rot(j)));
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
        let zero = _mm256_setzero_pd();
        let mut carry = Inertia {
            i: [zero; 3],
            h: zero,
            m: zero,
        };
        let mut carry_to = NO_PARENT;
        let a = data.mass_matrix.as_mut_slice();
        let supports = model.supports();
        for k in (0..n).rev() {
            let b = &model.bodies[k];
            let mut yc = load_inertia(&data.y[k]);
            if model.branches[k] {
                yc = add(&yc, &load_inertia(&data.yc[k]));
            }
            if carry_to == k {
                yc = add(&yc, &carry);
            }
            // F = Iᶜₖ Sₖ: n = I₀ ω + h × v₀, f = m v₀ − h × ω.
            let s = &data.s[k];
            let (w, v) = (vec3(&s.w), vec3(&s.v));
            let fn_ = _mm256_add_pd(combine(&yc.i, s.w.x, s.w.y, s.w.z), cross(yc.h, v));
            let ff = _mm256_fmsub_pd(yc.m, v, cross(yc.h, w));
            a[k * n + k] = hsum(_mm256_fmadd_pd(w, fn_, _mm256_mul_pd(v, ff))) + b.armature;
            let support = &supports[k];
            for &j in &support[..support.len() - 1] {
                let sj = &data.s[j];
                let x = hsum(_mm256_fmadd_pd(
                    vec3(&sj.w),
                    fn_,
                    _mm256_mul_pd(vec3(&sj.v), ff),
                ));
                a[j * n + k] = x;
                a[k * n + j] = x;
            }
            let p = b.parent;
            if p != NO_PARENT && p + 1 == k {
                carry = yc;
                carry_to = p;
            } else {
                carry_to = NO_PARENT;
                if p != NO_PARENT {
                    let sum = add(&load_inertia(&data.yc[p]), &yc);
                    store_inertia(&mut data.yc[p], &sum);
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
                    q.fill(0.0);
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
}
