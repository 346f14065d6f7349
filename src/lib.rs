//! `opspace`: the workspace's umbrella crate. It re-exports [`opspace_core`] so that the
//! root `tests/` and `benches/` run with plain `cargo test` / `cargo bench`.
pub use opspace_core::*;
