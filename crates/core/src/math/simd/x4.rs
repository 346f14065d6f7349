//! Four configurations side by side: [`X4`], one number of four independent
//! computations (structure of arrays), and the 3-vectors and 3×3 matrices of them the
//! batch kernels are written in.
//!
//! On x86-64 an `X4` is one 256-bit register (`__m256d`) and each operation one AVX2 or
//! FMA instruction, written as its intrinsic: left to the compiler, lane-by-lane
//! arithmetic on `[f64; 4]` came out partly as pairs of 128-bit halves shuffled
//! together, several times the instructions. The kernels written in `X4` run only
//! inside [`super::wide`] once [`super::available`] has checked AVX2 and FMA (the batch
//! driver checks it before any group, and debug builds assert it in every operation);
//! making, copying and reading an `X4` ([`X4::zero`], [`X4::splat`], [`X4::from_array`],
//! [`X4::to_array`]) needs no instruction set, so the set-up sized lanes are made anywhere.
//! Elsewhere an `X4` is `[f64; 4]` with the same operations lane by lane.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

#[cfg(target_arch = "x86_64")]
type Raw = __m256d;
#[cfg(not(target_arch = "x86_64"))]
type Raw = [f64; 4];

/// One number of four independent computations, lane `l` the `l`-th's.
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct X4(Raw);

impl std::fmt::Debug for X4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "X4({:?})", self.to_array())
    }
}

impl Default for X4 {
    #[inline(always)]
    fn default() -> Self {
        Self::zero()
    }
}

/// An operation on `X4`s: the AVX2/FMA `intrinsic` on x86-64, elsewhere `lane` (a
/// function of the operands' lane values) lane by lane.
macro_rules! op {
    ($intrinsic:ident, $lane:expr, $($x:expr),*) => {{
        #[cfg(target_arch = "x86_64")]
        {
            debug_assert!(super::available(), "X4 arithmetic without AVX2 and FMA");
            // SAFETY: `X4` arithmetic runs only where AVX2 and FMA were checked (module
            // documentation); the intrinsic touches no memory.
            X4(unsafe { $intrinsic($($x.0),*) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let lane = $lane;
            let operands = [$($x.to_array()),*];
            X4(std::array::from_fn(|l| lane(operands.map(|o| o[l]))))
        }
    }};
}

impl X4 {
    /// The four lanes `a`.
    #[inline(always)]
    pub(crate) fn from_array(a: [f64; 4]) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `__m256d` is four `f64`s, any bits valid; a copy, no instruction set.
            Self(unsafe { std::mem::transmute::<[f64; 4], __m256d>(a) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Self(a)
        }
    }

    /// The four lanes.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [f64; 4] {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: as `from_array`.
            unsafe { std::mem::transmute::<__m256d, [f64; 4]>(self.0) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.0
        }
    }

    /// All four lanes `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> Self {
        Self::from_array([x; 4])
    }

    /// The four numbers `x[at..at + 4]`.
    #[inline(always)]
    pub(crate) fn load(x: &[f64], at: usize) -> Self {
        let x: &[f64; 4] = x[at..at + 4].try_into().expect("four numbers");
        Self::from_array(*x)
    }

    /// `self · b + c`, fused (one rounding).
    #[inline(always)]
    pub(crate) fn mul_add(self, b: X4, c: X4) -> Self {
        op!(
            _mm256_fmadd_pd,
            |[a, b, c]: [f64; 3]| a.mul_add(b, c),
            self,
            b,
            c
        )
    }

    /// `self · b + c` for a constant `b`, fused.
    #[inline(always)]
    pub(crate) fn mul_add_s(self, b: f64, c: X4) -> Self {
        self.mul_add(X4::splat(b), c)
    }

    /// The larger of `self` and `o` lane by lane, `self` where either is NaN: with
    /// `self` a running maximum started from a number, NaN lanes of `o` are passed over,
    /// as by `f64::max`.
    #[inline(always)]
    pub(crate) fn max(self, o: X4) -> Self {
        // `maxpd a, b` gives `b` where either is NaN.
        op!(
            _mm256_max_pd,
            |[a, b]: [f64; 2]| if a > b { a } else { b },
            o,
            self
        )
    }

    /// The smaller of `self` and `o` lane by lane, `self` where either is NaN (as
    /// [`X4::max`]).
    #[inline(always)]
    pub(crate) fn min(self, o: X4) -> Self {
        op!(
            _mm256_min_pd,
            |[a, b]: [f64; 2]| if a < b { a } else { b },
            o,
            self
        )
    }

    /// `|self|` lane by lane (the sign bit cleared).
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        op!(
            _mm256_andnot_pd,
            |[m, x]: [f64; 2]| f64::from_bits(!m.to_bits() & x.to_bits()),
            X4::splat(-0.0),
            self
        )
    }

    /// `|self|` with the sign of `s`, lane by lane (as `f64::copysign`).
    #[inline(always)]
    pub(crate) fn copysign(self, s: X4) -> Self {
        let sign = op!(
            _mm256_and_pd,
            |[m, x]: [f64; 2]| f64::from_bits(m.to_bits() & x.to_bits()),
            X4::splat(-0.0),
            s
        );
        op!(
            _mm256_or_pd,
            |[a, b]: [f64; 2]| f64::from_bits(a.to_bits() | b.to_bits()),
            self.abs(),
            sign
        )
    }

    /// The square root, lane by lane (correctly rounded, as `f64::sqrt`).
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        op!(_mm256_sqrt_pd, |[a]: [f64; 1]| a.sqrt(), self)
    }

    /// `true` when any lane is NaN or not above zero.
    #[inline(always)]
    pub(crate) fn any_not_positive(self) -> bool {
        self.to_array().iter().any(|&x| x.is_nan() || x <= 0.0)
    }

    /// Zero in every lane.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Self::from_array([0.0; 4])
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $intrinsic:ident, $op:tt) => {
        impl $trait for X4 {
            type Output = X4;
            #[inline(always)]
            fn $method(self, o: X4) -> X4 {
                op!($intrinsic, |[a, b]: [f64; 2]| a $op b, self, o)
            }
        }
    };
}
lanewise!(Add, add, _mm256_add_pd, +);
lanewise!(Sub, sub, _mm256_sub_pd, -);
lanewise!(Mul, mul, _mm256_mul_pd, *);
lanewise!(Div, div, _mm256_div_pd, /);

impl Mul<f64> for X4 {
    type Output = X4;
    #[inline(always)]
    fn mul(self, o: f64) -> X4 {
        self * X4::splat(o)
    }
}

impl Neg for X4 {
    type Output = X4;
    /// The sign bit flipped (`-0.0 ^ x`), as `-x` lane by lane.
    #[inline(always)]
    fn neg(self) -> X4 {
        op!(
            _mm256_xor_pd,
            |[m, x]: [f64; 2]| f64::from_bits(m.to_bits() ^ x.to_bits()),
            X4::splat(-0.0),
            self
        )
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
    X4::from_array([x[0][k], x[1][k], x[2][k], x[3][k]])
}

/// The 4×4 transpose: lane `l` of result `i` is lane `i` of `x[l]`.
#[inline(always)]
pub(crate) fn transpose4(x: [X4; 4]) -> [X4; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        debug_assert!(super::available(), "X4 arithmetic without AVX2 and FMA");
        let [a, b, c, d] = x.map(|x| x.0);
        // SAFETY: as `op!`: AVX only, no memory.
        unsafe {
            let (ab0, ab1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
            let (cd0, cd1) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
            [
                X4(_mm256_permute2f128_pd(ab0, cd0, 0x20)),
                X4(_mm256_permute2f128_pd(ab1, cd1, 0x20)),
                X4(_mm256_permute2f128_pd(ab0, cd0, 0x31)),
                X4(_mm256_permute2f128_pd(ab1, cd1, 0x31)),
            ]
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let x = x.map(X4::to_array);
        std::array::from_fn(|i| X4(std::array::from_fn(|l| x[l][i])))
    }
}

/// Lane `l` of every `xs[i]` into `out[l][i]` (each `out[l]` as long as `xs`): the
/// four lanes of a batch kernel's result back into the four rows, four numbers at a
/// time by [`transpose4`].
#[inline(always)]
pub(crate) fn scatter(xs: &[X4], out: [&mut [f64]; 4]) {
    let n = xs.len();
    let [o0, o1, o2, o3] = out;
    let (o0, o1, o2, o3) = (&mut o0[..n], &mut o1[..n], &mut o2[..n], &mut o3[..n]);
    let whole = n - n % 4;
    for i in (0..whole).step_by(4) {
        let [t0, t1, t2, t3] = transpose4([xs[i], xs[i + 1], xs[i + 2], xs[i + 3]]);
        o0[i..i + 4].copy_from_slice(&t0.to_array());
        o1[i..i + 4].copy_from_slice(&t1.to_array());
        o2[i..i + 4].copy_from_slice(&t2.to_array());
        o3[i..i + 4].copy_from_slice(&t3.to_array());
    }
    for i in whole..n {
        let x = xs[i].to_array();
        (o0[i], o1[i], o2[i], o3[i]) = (x[0], x[1], x[2], x[3]);
    }
}

/// Entry `i` of the four rows `rows[l]` as the lanes of one number, handed to
/// `put(i, x)` for every `i < n` (each row at least `n` long): the inverse of
/// [`scatter`], four numbers at a time by [`transpose4`]. `put` must be marked
/// `#[inline(always)]` (its body is compiled inside the caller's AVX2 function), and is
/// best given a slice of its own to write: a closure that borrows the kernel's whole
/// workspace cost `aba_batch` 15–20 %.
#[inline(always)]
pub(crate) fn gather_rows(rows: [&[f64]; 4], n: usize, mut put: impl FnMut(usize, X4)) {
    let rows = rows.map(|r| &r[..n]);
    let whole = n - n % 4;
    for i in (0..whole).step_by(4) {
        let t = transpose4(rows.map(|r| X4::load(r, i)));
        for (j, x) in t.into_iter().enumerate() {
            put(i + j, x);
        }
    }
    for i in whole..n {
        put(i, gather(rows, i));
    }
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
