//! Four configurations side by side: [`X4`], one number of four independent
//! computations (structure of arrays), and the 3-vectors and 3×3 matrices of them the
//! batch kernels are written in.
//!
//! Every operation is elementwise over the four lanes, written on `[f64; 4]`: compiled
//! inside an AVX2 and FMA function ([`super::wide`]) each is one 256-bit instruction.
//! The kernels written in it run only there (their callers fall back to the single
//! calls elsewhere): [`X4::mul_add`] is a fused multiply-add, which without FMA would
//! be a call to a software routine. Safe code: the compiler does the vectorizing.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// One number of four independent computations, lane `l` the `l`-th's.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct X4(pub(crate) [f64; 4]);

impl X4 {
    /// All four lanes `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> Self {
        Self([x; 4])
    }

    /// The four numbers `x[at..at + 4]`.
    #[inline(always)]
    pub(crate) fn load(x: &[f64], at: usize) -> Self {
        Self([x[at], x[at + 1], x[at + 2], x[at + 3]])
    }

    /// `self · b + c`, fused (one rounding).
    #[inline(always)]
    pub(crate) fn mul_add(self, b: X4, c: X4) -> Self {
        let (a, b, c) = (self.0, b.0, c.0);
        Self([
            a[0].mul_add(b[0], c[0]),
            a[1].mul_add(b[1], c[1]),
            a[2].mul_add(b[2], c[2]),
            a[3].mul_add(b[3], c[3]),
        ])
    }

    /// `self · b + c` for a constant `b`, fused.
    #[inline(always)]
    pub(crate) fn mul_add_s(self, b: f64, c: X4) -> Self {
        self.mul_add(X4::splat(b), c)
    }

    /// The larger of `self` and `o`, lane by lane (`f64::max`).
    #[inline(always)]
    pub(crate) fn max(self, o: X4) -> Self {
        let (a, b) = (self.0, o.0);
        Self([
            a[0].max(b[0]),
            a[1].max(b[1]),
            a[2].max(b[2]),
            a[3].max(b[3]),
        ])
    }

    /// `true` when any lane is NaN or not above zero.
    #[inline(always)]
    pub(crate) fn any_not_positive(self) -> bool {
        self.0.iter().any(|&x| x.is_nan() || x <= 0.0)
    }

    /// Zero in every lane.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Self([0.0; 4])
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for X4 {
            type Output = X4;
            #[inline(always)]
            fn $method(self, o: X4) -> X4 {
                X4([
                    self.0[0] $op o.0[0],
                    self.0[1] $op o.0[1],
                    self.0[2] $op o.0[2],
                    self.0[3] $op o.0[3],
                ])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Mul<f64> for X4 {
    type Output = X4;
    #[inline(always)]
    fn mul(self, o: f64) -> X4 {
        X4(self.0.map(|x| x * o))
    }
}

impl Neg for X4 {
    type Output = X4;
    #[inline(always)]
    fn neg(self) -> X4 {
        X4(self.0.map(|x| -x))
    }
}

impl AddAssign for X4 {
    #[inline(always)]
    fn add_assign(&mut self, o: X4) {
        *self = *self + o;
    }
}

/// A 3-vector of four computations.
pub(crate) type V3 = [X4; 3];

/// A 3×3 matrix of four computations, by columns (`m[j]` is column `j`).
pub(crate) type M3 = [V3; 3];

/// `a + b`.
#[inline(always)]
pub(crate) fn add3(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a · b` (`a₀b₀ + a₁b₁ + a₂b₂`, left to right, fused).
#[inline(always)]
pub(crate) fn dot3(a: &V3, b: &V3) -> X4 {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}

/// `a × b`.
#[inline(always)]
pub(crate) fn cross3(a: &V3, b: &V3) -> V3 {
    [
        a[1].mul_add(b[2], -(a[2] * b[1])),
        a[2].mul_add(b[0], -(a[0] * b[2])),
        a[0].mul_add(b[1], -(a[1] * b[0])),
    ]
}

/// `[f(0), f(1), f(2)]`, inlined (`std::array::from_fn` is a loop the compiler leaves
/// out of line, where its body loses the AVX2 code generation).
#[inline(always)]
pub(crate) fn arr3<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// `m t` for a constant 3-vector `t` (the same in every lane).
#[inline(always)]
pub(crate) fn mat_vec_const(m: &M3, t: &nalgebra::Vector3<f64>) -> V3 {
    arr3(
        #[inline(always)]
        |i| m[2][i].mul_add_s(t.z, m[1][i].mul_add_s(t.y, m[0][i] * t.x)),
    )
}

/// `m t` for a constant 3×3 matrix `t`.
#[inline(always)]
pub(crate) fn mat_mat_const(m: &M3, t: &nalgebra::Matrix3<f64>) -> M3 {
    arr3(
        #[inline(always)]
        |j| mat_vec_const(m, &t.column(j).into_owned()),
    )
}

/// `m t` for a 3-vector `t` of four computations.
#[inline(always)]
pub(crate) fn mat_vec(m: &M3, t: &V3) -> V3 {
    arr3(
        #[inline(always)]
        |i| m[2][i].mul_add(t[2], m[1][i].mul_add(t[1], m[0][i] * t[0])),
    )
}

/// `m t` for a 3×3 matrix `t` of four computations.
#[inline(always)]
pub(crate) fn mat_mat(m: &M3, t: &M3) -> M3 {
    [mat_vec(m, &t[0]), mat_vec(m, &t[1]), mat_vec(m, &t[2])]
}

/// A constant 3-vector in every lane.
#[inline(always)]
pub(crate) fn splat3(v: &nalgebra::Vector3<f64>) -> V3 {
    [X4::splat(v.x), X4::splat(v.y), X4::splat(v.z)]
}

/// A constant 3×3 matrix in every lane.
#[inline(always)]
pub(crate) fn splat_m3(m: &nalgebra::Matrix3<f64>) -> M3 {
    arr3(
        #[inline(always)]
        |j| splat3(&m.column(j).into_owned()),
    )
}

/// Entry `k` of each of four vectors, as the four lanes of one number.
#[inline(always)]
pub(crate) fn gather(x: [&[f64]; 4], k: usize) -> X4 {
    X4([x[0][k], x[1][k], x[2][k], x[3][k]])
}

/// A spatial vector of four computations: `(ω, v₀)` of a motion, `(n₀, f)` of a force.
pub(crate) type Sv = [V3; 2];

/// `a + b`.
#[inline(always)]
pub(crate) fn sv_add(a: &Sv, b: &Sv) -> Sv {
    [add3(&a[0], &b[0]), add3(&a[1], &b[1])]
}

/// `a s`.
#[inline(always)]
pub(crate) fn sv_scale(a: &Sv, s: X4) -> Sv {
    [
        [a[0][0] * s, a[0][1] * s, a[0][2] * s],
        [a[1][0] * s, a[1][1] * s, a[1][2] * s],
    ]
}

/// `a ×ₘ b = (ω × ω', ω × v' + v × ω')` (`Motion::cross_motion`).
#[inline(always)]
pub(crate) fn sv_cross_motion(a: &Sv, b: &Sv) -> Sv {
    [
        cross3(&a[0], &b[0]),
        add3(&cross3(&a[0], &b[1]), &cross3(&a[1], &b[0])),
    ]
}

/// `a ×* f = (ω × n + v × f, ω × f)` (`Motion::cross_force`).
#[inline(always)]
pub(crate) fn sv_cross_force(a: &Sv, f: &Sv) -> Sv {
    [
        add3(&cross3(&a[0], &f[0]), &cross3(&a[1], &f[1])),
        cross3(&a[0], &f[1]),
    ]
}
