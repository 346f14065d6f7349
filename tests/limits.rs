//! The controller within the robot's limits (control::limits): equal to the paper's law
//! when no limit binds, every limit kept when they do, the QP's failures named, and the
//! position bounds able to stop a joint before its limit.

mod common;

use common::*;
use opspace::control::limits::acceleration_bounds;
use opspace::control::{
    ConstraintKind, ControlLimits, Controller, Gains, GravityCompensation, NullSpaceObjective,
    Target, Task,
};
use opspace::nalgebra::{Matrix3, Vector3};
use opspace::*;

/// (model, frame) of the three systems the equality is checked on.
fn systems() -> Vec<(Model, &'static str)> {
    vec![
        (robot("panda"), "panda_hand"),
        (robot("spatial_9dof"), "tool"),
        (mobile_panda(), "tool"),
    ]
}

fn controller(model: &Model, frame: &str) -> Controller {
    let point = model.op_point(frame, [0.0; 3]).unwrap();
    Controller::new(model, Task::pose(point))
        .unwrap()
        .with_gains(Gains::critically_damped(10.0, 10.0))
        .with_objective(NullSpaceObjective::posture(model, &model.mid_range(), 5.0).unwrap())
        .with_objective(NullSpaceObjective::damping(2.0).mass_weighted())
}

/// A configuration inside the limits (a margin of 20 % of each range) and a slow velocity.
fn state(model: &Model, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = rng(seed);
    let mid = model.mid_range();
    let mut q = model.random_configuration(&mut r);
    for k in 0..model.dof() {
        let (lo, hi) = (model.lower_limits()[k], model.upper_limits()[k]);
        if lo.is_finite() && hi.is_finite() {
            let i = model.q_index(k);
            let m = 0.3 * (hi - lo);
            q[i] = q[i].clamp(lo + m, hi - m);
        }
    }
    let _ = mid;
    (q, random_vec(model.dof(), 0.05, &mut r))
}

/// A target near the current pose (so that no limit binds).
fn nearby_target(ctl: &Controller) -> Target {
    let (rot, pos) = ctl.opspace().pose(0);
    Target::at_rest(pos + Vector3::new(0.01, -0.01, 0.005), *rot)
}

#[test]
fn equals_the_law_when_no_limit_binds() {
    for (model, frame) in systems() {
        let mut data = Data::new(&model);
        let mut law = controller(&model, frame);
        // Limits wide enough never to bind at these states, all present (no +inf).
        let mut limits = ControlLimits::from_model(&model);
        for k in 0..model.dof() {
            limits.effort[k] = 1e5;
            limits.velocity[k] = 1e3;
        }
        let mut qp = controller(&model, frame)
            .with_limits(&model, limits)
            .unwrap();
        let mut worst = 0.0f64;
        for seed in 0..30 {
            let (q, v) = state(&model, seed);
            law.step(&model, &mut data, &q, &v, &nearby_target(&law))
                .unwrap();
            let target = nearby_target(&law);
            let tau_law = law
                .step(&model, &mut data, &q, &v, &target)
                .unwrap()
                .clone();
            let tau_qp = qp.step(&model, &mut data, &q, &v, &target).unwrap().clone();
            assert!(
                qp.active_constraints().is_empty(),
                "{}: {:?}",
                model.name(),
                qp.active_constraints()
            );
            let e = rel_to_size(tau_qp.as_slice(), tau_law.as_slice());
            worst = worst.max(e);
            assert!(
                e < 1e-8,
                "{} seed {seed}: relative difference {e:e}",
                model.name()
            );
            let [r1, _] = qp.level_residuals().unwrap();
            assert!(r1 < 1e-6, "{}: the task is met ({r1:e})", model.name());
        }
        println!("{}: worst relative difference {worst:.1e}", model.name());
    }
}

#[test]
fn full_gravity_compensation_adds_the_null_space_gravity() {
    let model = robot("panda");
    let mut data = Data::new(&model);
    let (q, v) = state(&model, 3);
    let mut task = controller(&model, "panda_hand");
    let mut full =
        controller(&model, "panda_hand").with_gravity_compensation(GravityCompensation::Full);
    let target = {
        task.step(
            &model,
            &mut data,
            &q,
            &v,
            &Target::at_rest(Vector3::zeros(), Matrix3::identity()),
        )
        .unwrap();
        nearby_target(&task)
    };
    let t1 = task
        .step(&model, &mut data, &q, &v, &target)
        .unwrap()
        .clone();
    let t2 = full
        .step(&model, &mut data, &q, &v, &target)
        .unwrap()
        .clone();
    let g = gravity_forces(&model, &mut data, &q).unwrap().clone();
    task.step(&model, &mut data, &q, &v, &target).unwrap();
    let mut ng = vec![0.0; model.dof()];
    task.opspace()
        .project_null_space(g.as_slice(), &mut ng)
        .unwrap();
    let diff: Vec<f64> = (0..model.dof()).map(|k| t2[k] - t1[k]).collect();
    assert!(rel_to_size(&diff, &ng) < 1e-12, "Γ_full − Γ = Nᵀ g");
    assert!(max_abs(&ng) > 1e-3, "the Panda's Nᵀ g is not zero here");
}

/// A 40 cm step sideways at high gains, integrated with our ABA: every torque within the effort
/// limits, joints within their position limits, velocities within theirs.
#[test]
fn an_aggressive_step_keeps_every_limit() {
    for (model, frame) in [
        (robot("panda"), "panda_hand"),
        (robot("spatial_9dof"), "tool"),
    ] {
        let n = model.dof();
        let mut data = Data::new(&model);
        let dt = 1e-3;
        let mut limits = ControlLimits::from_model(&model);
        limits.dt = dt;
        let mut ctl = controller(&model, frame)
            .with_gains(Gains::critically_damped(40.0, 40.0))
            .with_limits(&model, limits)
            .unwrap();
        let mut law = controller(&model, frame).with_gains(Gains::critically_damped(40.0, 40.0));
        let mut q = model.mid_range();
        let mut v = vec![0.0; n];
        ctl.step(
            &model,
            &mut data,
            &q,
            &v,
            &Target::at_rest(Vector3::zeros(), Matrix3::identity()),
        )
        .unwrap();
        let (rot, pos) = ctl.opspace().pose(0);
        let target = Target::at_rest(pos + Vector3::new(0.0, 0.4, 0.0), *rot);
        let (mut peak_law, mut peak, mut any_active) = (0.0f64, 0.0f64, false);
        let effort = model.effort_limits().to_vec();
        for _ in 0..1500 {
            // The law alone, for comparison, where it is defined (the QP's path may pass
            // near a singularity the law refuses).
            if let Ok(tau_law) = law.step(&model, &mut data, &q, &v, &target) {
                for k in 0..n {
                    peak_law = peak_law.max(tau_law[k].abs() / effort[k]);
                }
            }
            let tau = ctl
                .step(&model, &mut data, &q, &v, &target)
                .unwrap()
                .clone();
            any_active |= !ctl.active_constraints().is_empty();
            for k in 0..n {
                peak = peak.max(tau[k].abs() / effort[k]);
                assert!(
                    tau[k].abs() <= effort[k],
                    "{}: effort of joint {k}",
                    model.name()
                );
            }
            // Semi-implicit Euler, as the velocity and position bounds assume.
            let a = aba(&model, &mut data, &q, &v, tau.as_slice())
                .unwrap()
                .clone();
            for k in 0..n {
                v[k] += dt * a[k];
            }
            q = model.integrate(&q, &v, dt).unwrap();
            for k in 0..n {
                let (lo, hi) = (model.lower_limits()[k], model.upper_limits()[k]);
                let x = q[model.q_index(k)];
                assert!(
                    x >= lo - 1e-9 && x <= hi + 1e-9,
                    "{}: joint {k} at {x}",
                    model.name()
                );
                assert!(
                    v[k].abs() <= model.velocity_limits()[k] * (1.0 + 1e-6),
                    "{}: velocity of joint {k}: {}",
                    model.name(),
                    v[k]
                );
            }
        }
        assert!(
            peak_law > 1.0,
            "{}: the law alone exceeds the limits ({peak_law})",
            model.name()
        );
        assert!(any_active, "{}: some limit binds", model.name());
        ctl.step(&model, &mut data, &q, &v, &target).unwrap();
        println!(
            "{}: peak |τ|/τ_max law {peak_law:.1}, QP {peak:.3}; tool error after 1.5 s {:.3} m, {} active",
            model.name(),
            ctl.diagnostics().position_error,
            ctl.active_constraints().len()
        );
        assert!(
            ctl.diagnostics().position_error < 0.05,
            "{}: the QP reaches the target",
            model.name()
        );
    }
}

#[test]
fn an_infeasible_step_is_reported_by_name() {
    let model = robot("panda");
    let mut data = Data::new(&model);
    let mut limits = ControlLimits::from_model(&model);
    limits.effort = vec![1e-3; model.dof()];
    let mut ctl = controller(&model, "panda_hand")
        .with_limits(&model, limits)
        .unwrap();
    // Joint 4 a hair from its upper limit, moving towards it at its full velocity: no
    // torque within 1 mN·m can stop it, and its position bound asks to.
    let mut q = model.mid_range();
    let k = model.idx_v("panda_joint4").unwrap();
    q[model.q_index(k)] = model.upper_limits()[k] - 1e-4;
    let mut v = vec![0.0; model.dof()];
    v[k] = 2.0;
    let err = ctl
        .step(
            &model,
            &mut data,
            &q,
            &v,
            &Target::at_rest(Vector3::new(0.3, 0.0, 0.5), Matrix3::identity()),
        )
        .unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Infeasible { .. }), "{msg}");
    assert!(msg.contains("panda_joint4"), "{msg}");
    println!("{msg}");
    // The fallback is there to send instead.
    let tau = ctl.fallback(&model, &mut data, &q, &v, 1.0).unwrap();
    assert!(tau.iter().all(|t| t.abs() <= 1e-3));
}

#[test]
fn bad_limits_are_refused_with_their_name() {
    let model = robot("panda");
    let mut l = ControlLimits::from_model(&model);
    l.effort[2] = -1.0;
    let e = controller(&model, "panda_hand")
        .with_limits(&model, l)
        .unwrap_err()
        .to_string();
    assert!(e.contains("panda_joint3") && e.contains("effort"), "{e}");
    let mut l = ControlLimits::from_model(&model);
    l.dt = 0.0;
    let e = controller(&model, "panda_hand")
        .with_limits(&model, l)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dt"), "{e}");
    let mut l = ControlLimits::from_model(&model);
    l.velocity.pop();
    let e = controller(&model, "panda_hand")
        .with_limits(&model, l)
        .unwrap_err()
        .to_string();
    assert!(e.contains("limits.velocity"), "{e}");
    let l = ControlLimits::from_model(&model)
        .with_effort(&model, "panda_joint1", 10.0)
        .unwrap();
    assert_eq!(l.effort[0], 10.0);
    assert!(ControlLimits::from_model(&model)
        .with_effort(&model, "nope", 1.0)
        .is_err());
}

/// A single joint, accelerated at its upper bound every step from full speed towards its
/// limit, stops before the limit and never exceeds its velocity limit; the braking it
/// needs never exceeds `ā`.
#[test]
fn the_position_bound_stops_before_the_limit() {
    let (lower, upper, vmax, dt, brake) = (-1.0, 1.0, 2.0, 1e-3, 5.0);
    for v0 in [0.5, 1.0, 2.0] {
        let (mut q, mut v) = (0.0, v0);
        let mut min_acc = 0.0f64;
        for _ in 0..5000 {
            let (lo, hi, _) = acceleration_bounds(q, v, lower, upper, vmax, dt, brake, brake);
            assert!(lo <= hi);
            let a = hi; // as fast as allowed, towards the limit
            min_acc = min_acc.min(a);
            v += dt * a;
            q += dt * v;
            assert!(q <= upper + 1e-12, "v0 {v0}: q = {q}");
            assert!(v.abs() <= vmax + 1e-12, "v0 {v0}: v = {v}");
        }
        assert!(q > upper - 1e-3, "v0 {v0}: it reaches the limit ({q})");
        assert!(
            min_acc >= -brake * (1.0 + 1e-9),
            "v0 {v0}: braked at {min_acc}"
        );
    }
    // Kinds: the velocity bound binds at rest far from the limits, the position one
    // near them.
    let (_, _, p) = acceleration_bounds(0.0, 0.0, -1.0, 1.0, 1.0, 1e-3, 5.0, 10.0);
    assert_eq!(p, [false, false]);
    let (_, _, p) = acceleration_bounds(0.9999, 0.5, -1.0, 1.0, 1.0, 1e-3, 5.0, 10.0);
    assert!(p[1]);
    let _ = ConstraintKind::Position;
}

/// The joint-limit potential's torque is bounded (continued linearly below ρ₀/20, up to
/// and past the limit), and a Γ₀ beyond ±1e9 is refused naming the joint and the
/// objective rather than an argument the caller never passed.
#[test]
fn the_joint_limit_potential_is_bounded_and_named() {
    let model = robot("panda");
    let n = model.dof();
    let (gain, influence) = (1.0, 0.2);
    let o = NullSpaceObjective::joint_limits(&model, gain, influence).unwrap();
    let k = model.idx_v("panda_joint4").unwrap();
    let hi = model.upper_limits()[k];
    let bound = 7600.0 * gain / influence.powi(3);
    let torque_at = |d: f64| {
        let mut q = model.mid_range();
        q[model.q_index(k)] = hi - d;
        let mut out = vec![0.0; n];
        o.add_torque(&q, &vec![0.0; n], &mut out);
        out[k]
    };
    for d in [1e-2, 1e-4, 0.0, -0.1] {
        let t = torque_at(d);
        assert!(
            t.is_finite() && t.abs() <= bound * (1.0 + 1e-12),
            "at {d} from the limit: {t}"
        );
    }
    assert_eq!(torque_at(1e-4), torque_at(0.0));
    assert!((torque_at(0.0).abs() - bound).abs() < 1e-9 * bound);
    // Far too strong a barrier: named.
    let point = model.op_point("panda_hand", [0.0; 3]).unwrap();
    let mut ctl = Controller::new(&model, Task::pose(point))
        .unwrap()
        .with_objective(NullSpaceObjective::joint_limits(&model, 1e10, 1e-3).unwrap());
    let mut q = model.mid_range();
    q[model.q_index(k)] = hi;
    let mut data = Data::new(&model);
    let e = ctl
        .step(
            &model,
            &mut data,
            &q,
            &vec![0.0; n],
            &Target::at_rest(Vector3::new(0.3, 0.0, 0.5), Matrix3::identity()),
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("panda_joint4") && e.contains("joint limits"),
        "{e}"
    );
    assert!(!e.contains("gamma"), "{e}");
}

/// Through a wrist singularity of the UR5 (wrist 2 at 0 aligns wrists 1 and 3): the exact
/// law refuses the singular states and grows as 1/σ before them; damping the singular
/// directions only (`Regularization::Selective`) keeps Γ bounded and continuous through
/// it and equals the exact law where the task is well conditioned.
#[test]
fn selective_damping_keeps_the_torque_bounded_through_a_singularity() {
    use opspace::control::Regularization;
    let model = robot("ur5");
    let n = model.dof();
    let point = model.op_point("tool0", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let make = |r: Regularization| {
        Controller::new(&model, Task::pose(point))
            .unwrap()
            .with_gains(Gains::critically_damped(10.0, 10.0))
            .with_regularization(r)
    };
    let mut exact = make(Regularization::default());
    let mut selective = make(Regularization::Selective { threshold: 1e-3 });
    let k = model.idx_v("wrist_2_joint").unwrap();
    let mut q = model.neutral();
    for (j, x) in [(1, -1.2), (2, 1.4), (3, -0.6)] {
        q[model.q_index(j)] = x;
    }
    let v = vec![0.05; n];
    // The target: the pose at wrist 2 = 0.3, then moved 5 cm.
    q[model.q_index(k)] = 0.3;
    selective
        .step(
            &model,
            &mut data,
            &q,
            &v,
            &Target::at_rest(Vector3::zeros(), Matrix3::identity()),
        )
        .unwrap();
    let (rot, pos) = selective.opspace().pose(0);
    let target = Target::at_rest(pos + Vector3::new(0.05, 0.0, 0.0), *rot);
    let (mut peak, mut refused, mut prev): (f64, usize, Option<Vec<f64>>) = (0.0, 0, None);
    let mut jump = 0.0f64;
    let mut compared = 0;
    for i in 0..=400 {
        let w = -0.2 + 0.001 * i as f64;
        q[model.q_index(k)] = w;
        let t = selective
            .step(&model, &mut data, &q, &v, &target)
            .unwrap()
            .clone();
        peak = peak.max(max_abs(t.as_slice()));
        if let Some(p) = &prev {
            jump = jump.max(max_abs_diff(p, t.as_slice()));
        }
        prev = Some(t.as_slice().to_vec());
        match exact.step(&model, &mut data, &q, &v, &target) {
            Ok(te) => {
                let te = te.clone();
                // Equal wherever no eigenvalue of Λ⁻¹ is below the threshold.
                let ev = exact
                    .opspace()
                    .lambda_inv()
                    .clone_owned()
                    .symmetric_eigenvalues();
                if ev.min() > 1.01e-3 * ev.max() {
                    compared += 1;
                    let e = rel_to_size(t.as_slice(), te.as_slice());
                    assert!(
                        e < 1e-9,
                        "wrist 2 at {w}: selective differs from exact by {e:e}"
                    );
                }
            }
            Err(Error::Singular { .. }) => refused += 1,
            Err(e) => panic!("{e}"),
        }
    }
    assert!(refused > 0, "the exact law refuses the singular states");
    assert!(compared > 0, "some states are compared with the exact law");
    let effort = model.effort_limits()[0].max(150.0);
    assert!(peak < 100.0 * effort, "bounded: peak {peak}");
    assert!(
        jump < 0.1 * peak,
        "continuous: largest step-to-step change {jump} of {peak}"
    );
    println!("UR5 through the wrist singularity: peak |Γ| {peak:.1} N·m, largest change between 1 mrad steps {jump:.2}, exact law refused {refused} states, {compared} compared");
}

/// States a real arm meets: at rest anywhere in TIAGo's range (continuous joints, a
/// Jacobian of rank 6 over more joints), and a joint slightly past its limit, which the
/// plant's integration can leave it at: every step is computed, and the joint past its
/// limit is braked back.
#[test]
fn ordinary_states_never_fail() {
    let model = robot("tiago");
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut ctl = controller(&model, "arm_tool_link")
        .with_limits(&model, ControlLimits::from_model(&model))
        .unwrap();
    let mut r = rng(31);
    for i in 0..200 {
        let q = model.random_configuration(&mut r);
        ctl.step(
            &model,
            &mut data,
            &q,
            &vec![0.0; n],
            &Target::at_rest(Vector3::zeros(), Matrix3::identity()),
        )
        .unwrap();
        let (rot, pos) = ctl.opspace().pose(0);
        let target = Target::at_rest(*pos, *rot);
        if let Err(e) = ctl.step(&model, &mut data, &q, &vec![0.0; n], &target) {
            panic!("state {i}: {e}");
        }
    }
    let model = robot("panda");
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut ctl = controller(&model, "panda_hand")
        .with_limits(&model, ControlLimits::from_model(&model))
        .unwrap();
    let k = model.idx_v("panda_joint4").unwrap();
    let mut q = model.mid_range();
    q[model.q_index(k)] = model.upper_limits()[k] + 0.01;
    let v = vec![0.0; n];
    let target = Target::at_rest(Vector3::new(0.4, 0.0, 0.5), Matrix3::identity());
    let tau = ctl
        .step(&model, &mut data, &q, &v, &target)
        .unwrap()
        .clone();
    let a = aba(&model, &mut data, &q, &v, tau.as_slice()).unwrap();
    assert!(a[k] < 0.0, "braked back towards the range: q̈ = {}", a[k]);
    // A joint of several coordinates is named by coordinate.
    let talos = floating_base("talos");
    let e = ControlLimits::from_model(&talos)
        .with_effort(&talos, "root_joint", 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("root_joint") && e.contains("coordinates"), "{e}");
}

/// Edges a plant leaves a joint at, integrated with our ABA (semi-implicit Euler): a
/// joint too fast to stop with the braking planned for (half its effort) is braked with
/// all of it, passing its limit by no more than that allows; a joint past its limit comes
/// back within its velocity limit.
#[test]
fn non_viable_and_past_the_limit_states_are_recovered() {
    let model = robot("panda");
    let n = model.dof();
    let mut data = Data::new(&model);
    let k = model.idx_v("panda_joint4").unwrap();
    let (hi, vmax) = (model.upper_limits()[k], model.velocity_limits()[k]);
    let dt = 1e-3;
    let run = |q0: f64, v0: f64, steps: usize, data: &mut Data| {
        let mut ctl = controller(&model, "panda_hand")
            .with_limits(&model, ControlLimits::from_model(&model))
            .unwrap();
        let mut q = model.mid_range();
        q[model.q_index(k)] = q0;
        let mut v = vec![0.0; n];
        v[k] = v0;
        ctl.step(
            &model,
            data,
            &q,
            &v,
            &Target::at_rest(Vector3::zeros(), Matrix3::identity()),
        )
        .unwrap();
        let (rot, pos) = ctl.opspace().pose(0);
        let target = Target::at_rest(*pos, *rot);
        let (mut worst_past, mut worst_speed) = (f64::NEG_INFINITY, 0.0f64);
        for _ in 0..steps {
            let tau = ctl.step(&model, data, &q, &v, &target).unwrap().clone();
            let a = aba(&model, data, &q, &v, tau.as_slice()).unwrap().clone();
            for j in 0..n {
                v[j] += dt * a[j];
            }
            q = model.integrate(&q, &v, dt).unwrap();
            worst_past = worst_past.max(q[model.q_index(k)] - hi);
            worst_speed = worst_speed.max(v[k].abs());
        }
        (worst_past, worst_speed, q[model.q_index(k)])
    };
    // 0.1 mm below the limit at 0.5 rad/s, not viable for the planned braking: braked
    // at its effort over A₄₄ (a lower bound on what the effort gives, with the other
    // joints and gravity), it passes the limit by about 1 mm; at the planned half it
    // went 2.5 mm past.
    let (past, _, _) = run(hi - 1e-4, 0.5, 300, &mut data);
    assert!(past < 1.5e-3, "passed the limit by {past}");
    // 0.3 rad past at rest: back inside within the velocity limit.
    let (_, speed, end) = run(hi + 0.3, 0.0, 1500, &mut data);
    assert!(
        speed <= vmax * (1.0 + 1e-6),
        "came back at {speed} (limit {vmax})"
    );
    assert!(end <= hi + 1e-6, "back inside: {end} vs {hi}");
    println!("panda_joint4: overshoot {past:.2e} rad from 0.5 rad/s; back from 0.3 rad past at {speed:.3} rad/s ≤ {vmax}");
}
