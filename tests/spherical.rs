//! Spherical (ball) joints: `q = [qx, qy, qz, qw]`, `v = ω` in the child frame
//! (Pinocchio's `JointModelSpherical`). The SO(3) maps `integrate` (`q · exp(v)`) and
//! `difference` (`log(q₀⁻¹ q₁)`) against their closed forms and each other; a body on a
//! ball joint against the rigid-body equations written by hand (pose, Jacobian, `A`,
//! `b`, `g`, ABA, `J̇q̇`); the layout, names, actuation, locking and the hostile inputs.
//! The identities of `identities.rs` and `centroidal.rs` run on ball-jointed models too
//! (`common::identity_models`), and the comparison with Pinocchio is in
//! `python/tests/test_spherical.py`.

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};
use opspace::*;

/// The rotation of `[qx, qy, qz, qw]`.
fn rotation(q: &[f64]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
        .to_rotation_matrix()
        .into_inner()
}

fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// One ball joint `ball` from `base` to a single body.
fn ball() -> Model {
    ModelBuilder::new("ball")
        .link("base", None)
        .link(
            "l1",
            Some(LinkInertia::new(
                1.0,
                Vector3::zeros(),
                Matrix3::identity() * 0.1,
            )),
        )
        .joint(JointSpec::spherical("ball", "base", "l1"))
        .build()
        .unwrap()
}

#[test]
fn integrate_is_q_times_exp_v_and_difference_its_inverse() {
    let m = ball();
    assert_eq!((m.nq(), m.nv()), (4, 3));
    assert_eq!(m.neutral(), [0.0, 0.0, 0.0, 1.0]);
    // exp of a rotation about x by θ from the identity: (sin θ/2, 0, 0, cos θ/2).
    for (axis, theta) in [(0, 0.7), (1, -2.0), (2, 3.0), (0, 1e-9)] {
        let mut v = [0.0; 3];
        v[axis] = theta;
        let q = m.integrate(&m.neutral(), &v, 1.0).unwrap();
        let mut expect = [0.0, 0.0, 0.0, (0.5 * theta).cos()];
        expect[axis] = (0.5 * theta).sin();
        assert!(max_abs_diff(&q, &expect) < 1e-15, "{q:?} vs {expect:?}");
        let back = m.difference(&m.neutral(), &q).unwrap();
        assert!(
            max_abs_diff(&back, &v) < 1e-15 * (1.0 + theta.abs()),
            "{back:?}"
        );
    }
    // Right multiplication: q ⊕ v = q · exp(v), the rotation R(q) Rexp(v) (v in the
    // child frame).
    let mut r = rng(17);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let q = m.random_configuration(&mut r);
        let scale = [1e-7, 0.3, 1.5, 3.0][r.random_range(0..4)];
        let v = random_vec(3, scale, &mut r);
        let vv = Vector3::from_column_slice(&v);
        if vv.norm() >= std::f64::consts::PI - 1e-6 {
            continue;
        }
        let q1 = m.integrate(&q, &v, 1.0).unwrap();
        let n = Vector4::from_column_slice(&q1).norm();
        assert!((n - 1.0).abs() < 1e-15, "unit norm: {n}");
        let expect = rotation(&q)
            * UnitQuaternion::from_scaled_axis(vv)
                .to_rotation_matrix()
                .into_inner();
        worst = worst.max((rotation(&q1) - expect).amax());
        // difference(q, integrate(q, v)) = v for |v| < π.
        let d = m.difference(&q, &q1).unwrap();
        worst = worst.max(max_abs_diff(&d, &v) / (1.0 + vv.norm()));
        // Integrating by dt twice is integrating by 2 dt (one-parameter subgroup).
        let half = m.integrate(&q, &v, 0.5).unwrap();
        let twice = m.integrate(&half, &v, 0.5).unwrap();
        worst = worst.max(max_abs_diff(&twice, &q1));
        // integrate(q, 0) = q; difference(q, q) = 0.
        assert!(max_abs_diff(&m.integrate(&q, &[0.0; 3], 1.0).unwrap(), &q) < 1e-15);
        assert!(max_abs(&m.difference(&q, &q).unwrap()) < 1e-15);
    }
    assert!(worst < 1e-14, "{worst:e}");
    // q and −q are the same rotation: the difference is the shortest rotation, in
    // [0, π], whichever sign either end has.
    for _ in 0..100 {
        let q0 = m.random_configuration(&mut r);
        let q1 = m.random_configuration(&mut r);
        let d = m.difference(&q0, &q1).unwrap();
        assert!(Vector3::from_column_slice(&d).norm() <= std::f64::consts::PI + 1e-15);
        let neg: Vec<f64> = q1.iter().map(|x| -x).collect();
        assert!(max_abs_diff(&m.difference(&q0, &neg).unwrap(), &d) < 1e-14);
        let back = m.integrate(&q0, &d, 1.0).unwrap();
        assert!((rotation(&back) - rotation(&q1)).amax() < 1e-14);
        // The difference of the reverse pair is minus this one.
        let rev = m.difference(&q1, &q0).unwrap();
        assert!(max_abs_diff(&rev, &d.iter().map(|x| -x).collect::<Vec<_>>()) < 1e-14);
    }
}

/// A single body on a ball joint at `p0` in a rotated placement `R0`: its centre of mass
/// `c` off the pivot, its inertia `I_c` full.
#[test]
fn a_body_on_a_ball_joint_obeys_eulers_equations() {
    let (p0, rpy) = ([0.1, -0.2, 0.3], [0.4, -0.7, 1.1]);
    let (mass, c) = (2.5, Vector3::new(0.05, -0.1, 0.3));
    let ic = Matrix3::new(0.2, 0.01, -0.02, 0.01, 0.15, 0.03, -0.02, 0.03, 0.1);
    let d = [0.02, 0.04, 0.5];
    let model = ModelBuilder::new("ball_pendulum")
        .link("base", None)
        .link("bob", Some(LinkInertia::new(mass, c, ic)))
        .joint(JointSpec::spherical("ball", "base", "bob").origin(p0, rpy))
        .build()
        .unwrap();
    let r0 = spatial::rpy_to_matrix(rpy[0], rpy[1], rpy[2]);
    let p0 = Vector3::from(p0);
    let d = Vector3::from(d);
    let gvec = model.gravity_vector();
    // The inertia about the pivot, in the child frame (parallel-axis theorem).
    let io = ic + mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
    let point = model.op_point("bob", d.into()).unwrap();
    let mut data = Data::new(&model);
    let mut j = DMatrix::zeros(6, 3);
    let mut r = rng(5);
    for _ in 0..20 {
        let q = model.random_configuration(&mut r);
        let v = random_vec(3, 2.0, &mut r);
        let tau = random_vec(3, 5.0, &mut r);
        let w = Vector3::from_column_slice(&v);
        let rot = r0 * rotation(&q);
        // Pose of the point: p0 + R d, rotation R = R0 R(q).
        forward_kinematics(&model, &mut data, &q).unwrap();
        let (fr, fp) = op_point_position(&model, &data, &point).unwrap();
        assert!((fr - rot).amax() < 1e-15);
        assert!((fp - (p0 + rot * d)).amax() < 1e-15);
        // Jacobian [v; ω] in world axes: ω = R v, v_point = ω × (R d).
        frame_jacobian(
            &model,
            &mut data,
            &q,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        )
        .unwrap();
        let jw = rot;
        let jv = -skew(&(rot * d)) * rot;
        assert!((j.fixed_view::<3, 3>(0, 0) - jv).amax() < 1e-14);
        assert!((j.fixed_view::<3, 3>(3, 0) - jw).amax() < 1e-14);
        // A = I_o; b = ω × I_o ω; g = −m c × (Rᵀ g⃗); the kinetic energy ½ ωᵀ I_o ω.
        let a = crba(&model, &mut data, &q).unwrap().clone();
        assert!((a - DMatrix::from_column_slice(3, 3, io.as_slice())).amax() < 1e-14);
        let b = bias_forces(&model, &mut data, &q, &v).unwrap().clone();
        let b_hand = w.cross(&(io * w));
        assert!(max_abs_diff(b.as_slice(), b_hand.as_slice()) < 1e-13);
        let g = gravity_forces(&model, &mut data, &q).unwrap().clone();
        let g_hand = -mass * c.cross(&(rot.transpose() * gvec));
        assert!(max_abs_diff(g.as_slice(), g_hand.as_slice()) < 1e-13);
        let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
        assert!((ke - 0.5 * w.dot(&(io * w))).abs() < 1e-13);
        // ABA: q̈ = I_o⁻¹ (τ − b − g).
        let qdd = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
        let rhs = Vector3::from_column_slice(&tau) - b_hand - g_hand;
        let qdd_hand = io.try_inverse().unwrap() * rhs;
        assert!(max_abs_diff(qdd.as_slice(), qdd_hand.as_slice()) < 1e-12);
        // J̇q̇ at q̈ = 0: the centripetal acceleration ω⃗ × (ω⃗ × R d), no angular part.
        let bias = frame_bias_acceleration(&model, &mut data, &q, &v, &point).unwrap();
        let ww = rot * w;
        let acc = ww.cross(&ww.cross(&(rot * d)));
        assert!((bias.fixed_rows::<3>(0) - acc).amax() < 1e-13, "{bias}");
        assert!(bias.fixed_rows::<3>(3).amax() < 1e-14);
    }
}

#[test]
fn names_layout_actuation_and_positions() {
    let m = humanoid();
    let balls: Vec<&Joint> = m
        .joints()
        .iter()
        .filter(|j| j.kind == JointKind::Spherical)
        .collect();
    assert_eq!(balls.len(), 8);
    assert_eq!((m.nq(), m.nv()), (8 * 4 + 4, 8 * 3 + 4));
    let chest = m.joints()[m.joint_id("chest").unwrap()].clone();
    assert_eq!(chest.kind, JointKind::Spherical);
    assert_eq!((chest.nq, chest.nv), (4, 3));
    let v: Vec<&str> = m.velocity_names().skip(chest.idx_v).take(3).collect();
    assert_eq!(v, ["chest.wx", "chest.wy", "chest.wz"]);
    let q = m.configuration_names();
    assert_eq!(
        q[chest.idx_q..chest.idx_q + 4],
        ["chest.qx", "chest.qy", "chest.qz", "chest.qw"]
    );
    assert_eq!(m.idx_v("chest.wy").unwrap(), chest.idx_v + 1);
    // Actuated by default, on all three axes; no position limits.
    assert!(control::Actuation::from_model(&m).is_full());
    for k in chest.idx_v..chest.idx_v + 3 {
        assert!(m.lower_limits()[k] == f64::NEG_INFINITY && m.upper_limits()[k] == f64::INFINITY);
        assert_eq!(m.joint_position(&m.neutral(), k), None);
    }
    // The mid-range and neutral configurations are the identity rotation.
    assert_eq!(
        m.mid_range()[chest.idx_q..chest.idx_q + 4],
        [0.0, 0.0, 0.0, 1.0]
    );
    // Positions of a ball joint's axes must be 0.
    let mut x = vec![0.0; m.nv()];
    assert_eq!(m.configuration_from_positions(&x).unwrap(), m.neutral());
    x[chest.idx_v + 1] = 0.2;
    let e = m.configuration_from_positions(&x).unwrap_err().to_string();
    assert!(e.contains("chest.wy") && e.contains("spherical"), "{e}");
}

#[test]
fn a_ball_joint_cannot_be_locked_or_mimic() {
    let e = humanoid_builder()
        .lock_joint("neck", 0.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'neck'") && e.contains("spherical") && e.contains("locked"),
        "{e}"
    );
    let e = ModelBuilder::new("r")
        .link("base", None)
        .link(
            "a",
            Some(LinkInertia::new(1.0, Vector3::zeros(), Matrix3::identity())),
        )
        .link(
            "b",
            Some(LinkInertia::new(1.0, Vector3::zeros(), Matrix3::identity())),
        )
        .joint(JointSpec::revolute("j", "base", "a"))
        .joint(JointSpec::spherical("s", "a", "b").mimic(Mimic {
            joint: "j".into(),
            multiplier: 1.0,
            offset: 0.0,
        }))
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'s'") && e.contains("spherical") && e.contains("mimic"),
        "{e}"
    );
    // A subtree may start at a ball joint (its first axis), not at a later axis.
    let m = humanoid();
    let k = m.idx_v("right_shoulder").unwrap();
    let sub = m.subtree_model(k).unwrap();
    assert_eq!(sub.joints()[0].kind, JointKind::Spherical);
    let e = m.subtree_model(k + 1).unwrap_err().to_string();
    assert!(
        e.contains("right_shoulder.wy") && e.contains("spherical"),
        "{e}"
    );
}

#[test]
fn hostile_quaternions_are_refused_by_name() {
    let m = humanoid();
    let chest = m.joints()[m.joint_id("chest").unwrap()].clone();
    let mut data = Data::new(&m);
    let frame = m.frame_id("neck").unwrap();
    let pose = |q: &[f64], data: &mut Data| {
        forward_kinematics(&m, data, q).unwrap();
        frame_pose(&m, data, frame).unwrap()
    };
    let q = m.random_configuration(&mut rng(1));
    // Within 1e-3 of unit norm the quaternion is normalized: the same pose.
    let mut near = q.clone();
    for x in &mut near[chest.idx_q..chest.idx_q + 4] {
        *x *= 1.0 + 5e-4;
    }
    let (a, b) = (pose(&q, &mut data), pose(&near, &mut data));
    assert!((a.translation.vector - b.translation.vector).amax() < 1e-14);
    assert!(
        (a.rotation.to_rotation_matrix().matrix() - b.rotation.to_rotation_matrix().matrix())
            .amax()
            < 1e-14
    );
    // Beyond it, or zero, every entry point refuses it naming the joint.
    for scale in [1.01, 0.5, 0.0] {
        let mut bad = q.clone();
        for x in &mut bad[chest.idx_q..chest.idx_q + 4] {
            *x *= scale;
        }
        let v = vec![0.0; m.nv()];
        let errors = [
            m.check_q(&bad).unwrap_err(),
            forward_kinematics(&m, &mut data, &bad).unwrap_err(),
            crba(&m, &mut data, &bad).unwrap_err(),
            aba(&m, &mut data, &bad, &v, &v).unwrap_err(),
            m.integrate(&bad, &v, 1.0).unwrap_err(),
            m.difference(&q, &bad).unwrap_err(),
        ];
        for e in errors {
            let e = e.to_string();
            assert!(
                e.contains("'chest'") && e.contains("quaternion") && e.contains("spherical"),
                "{e}"
            );
        }
    }
    // NaN and infinities: refused with the index of the entry (in the joint's block).
    for x in [f64::NAN, f64::INFINITY] {
        let mut bad = q.clone();
        bad[chest.idx_q + 2] = x;
        match crba(&m, &mut data, &bad).unwrap_err() {
            Error::NonFinite { argument, index } => {
                assert_eq!((argument, index), ("q", chest.idx_q + 2));
                assert_eq!(m.configuration_names()[index], "chest.qz");
            }
            e => panic!("{e}"),
        }
    }
    // Wrong lengths: an angle per axis where the quaternion belongs (nv entries) is
    // refused, as is a velocity of nq entries.
    let e = crba(&m, &mut data, &vec![0.0; m.nv()]).unwrap_err();
    assert!(matches!(e, Error::Dimension { .. }), "{e}");
    let e = m.integrate(&q, &vec![0.0; m.nq()], 1.0).unwrap_err();
    assert!(matches!(e, Error::Dimension { .. }), "{e}");
    let e = m.difference(&q, &q[..m.nq() - 1]).unwrap_err().to_string();
    assert!(e.contains("q1"), "{e}");
}
