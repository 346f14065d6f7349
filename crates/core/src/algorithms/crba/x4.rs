//! CRBA's composite-inertia sweep for four configurations at once (one lane each,
//! [`crate::math::simd::x4`]), from the lanes of
//! [`crate::algorithms::kinematics::x4::forward4`]: the scalar sweep's expressions of
//! [`super`] lane by lane, with fused multiply-adds; run only with AVX2 and FMA. The
//! batch equality tests are in [`crate::algorithms::batch`].

use crate::algorithms::kinematics::x4::Poses4;
use crate::math::simd::x4::*;
use crate::model::{Model, NO_PARENT};

/// `A` of four configurations (set-up sized, reused).
#[derive(Debug, Clone)]
pub(crate) struct Composite4 {
    /// `A` of the four configurations, column-major, one lane each. Entries between
    /// joints on different branches are structural zeros: set here once, never written.
    a: Vec<X4>,
}

impl Composite4 {
    /// The lanes for `model`.
    pub(crate) fn new(model: &Model) -> Self {
        let n = model.nv();
        Self {
            a: vec![X4::zero(); n * n],
        }
    }

    /// `A`'s lanes, column-major (entry `(r, c)` at `r + c n`), as [`composite4`] left
    /// them; a factorization in place ([`crate::algorithms::cholesky::x4::factorize4`])
    /// writes only entries on support chains, which [`composite4`] rewrites.
    pub(crate) fn lanes(&mut self) -> &mut [X4] {
        &mut self.a
    }
}

/// `A` of the four configurations whose kinematics and world inertias are in `p`, into
/// `out[l]` (n × n each, every entry written; `A` is symmetric, so column-major and
/// row-major are one). The world inertias of `p` become the composite ones: each body's
/// is added to its parent's, leaves first. No dynamic memory allocation.
#[inline(always)]
pub(crate) fn crba4(model: &Model, p: &mut Poses4, c: &mut Composite4, out: [&mut [f64]; 4]) {
    composite4(model, p, c);
    scatter(&c.a, out);
}

/// `A` of the four configurations whose kinematics and world inertias are in `p`, kept
/// in the lanes of `c` ([`Composite4::lanes`]); the world inertias become the composite
/// ones, as [`crba4`].
#[inline(always)]
pub(crate) fn composite4(model: &Model, p: &mut Poses4, c: &mut Composite4) {
    let n = model.nv();
    let supports = model.supports();
    for k in (0..n).rev() {
        let b = &model.bodies[k];
        let body = &p.body[k];
        let yc = body.y;
        // F = Iᶜₖ Sₖ, A[j, k] = Sⱼ · F for every joint j that supports k.
        let [w, v] = &body.s;
        let (fn_, ff) = yc.mul_motion(w, v);
        #[inline(always)]
        fn dot(s: &[V3; 2], n: &V3, f: &V3) -> X4 {
            let [w, v] = s;
            v[2].mul_add(f[2], v[1].mul_add(f[1], v[0].mul_add(f[0], dot3(w, n))))
        }
        c.a[k * n + k] = dot(&body.s, &fn_, &ff) + X4::splat(b.armature);
        let support = &supports[k];
        for &j in &support[..support.len() - 1] {
            let x = dot(&p.body[j].s, &fn_, &ff);
            c.a[j * n + k] = x;
            c.a[k * n + j] = x;
        }
        if b.parent != NO_PARENT {
            let parent = &mut p.body[b.parent].y;
            *parent = parent.add(&yc);
        }
    }
}
