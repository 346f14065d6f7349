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
    let q = model
        .mid_range()
        .iter()
        .enumerate()
        .map(|(i, x)| x + 0.2 * ((i as f64) * 0.7 + seed).sin())
        .collect();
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
    let back = tb.q();
    assert!(
        (0..n).all(|k| (back[k] - q[k]).abs() < 1e-12),
        "state read-back"
    );
    let qdd = aba(model, &mut data, q, v, &tau).unwrap().clone();
    tb.step(&tau).unwrap();
    let qd = tb.qd();
    (0..n)
        .map(|k| ((qd[k] - v[k]) / dt - qdd[k]).abs())
        .fold(0.0, f64::max)
        / qdd.amax().max(1e-12)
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
            let e = energy(&mut data, tb.q(), tb.qd());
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
