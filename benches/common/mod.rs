//! Shared set-up of the benchmarks: the bundled robots and their end frames.
#![allow(dead_code)] // shared by several benchmarks, each using a part

use std::path::PathBuf;

use opspace::rand::rngs::SmallRng;
use opspace::rand::{Rng, SeedableRng};
use opspace::{Model, ModelBuilder};

/// Pre-generated random states per benchmark.
pub const STATES: usize = 256;

/// A bundled robot of `robots/`; the Panda with its fingers locked (7 DoF); a name
/// ending in `_ff` (`talos_ff`, `solo12_ff`, `anymal_ff`, `go2_ff`) is that robot on a
/// free-flyer (`Base::Floating`), and
/// `mobile_panda` is the Panda on a planar base and a lifting torso (its URDF's).
pub fn load(name: &str) -> Model {
    let file = name.strip_suffix("_ff").unwrap_or(name);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(format!("{file}.urdf"));
    let mut b = ModelBuilder::from_urdf_file(path).unwrap();
    if name == "panda" {
        b = b
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    if name.ends_with("_ff") {
        b = b.base(opspace::Base::Floating);
    }
    b.build().unwrap()
}

/// The end frame benchmarked on each robot.
pub fn end_frame(name: &str) -> &'static str {
    match name {
        "panda" => "panda_hand",
        "ur5" => "tool0",
        "spatial_9dof" | "mobile_panda" => "tool",
        "solo12_ff" => "FL_FOOT",
        "anymal_ff" => "LF_FOOT",
        "go2_ff" => "FL_foot",
        _ => "gripper_left_base_link",
    }
}

/// `STATES` random states `(q, v, a)`: `q` from `Model::random_configuration`, pulled
/// towards mid-range by `1 − margin` (so that `margin = 0.2` keeps 10 % of each range
/// clear of either limit, where no draw is singular), `v` and `a` uniform in `[−1, 1]`.
pub fn states(model: &Model, seed: u64, margin: f64) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let n = model.dof();
    let mid = model.mid_range();
    (0..STATES)
        .map(|_| {
            let mut q = model.random_configuration(&mut rng);
            // One-coordinate joints only: `mid` is per velocity coordinate, `q` per
            // configuration coordinate.
            for j in model.joints() {
                if j.nq == 1 && j.limits.is_bounded() {
                    let (iq, iv) = (j.idx_q, j.idx_v);
                    q[iq] = mid[iv] + (1.0 - margin) * (q[iq] - mid[iv]);
                }
            }
            let v = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let a = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            (q, v, a)
        })
        .collect()
}
