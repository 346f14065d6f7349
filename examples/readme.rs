//! Every Rust block of the documentation — README.md, then the pages of docs/ — verbatim
//! and in order, as one program: each block below starts at a `// ---- from PAGE` marker
//! naming the page it is copied to; `tests/readme.rs` compares the blocks with the pages'
//! Rust code blocks, and the test command runs this example, so what the pages show
//! compiles and runs. After an edit here, `python3 tools/readme_rust_blocks.py` copies
//! the blocks into the pages. `cargo run --release --features sim --example readme`.
#![allow(unused_variables, clippy::no_effect)]

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ---- from README.md
    use opspace::nalgebra::DMatrix;
    use opspace::*;

    let model = ModelBuilder::from_urdf_file("robots/panda.urdf")?
        .lock_joint("panda_finger_joint1", 0.0) // the arm alone
        .lock_joint("panda_finger_joint2", 0.0)
        .build()?;
    let mut data = Data::new(&model); // every buffer, allocated once
    let q = model.mid_range();
    let v = vec![0.1; model.dof()];

    let a = crba(&model, &mut data, &q)?.clone(); // A(q), n×n, both triangles
    let hand = model.op_point("panda_hand", [0.0, 0.0, 0.1])?; // frame + offset in its axes
    let mut j = DMatrix::zeros(6, model.dof());
    frame_jacobian(
        &model,
        &mut data,
        &q,
        &hand,
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    )?;
    let jdot_qdot = frame_bias_acceleration(&model, &mut data, &q, &v, &hand)?; // [p̈; ω̇] at q̈ = 0
    let g = gravity_forces(&model, &mut data, &q)?.clone();
    let b = bias_forces(&model, &mut data, &q, &v)?.clone(); // Coriolis + centrifugal
    let qdd = aba(&model, &mut data, &q, &v, g.as_slice())?; // forward dynamics
    crba(&model, &mut data, &q)?;
    factorize(&model, &mut data)?; // A = LᵀL, tree-sparse, reused for A⁻¹x
    let mut x = vec![1.0; model.dof()];
    solve_in_place(&model, &data, &mut x)?; // x ← A⁻¹ x

    // ---- from docs/operational-space.md
    use opspace::control::*;

    let model = Model::from_urdf_file("robots/spatial_9dof.urdf")?; // the 9-DoF macro/mini system
    let mut data = Data::new(&model);
    let (q, v) = (model.mid_range(), vec![0.0; model.dof()]);
    let tool = model.op_point("tool", [0.0; 3])?;
    let mut os = OpSpace::new(&model, Task::pose(tool))?; // or Task::position, Task::rows
    os.compute(&model, &mut data, &q, &v)?; // A, J, Λ, J̄, Nᵀ, b, g, J̇q̇, μ, p
    let lambda = os.lambda(); // m×m view (no allocation)
    let moving = os.effective_mass_moving_along(&[1.0, 0., 0., 0., 0., 0.])?; // uᵀΛu (Figure 1)
    let pushed = os.effective_mass_pushed_along(&[1.0, 0., 0., 0., 0., 0.])?; // 1/(uᵀΛ⁻¹u)
    let ellipsoid = os.inertia_ellipsoid(InertiaBlock::Translational)?; // values, axes
    let cond = os.condition_number();

    // ---- from docs/operational-space.md
    // With `use opspace::*;` and `use opspace::control::*;` as above:
    let arm = Model::from_urdf_file("robots/ur5.urdf")?;
    let flange = arm.op_point("tool0", [0.0; 3])?;
    let mut arm_task = OpSpace::new(&arm, Task::pose(flange))?
        .with_regularization(Regularization::Damped { delta: 1e-3 }); // checked by the call
    let mut arm_batch = BatchData::new(&arm); // once per model (and per thread)
    let samples = 8;
    let arm_qs: Vec<f64> = (0..samples * arm.nq())
        .map(|i| (i as f64 * 0.7).sin())
        .collect();
    let dim = arm_task.dim(); // m = 6
    let mut lambdas = vec![0.0; samples * dim * dim]; // row r: Λ of row r, row-major
    task_inertia_batch(
        &arm,
        &mut arm_batch,
        &mut arm_task,
        &arm_qs,
        OnSingular::Nan,
        &mut lambdas,
    )?;
    assert!(lambdas.iter().all(|x| x.is_finite())); // damped: no singular row

    // ---- from docs/macro-mini.md
    use opspace::nalgebra::Vector3;
    use opspace::rand::{rngs::SmallRng, SeedableRng};

    let mut mm = MacroMini::new(&model, Task::pose(tool), Split::Joint("mini_joint1".into()))?;
    let a = mm.analyze(&model, &mut data, &q)?; // the model by reference, its Data
    let (ratios, bounds) = (&a.ratios, &a.lower_bounds); // Theorem 1, k = 1..m
    let (lambda_o, lambda_m, eq5) = (&a.lambda_o, &a.lambda_m, a.eq5_residual);
    let [whole_moving, whole_pushed, mini_moving, mini_pushed] =
        mm.effective_masses(&Vector3::x())?;
    let stats = mm.sample_theorem1(&model, &mut data, 1000, &mut SmallRng::seed_from_u64(1))?;
    let (lo, hi, margin) = (stats.min_ratio, stats.max_ratio, stats.min_margin); // over samples

    // ---- from docs/macro-mini.md
    let mut batch = BatchData::new(&model); // once per model (and per thread)
    let qs: Vec<f64> = (0..8 * model.nq())
        .map(|i| 0.3 + (i as f64 * 0.7).sin())
        .collect();
    let dirs = [Vector3::x(), Vector3::z()]; // D = 2 world directions
    let width = mm.batch_width(dirs.len()); // 4m + 4 + 4D numbers a row
    let mut rows = vec![0.0; 8 * width];
    mm.analyze_batch(&model, &mut batch, &qs, &dirs, OnSingular::Nan, &mut rows)?;
    for row in rows.chunks(width) {
        let m = mm.dim();
        let (ratios, bounds) = (&row[..m], &row[m..2 * m]); // Theorem 1, largest first
        let (eq5, norm_c, eq3, singular) =
            (row[4 * m], row[4 * m + 1], row[4 * m + 2], row[4 * m + 3]);
        let masses_x = &row[4 * m + 4..4 * m + 8]; // whole moving, whole pushed, mini moving, mini pushed
    }

    // ---- from docs/control.md
    let mini: Vec<usize> = (model.idx_v("mini_joint1")?..model.dof()).collect();
    let mut ctl = Controller::new(&model, Task::pose(tool))?
        .with_gains(Gains::critically_damped(15.0, 15.0))
        .with_objective(NullSpaceObjective::dextrous(&model, &mini, 100.0)?) // Eq. 14–16
        .with_objective(NullSpaceObjective::joint_limits(&model, 0.1, 0.2)?) // near limits only
        .with_objective(NullSpaceObjective::damping(10.0).mass_weighted()) // −k A q̇
        .monitor_joints(&model, &mini)?;
    forward_kinematics(&model, &mut data, &q)?;
    let (r_d, p_d) = op_point_position(&model, &data, &tool)?; // hold the current pose
    let tau = ctl.step(&model, &mut data, &q, &v, &Target::at_rest(p_d, r_d))?; // allocates nothing
    let tau = tau.clone(); // a copy that outlives the next call on `ctl`
    let d = *ctl.diagnostics(); // position/orientation error, Λ rcond, mini distance to mid-range
    ctl.set_gains(Gains::critically_damped(20.0, 20.0))?; // retune between steps, no allocation
    ctl.set_objective_gain(0, 50.0)?; // the dextrous k_d (objectives in the order added)

    // ---- from docs/control.md
    use opspace::control::{Contact, WholeBodyController};

    let talos = ModelBuilder::from_urdf_file("robots/talos.urdf")?
        .base(Base::Floating) // a free-flyer: its six coordinates have no motor
        .build()?;
    let mut tdata = Data::new(&talos);
    let mut wbc = WholeBodyController::new(&talos)?; // Actuation::from_model, the URDF's limits
    for side in ["left", "right"] {
        let sole = format!("{side}_sole_link");
        wbc.add_contact(
            &talos,
            Contact::surface(&talos, side, &sole, [0.0; 3], 0.1, 0.06, 0.8)?,
        )?;
    }
    let q_stand = talos.neutral(); // (a real stance puts the soles on the ground)
    let com0 = center_of_mass(&talos, &mut tdata, &q_stand)?;
    wbc.add_com_task("com", 100.0, 20.0, 1.0, 0)?; // K_p, K_v, weight, priority
    wbc.set_com_target("com", com0, Vector3::zeros(), Vector3::zeros())?;
    wbc.add_posture_task(&talos, "posture", &q_stand, 10.0, 6.3, 1e-3, 0)?;
    let v_stand = vec![0.0; talos.dof()];
    let tau_wb = wbc.step(&talos, &mut tdata, &q_stand, &v_stand)?; // Sᵀτ: 0 on the free-flyer
    let left = wbc.contact_wrench("left")?; // [f; τ] at the sole, world axes
    wbc.set_contact_active("right", false)?; // a foot lifted, between steps, no allocation

    // ---- from docs/control.md
    let link = model.op_point("mini_link3", [0.0; 3])?;
    let mut both = StackedOpSpace::new(&model, &[Task::position(tool), Task::position(link)])?;
    both.compute(&model, &mut data, &q, &v)?; // one task of m = 6 rows, the points coupled
    let lambda6 = both.lambda(); // 6×6; also jbar(), null_space_transpose(), mu(), p()
    let levels = [
        (vec![Task::pose(tool)], Gains::critically_damped(15.0, 15.0)), // highest priority
        (
            vec![Task::position(link)],
            Gains::critically_damped(6.0, 6.0),
        ), // in its null space
    ];
    let mut hier = PriorityController::new(&model, &levels)?
        .with_objective(NullSpaceObjective::damping(5.0).mass_weighted());
    forward_kinematics(&model, &mut data, &q)?;
    let (_, p_link) = op_point_position(&model, &data, &link)?;
    let targets = [Target::at_rest(p_d, r_d), Target::at_rest(p_link, r_d)]; // one per point
    let tau_h = hier.step(&model, &mut data, &q, &v, &targets)?; // allocates nothing

    // ---- from docs/testbed.md
    // Cargo.toml: opspace = { version = "0.1", features = ["sim"] }
    use opspace::sim::{scenarios::dextrous, Testbed, TestbedOptions};

    let mut tb = Testbed::new(&model, TestbedOptions::with_limits(1e-3))?; // or ::free(dt)
    tb.set_state(&q, &v)?;
    tb.step(tau.as_slice())?; // joint torques, model order
    let (q, v) = (tb.q(), tb.v()); // borrowed, as of the last step
    let r = dextrous::run(&model, &dextrous::Options::default())?; // 0.62 m path, k_d = 100
    let share = r.summary.with_dextrous.time_share_at_a_limit; // a typed summary (Serialize)
    r.write_files(std::path::Path::new("target/readme-output"))?; // NAME_LABEL.csv, NAME_summary.json

    // ---- from docs/testbed.md
    use opspace::sim::ContactOptions;

    let solo = ModelBuilder::from_urdf_file("robots/solo12.urdf")?
        .base(Base::Floating)
        .build()?;
    let mut contacts =
        ContactOptions::from_urdf_file("robots/solo12.urdf", &["robots/meshes".into()])?;
    contacts.links = Some(
        ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
            .map(String::from)
            .to_vec(),
    );
    contacts.friction = 0.8; // μ; ground at z = 0, restitution 0 by default
    let mut tb = Testbed::new(&solo, TestbedOptions::free(1e-3).with_contacts(contacts))?;
    tb.step(&vec![0.0; solo.dof()])?;
    let feet = tb.contact_forces(); // one ContactReading per foot: force, normal_force, center_of_pressure, ...
    let foot = tb.frame_pose("FL_FOOT")?.translation.vector; // a link's world position (slip)

    // ---- from docs/dynamics.md
    use opspace::{aba_batch, crba_batch, rnea_batch, BatchData};
    let model = Model::from_urdf_file("robots/ur5.urdf")?;
    let (nq, nv, rows) = (model.nq(), model.nv(), 10);
    let qs: Vec<f64> = (0..rows * nq).map(|i| (i as f64 * 0.7).sin()).collect(); // row r: qs[r·nq..(r+1)·nq]
    let vs = vec![0.1; rows * nv]; // vs, accs, taus: N·nv numbers each
    let mut batch = BatchData::new(&model); // once per model (and per thread)
    let mut a_out = vec![0.0; rows * nv * nv]; // row r: A of row r (symmetric: one layout)
    crba_batch(&model, &mut batch, &qs, &mut a_out)?;
    let (mut tau_out, mut qdd_out) = (vec![0.0; rows * nv], vec![0.0; rows * nv]);
    rnea_batch(&model, &mut batch, &qs, &vs, &vs, &mut tau_out)?; // τ at q̈ = vs
    aba_batch(&model, &mut batch, &qs, &vs, &tau_out, &mut qdd_out)?; // q̈ back from τ
    assert!(qdd_out.iter().zip(&vs).all(|(a, b)| (a - b).abs() < 1e-9));

    // ---- end of the documentation blocks
    println!("the Rust blocks of the README and docs/ ran");
    Ok(())
}
