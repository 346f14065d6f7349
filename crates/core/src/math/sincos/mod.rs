//! A fused `sin`/`cos` for joint angles: one argument reduction, two minimax
//! polynomials. The reduction and kernels are those of fdlibm (as kept in musl's
//! `__rem_pio2`, `__sin`, `__cos`), accurate to within an ulp of the correctly rounded
//! result; arguments beyond `2²⁰·π/2` fall back to the standard library.
//! Forward kinematics spends most of its time here, so it matters.

#![allow(clippy::excessive_precision)] // fdlibm's constants, kept digit for digit

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;

pub(crate) const TOINT: f64 = 1.5 / f64::EPSILON;
pub(crate) const INVPIO2: f64 = std::f64::consts::FRAC_2_PI;
pub(crate) const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
pub(crate) const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

pub(crate) const S1: f64 = -1.666_666_666_666_663_243_48e-01;
pub(crate) const S2: f64 = 8.333_333_333_322_489_461_24e-03;
pub(crate) const S3: f64 = -1.984_126_982_985_794_931_34e-04;
pub(crate) const S4: f64 = 2.755_731_370_707_006_767_89e-06;
pub(crate) const S5: f64 = -2.505_076_025_340_686_341_95e-08;
pub(crate) const S6: f64 = 1.589_690_995_211_550_102_21e-10;

pub(crate) const C1: f64 = 4.166_666_666_666_660_190_37e-02;
pub(crate) const C2: f64 = -1.388_888_888_887_410_957_49e-03;
pub(crate) const C3: f64 = 2.480_158_728_947_672_941_78e-05;
pub(crate) const C4: f64 = -2.755_731_435_139_066_330_35e-07;
pub(crate) const C5: f64 = 2.087_572_321_298_174_827_90e-09;
pub(crate) const C6: f64 = -1.135_964_755_778_819_482_65e-11;

#[inline(always)]
fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

#[inline(always)]
fn exponent(x: f64) -> i64 {
    ((x.to_bits() >> 52) & 0x7ff) as i64
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        if ax < 1e-8 {
            return (x, 1.0);
        }
        return (k_sin(x, 0.0), k_cos(x, 0.0));
    }
    if ax.is_nan() || ax >= 1_647_099.0 {
        return x.sin_cos();
    }
    // Cody–Waite reduction x = n π/2 + (y0 + y1), with a second and third step when
    // the first cancels too many bits.
    let f = (x * INVPIO2 + TOINT) - TOINT;
    let n = f as i64;
    let mut r = x - f * PIO2_1;
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let ex = exponent(x);
    if ex - exponent(y0) > 16 {
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            let t = r;
            w = f * PIO2_3;
            r = t - w;
            w = f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    let (s, c) = (k_sin(y0, y1), k_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn agrees_with_the_standard_library_to_an_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -1000.0f64;
        let mut k = crate::testing::XorShift(0x9E37_79B9_7F4A_7C15);
        while x < 1000.0 {
            for &y in &[x, x * 1e-3, x * 1e-6] {
                let (s, c) = sin_cos(y);
                let (s0, c0) = y.sin_cos();
                // Relative error, or absolute (in ulps of 1) near zeros.
                let es = ulps(s, s0).min((s - s0).abs() / f64::EPSILON);
                let ec = ulps(c, c0).min((c - c0).abs() / f64::EPSILON);
                worst = worst.max(es).max(ec);
            }
            x += 1e-3 * k.next_unit();
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        for &y in &[
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::PI,
            -std::f64::consts::FRAC_PI_2,
            1e7,
            -3e9,
        ] {
            let (s, c) = sin_cos(y);
            assert!(
                (s - y.sin()).abs() <= 2e-16 && (c - y.cos()).abs() <= 2e-16,
                "{y}"
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
    }

    /// The vector kernel, four lanes at a time, gives the scalar function's bits, on
    /// random angles, near multiples of π/2 (its scalar fallback) and on the special
    /// values.
    #[cfg(target_arch = "x86_64")]
    #[test]
    #[allow(unsafe_code)]
    fn vector_sin_cos_is_the_scalar_one() {
        if !crate::math::simd::available() {
            eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
            return;
        }
        let mut k = crate::testing::XorShift(0x2545_F491_4F6C_DD1D);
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
        for i in 0..40_000 {
            let u = k.next_unit();
            xs.push((u - 0.5) * [8.0, 40.0, 2000.0][i % 3]);
        }
        let mut sin = vec![0.0; xs.len().div_ceil(4) * 4];
        let mut cos = sin.clone();
        // SAFETY: `available` checked AVX2 and FMA.
        unsafe { super::avx2::sin_cos_all(&xs, &mut sin, &mut cos) };
        for (i, &x) in xs.iter().enumerate() {
            let (s, c) = sin_cos(x);
            assert!(
                s.to_bits() == sin[i].to_bits() || (s.is_nan() && sin[i].is_nan()),
                "sin {x}: {s} vs {}",
                sin[i]
            );
            assert!(
                c.to_bits() == cos[i].to_bits() || (c.is_nan() && cos[i].is_nan()),
                "cos {x}: {c} vs {}",
                cos[i]
            );
        }
    }
}
