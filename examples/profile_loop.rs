//! Runs one algorithm in a tight loop, for profilers (`perf record`, callgrind):
//! `cargo run --release --example profile_loop -- ALGORITHM [ROBOT]`, ROBOT a file of
//! `robots/` without `.urdf` (`panda` by default; `NAME_ff` puts it on a free-flyer) and
//! ALGORITHM one of `fk`, `jacobian`, `crba`, `crba_factor`, `rnea`, `aba`, `nle`,
//! `opspace`, `lambda`, `lambda_damped`, `lambda_jbar`, `no_nt`, `stack` (Λ of Talos's
//! hands and feet, by the route in `PROFILE_ROUTE`), `limits` (the controller's step
//! within the limits, on `panda` or `spatial_9dof`), or a batch of 64 rows a call, the
//! time printed per row: `crba_batch`, `rnea_batch`, `aba_batch`, `jacobian_batch`,
//! `task_inertia_batch` (against `lambda_damped`). `ITERS` sets the number of calls
//! (2,000,000 by default: about a second for a single call, a minute for a batch).
use opspace::nalgebra::DMatrix;
use opspace::*;
fn main() {
    let which = std::env::args().nth(1).unwrap_or("fk".into());
    let robot = std::env::args().nth(2).unwrap_or("panda".into());
    // `NAME_ff`: robot NAME on a free-flyer.
    let (file, floating) = match robot.strip_suffix("_ff") {
        Some(file) => (file.to_string(), true),
        None => (robot.clone(), false),
    };
    let path = format!("{}/robots/{file}.urdf", env!("CARGO_MANIFEST_DIR"));
    let mut builder = ModelBuilder::from_urdf_file(path).unwrap();
    if file == "panda" {
        builder = builder
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    if floating {
        builder = builder.base(Base::Floating);
    }
    let model = builder.build().unwrap();
    let frame = match file.as_str() {
        "panda" => "panda_hand",
        "solo12" => "FL_FOOT",
        "anymal" => "LF_FOOT",
        "go2" => "FL_foot",
        "ur5" => "tool0",
        "spatial_9dof" | "mobile_panda" => "tool",
        _ => "gripper_left_base_link",
    };
    let point = model.op_point(frame, [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let n = model.dof();
    // Mid-range, moved by 0.1 rad where every joint has one coordinate (a quaternion or
    // a (cos θ, sin θ) pair stays unit); velocities and accelerations 0.1.
    let mut q: Vec<f64> = model.mid_range();
    if model.nq() == n {
        q.iter_mut().for_each(|x| *x += 0.1);
    }
    let v0 = vec![0.1; n];
    let mut j = DMatrix::zeros(6, n);
    let mut os =
        opspace::control::OpSpace::new(&model, opspace::control::Task::pose(point)).unwrap();
    // Λ damped by δ = 1e-6, as the control benchmarks' `task_inertia(_batch)`.
    let mut damped = os
        .clone()
        .with_regularization(opspace::control::Regularization::Damped { delta: 1e-6 });
    // Λ of Talos's hands and feet (m = 24) by the route in PROFILE_ROUTE (sparse or
    // propagators; Auto otherwise).
    let mut stack = (robot == "talos").then(|| {
        let frames = [
            "gripper_left_base_link",
            "gripper_right_base_link",
            "leg_left_6_link",
            "leg_right_6_link",
        ];
        let tasks: Vec<_> = frames
            .iter()
            .map(|f| opspace::control::Task::pose(model.op_point(f, [0.0; 3]).unwrap()))
            .collect();
        let route = match std::env::var("PROFILE_ROUTE").as_deref() {
            Ok("sparse") => opspace::control::LambdaRoute::SparseFactor,
            Ok("propagators") => opspace::control::LambdaRoute::Propagators,
            _ => opspace::control::LambdaRoute::Auto,
        };
        opspace::control::StackedOpSpace::new(&model, &tasks)
            .unwrap()
            .with_route(route)
    });
    // The controller's step within the model's limits (pose task, posture, damping).
    let mut limited =
        opspace::control::Controller::new(&model, opspace::control::Task::pose(point))
            .unwrap()
            .with_objective(
                opspace::control::NullSpaceObjective::posture(&model, &model.mid_range(), 5.0)
                    .unwrap(),
            )
            .with_objective(opspace::control::NullSpaceObjective::damping(2.0).mass_weighted())
            .with_limits(&model, opspace::control::ControlLimits::from_model(&model))
            .unwrap();
    forward_kinematics(&model, &mut data, &q).unwrap();
    let (r0, p0) = op_point_position(&model, &data, &point).unwrap();
    let target =
        opspace::control::Target::at_rest(p0 + opspace::nalgebra::Vector3::new(0.2, 0.1, 0.0), r0);
    // The batches' 64 rows: random configurations.
    const ROWS: usize = 64;
    let mut rng = <opspace::rand::rngs::SmallRng as opspace::rand::SeedableRng>::seed_from_u64(7);
    let qs: Vec<f64> = (0..ROWS)
        .flat_map(|_| model.random_configuration(&mut rng))
        .collect();
    let (vs, mut rows_out) = (vec![0.1; ROWS * n], vec![0.0; ROWS * n * n.max(6)]);
    let mut batch = BatchData::new(&model);
    let per_row = if which.ends_with("_batch") { ROWS } else { 1 };
    let iters: usize = std::env::var("ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_000_000);
    let t = std::time::Instant::now();
    let nq = q.len();
    for i in 0..iters {
        // Each coordinate moved by +1e-7, then back on its next turn: no drift (a
        // quaternion stays within its norm's tolerance).
        q[i % nq] += if (i / nq).is_multiple_of(2) {
            1e-7
        } else {
            -1e-7
        };
        match which.as_str() {
            "fk" => forward_kinematics(&model, &mut data, &q).unwrap(),
            "jacobian" => frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap(),
            "crba" => drop(crba(&model, &mut data, &q).unwrap()),
            "opspace" => os.compute(&model, &mut data, &q, &v0).unwrap(),
            "lambda" => os.compute_lambda(&model, &mut data, &q).unwrap(),
            "lambda_damped" => damped.compute_lambda(&model, &mut data, &q).unwrap(),
            "task_inertia_batch" => task_inertia_batch(
                &model,
                &mut batch,
                &mut damped,
                &qs,
                OnSingular::Raise,
                &mut rows_out[..ROWS * 36],
            )
            .unwrap(),
            "lambda_jbar" => os.compute_lambda_jbar(&model, &mut data, &q).unwrap(),
            "no_nt" => os
                .compute_without_null_space(&model, &mut data, &q, &v0)
                .unwrap(),
            "crba_factor" => {
                crba(&model, &mut data, &q).unwrap();
                factorize(&model, &mut data).unwrap();
            }
            "stack" => stack
                .as_mut()
                .expect("the stack is Talos's")
                .compute_lambda(&model, &mut data, &q)
                .unwrap(),
            "nle" => drop(nonlinear_effects(&model, &mut data, &q, &v0).unwrap()),
            "rnea" => drop(rnea(&model, &mut data, &q, &v0, &v0).unwrap()),
            "limits" => drop(limited.step(&model, &mut data, &q, &v0, &target).unwrap()),
            "crba_batch" => crba_batch(&model, &mut batch, &qs, &mut rows_out).unwrap(),
            "rnea_batch" => {
                rnea_batch(&model, &mut batch, &qs, &vs, &vs, &mut rows_out[..ROWS * n]).unwrap()
            }
            "aba_batch" => {
                aba_batch(&model, &mut batch, &qs, &vs, &vs, &mut rows_out[..ROWS * n]).unwrap()
            }
            "jacobian_batch" => jacobian_batch(
                &model,
                &mut batch,
                &qs,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut rows_out[..ROWS * 6 * n],
            )
            .unwrap(),
            "aba" => drop(aba(&model, &mut data, &q, &v0, &v0).unwrap()),
            other => {
                eprintln!("unknown algorithm '{other}'; the header of examples/profile_loop.rs lists them");
                std::process::exit(2);
            }
        }
    }
    println!(
        "{which} on {robot}: {:?} per {}",
        t.elapsed() / (iters * per_row) as u32,
        if per_row > 1 { "row" } else { "call" }
    );
}
