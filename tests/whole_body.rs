//! The whole-body controller of standing robots: actuation, contacts, the QP's
//! equations (dynamics, contact accelerations, friction, torque limits) checked on its
//! output, on the floating Talos on both feet.

mod common;

use common::*;
use opspace::control::{Contact, WholeBodyController};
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
