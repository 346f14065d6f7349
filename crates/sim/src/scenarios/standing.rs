//! Scenario 8 — standing robots: the whole-body controller
//! ([`opspace::control::WholeBodyController`]) keeps a floating robot standing on the
//! ground of the testbed (rapier contacts, Coulomb friction) while one of its frames
//! moves, for the whole run:
//!
//! * [`Options::talos`]: Talos on both feet (surface contacts on its soles) reaches 20 cm
//!   forward with its left hand and back, `x(t) = x₀ + ½d(1 − cos 2πt/T)`, over 10 s;
//! * [`Options::solo`]: Solo-12 on its four feet (point contacts) shifts its trunk (its
//!   centre of mass) 5 cm sideways and back;
//! * [`Options::mobile_panda`]: the mobile Panda (its planar base actuated, no contact)
//!   reaches 20 cm forward with its hand.
//!
//! The controller's tasks, weighted in one QP (one priority level): the centre of mass
//! held over the support (the moving target on Solo; weight 1), the moving frame
//! (weight 1), the other hand held (humanoid; 0.1), the centroidal angular momentum
//! damped (0.01), and a posture (0.001). The
//! testbed's contact shapes are a thin box under each sole (the rectangle the controller
//! assumes is its bottom face) and a 2 mm sphere on each point-contact frame.
//!
//! Reported: the moving frame's tracking error (largest and at the end), the centre of
//! mass's smallest margin inside the support polygon (negative: outside), the largest
//! slip (horizontal, after the first 50 ms in which the testbed's contacts settle) and
//! sinking (vertical) of a contact frame, the largest friction ratio `|f_t| / (μ f_n)`
//! the testbed measured, the largest `|τᵢ|/τᵢ,max` asked and the
//! controller's steps that fell back.

use nalgebra::{Isometry3, Vector3};
use opspace::control::{Contact, Gains, Target, Task, WholeBodyController};
use opspace::{center_of_mass, forward_kinematics, frame_pose, Data, Model};
use serde::Serialize;

use super::{err, step_count, Outcome, Series};
use crate::bridge::{Testbed, TestbedOptions};
use crate::contacts::{CollisionShape, ContactOptions, Geometry};
use crate::error::SimError;

/// The contacts of the stance.
#[derive(Debug, Clone, PartialEq)]
pub enum Feet {
    /// Surface contacts: the frames of the soles and the rectangle's half extents (m).
    Soles {
        /// The sole frames (their `z` axis the normal, the rectangle centred on them).
        frames: Vec<String>,
        /// Half length along the frame's `x`, half width along `y`.
        half_extents: [f64; 2],
    },
    /// Point contacts on these frames (the testbed uses the URDF's collision shapes).
    Points(Vec<String>),
    /// No contact (a planar or fixed base).
    None,
}

impl Feet {
    /// The contact frames (none without contacts).
    pub fn frames(&self) -> &[String] {
        match self {
            Feet::Soles { frames, .. } | Feet::Points(frames) => frames,
            Feet::None => &[],
        }
    }
}

/// The world pose of frame `f` from the kinematics in `data`.
fn pose_of(model: &Model, data: &Data, f: &str) -> Result<Isometry3<f64>, SimError> {
    frame_pose(model, data, model.frame_id(f).map_err(err)?).map_err(err)
}

/// What moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// This frame's position moves by `displacement` (world axes) and back.
    Frame(String),
    /// The centre of mass moves by `displacement` and back.
    CenterOfMass,
}

/// The set-up of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The prefix of the run's files (`NAME_wbc.csv`, `NAME_summary.json`).
    pub name: &'static str,
    /// The contacts.
    pub feet: Feet,
    /// What moves, by [`Options::displacement`] and back over the run.
    pub motion: Motion,
    /// The displacement at mid-run (m, world axes): the motion goes out and back once
    /// over the run, `½d(1 − cos 2πt/T)` with `T` the duration (a shorter run is a
    /// faster motion).
    pub displacement: [f64; 3],
    /// Frames whose position is held where it starts (the other hand).
    pub held: Vec<String>,
    /// The start: joint positions by name (the others at the neutral); the robot is
    /// put on the ground (`z = 0`) by its feet.
    pub posture: Vec<(String, f64)>,
    /// Friction coefficient of the ground, and the controller's `μ` (default 0.8).
    pub friction: f64,
    /// Duration of the run (s), the period of the motion.
    pub duration: f64,
    /// Control and simulation period (s; default 1 ms).
    pub dt: f64,
    /// Rapier's solver iterations (substeps) per step ([`ContactOptions::solver_iterations`]).
    pub solver_iterations: usize,
}

impl Options {
    /// Talos on both feet reaching 20 cm forward with its left hand, over 10 s.
    pub fn talos() -> Self {
        let mut posture = Vec::new();
        for side in ["left", "right"] {
            for (j, x) in [(3, -0.411354), (4, 0.859395), (5, -0.448041)] {
                posture.push((format!("leg_{side}_{j}_joint"), x));
            }
        }
        for (side, s) in [("left", 1.0), ("right", -1.0)] {
            posture.push((format!("arm_{side}_1_joint"), 0.25847 * s));
            posture.push((format!("arm_{side}_2_joint"), 0.173046 * s));
            posture.push((format!("arm_{side}_4_joint"), -0.525366));
        }
        Self {
            name: "standing_talos",
            feet: Feet::Soles {
                frames: vec!["left_sole_link".into(), "right_sole_link".into()],
                half_extents: [0.1, 0.06],
            },
            motion: Motion::Frame("gripper_left_base_link".into()),
            displacement: [0.2, 0.0, 0.0],
            held: vec!["gripper_right_base_link".into()],
            posture,
            friction: 0.8,
            duration: 10.0,
            dt: 1e-3,
            solver_iterations: SUBSTEPS,
        }
    }

    /// Solo-12 on its four feet shifting its trunk 5 cm sideways, over 4 s.
    pub fn solo() -> Self {
        let mut posture = Vec::new();
        for leg in ["FL", "FR", "HL", "HR"] {
            let s = if leg.starts_with('F') { 1.0 } else { -1.0 };
            posture.push((format!("{leg}_HFE"), 0.8 * s));
            posture.push((format!("{leg}_KFE"), -1.6 * s));
        }
        Self {
            name: "standing_solo",
            feet: Feet::Points(
                ["FL", "FR", "HL", "HR"]
                    .map(|l| format!("{l}_FOOT"))
                    .to_vec(),
            ),
            motion: Motion::CenterOfMass,
            displacement: [0.0, 0.05, 0.0],
            held: Vec::new(),
            posture,
            friction: 0.8,
            duration: 4.0,
            dt: 1e-3,
            solver_iterations: SUBSTEPS,
        }
    }

    /// The mobile Panda (planar base actuated) reaching 20 cm forward, over 4 s.
    pub fn mobile_panda() -> Self {
        Self {
            name: "standing_mobile",
            feet: Feet::None,
            motion: Motion::Frame("panda_hand".into()),
            displacement: [0.2, 0.0, 0.0],
            held: Vec::new(),
            posture: vec![("panda_joint4".into(), -1.5), ("panda_joint6".into(), 1.5)],
            friction: 0.8,
            duration: 4.0,
            dt: 1e-3,
            solver_iterations: SUBSTEPS,
        }
    }
}

/// Talos as the humanoid preset runs it: on a free-flyer, its two grippers' fourteen
/// joints locked at 0 (as TSID's reduced Talos; their URDF `<mimic>` couplings are not
/// modelled, and their effort limits are below the gravity torques of the fingers).
pub fn talos_model(builder: opspace::ModelBuilder) -> Result<Model, SimError> {
    let names: Vec<String> = builder
        .clone()
        .build()
        .map_err(err)?
        .joint_names()
        .filter(|j| j.starts_with("gripper_"))
        .map(str::to_string)
        .collect();
    let mut b = builder.base(opspace::Base::Floating);
    for n in names {
        b = b.lock_joint(&n, 0.0);
    }
    b.build().map_err(err)
}

/// What the scenario shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The simulated time (s): the run's duration unless it diverged.
    pub simulated_s: f64,
    /// Largest position error of the moving frame (or the centre of mass) over the run (m).
    pub max_tracking_error_m: f64,
    /// Its error at the end (m).
    pub final_tracking_error_m: f64,
    /// Smallest distance of the centre of mass (its ground projection) inside the
    /// support polygon (m; negative: outside; `None` without contacts).
    pub min_com_support_margin_m: Option<f64>,
    /// Largest horizontal displacement of a contact frame from where it was after the
    /// first 50 steps (the testbed's contacts settling): the slip (m; `None` without
    /// contacts).
    pub max_foot_slip_m: Option<f64>,
    /// Largest downward displacement of a contact frame from its start: how far the
    /// testbed's contact lets a foot sink into the ground (m; `None` without contacts).
    pub max_foot_sink_m: Option<f64>,
    /// Largest `|f_t| / (μ f_n)` the testbed measured on a loaded contact (≤ 1 inside
    /// the friction cone; `None` without contacts).
    pub max_friction_ratio: Option<f64>,
    /// Smallest total normal force over the weight (the feet stay loaded; `None`
    /// without contacts).
    pub min_normal_force_ratio: Option<f64>,
    /// Largest `|τᵢ| / τᵢ,max` the controller asked for.
    pub peak_effort_ratio: f64,
    /// Largest `|τ|` on an unactuated coordinate (0: none given).
    pub max_unactuated_torque: f64,
    /// Steps where the controller failed and held the previous torque.
    pub failed_steps: usize,
    /// When the run diverged (s; `None`: it did not).
    pub diverged_at_s: Option<f64>,
}

/// Runs the scenario on `model` (a floating base for contacts; see the presets).
pub fn run(model: &Model, options: &Options) -> Result<Outcome<Summary>, SimError> {
    run_with_progress(model, options, &mut |_| {})
}

/// Puts the configuration on the ground: the lowest contact point at `z = 0` (the
/// free-flyer's `z`, `q[2]`).
fn on_ground(
    model: &Model,
    q: &mut [f64],
    feet: &Feet,
    foot_clearance: f64,
) -> Result<(), SimError> {
    let frames = feet.frames();
    if frames.is_empty() {
        return Ok(());
    }
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).map_err(err)?;
    let mut z = f64::INFINITY;
    for f in frames {
        z = z.min(pose_of(model, &data, f)?.translation.z);
    }
    q[2] -= z - foot_clearance;
    Ok(())
}

/// Rapier's substeps per step in the presets (see [`ContactOptions::solver_iterations`]).
pub const SUBSTEPS: usize = 1;

/// The thickness of the box under a sole in the testbed (m): its top face is the sole,
/// and the controller's contact rectangle its bottom face.
const SOLE_BOX: f64 = 0.01;

/// The steps after the start over which the testbed's contacts settle (the feet sink
/// into the ground by rapier's allowed penetration) before slip is measured.
const SETTLING: usize = 50;

/// The radius of the sphere centred on a point-contact frame in the testbed (m): the
/// controller holds the frame's origin, the ground touches the sphere that much below.
const FOOT_SPHERE: f64 = 0.002;

/// The scenario's start on the ground and its controller (contacts, tasks): what
/// [`run`] steps, and what the benchmarks time.
pub fn controller(
    model: &Model,
    options: &Options,
) -> Result<(WholeBodyController, Vec<f64>), SimError> {
    let mu = options.friction;
    let mut q0 = model.neutral();
    for (name, x) in &options.posture {
        q0[model.idx_q(name).map_err(err)?] = *x;
    }
    let floating = model.joints().first().map(|j| j.kind) == Some(opspace::JointKind::Floating);
    if !matches!(options.feet, Feet::None) && !floating {
        return Err(SimError::Option {
            name: "feet",
            reason: format!(
                "contacts need a floating base: load '{}' with a free-flyer",
                model.name()
            ),
        });
    }
    // The contacts' plane: the soles' boxes' bottom, or the point frames.
    let (clearance, sole_offset) = match options.feet {
        Feet::Soles { .. } => (SOLE_BOX, [0.0, 0.0, -SOLE_BOX]),
        Feet::Points(_) => (FOOT_SPHERE, [0.0; 3]),
        Feet::None => (0.0, [0.0; 3]),
    };
    if floating {
        on_ground(model, &mut q0, &options.feet, clearance)?;
    }
    let mut data = Data::new(model);
    let c0 = center_of_mass(model, &mut data, &q0).map_err(err)?;

    // The controller.
    let mut wbc = WholeBodyController::new(model).map_err(err)?;
    match &options.feet {
        Feet::Soles {
            frames,
            half_extents,
        } => {
            for f in frames {
                let c = Contact::surface(
                    model,
                    f,
                    f,
                    sole_offset,
                    half_extents[0],
                    half_extents[1],
                    mu,
                )
                .map_err(err)?;
                wbc.add_contact(model, c).map_err(err)?;
            }
        }
        Feet::Points(frames) => {
            for f in frames {
                wbc.add_contact(
                    model,
                    Contact::point(model, f, f, [0.0; 3], mu).map_err(err)?,
                )
                .map_err(err)?;
            }
        }
        Feet::None => {}
    }
    wbc.set_contact_damping(10.0).map_err(err)?;
    forward_kinematics(model, &mut data, &q0).map_err(err)?;
    let has_contacts = !options.feet.frames().is_empty();
    if has_contacts {
        wbc.add_com_task("com", 100.0, 20.0, 1.0, 0).map_err(err)?;
        wbc.set_com_target("com", c0, Vector3::zeros(), Vector3::zeros())
            .map_err(err)?;
        wbc.add_angular_momentum_task("momentum", 10.0, 0.01, 0)
            .map_err(err)?;
    }
    if let Motion::Frame(f) = &options.motion {
        let task = Task::position(model.op_point(f, [0.0; 3]).map_err(err)?);
        wbc.add_frame_task(
            model,
            "reach",
            task,
            Gains::critically_damped(15.0, 15.0),
            1.0,
            0,
        )
        .map_err(err)?;
        let p = pose_of(model, &data, f)?.translation.vector;
        wbc.set_frame_target("reach", &Target::at_rest(p, nalgebra::Matrix3::identity()))
            .map_err(err)?;
    }
    for (i, f) in options.held.iter().enumerate() {
        let task = Task::position(model.op_point(f, [0.0; 3]).map_err(err)?);
        let name = format!("held{i}");
        wbc.add_frame_task(
            model,
            &name,
            task,
            Gains::critically_damped(10.0, 10.0),
            0.1,
            0,
        )
        .map_err(err)?;
        let p = pose_of(model, &data, f)?.translation.vector;
        wbc.set_frame_target(&name, &Target::at_rest(p, nalgebra::Matrix3::identity()))
            .map_err(err)?;
    }
    wbc.add_posture_task(model, "posture", &q0, 10.0, 2.0 * 10f64.sqrt(), 1e-3, 0)
        .map_err(err)?;

    Ok((wbc, q0))
}

/// [`run`], reporting its progress (0 to 1) to `progress`.
pub fn run_with_progress(
    model: &Model,
    options: &Options,
    progress: &mut dyn FnMut(f64),
) -> Result<Outcome<Summary>, SimError> {
    let steps = step_count(options.duration, options.dt)?;
    let mu = options.friction;
    if !(mu.is_finite() && mu > 0.0 && mu <= 10.0)
        || options
            .displacement
            .iter()
            .any(|x| !x.is_finite() || x.abs() > 2.0)
    {
        return Err(SimError::Option {
            name: "standing",
            reason: "friction must be in (0, 10] and each displacement entry within ±2 m".into(),
        });
    }
    let n = model.dof();
    let (mut wbc, q0) = controller(model, options)?;
    let mut data = Data::new(model);
    let c0 = center_of_mass(model, &mut data, &q0).map_err(err)?;
    let weight = model.moving_mass() * model.gravity_vector().norm();
    let contact_frames = options.feet.frames();
    let has_contacts = !contact_frames.is_empty();
    forward_kinematics(model, &mut data, &q0).map_err(err)?;
    let moving_start = match &options.motion {
        Motion::Frame(f) => pose_of(model, &data, f)?.translation.vector,
        Motion::CenterOfMass => c0,
    };
    // The testbed.
    let mut topts = TestbedOptions::free(options.dt);
    if has_contacts {
        let mut c = ContactOptions {
            friction: mu,
            solver_iterations: options.solver_iterations,
            ..ContactOptions::default()
        };
        match &options.feet {
            Feet::Soles {
                frames,
                half_extents,
            } => {
                for f in frames {
                    c.shapes.push(CollisionShape {
                        link: f.clone(),
                        geometry: Geometry::Box {
                            size: Vector3::new(
                                2.0 * half_extents[0],
                                2.0 * half_extents[1],
                                SOLE_BOX,
                            ),
                        },
                        origin: Isometry3::translation(0.0, 0.0, -0.5 * SOLE_BOX),
                        mesh: None,
                    });
                }
                c.links = Some(frames.clone());
            }
            Feet::Points(frames) => {
                for f in frames {
                    c.shapes.push(CollisionShape {
                        link: f.clone(),
                        geometry: Geometry::Sphere {
                            radius: FOOT_SPHERE,
                        },
                        origin: Isometry3::identity(),
                        mesh: None,
                    });
                }
                c.links = Some(frames.clone());
            }
            Feet::None => {}
        }
        topts = topts.with_contacts(c);
    }
    let mut tb = Testbed::new(model, topts)?;
    tb.set_state(&q0, &vec![0.0; n])?;
    let mut starts = Vec::new();
    for f in contact_frames {
        starts.push(tb.frame_pose(f)?.translation.vector);
    }
    let mut settled = starts.clone();
    let support_points = |tb: &mut Testbed| -> Result<Vec<[f64; 2]>, SimError> {
        let mut pts = Vec::new();
        for f in contact_frames {
            let pose = tb.frame_pose(f)?;
            match &options.feet {
                Feet::Soles {
                    half_extents: [a, b],
                    ..
                } => {
                    for (x, y) in [(*a, *b), (-a, *b), (-a, -b), (*a, -b)] {
                        let p = pose * nalgebra::Point3::new(x, y, 0.0);
                        pts.push([p.x, p.y]);
                    }
                }
                _ => pts.push([pose.translation.x, pose.translation.y]),
            }
        }
        Ok(pts)
    };

    let mut sum = Summary {
        simulated_s: 0.0,
        max_tracking_error_m: 0.0,
        final_tracking_error_m: 0.0,
        min_com_support_margin_m: has_contacts.then_some(f64::INFINITY),
        max_foot_slip_m: has_contacts.then_some(0.0),
        max_foot_sink_m: has_contacts.then_some(0.0),
        max_friction_ratio: has_contacts.then_some(0.0),
        min_normal_force_ratio: has_contacts.then_some(f64::INFINITY),
        peak_effort_ratio: 0.0,
        max_unactuated_torque: 0.0,
        failed_steps: 0,
        diverged_at_s: None,
    };
    let d = Vector3::from(options.displacement);
    let period = options.duration;
    let mut tau = vec![0.0; n];
    let mut series = Series::default();
    let effort = wbc.limits().effort.clone();
    for i in 0..steps {
        if i % 200 == 0 {
            progress(i as f64 / steps as f64);
        }
        let t = tb.time();
        let (q, v) = (tb.q().to_vec(), tb.v().to_vec());
        let w = 2.0 * std::f64::consts::PI / period;
        let s = 0.5 * (1.0 - (w * t).cos());
        let target = moving_start + d * s;
        let vel = d * (0.5 * w * (w * t).sin());
        let acc = d * (0.5 * w * w * (w * t).cos());
        match &options.motion {
            Motion::Frame(_) => {
                let mut tg = Target::at_rest(target, nalgebra::Matrix3::identity());
                tg.velocity.fixed_rows_mut::<3>(0).copy_from(&vel);
                tg.acceleration.fixed_rows_mut::<3>(0).copy_from(&acc);
                wbc.set_frame_target("reach", &tg).map_err(err)?;
            }
            Motion::CenterOfMass => {
                wbc.set_com_target("com", target, vel, acc).map_err(err)?;
            }
        }
        match wbc.step(model, &mut data, &q, &v) {
            Ok(t) => tau.copy_from_slice(t.as_slice()),
            // A step that cannot be computed holds the last torque.
            Err(_) => sum.failed_steps += 1,
        }
        for k in 0..n {
            if wbc.actuation().is_actuated(k) {
                sum.peak_effort_ratio = sum.peak_effort_ratio.max(tau[k].abs() / effort[k]);
            } else {
                sum.max_unactuated_torque = sum.max_unactuated_torque.max(tau[k].abs());
            }
        }
        // Where the moving point is.
        forward_kinematics(model, &mut data, &q).map_err(err)?;
        let now = match &options.motion {
            Motion::Frame(f) => pose_of(model, &data, f)?.translation.vector,
            Motion::CenterOfMass => center_of_mass(model, &mut data, &q).map_err(err)?,
        };
        let e = (target - now).norm();
        sum.max_tracking_error_m = sum.max_tracking_error_m.max(e);
        sum.final_tracking_error_m = e;
        let r = nalgebra::Matrix3::identity();
        series.record(
            t,
            &r,
            &now,
            [0.0; 6],
            e,
            0.0,
            q.clone(),
            v.clone(),
            tau.clone(),
        );
        match tb.step(&tau) {
            Err(SimError::Diverged { time, .. }) => {
                series.diverged_at = Some(time);
                sum.diverged_at_s = Some(time);
                break;
            }
            r => r?,
        }
        sum.simulated_s = tb.time();
        if has_contacts && i >= SETTLING {
            // Slip, the support polygon, the friction the testbed measured.
            if i == SETTLING {
                for (f, p) in contact_frames.iter().zip(settled.iter_mut()) {
                    *p = tb.frame_pose(f)?.translation.vector;
                }
            }
            for ((f, p0), p1) in contact_frames.iter().zip(&starts).zip(&settled) {
                let p = tb.frame_pose(f)?.translation.vector;
                let slip = (p - p1).xy().norm();
                let m = sum.max_foot_slip_m.get_or_insert(0.0);
                *m = m.max(slip);
                let m = sum.max_foot_sink_m.get_or_insert(0.0);
                *m = m.max(p0.z - p.z);
            }
            let c = center_of_mass(model, &mut data, tb.q()).map_err(err)?;
            let margin = support_margin(&support_points(&mut tb)?, [c.x, c.y]);
            let m = sum.min_com_support_margin_m.get_or_insert(f64::INFINITY);
            *m = m.min(margin);
            let mut fz = 0.0;
            for r in tb.contact_forces() {
                fz += r.normal_force;
                if r.normal_force > 1e-3 * weight {
                    let ratio = r.tangential_force.norm() / (mu * r.normal_force);
                    let m = sum.max_friction_ratio.get_or_insert(0.0);
                    *m = m.max(ratio);
                }
            }
            let m = sum.min_normal_force_ratio.get_or_insert(f64::INFINITY);
            *m = m.min(fz / weight);
        }
    }
    Ok(Outcome {
        name: options.name,
        runs: vec![("wbc".to_string(), series)],
        summary: sum,
    })
}

/// The signed distance of `p` inside the convex hull of `points` (negative: outside).
pub fn support_margin(points: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let hull = convex_hull(points);
    if hull.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let mut inside = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        // Counter-clockwise hull: the inside is on the left of each edge.
        let d = (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / len;
        inside = inside.min(d);
    }
    inside
}

/// The convex hull, counter-clockwise (Andrew's monotone chain).
fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_support_margin_is_signed() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        assert!((support_margin(&sq, [0.5, 0.5]) - 0.5).abs() < 1e-12);
        assert!((support_margin(&sq, [0.9, 0.5]) - 0.1).abs() < 1e-12);
        assert!((support_margin(&sq, [1.5, 0.5]) + 0.5).abs() < 1e-12);
    }
}
