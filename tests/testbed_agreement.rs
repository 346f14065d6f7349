//! Agreement of the rapier testbed with opspace's own dynamics: one step from a state
//! against ABA (machine precision from rest, first order in `dt` with velocity), and the
//! energy drift of a free swing.

use opspace::nalgebra::Vector3;
use opspace::sim::{Testbed, TestbedOptions};
use opspace::*;

mod common;
use common::robot;

fn state(model: &Model, seed: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = model.dof();
    // Mid-range, moved along every velocity axis (a free-flyer, planar or spherical joint
    // by its exponential map).
    let dq: Vec<f64> = (0..n)
        .map(|i| 0.2 * ((i as f64) * 0.7 + seed).sin())
        .collect();
    let q = model.integrate(&model.mid_range(), &dq, 1.0).unwrap();
    let v = (0..n)
        .map(|i| 0.5 * ((i as f64) * 1.3 + seed).cos())
        .collect();
    // Torques of the size of gravity, plus a little.
    let tau = (0..n)
        .map(|i| 0.1 * ((i as f64) * 2.1 + seed).sin())
        .collect();
    (q, v, tau)
}

/// max_k |Δq̇/dt − q̈_ABA| / max |q̈_ABA| after one step from (q, v).
fn step_error(model: &Model, q: &[f64], v: &[f64], tau_extra: &[f64], dt: f64) -> f64 {
    let n = model.dof();
    let mut data = Data::new(model);
    let g = gravity_forces(model, &mut data, q).unwrap().clone();
    let tau: Vec<f64> = (0..n).map(|k| g[k] + tau_extra[k]).collect();
    let mut tb = Testbed::new(model, TestbedOptions::free(dt)).unwrap();
    tb.set_state(q, v).unwrap();
    // Read back as set (a quaternion up to its sign: compared through `difference`).
    let back = model.difference(q, tb.q()).unwrap();
    assert!(back.iter().all(|d| d.abs() < 1e-12), "q read-back {back:?}");
    assert!(
        (0..n).all(|k| (tb.v()[k] - v[k]).abs() < 1e-12),
        "v read-back"
    );
    let qdd = aba(model, &mut data, q, v, &tau).unwrap().clone();
    tb.step(&tau).unwrap();
    let qd = tb.v();
    let dv_dt: Vec<f64> = (0..n).map(|k| (qd[k] - v[k]) / dt).collect();
    common::max_abs_diff(&dv_dt, qdd.as_slice()) / qdd.amax().max(1e-12)
}

#[test]
fn one_step_from_rest_matches_aba_to_rounding() {
    for name in [
        "panda",
        "spatial_9dof",
        "artisan_10dof",
        "cartesian_macro_mini",
        "kinova",
    ] {
        let plain = robot(name);
        // The same robot with geared joints: rapier's armature is the model's.
        let arm: Vec<f64> = (0..plain.dof()).map(|k| 0.2 + 0.1 * k as f64).collect();
        let geared = plain.clone().with_armature(&arm).unwrap();
        for (seed, model) in [(0.0, &plain), (1.0, &plain), (2.0, &plain), (3.0, &geared)] {
            let (q, _, tau) = state(model, seed);
            let model = model.clone();
            let zero = vec![0.0; model.dof()];
            let e = step_error(&model, &q, &zero, &tau, 1e-3);
            println!("{name:22} from rest: relative |Δq̇/dt − ABA| = {e:.2e}");
            assert!(e < 1e-9, "{name}: {e}");
        }
    }
}

/// Free-flyer, planar and spherical joints: rapier's generic multibody joints with the
/// free axes of Pinocchio's conventions, one step from rest against ABA. The child-frame velocity
/// `v = Rᵀṗ` is read with the rotation after the step, which has turned by `O(a dt²)`:
/// the difference is `O(a² dt²)`, hence the smaller step here.
#[test]
fn free_flyer_planar_and_spherical_joints_step_as_aba_says() {
    let models = [
        ("talos_floating", common::floating_talos()),
        ("panda_planar", common::planar_panda()),
        ("panda_tilted_planar", common::tilted_planar_panda()),
        ("panda_free_base", common::floating_base("panda")),
        ("humanoid", common::humanoid()),
        ("random_ball_tree_12", common::random_ball_tree(12, 4)),
    ];
    for (name, model) in models {
        assert!(model.nq() > model.dof(), "{name}");
        for seed in [0.0, 1.0] {
            let (q, _, tau) = state(&model, seed);
            let zero = vec![0.0; model.dof()];
            let e = step_error(&model, &q, &zero, &tau, 1e-5);
            println!("{name:22} from rest: relative |Δv/dt − ABA| = {e:.2e}");
            assert!(e < 1e-8, "{name}: {e}");
        }
        // With velocity: first order in dt, as for the one-axis joints.
        let (q, v, tau) = state(&model, 0.5);
        let e1 = step_error(&model, &q, &v, &tau, 1e-3);
        let e2 = step_error(&model, &q, &v, &tau, 1e-4);
        println!("{name:22} with velocity: {e1:.2e} at 1 ms, {e2:.2e} at 0.1 ms");
        assert!(
            e1 < 0.1 && (5.0..20.0).contains(&(e1 / e2)),
            "{name}: {e1} {e2}"
        );
    }
}

#[test]
fn one_step_with_velocity_agrees_to_first_order_in_dt() {
    for name in ["panda", "spatial_9dof", "cartesian_macro_mini"] {
        let model = robot(name);
        let (q, v, tau) = state(&model, 0.5);
        let e1 = step_error(&model, &q, &v, &tau, 1e-3);
        let e2 = step_error(&model, &q, &v, &tau, 1e-4);
        println!("{name:22} with velocity: relative error {e1:.2e} at dt = 1 ms, {e2:.2e} at 0.1 ms (ratio {:.1})", e1 / e2.max(1e-300));
        if name == "cartesian_macro_mini" {
            // No velocity-dependent forces in a Cartesian structure: exact at any dt.
            assert!(e1 < 1e-9 && e2 < 1e-9);
        } else {
            assert!(e1 < 0.1 && e2 < e1, "{name}");
            let order = e1 / e2;
            assert!(
                (5.0..20.0).contains(&order),
                "{name}: error ratio {order} is not first order"
            );
        }
    }
}

#[test]
fn energy_drift_of_a_free_swing_shrinks_with_dt() {
    let model = robot("panda");
    let n = model.dof();
    let mut data = Data::new(&model);
    let (q0, _, _) = state(&model, 0.3);
    let energy = |data: &mut Data, q: &[f64], v: &[f64]| {
        kinetic_energy(&model, data, q, v).unwrap() + potential_energy(&model, data, q).unwrap()
    };
    let e0 = energy(&mut data, &q0, &vec![0.0; n]);
    let mut drifts = Vec::new();
    for dt in [4e-3, 1e-3, 2.5e-4] {
        let mut tb = Testbed::new(&model, TestbedOptions::free(dt)).unwrap();
        tb.set_state(&q0, &vec![0.0; n]).unwrap();
        let steps = (1.0 / dt) as usize;
        let mut worst: f64 = 0.0;
        for _ in 0..steps {
            tb.step(&vec![0.0; n]).unwrap();
            let e = energy(&mut data, tb.q(), tb.v());
            worst = worst.max((e - e0).abs());
        }
        println!("free swing of the Panda over 1 s: dt = {dt:e} s, max |ΔE| = {worst:.3e} J (E₀ = {e0:.3} J)");
        drifts.push(worst);
    }
    assert!(drifts[1] < drifts[0] && drifts[2] < drifts[1], "{drifts:?}");
}

#[test]
fn non_finite_torques_and_diverging_states_are_errors() {
    let model = robot("spatial_9dof");
    let n = model.dof();
    let mut tb = Testbed::new(&model, TestbedOptions::free(1e-3)).unwrap();
    tb.set_state(&model.mid_range(), &vec![0.0; n]).unwrap();
    let mut tau = vec![0.0; n];
    tau[4] = f64::NAN;
    let e = tb.step(&tau).unwrap_err().to_string();
    assert!(e.contains("'tau'") && e.contains("index 4"), "{e}");
    // Torques of 1e300 N·m on a 1.4 kg mini: the state leaves the floating-point range.
    let huge = vec![1e300; n];
    let mut diverged = None;
    for _ in 0..20 {
        if let Err(e) = tb.step(&huge) {
            diverged = Some(e.to_string());
            break;
        }
    }
    let e = diverged.expect("the state stayed finite under 1e300 N·m");
    assert!(e.contains("diverged") && e.contains("joint '"), "{e}");
    let other = robot("spatial_9dof");
    let e = tb
        .step_with_force(&other, &vec![0.0; n], 5, Vector3::x(), Vector3::zeros())
        .unwrap_err()
        .to_string();
    assert!(e.contains("another model"), "{e}");
    for dt in [f64::NAN, 0.0, -1e-3, f64::INFINITY, 2.0] {
        let e = Testbed::new(&model, TestbedOptions::free(dt))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("time step"), "{dt}: {e}");
    }
}

#[test]
fn free_flyer_states_are_checked() {
    let model = common::floating_talos();
    let (nq, nv) = (model.nq(), model.dof());
    let mut tb = Testbed::new(&model, TestbedOptions::free(1e-3)).unwrap();
    assert_eq!((tb.nq(), tb.dof()), (nq, nv));
    let mut q = model.neutral();
    // A velocity vector where a configuration belongs, and the other way round.
    let e = tb
        .set_state(&vec![0.0; nv], &vec![0.0; nv])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'q'") && e.contains(&nq.to_string()), "{e}");
    let e = tb.set_state(&q, &vec![0.0; nq]).unwrap_err().to_string();
    assert!(e.contains("'qd'"), "{e}");
    // A quaternion far from unit norm is refused, as the model refuses it.
    q[6] = 2.0;
    let e = tb.set_state(&q, &vec![0.0; nv]).unwrap_err().to_string();
    assert!(e.contains("root_joint") && e.contains("quaternion"), "{e}");
    // A quaternion and its negative are the same orientation.
    let mut q = model.neutral();
    q[6] = -1.0;
    tb.set_state(&q, &vec![0.0; nv]).unwrap();
    assert!(model
        .difference(&q, tb.q())
        .unwrap()
        .iter()
        .all(|d| d.abs() < 1e-15));
    // Rapier's armature acts in the parent's axes: the model's child-frame armature
    // maps onto it only when equal on axes that rotate into each other.
    let mut arm = vec![0.0; nv];
    arm[0] = 1.0;
    let uneven = model.clone().with_armature(&arm).unwrap();
    let e = Testbed::new(&uneven, TestbedOptions::free(1e-3))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("root_joint") && e.contains("armature"), "{e}");
    arm[1] = 1.0;
    arm[2] = 1.0;
    let even = model.with_armature(&arm).unwrap();
    Testbed::new(&even, TestbedOptions::free(1e-3)).unwrap();
}

/// Spherical joints in the testbed: the state is read back as set (the quaternion up to
/// its sign), a quaternion far from unit norm is refused by the joint's name, and the
/// armature must be equal on the three axes (rapier's act in the parent's axes).
#[test]
fn spherical_states_are_checked_and_read_back() {
    let model = common::humanoid();
    let nv = model.dof();
    let mut tb = Testbed::new(&model, TestbedOptions::free(1e-3)).unwrap();
    assert_eq!((tb.nq(), tb.dof()), (model.nq(), nv));
    let chest = model.joints()[model.joint_id("chest").unwrap()].clone();
    let q = model.random_configuration(&mut common::rng(8));
    let v: Vec<f64> = (0..nv).map(|k| 0.3 * (k as f64).cos()).collect();
    tb.set_state(&q, &v).unwrap();
    let back = model.difference(&q, tb.q()).unwrap();
    assert!(back.iter().all(|d| d.abs() < 1e-12), "{back:?}");
    assert!((0..nv).all(|k| (tb.v()[k] - v[k]).abs() < 1e-12));
    // The negated quaternion is the same orientation.
    let mut neg = q.clone();
    for x in &mut neg[chest.idx_q..chest.idx_q + 4] {
        *x = -*x;
    }
    tb.set_state(&neg, &v).unwrap();
    assert!(model
        .difference(&q, tb.q())
        .unwrap()
        .iter()
        .all(|d| d.abs() < 1e-12));
    let mut bad = q.clone();
    bad[chest.idx_q + 3] += 0.5;
    let e = tb.set_state(&bad, &v).unwrap_err().to_string();
    assert!(e.contains("'chest'") && e.contains("quaternion"), "{e}");
    let mut arm = vec![0.0; nv];
    arm[chest.idx_v] = 1.0;
    let e = Testbed::new(
        &model.clone().with_armature(&arm).unwrap(),
        TestbedOptions::free(1e-3),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("chest") && e.contains("armature"), "{e}");
    arm[chest.idx_v + 1] = 1.0;
    arm[chest.idx_v + 2] = 1.0;
    Testbed::new(
        &model.with_armature(&arm).unwrap(),
        TestbedOptions::free(1e-3),
    )
    .unwrap();
}
