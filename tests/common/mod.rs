//! Shared helpers of the integration tests (every `tests/*.rs` has `mod common;`): the
//! bundled robots, seeded random numbers, random trees and error measures. Random
//! configurations come from the library itself (`Model::random_configuration`).
#![allow(dead_code)]

use std::path::PathBuf;

use opspace::nalgebra::{DMatrix, Vector3};
use opspace::{JointSpec, Limits, LinkInertia, Model, ModelBuilder};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A robot of `robots/` (the Pinocchio fixtures' copies of example-robot-data's URDFs
/// and the macro/mini structures); the Panda with its fingers locked (7 DoF), as the
/// fixtures and the benchmarks have it.
pub fn robot(name: &str) -> Model {
    let path = root().join("robots").join(format!("{name}.urdf"));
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

pub fn random_vec(n: usize, scale: f64, rng: &mut SmallRng) -> Vec<f64> {
    (0..n)
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect()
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

/// A random tree of `n` moving joints (revolute, continuous, prismatic; random axes,
/// origins and physically valid inertias) with fixed links sprinkled in: exercises what
/// the URDF robots do not (prismatic joints, off-axis axes, deep merges).
pub fn random_tree(n: usize, seed: u64) -> Model {
    use opspace::nalgebra::{Matrix3, Vector3};
    use opspace::{JointSpec, Limits, LinkInertia};
    let mut rng = rng(seed);
    let mut b = ModelBuilder::new("random_tree").link("base", None);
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
                match rng.random_range(0..3) {
                    0 => JointSpec::revolute(&jname, &parent, &name)
                        .limits(Limits::position(-2.5, 2.5)),
                    1 => JointSpec::continuous(&jname, &parent, &name),
                    _ => JointSpec::prismatic(&jname, &parent, &name)
                        .limits(Limits::position(-0.5, 0.5)),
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
    v.push(("panda_planar".into(), planar_panda()));
    v.push(("panda_tilted_planar".into(), tilted_planar_panda()));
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
    let path = root().join("robots").join("panda.urdf");
    ModelBuilder::from_urdf_file(&path)
        .unwrap()
        .lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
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

/// The description of bundled `robot` (a file of `robots/`) with a `kind` joint
/// (`floating`, or `planar` in the floor plane) named `joint` from a new `world` link to
/// its link `child`.
pub fn with_root_joint(robot: &str, joint: &str, kind: &str, child: &str) -> ModelBuilder {
    let text = std::fs::read_to_string(root().join("robots").join(robot)).unwrap();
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
    with_root_joint("talos.urdf", "root_joint", "floating", "base_link")
        .build()
        .unwrap()
}

/// The Panda (fingers locked) on a `planar` base joint from a `world` link.
pub fn planar_panda() -> Model {
    with_root_joint("panda.urdf", "base", "planar", "panda_link0")
        .lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
        .build()
        .unwrap()
}

/// The Panda (fingers locked) with its fourth joint made `planar`, the plane normal to a
/// tilted axis: a planar joint in the middle of a chain, in a rotated frame.
pub fn tilted_planar_panda() -> Model {
    let text = std::fs::read_to_string(root().join("robots/panda.urdf")).unwrap();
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
    ModelBuilder::from_urdf_str(&text)
        .unwrap()
        .lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
        .build()
        .unwrap()
}

/// TIAGo (example-robot-data's `tiago_no_hand`) as the mobile manipulator it is: a
/// `planar` joint from a `world` link to its `base_footprint`, the wheels (a velocity
/// constraint on that joint) and the head locked. Macro: the base and the torso lift;
/// mini: the 7-DoF arm.
pub fn planar_tiago() -> Model {
    let mut b = with_root_joint(
        "tiago_no_hand.urdf",
        "base_joint",
        "planar",
        "base_footprint",
    );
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

/// The bundled mobile manipulator (`robots/mobile_panda.urdf`).
pub fn mobile_panda() -> Model {
    Model::from_urdf_file(root().join("robots/mobile_panda.urdf")).unwrap()
}
