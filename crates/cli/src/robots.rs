//! The robots the command line loads: URDF and MJCF files given by the user, and the two
//! bundled macro/mini systems of the demo (compiled into the binary).

use std::path::Path;

use opspace::nalgebra::Vector3;
use opspace::{LinkInertia, Model, ModelBuilder};

use crate::error::CliResult;

/// The options that change a loaded model, shared by the commands that load one.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ModelOptions {
    /// Armature (reflected rotor inertia, kg·m²; kg for a prismatic joint) per joint,
    /// added to the joint-space inertia's diagonal: `--armature j1=0.5,j2=0.5`.
    #[arg(long, value_name = "JOINT=VALUE,…", value_parser = parse_assignments)]
    pub armature: Option<Assignments>,
    /// Point-mass payloads (kg) held at frames' origins, each a frame `payload_FRAME`:
    /// `--payload panda_hand=1.5`.
    #[arg(long, value_name = "FRAME=KG,…", value_parser = parse_assignments)]
    pub payload: Option<Assignments>,
    /// Joints locked at a value (rad, m), made fixed, by name or glob pattern (`*`, `?`,
    /// `[abc]`): `--lock head_1_joint=0,'gripper_*'=0`.
    #[arg(long, value_name = "JOINT=VALUE,…", value_parser = parse_assignments)]
    pub lock: Option<Assignments>,
    /// The only joints that move, by name or glob pattern: every other revolute,
    /// continuous and prismatic joint is locked at its `--lock` value, else at 0 (the
    /// limit nearest to 0 when 0 is outside its limits): `--keep 'arm_*'`.
    #[arg(long, value_name = "JOINT,…", value_delimiter = ',')]
    pub keep: Option<Vec<String>>,
    /// Carry the root link on a free-flyer `root_joint` (q = [x y z qx qy qz qw, …]).
    #[arg(long, conflicts_with = "planar_base")]
    pub floating_base: bool,
    /// Carry the root link on a planar `root_joint` in the world's xy plane
    /// (q = [x y cos θ sin θ, …]): a mobile base on the floor.
    #[arg(long)]
    pub planar_base: bool,
}

/// `NAME=VALUE` pairs, comma-separated.
#[derive(Clone, Debug, Default)]
pub struct Assignments(pub Vec<(String, f64)>);

fn parse_assignments(text: &str) -> Result<Assignments, String> {
    text.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|pair| {
            let (name, value) = pair
                .split_once('=')
                .ok_or_else(|| format!("'{pair}' is not JOINT=VALUE"))?;
            let value: f64 = value
                .trim()
                .parse()
                .map_err(|_| format!("'{value}' (for joint '{name}') is not a number"))?;
            Ok((name.trim().to_string(), value))
        })
        .collect::<Result<Vec<_>, String>>()
        .and_then(|list| {
            for (i, (name, _)) in list.iter().enumerate() {
                if list[..i].iter().any(|(n, _)| n == name) {
                    return Err(format!("joint '{name}' is given more than once"));
                }
            }
            Ok(Assignments(list))
        })
}

impl ModelOptions {
    /// `b` with these options applied.
    fn apply(&self, mut b: ModelBuilder) -> ModelBuilder {
        if self.floating_base {
            b = b.base(opspace::Base::Floating);
        }
        if self.planar_base {
            b = b.base(opspace::Base::Planar);
        }
        if let Some(Assignments(list)) = &self.lock {
            for (pattern, value) in list {
                b = b.lock_joints_matching(pattern, *value);
            }
        }
        if let Some(keep) = &self.keep {
            b = b.keep_only(keep);
        }
        if let Some(Assignments(list)) = &self.armature {
            for (name, value) in list {
                b = b.armature(name, *value);
            }
        }
        if let Some(Assignments(list)) = &self.payload {
            for (frame, mass) in list {
                let inertia = LinkInertia::point_mass(*mass, Vector3::zeros());
                b = b.attach_payload(&format!("payload_{frame}"), frame, inertia);
            }
        }
        b
    }
}

/// Loads a URDF or MJCF file (told apart by its root element) with `options`.
pub fn load_with(path: &Path, options: &ModelOptions) -> CliResult<Model> {
    Ok(options.apply(ModelBuilder::from_file(path)?).build()?)
}

/// Loads a URDF text with `options`.
pub fn from_text_with(text: &str, options: &ModelOptions) -> CliResult<Model> {
    Ok(options.apply(ModelBuilder::from_urdf_str(text)?).build()?)
}

/// The nine-DoF spatial macro/mini system (paper Figure 2): frame `tool`, split
/// `mini_joint1`.
pub const SPATIAL_9DOF: &str = include_str!("../assets/spatial_9dof.urdf");
/// The six-prismatic structure (paper Figure 3): frame `tool`, split `mini_x_joint`.
pub const CARTESIAN: &str = include_str!("../assets/cartesian_macro_mini.urdf");

/// The mobile manipulator (a planar base, a lifting torso, the Panda): frame `tool`,
/// split `panda_joint1`.
pub const MOBILE_PANDA: &str = include_str!("../assets/mobile_panda.urdf");

/// Talos (example-robot-data's `talos_full_v2`): the humanoid of the standing scenario,
/// on a free-flyer with its grippers locked.
pub const TALOS: &str = include_str!("../assets/talos.urdf");

/// Solo-12 (example-robot-data): the quadruped of the standing scenario, on a
/// free-flyer.
pub const SOLO12: &str = include_str!("../assets/solo12.urdf");

/// The bundled Talos as the standing scenario runs it (free-flyer, grippers locked),
/// with `options`.
pub fn talos(options: &ModelOptions) -> CliResult<Model> {
    let builder = options.apply(ModelBuilder::from_urdf_str(TALOS)?);
    Ok(opspace::sim::scenarios::standing::talos_model(builder)?)
}

/// Loads a URDF text (a bundled robot, or a file already read).
pub fn from_text(text: &str) -> CliResult<Model> {
    Ok(Model::from_urdf_str(text)?)
}
