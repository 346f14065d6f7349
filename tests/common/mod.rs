//! Shared helpers of the integration tests: bundled robots and seeded random states.
#![allow(dead_code)]

use std::path::PathBuf;

use opspace::nalgebra::DMatrix;
use opspace::{Model, ModelBuilder};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The reference robots of `tests/fixtures/robots/` (copies of example-robot-data's
/// URDFs), with the joints the Pinocchio fixtures lock.
pub fn fixture_model(name: &str) -> Model {
    let path = root().join("tests/fixtures/robots").join(format!("{name}.urdf"));
    let mut b = ModelBuilder::from_urdf_file(&path).unwrap();
    if name == "panda" {
        b = b
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    b.build().unwrap()
}

pub const FIXTURE_ROBOTS: [&str; 6] = ["panda", "ur5", "kinova", "xarm7", "baxter", "talos"];

pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// A configuration inside the limits (uniform in [−π, π] for unbounded joints).
pub fn random_q(model: &Model, rng: &mut SmallRng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            if j.limits.is_bounded() && j.limits.upper - j.limits.lower < 1e3 {
                rng.random_range(j.limits.lower..=j.limits.upper)
            } else {
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
            }
        })
        .collect()
}

pub fn random_vec(n: usize, scale: f64, rng: &mut SmallRng) -> Vec<f64> {
    (0..n).map(|_| scale * rng.random_range(-1.0..1.0)).collect()
}

pub fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// max |a − b| / (1 + |b|) over entries.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        .fold(0.0, f64::max)
}
