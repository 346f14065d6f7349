//! ABA for four configurations at once (one lane each, [`crate::math::simd::x4`]), from
//! the lanes of [`crate::algorithms::kinematics::x4::forward4`]: the three passes of
//! [`super::aba`] lane by lane, with fused multiply-adds; run only with AVX2 and FMA. The
//! batch equality tests are in [`crate::algorithms::batch`].
//!
//! Spatial vectors are six lanes `[ω; v₀]` (motions) or `[n₀; f]` (forces); an
//! articulated inertia is 6 × 6 by columns, acting on `[ω; v₀]`.

use super::SINGULAR_PIVOT;
use crate::algorithms::kinematics::x4::{Inertia4, Poses4};
use crate::math::simd::x4::*;
use crate::model::{Model, NO_PARENT};

/// A spatial vector of four computations.
type S6 = [X4; 6];
/// A 6 × 6 matrix of four computations, by columns.
type M6 = [S6; 6];

/// The per-body lanes of the three passes (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Aba4 {
    v: Vec<S6>,
    c: Vec<S6>,
    ia: Vec<M6>,
    pa: Vec<S6>,
    uu: Vec<S6>,
    dd: Vec<X4>,
    u: Vec<X4>,
    a: Vec<S6>,
    /// The rates, torques and accelerations, one joint's four lanes each.
    qd: Vec<X4>,
    tau: Vec<X4>,
    qdd: Vec<X4>,
}

impl Aba4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nv();
        let z6 = [X4::zero(); 6];
        Self {
            v: vec![z6; n],
            c: vec![z6; n],
            ia: vec![[z6; 6]; n],
            pa: vec![z6; n],
            uu: vec![z6; n],
            dd: vec![X4::zero(); n],
            u: vec![X4::zero(); n],
            a: vec![z6; n],
            qd: vec![X4::zero(); n],
            tau: vec![X4::zero(); n],
            qdd: vec![X4::zero(); n],
        }
    }
}

#[inline(always)]
fn add6(a: &S6, b: &S6) -> S6 {
    [
        a[0] + b[0],
        a[1] + b[1],
        a[2] + b[2],
        a[3] + b[3],
        a[4] + b[4],
        a[5] + b[5],
    ]
}

#[inline(always)]
fn scale6(a: &S6, s: X4) -> S6 {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s, a[4] * s, a[5] * s]
}

#[inline(always)]
fn dot6(a: &S6, b: &S6) -> X4 {
    a[5].mul_add(
        b[5],
        a[4].mul_add(
            b[4],
            a[3].mul_add(b[3], a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))),
        ),
    )
}

#[inline(always)]
fn halves(a: &S6) -> Sv {
    [[a[0], a[1], a[2]], [a[3], a[4], a[5]]]
}

#[inline(always)]
fn join([a, b]: Sv) -> S6 {
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

/// `m x`.
#[inline(always)]
fn mat_vec6(m: &M6, x: &S6) -> S6 {
    let mut r = scale6(&m[0], x[0]);
    for j in 1..6 {
        for i in 0..6 {
            r[i] = m[j][i].mul_add(x[j], r[i]);
        }
    }
    r
}

/// `[[I₀, [h]×], [−[h]×, m 1]]` (`SpatialInertia::to_matrix6`), by columns.
#[inline(always)]
fn matrix6(y: &Inertia4) -> M6 {
    let z = X4::zero();
    let i = &y.i;
    let [hx, hy, hz] = y.h;
    let m = y.m;
    [
        [i[0], i[1], i[2], z, -hz, hy],
        [i[1], i[3], i[4], hz, z, -hx],
        [i[2], i[4], i[5], -hy, hx, z],
        [z, hz, -hy, m, z, z],
        [-hz, z, hx, z, m, z],
        [hy, -hx, z, z, z, m],
    ]
}

/// `q̈` of the four configurations whose kinematics and world inertias are in `p`, at
/// rates `vs[l]` under torques `taus[l]` (length nv each, checked by the caller), into
/// `out[l]` (nv each). `Err(())` when an articulated inertia about a joint axis is not
/// positive in some lane (nothing more is written; the caller's single calls name the
/// joint). No dynamic memory allocation.
#[inline(always)]
pub(crate) fn aba4(
    model: &Model,
    p: &Poses4,
    w: &mut Aba4,
    vs: [&[f64]; 4],
    taus: [&[f64]; 4],
    out: [&mut [f64]; 4],
) -> Result<(), ()> {
    let n = model.nv();
    let (qd, tau) = (&mut w.qd[..n], &mut w.tau[..n]);
    gather_rows(
        vs,
        n,
        #[inline(always)]
        |i, x| qd[i] = x,
    );
    gather_rows(
        taus,
        n,
        #[inline(always)]
        |i, x| tau[i] = x,
    );
    // Pass 1: velocities, velocity-product accelerations, rigid-body bias forces.
    for k in 0..n {
        let b = &model.bodies[k];
        let [sw, sv] = &p.body[k].s;
        let s = join([*sw, *sv]);
        let st = scale6(&s, w.qd[k]);
        let vel = if b.parent == NO_PARENT {
            st
        } else {
            add6(&w.v[b.parent], &st)
        };
        w.v[k] = vel;
        let mut c = join(sv_cross_motion(&halves(&vel), &halves(&st)));
        if let Some((kind, at)) = b.multi {
            if at as usize + 1 == kind.nv() {
                // `kinematics::multi_axis_correction`: Σⱼ (v_k − vⱼ) × Sⱼq̇ⱼ.
                for j in k - at as usize..k {
                    let vj = &w.v[j];
                    let dv: S6 = [
                        vel[0] - vj[0],
                        vel[1] - vj[1],
                        vel[2] - vj[2],
                        vel[3] - vj[3],
                        vel[4] - vj[4],
                        vel[5] - vj[5],
                    ];
                    let [jw, jv] = &p.body[j].s;
                    let sj = scale6(&join([*jw, *jv]), w.qd[j]);
                    c = add6(&c, &join(sv_cross_motion(&halves(&dv), &halves(&sj))));
                }
            }
        }
        w.c[k] = c;
        let y = &p.body[k].y;
        w.ia[k] = matrix6(y);
        let [vw, vv] = halves(&vel);
        let (hn, hf) = y.mul_motion(&vw, &vv);
        w.pa[k] = join(sv_cross_force(&[vw, vv], &[hn, hf]));
    }
    // Pass 2: articulated inertias, leaves to root, read where they are (a 6 × 6 of
    // lanes is 36 registers: copied by value it went through the stack twice).
    for k in (0..n).rev() {
        let [sw, sv] = &p.body[k].s;
        let s = join([*sw, *sv]);
        let (before, from_k) = w.ia.split_at_mut(k);
        let ia = &from_k[0];
        let u = mat_vec6(ia, &s);
        let d = dot6(&s, &u) + X4::splat(model.bodies[k].armature);
        // `super::singular_pivot`, lane by lane, with a margin: the lanes round `d`
        // differently from the single call, and near the bound the two could decide
        // differently; a group with a pivot within twice the bound is left to the
        // single calls, which decide it.
        let mut scale = X4::zero();
        for i in 0..6 {
            scale = scale.max(ia[i][i]);
        }
        if (d - scale * (2.0 * SINGULAR_PIVOT)).any_not_positive() || d.any_not_positive() {
            return Err(());
        }
        let uk = w.tau[k] - dot6(&s, &w.pa[k]);
        w.uu[k] = u;
        w.dd[k] = d;
        w.u[k] = uk;
        let parent = model.bodies[k].parent;
        if parent != NO_PARENT {
            let inv_d = X4::splat(1.0) / d;
            // Iᵃ' = Iᵃ − U Uᵀ / D column by column, each added into the parent's and
            // into Iᵃ' c as it is made (Iᵃ' itself is not kept).
            let pp = &mut before[parent];
            let c = &w.c[k];
            let mut iac = [X4::zero(); 6];
            for j in 0..6 {
                let f = -(u[j] * inv_d);
                for i in 0..6 {
                    let x = f.mul_add(u[i], ia[j][i]);
                    iac[i] = x.mul_add(c[j], iac[i]);
                    pp[j][i] += x;
                }
            }
            let pa2 = add6(&add6(&w.pa[k], &iac), &scale6(&u, uk * inv_d));
            w.pa[parent] = add6(&w.pa[parent], &pa2);
        }
    }
    // Pass 3: accelerations, root to leaves.
    let g = model.gravity;
    let z = X4::zero();
    let base: S6 = [z, z, z, X4::splat(-g.x), X4::splat(-g.y), X4::splat(-g.z)];
    for k in 0..n {
        let parent = model.bodies[k].parent;
        let ap = if parent == NO_PARENT {
            base
        } else {
            w.a[parent]
        };
        let a1 = add6(&ap, &w.c[k]);
        let qdd = (w.u[k] - dot6(&w.uu[k], &a1)) / w.dd[k];
        w.qdd[k] = qdd;
        let [sw, sv] = &p.body[k].s;
        w.a[k] = add6(&a1, &scale6(&join([*sw, *sv]), qdd));
    }
    scatter(&w.qdd, out);
    Ok(())
}
