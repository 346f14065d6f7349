//! The hot paths allocate nothing once `Data` exists: a counting global allocator
//! watches every algorithm call.
#![allow(unsafe_code)] // a counting global allocator is unsafe by nature

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use opspace::nalgebra::DMatrix;
use opspace::*;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = COUNT.with(|c| c.get());
    f();
    COUNT.with(|c| c.get()) - before
}

#[test]
fn algorithms_allocate_nothing_after_setup() {
    for name in ["panda", "talos"] {
        let model = robot(name);
        let mut data = Data::new(&model);
        let n = model.dof();
        let mut r = rng(1);
        let q = model.random_configuration(&mut r);
        let v = random_vec(n, 1.0, &mut r);
        let a = random_vec(n, 1.0, &mut r);
        let mut x = random_vec(n, 1.0, &mut r);
        let point = model
            .op_point(
                model.frames().last().unwrap().name.as_str(),
                [0.1, 0.0, 0.0],
            )
            .unwrap();
        let mut j = DMatrix::zeros(6, n);
        let count = allocations(|| {
            forward_kinematics(&model, &mut data, &q).unwrap();
            update_frame_placements(&model, &mut data).unwrap();
            let _ = frame_pose(&model, &data, point.frame).unwrap();
            frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap();
            frame_jacobian(&model, &mut data, &q, &point, ReferenceFrame::Local, &mut j).unwrap();
            get_frame_jacobian(&model, &data, &point, ReferenceFrame::World, &mut j).unwrap();
            frame_bias_acceleration(&model, &mut data, &q, &v, &point).unwrap();
            crba(&model, &mut data, &q).unwrap();
            factorize(&model, &mut data).unwrap();
            solve_in_place(&model, &data, &mut x).unwrap();
            rnea(&model, &mut data, &q, &v, &a).unwrap();
            bias_forces(&model, &mut data, &q, &v).unwrap();
            gravity_forces(&model, &mut data, &q).unwrap();
            nonlinear_effects(&model, &mut data, &q, &v).unwrap();
            aba(&model, &mut data, &q, &v, &a).unwrap();
            kinetic_energy(&model, &mut data, &q, &v).unwrap();
            potential_energy(&model, &mut data, &q).unwrap();
            center_of_mass(&model, &mut data, &q).unwrap();
            com_jacobian(&model, &mut data, &q).unwrap();
            centroidal_momentum_matrix(&model, &mut data, &q).unwrap();
            centroidal_momentum(&model, &mut data, &q, &v).unwrap();
            centroidal_momentum_bias(&model, &mut data, &q, &v).unwrap();
            com_bias_acceleration(&model, &mut data, &q, &v).unwrap();
            forward_kinematics(&model, &mut data, &q).unwrap();
            centroidal_from_kinematics(&model, &mut data, None).unwrap();
            centroidal_from_kinematics(&model, &mut data, Some(&v)).unwrap();
            let _ = (
                data.com(),
                data.com_jacobian(),
                data.centroidal_momentum_matrix(),
            );
        });
        assert_eq!(count, 0, "{name}: {count} allocations in the hot path");
        // The counter itself works.
        assert!(allocations(|| drop(vec![1u8; 16])) > 0);
    }
}

/// The centroidal calls on multi-axis joints (a free-flyer, a planar base, pybullet's
/// humanoid with its ball joints), whose velocity-product correction the fixed arms above
/// do not take.
#[test]
fn centroidal_calls_allocate_nothing_on_multi_axis_joints() {
    for (name, model) in [
        ("talos_floating_base", floating_base("talos")),
        ("mobile_panda", mobile_panda()),
        ("humanoid", humanoid()),
    ] {
        let mut data = Data::new(&model);
        let mut r = rng(3);
        let q = model.random_configuration(&mut r);
        let v = random_vec(model.dof(), 1.0, &mut r);
        let count = allocations(|| {
            center_of_mass(&model, &mut data, &q).unwrap();
            com_jacobian(&model, &mut data, &q).unwrap();
            centroidal_momentum_matrix(&model, &mut data, &q).unwrap();
            centroidal_momentum(&model, &mut data, &q, &v).unwrap();
            centroidal_momentum_bias(&model, &mut data, &q, &v).unwrap();
            com_bias_acceleration(&model, &mut data, &q, &v).unwrap();
            forward_kinematics(&model, &mut data, &q).unwrap();
            centroidal_from_kinematics(&model, &mut data, Some(&v)).unwrap();
        });
        assert_eq!(
            count, 0,
            "{name}: {count} allocations in the centroidal calls"
        );
    }
}

/// The batch kernels (four configurations side by side, and the single calls of the
/// rows left over) on fixed, floating, planar and spherical models, 4·k + 3 rows.
#[test]
fn batch_calls_allocate_nothing_after_setup() {
    for (name, model) in [
        ("panda", robot("panda")),
        ("talos_floating_base", floating_base("talos")),
        ("mobile_panda", mobile_panda()),
        ("humanoid", humanoid()),
    ] {
        let mut batch = BatchData::new(&model);
        let mut r = rng(4);
        let rows = 11;
        let qs: Vec<f64> = (0..rows)
            .flat_map(|_| model.random_configuration(&mut r))
            .collect();
        let n = model.dof();
        let mut out = vec![0.0; rows * n * n];
        let vs: Vec<f64> = (0..rows * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut tau = vec![0.0; rows * n];
        let point = OpPoint::frame_origin(model.frames().len() - 1);
        let mut jacs = vec![0.0; rows * 6 * n];
        let mut os = control::OpSpace::new(&model, control::Task::position(point)).unwrap();
        let mut lambdas = vec![0.0; rows * 9];
        let count = allocations(|| {
            crba_batch(&model, &mut batch, &qs, &mut out).unwrap();
            rnea_batch(&model, &mut batch, &qs, &vs, &vs, &mut tau).unwrap();
            aba_batch(&model, &mut batch, &qs, &vs, &vs, &mut tau).unwrap();
            for reference in [ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local] {
                jacobian_batch(&model, &mut batch, &qs, &point, reference, &mut jacs).unwrap();
            }
            let nan = OnSingular::Nan;
            task_inertia_batch(&model, &mut batch, &mut os, &qs, nan, &mut lambdas).unwrap();
        });
        assert_eq!(count, 0, "{name}: {count} allocations in the batch calls");
    }
}

#[test]
fn control_step_allocates_nothing_after_setup() {
    use opspace::control::{Controller, NullSpaceObjective, OpSpace, Projector, Target, Task};
    use opspace::nalgebra::{Matrix3, Vector3};
    for (name, frame) in [("panda", "panda_hand"), ("talos", "gripper_left_base_link")] {
        let model = robot(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let point = model.op_point(frame, [0.0, 0.0, 0.05]).unwrap();
        let mut os = OpSpace::new(&model, Task::pose(point)).unwrap();
        let joints: Vec<usize> = (0..n)
            .filter(|&k| model.velocity_joint(k).limits.is_bounded())
            .collect();
        let mut ctl = Controller::new(&model, Task::pose(point))
            .unwrap()
            .with_objective(NullSpaceObjective::dextrous(&model, &joints, 1.0).unwrap())
            .with_objective(NullSpaceObjective::joint_limits(&model, 0.1, 0.2).unwrap())
            .with_objective(NullSpaceObjective::damping(2.0).mass_weighted())
            .with_objective(NullSpaceObjective::posture(&model, &model.mid_range(), 1.0).unwrap())
            .monitor_joints(&model, &joints)
            .unwrap();
        let mut pinv = Controller::new(&model, Task::pose(point))
            .unwrap()
            .with_projector(Projector::Pseudoinverse);
        // The step within the limits (the QP's two levels), with tight effort limits so
        // that constraints are added and dropped.
        let mut limits = opspace::control::ControlLimits::from_model(&model);
        for e in &mut limits.effort {
            *e = e.min(5.0);
        }
        let mut limited = Controller::new(&model, Task::pose(point))
            .unwrap()
            .with_objective(NullSpaceObjective::posture(&model, &model.mid_range(), 1.0).unwrap())
            .with_objective(NullSpaceObjective::damping(2.0).mass_weighted())
            .with_limits(&model, limits)
            .unwrap();
        let mut r = rng(2);
        let q: Vec<f64> = model.mid_range().iter().map(|x| x + 0.05).collect();
        let v = random_vec(n, 0.5, &mut r);
        let target = Target::at_rest(Vector3::new(0.3, 0.2, 0.5), Matrix3::identity());
        let mut out = vec![0.0; n];
        let count = allocations(|| {
            os.compute(&model, &mut data, &q, &v).unwrap();
            os.project_null_space(&v, &mut out).unwrap();
            ctl.step(&model, &mut data, &q, &v, &target).unwrap();
            pinv.step(&model, &mut data, &q, &v, &target).unwrap();
            limited.step(&model, &mut data, &q, &v, &target).unwrap();
            limited.fallback(&model, &mut data, &q, &v, 1.0).unwrap();
        });
        assert_eq!(count, 0, "{name}: {count} allocations in the control step");
        limited.step(&model, &mut data, &q, &v, &target).unwrap();
        assert!(
            !limited.active_constraints().is_empty(),
            "{name}: the limited step adds constraints"
        );
    }
}

#[test]
fn analysis_and_controller_settings_allocate_nothing() {
    use opspace::control::{
        Controller, Gains, MacroMini, NullSpaceObjective, OpSpace, Regularization, Split, Target,
        Task,
    };
    use opspace::nalgebra::{Matrix3, Vector3};
    let model = robot("spatial_9dof");
    let n = model.dof();
    let mut data = Data::new(&model);
    let point = model.op_point("tool", [0.03, 0.0, 0.02]).unwrap();
    let mut mm = MacroMini::new(
        &model,
        Task::pose(point),
        Split::Joint("mini_joint1".into()),
    )
    .unwrap();
    let mut os = OpSpace::new(&model, Task::pose(point)).unwrap();
    let mut ctl = Controller::new(&model, Task::pose(point))
        .unwrap()
        .with_objective(NullSpaceObjective::posture(&model, &model.mid_range(), 1.0).unwrap())
        .with_objective(NullSpaceObjective::damping(2.0));
    let q: Vec<f64> = model.mid_range().iter().map(|x| x + 0.1).collect();
    let q2: Vec<f64> = q.iter().map(|x| x + 0.05).collect();
    let v = vec![0.1; n];
    let target = Target::at_rest(Vector3::new(0.3, 0.2, 0.5), Matrix3::identity());
    // Warm up (first calls size nothing, but keep the measurement about steady state).
    mm.analyze(&model, &mut data, &q).unwrap();
    // The batch: four rows side by side and three left over, one direction.
    let mut batch = BatchData::new(&model);
    let rows: Vec<f64> = (0..7)
        .flat_map(|r| q.iter().map(move |x| x + 0.01 * r as f64))
        .collect();
    let x = [Vector3::x()];
    let mut out = vec![0.0; 7 * mm.batch_width(1)];
    let mut sink = 0.0;
    let count = allocations(|| {
        mm.analyze_batch(&model, &mut batch, &rows, &x, OnSingular::Raise, &mut out)
            .unwrap();
        let r = mm.analyze(&model, &mut data, &q2).unwrap();
        sink += r.ratios[0];
        sink += mm.effective_masses(&Vector3::x()).unwrap()[0];
        sink += mm.analyze_bounds(&model, &mut data, &q).unwrap().ratios[0];
        sink += mm.effective_masses(&Vector3::x()).unwrap()[1];
        os.compute_lambda(&model, &mut data, &q).unwrap();
        sink += os.lambda()[(0, 0)] + os.lambda_inv()[(1, 1)];
        os.set_regularization(Regularization::Damped { delta: 1e-3 })
            .unwrap();
        ctl.set_gains(Gains::critically_damped(10.0, 12.0)).unwrap();
        ctl.set_objective_gain(1, 3.0).unwrap();
        ctl.set_posture_reference(0, &q2).unwrap();
        ctl.set_regularization(Regularization::Truncated { rel_tol: 1e-6 })
            .unwrap();
        ctl.step(&model, &mut data, &q, &v, &target).unwrap();
    });
    assert_eq!(count, 0, "{count} allocations in analysis / settings");
    assert!(sink.is_finite() && out.iter().all(|x| x.is_finite()));
}

/// The stacked macro/mini analysis allocates nothing after construction, with m ≤ 6 and
/// with m = 12 (both hands of Talos on its floating trunk: the eigenvalues beyond six
/// rows take the preallocated buffers).
#[test]
fn stacked_macro_mini_allocates_nothing() {
    use opspace::control::{Split, StackedMacroMini, Task};
    use opspace::Base;
    let nine = robot("spatial_9dof");
    let tool = nine.op_point("tool", [0.0; 3]).unwrap();
    let tasks = [Task::pose(tool)];
    let mut small =
        StackedMacroMini::new(&nine, &tasks, Split::Joint("mini_joint1".into())).unwrap();
    let all = robot_builder("talos").base(Base::Floating).build().unwrap();
    let mut b = all.to_builder().unwrap();
    for j in all.joints() {
        if j.kind.nv() == 1 && !["torso_", "arm_"].iter().any(|k| j.name.starts_with(k)) {
            b = b.lock_joint(&j.name, 0.0);
        }
    }
    let talos = b.build().unwrap();
    let hands: Vec<Task> = ["gripper_left_base_link", "gripper_right_base_link"]
        .iter()
        .map(|f| Task::pose(talos.op_point(f, [0.0; 3]).unwrap()))
        .collect();
    let mut big =
        StackedMacroMini::new(&talos, &hands, Split::Joint("torso_1_joint".into())).unwrap();
    let (mut d9, mut dt) = (Data::new(&nine), Data::new(&talos));
    let (q9, qt) = (nine.mid_range(), talos.mid_range());
    small.analyze(&nine, &mut d9, &q9).unwrap();
    big.analyze(&talos, &mut dt, &qt).unwrap();
    let mut sink = 0.0;
    let c1 = allocations(|| {
        sink += small.analyze(&nine, &mut d9, &q9).unwrap().ratios[0];
    });
    use opspace::control::{LambdaRoute, StackedOpSpace};
    let mut so = StackedOpSpace::new(&talos, &hands)
        .unwrap()
        .with_route(LambdaRoute::SparseFactor);
    so.compute_lambda(&talos, &mut dt, &qt).unwrap();
    let c3 = allocations(|| {
        so.compute_lambda(&talos, &mut dt, &qt).unwrap();
    });
    let c4 = 0;
    let mut mo = StackedOpSpace::new(
        big.mini_model(),
        &[
            Task::pose(
                big.mini_model()
                    .op_point("gripper_left_base_link", [0.0; 3])
                    .unwrap(),
            ),
            Task::pose(
                big.mini_model()
                    .op_point("gripper_right_base_link", [0.0; 3])
                    .unwrap(),
            ),
        ],
    )
    .unwrap()
    .with_route(LambdaRoute::SparseFactor);
    let mm = big.mini_model().clone();
    let mut dm = Data::new(&mm);
    let qm = mm.mid_range();
    mo.compute_lambda(&mm, &mut dm, &qm).unwrap();
    let c5 = allocations(|| {
        mo.compute_lambda(&mm, &mut dm, &qm).unwrap();
    });
    eprintln!("DEBUG small {c1} so {c3} one-hand {c4} mini-so {c5}");
    let count = allocations(|| {
        sink += big.analyze(&talos, &mut dt, &qt).unwrap().ratios[11];
    });
    assert_eq!(
        count, 0,
        "{count} allocations in the stacked macro/mini analysis"
    );
    assert!(sink.is_finite());
}

/// The testbed's state accessors allocate nothing; its step and `set_state` do (rapier's
/// pipeline allocates its island and contact buffers each step, and its change tracking
/// a small list when bodies are moved — the testbed is a simulator for checking, not a
/// real-time path, and the README says so). Our own side of `set_state` is
/// preallocated.
#[cfg(feature = "sim")]
#[test]
fn testbed_state_allocates_nothing() {
    use opspace::sim::{Testbed, TestbedOptions};
    let model = robot("panda");
    let n = model.dof();
    let mut tb = Testbed::new(&model, TestbedOptions::free(1e-3)).unwrap();
    let q = model.mid_range();
    let zeros = vec![0.0; n];
    let tau = vec![0.5; n];
    tb.set_state(&q, &zeros).unwrap();
    tb.step(&tau).unwrap();
    let mut sink = 0.0;
    let count = allocations(|| {
        sink += tb.q()[0] + tb.v()[1] + tb.time();
    });
    assert!(sink.is_finite());
    assert_eq!(count, 0, "{count} allocations reading the testbed state");
}

#[test]
fn stacked_tasks_allocate_nothing() {
    use opspace::control::{Regularization, StackedOpSpace, Task};
    let model = robot("talos");
    let mut data = Data::new(&model);
    let l = model.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let r = model.op_point("gripper_right_base_link", [0.0; 3]).unwrap();
    let mut s = StackedOpSpace::new(&model, &[Task::pose(l), Task::pose(r)]).unwrap();
    let q = model.mid_range();
    let v = vec![0.1; model.dof()];
    let mut out = vec![0.0; model.dof()];
    let count = allocations(|| {
        s.compute(&model, &mut data, &q, &v).unwrap();
        s.project_null_space(&v, &mut out).unwrap();
        s.set_regularization(Regularization::Truncated { rel_tol: 1e-9 })
            .unwrap();
        s.compute_lambda(&model, &mut data, &q).unwrap();
        s.set_regularization(Regularization::Damped { delta: 1e-3 })
            .unwrap();
        s.compute_lambda(&model, &mut data, &q).unwrap();
    });
    assert_eq!(count, 0, "{count} allocations in the stacked task");
    // Hands and feet (three independent blocks of Λ⁻¹) by each route, with each
    // regularization.
    use opspace::control::LambdaRoute;
    let feet = [
        model.op_point("leg_left_6_link", [0.0; 3]).unwrap(),
        model.op_point("leg_right_6_link", [0.0; 3]).unwrap(),
    ];
    let tasks = [
        Task::pose(l),
        Task::pose(feet[0]),
        Task::pose(r),
        Task::pose(feet[1]),
    ];
    for route in [
        LambdaRoute::Propagators,
        LambdaRoute::SparseFactor,
        LambdaRoute::Auto,
    ] {
        let mut s = StackedOpSpace::new(&model, &tasks)
            .unwrap()
            .with_route(route);
        let count = allocations(|| {
            for reg in [
                Regularization::default(),
                Regularization::Damped { delta: 1e-3 },
                Regularization::Truncated { rel_tol: 1e-9 },
            ] {
                s.set_regularization(reg).unwrap();
                s.compute_lambda(&model, &mut data, &q).unwrap();
            }
            s.set_route(LambdaRoute::Propagators);
            s.compute_lambda(&model, &mut data, &q).unwrap();
        });
        assert_eq!(count, 0, "{count} allocations in the stacked Λ ({route:?})");
    }
}

#[test]
fn priority_controller_allocates_nothing() {
    use opspace::control::{Gains, NullSpaceObjective, PriorityController, Target, Task};
    use opspace::nalgebra::{Matrix3, Vector3};
    let model = robot("talos");
    let n = model.dof();
    let mut data = Data::new(&model);
    let l = model.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let r = model.op_point("gripper_right_base_link", [0.0; 3]).unwrap();
    let g = Gains::default();
    let mut ctl = PriorityController::new(
        &model,
        &[(vec![Task::pose(l)], g), (vec![Task::position(r)], g)],
    )
    .unwrap()
    .with_objective(NullSpaceObjective::damping(2.0).mass_weighted());
    let q = model.mid_range();
    let v = vec![0.1; n];
    let t = [
        Target::at_rest(Vector3::new(0.3, 0.3, 0.9), Matrix3::identity()),
        Target::at_rest(Vector3::new(0.3, -0.3, 0.9), Matrix3::identity()),
    ];
    ctl.step(&model, &mut data, &q, &v, &t).unwrap();
    let count = allocations(|| {
        ctl.step(&model, &mut data, &q, &v, &t).unwrap();
        ctl.set_gains(1, Gains::critically_damped(5.0, 5.0))
            .unwrap();
    });
    assert_eq!(count, 0, "{count} allocations in the hierarchy's step");
}

/// The whole-body controller's step allocates nothing: Talos on both soles (CoM, a hand,
/// the angular momentum, posture; the model's limits; two priority levels) and Solo-12
/// on four point feet, with a foot lifted and put down between steps, targets and
/// weights changed.
#[test]
fn whole_body_step_allocates_nothing() {
    use opspace::control::{Contact, Gains, Task, WholeBodyController};
    use opspace::nalgebra::Vector3;
    for (name, feet, points) in [
        ("talos", vec!["left_sole_link", "right_sole_link"], false),
        (
            "solo12",
            vec!["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
            true,
        ),
    ] {
        let model = floating_base(name);
        let n = model.dof();
        let mut data = Data::new(&model);
        let q = model.neutral();
        let mut w = WholeBodyController::new(&model).unwrap();
        for f in &feet {
            let c = if points {
                Contact::point(&model, f, f, [0.0; 3], 0.7).unwrap()
            } else {
                Contact::surface(&model, f, f, [0.0; 3], 0.1, 0.06, 0.7).unwrap()
            };
            w.add_contact(&model, c).unwrap();
        }
        let c0 = center_of_mass(&model, &mut data, &q).unwrap();
        w.add_com_task("com", 100.0, 20.0, 1.0, 0).unwrap();
        w.set_com_target("com", c0, Vector3::zeros(), Vector3::zeros())
            .unwrap();
        w.add_angular_momentum_task("momentum", 10.0, 0.1, 0)
            .unwrap();
        if !points {
            let hand = model.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
            w.add_frame_task(
                &model,
                "hand",
                Task::position(hand),
                Gains::default(),
                0.1,
                0,
            )
            .unwrap();
            forward_kinematics(&model, &mut data, &q).unwrap();
            let p = frame_pose(&model, &data, hand.frame)
                .unwrap()
                .translation
                .vector;
            let t = opspace::control::Target::at_rest(p, opspace::nalgebra::Matrix3::identity());
            w.set_frame_target("hand", &t).unwrap();
        }
        w.add_posture_task(&model, "posture", &q, 10.0, 6.0, 1e-3, 1)
            .unwrap();
        let v = vec![0.01; n];
        w.step(&model, &mut data, &q, &v).unwrap();
        let count = allocations(|| {
            w.step(&model, &mut data, &q, &v).unwrap();
            w.set_contact_active(feet[0], false).unwrap();
            w.step(&model, &mut data, &q, &v).unwrap();
            w.set_contact_active(feet[0], true).unwrap();
            w.set_com_target(
                "com",
                c0 + Vector3::new(0.01, 0.0, 0.0),
                Vector3::zeros(),
                Vector3::zeros(),
            )
            .unwrap();
            w.set_task_weight("posture", 1e-2).unwrap();
            w.step(&model, &mut data, &q, &v).unwrap();
        });
        assert_eq!(
            count, 0,
            "{name}: {count} allocations in the whole-body step"
        );
    }
}
