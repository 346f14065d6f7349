//! Shared set-up of the benchmarks: the bundled robots and their end frames.
#![allow(dead_code)] // shared by several benchmarks, each using a part

use std::path::PathBuf;

use opspace::{Model, ModelBuilder};

/// Pre-generated random states per benchmark.
pub const STATES: usize = 256;

/// A bundled robot of `robots/`; the Panda with its fingers locked (7 DoF).
pub fn load(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(format!("{name}.urdf"));
    let mut b = ModelBuilder::from_urdf_file(path).unwrap();
    if name == "panda" {
        b = b
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    b.build().unwrap()
}

/// The end frame benchmarked on each robot.
pub fn end_frame(name: &str) -> &'static str {
    match name {
        "panda" => "panda_hand",
        "ur5" => "tool0",
        "spatial_9dof" => "tool",
        _ => "gripper_left_base_link",
    }
}
