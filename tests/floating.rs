//! The floating base: a free-flyer `root_joint` carries the root link, whose inertia
//! then enters the dynamics. Checked by what a free body must satisfy; the identities of
//! `identities.rs` hold on these floating bases too (its models include them), and the
//! comparison with Pinocchio's free-flyer is in python/tests.

mod common;

use common::*;
use opspace::nalgebra::Vector3;
use opspace::*;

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
    let m = floating_base("talos");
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
        let q = m.random_configuration(&mut r);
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
        let m = floating_base(name);
        let mut data = Data::new(&m);
        let mut r = rng(9);
        // Any orientation: the free-flyer has no singular one.
        let q = m.random_configuration(&mut r);
        assert_eq!(
            q.len(),
            m.dof() + 1,
            "{name}: a quaternion and three positions"
        );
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
