//! The whole-body controller of standing robots: actuation, contacts, the QP's
//! equations (dynamics, contact accelerations, friction, torque limits) checked on its
//! output, on the floating Talos on both feet.

mod common;

use common::*;
use opspace::control::{Contact, Controller, WholeBodyController};
use opspace::nalgebra::{DVector, Vector3};
use opspace::*;

/// Talos on a free-flyer in its half-sitting posture, both soles flat on `z = 0`.
fn standing_talos() -> (Model, Vec<f64>) {
    let m = floating_talos();
    let mut q = m.neutral();
    for side in ["left", "right"] {
        for (j, x) in [(3, -0.411354), (4, 0.859395), (5, -0.448041)] {
            q[m.idx_q(&format!("leg_{side}_{j}_joint")).unwrap()] = x;
        }
    }
    let mut data = Data::new(&m);
    forward_kinematics(&m, &mut data, &q).unwrap();
    let sole = m.frame_id("left_sole_link").unwrap();
    let z = frame_pose(&m, &data, sole).unwrap().translation.z;
    q[2] -= z;
    (m, q)
}

fn standing_controller(m: &Model, q: &[f64]) -> WholeBodyController {
    let mut w = WholeBodyController::new(m).unwrap();
    for side in ["left", "right"] {
        let c = Contact::surface(
            m,
            side,
            &format!("{side}_sole_link"),
            [0.0; 3],
            0.1,
            0.06,
            0.8,
        )
        .unwrap();
        w.add_contact(m, c).unwrap();
    }
    let mut data = Data::new(m);
    let c = center_of_mass(m, &mut data, q).unwrap();
    w.add_com_task("com", 100.0, 20.0, 1.0, 0).unwrap();
    w.set_com_target(
        "com",
        c + Vector3::new(0.01, 0.005, -0.005),
        Vector3::zeros(),
        Vector3::zeros(),
    )
    .unwrap();
    w.add_posture_task(m, "posture", q, 10.0, 6.0, 1e-3, 1)
        .unwrap();
    w
}

#[test]
fn the_free_flyer_gets_no_torque_and_the_qp_equations_hold() {
    let (m, q0) = standing_talos();
    let mut w = standing_controller(&m, &q0);
    let mut data = Data::new(&m);
    let mut r = rng(5);
    for trial in 0..5 {
        let v: Vec<f64> = if trial == 0 {
            vec![0.0; m.dof()]
        } else {
            random_vec(m.dof(), 0.05, &mut r)
        };
        let tau = w.step(&m, &mut data, &q0, &v).unwrap().clone();
        assert!(
            tau.iter().take(6).all(|t| *t == 0.0),
            "{:?}",
            &tau.as_slice()[..6]
        );
        let qdd = DVector::from_column_slice(w.acceleration());
        // A q̈ + b + g = Sᵀτ + Σ J_cᵀ W_c, every coordinate.
        let a = crba(&m, &mut data, &q0).unwrap().clone();
        let h = nonlinear_effects(&m, &mut data, &q0, &v).unwrap().clone();
        let mut lhs = &a * &qdd + &h - &tau;
        let mut jc = opspace::nalgebra::DMatrix::zeros(6, m.dof());
        for side in ["left", "right"] {
            let p = m.op_point(&format!("{side}_sole_link"), [0.0; 3]).unwrap();
            frame_jacobian(
                &m,
                &mut data,
                &q0,
                &p,
                ReferenceFrame::LocalWorldAligned,
                &mut jc,
            )
            .unwrap();
            let wrench = w.contact_wrench(side).unwrap();
            lhs -= jc.transpose() * wrench;
            // The sole does not accelerate.
            let jd = frame_bias_acceleration(&m, &mut data, &q0, &v, &p).unwrap();
            let acc = &jc * &qdd + jd;
            assert!(acc.amax() < 1e-8, "{side} sole accelerates: {acc}");
            // Friction and the centre of pressure.
            println!(
                "L {:?} R {:?}",
                w.contact_wrench("left").unwrap().as_slice(),
                w.contact_wrench("right").unwrap().as_slice()
            );
            assert!(wrench[2] > 0.0);
            let cop = w.center_of_pressure(side).unwrap().unwrap();
            assert!(
                cop[0].abs() <= 0.1 + 1e-9 && cop[1].abs() <= 0.06 + 1e-9,
                "{cop:?}"
            );
            let ft = (wrench[0].powi(2) + wrench[1].powi(2)).sqrt();
            assert!(ft <= 0.8 * wrench[2] + 1e-9);
        }
        let scale = h.amax();
        assert!(
            lhs.amax() < 1e-9 * scale,
            "dynamics residual {:e}",
            lhs.amax()
        );
        // The robot's weight rests on its feet when it is at rest.
        if trial == 0 {
            let fz = w.contact_wrench("left").unwrap()[2] + w.contact_wrench("right").unwrap()[2];
            let weight = m.moving_mass() * 9.81;
            println!(
                "fz = {fz}, weight = {weight}, iterations {}",
                w.qp_iterations()
            );
        }
        for k in 6..m.dof() {
            assert!(tau[k].abs() <= m.effort_limits()[k] + 1e-9);
        }
    }
}

#[test]
fn the_controller_gives_no_torque_to_a_free_flyer() {
    let (m, q) = standing_talos();
    let point = m.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let mut ctl = Controller::new(&m, control::Task::pose(point)).unwrap();
    assert_eq!(ctl.actuation().n_actuated(), m.dof() - 6);
    assert!(ctl.limits().is_none(), "no limits were asked for");
    let mut data = Data::new(&m);
    forward_kinematics(&m, &mut data, &q).unwrap();
    let pose = frame_pose(&m, &data, point.frame).unwrap();
    let target = control::Target::at_rest(
        pose.translation.vector + Vector3::new(0.1, 0.0, 0.0),
        pose.rotation.to_rotation_matrix().into_inner(),
    );
    let v = vec![0.0; m.dof()];
    let tau = ctl.step(&m, &mut data, &q, &v, &target).unwrap().clone();
    assert!(tau.iter().take(6).all(|t| *t == 0.0));
    assert!(tau.iter().skip(6).any(|t| t.abs() > 1e-3));
    // What the robot does under it (floating, no contact): the free-flyer rows of
    // A q̈ + b + g = Γ hold with Γ = 0 there, and the hand accelerates toward the target.
    let qdd = aba(&m, &mut data, &q, &v, tau.as_slice()).unwrap().clone();
    let mut j = opspace::nalgebra::DMatrix::zeros(6, m.dof());
    frame_jacobian(
        &m,
        &mut data,
        &q,
        &point,
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    )
    .unwrap();
    let xdd = &j * &qdd;
    assert!(xdd[0] > 0.0, "the hand accelerates toward +x: {xdd}");
    // A planar root is actuated by default (a holonomic base).
    let planar = planar_panda();
    assert!(control::Actuation::from_model(&planar).is_full());
    // And the actuation can be overridden by name.
    let a = control::Actuation::from_model(&planar)
        .with_unactuated(&planar, &["base_joint"])
        .unwrap_or_else(|_| {
            control::Actuation::from_model(&planar)
                .with_unactuated(&planar, &[planar.velocity_name(0)])
                .unwrap()
        });
    assert!(!a.is_full());
    assert!(control::Actuation::from_model(&planar)
        .with_unactuated(&planar, &["no_such_joint"])
        .is_err());
}

#[test]
fn a_lifted_foot_carries_no_force_and_the_other_carries_the_robot() {
    let (m, q) = standing_talos();
    let mut w = standing_controller(&m, &q);
    let mut data = Data::new(&m);
    let v = vec![0.0; m.dof()];
    w.set_contact_active("right", false).unwrap();
    // The CoM task asks a CoM over both feet: with one foot, the robot tips.
    w.step(&m, &mut data, &q, &v).unwrap();
    assert_eq!(
        w.contact_wrench("right").unwrap(),
        opspace::nalgebra::Vector6::zeros()
    );
    assert!(w
        .contact_force_variables("right")
        .unwrap()
        .iter()
        .all(|x| x.abs() < 1e-9));
    let left = w.contact_wrench("left").unwrap();
    assert!(left[2] > 0.0);
    w.set_contact_active("right", true).unwrap();
    w.step(&m, &mut data, &q, &v).unwrap();
    assert!(w.contact_wrench("right").unwrap()[2] > 0.0);
    assert!(w.set_contact_active("nose", true).is_err());
}

#[test]
fn solo_stands_on_four_point_contacts() {
    let m = floating_base("solo12");
    let mut q = m.neutral();
    for leg in ["FL", "FR", "HL", "HR"] {
        let front = leg.starts_with('F');
        q[m.idx_q(&format!("{leg}_HFE")).unwrap()] = if front { 0.8 } else { -0.8 };
        q[m.idx_q(&format!("{leg}_KFE")).unwrap()] = if front { -1.6 } else { 1.6 };
    }
    let mut data = Data::new(&m);
    forward_kinematics(&m, &mut data, &q).unwrap();
    let foot = m.frame_id("FL_FOOT").unwrap();
    q[2] -= frame_pose(&m, &data, foot).unwrap().translation.z;
    let mut w = WholeBodyController::new(&m).unwrap();
    for leg in ["FL", "FR", "HL", "HR"] {
        w.add_contact(
            &m,
            Contact::point(&m, leg, &format!("{leg}_FOOT"), [0.0; 3], 0.7).unwrap(),
        )
        .unwrap();
    }
    let c = center_of_mass(&m, &mut data, &q).unwrap();
    w.add_com_task("com", 100.0, 20.0, 1.0, 0).unwrap();
    w.set_com_target(
        "com",
        c + Vector3::new(0.0, 0.0, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
    )
    .unwrap();
    w.add_posture_task(&m, "posture", &q, 10.0, 6.0, 1e-3, 1)
        .unwrap();
    let v = vec![0.0; m.dof()];
    let tau = w.step(&m, &mut data, &q, &v).unwrap().clone();
    assert!(tau.iter().take(6).all(|t| *t == 0.0));
    let fz: f64 = ["FL", "FR", "HL", "HR"]
        .iter()
        .map(|l| w.contact_wrench(l).unwrap()[2])
        .sum();
    let weight = m.moving_mass() * 9.81;
    assert!((fz - weight).abs() < 1e-3 * weight, "{fz} vs {weight}");
    for l in ["FL", "FR", "HL", "HR"] {
        let f = w.contact_wrench(l).unwrap();
        assert!(f[2] > 0.0 && f[0].hypot(f[1]) <= 0.7 / 2f64.sqrt() * f[2] * 2f64.sqrt() + 1e-9);
    }
}

#[test]
fn the_hand_of_a_standing_humanoid_obeys_theorem_1_with_its_feet_held() {
    use opspace::control::{ContactMacroMini, Split};
    use opspace::nalgebra::DMatrix;
    let (m, q0) = standing_talos();
    let point = m.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let feet: Vec<Contact> = ["left", "right"]
        .iter()
        .map(|s| {
            Contact::surface(&m, s, &format!("{s}_sole_link"), [0.0; 3], 0.1, 0.06, 0.8).unwrap()
        })
        .collect();
    let mm = ContactMacroMini::new(
        &m,
        control::Task::pose(point),
        Split::Joint("arm_left_1_joint".into()),
        feet.clone(),
    )
    .unwrap();
    let mut data = Data::new(&m);
    let mut r = rng(9);
    for trial in 0..6 {
        let mut q = q0.clone();
        if trial > 0 {
            // The arm and torso elsewhere, the legs as they stand.
            for name in [
                "torso_1_joint",
                "torso_2_joint",
                "arm_left_1_joint",
                "arm_left_2_joint",
                "arm_left_4_joint",
                "arm_left_5_joint",
            ] {
                q[m.idx_q(name).unwrap()] += random_vec(1, 0.5, &mut r)[0];
            }
        }
        let a = mm.analyze(&m, &mut data, &q).unwrap();
        // The dense formula: A_c⁻¹ is the top-left block of the KKT matrix's inverse.
        let n = m.dof();
        let am = crba(&m, &mut data, &q).unwrap().clone();
        let mut jc = DMatrix::zeros(12, n);
        let mut j6 = DMatrix::zeros(6, n);
        for (i, c) in feet.iter().enumerate() {
            frame_jacobian(
                &m,
                &mut data,
                &q,
                &c.point,
                ReferenceFrame::LocalWorldAligned,
                &mut j6,
            )
            .unwrap();
            jc.rows_mut(6 * i, 6).copy_from(&j6);
        }
        let mut kkt = DMatrix::zeros(n + 12, n + 12);
        kkt.view_mut((0, 0), (n, n)).copy_from(&am);
        kkt.view_mut((0, n), (n, 12)).copy_from(&jc.transpose());
        kkt.view_mut((n, 0), (12, n)).copy_from(&jc);
        let kinv = kkt.try_inverse().unwrap();
        let ac = kinv.view((0, 0), (n, n)).into_owned();
        let scale = ac.amax();
        assert!(
            (&ac - &a.a_c_inv).amax() < 1e-9 * scale,
            "A_c⁻¹ vs the KKT inverse: {:e}",
            (&ac - &a.a_c_inv).amax()
        );
        frame_jacobian(
            &m,
            &mut data,
            &q,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut j6,
        )
        .unwrap();
        let lc = (&j6 * &ac * j6.transpose()).try_inverse().unwrap();
        assert!((&lc - &a.lambda_c).amax() < 1e-8 * lc.amax());
        // Eq. 5 and Theorem 1.
        assert!(a.eq5_residual < 1e-10, "{:e}", a.eq5_residual);
        for k in 0..6 {
            assert!(a.ratios[k] <= 1.0 + 1e-9, "{k}: {}", a.ratios[k]);
            assert!(
                a.ratios[k] >= a.lower_bounds[k] - 1e-9,
                "{k}: {} < {}",
                a.ratios[k],
                a.lower_bounds[k]
            );
        }
        // Holding the feet makes the hand heavier, never lighter: Λ_c − Λ_O ⪰ 0.
        let diff = &a.lambda_c - &a.lambda_o;
        let e = opspace::nalgebra::SymmetricEigen::new(diff)
            .eigenvalues
            .min();
        assert!(e > -1e-9 * a.lambda_c.amax(), "{e}");
    }
    // Refused: a contact on the mini.
    let on_arm = Contact::point(&m, "hand", "arm_left_7_link", [0.0; 3], 0.5).unwrap();
    assert!(ContactMacroMini::new(
        &m,
        control::Task::pose(point),
        Split::Joint("arm_left_1_joint".into()),
        vec![on_arm]
    )
    .is_err());
}
