//! Hostile input on the newer surfaces: magnitudes that would overflow, singular
//! structures that would pass as numbers, a priority level blocked by the level above,
//! and positions far from the origin. Each case is an error that names its cause, or a
//! bounded answer — never NaN, never a silently wrong number.

mod common;

use common::*;
use opspace::control::{Gains, PriorityController, Target, Task};
use opspace::nalgebra::{Vector3, Vector6};
use opspace::*;

#[test]
fn gravity_beyond_the_bound_is_refused() {
    let m = robot("panda");
    for g in [
        Vector3::new(0.0, 0.0, -1e308),
        Vector3::new(f64::NAN, 0.0, 0.0),
        Vector3::new(0.0, 2e6, 0.0),
    ] {
        let e = m.clone().with_gravity(g).unwrap_err().to_string();
        assert!(e.contains("gravity"), "{e}");
    }
    let e = robot_builder("panda")
        .gravity(Vector3::new(0.0, 0.0, f64::INFINITY))
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("gravity"), "{e}");
    // Within the bound every output is finite.
    let heavy = m
        .clone()
        .with_gravity(Vector3::new(0.0, 0.0, -model::MAX_GRAVITY))
        .unwrap();
    let mut data = Data::new(&heavy);
    let q = heavy.mid_range();
    let g = gravity_forces(&heavy, &mut data, &q).unwrap().clone();
    assert!(g.iter().all(|x| x.is_finite()));
    assert!(potential_energy(&heavy, &mut data, &q).unwrap().is_finite());
}

#[test]
fn a_structurally_singular_mass_matrix_is_refused_and_reported() {
    // The nine-DoF system on a free-flyer: its base is massless and the free-flyer's
    // rotation about z is the waist's, so A is singular at every configuration.
    let m = floating_base("spatial_9dof");
    let report = cholesky::structural_singularity(&m).expect("a structural singularity");
    assert!(report.contains("singular"), "{report}");
    let mut data = Data::new(&m);
    let mut r = rng(5);
    for _ in 0..100 {
        let q = m.random_configuration(&mut r);
        crba(&m, &mut data, &q).unwrap();
        let e = factorize(&m, &mut data).unwrap_err();
        assert!(matches!(e, Error::Singular { .. }), "{e}");
        let tool = m.op_point("tool", [0.0; 3]).unwrap();
        let mut os = opspace::control::OpSpace::new(&m, Task::pose(tool)).unwrap();
        assert!(os.compute_lambda(&m, &mut data, &q).is_err());
    }
    // A regular robot reports none.
    assert!(cholesky::structural_singularity(&robot("panda")).is_none());
    assert!(cholesky::structural_singularity(&robot("mobile_panda")).is_none());
}

#[test]
fn a_level_blocked_by_the_level_above_gets_no_force() {
    // The same frame twice: pose first, then position — the second level has no freedom
    // left and its Λ⁻¹ is rounding noise.
    let m = robot("spatial_9dof");
    let tool = m.op_point("tool", [0.0; 3]).unwrap();
    let mut pc = PriorityController::new(
        &m,
        &[
            (vec![Task::pose(tool)], Gains::critically_damped(20.0, 20.0)),
            (
                vec![Task::position(tool)],
                Gains::critically_damped(20.0, 20.0),
            ),
        ],
    )
    .unwrap();
    let mut data = Data::new(&m);
    let mut r = rng(11);
    for _ in 0..20 {
        let q = m.random_configuration(&mut r);
        let v = vec![0.1; m.nv()];
        forward_kinematics(&m, &mut data, &q).unwrap();
        let (rot, pos) = op_point_position(&m, &data, &tool).unwrap();
        let here = Target {
            position: pos,
            rotation: rot,
            velocity: Vector6::zeros(),
            acceleration: Vector6::zeros(),
        };
        let away = Target {
            position: pos + Vector3::new(0.3, -0.2, 0.1),
            ..here
        };
        let tau = pc
            .step(&m, &mut data, &q, &v, &[here, away])
            .unwrap()
            .clone();
        // The torque is what the first level alone asks: bounded by the robot's scale.
        let tau_max = tau.amax();
        assert!(tau_max < 1e4, "blocked level produced {tau_max:e} N·m");
    }
}

#[test]
fn far_from_the_origin_the_dynamics_keep_their_accuracy_within_the_bound() {
    // A free-flyer's A, J and g do not depend on where the robot stands (velocities in
    // the root's frame): at the largest accepted position the numbers are those at the
    // origin to the documented accuracy.
    let m = floating_base("talos");
    let mut r = rng(2);
    let (mut d0, mut d1) = (Data::new(&m), Data::new(&m));
    let mut worst = 0.0f64;
    for _ in 0..5 {
        let q0 = m.random_configuration(&mut r);
        let mut q1 = q0.clone();
        q1[0] = model::MAX_BASE_POSITION;
        q1[1] = -model::MAX_BASE_POSITION;
        let a0 = crba(&m, &mut d0, &q0).unwrap().clone();
        let a1 = crba(&m, &mut d1, &q1).unwrap().clone();
        worst = worst.max((&a1 - &a0).amax() / a0.amax());
    }
    assert!(
        worst < 1e-9,
        "A at {:e} m differs by {worst:e}",
        model::MAX_BASE_POSITION
    );
    // Beyond the bound a floating base's position is refused by name.
    let mut q = m.neutral();
    q[0] = 2.0 * model::MAX_BASE_POSITION;
    let e = m.check_q(&q).unwrap_err().to_string();
    assert!(e.contains("root_joint") && e.contains("position"), "{e}");
}

#[test]
fn description_files_are_read_within_their_bounds() {
    // A device or a FIFO is never opened (a FIFO would block the read forever).
    let e = Model::from_urdf_file("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    let dir = std::env::temp_dir().join(format!("opspace-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // More elements than the bound: refused by the pre-pass, quickly.
    let p = dir.join("many.urdf");
    let mut t = String::from("<robot name=\"r\"><link name=\"base\"/>");
    for _ in 0..(model::xml::MAX_ELEMENTS / 2 + 1) {
        t.push_str("<a/><b/>");
    }
    t.push_str("</robot>");
    std::fs::write(&p, &t).unwrap();
    let t0 = std::time::Instant::now();
    let e = Model::from_urdf_file(&p).unwrap_err().to_string();
    assert!(e.contains("elements"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 5.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_model_beyond_the_dense_bound_runs_the_recursive_algorithms_only() {
    let n = MAX_DENSE_DOF + 1;
    let mut b = ModelBuilder::new("long").link("l0", None);
    let li = LinkInertia::new(
        0.1,
        Vector3::new(0.05, 0.0, 0.0),
        opspace::nalgebra::Matrix3::identity() * 1e-4,
    );
    for i in 1..=n {
        b = b.link(&format!("l{i}"), Some(li)).joint(
            JointSpec::revolute(&format!("j{i}"), &format!("l{}", i - 1), &format!("l{i}"))
                .origin([0.1, 0.0, 0.0], [0.0; 3]),
        );
    }
    let m = b.build().unwrap();
    let mut data = Data::new(&m);
    let q = m.neutral();
    let g = gravity_forces(&m, &mut data, &q).unwrap();
    assert_eq!(g.len(), n);
    assert!(g.iter().all(|x| x.is_finite()));
    let e = crba(&m, &mut data, &q).unwrap_err().to_string();
    assert!(e.contains("4096"), "{e}");
}
