//! The robots the command line loads: URDF files given by the user, and the two
//! bundled macro/mini systems of the demo (compiled into the binary).

use std::path::Path;

use opspace::Model;

use crate::error::CliResult;

/// The nine-DoF spatial macro/mini system (paper Figure 2): frame `tool`, split
/// `mini_joint1`.
pub const SPATIAL_9DOF: &str = include_str!("../assets/spatial_9dof.urdf");
/// The six-prismatic structure (paper Figure 3): frame `tool`, split `mini_x_joint`.
pub const CARTESIAN: &str = include_str!("../assets/cartesian_macro_mini.urdf");

/// Loads a URDF file.
pub fn load(path: &Path) -> CliResult<Model> {
    Ok(Model::from_urdf_file(path)?)
}

/// Loads a URDF text (a bundled robot, or a file already read).
pub fn from_text(text: &str) -> CliResult<Model> {
    Ok(Model::from_urdf_str(text)?)
}
