//! Shared by the testbed's tests: the bundled robots.

use opspace_core::{Model, ModelBuilder};

/// A robot of `robots/`; the Panda with its fingers locked (7 DoF).
pub fn robot(name: &str) -> Model {
    let path = format!("{}/../../robots/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
    let mut b = ModelBuilder::from_urdf_file(path).unwrap();
    if name == "panda" {
        b = b
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    b.build().unwrap()
}
