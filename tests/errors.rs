//! Bad input gets a clear error naming the offending element, never a panic.

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, Matrix3, Vector3};
use opspace::*;

fn two_links(joint: &str, extra: &str) -> String {
    format!(
        r#"<robot name="r"><link name="base"/>
        <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        {joint}{extra}</robot>"#
    )
}

fn err(text: &str) -> String {
    Model::from_urdf_str(text).unwrap_err().to_string()
}

#[test]
fn malformed_xml_is_a_parse_error() {
    let e = Model::from_urdf_str("<robot name='r'><link name='a'></robot>").unwrap_err();
    assert!(matches!(e, Error::UrdfParse { .. }), "{e}");
    let e = Model::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/robot.urdf"), "{e}");
}

#[test]
fn unknown_links_cycles_and_several_roots_are_named() {
    let e = err(&two_links(
        r#"<joint name="j1" type="revolute"><parent link="nope"/><child link="l1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        "",
    ));
    assert!(e.contains("'j1'") && e.contains("'nope'"), "{e}");
    let e = err(&two_links("", ""));
    assert!(
        e.contains("several root") && e.contains("base") && e.contains("l1"),
        "{e}"
    );
    let cyc = r#"<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
        <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>
        <joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"#;
    let e = err(cyc);
    assert!(e.contains("cycle"), "{e}");
    let two_parents = r#"<robot name="r"><link name="base"/><link name="a"/>
        <joint name="j1" type="fixed"><parent link="base"/><child link="a"/></joint>
        <joint name="j2" type="fixed"><parent link="base"/><child link="a"/></joint></robot>"#;
    let e = err(two_parents);
    assert!(
        e.contains("'a'") && e.contains("j1") && e.contains("j2"),
        "{e}"
    );
}

#[test]
fn negative_mass_and_indefinite_inertia_are_refused() {
    let text = |mass: &str, ixx: &str| {
        format!(
            r#"<robot name="r"><link name="base"/><link name="arm"><inertial><mass value="{mass}"/>
            <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            <joint name="j" type="continuous"><parent link="base"/><child link="arm"/></joint></robot>"#
        )
    };
    let e = err(&text("-1", "0.1"));
    assert!(e.contains("'arm'") && e.contains("negative mass"), "{e}");
    let e = err(&text("1", "-0.1"));
    assert!(
        e.contains("'arm'") && e.contains("positive semidefinite"),
        "{e}"
    );
    // Triangle inequality violated (0.5 > 0.1 + 0.1): a warning by default, an error
    // under InertiaPolicy::Refuse.
    let m = Model::from_urdf_str(&text("1", "0.5")).unwrap();
    assert!(
        m.warnings()
            .iter()
            .any(|w| w.contains("'arm'") && w.contains("triangle")),
        "{:?}",
        m.warnings()
    );
    let e = ModelBuilder::from_urdf_str(&text("1", "0.5"))
        .unwrap()
        .inertia_policy(InertiaPolicy::Refuse)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("'arm'") && e.contains("triangle"), "{e}");
}

#[test]
fn zero_axis_and_unsupported_joint_types_are_named() {
    let e = err(&two_links(
        r#"<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        "",
    ));
    assert!(e.contains("'j1'") && e.contains("axis"), "{e}");
    for kind in ["floating", "planar"] {
        let e = err(&two_links(
            &format!(
                r#"<joint name="free" type="{kind}"><parent link="base"/><child link="l1"/></joint>"#
            ),
            "",
        ));
        assert!(
            e.contains("'free'") && e.contains(kind) && e.contains("not supported"),
            "{e}"
        );
    }
    let e = err(&two_links(
        r#"<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
        "",
    ));
    assert!(e.contains("'j1'") && e.contains("lower limit"), "{e}");
}

#[test]
fn mimic_joints_follow_the_chosen_policy() {
    let path = root().join("robots/panda.urdf");
    let m = Model::from_urdf_file(&path).unwrap();
    assert_eq!(m.dof(), 9);
    assert!(m
        .warnings()
        .iter()
        .any(|w| w.contains("panda_finger_joint2") && w.contains("mimics")));
    let e = ModelBuilder::from_urdf_file(&path)
        .unwrap()
        .mimic_policy(MimicPolicy::Refuse)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("panda_finger_joint2") && e.contains("panda_finger_joint1"),
        "{e}"
    );
    let m = ModelBuilder::from_urdf_file(&path)
        .unwrap()
        .mimic_policy(MimicPolicy::Lock)
        .build()
        .unwrap();
    assert_eq!(m.dof(), 8);
    let e = ModelBuilder::from_urdf_file(&path)
        .unwrap()
        .lock_joint("no_such_joint", 0.0)
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        Error::UnknownName {
            kind: "joint",
            name: "no_such_joint".into()
        }
    );
}

#[test]
fn arguments_of_wrong_size_or_non_finite_are_refused() {
    let model = robot("panda");
    let mut data = Data::new(&model);
    let e = crba(&model, &mut data, &[0.0; 6]).unwrap_err();
    assert_eq!(e.to_string(), "argument 'q' has size 6, expected 7");
    let mut q = vec![0.0; 7];
    q[3] = f64::NAN;
    let e = rnea(&model, &mut data, &q, &[0.0; 7], &[0.0; 7]).unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            argument: "q",
            index: 3
        }
    );
    let e = aba(&model, &mut data, &[0.0; 7], &[0.0; 7], &[f64::INFINITY; 7]).unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            argument: "tau",
            index: 0
        }
    );
    let e = model.frame_id("no_such_frame").unwrap_err();
    assert_eq!(e.to_string(), "unknown frame 'no_such_frame'");
    let point = model.op_point("panda_hand", [0.0; 3]).unwrap();
    let mut j = DMatrix::zeros(6, 6);
    let e = frame_jacobian(
        &model,
        &mut data,
        &[0.0; 7],
        &point,
        ReferenceFrame::Local,
        &mut j,
    )
    .unwrap_err();
    assert!(e.to_string().contains("6×7"), "{e}");
    let mut x = vec![0.0; 7];
    let e = solve_in_place(&model, &data, &mut x).unwrap_err();
    assert!(e.to_string().contains("factorized"), "{e}");
}

#[test]
fn massless_leaf_gives_a_singular_error_not_nan() {
    let model = ModelBuilder::new("massless")
        .link("base", None)
        .link(
            "a",
            Some(LinkInertia::new(
                1.0,
                Vector3::new(0.3, 0.0, 0.0),
                Matrix3::identity() * 0.01,
            )),
        )
        .link("tip", None)
        .joint(JointSpec::revolute("j1", "base", "a"))
        .joint(JointSpec::revolute("j2", "a", "tip").origin([0.5, 0.0, 0.0], [0.0; 3]))
        .build()
        .unwrap();
    let mut data = Data::new(&model);
    let e = aba(&model, &mut data, &[0.1, 0.2], &[0.0; 2], &[0.0; 2]).unwrap_err();
    assert!(e.to_string().contains("'j2'"), "{e}");
    crba(&model, &mut data, &[0.1, 0.2]).unwrap();
    let e = factorize(&model, &mut data).unwrap_err();
    assert!(e.to_string().contains("'j2'"), "{e}");
}
