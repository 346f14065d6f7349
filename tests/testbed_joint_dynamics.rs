//! The testbed's joint damping and dry friction (`TestbedOptions::joint_dynamics`): a
//! damped pendulum loses energy at the rate `−d q̇²` predicts, and dry friction holds a
//! joint still under a torque below it and lets it accelerate at `(τ − F)/I` above it.

use opspace::nalgebra::{Matrix3, Vector3};
use opspace::sim::{Testbed, TestbedOptions};
use opspace::*;

/// A pendulum about `y` (a point-like bob of 1 kg at 1 m below the hinge, 0.01 kg·m²
/// about its centre) with joint dynamics `dynamics`; `axis` `[0, 0, 1]` turns it into a
/// horizontal rotor that gravity does not drive.
fn pendulum(dynamics: JointDynamics, axis: [f64; 3]) -> Model {
    let bob = LinkInertia::new(
        1.0,
        Vector3::new(0.0, 0.0, -1.0),
        Matrix3::identity() * 0.01,
    );
    ModelBuilder::new("pendulum")
        .link("base", None)
        .link("bob", Some(bob))
        .joint(
            JointSpec::revolute("hinge", "base", "bob")
                .axis(axis)
                .dynamics(dynamics),
        )
        .build()
        .unwrap()
}

fn energy(m: &Model, d: &mut Data, q: &[f64], v: &[f64]) -> f64 {
    kinetic_energy(m, d, q, v).unwrap() + potential_energy(m, d, q).unwrap()
}

/// (energy change measured, energy change `−Σ d q̇² dt` predicts) over `steps` steps of
/// a free swing from 1 rad.
fn swing(damping: f64, steps: usize) -> (f64, f64) {
    let m = pendulum(
        JointDynamics {
            damping,
            ..Default::default()
        },
        [0.0, 1.0, 0.0],
    );
    let dt = 1e-3;
    let mut tb = Testbed::new(&m, TestbedOptions::free(dt).with_joint_dynamics()).unwrap();
    tb.set_state(&[1.0], &[0.0]).unwrap();
    let mut d = Data::new(&m);
    let e0 = energy(&m, &mut d, tb.q(), tb.v());
    let mut predicted = 0.0;
    for _ in 0..steps {
        tb.step(&[0.0]).unwrap();
        predicted -= damping * tb.v()[0] * tb.v()[0] * dt;
    }
    (energy(&m, &mut d, tb.q(), tb.v()) - e0, predicted)
}

#[test]
fn a_damped_pendulum_loses_the_energy_damping_takes() {
    // 5 s of swinging: about two and a half periods.
    let (drift, _) = swing(0.0, 5000);
    let (lost, predicted) = swing(0.05, 5000);
    let err = (lost - predicted).abs() / predicted.abs();
    println!(
        "undamped drift {drift:.3e} J; damped: lost {lost:.5} J, −Σ d q̇² dt {predicted:.5} J, relative difference {err:.2e}"
    );
    assert!(
        predicted < -0.1,
        "the damping takes a good part of the energy"
    );
    assert!(err < 1e-2, "relative difference {err:.2e}");
    // Without the option the same model swings undamped.
    let m = pendulum(
        JointDynamics {
            damping: 0.05,
            ..Default::default()
        },
        [0.0, 1.0, 0.0],
    );
    let mut tb = Testbed::new(&m, TestbedOptions::free(1e-3)).unwrap();
    tb.set_state(&[1.0], &[0.0]).unwrap();
    let mut d = Data::new(&m);
    let e0 = energy(&m, &mut d, tb.q(), tb.v());
    for _ in 0..5000 {
        tb.step(&[0.0]).unwrap();
    }
    let e = energy(&m, &mut d, tb.q(), tb.v()) - e0;
    assert!((e - drift).abs() < 1e-9, "{e} vs {drift}");
}

#[test]
fn dry_friction_holds_a_joint_under_a_smaller_torque_and_not_under_a_larger() {
    let friction = 2.0;
    let m = pendulum(
        JointDynamics {
            friction,
            ..Default::default()
        },
        [0.0, 0.0, 1.0],
    );
    // The bob's centre of mass is on the vertical axis: the rotor's inertia is I_c.
    let inertia = 0.01;
    let run = |tau: f64, options: TestbedOptions| {
        let mut tb = Testbed::new(&m, options).unwrap();
        for _ in 0..1000 {
            tb.step(&[tau]).unwrap();
        }
        (tb.q()[0], tb.v()[0])
    };
    let with = || TestbedOptions::free(1e-3).with_joint_dynamics();
    // Held: what is left is the creep of rapier's soft constraint (a few nrad/s), a
    // billionth of the 1.8 rad/s the torque gives the rotor without friction.
    let (q, v) = run(0.9 * friction, with());
    println!("τ = 0.9 F: after 1 s q = {q:.2e} rad, q̇ = {v:.2e} rad/s");
    assert!(q.abs() < 1e-7 && v.abs() < 1e-7, "q {q}, v {v}");
    let (q, v) = run(-0.9 * friction, with());
    assert!(q.abs() < 1e-7 && v.abs() < 1e-7, "q {q}, v {v}");
    // Above it: q̇ = (τ − F) t / I.
    let tau = 1.5 * friction;
    let (_, v) = run(tau, with());
    let expected = (tau - friction) * 1.0 / inertia;
    println!("τ = 1.5 F: after 1 s q̇ = {v:.6} rad/s, (τ − F) t / I = {expected:.6}");
    assert!((v - expected).abs() < 1e-9 * expected, "{v} vs {expected}");
    // Without the option the smaller torque turns the rotor.
    let (_, v) = run(0.9 * friction, TestbedOptions::free(1e-3));
    assert!((v - 0.9 * friction / inertia).abs() < 1e-9 * v, "{v}");
}
