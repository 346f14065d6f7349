//! Criterion benchmarks of the operational-space layer: the full set of quantities
//! (`A, J, Λ, J̄, Nᵀ, b, g, J̇q̇, μ, p`), one whole control step with dextrous
//! coordination, and the macro/mini analysis at one configuration.
//!
//! `cargo bench --bench control`; `tools/bench_compare.py` prints them beside
//! Pinocchio's building blocks.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use opspace::control::{Controller, MacroMini, NullSpaceObjective, OpSpace, Split, Target, Task};
use opspace::nalgebra::{Matrix3, Vector3};
use opspace::*;

mod common;
use common::{end_frame, load, STATES};

/// Random states within the limits, kept away from them so that no draw is singular.
fn states(model: &Model, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    common::states(model, seed, 0.2)
        .into_iter()
        .map(|(q, v, _)| (q, v))
        .unzip()
}

fn bench_robot(c: &mut Criterion, name: &str) {
    let model = load(name);
    let n = model.dof();
    let mut data = Data::new(&model);
    let (qs, vs) = states(&model, 3);
    let point = model.op_point(end_frame(name), [0.0; 3]).unwrap();
    let mut os = OpSpace::new(&model, Task::pose(point))
        .unwrap()
        .with_regularization(control::Regularization::Damped { delta: 1e-6 });
    let target = Target::at_rest(Vector3::new(0.4, 0.1, 0.6), Matrix3::identity());
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2));
    let mut i = 0usize;
    let mut next = move || {
        i = (i + 1) % STATES;
        i
    };
    g.bench_function("opspace_set", |b| {
        b.iter(|| {
            let k = next();
            os.compute(&model, &mut data, black_box(&qs[k]), &vs[k])
                .unwrap();
        })
    });
    // Λ alone, one call and then the batch of all the states timed per row: what four
    // configurations side by side save.
    g.bench_function("task_inertia", |b| {
        b.iter(|| {
            let k = next();
            os.compute_lambda(&model, &mut data, black_box(&qs[k]))
                .unwrap();
        })
    });
    let flat: Vec<f64> = qs.iter().flatten().copied().collect();
    let mut batch = BatchData::new(&model);
    let mut lambdas = vec![0.0; STATES * 36];
    g.throughput(criterion::Throughput::Elements(STATES as u64));
    g.bench_function("task_inertia_batch", |b| {
        b.iter(|| {
            task_inertia_batch(
                &model,
                &mut batch,
                &mut os,
                black_box(&flat),
                OnSingular::Raise,
                &mut lambdas,
            )
            .unwrap();
            black_box(&lambdas);
        })
    });
    g.throughput(criterion::Throughput::Elements(1));
    if model.nq() != model.nv() {
        // Floating and planar bases: the operational-space set only (their controller
        // runs with contacts, `control::WholeBody`, in `benches/sim.rs`).
        g.finish();
        return;
    }
    let joints: Vec<usize> = (0..n)
        .filter(|&k| model.velocity_joint(k).limits.is_bounded())
        .collect();
    let mut ctl = Controller::new(&model, Task::pose(point))
        .unwrap()
        .with_regularization(control::Regularization::Damped { delta: 1e-6 })
        .with_objective(NullSpaceObjective::dextrous(&model, &joints, 1.0).unwrap())
        .with_objective(NullSpaceObjective::damping(2.0).mass_weighted());
    g.bench_function("control_step", |b| {
        b.iter(|| {
            let k = next();
            black_box(
                ctl.step(&model, &mut data, black_box(&qs[k]), &vs[k], &target)
                    .unwrap(),
            );
        })
    });
    if name != "talos" {
        // Pose task + posture within the model's effort, velocity and position limits;
        // the name gives the mean count of limits active over these states.
        for (label, cap) in [("", f64::INFINITY)] {
            let mut limits = control::ControlLimits::from_model(&model);
            for e in &mut limits.effort {
                *e = e.min(cap);
            }
            let mut qp = Controller::new(&model, Task::pose(point))
                .unwrap()
                .with_objective(
                    NullSpaceObjective::posture(&model, &model.mid_range(), 5.0).unwrap(),
                )
                .with_objective(NullSpaceObjective::damping(2.0).mass_weighted())
                .with_limits(&model, limits)
                .unwrap();
            let (rot, pos) = {
                qp.step(&model, &mut data, &qs[0], &vs[0], &target).unwrap();
                let (r, p) = qp.opspace().pose(0);
                (*r, *p)
            };
            let near = Target::at_rest(pos + Vector3::new(0.05, 0.0, 0.0), rot);
            let mut active = 0;
            for k in 0..STATES {
                qp.step(&model, &mut data, &qs[k], &vs[k], &near).unwrap();
                active += qp.active_constraints().len();
            }
            let mean = (active as f64 / STATES as f64).round() as usize;
            g.bench_function(format!("control_step_limits{label}_{mean}active"), |b| {
                b.iter(|| {
                    let k = next();
                    black_box(
                        qp.step(&model, &mut data, black_box(&qs[k]), &vs[k], &near)
                            .unwrap(),
                    );
                })
            });
        }
    }
    if name == "spatial_9dof" {
        let mut data = Data::new(&model);
        let mut mm = MacroMini::new(
            &model,
            Task::pose(point),
            Split::Joint("mini_joint1".into()),
        )
        .unwrap();
        g.bench_function("macro_mini_analysis", |b| {
            b.iter(|| {
                let k = next();
                black_box(mm.analyze(&model, &mut data, black_box(&qs[k])).unwrap());
            })
        });
        // What a batch row computes: Theorem 1 without the n×n matrices.
        g.bench_function("macro_mini_bounds", |b| {
            b.iter(|| {
                let k = next();
                black_box(
                    mm.analyze_bounds(&model, &mut data, black_box(&qs[k]))
                        .unwrap(),
                );
            })
        });
        // The same with the effective masses along one direction, every state of the
        // set in one batch (four side by side), per row.
        let x = [Vector3::x()];
        let u = x[0];
        g.bench_function("macro_mini_bounds_masses", |b| {
            b.iter(|| {
                let k = next();
                black_box(
                    mm.analyze_bounds(&model, &mut data, black_box(&qs[k]))
                        .unwrap(),
                );
                black_box(mm.effective_masses(&u).unwrap());
            })
        });
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let mut batch = BatchData::new(&model);
        let mut rows = vec![0.0; STATES * mm.batch_width(1)];
        g.throughput(criterion::Throughput::Elements(STATES as u64));
        g.bench_function("macro_mini_bounds_masses_batch", |b| {
            b.iter(|| {
                mm.analyze_batch(
                    &model,
                    &mut batch,
                    black_box(&flat),
                    &x,
                    OnSingular::Raise,
                    &mut rows,
                )
                .unwrap();
                black_box(&rows);
            })
        });
        g.throughput(criterion::Throughput::Elements(1));
    }
    g.finish();
}

/// The frames of Talos's stacked tasks: both hands (m = 12), hands and feet (m = 24).
pub const STACKS: [(&str, &[&str]); 2] = [
    (
        "hands",
        &["gripper_left_base_link", "gripper_right_base_link"],
    ),
    (
        "limbs",
        &[
            "gripper_left_base_link",
            "gripper_right_base_link",
            "leg_left_6_link",
            "leg_right_6_link",
        ],
    ),
];

/// `Λ` of a stack of pose tasks on Talos by each route (`lambda_<stack>_<route>`) and by
/// the one `Auto` takes (`lambda_<stack>`).
fn bench_stacks(c: &mut Criterion) {
    use control::{LambdaRoute, StackedOpSpace};
    let model = load("talos");
    let mut data = Data::new(&model);
    let (qs, _) = states(&model, 5);
    let mut g = c.benchmark_group("talos");
    g.warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2));
    for (stack, frames) in STACKS {
        let tasks: Vec<Task> = frames
            .iter()
            .map(|f| Task::pose(model.op_point(f, [0.0; 3]).unwrap()))
            .collect();
        for (label, route) in [
            ("", LambdaRoute::Auto),
            ("_sparse", LambdaRoute::SparseFactor),
            ("_propagators", LambdaRoute::Propagators),
        ] {
            let mut s = StackedOpSpace::new(&model, &tasks)
                .unwrap()
                .with_route(route);
            let mut i = 0usize;
            g.bench_function(format!("lambda_{stack}{label}"), |b| {
                b.iter(|| {
                    i = (i + 1) % STATES;
                    s.compute_lambda(&model, &mut data, black_box(&qs[i]))
                        .unwrap();
                    black_box(s.lambda()[(0, 0)]);
                })
            });
        }
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    for name in [
        "panda",
        "spatial_9dof",
        "talos",
        "talos_ff",
        "solo12_ff",
        "anymal_ff",
        "go2_ff",
        "mobile_panda",
    ] {
        bench_robot(c, name);
    }
    bench_stacks(c);
}

criterion_group!(control, benches);
criterion_main!(control);
