//! SIMD support shared by the vector kernels: CPU detection, [`wide`], the lane layouts
//! that [`crate::algorithms::Data`] stores for the kernels, and ([`lanes`], x86-64 only)
//! the register forms of 3-vectors, 3×3 matrices and spatial inertias the kernels are
//! written in.
//!
//! The kernels themselves sit beside their scalar twins, each in an `avx2.rs` next to
//! the algorithm's module: forward kinematics ([`crate::algorithms::kinematics`]), the
//! composite-inertia sweep of CRBA ([`crate::algorithms::crba`]), the propagator route
//! of `Λ` (`control::propagators`) and the vector sin/cos ([`crate::math::sincos`]).
//! Each algorithm has one dispatch point, which runs its kernel when
//! [`available`] and its scalar code otherwise. `OPSPACE_SIMD=0` in the environment (read
//! once) forces the scalar code everywhere.
//!
//! This module imports nothing of the crate but [`crate::math::spatial`].
//!
//! [`x4`] is the other layout: four configurations side by side, one lane each, for
//! the batch kernels (`crate::algorithms::batch`).

// The vector code calls `core::arch` intrinsics, which are `unsafe`: their only
// requirement is the CPU feature, checked by [`available`] before any kernel runs, plus
// in-bounds pointers, which every load and store takes from a reference to the data it
// reads or writes.
#![allow(unsafe_code)]

use std::sync::OnceLock;

#[cfg(target_arch = "x86_64")]
pub(crate) mod lanes;
pub(crate) mod x4;

/// An aligned copy of a rotation's three columns, each `[x, y, z, 0]`.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Columns(pub [[f64; 4]; 3]);

/// An articulated-body inertia (6×6, world frame, acting on `[ω; v₀]`) in lanes: its six
/// columns, each as rows 0–2 and rows 3–5 (`[x, y, z, 0]` each).
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Articulated(pub [[f64; 4]; 12]);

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

/// `true` on an x86-64 CPU with AVX2 and FMA, unless `OPSPACE_SIMD` is `0` (read once,
/// by the first call; [`crate::algorithms::Data::new`] makes that call so that no
/// algorithm does).
#[inline]
pub(crate) fn available() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(detected)
}

/// `true` when this process runs the vector kernels (the single calls' AVX2 sweeps and
/// the batches' four configurations side by side): an x86-64 CPU with AVX2 and FMA, and
/// `OPSPACE_SIMD` not `0`. Results agree with the scalar code to rounding either way.
pub fn vector_kernels() -> bool {
    available()
}

/// Runs `f` compiled for AVX2 and FMA when [`available`], else as it is: for loops that
/// are elementwise over slices of a length known at compile time, which the compiler then
/// vectorizes four numbers wide instead of the baseline's two. Elementwise vectorization
/// changes no rounding and Rust never fuses a multiply and an add on its own, so both
/// builds give the same bits. `f` must be a closure marked `#[inline(always)]`, so that
/// its loops are compiled inside the AVX2 function.
#[inline(always)]
pub(crate) fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if available() {
        // SAFETY: `available` checked AVX2 and FMA.
        return unsafe { wide_avx2(f) };
    }
    f()
}

/// `f` compiled with AVX2 and FMA ([`wide`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn wide_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}
