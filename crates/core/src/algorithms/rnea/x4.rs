//! RNEA for four configurations at once (one lane each, [`crate::math::simd::x4`]), from
//! the lanes of [`crate::algorithms::kinematics::x4::forward4`]: the scalar sweep of
//! [`super`] (`rnea_sweep` with gravity) lane by lane, with fused multiply-adds; run only
//! with AVX2 and FMA. The batch equality tests are in [`crate::algorithms::batch`].

use crate::algorithms::kinematics::x4::Poses4;
use crate::math::simd::x4::*;
use crate::model::{Model, NO_PARENT};

/// A spatial vector of four computations: `(ω, v₀)` of a motion, `(n₀, f)` of a force.
type S4 = [V3; 2];

/// Twists, accelerations and forces of four configurations (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Rnea4 {
    v: Vec<S4>,
    a: Vec<S4>,
    f: Vec<S4>,
}

impl Rnea4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let zero = [[X4::zero(); 3]; 2];
        let n = model.nv();
        Self {
            v: vec![zero; n],
            a: vec![zero; n],
            f: vec![zero; n],
        }
    }
}

/// Entry `k` of each of four vectors.
#[inline(always)]
fn lanes(x: [&[f64]; 4], k: usize) -> X4 {
    X4([x[0][k], x[1][k], x[2][k], x[3][k]])
}

#[inline(always)]
fn add6(a: &S4, b: &S4) -> S4 {
    [add3(&a[0], &b[0]), add3(&a[1], &b[1])]
}

#[inline(always)]
fn scale6(a: &S4, s: X4) -> S4 {
    [
        [a[0][0] * s, a[0][1] * s, a[0][2] * s],
        [a[1][0] * s, a[1][1] * s, a[1][2] * s],
    ]
}

/// `a ×ₘ b = (ω × ω', ω × v' + v × ω')`.
#[inline(always)]
fn cross_motion(a: &S4, b: &S4) -> S4 {
    [
        cross3(&a[0], &b[0]),
        add3(&cross3(&a[0], &b[1]), &cross3(&a[1], &b[0])),
    ]
}

/// `a ×* f = (ω × n + v × f, ω × f)`.
#[inline(always)]
fn cross_force(a: &S4, f: &S4) -> S4 {
    [
        add3(&cross3(&a[0], &f[0]), &cross3(&a[1], &f[1])),
        cross3(&a[0], &f[1]),
    ]
}

/// `τ = A q̈ + b + g` of the four configurations whose kinematics and world inertias are
/// in `p`, at rates `vs[l]` and accelerations `accs[l]` (length nv each, checked by the
/// caller), into `out[l]` (nv each). No dynamic memory allocation.
#[inline(always)]
pub(crate) fn rnea4(
    model: &Model,
    p: &Poses4,
    w: &mut Rnea4,
    vs: [&[f64]; 4],
    accs: [&[f64]; 4],
    out: [&mut [f64]; 4],
) {
    let n = model.nv();
    let g = model.gravity;
    let zero = [[X4::zero(); 3]; 2];
    let base_acc: S4 = [
        [X4::zero(); 3],
        [X4::splat(-g.x), X4::splat(-g.y), X4::splat(-g.z)],
    ];
    for k in 0..n {
        let b = &model.bodies[k];
        let (vp, ap) = if b.parent == NO_PARENT {
            (zero, base_acc)
        } else {
            (w.v[b.parent], w.a[b.parent])
        };
        let s = &p.s[k];
        let qd = lanes(vs, k);
        let sv = scale6(s, qd);
        let vel = add6(&vp, &sv);
        let mut acc = add6(&ap, &cross_motion(&vel, &sv));
        w.v[k] = vel;
        if let Some((kind, at)) = b.multi {
            if at as usize + 1 == kind.nv() {
                // `kinematics::multi_axis_correction`: Σⱼ (v_k − vⱼ) × Sⱼq̇ⱼ over the
                // joint's other axis bodies.
                for j in k - at as usize..k {
                    let dv = [
                        [
                            vel[0][0] - w.v[j][0][0],
                            vel[0][1] - w.v[j][0][1],
                            vel[0][2] - w.v[j][0][2],
                        ],
                        [
                            vel[1][0] - w.v[j][1][0],
                            vel[1][1] - w.v[j][1][1],
                            vel[1][2] - w.v[j][1][2],
                        ],
                    ];
                    let sj = scale6(&p.s[j], lanes(vs, j));
                    acc = add6(&acc, &cross_motion(&dv, &sj));
                }
            }
        }
        acc = add6(&acc, &scale6(s, lanes(accs, k)));
        w.a[k] = acc;
        w.f[k] = if b.massless {
            zero
        } else {
            let y = &p.y[k];
            let (n0, f0) = y.mul_motion(&acc[0], &acc[1]);
            let (n1, f1) = y.mul_motion(&vel[0], &vel[1]);
            add6(&[n0, f0], &cross_force(&vel, &[n1, f1]))
        };
    }
    let [o0, o1, o2, o3] = out;
    for k in (0..n).rev() {
        let f = w.f[k];
        let [sw, sv] = &p.s[k];
        let mut tau = sv[2].mul_add(
            f[1][2],
            sv[1].mul_add(f[1][1], sv[0].mul_add(f[1][0], dot3(sw, &f[0]))),
        );
        // The rotor's reflected inertia (armature) acts on its joint alone.
        tau = lanes(accs, k).mul_add(X4::splat(model.bodies[k].armature), tau);
        o0[k] = tau.0[0];
        o1[k] = tau.0[1];
        o2[k] = tau.0[2];
        o3[k] = tau.0[3];
        let parent = model.bodies[k].parent;
        if parent != NO_PARENT {
            w.f[parent] = add6(&w.f[parent], &f);
        }
    }
}
