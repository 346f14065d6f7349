//! Criterion benchmarks of the testbed and of the whole-body controller: one testbed
//! period on the nine-DoF macro/mini system (one control step plus one rapier step
//! under its torques), and one whole-body control step of the standing scenarios'
//! controllers (Talos on two surface contacts with the CoM, both hands, the angular
//! momentum and the posture within the limits; Solo-12 on four point contacts) at
//! standing states with random joint velocities.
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

fn bench_standing(c: &mut Criterion) {
    use opspace::rand::{Rng, SeedableRng};
    use opspace::sim::scenarios::standing;
    for (name, options) in [
        ("talos", standing::Options::talos()),
        ("solo12", standing::Options::solo()),
    ] {
        let builder = ModelBuilder::from_urdf_file(
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join(format!("robots/{name}.urdf")),
        )
        .unwrap();
        let model = if name == "talos" {
            standing::talos_model(builder).unwrap()
        } else {
            builder.base(Base::Floating).build().unwrap()
        };
        let (mut wbc, q0) = standing::controller(&model, &options).unwrap();
        let mut data = Data::new(&model);
        let mut rng = opspace::rand::rngs::SmallRng::seed_from_u64(7);
        let vs: Vec<Vec<f64>> = (0..common::STATES)
            .map(|_| {
                (0..model.dof())
                    .map(|_| rng.random_range(-0.1..0.1))
                    .collect()
            })
            .collect();
        let mut g = c.benchmark_group(format!("standing_{name}"));
        g.warm_up_time(Duration::from_millis(700))
            .measurement_time(Duration::from_secs(2));
        let mut i = 0;
        g.bench_function("whole_body_step", |b| {
            b.iter(|| {
                i = (i + 1) % common::STATES;
                wbc.step(&model, &mut data, black_box(&q0), &vs[i]).unwrap();
            })
        });
        g.finish();
    }
}

criterion_group!(sim, bench, bench_standing);
criterion_main!(sim);
