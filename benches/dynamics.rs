//! Criterion benchmarks of the core algorithms on pre-generated random states, for the
//! Panda (7 DoF, fingers locked), the UR5 (6) and the Talos humanoid tree (44), and the
//! floating and planar bases: Talos (50) and Solo-12 (18) on a free-flyer, the mobile
//! Panda (12) on its planar base.
//!
//! `cargo bench --bench dynamics`; `tools/bench_compare.py` runs the same set with
//! Pinocchio and prints both medians side by side.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use opspace::nalgebra::DMatrix;
use opspace::*;

mod common;
use common::{end_frame, load, STATES};

struct States {
    q: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
}

fn states(model: &Model, seed: u64) -> States {
    let mut s = States {
        q: vec![],
        v: vec![],
        a: vec![],
    };
    for (q, v, a) in common::states(model, seed, 0.0) {
        s.q.push(q);
        s.v.push(v);
        s.a.push(a);
    }
    s
}

fn bench_robot(c: &mut Criterion, name: &str) {
    let model = load(name);
    let mut data = Data::new(&model);
    let s = states(&model, 7);
    let point = model.op_point(end_frame(name), [0.0; 3]).unwrap();
    let mut jac = DMatrix::zeros(6, model.dof());
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(700))
        .measurement_time(Duration::from_secs(2));
    let mut i = 0usize;
    let mut next = move || {
        i = (i + 1) % STATES;
        i
    };
    g.bench_function("fk", |b| {
        b.iter(|| {
            let k = next();
            forward_kinematics(&model, &mut data, black_box(&s.q[k])).unwrap();
        })
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            let k = next();
            frame_jacobian(
                &model,
                &mut data,
                black_box(&s.q[k]),
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut jac,
            )
            .unwrap();
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            let k = next();
            black_box(crba(&model, &mut data, black_box(&s.q[k])).unwrap());
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let k = next();
            black_box(rnea(&model, &mut data, &s.q[k], &s.v[k], &s.a[k]).unwrap());
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            let k = next();
            black_box(aba(&model, &mut data, &s.q[k], &s.v[k], &s.a[k]).unwrap());
        })
    });
    // The batch of all the states at once, timed per row: against `crba` above, what
    // four configurations side by side save.
    let flat: Vec<f64> = s.q.iter().flatten().copied().collect();
    let n = model.dof();
    let mut batch = BatchData::new(&model);
    let mut out = vec![0.0; STATES * n * n];
    g.throughput(criterion::Throughput::Elements(STATES as u64));
    g.bench_function("crba_batch", |b| {
        b.iter(|| {
            crba_batch(&model, &mut batch, black_box(&flat), &mut out).unwrap();
            black_box(&out);
        })
    });
    let (vflat, aflat): (Vec<f64>, Vec<f64>) = (
        s.v.iter().flatten().copied().collect(),
        s.a.iter().flatten().copied().collect(),
    );
    let mut jacs = vec![0.0; STATES * 6 * n];
    g.bench_function("jacobian_batch", |b| {
        b.iter(|| {
            jacobian_batch(
                &model,
                &mut batch,
                black_box(&flat),
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut jacs,
            )
            .unwrap();
            black_box(&jacs);
        })
    });
    let mut tau = vec![0.0; STATES * n];
    // RNEA with the states' accelerations, ABA with them read as torques.
    type Kernel = fn(&Model, &mut BatchData, &[f64], &[f64], &[f64], &mut [f64]) -> Result<()>;
    for (label, kernel) in [
        ("rnea_batch", rnea_batch as Kernel),
        ("aba_batch", aba_batch as Kernel),
    ] {
        g.bench_function(label, |b| {
            b.iter(|| {
                kernel(
                    &model,
                    &mut batch,
                    black_box(&flat),
                    &vflat,
                    &aflat,
                    &mut tau,
                )
                .unwrap();
                black_box(&tau);
            })
        });
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    for name in [
        "panda",
        "ur5",
        "talos",
        "talos_ff",
        "solo12_ff",
        "anymal_ff",
        "go2_ff",
        "mobile_panda",
    ] {
        bench_robot(c, name);
    }
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
