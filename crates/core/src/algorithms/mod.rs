//! The rigid-body algorithms on a [`crate::Model`] and its workspace [`Data`], each in
//! its own module, all `algo(model, data, q, ...)`: forward kinematics
//! ([`kinematics`]), frame Jacobians and `J̇ q̇` ([`jacobian`]), CRBA ([`crba`]), RNEA
//! ([`rnea`]), ABA ([`aba`]), the tree-sparse factorization of `A` ([`cholesky`]) and
//! the centre of mass and centroidal momentum ([`centroidal`]).
//! A vector kernel sits beside its scalar twin (`kinematics/avx2.rs`, `crba/avx2.rs`),
//! chosen at the algorithm's one dispatch point.

pub mod aba;
pub mod batch;
pub mod centroidal;
pub mod cholesky;
pub mod crba;
pub mod data;
pub mod jacobian;
pub mod kinematics;
pub mod rnea;

pub use data::Data;
