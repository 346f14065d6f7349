//! The MJCF loader on hand-written documents: the composition of MuJoCo's joints (an
//! anchor off the body's origin, `ref`, several joints in one body) against closed
//! forms, default classes, units, inertia from geoms, actuators as effort limits,
//! keyframes, and hostile documents. The comparison with MuJoCo itself on the robot
//! files of robosuite, gymnasium-robotics and dm_control is python/tests/test_mjcf.py.

use opspace::nalgebra::{Matrix3, Vector3};
use opspace::*;

fn pose(m: &Model, q: &[f64], frame: &str) -> (Matrix3<f64>, Vector3<f64>) {
    let mut d = Data::new(m);
    forward_kinematics(m, &mut d, q).unwrap();
    let p = frame_pose(m, &d, m.frame_id(frame).unwrap()).unwrap();
    (
        p.rotation.to_rotation_matrix().into_inner(),
        p.translation.vector,
    )
}

fn rot(axis: Vector3<f64>, a: f64) -> Matrix3<f64> {
    spatial::axis_angle(&axis.normalize(), a)
}

#[test]
fn a_hinge_anchored_off_the_body_turns_about_its_anchor_by_q_minus_ref() {
    // MuJoCo: body at X_B, hinge about y through p = (0, 0, 0.5), ref = 30°; the body
    // frame is X_B T(p) R(y, q − ref) T(−p).
    let xml = r#"<mujoco><worldbody>
      <body name="b" pos="1 2 3" euler="0 0 90">
        <joint name="h" pos="0 0 0.5" axis="0 1 0" ref="30" range="-60 90"/>
        <inertial pos="0.1 0 -0.2" mass="2" diaginertia="0.1 0.2 0.3"/>
        <site name="tip" pos="0.3 0 -1"/>
      </body></worldbody></mujoco>"#;
    let m = Model::from_mjcf_str(xml).unwrap();
    assert_eq!((m.nq(), m.dof()), (1, 1));
    let (lo, hi) = (m.lower_limits()[0], m.upper_limits()[0]);
    assert!((lo + 60f64.to_radians()).abs() < 1e-15 && (hi - 90f64.to_radians()).abs() < 1e-15);
    let xb_r = rot(Vector3::z(), std::f64::consts::FRAC_PI_2);
    let xb_p = Vector3::new(1.0, 2.0, 3.0);
    let p = Vector3::new(0.0, 0.0, 0.5);
    for q in [0.0, 0.3, -1.0, 30f64.to_radians()] {
        let r = xb_r * rot(Vector3::y(), q - 30f64.to_radians());
        let pos = xb_p + xb_r * p - r * p;
        let (br, bp) = pose(&m, &[q], "b");
        assert!(
            (br - r).norm() < 1e-14 && (bp - pos).norm() < 1e-14,
            "q = {q}"
        );
        let (_, tp) = pose(&m, &[q], "tip");
        assert!((tp - (pos + r * Vector3::new(0.3, 0.0, -1.0))).norm() < 1e-14);
    }
    // qpos0 is ref: the body where the file draws it.
    let q0 = m.named_configuration("qpos0").unwrap();
    assert!((q0[0] - 30f64.to_radians()).abs() < 1e-15);
    let (br, bp) = pose(&m, q0, "b");
    assert!((br - xb_r).norm() < 1e-14 && (bp - xb_p).norm() < 1e-14);
}

#[test]
fn several_joints_in_one_body_compose_in_order_in_the_frame_the_previous_left() {
    let xml = r#"<mujoco><compiler angle="radian"/><worldbody>
      <body name="b" pos="0 0 1">
        <joint name="x" type="slide" axis="1 0 0" pos="5 5 5"/>
        <joint name="h1" axis="0 0 1" pos="0.2 0 0"/>
        <joint name="h2" axis="1 0 1" pos="0 0.1 0"/>
        <geom type="sphere" size="0.1" pos="0.3 0 0"/>
      </body></worldbody></mujoco>"#;
    let m = Model::from_mjcf_str(xml).unwrap();
    assert_eq!(m.joint_names().collect::<Vec<_>>(), ["x", "h1", "h2"]);
    let q = [0.4, 0.7, -1.1];
    // T(x a) · T(p1) R1 T(−p1) · T(p2) R2 T(−p2), every axis in the body's frame.
    let (p1, p2) = (Vector3::new(0.2, 0.0, 0.0), Vector3::new(0.0, 0.1, 0.0));
    let r1 = rot(Vector3::z(), q[1]);
    let r2 = rot(Vector3::new(1.0, 0.0, 1.0), q[2]);
    let mut r = Matrix3::identity();
    let mut p = Vector3::new(0.0, 0.0, 1.0) + Vector3::x() * q[0];
    for (pi, ri) in [(p1, r1), (p2, r2)] {
        let anchor = p + r * pi;
        r *= ri;
        p = anchor - r * pi;
    }
    let (br, bp) = pose(&m, &q, "b");
    assert!((br - r).norm() < 1e-14 && (bp - p).norm() < 1e-14);
}

#[test]
fn defaults_childclass_and_the_compiler_settings_are_applied() {
    let xml = r#"<mujoco>
      <compiler angle="degree" autolimits="true"/>
      <option gravity="0 0 -3"/>
      <default>
        <joint damping="1"/>
        <default class="arm"><joint armature="0.5" range="-10 10" frictionloss="0.2"/>
          <default class="wrist"><joint range="-20 20"/></default>
        </default>
      </default>
      <worldbody>
        <body name="a" childclass="arm"><joint name="j1"/><geom size="0.1"/>
          <body name="b" pos="1 0 0"><joint name="j2" class="wrist" damping="3"/><geom size="0.1"/>
            <body name="c" pos="1 0 0"><joint name="j3" class="main"/><geom size="0.1"/></body>
          </body>
        </body>
      </worldbody></mujoco>"#;
    let m = Model::from_mjcf_str(xml).unwrap();
    let deg = 1f64.to_radians();
    assert!((m.upper_limits()[0] - 10.0 * deg).abs() < 1e-15);
    assert!((m.upper_limits()[1] - 20.0 * deg).abs() < 1e-15);
    assert!(m.upper_limits()[2].is_infinite(), "class main has no range");
    assert_eq!(m.armature().collect::<Vec<_>>(), [0.5, 0.5, 0.0]);
    let d: Vec<f64> = m.joints().iter().map(|j| j.dynamics.damping).collect();
    assert_eq!(d, [1.0, 3.0, 1.0]);
    assert_eq!(m.joints()[1].dynamics.friction, 0.2);
    assert_eq!(m.gravity_vector(), Vector3::new(0.0, 0.0, -3.0));
}

#[test]
fn a_body_without_inertial_takes_its_geoms_mass_properties() {
    // A 0.2 × 0.4 × 0.6 box of density 500 at (0.1, 0, 0) and a 1 kg sphere of radius
    // 0.1 at (−0.1, 0, 0) rotated (a sphere's inertia is isotropic).
    let xml = r#"<mujoco><worldbody><body name="b"><joint name="j" axis="0 0 1"/>
        <geom type="box" size="0.1 0.2 0.3" density="500" pos="0.1 0 0" euler="0 0 90"/>
        <geom type="sphere" size="0.1" mass="1" pos="-0.1 0 0"/>
      </body></worldbody></mujoco>"#;
    let m = Model::from_mjcf_str(xml).unwrap();
    let li = m.body_inertia(0);
    let mb = 500.0 * 0.2 * 0.4 * 0.6;
    assert!((li.mass - (mb + 1.0)).abs() < 1e-12);
    let com = (mb * 0.1 - 0.1) / (mb + 1.0);
    // The body frame's z is the joint axis, as here: the com is on x.
    assert!((li.com - Vector3::new(com, 0.0, 0.0)).norm() < 1e-12);
    // I_zz about the com: the box's (a² + b²)/12 (rotated 90° about z, the same), the
    // sphere's 2/5 m r², and both parallel-axis terms.
    let izz =
        mb * (0.04 + 0.16) / 12.0 + 0.4 * 0.01 + mb * (0.1 - com).powi(2) + (0.1 + com).powi(2);
    assert!((li.inertia[(2, 2)] - izz).abs() < 1e-12);
    // The box turned 90° about z: its x extent is 0.4, so I_yy has 0.4² + 0.6².
    let iyy =
        mb * (0.16 + 0.36) / 12.0 + 0.4 * 0.01 + mb * (0.1 - com).powi(2) + (0.1 + com).powi(2);
    assert!((li.inertia[(1, 1)] - iyy).abs() < 1e-12);
}

#[test]
fn actuators_give_effort_limits_and_keyframes_named_configurations() {
    let xml = r#"<mujoco><compiler angle="radian"/><worldbody>
      <body name="base" pos="0 0 1"><freejoint name="root"/><geom size="0.2"/>
        <body name="arm"><joint name="j1" axis="0 1 0" actuatorfrcrange="-7 7"/><geom size="0.1" pos="0.3 0 0"/>
          <body name="ball"><joint name="s" type="ball"/><geom size="0.05" pos="0.5 0 0"/></body>
        </body>
      </body></worldbody>
      <actuator>
        <motor joint="j1" gear="2" ctrlrange="-5 5"/>
        <position joint="j1" kp="10" ctrlrange="-1 1" forcerange="-1 1"/>
      </actuator>
      <keyframe><key name="home" qpos="1 2 3 0 1 0 0 0.25 0.5 0.5 0.5 0.5"/></keyframe>
      <tendon><fixed name="t"><joint joint="j1" coef="1"/></fixed></tendon>
    </mujoco>"#;
    let m = Model::from_mjcf_str(xml).unwrap();
    assert_eq!((m.nq(), m.dof()), (12, 10));
    // |gear| · ctrl for the motor (10) plus the position actuator's force range (1),
    // capped by the joint's actuatorfrcrange (7).
    let j1 = m.idx_v("j1").unwrap();
    assert_eq!(m.effort_limits()[j1], 7.0);
    assert!(m.warnings().iter().any(|w| w.contains("tendon")));
    // MuJoCo's [w, x, y, z] quaternions become [x, y, z, w].
    let home = m.named_configuration("home").unwrap();
    assert_eq!(
        home,
        [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.25, 0.5, 0.5, 0.5, 0.5]
    );
    let q0 = m.named_configuration("qpos0").unwrap();
    assert_eq!(&q0[..7], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(
        m.named_configuration_names().collect::<Vec<_>>(),
        ["qpos0", "home"]
    );
    assert!(matches!(
        m.named_configuration("nope"),
        Err(Error::UnknownName { .. })
    ));
}

#[test]
fn hostile_documents_are_refused_with_an_error_naming_the_element() {
    let cases: &[(&str, &str)] = &[
        ("<robot/>", "not <mujoco>"),
        ("<mujoco><worldbody><body><joint type=\"screw\"/></body></worldbody></mujoco>", "screw"),
        ("<mujoco><worldbody><body pos=\"0 0 nan\"/></worldbody></mujoco>", "pos"),
        ("<mujoco><worldbody><body pos=\"1e300 0 0\"/></worldbody></mujoco>", "pos"),
        ("<mujoco><worldbody><body quat=\"1 0 0 0\" euler=\"0 0 1\"/></worldbody></mujoco>", "one orientation"),
        ("<mujoco><worldbody><body childclass=\"nope\"/></worldbody></mujoco>", "unknown default class"),
        ("<mujoco><worldbody><body><joint limited=\"true\"/><geom size=\"1\"/></body></worldbody></mujoco>", "no range"),
        ("<mujoco><worldbody><body><joint range=\"1 -1\"/><geom size=\"1\"/></body></worldbody></mujoco>", "empty"),
        ("<mujoco><worldbody><body><joint/><joint name=\"a\"/><joint name=\"a\"/></body></worldbody></mujoco>", "second joint"),
        ("<mujoco><worldbody><body><body><freejoint/></body></body></worldbody></mujoco>", "free joint"),
        ("<mujoco><include file=\"x.xml\"/></mujoco>", "includes are not allowed"),
        ("<mujoco><worldbody><body><geom type=\"box\" fromto=\"0 0 0 0 0 0\"/></body></worldbody></mujoco>", "coincident"),
        ("<mujoco><actuator><motor joint=\"ghost\"/></actuator><worldbody/></mujoco>", "ghost"),
        ("<mujoco><worldbody><body></worldbody></mujoco>", "MJCF"),
        ("<mujoco><keyframe><key qpos=\"1 2\"/></keyframe><worldbody/></mujoco>", "nq = 0"),
        ("<mujoco><compiler coordinate=\"global\"/><worldbody/></mujoco>", "global"),
    ];
    for (xml, needle) in cases {
        let e = Model::from_mjcf_str(xml).expect_err(xml).to_string();
        assert!(e.contains(needle), "{xml}: {e}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
    // Nesting: a chain deeper than the bound is refused, not a stack overflow.
    let deep = format!(
        "<mujoco><worldbody>{}{}</worldbody></mujoco>",
        "<body>".repeat(5000),
        "</body>".repeat(5000)
    );
    let e = Model::from_mjcf_str(&deep).unwrap_err().to_string();
    assert!(e.contains("nested more than"), "{e}");
}

#[test]
fn includes_resolve_in_the_models_folder_and_cycles_and_escapes_are_refused() {
    let dir = std::env::temp_dir().join(format!("opspace-mjcf-{}", std::process::id()));
    let sub = dir.join("model");
    std::fs::create_dir_all(sub.join("parts")).unwrap();
    std::fs::write(
        sub.join("main.xml"),
        r#"<mujoco><include file="parts/arm.xml"/></mujoco>"#,
    )
    .unwrap();
    std::fs::write(
        sub.join("parts/arm.xml"),
        r#"<mujocoinclude><worldbody><body name="a"><joint name="j"/><geom size="0.1"/></body></worldbody></mujocoinclude>"#,
    )
    .unwrap();
    let m = Model::from_mjcf_file(sub.join("main.xml")).unwrap();
    assert_eq!(m.joint_names().collect::<Vec<_>>(), ["j"]);
    // A cycle.
    std::fs::write(
        sub.join("a.xml"),
        r#"<mujoco><include file="b.xml"/></mujoco>"#,
    )
    .unwrap();
    std::fs::write(
        sub.join("b.xml"),
        r#"<mujoco><include file="a.xml"/></mujoco>"#,
    )
    .unwrap();
    let e = Model::from_mjcf_file(sub.join("a.xml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("includes itself"), "{e}");
    // Out of the folder, by `..` or by a symlink.
    std::fs::write(dir.join("outside.xml"), r#"<mujoco><worldbody/></mujoco>"#).unwrap();
    std::fs::write(
        sub.join("up.xml"),
        r#"<mujoco><include file="../outside.xml"/></mujoco>"#,
    )
    .unwrap();
    let e = Model::from_mjcf_file(sub.join("up.xml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the model's folder"), "{e}");
    #[cfg(unix)]
    {
        let _ = std::fs::remove_file(sub.join("link.xml"));
        std::os::unix::fs::symlink("/etc/hostname", sub.join("link.xml")).unwrap();
        std::fs::write(
            sub.join("sym.xml"),
            r#"<mujoco><include file="link.xml"/></mujoco>"#,
        )
        .unwrap();
        let e = Model::from_mjcf_file(sub.join("sym.xml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("outside the model's folder"), "{e}");
    }
    let ok =
        ModelBuilder::from_mjcf_file_with(sub.join("up.xml"), model::mjcf::IncludePolicy::Anywhere);
    assert!(ok.is_ok());
    // A missing file names the path.
    std::fs::write(
        sub.join("missing.xml"),
        r#"<mujoco><include file="nope.xml"/></mujoco>"#,
    )
    .unwrap();
    let e = Model::from_mjcf_file(sub.join("missing.xml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.xml"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_of_either_format_loads_by_its_root_element() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/robots");
    let fetch = Model::from_file(format!("{root}/fetch/fetch.xml")).unwrap();
    assert_eq!(fetch.dof(), 15);
    assert_eq!(fetch.joints()[0].name, "robot0:slide0");
    let panda = Model::from_file(format!("{root}/panda.urdf")).unwrap();
    assert_eq!(panda.dof(), 9);
    // The wrong loader says which one to use.
    let text = std::fs::read_to_string(format!("{root}/fetch/fetch.xml")).unwrap();
    let e = Model::from_urdf_str(&text).unwrap_err().to_string();
    assert!(e.contains("MJCF") && e.contains("from_mjcf"), "{e}");
    let e = Model::from_mjcf_str("<robot name='r'/>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not <mujoco>"), "{e}");
}

#[test]
fn a_large_document_loads_in_linear_time_and_repeated_includes_are_bounded() {
    // 150,000 sites: line numbers by binary search, not a scan per element.
    let big = format!(
        "<mujoco><worldbody>{}</worldbody></mujoco>",
        "<site/>\n".repeat(150_000)
    );
    let t = std::time::Instant::now();
    let m = Model::from_mjcf_str(&big).unwrap();
    assert_eq!(m.frames().len(), 150_001);
    assert!(t.elapsed().as_secs_f64() < 20.0, "{:?}", t.elapsed());
    // One 2 MB file included 200 times: the bytes read in all are bounded.
    let dir = std::env::temp_dir().join(format!("opspace-mjcf-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pad = "A".repeat(2 << 20);
    std::fs::write(
        dir.join("big.xml"),
        format!("<mujoco><x a=\"{pad}\"/></mujoco>"),
    )
    .unwrap();
    let main = format!(
        "<mujoco>{}<worldbody/></mujoco>",
        "<include file=\"big.xml\"/>".repeat(200)
    );
    std::fs::write(dir.join("main.xml"), main).unwrap();
    let e = Model::from_mjcf_file(dir.join("main.xml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("in all"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn a_fifo_is_never_opened_and_mesh_files_stay_in_the_models_folder() {
    let dir = std::env::temp_dir().join(format!("opspace-mjcf-fifo-{}", std::process::id()));
    let sub = dir.join("model");
    std::fs::create_dir_all(&sub).unwrap();
    let fifo = sub.join("pipe.xml");
    let _ = std::fs::remove_file(&fifo);
    let ok = std::process::Command::new("mkfifo").arg(&fifo).status();
    if ok.is_ok_and(|s| s.success()) {
        std::fs::write(
            sub.join("m.xml"),
            r#"<mujoco><include file="pipe.xml"/></mujoco>"#,
        )
        .unwrap();
        let e = Model::from_mjcf_file(sub.join("m.xml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let e = Model::from_mjcf_file(&fifo).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    // A mesh outside the folder is not read for a moving body's inertia; its text is
    // never quoted.
    std::fs::write(dir.join("secret.obj"), "v SECRET 0 0\n").unwrap();
    std::fs::write(
        sub.join("mesh.xml"),
        r#"<mujoco><asset><mesh name="m" file="../secret.obj"/></asset><worldbody>
           <body><joint/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>"#,
    )
    .unwrap();
    let e = Model::from_mjcf_file(sub.join("mesh.xml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("outside the model's folder") && !e.contains("SECRET"),
        "{e}"
    );
    let e = ModelBuilder::from_mjcf_file_with(
        sub.join("mesh.xml"),
        model::mjcf::IncludePolicy::Anywhere,
    )
    .unwrap_err()
    .to_string();
    assert!(!e.contains("SECRET"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_files_names_win_over_generated_ones_and_duplicates_are_refused() {
    let m = Model::from_mjcf_str(
        r#"<mujoco><worldbody>
        <body pos="5 0 0"><joint/><geom size=".1"/></body>
        <body name="body1" pos="0 7 0"><joint name="joint0"/><geom size=".1"/></body>
        </worldbody></mujoco>"#,
    )
    .unwrap();
    let q = m.neutral();
    let (_, p) = pose(&m, &q, "body1");
    assert_eq!(p, Vector3::new(0.0, 7.0, 0.0));
    assert_eq!(m.joint_names().collect::<Vec<_>>(), ["joint0#1", "joint0"]);
    for (xml, needle) in [
        (
            "<mujoco><worldbody><body name='a'/><body name='a'/></worldbody></mujoco>",
            "second body",
        ),
        (
            "<mujoco><worldbody><site name='s'/><site name='s'/></worldbody></mujoco>",
            "second site",
        ),
        (
            "<mujoco><worldbody/><keyframe><key name='k'/><key name='k'/></keyframe></mujoco>",
            "second key",
        ),
    ] {
        let e = Model::from_mjcf_str(xml).unwrap_err().to_string();
        assert!(e.contains(needle), "{xml}: {e}");
    }
}

#[test]
fn given_link_inertias_replace_the_files_and_load_without_meshes() {
    let xml = r#"<mujoco><compiler settotalmass="3"/><asset><mesh name="m" file="gone.stl"/></asset>
      <worldbody><body name="b"><joint/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>"#;
    // The mesh file is not there: the inertia cannot be computed …
    assert!(Model::from_mjcf_str(xml).is_err());
    // … but given, the model loads, and settotalmass is not applied again.
    let li = LinkInertia::new(2.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 0.01);
    let m = ModelBuilder::from_mjcf_str_with_links(xml, &[("b".into(), Some(li))])
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(m.body_inertia(0).mass, 2.0);
    let e = ModelBuilder::from_mjcf_str_with_links(xml, &[("nope".into(), None)]).unwrap_err();
    assert!(e.to_string().contains("nope"));
}

#[test]
fn a_floating_base_over_a_free_joint_is_refused() {
    let xml = r#"<mujoco><worldbody><body name="b"><freejoint name="root"/><geom size="0.1"/></body></worldbody></mujoco>"#;
    let e = ModelBuilder::from_mjcf_str(xml)
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("'root'") && e.contains("singular"), "{e}");
    // Without one, the world and what is welded to it float.
    let xml = r#"<mujoco><worldbody><body name="b"><geom size="0.1"/></body></worldbody></mujoco>"#;
    let m = ModelBuilder::from_mjcf_str(xml)
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap();
    assert_eq!(m.dof(), 6);
}
