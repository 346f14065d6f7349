//! The dextrous dynamic coordination controller (paper §4): potentials against finite
//! differences, dynamic consistency of the null-space torques in task space, and a
//! closed-loop run (integrated with our ABA) showing the mini kept near mid-range.

mod common;

use common::*;
use opspace::control::{Controller, Gains, NullSpaceObjective, Projector, Target, Task};
use opspace::nalgebra::{DMatrix, DVector, Vector3, Vector6};
use opspace::*;

fn mini_joints(model: &Model) -> Vec<usize> {
    let s = model.idx_v("mini_joint1").unwrap();
    (s..model.dof()).collect()
}

#[test]
fn potential_gradients_match_finite_differences() {
    let model = robot("spatial_9dof");
    let mini = mini_joints(&model);
    let objectives = [
        NullSpaceObjective::dextrous(&model, &mini, 3.0).unwrap(),
        NullSpaceObjective::joint_limits(&model, 0.5, 0.3).unwrap(),
        NullSpaceObjective::posture(&model, &model.mid_range(), 2.0).unwrap(),
    ];
    let mut r = rng(6);
    let n = model.dof();
    for o in &objectives {
        for _ in 0..20 {
            // Stay 0.02 away from the limits, where the barrier's curvature swamps
            // finite differences.
            let q: Vec<f64> = model
                .random_configuration(&mut r)
                .iter()
                .zip(model.joints())
                .map(|(x, j)| x.clamp(j.limits.lower + 0.02, j.limits.upper - 0.02))
                .collect();
            let mut grad = vec![0.0; n];
            o.add_torque(&q, &vec![0.0; n], &mut grad);
            for k in 0..n {
                let h = 1e-7;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[k] += h;
                qm[k] -= h;
                let fd = -(o.potential(&qp) - o.potential(&qm)) / (2.0 * h);
                assert!(
                    (grad[k] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{o:?}: joint {k}: {} vs {fd}",
                    grad[k]
                );
            }
        }
    }
    // Limits act only near the limits.
    let lim = &objectives[1];
    let mid = model.mid_range();
    assert_eq!(lim.potential(&mid), 0.0);
    let mut near = mid.clone();
    let k = mini[0];
    near[k] = model.velocity_joint(k).limits.upper - 0.05;
    let mut t = vec![0.0; n];
    lim.add_torque(&near, &vec![0.0; n], &mut t);
    assert!(
        lim.potential(&near) > 0.0 && t[k] < 0.0,
        "pushes away from the upper limit"
    );
    let mut d = vec![0.0; n];
    NullSpaceObjective::damping(2.0).add_torque(&mid, &vec![1.0; n], &mut d);
    assert!(d.iter().all(|&x| x == -2.0));
}

/// With `Nᵀ`, any null-space torque leaves the task acceleration at `F*`
/// (`ẍ = J q̈ + J̇ q̇` with `q̈` from ABA); with `I − Jᵀ J⁺ᵀ` it does not.
#[test]
fn null_space_torques_do_not_disturb_the_task_only_when_dynamically_consistent() {
    for (name, model, frame) in [
        ("spatial_9dof", robot("spatial_9dof"), "tool"),
        ("panda", robot("panda"), "panda_hand"),
        ("talos", robot("talos"), "gripper_left_base_link"),
    ] {
        let point = model.op_point(frame, [0.0, 0.0, 0.03]).unwrap();
        let mut data = Data::new(&model);
        let n = model.dof();
        let mut r = rng(10);
        let q = model
            .mid_range()
            .iter()
            .map(|x| x + 0.1)
            .collect::<Vec<_>>();
        let v = random_vec(n, 0.5, &mut r);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let (rot, pos) = op_point_position(&model, &data, &point).unwrap();
        let target = Target {
            position: pos + Vector3::new(0.05, -0.02, 0.03),
            rotation: opspace::spatial::axis_angle(&Vector3::new(0.0, 0.6, 0.8), 0.2) * rot,
            velocity: Vector6::new(0.1, 0.0, 0.0, 0.0, 0.1, 0.0),
            acceleration: Vector6::new(0.0, 0.2, 0.0, 0.1, 0.0, 0.0),
        };
        let disturbance = random_vec(n, 50.0, &mut r);
        let mut worst = [0.0f64; 2];
        for (p, projector) in [Projector::DynamicallyConsistent, Projector::Pseudoinverse]
            .into_iter()
            .enumerate()
        {
            let mut ctl = Controller::new(&model, Task::pose(point))
                .unwrap()
                .with_projector(projector);
            let tau = ctl
                .step_with(&model, &mut data, &q, &v, &target, Some(&disturbance))
                .unwrap()
                .clone();
            let fstar = DVector::from_column_slice(ctl.commanded_acceleration());
            let qdd = aba(&model, &mut data, &q, &v, tau.as_slice())
                .unwrap()
                .clone();
            let mut j = DMatrix::zeros(6, n);
            frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap();
            let jd = frame_bias_acceleration(&model, &mut data, &q, &v, &point).unwrap();
            let xdd = &j * &qdd + DVector::from_column_slice(jd.as_slice());
            worst[p] = (xdd - &fstar).amax() / fstar.amax();
        }
        println!("{name}: task acceleration error under a 50 N·m null-space disturbance: consistent {:.1e}, pseudoinverse {:.1e}", worst[0], worst[1]);
        assert!(
            worst[0] < 1e-7,
            "{name}: dynamically consistent projector disturbed the task by {}",
            worst[0]
        );
        assert!(
            worst[1] > 1e-2,
            "{name}: pseudoinverse projector left the task undisturbed ({})",
            worst[1]
        );
    }
}

struct Run {
    max_distance: f64,
    final_mean_distance: f64,
    max_tracking_error: f64,
    diverged: bool,
}

/// Semi-implicit Euler on ABA, 1 ms steps, following a 0.6 m path in 3 s then holding.
fn run(model: &Model, dextrous: Option<f64>) -> Run {
    let point = model.op_point("tool", [0.0; 3]).unwrap();
    let mut data = Data::new(model);
    let n = model.dof();
    let mini = mini_joints(model);
    let mut ctl = Controller::new(model, Task::pose(point))
        .unwrap()
        .with_gains(Gains::critically_damped(15.0, 15.0))
        .with_regularization(opspace::control::Regularization::Damped { delta: 1e-3 })
        .with_objective(NullSpaceObjective::damping(10.0).mass_weighted())
        .monitor_joints(model, &mini)
        .unwrap();
    if let Some(k_d) = dextrous {
        ctl = ctl.with_objective(NullSpaceObjective::dextrous(model, &mini, k_d).unwrap());
    }
    let mut q = model.mid_range();
    let mut v = vec![0.0; n];
    forward_kinematics(model, &mut data, &q).unwrap();
    let (rot0, pos0) = op_point_position(model, &data, &point).unwrap();
    let dir = Vector3::new(0.5, 0.3, -0.2);
    let (dt, t_move, t_end) = (1e-3, 3.0, 4.0);
    let mut out = Run {
        max_distance: 0.0,
        final_mean_distance: 0.0,
        max_tracking_error: 0.0,
        diverged: false,
    };
    let steps = (t_end / dt) as usize;
    for i in 0..steps {
        let t = i as f64 * dt;
        // Minimum-jerk profile s(t) ∈ [0, 1].
        let tau = (t / t_move).min(1.0);
        let s = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
        let sd = if t < t_move {
            (30.0 * tau.powi(2) - 60.0 * tau.powi(3) + 30.0 * tau.powi(4)) / t_move
        } else {
            0.0
        };
        let sdd = if t < t_move {
            (60.0 * tau - 180.0 * tau.powi(2) + 120.0 * tau.powi(3)) / (t_move * t_move)
        } else {
            0.0
        };
        let target = Target {
            position: pos0 + dir * s,
            rotation: rot0,
            velocity: Vector6::new(dir.x * sd, dir.y * sd, dir.z * sd, 0.0, 0.0, 0.0),
            acceleration: Vector6::new(dir.x * sdd, dir.y * sdd, dir.z * sdd, 0.0, 0.0, 0.0),
        };
        let Ok(tau_cmd) = ctl.step(model, &mut data, &q, &v, &target).cloned() else {
            out.diverged = true;
            break;
        };
        let d = *ctl.diagnostics();
        out.max_distance = out.max_distance.max(d.max_mid_range_distance);
        out.final_mean_distance = d.mean_mid_range_distance;
        out.max_tracking_error = out.max_tracking_error.max(d.position_error);
        let Ok(qdd) = aba(model, &mut data, &q, &v, tau_cmd.as_slice()) else {
            out.diverged = true;
            break;
        };
        for k in 0..n {
            v[k] += dt * qdd[k];
            q[k] += dt * v[k];
        }
    }
    out
}

#[test]
fn dextrous_coordination_keeps_the_mini_near_mid_range() {
    let model = robot("spatial_9dof");
    let without = run(&model, None);
    let with = run(&model, Some(100.0));
    println!(
        "mini distance to mid-range (0 = mid, 1 = limit): without V_dextrous max {:.2}, final mean {:.2} (diverged: {}); with: max {:.2}, final mean {:.2}; tracking error max {:.1} mm / {:.1} mm",
        without.max_distance, without.final_mean_distance, without.diverged, with.max_distance, with.final_mean_distance,
        1e3 * without.max_tracking_error, 1e3 * with.max_tracking_error
    );
    assert!(
        without.max_distance > 1.0,
        "without the potential the mini should run past its limits: {}",
        without.max_distance
    );
    assert!(!with.diverged);
    assert!(with.max_distance < 0.8 * without.max_distance);
    assert!(with.final_mean_distance < 0.5 * without.final_mean_distance);
    assert!(
        with.max_tracking_error < 0.01,
        "tracking error {}",
        with.max_tracking_error
    );
}

/// Gains, objective gains, posture references and the regularization change between
/// steps; bad values are refused with the controller unchanged.
#[test]
fn settings_change_between_steps_and_bad_ones_are_refused() {
    use opspace::control::Regularization;
    let model = robot("panda");
    let n = model.dof();
    let point = model.op_point("panda_hand", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let mid = model.mid_range();
    let mut ctl = Controller::new(&model, Task::pose(point))
        .unwrap()
        .with_objective(NullSpaceObjective::posture(&model, &mid, 1.0).unwrap())
        .with_objective(NullSpaceObjective::damping(2.0));
    let q: Vec<f64> = mid.iter().map(|x| x + 0.1).collect();
    let v = vec![0.0; n];
    let target = Target::at_rest(
        Vector3::new(0.4, 0.1, 0.5),
        opspace::nalgebra::Matrix3::identity(),
    );
    let t0 = ctl
        .step(&model, &mut data, &q, &v, &target)
        .unwrap()
        .clone();
    // Stiffer gains: a larger task torque toward the same target.
    ctl.set_gains(Gains::critically_damped(40.0, 40.0)).unwrap();
    assert_eq!(ctl.gains(), Gains::critically_damped(40.0, 40.0));
    let t1 = ctl
        .step(&model, &mut data, &q, &v, &target)
        .unwrap()
        .clone();
    assert!((t1 - &t0).norm() > 1e-3);
    // A posture reference at q itself: the posture objective's torque vanishes, so the
    // null-space torque is the damping's, which is zero at v = 0.
    ctl.set_posture_reference(0, &q).unwrap();
    ctl.step(&model, &mut data, &q, &v, &target).unwrap();
    assert!(ctl.null_space_torque().norm() < 1e-12);
    ctl.set_objective_gain(0, 7.0).unwrap();
    assert_eq!(ctl.objectives()[0].gain(), 7.0);
    ctl.set_regularization(Regularization::Damped { delta: 1e-4 })
        .unwrap();
    ctl.step(&model, &mut data, &q, &v, &target).unwrap();
    for (e, needle) in [
        (
            ctl.set_gains(Gains {
                kp_position: f64::NAN,
                ..Gains::default()
            })
            .unwrap_err(),
            "kp_position",
        ),
        (
            ctl.set_objective_gain(5, 1.0).unwrap_err(),
            "no objective #5",
        ),
        (
            ctl.set_objective_gain(0, -1.0).unwrap_err(),
            "objective #0 gain",
        ),
        (
            ctl.set_posture_reference(1, &q).unwrap_err(),
            "not a posture",
        ),
        (
            ctl.set_posture_reference(0, &q[..3]).unwrap_err(),
            "'reference'",
        ),
        (
            ctl.set_regularization(Regularization::Damped { delta: -1.0 })
                .unwrap_err(),
            "delta",
        ),
        (
            ctl.set_regularization(Regularization::Truncated { rel_tol: 2.0 })
                .unwrap_err(),
            "rel_tol",
        ),
    ] {
        assert!(e.to_string().contains(needle), "{e}");
    }
    assert_eq!(ctl.objectives()[0].gain(), 7.0);
}

/// Holds the initial tool pose for 6 s from a posture with the mini off its mid-range,
/// with the dextrous potential on the mini: returns `V/k_d = Σ (qᵢ − midᵢ)²` over the
/// mini at the start and at the end, the largest pose error, and the norm of the
/// projected null-space torque `Nᵀ Γ₀` at the start and at the end (at rest, the
/// potential's gradient in the null space: zero at its constrained minimum).
fn hold_with_dextrous(
    model: &Model,
    frame: &str,
    first_mini: &str,
    k_d: f64,
) -> (f64, f64, f64, f64, f64) {
    let point = model.op_point(frame, [0.0, 0.0, 0.1]).unwrap();
    let n = model.dof();
    let s = model.idx_v(first_mini).unwrap();
    let mini: Vec<usize> = (s..n).collect();
    let mut data = Data::new(model);
    let mut ctl = Controller::new(model, Task::pose(point))
        .unwrap()
        .with_gains(Gains::critically_damped(20.0, 20.0))
        .with_objective(NullSpaceObjective::damping(8.0).mass_weighted())
        // Not mass-weighted: `A·∇V` is no gradient, and only a gradient makes `V` fall
        // along the self-motions (T + V is then a Lyapunov function while the tool holds).
        .with_objective(NullSpaceObjective::dextrous(model, &mini, k_d).unwrap())
        .monitor_joints(model, &mini)
        .unwrap();
    let dex = NullSpaceObjective::dextrous(model, &mini, 1.0).unwrap();
    let mut q = model.mid_range();
    for (i, &k) in mini.iter().enumerate() {
        let j = model.velocity_joint(k);
        q[k] += 0.3 * (j.limits.upper - j.limits.lower) * if i % 2 == 0 { 0.5 } else { -0.4 };
    }
    let mut v = vec![0.0; n];
    forward_kinematics(model, &mut data, &q).unwrap();
    let (rot0, pos0) = op_point_position(model, &data, &point).unwrap();
    let target = Target::at_rest(pos0, rot0);
    let (mut first, mut last, mut worst) = (None, 0.0, 0.0f64);
    let (mut g_first, mut g_last) = (None, 0.0);
    for _ in 0..6000 {
        let tau = ctl.step(model, &mut data, &q, &v, &target).unwrap().clone();
        let d = *ctl.diagnostics();
        let vd = dex.potential(&q);
        first.get_or_insert(vd);
        last = vd;
        g_last = ctl.null_space_torque().norm();
        g_first.get_or_insert(g_last);
        worst = worst.max(d.position_error).max(d.orientation_error);
        let qdd = aba(model, &mut data, &q, &v, tau.as_slice())
            .unwrap()
            .clone();
        for k in 0..n {
            v[k] += 1e-3 * qdd[k];
            q[k] += 1e-3 * v[k];
        }
    }
    (first.unwrap(), last, worst, g_first.unwrap(), g_last)
}

/// The dextrous potential on a redundant mini: the task's null space includes the mini's
/// own self-motion, so the mini moves toward mid-range with the tool held — on the
/// 7-DoF Panda alone (no macro: self-motion only) and on the Panda carried by a rail.
#[test]
fn dextrous_potential_works_on_a_redundant_mini() {
    // Without gravity: the controller compensates gravity in the task (p = J̄ᵀg) but not
    // along the self-motions, where it would compete with V.
    let zero = opspace::nalgebra::Vector3::zeros();
    let alone = robot("panda").with_gravity(zero).unwrap();
    let rail = panda_on_rail().with_gravity(zero).unwrap();
    for (name, model) in [("panda alone", &alone), ("panda on a rail", &rail)] {
        let (start, end, worst, g0, g1) =
            hold_with_dextrous(model, "panda_hand", "panda_joint1", 5.0);
        println!(
            "{name}: V_dextrous/k_d {start:.3} → {end:.3}, |Nᵀ Γ₀| {g0:.2e} → {g1:.2e}, largest pose error {worst:.2e}"
        );
        // Driven to the potential's minimum over the self-motions the task leaves (the
        // Panda alone has one, near which it starts; the rail adds the macro's).
        assert!(end < start, "{name}: {start} → {end}");
        assert!(g1 < 1e-6 * g0, "{name}: |Nᵀ Γ₀| {g0} → {g1}");
        assert!(worst < 1e-3, "{name}: pose error {worst}");
    }
}

/// A strict hierarchy on the nine-DoF system: level 1 the tool's pose (m = 6), level 2
/// the position of the mini's third link (m = 3, in conflict with level 1 for some
/// directions), posture damping below. Checked with ABA on the resulting torques: level
/// 1's acceleration is exactly its command; the torques of level 2 and the objectives
/// cause no acceleration of level 1's coordinates (to 1e-9); level 2 gets its command in
/// the directions level 1 leaves free.
#[test]
fn lower_levels_do_not_accelerate_higher_ones() {
    use opspace::control::{PriorityController, Regularization};
    let model = robot("spatial_9dof");
    let n = model.dof();
    let tool = model.op_point("tool", [0.0, 0.0, 0.05]).unwrap();
    let link = model.op_point("mini_link3", [0.0; 3]).unwrap();
    let gains = Gains::critically_damped(15.0, 15.0);
    let hierarchy = [
        (vec![Task::pose(tool)], gains),
        (
            vec![Task::position(link)],
            Gains::critically_damped(8.0, 8.0),
        ),
    ];
    let mut ctl = PriorityController::new(&model, &hierarchy)
        .unwrap()
        .with_objective(NullSpaceObjective::damping(5.0).mass_weighted())
        .with_objective(NullSpaceObjective::posture(&model, &model.mid_range(), 2.0).unwrap());
    let mut only_first = PriorityController::new(&model, &hierarchy[..1]).unwrap();
    let mut data = Data::new(&model);
    let mut r = rng(41);
    let mut worst_leak: f64 = 0.0;
    let mut worst_track: f64 = 0.0;
    for _ in 0..10 {
        let q: Vec<f64> = model
            .random_configuration(&mut r)
            .iter()
            .zip(model.mid_range())
            .map(|(x, m)| 0.5 * (x + m))
            .collect();
        let v = random_vec(n, 0.5, &mut r);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let (rt, pt) = op_point_position(&model, &data, &tool).unwrap();
        let (_, pl) = op_point_position(&model, &data, &link).unwrap();
        let targets = [
            Target::at_rest(pt + Vector3::new(0.02, -0.01, 0.03), rt),
            Target::at_rest(
                pl + Vector3::new(0.1, 0.1, -0.1),
                opspace::nalgebra::Matrix3::identity(),
            ),
        ];
        let tau = ctl
            .step(&model, &mut data, &q, &v, &targets)
            .unwrap()
            .clone();
        let tau1 = only_first
            .step(&model, &mut data, &q, &v, &targets[..1])
            .unwrap()
            .clone();
        // The lower level's (and the objectives') torques: no acceleration of level 1.
        let diff = &tau - &tau1;
        let a = crba(&model, &mut data, &q).unwrap().clone();
        let a_inv = a.try_inverse().unwrap();
        let j1 = ctl.jacobian(0).clone();
        let leak = &j1 * &a_inv * &diff;
        let scale = (&j1 * &a_inv * &tau).amax().max(1.0);
        worst_leak = worst_leak.max(leak.amax() / scale);
        // Level 1 gets exactly its command.
        let qdd = aba(&model, &mut data, &q, &v, tau.as_slice())
            .unwrap()
            .clone();
        let acc1 = &j1 * &qdd + ctl.jdot_qdot(0);
        let cmd1 = ctl.commanded_acceleration(0);
        worst_track = worst_track.max((&acc1 - cmd1).amax() / cmd1.amax().max(1.0));
    }
    // Compatible levels (the tool's position, then its orientation: 3 + 3 ≤ 9 joints):
    // the lower level gets exactly its command too.
    let split = [
        (vec![Task::position(tool)], gains),
        (vec![Task::rows(tool, &[3, 4, 5]).unwrap()], gains),
    ];
    let mut both = PriorityController::new(&model, &split).unwrap();
    let q = model.mid_range();
    let v = random_vec(n, 0.5, &mut r);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let (rt, pt) = op_point_position(&model, &data, &tool).unwrap();
    let tilt = opspace::spatial::axis_angle(&Vector3::new(1.0, 0.0, 0.0), 0.1) * rt;
    let targets = [Target::at_rest(pt, rt), Target::at_rest(pt, tilt)];
    let tau = both
        .step(&model, &mut data, &q, &v, &targets)
        .unwrap()
        .clone();
    let qdd = aba(&model, &mut data, &q, &v, tau.as_slice())
        .unwrap()
        .clone();
    for k in 0..2 {
        let acc = both.jacobian(k) * &qdd + both.jdot_qdot(k);
        let cmd = both.commanded_acceleration(k);
        let e = (&acc - cmd).amax() / cmd.amax().max(1.0);
        assert!(e < 1e-9, "level {k}: {e}");
    }
    println!("hierarchy: level-1 acceleration from lower torques {worst_leak:.1e}, level-1 tracking {worst_track:.1e}");
    assert!(worst_leak < 1e-9, "{worst_leak}");
    assert!(worst_track < 1e-9, "{worst_track}");
    // Errors: wrong target count, an empty level; the first level singular unless regularized.
    let e = ctl
        .step(&model, &mut data, &model.mid_range(), &vec![0.0; n], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("'targets'"), "{e}");
    assert!(PriorityController::new(&model, &[(vec![], gains)]).is_err());
    let twice = [(vec![Task::pose(tool), Task::pose(tool)], gains)];
    let mut bad = PriorityController::new(&model, &twice).unwrap();
    let q = model.mid_range();
    forward_kinematics(&model, &mut data, &q).unwrap();
    let (rt, pt) = op_point_position(&model, &data, &tool).unwrap();
    let tg = [Target::at_rest(pt, rt), Target::at_rest(pt, rt)];
    let e = bad
        .step(&model, &mut data, &q, &vec![0.0; n], &tg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("singular") && e.contains("tool"), "{e}");
    let mut ok = PriorityController::new(&model, &twice)
        .unwrap()
        .with_first_regularization(Regularization::Truncated { rel_tol: 1e-9 });
    assert!(ok.step(&model, &mut data, &q, &vec![0.0; n], &tg).is_ok());
}
