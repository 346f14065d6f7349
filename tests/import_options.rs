//! The loading options: the planar base (`Base::Planar`), locking joints by glob pattern
//! (`lock_joints_matching`) and keeping only some (`keep_only`), and the URDF's
//! `<dynamics damping friction>` (`Joint::dynamics`, `Model::damping`,
//! `Model::friction`). The comparison of the planar base with Pinocchio's
//! `JointModelPlanar` is in python/tests/test_import_options.py.

mod common;

use common::*;
use opspace::*;

/// `text` with a `kind` joint `root_joint` from a new link `floating_base_origin` to
/// link `child`, written into the URDF.
fn with_root_joint(text: &str, kind: &str, child: &str) -> String {
    let i = text.find("<link").unwrap();
    format!(
        "{}<link name=\"floating_base_origin\"/><joint name=\"root_joint\" type=\"{kind}\"><parent link=\"floating_base_origin\"/><child link=\"{child}\"/><axis xyz=\"0 0 1\"/></joint>{}",
        &text[..i],
        &text[i..]
    )
}

#[test]
fn a_planar_base_is_the_planar_root_joint_written_into_the_urdf() {
    let m = lock_panda_fingers(robot_builder("panda"))
        .base(Base::Planar)
        .build()
        .unwrap();
    let fixed = robot("panda");
    assert_eq!((m.nq(), m.nv()), (fixed.nq() + 4, fixed.nv() + 3));
    assert_eq!(m.joints()[0].kind, JointKind::Planar);
    assert_eq!(m.joints()[0].name, "root_joint");
    assert_eq!(
        m.velocity_names().take(3).collect::<Vec<_>>(),
        ["root_joint.vx", "root_joint.vy", "root_joint.wz"]
    );
    assert_eq!(m.frame_names().next(), Some("floating_base_origin"));
    // The root link's own mass now moves.
    assert!(m.moving_mass() > fixed.moving_mass());
    assert_eq!(m.base_mass(), 0.0);
    let written = lock_panda_fingers(
        ModelBuilder::from_urdf_str(&with_root_joint(
            &robot_text("panda"),
            "planar",
            "panda_link0",
        ))
        .unwrap(),
    )
    .build()
    .unwrap();
    let mut rng = rng(7);
    let (mut d1, mut d2) = (Data::new(&m), Data::new(&written));
    for _ in 0..5 {
        let q = m.random_configuration(&mut rng);
        crba(&m, &mut d1, &q).unwrap();
        crba(&written, &mut d2, &q).unwrap();
        assert_eq!(d1.mass_matrix(), d2.mass_matrix());
    }
    // The reserved names stay reserved.
    let clash = ModelBuilder::from_urdf_str(&with_root_joint(
        &robot_text("panda"),
        "fixed",
        "panda_link0",
    ))
    .unwrap()
    .base(Base::Planar)
    .build()
    .unwrap_err();
    assert!(
        clash.to_string().contains("reserved by the planar base"),
        "{clash}"
    );
}

#[test]
fn lock_patterns_lock_every_joint_they_match() {
    let by_pattern = robot_builder("talos")
        .lock_joints_matching("gripper_*", 0.0)
        .build()
        .unwrap();
    let all = robot("talos");
    let grippers: Vec<&str> = all
        .joint_names()
        .filter(|n| n.starts_with("gripper_"))
        .collect();
    assert_eq!(grippers.len(), 14);
    let mut exact = robot_builder("talos");
    for g in &grippers {
        exact = exact.lock_joint(g, 0.0);
    }
    let exact = exact.build().unwrap();
    assert_eq!(by_pattern.dof(), all.dof() - 14);
    assert_eq!(
        by_pattern.joint_names().collect::<Vec<_>>(),
        exact.joint_names().collect::<Vec<_>>()
    );
    assert!(!by_pattern.joint_names().any(|n| n.starts_with("gripper_")));
    // `?` and `[…]`; an exact name still works; overlapping patterns at one value lock once.
    let m = robot_builder("talos")
        .lock_joints_matching("arm_left_[1-35-7]_joint", 0.1)
        .lock_joints_matching("arm_left_[!4]_joint", 0.1)
        .lock_joints_matching("head_1_joint", 0.2)
        .build()
        .unwrap();
    assert_eq!(m.dof(), all.dof() - 7);
    // A value applies to every joint matched (the locked arm is bent by 0.1 at each).
    let at = |m: &Model, q: &[f64]| {
        let mut d = Data::new(m);
        forward_kinematics(m, &mut d, q).unwrap();
        frame_pose(m, &d, m.frame_id("arm_left_7_link").unwrap()).unwrap()
    };
    let mut straight = all.neutral();
    for k in [1, 2, 3, 5, 6, 7] {
        straight[all.idx_q(&format!("arm_left_{k}_joint")).unwrap()] = 0.1;
    }
    straight[all.idx_q("head_1_joint").unwrap()] = 0.2;
    let d = at(&m, &m.neutral()).translation.vector - at(&all, &straight).translation.vector;
    assert!(d.norm() < 1e-12, "{d}");
    // At different values: locked more than once.
    let e = robot_builder("talos")
        .lock_joints_matching("arm_left_*", 0.1)
        .lock_joint("arm_left_1_joint", 0.2)
        .build()
        .unwrap_err();
    assert!(
        e.to_string().contains("'arm_left_1_joint'") && e.to_string().contains("more than once"),
        "{e}"
    );
}

#[test]
fn keep_only_locks_every_other_one_axis_joint_at_its_neutral() {
    // TIAGo keeping its arm: the base wheels, torso, head and the hand's 38 joints lock.
    let m = robot_builder("tiago")
        .keep_only(["arm_[1-7]_joint"])
        .build()
        .unwrap();
    assert_eq!(
        m.joint_names().collect::<Vec<_>>(),
        (1..=7)
            .map(|k| format!("arm_{k}_joint"))
            .collect::<Vec<_>>()
    );
    // A lock gives a non-kept joint its value; the others sit at 0.
    let raised = robot_builder("tiago")
        .keep_only(["arm_*"])
        .lock_joint("torso_lift_joint", 0.3)
        .build()
        .unwrap();
    assert_eq!(raised.dof(), 7);
    let z = |m: &Model| {
        let mut d = Data::new(m);
        forward_kinematics(m, &mut d, &m.neutral()).unwrap();
        frame_pose(m, &d, m.frame_id("arm_1_link").unwrap())
            .unwrap()
            .translation
            .z
    };
    assert!((z(&raised) - z(&m) - 0.3).abs() < 1e-12);
    // A floating base is skipped: it keeps moving.
    let f = robot_builder("tiago")
        .base(Base::Planar)
        .keep_only(["arm_*"])
        .build()
        .unwrap();
    assert_eq!(f.dof(), 3 + 7);
    // The joint whose limits exclude 0 locks at the nearest limit.
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="keep" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><limit lower="0.2" upper="0.5" effort="1" velocity="1"/></joint></robot>"#;
    let m = ModelBuilder::from_urdf_str(urdf)
        .unwrap()
        .keep_only(["keep"])
        .build()
        .unwrap();
    assert_eq!(m.dof(), 1);
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &[0.0]).unwrap();
    let c = frame_pose(&m, &d, m.frame_id("c").unwrap()).unwrap();
    assert!(
        (c.translation.x - 0.2).abs() < 1e-15,
        "{}",
        c.translation.vector
    );
}

#[test]
fn patterns_that_match_nothing_and_contradictions_are_errors_naming_them() {
    let e = robot_builder("talos")
        .lock_joints_matching("grippr_*", 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::NoMatch { .. }));
    assert_eq!(
        e.to_string(),
        "locked joints: pattern 'grippr_*' matches no moving joint"
    );
    let e = robot_builder("talos")
        .keep_only(["leg_*", "lgs_*"])
        .build()
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "kept joints: pattern 'lgs_*' matches no moving joint"
    );
    // An exact name matching nothing is the unknown joint it always was.
    let e = robot_builder("talos")
        .lock_joints_matching("nope", 0.0)
        .build()
        .unwrap_err();
    assert_eq!(e.to_string(), "unknown joint 'nope'");
    // A pattern matches moving joints only.
    let e = robot_builder("talos")
        .lock_joints_matching("*_fixed_joint*", 0.0)
        .build()
        .unwrap_err();
    assert!(matches!(e, Error::NoMatch { .. }), "{e}");
    let e = robot_builder("talos")
        .keep_only(["leg_*"])
        .lock_joints_matching("leg_left_*", 0.0)
        .build()
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("joint 'leg_left_1_joint': is both kept and locked"),
        "{e}"
    );
    // A value outside a matched joint's limits names the joint.
    let e = robot_builder("talos")
        .lock_joints_matching("leg_left_4*", -1.0)
        .build()
        .unwrap_err();
    assert!(
        e.to_string().contains("'leg_left_4_joint'")
            && e.to_string().contains("outside its limits"),
        "{e}"
    );
}

#[test]
fn the_urdf_dynamics_are_read_per_joint_and_per_velocity_coordinate() {
    let m = robot("tiago");
    let j = &m.joints()[m.joint_id("arm_1_joint").unwrap()];
    assert_eq!((j.dynamics.damping, j.dynamics.friction), (1.0, 1.0));
    let j = &m.joints()[m.joint_id("torso_lift_joint").unwrap()];
    assert_eq!((j.dynamics.damping, j.dynamics.friction), (1000.0, 0.0));
    let damping: Vec<f64> = m.damping().collect();
    let friction: Vec<f64> = m.friction().collect();
    assert_eq!((damping.len(), friction.len()), (m.nv(), m.nv()));
    assert_eq!(damping[m.idx_v("head_1_joint").unwrap()], 0.5);
    assert_eq!(friction[m.idx_v("head_1_joint").unwrap()], 1.0);
    // No <dynamics>: zeros; a planar base's axes: zeros.
    let p = robot_builder("tiago").base(Base::Planar).build().unwrap();
    assert_eq!(p.damping().take(3).collect::<Vec<_>>(), [0.0; 3]);
    assert!(robot("spatial_9dof").damping().all(|d| d == 0.0));
    // Bad values are errors naming the joint.
    let text = robot_text("tiago");
    for (bad, what) in [
        ("damping=\"-1.0\" friction=\"1.0\"", "damping -1"),
        ("damping=\"1.0\" friction=\"nan\"", "friction NaN"),
        ("damping=\"1e13\" friction=\"1.0\"", "damping 1e13"),
    ] {
        let t = text.replacen("damping=\"1.0\" friction=\"1.0\"", bad, 1);
        let e = Model::from_urdf_str(&t).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("joint '") && msg.contains(what), "{msg}");
    }
    let e = ModelBuilder::new("r")
        .link("a", None)
        .link(
            "b",
            Some(LinkInertia::point_mass(
                1.0,
                opspace::nalgebra::Vector3::zeros(),
            )),
        )
        .joint(JointSpec::revolute("j", "a", "b").dynamics(JointDynamics {
            spring_reference: f64::INFINITY,
            ..Default::default()
        }))
        .build()
        .unwrap_err();
    assert!(
        e.to_string().starts_with("joint 'j': spring reference inf"),
        "{e}"
    );
}
