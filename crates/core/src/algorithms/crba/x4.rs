//! CRBA's composite-inertia sweep for four configurations at once (one lane each,
//! [`crate::math::simd::x4`]), from the lanes of
//! [`crate::algorithms::kinematics::x4::forward4`]: the scalar sweep's expressions of
//! [`super`] lane by lane, with fused multiply-adds; run only with AVX2 and FMA. The
//! batch equality tests are in [`crate::algorithms::batch`].

use crate::algorithms::kinematics::x4::{Inertia4, Poses4};
use crate::math::simd::x4::*;
use crate::model::{Model, NO_PARENT};

/// The composite inertias and `A` of four configurations (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Composite4 {
    /// What the children of a branch point left for it.
    yc: Vec<Inertia4>,
    /// `A` of the four configurations, column-major, one lane each. Entries between
    /// joints on different branches are structural zeros: set here once, never written.
    a: Vec<X4>,
}

impl Composite4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nv();
        Self {
            yc: vec![Inertia4::default(); n],
            a: vec![X4::zero(); n * n],
        }
    }
}

/// `A` of the four configurations whose kinematics and world inertias are in `p`, into
/// `out[l]` (n × n each, every entry written; `A` is symmetric, so column-major and
/// row-major are one). No dynamic memory allocation.
#[inline(always)]
pub(crate) fn crba4(model: &Model, p: &Poses4, c: &mut Composite4, out: [&mut [f64]; 4]) {
    let n = model.nv();
    for (y, &branch) in c.yc.iter_mut().zip(&model.branches) {
        if branch {
            *y = Inertia4::default();
        }
    }
    let supports = model.supports();
    let mut carry = Inertia4::default();
    let mut carry_to = NO_PARENT;
    for k in (0..n).rev() {
        let b = &model.bodies[k];
        let mut yc = p.y[k];
        if model.branches[k] {
            yc = yc.add(&c.yc[k]);
        }
        if carry_to == k {
            yc = yc.add(&carry);
        }
        // F = Iᶜₖ Sₖ, A[j, k] = Sⱼ · F for every joint j that supports k.
        let [w, v] = &p.s[k];
        let (fn_, ff) = yc.mul_motion(w, v);
        #[inline(always)]
        fn dot(s: &[V3; 2], n: &V3, f: &V3) -> X4 {
            let [w, v] = s;
            v[2].mul_add(f[2], v[1].mul_add(f[1], v[0].mul_add(f[0], dot3(w, n))))
        }
        c.a[k * n + k] = dot(&p.s[k], &fn_, &ff) + X4::splat(b.armature);
        let support = &supports[k];
        for &j in &support[..support.len() - 1] {
            let x = dot(&p.s[j], &fn_, &ff);
            c.a[j * n + k] = x;
            c.a[k * n + j] = x;
        }
        let parent = b.parent;
        if parent != NO_PARENT && parent + 1 == k {
            carry = yc;
            carry_to = parent;
        } else {
            carry_to = NO_PARENT;
            if parent != NO_PARENT {
                c.yc[parent] = c.yc[parent].add(&yc);
            }
        }
    }
    scatter(&c.a, out);
}
