//! The joint layout on every joint kind: `Model::joints` tiles `q` and `v` exactly as
//! Pinocchio's layouts do (continuous joints as `(cos θ, sin θ)`), the names of the
//! velocity coordinates are unique, the accessors that read a `Data` check its model,
//! and a split at a later axis of a multi-axis joint is an error, not a panic.

mod common;

use common::*;
use opspace::control::{MacroMini, Split, Task};
use opspace::*;

/// The bundled robots with continuous, floating and planar joints, and pybullet's
/// humanoid with spherical ones.
fn models() -> Vec<(String, Model)> {
    let mut out = vec![
        ("kinova".to_string(), robot("kinova")),
        ("tiago".to_string(), robot("tiago")),
        ("mobile_panda".to_string(), robot("mobile_panda")),
    ];
    out.push(("kinova on a free-flyer".into(), floating_base("kinova")));
    out.push(("humanoid".into(), humanoid()));
    out
}

#[test]
fn joints_tile_q_and_v_in_pinocchio_layouts() {
    for (name, m) in models() {
        let (mut iq, mut iv) = (0, 0);
        for j in m.joints() {
            assert_eq!((j.idx_q, j.idx_v), (iq, iv), "{name}: {}", j.name);
            assert_eq!(
                (j.nq, j.nv),
                (j.kind.nq(), j.kind.nv()),
                "{name}: {}",
                j.name
            );
            assert_eq!(m.idx_q(&j.name).unwrap(), j.idx_q);
            assert_eq!(m.idx_v(&j.name).unwrap(), j.idx_v);
            assert_eq!(&m.joints()[m.joint_id(&j.name).unwrap()].name, &j.name);
            for k in j.idx_v..j.idx_v + j.nv {
                assert_eq!(m.velocity_joint(k).name, j.name);
                assert_eq!(m.q_index(k), j.idx_q);
            }
            iq += j.nq;
            iv += j.nv;
        }
        assert_eq!((iq, iv), (m.nq(), m.nv()), "{name}");
        assert!(m.nq() > m.nv(), "{name}");
        let names: std::collections::HashSet<&str> = m.velocity_names().collect();
        assert_eq!(names.len(), m.nv(), "{name}: velocity names unique");
        assert_eq!(m.configuration_names().len(), m.nq(), "{name}");
        // Every configuration coordinate's name gives its own index in `q`.
        for (i, c) in m.configuration_names().iter().enumerate() {
            assert_eq!(m.idx_q(c).unwrap(), i, "{name}: {c}");
        }
        assert!(m.idx_q("no_such_joint.qw").is_err());
        for limits in [
            m.lower_limits(),
            m.upper_limits(),
            m.velocity_limits(),
            m.effort_limits(),
        ] {
            assert_eq!(limits.len(), m.nv(), "{name}");
        }
        // Neutral, random and mid-range configurations pass the unit-norm checks, and
        // positions convert both ways.
        let mut r = rng(3);
        for q in [m.neutral(), m.mid_range(), m.random_configuration(&mut r)] {
            m.check_q(&q).unwrap();
            let x: Vec<f64> = (0..m.nv())
                .map(|k| m.joint_position(&q, k).unwrap_or(0.0))
                .collect();
            if m.joints().iter().all(|j| j.nv == 1) {
                let back = m.configuration_from_positions(&x).unwrap();
                for (a, b) in back.iter().zip(&q) {
                    assert!((a - b).abs() < 1e-12, "{name}");
                }
            }
        }
    }
}

#[test]
fn a_continuous_joint_turns_by_its_cos_sin_pair() {
    let m = robot("kinova");
    let j = m
        .joints()
        .iter()
        .find(|j| j.kind == JointKind::Continuous)
        .unwrap()
        .clone();
    let frame = m.frame_id("j2s6s200_end_effector").unwrap();
    let mut data = Data::new(&m);
    let pose = |theta: f64, data: &mut Data| {
        let mut x = vec![0.0; m.nv()];
        x[j.idx_v] = theta;
        let q = m.configuration_from_positions(&x).unwrap();
        forward_kinematics(&m, data, &q).unwrap();
        frame_pose(&m, data, frame).unwrap()
    };
    // A whole turn is the same pose, and θ and θ + 2π are the same (cos, sin).
    let a = pose(0.7, &mut data);
    let b = pose(0.7 + 2.0 * std::f64::consts::PI, &mut data);
    assert!((a.translation.vector - b.translation.vector).amax() < 1e-12);
    // The pair is normalized within the accepted tolerance: a pair of norm 1 + 5e-4
    // gives the pose of the unit pair.
    let mut q = m.neutral();
    q[j.idx_q] = 0.7f64.cos() * (1.0 + 5e-4);
    q[j.idx_q + 1] = 0.7f64.sin() * (1.0 + 5e-4);
    forward_kinematics(&m, &mut data, &q).unwrap();
    let c = frame_pose(&m, &data, frame).unwrap();
    assert!((a.translation.vector - c.translation.vector).amax() < 1e-12);
    // A velocity integrates the pair: q ⊕ v turns it by v.
    let mut v = vec![0.0; m.nv()];
    v[j.idx_v] = 0.3;
    let q1 = m.integrate(&m.neutral(), &v, 1.0).unwrap();
    assert!((q1[j.idx_q] - 0.3f64.cos()).abs() < 1e-15);
    assert!((q1[j.idx_q + 1] - 0.3f64.sin()).abs() < 1e-15);
    assert!((m.joint_position(&q1, j.idx_v).unwrap() - 0.3).abs() < 1e-15);
}

#[test]
fn accessors_that_read_a_data_check_its_model_and_indices() {
    let a = robot("panda");
    let b = robot("ur5");
    let data_b = Data::new(&b);
    let point = a.op_point("panda_hand", [0.0; 3]).unwrap();
    for e in [
        op_point_position(&a, &data_b, &point).unwrap_err(),
        frame_rotation_position(&a, &data_b, 0).unwrap_err(),
        frame_pose(&a, &data_b, 0).unwrap_err(),
        update_frame_placements(&a, &mut Data::new(&b)).unwrap_err(),
        crba_from_kinematics(&a, &mut Data::new(&b)).unwrap_err(),
    ] {
        assert!(e.to_string().contains("another model"), "{e}");
    }
    let data_a = Data::new(&a);
    let far = OpPoint::frame_origin(999);
    let e = op_point_position(&a, &data_a, &far).unwrap_err();
    assert!(matches!(e, Error::UnknownName { .. }), "{e}");
    let e = frame_pose(&a, &data_a, 999).unwrap_err();
    assert!(matches!(e, Error::UnknownName { .. }), "{e}");
}

#[test]
fn a_split_at_a_later_axis_of_a_multi_axis_joint_is_refused() {
    let m = robot("mobile_panda");
    let tool = m.op_point("tool", [0.0; 3]).unwrap();
    for axis in ["base_joint.vy", "base_joint.wz"] {
        let k = m.idx_v(axis).unwrap();
        let e = m.subtree_model(k).unwrap_err();
        assert!(
            matches!(e, Error::Assumption { .. }) && e.to_string().contains("base_joint"),
            "{e}"
        );
        let e = MacroMini::new(&m, Task::pose(tool), Split::Joint(axis.into())).unwrap_err();
        assert!(matches!(e, Error::Assumption { .. }), "{axis}: {e}");
    }
    // The joint's own name is its first axis: a valid split.
    assert!(m.subtree_model(m.idx_v("base_joint").unwrap()).is_ok());
}

#[test]
fn velocity_names_are_unique_and_locks_are_checked() {
    let urdf = |extra: &str| {
        format!(
            r#"<robot name="r"><link name="world"/><link name="a"><inertial><mass value="1"/>
            <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            <link name="b"><inertial><mass value="1"/>
            <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
            <joint name="f" type="floating"><parent link="world"/><child link="a"/></joint>
            {extra}</robot>"#
        )
    };
    // A joint named like another joint's velocity coordinate.
    let e = Model::from_urdf_str(&urdf(
        r#"<joint name="f.vx" type="revolute"><parent link="a"/><child link="b"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("f.vx") && e.contains("rename"), "{e}");
    let ok = urdf(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
    );
    // Locked outside the limits, or twice: refused by name.
    let b = ModelBuilder::from_urdf_str(&ok).unwrap();
    let e = b
        .clone()
        .lock_joint("j", 1.5)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("'j'") && e.contains("outside its limits"), "{e}");
    let e = b
        .clone()
        .lock_joint("j", 0.1)
        .lock_joint("j", 0.2)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("'j'") && e.contains("more than once"), "{e}");
    assert!(b.clone().lock_joint("j", 1.0).build().is_ok());
    // Armature by a multi-axis joint's name sets every axis; by an axis name, that one.
    let m = b.clone().armature("f", 0.5).build().unwrap();
    assert_eq!(m.armature().take(6).collect::<Vec<_>>(), [0.5; 6]);
    let m = b.armature("f.wz", 0.25).build().unwrap();
    assert_eq!(m.armature().collect::<Vec<_>>()[5], 0.25);
    // A missing effort limit is reported as missing.
    let m = Model::from_urdf_str(&urdf(
        r#"<joint name="c" type="continuous"><parent link="a"/><child link="b"/></joint>"#,
    ))
    .unwrap();
    assert_eq!(m.missing_effort_limits().collect::<Vec<_>>(), ["c"]);
    assert!(
        m.warnings()
            .iter()
            .any(|w| w.contains("no effort limit") && w.contains('c')),
        "{:?}",
        m.warnings()
    );
}

#[test]
fn macro_mini_names_the_singular_lambda_and_takes_a_regularization() {
    use opspace::control::Regularization;
    // The Panda split at joint 5: the mini (joints 5–7) cannot span a position task at
    // the tool in every direction at its zero, while the whole arm's Λ is regular.
    let m = robot("panda");
    let tcp = m.op_point("panda_hand_tcp", [0.0; 3]).unwrap();
    let q = m.neutral();
    let mut mm =
        MacroMini::new(&m, Task::position(tcp), Split::Joint("panda_joint5".into())).unwrap();
    let mut data = Data::new(&m);
    match mm.analyze(&m, &mut data, &q) {
        Err(e @ Error::Singular { .. }) => {
            let s = e.to_string();
            assert!(s.contains("mini") && !s.contains("whole"), "{s}");
        }
        other => panic!("expected the mini's Λ to be singular, got {other:?}"),
    }
    mm.set_regularization(Regularization::Damped { delta: 1e-3 })
        .unwrap();
    let a = mm.analyze(&m, &mut data, &q).unwrap();
    assert!(a.lambda_o.iter().all(|x| x.is_finite()));
}
