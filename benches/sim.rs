//! Criterion benchmark of one testbed period on the nine-DoF macro/mini system: one
//! control step (opspace) plus one rapier step under its torques.
//!
//! `cargo bench --bench sim`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use opspace::control::{Controller, Gains, NullSpaceObjective, Target, Task};
use opspace::sim::{Testbed, TestbedOptions};
use opspace::*;

mod common;
use common::load;

fn bench(c: &mut Criterion) {
    let model = load("spatial_9dof");
    let n = model.dof();
    let tool = model.op_point("tool", [0.0; 3]).unwrap();
    let mini: Vec<usize> = (3..n).collect();
    let mut ctl = Controller::new(&model, Task::pose(tool))
        .unwrap()
        .with_gains(Gains::critically_damped(15.0, 15.0))
        .with_objective(NullSpaceObjective::dextrous(&model, &mini, 100.0).unwrap())
        .with_objective(NullSpaceObjective::damping(10.0).mass_weighted());
    let mut data = Data::new(&model);
    let q0 = model.mid_range();
    forward_kinematics(&model, &mut data, &q0).unwrap();
    let (r0, p0) = op_point_position(&model, &data, &tool).unwrap();
    let target = Target::at_rest(p0, r0);
    let mut tb = Testbed::new(&model, TestbedOptions::with_limits(1e-3)).unwrap();
    tb.set_state(&q0, &vec![0.0; n]).unwrap();
    let mut g = c.benchmark_group("spatial_9dof");
    g.warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2));
    g.bench_function("rapier_step_plus_control_step", |b| {
        b.iter(|| {
            let (q, v) = (tb.q().to_vec(), tb.v().to_vec());
            let tau = ctl.step(&model, &mut data, &q, &v, &target).unwrap();
            tb.step(black_box(tau.as_slice())).unwrap();
        })
    });
    g.bench_function("rapier_step", |b| {
        let tau = vec![0.0; n];
        b.iter(|| tb.step(black_box(&tau)).unwrap())
    });
    g.finish();
}

criterion_group!(sim, bench);
criterion_main!(sim);
