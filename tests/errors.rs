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
fn negative_mass_is_refused_and_bad_inertia_follows_the_policy() {
    let text = |mass: &str, ixx: &str| {
        format!(
            r#"<robot name="r"><link name="base"/><link name="arm"><inertial><mass value="{mass}"/>
            <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            <joint name="j" type="continuous"><parent link="base"/><child link="arm"/></joint></robot>"#
        )
    };
    let e = err(&text("-1", "0.1"));
    assert!(e.contains("'arm'") && e.contains("negative mass"), "{e}");
    // A negative principal moment (TIAGo's antenna links have −3.5e-8): loaded with a
    // warning naming the link and the moments, as Pinocchio loads it; refused under
    // InertiaPolicy::Refuse.
    let m = Model::from_urdf_str(&text("1", "-0.1")).unwrap();
    assert!(
        m.warnings().iter().any(|w| w.contains("'arm'")
            && w.contains("positive semidefinite")
            && w.contains("-1.0")),
        "{:?}",
        m.warnings()
    );
    let e = ModelBuilder::from_urdf_str(&text("1", "-0.1"))
        .unwrap()
        .inertia_policy(InertiaPolicy::Refuse)
        .build()
        .unwrap_err()
        .to_string();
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
fn a_zero_axis_is_named_and_multi_axis_joints_load() {
    let e = err(&two_links(
        r#"<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        "",
    ));
    assert!(e.contains("'j1'") && e.contains("axis"), "{e}");
    // Floating, planar and spherical joints load, with their own coordinates.
    for (kind, nq, nv) in [("floating", 7, 6), ("planar", 4, 3), ("spherical", 4, 3)] {
        let m = Model::from_urdf_str(&two_links(
            &format!(
                r#"<joint name="free" type="{kind}"><parent link="base"/><child link="l1"/></joint>"#
            ),
            "",
        ))
        .unwrap();
        assert_eq!((m.nq(), m.nv()), (nq, nv), "{kind}");
        assert_eq!(m.idx_v("free").unwrap(), 0);
    }
    let e = err(&two_links(
        r#"<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
        "",
    ));
    assert!(e.contains("'j1'") && e.contains("lower limit"), "{e}");
}

#[test]
fn mimic_joints_follow_the_chosen_policy() {
    let m = robot_builder("panda").build().unwrap();
    assert_eq!(m.dof(), 9);
    assert!(m
        .warnings()
        .iter()
        .any(|w| w.contains("panda_finger_joint2") && w.contains("mimics")));
    let e = robot_builder("panda")
        .mimic_policy(MimicPolicy::Refuse)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("panda_finger_joint2") && e.contains("panda_finger_joint1"),
        "{e}"
    );
    let m = robot_builder("panda")
        .mimic_policy(MimicPolicy::Lock)
        .build()
        .unwrap();
    assert_eq!(m.dof(), 8);
    let e = robot_builder("panda")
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

/// A chain `base → l1 → l2` of revolute joints about z, with `tail` spliced into `l2`.
fn chain(mass: &str, origin: &str, inertial_extra: &str) -> String {
    format!(
        r#"<robot name="r"><link name="base"/>
        <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <link name="l2"><inertial><origin xyz="{inertial_extra}"/><mass value="{mass}"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="{origin}"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
        </robot>"#
    )
}

#[test]
fn xml_errors_say_where_and_nesting_is_bounded_and_fast() {
    let e = err("<robot name='r'>\n  <link name='a'>\n</robot>");
    assert!(e.contains("line 3, column 1"), "{e}");
    // 12,000 nested elements overflowed the stack of the recursive reader; a million
    // unclosed tags took minutes. Both are refused at once now.
    for depth in [12_000usize, 1_000_000] {
        let deep = format!("<robot name='r'><link name='a'>{}", "<x>".repeat(depth));
        let t0 = std::time::Instant::now();
        let e = err(&deep);
        assert!(e.contains("nested more than 64"), "{e}");
        assert!(t0.elapsed().as_secs_f64() < 2.0, "{:?}", t0.elapsed());
    }
}

#[test]
fn what_the_dynamics_does_not_read_never_fails_a_load() {
    // iCub and Romeo of example-robot-data: a <texture/> without a file name.
    let text = two_links(
        r#"<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/></joint>"#,
        r#"<material name="m"><texture/></material><gazebo reference="l1"><anything><deep/></anything></gazebo>
        <transmission name="t"><type>x</type></transmission>"#,
    )
    .replace(
        "<link name=\"l1\">",
        "<link name=\"l1\"><visual><geometry><mesh/></geometry><material name='v'><texture/></material></visual><collision><geometry><box/></geometry></collision>",
    );
    let m = Model::from_urdf_str(&text).unwrap();
    assert_eq!(m.dof(), 1);
}

#[test]
fn magnitudes_that_break_the_dynamics_are_refused_at_load() {
    for (mass, origin, com, needle) in [
        ("1e308", "0.3 0 0", "0 0 0", "mass"),
        ("1e20", "0.3 0 0", "0 0 0", "mass"),
        ("1", "1e308 0 0", "0 0 0", "origin"),
        ("1", "0.3 0 0", "0 2e4 0", "centre of mass"),
    ] {
        let e = err(&chain(mass, origin, com));
        assert!(
            e.contains(needle) && (e.contains("'l2'") || e.contains("'j2'")),
            "{e}"
        );
    }
    let ok = Model::from_urdf_str(&chain("1e5", "10 0 0", "0 0 0")).unwrap();
    let mut data = Data::new(&ok);
    let a = crba(&ok, &mut data, &[0.3, -0.2]).unwrap();
    assert!(a.iter().all(|x| x.is_finite()));
}

#[test]
fn lock_and_mimic_values_must_be_finite() {
    let text = chain("1", "0.3 0 0", "0 0 0");
    for v in [f64::NAN, f64::INFINITY, 1e300] {
        let e = ModelBuilder::from_urdf_str(&text)
            .unwrap()
            .lock_joint("j2", v)
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("'j2'") && e.contains("locked at"), "{e}");
    }
    for offset in ["inf", "nan"] {
        let mimic = text.replace(
            "<joint name=\"j2\" type=\"revolute\">",
            &format!(
                "<joint name=\"j2\" type=\"revolute\"><mimic joint=\"j1\" offset=\"{offset}\"/>"
            ),
        );
        let e = ModelBuilder::from_urdf_str(&mimic)
            .unwrap()
            .mimic_policy(MimicPolicy::Lock)
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("'j2'") && e.contains("mimic"), "{e}");
    }
}

#[test]
fn a_data_of_another_model_and_absurd_inputs_are_errors() {
    let a = robot("panda");
    let b = robot("ur5");
    let mut data_b = Data::new(&b);
    let q = a.mid_range();
    let e = crba(&a, &mut data_b, &q).unwrap_err().to_string();
    assert!(e.contains("another model"), "{e}");
    let e = aba(&a, &mut data_b, &q, &q, &q).unwrap_err().to_string();
    assert!(e.contains("another model"), "{e}");
    // The workspace types check the same stamp: an analysis or a testbed given another
    // model than theirs is an error.
    use opspace::control::{MacroMini, Split, Task};
    let nine = robot("spatial_9dof");
    let tool = nine.op_point("tool", [0.0; 3]).unwrap();
    let mut mm =
        MacroMini::new(&nine, Task::pose(tool), Split::Joint("mini_joint1".into())).unwrap();
    let other = robot("spatial_9dof"); // same file, another model
    let mut data_o = Data::new(&other);
    let e = mm
        .analyze(&other, &mut data_o, &other.mid_range())
        .unwrap_err()
        .to_string();
    assert!(e.contains("another model"), "{e}");
    // A clone is the same model.
    let mut data_a = Data::new(&a.clone());
    assert!(crba(&a, &mut data_a, &q).is_ok());
    let mut huge = q.clone();
    huge[2] = 1e231;
    let e = rnea(&a, &mut data_a, &huge, &q, &q).unwrap_err();
    assert!(matches!(e, Error::NonFinite { index: 2, .. }), "{e}");
}

#[test]
fn controller_refuses_bad_gains_and_non_rotations() {
    use opspace::control::{Controller, Gains, Target, Task};
    let model = robot("panda");
    let hand = model.op_point("panda_hand", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let q = model.mid_range();
    let v = vec![0.0; model.dof()];
    forward_kinematics(&model, &mut data, &q).unwrap();
    let (r, p) = op_point_position(&model, &data, &hand).unwrap();
    let mut ctl = Controller::new(&model, Task::pose(hand))
        .unwrap()
        .with_gains(Gains::critically_damped(f64::NAN, 10.0));
    let e = ctl
        .step(&model, &mut data, &q, &v, &Target::at_rest(p, r))
        .unwrap_err()
        .to_string();
    assert!(e.contains("gain"), "{e}");
    let mut ctl = Controller::new(&model, Task::pose(hand)).unwrap();
    for bad in [r * 2.0, Matrix3::from_element(1.0), -r] {
        let e = ctl
            .step(&model, &mut data, &q, &v, &Target::at_rest(p, bad))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a rotation"), "{e}");
    }
    assert!(ctl
        .step(&model, &mut data, &q, &v, &Target::at_rest(p, r))
        .is_ok());
}

/// The newer entry points refuse hostile input with errors naming it, never a panic.
#[test]
fn stacked_priority_payload_and_armature_refuse_bad_input() {
    use opspace::control::{Gains, PriorityController, StackedOpSpace, Target, Task};
    use opspace::nalgebra::{Matrix3, Vector3};
    let model = robot("spatial_9dof");
    let n = model.dof();
    let mut data = Data::new(&model);
    let tool = model.op_point("tool", [0.0; 3]).unwrap();
    let q = model.mid_range();
    let mut bad_q = q.clone();
    bad_q[2] = f64::NAN;
    let mut s = StackedOpSpace::new(&model, &[Task::pose(tool)]).unwrap();
    let e = s
        .compute(&model, &mut data, &bad_q, &vec![0.0; n])
        .unwrap_err();
    assert!(
        e.to_string().contains("'q'") && e.to_string().contains("index 2"),
        "{e}"
    );
    let e = s.compute(&model, &mut data, &q, &[0.0; 3]).unwrap_err();
    assert!(e.to_string().contains("'v'"), "{e}");
    let other = robot("panda");
    let mut other_data = Data::new(&other);
    let e = s
        .compute_lambda(&other, &mut other_data, &other.mid_range())
        .unwrap_err();
    assert!(e.to_string().contains("another model"), "{e}");
    let mut ctl =
        PriorityController::new(&model, &[(vec![Task::pose(tool)], Gains::default())]).unwrap();
    let good = Target::at_rest(Vector3::new(0.3, 0.2, 0.5), Matrix3::identity());
    for (t, needle) in [
        (
            Target {
                position: Vector3::new(f64::NAN, 0.0, 0.0),
                ..good
            },
            "target.position",
        ),
        (
            Target {
                rotation: Matrix3::identity() * 2.0,
                ..good
            },
            "rotation",
        ),
    ] {
        let e = ctl
            .step(&model, &mut data, &q, &vec![0.0; n], &[t])
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    }
    let e = ctl
        .step(&model, &mut data, &bad_q, &vec![0.0; n], &[good])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'q'"), "{e}");
    let e = ctl
        .set_gains(
            0,
            Gains {
                kv_orientation: -1.0,
                ..Gains::default()
            },
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("kv_orientation"), "{e}");
    assert!(ctl.set_gains(3, Gains::default()).is_err());
    // Payloads and edited inertias: non-finite or out-of-range numbers name the link.
    let nan_com = LinkInertia::new(1.0, Vector3::new(f64::NAN, 0.0, 0.0), Matrix3::identity());
    let e = model
        .with_payload("box", "tool", nan_com)
        .unwrap_err()
        .to_string();
    assert!(e.contains("'box'"), "{e}");
    let huge = LinkInertia::point_mass(1e12, Vector3::zeros());
    let e = model
        .with_payload("anvil", "tool", huge)
        .unwrap_err()
        .to_string();
    assert!(e.contains("'anvil'"), "{e}");
    let e = model
        .to_builder()
        .unwrap()
        .set_link_inertia("mini_link2", Some(nan_com))
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("mini_link2"), "{e}");
    let e = model
        .clone()
        .with_armature(&[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("macro_elbow") && e.contains("armature inf"),
        "{e}"
    );
}

/// A point whose offset is NaN or beyond ±1e9 m is refused, naming the offset, by every
/// workspace that takes a task (the operational-space set, the stacked tasks, the
/// macro/mini analysis, the controllers), as by the Jacobian calls.
#[test]
fn far_offsets_are_refused_by_every_task_workspace() {
    use opspace::control::{Controller, MacroMini, OpSpace, Split, StackedOpSpace, Task};
    let nine = robot("spatial_9dof");
    for bad in [1e10, f64::NAN] {
        let far = nine.op_point("tool", [0.0, bad, 0.0]).unwrap();
        let named = |e: Error| {
            matches!(
                e,
                Error::NonFinite {
                    argument: "offset",
                    index: 1
                }
            )
        };
        assert!(named(OpSpace::new(&nine, Task::pose(far)).unwrap_err()));
        assert!(named(
            StackedOpSpace::new(&nine, &[Task::position(far)]).unwrap_err()
        ));
        assert!(named(Controller::new(&nine, Task::pose(far)).unwrap_err()));
        let split = Split::Joint("mini_joint1".into());
        assert!(named(
            MacroMini::new(&nine, Task::pose(far), split).unwrap_err()
        ));
    }
}

/// A moving base asked for over a planar joint on a massless root (the mobile Panda's own
/// `base_joint`) is refused at build, naming that joint, for a planar and a floating base
/// alike: the plane's three directions would have no inertia.
#[test]
fn a_moving_base_over_a_root_planar_joint_is_refused() {
    use opspace::model::Base;
    for base in [Base::Planar, Base::Floating] {
        let e = robot_builder("mobile_panda")
            .base(base)
            .build()
            .unwrap_err();
        assert!(
            matches!(&e, Error::InvalidElement { name, .. } if name == "base_joint")
                && e.to_string().contains("already a planar joint"),
            "{base:?}: {e}"
        );
    }
}
