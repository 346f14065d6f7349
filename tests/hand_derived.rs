//! Closed-form dynamics of small robots derived by hand, against the algorithms.

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, Vector3};
use opspace::*;

const G: f64 = 9.81;

/// Planar 2R arm in the x–z plane, both joints about `y`; link 1 of length `l1`, centres
/// of mass at `lc1`, `lc2` along each link's `x`, inertias `i1`, `i2` about `y`.
fn planar_2r(m1: f64, m2: f64, l1: f64, lc1: f64, lc2: f64, i1: f64, i2: f64) -> Model {
    let inertia = |m: f64, c: f64, iy: f64| {
        LinkInertia::new(
            m,
            Vector3::new(c, 0.0, 0.0),
            opspace::nalgebra::Matrix3::from_diagonal(&Vector3::new(0.001, iy, 0.002)),
        )
    };
    ModelBuilder::new("planar_2r")
        .link("base", None)
        .link("link1", Some(inertia(m1, lc1, i1)))
        .link("link2", Some(inertia(m2, lc2, i2)))
        .joint(JointSpec::revolute("j1", "base", "link1").axis([0.0, 1.0, 0.0]))
        .joint(
            JointSpec::revolute("j2", "link1", "link2")
                .axis([0.0, 1.0, 0.0])
                .origin([l1, 0.0, 0.0], [0.0; 3]),
        )
        .build()
        .unwrap()
}

#[test]
fn planar_2r_matches_closed_form() {
    let (m1, m2, l1, lc1, lc2, i1, i2) = (2.0, 1.5, 0.7, 0.3, 0.25, 0.04, 0.02);
    let model = planar_2r(m1, m2, l1, lc1, lc2, i1, i2);
    let mut data = Data::new(&model);
    let mut r = rng(5);
    for _ in 0..20 {
        let q = random_vec(2, 3.0, &mut r);
        let v = random_vec(2, 2.0, &mut r);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let a11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let a12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let a22 = i2 + m2 * lc2 * lc2;
        let expected = DMatrix::from_row_slice(2, 2, &[a11, a12, a12, a22]);
        let a = crba(&model, &mut data, &q).unwrap();
        assert!(
            (a - &expected).amax() < 1e-13,
            "A = {a} expected {expected}"
        );

        let h = m2 * l1 * lc2 * s2;
        let b_expected = [-h * (2.0 * v[0] * v[1] + v[1] * v[1]), h * v[0] * v[0]];
        let b = bias_forces(&model, &mut data, &q, &v).unwrap();
        assert!(rel_err(b.as_slice(), &b_expected) < 1e-13, "b = {b}");

        // Rotation about +y by q lowers +x: height z = −l sin q, U = Σ m g z.
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let g_expected = [
            -G * (m1 * lc1 + m2 * l1) * c1 - m2 * G * lc2 * c12,
            -m2 * G * lc2 * c12,
        ];
        let g = gravity_forces(&model, &mut data, &q).unwrap();
        assert!(rel_err(g.as_slice(), &g_expected) < 1e-13, "g = {g}");
    }
}

#[test]
fn planar_2r_end_point_jacobian_matches_closed_form() {
    let l1 = 0.7;
    let l2 = 0.5;
    let model = planar_2r(1.0, 1.0, l1, 0.3, 0.2, 0.01, 0.01);
    let mut data = Data::new(&model);
    let point = model.op_point("link2", [l2, 0.0, 0.0]).unwrap();
    let mut j = DMatrix::zeros(6, 2);
    for &(q1, q2) in &[(0.0, 0.0), (0.3, -1.2), (2.0, 0.7)] {
        frame_jacobian(
            &model,
            &mut data,
            &[q1, q2],
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        )
        .unwrap();
        // x = l1 cos q1 + l2 cos(q1+q2), z = −l1 sin q1 − l2 sin(q1+q2).
        let (s1, c1, s12, c12) = (
            f64::sin(q1),
            f64::cos(q1),
            f64::sin(q1 + q2),
            f64::cos(q1 + q2),
        );
        let expected = DMatrix::from_row_slice(
            6,
            2,
            &[
                -l1 * s1 - l2 * s12,
                -l2 * s12,
                0.0,
                0.0,
                -l1 * c1 - l2 * c12,
                -l2 * c12,
                0.0,
                0.0,
                1.0,
                1.0,
                0.0,
                0.0,
            ],
        );
        assert!((&j - &expected).amax() < 1e-14, "J = {j}");
    }
}

/// A cart on a prismatic joint along `x` carrying a pendulum about `y` whose centre of
/// mass hangs at distance `l` below the pivot.
#[test]
fn prismatic_revolute_chain_matches_closed_form() {
    let (m1, m2, l, i2) = (3.0, 0.8, 0.6, 0.05);
    let model = ModelBuilder::new("cart_pole")
        .link("base", None)
        .link("cart", Some(LinkInertia::point_mass(m1, Vector3::zeros())))
        .link(
            "pole",
            Some(LinkInertia::new(
                m2,
                Vector3::new(0.0, 0.0, -l),
                opspace::nalgebra::Matrix3::from_diagonal(&Vector3::new(0.03, i2, 0.01)),
            )),
        )
        .joint(JointSpec::prismatic("slide", "base", "cart").axis([1.0, 0.0, 0.0]))
        .joint(JointSpec::revolute("hinge", "cart", "pole").axis([0.0, 1.0, 0.0]))
        .build()
        .unwrap();
    let mut data = Data::new(&model);
    let mut r = rng(9);
    for _ in 0..20 {
        let q = random_vec(2, 2.0, &mut r);
        let v = random_vec(2, 2.0, &mut r);
        let (s, c) = q[1].sin_cos();
        let expected =
            DMatrix::from_row_slice(2, 2, &[m1 + m2, -m2 * l * c, -m2 * l * c, m2 * l * l + i2]);
        let a = crba(&model, &mut data, &q).unwrap();
        assert!((a - &expected).amax() < 1e-13, "A = {a}");
        let b = bias_forces(&model, &mut data, &q, &v).unwrap();
        assert!(
            rel_err(b.as_slice(), &[m2 * l * s * v[1] * v[1], 0.0]) < 1e-13,
            "b = {b}"
        );
        let g = gravity_forces(&model, &mut data, &q).unwrap();
        assert!(
            rel_err(g.as_slice(), &[0.0, m2 * G * l * s]) < 1e-13,
            "g = {g}"
        );
    }
}

#[test]
fn inertial_rpy_rotates_the_tensor_and_fixed_links_merge_exactly() {
    // A link whose inertial frame is yawed by 90°: ixx and iyy swap in the link frame.
    let urdf = |rpy: &str, ixx: f64, iyy: f64| {
        format!(
            r#"<robot name="r"><link name="base"/>
            <link name="l1"><inertial><origin xyz="0.1 0.2 0" rpy="{rpy}"/><mass value="2"/>
            <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="0.3"/></inertial></link>
            <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
            <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#
        )
    };
    let yawed = Model::from_urdf_str(&urdf("0 0 1.5707963267948966", 0.1, 0.2)).unwrap();
    let plain = Model::from_urdf_str(&urdf("0 0 0", 0.2, 0.1)).unwrap();
    let (mut d1, mut d2) = (Data::new(&yawed), Data::new(&plain));
    let a1 = crba(&yawed, &mut d1, &[0.4]).unwrap()[(0, 0)];
    let a2 = crba(&plain, &mut d2, &[0.4]).unwrap()[(0, 0)];
    // About x: ixx(link) + m (y² + z²) = 0.2 + 2·0.04.
    assert!(
        (a1 - 0.28).abs() < 1e-12 && (a2 - 0.28).abs() < 1e-12,
        "{a1} {a2}"
    );

    // The same body split over a fixed joint: two point masses.
    let split = ModelBuilder::new("split")
        .link("base", None)
        .link(
            "a",
            Some(LinkInertia::point_mass(1.0, Vector3::new(0.5, 0.0, 0.0))),
        )
        .link(
            "b",
            Some(LinkInertia::point_mass(2.0, Vector3::new(0.0, 0.0, 0.0))),
        )
        .joint(JointSpec::revolute("j", "base", "a"))
        .joint(JointSpec::fixed("f", "a", "b").origin([0.0, 1.0, 0.0], [0.3, 0.2, 0.1]))
        .build()
        .unwrap();
    let mut d = Data::new(&split);
    let a = crba(&split, &mut d, &[0.0]).unwrap()[(0, 0)];
    assert!((a - (0.25 + 2.0)).abs() < 1e-12, "{a}");
    assert_eq!(split.frame_names().collect::<Vec<_>>(), ["base", "a", "b"]);
    forward_kinematics(&split, &mut d, &[std::f64::consts::FRAC_PI_2]).unwrap();
    let pb = frame_pose(&split, &d, split.frame_id("b").unwrap()).unwrap();
    assert!((pb.translation.vector - Vector3::new(-1.0, 0.0, 0.0)).amax() < 1e-12);
}

#[test]
fn rotation_log_is_accurate_near_zero_and_pi() {
    use opspace::spatial::{axis_angle, rotation_log};
    let mut r = rng(3);
    for &theta in &[
        1e-9,
        1e-5,
        0.3,
        2.0,
        3.1,
        std::f64::consts::PI - 1e-7,
        std::f64::consts::PI,
    ] {
        let a = Vector3::from_column_slice(&random_vec(3, 1.0, &mut r)).normalize();
        let w = rotation_log(&axis_angle(&a, theta));
        let err = (w - a * theta).amax().min(if theta > 3.0 {
            (w + a * theta).amax()
        } else {
            1.0
        });
        assert!(err < 1e-9, "θ = {theta}: {w} vs {}", a * theta);
    }
}

#[test]
fn coordinates_follow_joint_names_unless_declared_order_is_asked_for() {
    // Two branches on the base, declared "zeta" then "alpha", and a chain under zeta.
    let link = || Some(LinkInertia::point_mass(1.0, Vector3::new(0.1, 0.0, 0.0)));
    let b = ModelBuilder::new("tree")
        .link("base", None)
        .link("z1", link())
        .link("z2", link())
        .link("a1", link())
        .joint(JointSpec::continuous("zeta", "base", "z1"))
        .joint(JointSpec::continuous("zeta_2", "z1", "z2"))
        .joint(JointSpec::continuous("alpha", "base", "a1"));
    let by_name = b.clone().build().unwrap();
    assert_eq!(
        by_name.joint_names().collect::<Vec<_>>(),
        ["alpha", "zeta", "zeta_2"]
    );
    let declared = b.joint_order(JointOrder::Declared).build().unwrap();
    assert_eq!(
        declared.joint_names().collect::<Vec<_>>(),
        ["zeta", "zeta_2", "alpha"]
    );
    // The same robot either way: A is the same matrix up to the permutation.
    let (mut d1, mut d2) = (Data::new(&by_name), Data::new(&declared));
    let q1 = by_name
        .configuration_from_positions(&[0.1, 0.2, 0.3])
        .unwrap();
    let q2 = declared
        .configuration_from_positions(&[0.2, 0.3, 0.1])
        .unwrap();
    assert_eq!(q1.len(), 6, "continuous joints are (cos, sin) pairs");
    let a1 = crba(&by_name, &mut d1, &q1).unwrap().clone();
    let a2 = crba(&declared, &mut d2, &q2).unwrap().clone();
    let perm = [2, 0, 1]; // by-name index → declared index
    for i in 0..3 {
        for j in 0..3 {
            assert!((a1[(i, j)] - a2[(perm[i], perm[j])]).abs() < 1e-14);
        }
    }
}

#[test]
fn neutral_is_zero_and_difference_inverts_integrate() {
    let model = robot("kinova"); // revolute and continuous joints
    assert_eq!((model.nq(), model.nv()), (9, 6));
    let zero = model.configuration_from_positions(&[0.0; 6]).unwrap();
    assert_eq!(model.neutral(), zero);
    for j in model.joints() {
        let expect = if j.kind == JointKind::Continuous {
            vec![1.0, 0.0]
        } else {
            vec![0.0]
        };
        assert_eq!(
            model.neutral()[j.idx_q..j.idx_q + j.nq],
            expect[..],
            "{}",
            j.name
        );
    }
    let mid = model.mid_range();
    assert!(mid.iter().zip(&zero).any(|(a, b)| a != b));
    let mut r = rng(9);
    for _ in 0..20 {
        let q0 = model.random_configuration(&mut r);
        let q1 = model.random_configuration(&mut r);
        model.check_q(&q0).unwrap();
        let v = model.difference(&q0, &q1).unwrap();
        let back = model.integrate(&q0, &v, 1.0).unwrap();
        for k in 0..model.nv() {
            let j = model.velocity_joint(k);
            let (b, t) = (
                model.joint_position(&back, k).unwrap(),
                model.joint_position(&q1, k).unwrap(),
            );
            let d = b - t;
            if j.kind == JointKind::Continuous {
                assert!(v[k].abs() <= std::f64::consts::PI, "shortest rotation");
                assert!((d.sin()).abs() < 1e-12 && d.cos() > 0.0, "{k}: {d}");
                // A difference of a whole turn is the same (cos, sin) pair.
                let turned = model.integrate(&q0, &v, 1.0).unwrap();
                let i = j.idx_q;
                assert!(
                    (turned[i] - q1[i]).abs() < 1e-12 && (turned[i + 1] - q1[i + 1]).abs() < 1e-12
                );
            } else {
                assert!(d.abs() < 1e-12, "{k}: {d}");
            }
        }
    }
    // An angle where a (cos, sin) pair belongs is refused by name.
    let mut bad = model.neutral();
    let j = model
        .joints()
        .iter()
        .find(|j| j.kind == JointKind::Continuous)
        .unwrap();
    bad[j.idx_q] = 0.3;
    let e = model.check_q(&bad).unwrap_err().to_string();
    assert!(e.contains(&j.name) && e.contains("cos"), "{e}");
    assert!(model.integrate(&[0.0], &[0.0], 1.0).is_err());
}

/// `set_link_inertia` gives the model the URDF would with those numbers, applied in
/// order with scaling; `with_gravity` survives `to_builder`.
#[test]
fn edited_link_inertias_match_the_model_built_with_them() {
    let a = planar_2r(1.0, 2.0, 0.5, 0.25, 0.2, 0.01, 0.02);
    let b = planar_2r(1.0, 3.0, 0.5, 0.25, 0.3, 0.01, 0.04);
    let new = LinkInertia::new(
        1.5,
        Vector3::new(0.3, 0.0, 0.0),
        opspace::nalgebra::Matrix3::from_diagonal(&Vector3::new(0.0005, 0.02, 0.001)),
    );
    let edited = a
        .to_builder()
        .unwrap()
        .set_link_inertia("link2", Some(new))
        .scale_link_inertia("link2", 2.0)
        .build()
        .unwrap();
    let q = [0.4, -0.7];
    let (mut da, mut db) = (Data::new(&edited), Data::new(&b));
    let ma = crba(&edited, &mut da, &q).unwrap().clone();
    let mb = crba(&b, &mut db, &q).unwrap().clone();
    assert!(max_abs_diff(ma.as_slice(), mb.as_slice()) < 1e-14);
    // Massless, then unknown.
    let massless = a
        .to_builder()
        .unwrap()
        .set_link_inertia("link1", None)
        .build()
        .unwrap();
    assert!((massless.moving_mass() - 2.0).abs() < 1e-15);
    let e = a
        .to_builder()
        .unwrap()
        .set_link_inertia("nope", None)
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("unknown link 'nope'"), "{e}");
    let bad = LinkInertia::new(
        -1.0,
        Vector3::zeros(),
        opspace::nalgebra::Matrix3::identity(),
    );
    let e = a
        .to_builder()
        .unwrap()
        .set_link_inertia("link1", Some(bad))
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("link1"), "{e}");
    // Gravity is kept through to_builder.
    let g = Vector3::new(0.0, 0.0, -3.7);
    let moon = a.clone().with_gravity(g).unwrap();
    let rebuilt = moon.to_builder().unwrap().build().unwrap();
    assert_eq!(rebuilt.gravity_vector(), g);
    assert_eq!(moon.velocity_limits().len(), 2);
}

/// A pendulum with a geared motor: `A = I_O + J_a` (the armature `J_a`), so RNEA, ABA
/// and the energy carry it; the builder refuses armature on unknown, fixed or locked
/// joints and out-of-range values; sub-models keep it.
#[test]
fn armature_adds_to_the_joint_alone() {
    let (m, l, i_c, j_a) = (2.0, 0.4, 0.01, 0.3);
    let build = |arm: Option<(&str, f64)>| {
        let mut b = ModelBuilder::new("geared")
            .link("base", None)
            .link(
                "arm",
                Some(LinkInertia::new(
                    m,
                    Vector3::new(l, 0.0, 0.0),
                    opspace::nalgebra::Matrix3::from_diagonal(&Vector3::new(i_c, i_c, i_c)),
                )),
            )
            .link("tip", None)
            .joint(JointSpec::revolute("hinge", "base", "arm").axis([0.0, 0.0, 1.0]))
            .joint(JointSpec::fixed("weld", "arm", "tip"));
        if let Some((name, x)) = arm {
            b = b.armature(name, x);
        }
        b.build()
    };
    let model = build(Some(("hinge", j_a))).unwrap();
    let mut data = Data::new(&model);
    let inertia = i_c + m * l * l + j_a;
    let a = crba(&model, &mut data, &[0.7]).unwrap()[(0, 0)];
    assert!((a - inertia).abs() < 1e-14);
    let tau = rnea(&model, &mut data, &[0.7], &[0.0], &[2.0]).unwrap()[0];
    assert!((tau - 2.0 * inertia).abs() < 1e-13);
    let qdd = aba(&model, &mut data, &[0.7], &[0.0], &[3.0]).unwrap()[0];
    assert!((qdd - 3.0 / inertia).abs() < 1e-13);
    let t = kinetic_energy(&model, &mut data, &[0.7], &[1.5]).unwrap();
    assert!((t - 0.5 * inertia * 2.25).abs() < 1e-13);
    assert_eq!(model.armature().collect::<Vec<_>>(), vec![j_a]);
    assert_eq!(model.subtree_model(0).unwrap().armature().next(), Some(j_a));
    // Kept through to_builder; replaced by with_armature.
    let again = model.to_builder().unwrap().build().unwrap();
    assert_eq!(again.armature().next(), Some(j_a));
    let bare = model.clone().with_armature(&[0.0]).unwrap();
    assert_eq!(
        bare.to_builder()
            .unwrap()
            .build()
            .unwrap()
            .armature()
            .next(),
        Some(0.0)
    );
    for (arm, needle) in [
        (("nope", 1.0), "unknown joint 'nope'"),
        (("weld", 1.0), "fixed or locked"),
        (("hinge", -1.0), "armature -1"),
        (("hinge", f64::NAN), "armature NaN"),
        (("hinge", 1e7), "armature 1e7"),
    ] {
        let e = build(Some(arm)).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
    // Locking a geared joint drops its armature (the rotor is locked with it).
    let locked = model
        .clone()
        .with_armature(&vec![0.5; model.dof()])
        .unwrap()
        .to_builder()
        .unwrap()
        .lock_joint(model.velocity_name(0), 0.1)
        .build()
        .unwrap();
    assert_eq!(locked.dof(), model.dof() - 1);
    assert!(locked.armature().all(|a| a == 0.5));
    let e = model
        .clone()
        .with_armature(&[1.0, 2.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'armature'"), "{e}");
}

/// A free rigid body on a floating joint: `A` is its spatial inertia in its own frame,
/// whatever `q` (`[m 1, −m[c]×; m[c]×, I_c − m[c]×²]` for `v = [v; ω]`), and from rest
/// with no torque its centre of mass falls at `g`, without turning.
#[test]
fn a_free_body_has_its_spatial_inertia_and_falls_at_g() {
    use opspace::nalgebra::{Matrix3, Quaternion, UnitQuaternion};
    let (m, c) = (2.5, Vector3::new(0.1, -0.05, 0.2));
    let ic = Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.1);
    let urdf = format!(
        r#"<robot name="puck"><link name="world"/>
        <link name="body"><inertial><origin xyz="{} {} {}"/><mass value="{m}"/>
        <inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.2" iyz="0.02" izz="0.1"/></inertial></link>
        <joint name="free" type="floating"><parent link="world"/><child link="body"/></joint></robot>"#,
        c.x, c.y, c.z
    );
    let model = Model::from_urdf_str(&urdf).unwrap();
    assert_eq!((model.nq(), model.nv()), (7, 6));
    let names: Vec<&str> = model.velocity_names().collect();
    assert_eq!(
        names,
        ["free.vx", "free.vy", "free.vz", "free.wx", "free.wy", "free.wz"]
    );
    assert_eq!(model.joint_names().collect::<Vec<_>>(), ["free"]);
    let j = &model.joints()[0];
    assert_eq!((j.idx_q, j.nq, j.idx_v, j.nv), (0, 7, 0, 6));
    let cx = opspace::spatial::skew(&c);
    let mut expect = DMatrix::zeros(6, 6);
    expect
        .view_mut((0, 0), (3, 3))
        .copy_from(&(Matrix3::identity() * m));
    expect.view_mut((0, 3), (3, 3)).copy_from(&(-m * cx));
    expect.view_mut((3, 0), (3, 3)).copy_from(&(m * cx));
    expect
        .view_mut((3, 3), (3, 3))
        .copy_from(&(ic - m * cx * cx));
    let mut data = Data::new(&model);
    let mut r = rng(5);
    for _ in 0..5 {
        let q = model.random_configuration(&mut r);
        let a = crba(&model, &mut data, &q).unwrap().clone();
        assert!(
            max_abs_diff(a.as_slice(), expect.as_slice()) < 1e-12,
            "{}",
            max_abs_diff(a.as_slice(), expect.as_slice())
        );
        let acc = aba(&model, &mut data, &q, &[0.0; 6], &[0.0; 6])
            .unwrap()
            .clone();
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
        let w_dot = Vector3::new(acc[3], acc[4], acc[5]);
        let com_acc = rot * (Vector3::new(acc[0], acc[1], acc[2]) + w_dot.cross(&c));
        assert!(w_dot.norm() < 1e-12, "{w_dot}");
        assert!(
            (com_acc - model.gravity_vector()).norm() < 1e-12,
            "{com_acc}"
        );
    }
    // A quaternion far from unit norm is refused, naming the joint.
    let mut q = model.neutral();
    q[6] = 0.5;
    let e = crba(&model, &mut data, &q).unwrap_err().to_string();
    assert!(e.contains("free") && e.contains("unit norm"), "{e}");
}
