//! RNEA for four configurations at once (one lane each, [`crate::math::simd::x4`]), from
//! the lanes of [`crate::algorithms::kinematics::x4::forward4`]: the scalar sweep of
//! [`super`] (`rnea_sweep` with gravity) lane by lane, with fused multiply-adds; run only
//! with AVX2 and FMA. The batch equality tests are in [`crate::algorithms::batch`].

use crate::algorithms::kinematics::x4::Poses4;
use crate::math::simd::x4::*;
use crate::model::{Model, NO_PARENT};

/// Twists, accelerations and forces of four configurations (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Rnea4 {
    v: Vec<Sv>,
    a: Vec<Sv>,
    f: Vec<Sv>,
    /// The rates, accelerations and torques, one joint's four lanes each.
    qd: Vec<X4>,
    qdd: Vec<X4>,
    tau: Vec<X4>,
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
            qd: vec![X4::zero(); n],
            qdd: vec![X4::zero(); n],
            tau: vec![X4::zero(); n],
        }
    }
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
    let (qd, qdd) = (&mut w.qd[..n], &mut w.qdd[..n]);
    gather_rows(
        vs,
        n,
        #[inline(always)]
        |i, x| qd[i] = x,
    );
    gather_rows(
        accs,
        n,
        #[inline(always)]
        |i, x| qdd[i] = x,
    );
    let g = model.gravity;
    let zero = [[X4::zero(); 3]; 2];
    let base_acc: Sv = [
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
        let s = &p.body[k].s;
        let qd = w.qd[k];
        let sv = sv_scale(s, qd);
        let vel = sv_add(&vp, &sv);
        let mut acc = sv_add(&ap, &sv_cross_motion(&vel, &sv));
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
                    let sj = sv_scale(&p.body[j].s, w.qd[j]);
                    acc = sv_add(&acc, &sv_cross_motion(&dv, &sj));
                }
            }
        }
        acc = sv_add(&acc, &sv_scale(s, w.qdd[k]));
        w.a[k] = acc;
        w.f[k] = if b.massless {
            zero
        } else {
            let y = &p.body[k].y;
            let (n0, f0) = y.mul_motion(&acc[0], &acc[1]);
            let (n1, f1) = y.mul_motion(&vel[0], &vel[1]);
            sv_add(&[n0, f0], &sv_cross_force(&vel, &[n1, f1]))
        };
    }
    for k in (0..n).rev() {
        let f = w.f[k];
        let [sw, sv] = &p.body[k].s;
        let tau = sv[2].mul_add(
            f[1][2],
            sv[1].mul_add(f[1][1], sv[0].mul_add(f[1][0], dot3(sw, &f[0]))),
        );
        // The rotor's reflected inertia (armature) acts on its joint alone.
        w.tau[k] = w.qdd[k].mul_add(X4::splat(model.bodies[k].armature), tau);
        let parent = model.bodies[k].parent;
        if parent != NO_PARENT {
            w.f[parent] = sv_add(&w.f[parent], &f);
        }
    }
    scatter(&w.tau, out);
}
