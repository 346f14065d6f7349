//! Contacts in the rapier testbed: a box dropped on the ground comes to rest and
//! carries its weight, a box on a tilted-gravity "slope" sticks or slides as Coulomb's
//! law says, and Solo-12 stands on its four feet under a stiff joint PD.

use opspace::nalgebra::Vector3;
use opspace::sim::{ContactOptions, SimError, Testbed, TestbedOptions};
use opspace::*;

mod common;
use common::root;

const SIDE: f64 = 0.2;
const MASS: f64 = 2.0;

/// A 0.2 m cube of 2 kg with a box collision, as a one-link URDF.
fn box_urdf() -> String {
    let i = MASS * SIDE * SIDE / 6.0;
    format!(
        r#"<robot name="cube"><link name="cube">
          <inertial><mass value="{MASS}"/><inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>
          <collision><origin xyz="0 0 0"/><geometry><box size="{SIDE} {SIDE} {SIDE}"/></geometry></collision>
        </link></robot>"#
    )
}

/// The cube on a free-flyer, with gravity `g`.
fn cube(g: Vector3<f64>) -> Model {
    ModelBuilder::from_urdf_str(&box_urdf())
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap()
        .with_gravity(g)
        .unwrap()
}

fn cube_testbed(model: &Model, friction: f64, height: f64) -> Testbed {
    let mut contacts = ContactOptions::from_urdf_str(&box_urdf(), None, &[]).unwrap();
    contacts.friction = friction;
    assert_eq!(contacts.shapes.len(), 1);
    assert!(contacts.warnings.is_empty());
    let mut tb = Testbed::new(model, TestbedOptions::free(1e-3).with_contacts(contacts)).unwrap();
    let mut q = model.neutral();
    q[2] = height;
    tb.set_state(&q, &[0.0; 6]).unwrap();
    tb
}

#[test]
fn a_dropped_box_comes_to_rest_and_carries_its_weight() {
    let model = cube(Vector3::new(0.0, 0.0, -9.81));
    let mut tb = cube_testbed(&model, 0.8, SIDE / 2.0 + 0.05);
    let zero = [0.0; 6];
    let mut fz = Vec::new();
    for _ in 0..2000 {
        tb.step(&zero).unwrap();
        let r = &tb.contact_forces()[0];
        fz.push(r.force.z);
    }
    let q = tb.q().to_vec();
    let height_error = q[2] - SIDE / 2.0;
    let drift = q[0].hypot(q[1]);
    // The mean over the last 0.5 s.
    let weight = MASS * 9.81;
    let f: f64 = fz[1500..].iter().sum::<f64>() / 500.0;
    let r = &tb.contact_forces()[0];
    println!(
        "box at rest: height error {:.3e} m, normal force {f:.4} N (m g = {weight:.4} N, {:.3e} relative), drift {drift:.3e} m, {} points, CoP {:?}",
        height_error,
        (f - weight) / weight,
        r.points,
        r.center_of_pressure
    );
    assert_eq!(r.link, "cube");
    assert!(height_error.abs() < 1e-3, "height error {height_error}");
    assert!((f - weight).abs() < 0.01 * weight, "normal force {f}");
    assert!((r.normal_force - weight).abs() < 0.01 * weight, "{r:?}");
    assert!(drift < 1e-4, "lateral drift {drift}");
    // The centre of pressure under the centre, on the ground.
    assert!(r.center_of_pressure.xy().norm() < 1e-3, "{r:?}");
    assert!(r.center_of_pressure.z.abs() < 2e-3, "{r:?}");
    assert!(r.tangential_force.norm() < 1e-3 * weight, "{r:?}");
    assert!(tb.v().iter().all(|v| v.abs() < 1e-3), "{:?}", tb.v());
    // The frame's pose agrees with the free-flyer's coordinates.
    let p = tb.frame_pose("cube").unwrap().translation.vector;
    assert!((p - Vector3::new(q[0], q[1], q[2])).norm() < 1e-12);
}

/// The cube's displacement along the slope after 1 s on a slope of `tan_angle`
/// (gravity tilted about `y`) with friction μ = 0.5.
fn slide(tan_angle: f64) -> (f64, f64) {
    let th = tan_angle.atan();
    let g = Vector3::new(9.81 * th.sin(), 0.0, -9.81 * th.cos());
    let model = cube(g);
    let mut tb = cube_testbed(&model, 0.5, SIDE / 2.0);
    for _ in 0..1000 {
        tb.step(&[0.0; 6]).unwrap();
    }
    let r = &tb.contact_forces()[0];
    // Friction over normal force: μ when sliding, tan θ when sticking.
    (tb.q()[0], r.tangential_force.norm() / r.normal_force)
}

#[test]
fn a_box_on_a_slope_sticks_below_the_friction_angle_and_slides_above() {
    for t in [0.3, 0.45] {
        let (x, ratio) = slide(t);
        println!("tan θ = {t}: slid {x:.3e} m in 1 s, |f_t|/f_n = {ratio:.4}");
        assert!(x.abs() < 1e-3, "tan θ = {t} < μ: slid {x}");
        assert!((ratio - t).abs() < 0.01, "sticking friction ratio {ratio}");
    }
    for t in [0.55, 0.7] {
        let (x, ratio) = slide(t);
        let th = f64::atan(t);
        // x = a t²/2 with a = g (sin θ − μ cos θ).
        let expected = 0.5 * 9.81 * (th.sin() - 0.5 * th.cos());
        println!(
            "tan θ = {t}: slid {x:.4} m in 1 s (Coulomb: {expected:.4} m), |f_t|/f_n = {ratio:.4}"
        );
        assert!(x > 0.5 * expected, "tan θ = {t} > μ: slid only {x}");
        assert!(
            (x - expected).abs() < 0.1 * expected,
            "slid {x}, expected {expected}"
        );
        assert!((ratio - 0.5).abs() < 0.01, "sliding friction ratio {ratio}");
    }
}

const FEET: [&str; 4] = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];

#[test]
fn solo12_stands_on_its_feet() {
    let path = root().join("robots/solo12.urdf");
    let model = ModelBuilder::from_urdf_file(&path)
        .unwrap()
        .base(Base::Floating)
        .build()
        .unwrap();
    let mut contacts =
        ContactOptions::from_urdf_file(&path, &[root().join("robots/meshes")]).unwrap();
    // Only the feet's mesh is bundled: the others are skipped, each with a warning.
    assert!(contacts
        .warnings
        .iter()
        .any(|w| w.contains("link 'base_link'") && w.contains("not found")));
    contacts.links = Some(FEET.iter().map(|s| s.to_string()).collect());
    contacts.friction = 0.8;
    let n = model.dof();
    // The standing posture: knees bent, front and hind legs mirrored.
    let mut q = model.neutral();
    let posture = [
        ("FL_HFE", 0.8),
        ("FL_KFE", -1.6),
        ("FR_HFE", 0.8),
        ("FR_KFE", -1.6),
        ("HL_HFE", -0.8),
        ("HL_KFE", 1.6),
        ("HR_HFE", -0.8),
        ("HR_KFE", 1.6),
    ];
    for (j, a) in posture {
        q[model.idx_q(j).unwrap()] = a;
    }
    // The base high enough for the lowest corner of the feet's boxes to clear the
    // ground by 1 mm.
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q).unwrap();
    let mut lowest = f64::INFINITY;
    for s in contacts
        .shapes
        .iter()
        .filter(|s| FEET.contains(&s.link.as_str()))
    {
        let pose = frame_pose(&model, &data, model.frame_id(&s.link).unwrap()).unwrap() * s.origin;
        let opspace::sim::Geometry::Box { size } = s.geometry else {
            panic!("a foot is a mesh's box")
        };
        for c in 0..8 {
            let corner = Vector3::new(
                if c & 1 == 0 { -0.5 } else { 0.5 } * size.x,
                if c & 2 == 0 { -0.5 } else { 0.5 } * size.y,
                if c & 4 == 0 { -0.5 } else { 0.5 } * size.z,
            );
            lowest = lowest.min((pose * opspace::nalgebra::Point3::from(corner)).z);
        }
    }
    q[2] = -lowest + 1e-3;
    let q_ref = q.clone();
    let dt = 1e-3;
    let mut tb = Testbed::new(&model, TestbedOptions::free(dt).with_contacts(contacts)).unwrap();
    tb.set_state(&q, &vec![0.0; n]).unwrap();
    let weight: f64 = (0..n).map(|k| model.body_inertia(k).mass).sum::<f64>() * 9.81;
    let (kp, kd) = (20.0, 0.05);
    let mut tau = vec![0.0; n];
    let mut start = [Vector3::zeros(); 4];
    let mut slip: f64 = 0.0;
    let mut fz_sum = 0.0;
    let mut fz_count = 0;
    let steps = 2000;
    let t0 = std::time::Instant::now();
    let mut step_time = 0.0;
    for step in 0..steps {
        let (q, v) = (tb.q().to_vec(), tb.v().to_vec());
        let g = gravity_forces(&model, &mut data, &q).unwrap().clone();
        let e = model.difference(&q, &q_ref).unwrap();
        for k in 6..n {
            tau[k] = g[k] + kp * e[k] - kd * v[k];
        }
        let ts = std::time::Instant::now();
        tb.step(&tau).unwrap();
        step_time += ts.elapsed().as_secs_f64();
        // The feet settle onto the ground in the first 0.2 s; slip after.
        if step == 199 {
            for (i, f) in FEET.iter().enumerate() {
                start[i] = tb.frame_pose(f).unwrap().translation.vector;
            }
        }
        if step >= 200 {
            for (i, f) in FEET.iter().enumerate() {
                let p = tb.frame_pose(f).unwrap().translation.vector;
                slip = slip.max((p - start[i]).xy().norm());
            }
        }
        if step >= steps - 500 {
            fz_sum += tb.contact_forces().iter().map(|r| r.force.z).sum::<f64>();
            fz_count += 1;
        }
    }
    let per_step = t0.elapsed().as_secs_f64() / steps as f64;
    let fz = fz_sum / fz_count as f64;
    let readings = tb.contact_forces();
    println!(
        "Solo-12 standing 2 s: slip {slip:.3e} m, normal forces {fz:.4} N (weight {weight:.4} N, {:.3e} relative), base height {:.4} m, {:.1} µs a period ({:.1} µs in Testbed::step: rapier and the readout)",
        (fz - weight) / weight,
        tb.q()[2],
        per_step * 1e6,
        step_time / steps as f64 * 1e6
    );
    for r in readings {
        println!(
            "  {} {:?} N, {} points, CoP {:?}",
            r.link, r.force, r.points, r.center_of_pressure
        );
    }
    assert_eq!(readings.len(), 4);
    assert!(readings.iter().all(|r| r.points > 0 && r.force.z > 0.0));
    assert!(slip < 1e-3, "foot slip {slip}");
    assert!(
        (fz - weight).abs() < 0.02 * weight,
        "normal forces {fz}, weight {weight}"
    );
    // Standing, not fallen: the base stays level and near its start height.
    assert!(
        (tb.q()[2] - q_ref[2]).abs() < 0.02,
        "base height {}",
        tb.q()[2]
    );
}

#[test]
fn bad_contact_options_are_refused_by_name() {
    let model = cube(Vector3::new(0.0, 0.0, -9.81));
    let base = ContactOptions::from_urdf_str(&box_urdf(), None, &[]).unwrap();
    let cases: [(&str, ContactOptions); 5] = [
        (
            "friction",
            ContactOptions {
                friction: -0.1,
                ..base.clone()
            },
        ),
        (
            "friction",
            ContactOptions {
                friction: f64::NAN,
                ..base.clone()
            },
        ),
        (
            "ground_height",
            ContactOptions {
                ground_height: f64::NAN,
                ..base.clone()
            },
        ),
        (
            "restitution",
            ContactOptions {
                restitution: 2.0,
                ..base.clone()
            },
        ),
        (
            "links",
            ContactOptions {
                links: Some(vec!["nope".into()]),
                ..base.clone()
            },
        ),
    ];
    for (name, c) in cases {
        match Testbed::new(&model, TestbedOptions::free(1e-3).with_contacts(c)) {
            Err(SimError::Option { name: n, reason }) => {
                assert_eq!(n, name, "{reason}");
            }
            Err(e) => panic!("{name}: {e}"),
            Ok(_) => panic!("{name}: accepted"),
        }
    }
}

#[test]
fn colliders_leave_the_dynamics_unchanged_before_any_contact() {
    // High above the ground: the step with contacts enabled is free fall, and the model's
    // mass properties are untouched by the (massless) colliders.
    let model = cube(Vector3::new(0.0, 0.0, -9.81));
    let mut tb = cube_testbed(&model, 0.8, 5.0);
    let tau = [1.0, -2.0, 3.0, 0.01, 0.02, -0.03];
    tb.step(&tau).unwrap();
    let mut data = Data::new(&model);
    let a = aba(&model, &mut data, tb.q(), &[0.0; 6], &tau)
        .unwrap()
        .clone();
    for k in 0..6 {
        let dv = tb.v()[k] / 1e-3;
        assert!(
            (dv - a[k]).abs() < 1e-6 * a.amax(),
            "axis {k}: {dv} vs {}",
            a[k]
        );
    }
    assert!(tb.contact_forces()[0].points == 0);
}
