//! Shared helpers of the integration tests (every `tests/*.rs` has `mod common;`): the
//! robot loader (the bundled robots by name), the seeded generator, random trees and the
//! error measures. Random configurations come from the library itself
//! (`Model::random_configuration`).
#![allow(dead_code)]

use std::path::PathBuf;

use opspace::nalgebra::Vector3;
use opspace::{Base, JointSpec, Limits, LinkInertia, Model, ModelBuilder};
pub use rand::rngs::SmallRng;
pub use rand::Rng;
use rand::SeedableRng;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// ---- The robot loader -----------------------------------------------------------------

/// The file of bundled robot `name` (`robots/{name}.urdf`).
pub fn robot_path(name: &str) -> PathBuf {
    root().join("robots").join(format!("{name}.urdf"))
}

/// The URDF text of bundled robot `name`.
pub fn robot_text(name: &str) -> String {
    std::fs::read_to_string(robot_path(name)).unwrap()
}

/// The description of bundled robot `name`, as its file has it (no joint locked).
pub fn robot_builder(name: &str) -> ModelBuilder {
    ModelBuilder::from_urdf_file(robot_path(name)).unwrap()
}

/// A robot of `robots/` (the Pinocchio fixtures' copies of example-robot-data's URDFs
/// and the macro/mini structures); the Panda with its fingers locked (7 DoF), as the
/// fixtures and the benchmarks have it.
pub fn robot(name: &str) -> Model {
    let mut b = robot_builder(name);
    if name == "panda" {
        b = lock_panda_fingers(b);
    }
    b.build().unwrap()
}

/// The Panda's two finger joints locked at 0.
pub fn lock_panda_fingers(b: ModelBuilder) -> ModelBuilder {
    b.lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
}

/// Bundled robot `name` as its file has it (fingers free) on `Base::Floating`: a
/// free-flyer `root_joint` carries its root link.
pub fn floating_base(name: &str) -> Model {
    robot_builder(name).base(Base::Floating).build().unwrap()
}

/// The names of the bundled robots (the files of `robots/`), sorted.
pub fn bundled_robots() -> Vec<String> {
    stems("robots", ".urdf")
}

/// The robots of the Pinocchio fixtures (the files of `tests/fixtures/pinocchio/`),
/// sorted.
pub fn fixture_robots() -> Vec<String> {
    stems("tests/fixtures/pinocchio", ".json")
}

/// The names of the files of `dir` (from the root) that end with `ext`, without it, sorted.
fn stems(dir: &str, ext: &str) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(ext).map(String::from)
        })
        .collect();
    names.sort();
    names
}

// ---- The seeded generator -------------------------------------------------------------

/// The seeded generator of every test (`rand`'s `SmallRng`).
pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// `n` numbers uniform in `[-scale, scale)`.
pub fn random_vec(n: usize, scale: f64, rng: &mut SmallRng) -> Vec<f64> {
    (0..n)
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect()
}

// ---- The error measures ---------------------------------------------------------------
// On entries: vectors and matrices through `as_slice()` (nalgebra stores matrices by
// column, so two matrices of one shape compare entry by entry).

/// max |aᵢ| over entries.
pub fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// max |aᵢ − bᵢ| over entries.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// max |aᵢ − bᵢ| / (1 + |bᵢ|) over entries: relative to each entry of the reference `b`.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        .fold(0.0, f64::max)
}

/// max |aᵢ − bᵢ| / max(1, max |bᵢ|): relative to the size of the reference quantity `b`.
pub fn rel_to_size(a: &[f64], b: &[f64]) -> f64 {
    max_abs_diff(a, b) / max_abs(b).max(1.0)
}

// ---- Models built for the tests -------------------------------------------------------

/// A random tree of `n` moving joints (revolute, continuous, prismatic; random axes,
/// origins and physically valid inertias) with fixed links sprinkled in: exercises what
/// the URDF robots do not (prismatic joints, off-axis axes, deep merges).
pub fn random_tree(n: usize, seed: u64) -> Model {
    random_tree_of(n, seed, false)
}

/// [`random_tree`] with spherical (ball) joints among the moving ones, about a quarter
/// of them, in randomly rotated placement frames.
pub fn random_ball_tree(n: usize, seed: u64) -> Model {
    random_tree_of(n, seed, true)
}

/// A random tree of `n` moving joints, spherical ones among them when `balls` (the
/// generator's draws are those of [`random_tree`] when not).
fn random_tree_of(n: usize, seed: u64, balls: bool) -> Model {
    use opspace::nalgebra::Matrix3;
    let mut rng = rng(seed);
    let name = if balls {
        "random_ball_tree"
    } else {
        "random_tree"
    };
    let mut b = ModelBuilder::new(name).link("base", None);
    let mut links = vec!["base".to_string()];
    let mut count = 0;
    let mut fixed = 0;
    while count < n {
        let parent = links[rng.random_range(0..links.len())].clone();
        let is_fixed = rng.random_bool(0.25);
        let name = if is_fixed {
            fixed += 1;
            format!("fixed_link{fixed}")
        } else {
            count += 1;
            format!("link{count}")
        };
        let mass = rng.random_range(0.2..3.0);
        let d = Vector3::new(
            rng.random_range(0.01..0.2),
            rng.random_range(0.01..0.2),
            rng.random_range(0.01..0.2),
        );
        // Principal moments of a box (triangle inequality holds), rotated at random.
        let rot = opspace::spatial::rpy_to_matrix(
            rng.random_range(-3.0..3.0),
            rng.random_range(-1.5..1.5),
            rng.random_range(-3.0..3.0),
        );
        let li = LinkInertia::solid_box(mass, Vector3::zeros(), d);
        let inertia: Matrix3<f64> = rot * li.inertia * rot.transpose();
        let com = Vector3::new(
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
            rng.random_range(-0.2..0.2),
        );
        b = b.link(&name, Some(LinkInertia::new(mass, com, inertia)));
        let xyz = [
            rng.random_range(-0.4..0.4),
            rng.random_range(-0.4..0.4),
            rng.random_range(-0.4..0.4),
        ];
        let rpy = [
            rng.random_range(-3.0..3.0),
            rng.random_range(-1.5..1.5),
            rng.random_range(-3.0..3.0),
        ];
        let axis = if rng.random_bool(0.5) {
            [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ]
        } else {
            let mut a = [0.0; 3];
            a[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            a
        };
        let jname = format!("joint_{name}");
        let spec =
            if is_fixed {
                JointSpec::fixed(&jname, &parent, &name)
            } else {
                match rng.random_range(0..if balls { 4 } else { 3 }) {
                    0 => JointSpec::revolute(&jname, &parent, &name)
                        .limits(Limits::position(-2.5, 2.5)),
                    1 => JointSpec::continuous(&jname, &parent, &name),
                    2 => JointSpec::prismatic(&jname, &parent, &name)
                        .limits(Limits::position(-0.5, 0.5)),
                    _ => JointSpec::spherical(&jname, &parent, &name),
                }
            };
        b = b.joint(spec.origin(xyz, rpy).axis(axis));
        links.push(name);
    }
    b.build().unwrap()
}

/// The robots the identity tests sweep over.
pub fn identity_models() -> Vec<(String, Model)> {
    let mut v: Vec<(String, Model)> = ["panda", "ur5", "kinova", "baxter", "talos"]
        .iter()
        .map(|n| (n.to_string(), robot(n)))
        .collect();
    for (i, n) in [(1u64, 5usize), (2, 12), (3, 20)] {
        v.push((format!("random_tree_{n}"), random_tree(n, i)));
    }
    // Floating and planar joints (nq ≠ nv): Talos on a free-flyer, the Panda on a
    // planar base.
    v.push(("talos_floating".into(), floating_talos()));
    // `Base::Floating`: the root link itself carried by the free-flyer, its inertia in
    // the dynamics (the Panda with its fingers free).
    for name in ["panda", "talos"] {
        v.push((format!("{name}_floating_base"), floating_base(name)));
    }
    v.push(("panda_planar".into(), planar_panda()));
    v.push(("panda_tilted_planar".into(), tilted_planar_panda()));
    // Spherical joints (nq 4, nv 3 each): pybullet's humanoid (eight of them, a fixed
    // root), the same on a free-flyer, and a random tree with ball joints in rotated
    // frames among one-axis ones.
    v.push(("humanoid".into(), humanoid()));
    v.push((
        "humanoid_floating_base".into(),
        humanoid_builder().base(Base::Floating).build().unwrap(),
    ));
    v.push(("random_ball_tree_12".into(), random_ball_tree(12, 4)));
    // Geared actuators: every identity holds with armature on the diagonal too.
    let panda = robot("panda");
    let armature: Vec<f64> = (0..panda.dof()).map(|k| 0.05 * (k + 1) as f64).collect();
    v.push((
        "panda_with_armature".into(),
        panda.with_armature(&armature).unwrap(),
    ));
    v
}

/// The Panda on a linear rail: a one-joint macro carrying a 7-DoF mini.
pub fn panda_on_rail() -> Model {
    lock_panda_fingers(robot_builder("panda"))
        .link(
            "rail",
            Some(LinkInertia::solid_box(
                30.0,
                Vector3::zeros(),
                Vector3::new(2.0, 0.2, 0.1),
            )),
        )
        .joint(
            JointSpec::prismatic("rail_joint", "rail", "panda_link0")
                .axis([1.0, 0.0, 0.0])
                .limits(Limits::position(-1.0, 1.0)),
        )
        .build()
        .unwrap()
}

/// The description of bundled robot `robot` (by name) with a `kind` joint (`floating`, or
/// `planar` in the floor plane) named `joint` from a new `world` link to its link `child`.
pub fn with_root_joint(robot: &str, joint: &str, kind: &str, child: &str) -> ModelBuilder {
    let text = robot_text(robot);
    let i = text.find("<link").unwrap();
    let axis = if kind == "planar" {
        "<axis xyz=\"0 0 1\"/>"
    } else {
        ""
    };
    let text = format!(
        "{}<link name=\"world\"/><joint name=\"{joint}\" type=\"{kind}\"><parent link=\"world\"/><child link=\"{child}\"/>{axis}</joint>{}",
        &text[..i],
        &text[i..]
    );
    ModelBuilder::from_urdf_str(&text).unwrap()
}

/// Talos with a `floating` joint `root_joint` from a `world` link to its root.
pub fn floating_talos() -> Model {
    with_root_joint("talos", "root_joint", "floating", "base_link")
        .build()
        .unwrap()
}

/// The Panda (fingers locked) on a `planar` base joint from a `world` link.
pub fn planar_panda() -> Model {
    lock_panda_fingers(with_root_joint("panda", "base", "planar", "panda_link0"))
        .build()
        .unwrap()
}

/// The Panda (fingers locked) with its fourth joint made `planar`, the plane normal to a
/// tilted axis: a planar joint in the middle of a chain, in a rotated frame.
pub fn tilted_planar_panda() -> Model {
    let text = robot_text("panda");
    let from = "name=\"panda_joint4\" type=\"revolute\"";
    let i = text.find(from).unwrap();
    let a = i + text[i..].find("<axis xyz=\"").unwrap() + "<axis xyz=\"".len();
    let b = a + text[a..].find('"').unwrap();
    let text = format!(
        "{}name=\"panda_joint4\" type=\"planar\"{}0.3 -0.5 0.8{}",
        &text[..i],
        &text[i + from.len()..a],
        &text[b..]
    );
    lock_panda_fingers(ModelBuilder::from_urdf_str(&text).unwrap())
        .build()
        .unwrap()
}

/// TIAGo (example-robot-data's `tiago_no_hand`) as the mobile manipulator it is: a
/// `planar` joint from a `world` link to its `base_footprint`, the wheels (a velocity
/// constraint on that joint) and the head locked. Macro: the base and the torso lift;
/// mini: the 7-DoF arm.
pub fn planar_tiago() -> Model {
    let mut b = with_root_joint("tiago_no_hand", "base_joint", "planar", "base_footprint");
    for j in [
        "wheel_right_joint",
        "wheel_left_joint",
        "head_1_joint",
        "head_2_joint",
    ] {
        b = b.lock_joint(j, 0.0);
    }
    b.build().unwrap()
}

/// The file of pybullet's humanoid (`tests/fixtures/pybullet_humanoid/humanoid.urdf`,
/// from pybullet_data: eight `spherical` joints, four revolute ones).
pub fn humanoid_path() -> PathBuf {
    root().join("tests/fixtures/pybullet_humanoid/humanoid.urdf")
}

/// The description of pybullet's humanoid.
pub fn humanoid_builder() -> ModelBuilder {
    ModelBuilder::from_urdf_file(humanoid_path()).unwrap()
}

/// Pybullet's humanoid, its root link fixed: 8 spherical and 4 revolute joints (nq 36,
/// nv 28).
pub fn humanoid() -> Model {
    humanoid_builder().build().unwrap()
}

/// The bundled mobile manipulator (`robots/mobile_panda.urdf`).
pub fn mobile_panda() -> Model {
    robot("mobile_panda")
}
