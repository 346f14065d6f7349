//! The floating base: a free-flyer `root_joint` carries the root link, whose inertia
//! then enters the dynamics. Checked by the identities and by what a free body must
//! satisfy (the comparison with Pinocchio's free-flyer is in python/tests).

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, DVector, Vector3};
use opspace::*;

fn floating(name: &str) -> Model {
    let path = root().join(format!("robots/{name}.urdf"));
    ModelBuilder::from_urdf_file(path)
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap()
}

/// A random configuration (any orientation: the free-flyer has no singular one).
fn q_of(model: &Model, r: &mut rand::rngs::SmallRng) -> Vec<f64> {
    model.random_configuration(r)
}

/// The root's rotation in the world from its quaternion `q[3..7]`.
fn root_rotation(q: &[f64]) -> opspace::nalgebra::Matrix3<f64> {
    use opspace::nalgebra::{Quaternion, UnitQuaternion};
    UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]))
        .to_rotation_matrix()
        .into_inner()
}

#[test]
fn the_root_link_becomes_a_moving_body_with_its_own_inertia() {
    let fixed = robot("talos");
    let m = floating("talos");
    assert_eq!(m.dof(), fixed.dof() + 6);
    assert_eq!(m.nq(), fixed.nq() + 7);
    assert_eq!(
        m.velocity_names().take(6).collect::<Vec<_>>(),
        [
            "root_joint.vx",
            "root_joint.vy",
            "root_joint.vz",
            "root_joint.wx",
            "root_joint.wy",
            "root_joint.wz"
        ]
    );
    assert_eq!(m.root_link(), "floating_base_origin");
    let total = fixed.moving_mass() + fixed.base_mass();
    assert!(
        (m.moving_mass() - total).abs() < 1e-12,
        "{} vs {total}",
        m.moving_mass()
    );
    let mut data = Data::new(&m);
    let mut r = rng(3);
    for _ in 0..5 {
        let q = q_of(&m, &mut r);
        // The translational block of A is the total mass; gravity's force on the root's
        // linear coordinates is the weight, in the root's axes.
        let a = crba(&m, &mut data, &q).unwrap().clone();
        for i in 0..3 {
            for j in 0..3 {
                let expected = if i == j { total } else { 0.0 };
                assert!(
                    (a[(i, j)] - expected).abs() < 1e-9 * total,
                    "A[{i},{j}] = {}",
                    a[(i, j)]
                );
            }
        }
        let g = gravity_forces(&m, &mut data, &q).unwrap();
        let weight = root_rotation(&q).transpose() * Vector3::new(0.0, 0.0, total * 9.81);
        for i in 0..3 {
            assert!((g[i] - weight[i]).abs() < 1e-9 * total, "g[{i}] = {}", g[i]);
        }
    }
}

#[test]
fn a_free_robot_falls_with_gravity_whatever_its_posture() {
    for name in ["panda", "talos"] {
        let m = floating(name);
        let mut data = Data::new(&m);
        let mut r = rng(9);
        let q = q_of(&m, &mut r);
        let zero = vec![0.0; m.dof()];
        let qdd = aba(&m, &mut data, &q, &zero, &zero).unwrap().clone();
        // The centre of mass accelerates at g: the root's linear rows of A q̈ are the
        // total force in the root's axes, M p̈_c (from rest, no velocity terms).
        let a = crba(&m, &mut data, &q).unwrap().clone();
        let f = (&a * &qdd).rows(0, 3).into_owned() / m.moving_mass();
        let world = root_rotation(&q) * Vector3::new(f[0], f[1], f[2]);
        let err = (world - m.gravity_vector()).amax();
        assert!(err < 1e-9, "{name}: {world}");
        // And the joints themselves do not accelerate relative to each other when the
        // robot falls freely from rest (no internal forces).
        assert!(
            qdd.rows(6, m.dof() - 6).amax() < 1e-8,
            "{name}: {}",
            qdd.rows(6, m.dof() - 6).amax()
        );
    }
}

#[test]
fn identities_hold_on_floating_robots() {
    for name in ["panda", "talos"] {
        let m = floating(name);
        let n = m.dof();
        let mut data = Data::new(&m);
        let mut r = rng(21);
        for _ in 0..4 {
            let q = q_of(&m, &mut r);
            let v = random_vec(n, 1.0, &mut r);
            let a_mat = crba(&m, &mut data, &q).unwrap().clone();
            let bias = rnea(&m, &mut data, &q, &v, &vec![0.0; n]).unwrap().clone();
            assert_eq!(q.len(), n + 1);
            for i in 0..n {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                let col = rnea(&m, &mut data, &q, &v, &e).unwrap() - &bias;
                assert!(
                    (col - a_mat.column(i)).amax() < 1e-9 * (1.0 + a_mat.amax()),
                    "{name}: column {i}"
                );
            }
            let vv = DVector::from_column_slice(&v);
            let t = kinetic_energy(&m, &mut data, &q, &v).unwrap();
            assert!(
                (0.5 * vv.dot(&(&a_mat * &vv)) - t).abs() < 1e-10 * (1.0 + t),
                "{name}: energy"
            );
            let tau = random_vec(n, 5.0, &mut r);
            let qdd = aba(&m, &mut data, &q, &v, &tau).unwrap().clone();
            let nle = nonlinear_effects(&m, &mut data, &q, &v).unwrap().clone();
            let dense = a_mat
                .clone()
                .cholesky()
                .unwrap()
                .solve(&(DVector::from_column_slice(&tau) - nle));
            assert!(
                (qdd - &dense).amax() < 1e-8 * (1.0 + dense.amax()),
                "{name}: ABA"
            );
            // The Jacobian of a frame against finite differences of its position.
            let point = OpPoint {
                frame: m.frames().len() - 1,
                offset: Vector3::new(0.02, 0.0, 0.0),
            };
            let mut j = DMatrix::zeros(6, n);
            frame_jacobian(
                &m,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap();
            let h = 1e-6;
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let qp = m.integrate(&q, &e, h).unwrap();
                let qm = m.integrate(&q, &e, -h).unwrap();
                forward_kinematics(&m, &mut data, &qp).unwrap();
                let pp = op_point_position(&m, &data, &point).unwrap().1;
                forward_kinematics(&m, &mut data, &qm).unwrap();
                let pm = op_point_position(&m, &data, &point).unwrap().1;
                let fd = (pp - pm) / (2.0 * h);
                for c in 0..3 {
                    assert!((j[(c, k)] - fd[c]).abs() < 1e-6, "{name}: J[{c},{k}]");
                }
            }
        }
    }
}

#[test]
fn reserved_names_are_refused() {
    let urdf = r#"<robot name="r"><link name="floating_base_origin"/><link name="a"/>
        <joint name="j" type="fixed"><parent link="floating_base_origin"/><child link="a"/></joint></robot>"#;
    let e = ModelBuilder::from_urdf_str(urdf)
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap_err();
    assert!(
        e.to_string().contains("'floating_base_origin'") && e.to_string().contains("reserved"),
        "{e}"
    );
}
