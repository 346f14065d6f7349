//! One module per sub-command; each exposes `run(args) -> CliResult`.

pub mod demo;
pub mod inertia;
pub mod inspect;
pub mod simulate;
pub mod study;
