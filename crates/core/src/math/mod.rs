//! The general mathematics the algorithms are written in, independent of any model:
//! spatial algebra ([`spatial`]), small dense linear algebra (`dense`), the fused
//! sin/cos of joint angles (`sincos`), a dense convex QP solver ([`qp`]) and the SIMD support of the vector kernels
//! (`simd`). Nothing here imports the model, the algorithms or the control layer.

pub(crate) mod dense;
pub mod qp;
pub(crate) mod simd;
pub(crate) mod sincos;
pub mod spatial;
