//! The testbed scenarios: the paper's claims in motion. Each returns labelled time
//! series and a summary of numbers.
//!
//! 1. [`dynamic_consistency`]: large random null-space torques leave the end-effector
//!    path unchanged through `Nᵀ` and disturb it through `I − Jᵀ J⁺ᵀ`.
//! 2. [`dextrous_coordination`]: a path longer than the mini's range, with and without
//!    the dextrous potential (Eq. 14–16), joint limits enforced by rapier.
//! 3. [`effective_mass`]: a known force pushes the end effector; the measured
//!    acceleration gives the effective mass, against `1/(uᵀΛ⁻¹u)` of the whole, of the
//!    mini alone and of the macro carrying a rigid mini.
//! 4. [`prismatic_sweep`]: for the six-prismatic structure, the measured effective
//!    mass equals the mini's whatever the macro's masses.

use std::io::Write;

use nalgebra::{Matrix3, Vector3, Vector6};
use opspace_core::control::{
    Controller, Gains, NullSpaceObjective, OpSpace, Projector, Target, Task,
};
use opspace_core::{
    forward_kinematics, gravity_forces, op_point_position, Data, Model, ModelBuilder, OpPoint,
};

use crate::bridge::{SimError, Testbed};

/// A recorded run: one row per control step.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Time (s).
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<Vec<f64>>,
    /// Joint velocities.
    pub qd: Vec<Vec<f64>>,
    /// Applied joint torques.
    pub tau: Vec<Vec<f64>>,
    /// End-effector position (world).
    pub ee_position: Vec<[f64; 3]>,
    /// End-effector orientation as a unit quaternion `[w, x, y, z]` (world).
    pub ee_orientation: Vec<[f64; 4]>,
    /// End-effector twist `[v; ω]` (world).
    pub ee_velocity: Vec<[f64; 6]>,
    /// Position error |x_d − x| (m).
    pub task_error: Vec<f64>,
    /// Largest normalized distance of the monitored joints from mid-range (1 = limit).
    pub mid_range: Vec<f64>,
}

impl Series {
    /// Writes the series as CSV (one column per scalar).
    pub fn write_csv(&self, path: &std::path::Path) -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        let n = self.q.first().map(|x| x.len()).unwrap_or(0);
        let mut head = vec!["t".to_string()];
        for p in ["q", "qd", "tau"] {
            head.extend((0..n).map(|k| format!("{p}{k}")));
        }
        head.extend(
            [
                "x",
                "y",
                "z",
                "qw",
                "qx",
                "qy",
                "qz",
                "vx",
                "vy",
                "vz",
                "wx",
                "wy",
                "wz",
                "task_error",
                "mid_range",
            ]
            .map(String::from),
        );
        writeln!(f, "{}", head.join(","))?;
        for i in 0..self.t.len() {
            let mut row = vec![self.t[i]];
            row.extend(&self.q[i]);
            row.extend(&self.qd[i]);
            row.extend(&self.tau[i]);
            row.extend(self.ee_position[i]);
            row.extend(self.ee_orientation[i]);
            row.extend(self.ee_velocity[i]);
            row.push(self.task_error[i]);
            row.push(self.mid_range[i]);
            writeln!(
                f,
                "{}",
                row.iter()
                    .map(|x| format!("{x:.9e}"))
                    .collect::<Vec<_>>()
                    .join(",")
            )?;
        }
        Ok(())
    }
}

/// What a scenario returns.
#[derive(Debug, Clone, Default)]
pub struct ScenarioResult {
    /// Scenario name.
    pub name: String,
    /// Labelled runs.
    pub runs: Vec<(String, Series)>,
    /// Named numbers.
    pub summary: Vec<(String, f64)>,
}

impl ScenarioResult {
    /// A summary value by name.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.summary.iter().find(|(k, _)| k == key).map(|x| x.1)
    }
}

fn err(e: opspace_core::Error) -> SimError {
    SimError::Model(e)
}

/// A smooth (minimum-jerk) profile `s(t)` from 0 to 1 over `duration`, and its rates.
fn min_jerk(t: f64, duration: f64) -> (f64, f64, f64) {
    if t >= duration {
        return (1.0, 0.0, 0.0);
    }
    let s = t / duration;
    (
        10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
        (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / duration,
        (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / (duration * duration),
    )
}

struct Loop<'a> {
    model: &'a Model,
    data: Data,
    tb: Testbed,
    ctl: Controller,
}

impl<'a> Loop<'a> {
    fn new(
        model: &'a Model,
        ctl: Controller,
        dt: f64,
        limits: bool,
        q0: &[f64],
    ) -> Result<Self, SimError> {
        let mut tb = if limits {
            Testbed::with_limits(model, dt)?
        } else {
            Testbed::new(model, dt)?
        };
        tb.set_state(q0, &vec![0.0; model.dof()])?;
        Ok(Self {
            model,
            data: Data::new(model),
            tb,
            ctl,
        })
    }

    /// Runs `steps` control steps; `target(t)` gives the reference, `extra(t)` a joint
    /// torque added to Γ₀ before projection.
    fn run(
        &mut self,
        steps: usize,
        target: impl Fn(f64) -> Target,
        extra: impl Fn(f64) -> Option<Vec<f64>>,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Series, SimError> {
        let mut s = Series::default();
        for i in 0..steps {
            if i % 100 == 0 {
                progress(i as f64 / steps as f64);
            }
            let t = self.tb.time();
            let (q, qd) = (self.tb.q(), self.tb.qd());
            let x = extra(t);
            let tau = self
                .ctl
                .step_with(
                    self.model,
                    &mut self.data,
                    &q,
                    &qd,
                    &target(t),
                    x.as_deref(),
                )
                .map_err(err)?
                .clone();
            let os = self.ctl.opspace();
            let (r, p) = os.point_pose();
            let quat = nalgebra::UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(*r),
            );
            let jq = os.full_jacobian() * nalgebra::DVector::from_column_slice(&qd);
            s.t.push(t);
            s.ee_position.push([p.x, p.y, p.z]);
            s.ee_orientation.push([quat.w, quat.i, quat.j, quat.k]);
            s.ee_velocity
                .push([jq[0], jq[1], jq[2], jq[3], jq[4], jq[5]]);
            s.task_error.push(self.ctl.diagnostics().position_error);
            s.mid_range
                .push(self.ctl.diagnostics().max_mid_range_distance);
            s.q.push(q);
            s.qd.push(qd);
            s.tau.push(tau.as_slice().to_vec());
            self.tb.step(tau.as_slice())?;
        }
        Ok(s)
    }
}

fn pose_at(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
) -> Result<(Matrix3<f64>, Vector3<f64>), SimError> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).map_err(err)?;
    Ok(op_point_position(model, &data, point))
}

/// Scenario 1. The end effector of `model` at `frame` follows a 5 cm circle for
/// `duration` s. Three runs: no null-space torque; a large torque `Aₖₖ(q₀)·a·sin(…)` per
/// joint (`a = amplitude` in rad/s², so that light and heavy joints are disturbed alike)
/// projected through `Nᵀ`; the same through `I − Jᵀ J⁺ᵀ`. Summary: the largest deviation
/// of each disturbed path from the undisturbed one. `dt` is the control and
/// simulation period: the consistency is instantaneous, so what remains of the
/// deviation through `Nᵀ` is the O(dt) coupling of a discrete step.
pub fn dynamic_consistency(
    model: &Model,
    frame: &str,
    duration: f64,
    amplitude: f64,
    dt: f64,
) -> Result<ScenarioResult, SimError> {
    dynamic_consistency_with_progress(model, frame, duration, amplitude, dt, &mut |_| {})
}

/// [`dynamic_consistency`] reporting its progress (0 to 1) to `progress`.
pub fn dynamic_consistency_with_progress(
    model: &Model,
    frame: &str,
    duration: f64,
    amplitude: f64,
    dt: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<ScenarioResult, SimError> {
    let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
    let q0 = model.neutral();
    let (r0, p0) = pose_at(model, &point, &q0)?;
    let n = model.dof();
    let target = move |t: f64| {
        let w = 2.0 * std::f64::consts::PI / duration;
        let (s, c) = (w * t).sin_cos();
        let r = 0.05;
        Target {
            position: p0 + Vector3::new(0.0, r * s, r * (c - 1.0)),
            rotation: r0,
            velocity: Vector6::new(0.0, r * w * c, -r * w * s, 0.0, 0.0, 0.0),
            acceleration: Vector6::new(0.0, -r * w * w * s, -r * w * w * c, 0.0, 0.0, 0.0),
        }
    };
    let mut data = Data::new(model);
    let a0 = opspace_core::crba(model, &mut data, &q0)
        .map_err(err)?
        .clone();
    let diag: Vec<f64> = (0..n).map(|k| a0[(k, k)]).collect();
    let disturbance = move |t: f64| {
        Some(
            (0..n)
                .map(|k| {
                    diag[k]
                        * amplitude
                        * (7.0 * t + 1.3 * k as f64).sin()
                        * (1.0 + 0.3 * (k % 3) as f64)
                })
                .collect(),
        )
    };
    let steps = (duration / dt) as usize;
    let mut runs = Vec::new();
    for (run_index, (label, projector, disturbed)) in [
        ("undisturbed", Projector::DynamicallyConsistent, false),
        (
            "null_space_consistent",
            Projector::DynamicallyConsistent,
            true,
        ),
        ("null_space_pseudoinverse", Projector::Pseudoinverse, true),
    ]
    .into_iter()
    .enumerate()
    {
        let ctl = Controller::new(model, Task::pose(point))
            .map_err(err)?
            .with_gains(Gains::critically_damped(20.0, 20.0))
            .with_projector(projector)
            .with_objective(NullSpaceObjective::damping(5.0).mass_weighted());
        let mut lp = Loop::new(model, ctl, dt, false, &q0)?;
        let s = lp.run(
            steps,
            target,
            |t| if disturbed { disturbance(t) } else { None },
            &mut |f| progress((run_index as f64 + f) / 3.0),
        )?;
        runs.push((label.to_string(), s));
    }
    let dev = |a: &Series, b: &Series| {
        a.ee_position
            .iter()
            .zip(&b.ee_position)
            .map(|(x, y)| {
                ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    };
    let summary = vec![
        (
            "max_tracking_error_m".to_string(),
            runs[0].1.task_error.iter().cloned().fold(0.0, f64::max),
        ),
        (
            "deviation_consistent_m".to_string(),
            dev(&runs[1].1, &runs[0].1),
        ),
        (
            "deviation_pseudoinverse_m".to_string(),
            dev(&runs[2].1, &runs[0].1),
        ),
        ("disturbance_amplitude_rad_s2".to_string(), amplitude),
    ];
    Ok(ScenarioResult {
        name: "dynamic_consistency".into(),
        runs,
        summary,
    })
}

/// Scenario 2. The end effector of the macro/mini `model` follows a straight line of
/// length `|displacement|` over `duration` s (then holds), the mini's joints (from
/// `first_mini_joint` on) limited by rapier. Two runs: damping only, and with the
/// dextrous potential of gain `k_d`. Summary: largest and final mean distances of the
/// mini joints from mid-range (1 = at a limit), share of time at a limit, tracking error.
pub fn dextrous_coordination(
    model: &Model,
    frame: &str,
    first_mini_joint: &str,
    displacement: Vector3<f64>,
    duration: f64,
    k_d: f64,
) -> Result<ScenarioResult, SimError> {
    dextrous_coordination_with_progress(
        model,
        frame,
        first_mini_joint,
        displacement,
        duration,
        k_d,
        &mut |_| {},
    )
}

/// [`dextrous_coordination`] reporting its progress (0 to 1) to `progress`.
pub fn dextrous_coordination_with_progress(
    model: &Model,
    frame: &str,
    first_mini_joint: &str,
    displacement: Vector3<f64>,
    duration: f64,
    k_d: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<ScenarioResult, SimError> {
    let dt = 1e-3;
    let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
    let s0 = model.joint_index(first_mini_joint).map_err(err)?;
    let mini: Vec<usize> = (s0..model.dof()).collect();
    let q0 = model.neutral();
    let (r0, p0) = pose_at(model, &point, &q0)?;
    let target = move |t: f64| {
        let (s, sd, sdd) = min_jerk(t, duration);
        let d = displacement;
        Target {
            position: p0 + d * s,
            rotation: r0,
            velocity: Vector6::new(d.x * sd, d.y * sd, d.z * sd, 0.0, 0.0, 0.0),
            acceleration: Vector6::new(d.x * sdd, d.y * sdd, d.z * sdd, 0.0, 0.0, 0.0),
        }
    };
    let steps = ((duration + 1.0) / dt) as usize;
    let mut runs = Vec::new();
    let mut summary = Vec::new();
    for (run_index, (label, dextrous)) in [("without_dextrous", false), ("with_dextrous", true)]
        .into_iter()
        .enumerate()
    {
        let mut ctl = Controller::new(model, Task::pose(point))
            .map_err(err)?
            .with_gains(Gains::critically_damped(15.0, 15.0))
            .with_regularization(opspace_core::control::Regularization::Damped { delta: 1e-3 })
            .with_objective(NullSpaceObjective::damping(10.0).mass_weighted())
            .monitor_joints(model, &mini)
            .map_err(err)?;
        if dextrous {
            ctl = ctl.with_objective(NullSpaceObjective::dextrous(model, &mini, k_d).map_err(err)?);
        }
        let mut lp = Loop::new(model, ctl, dt, true, &q0)?;
        let s = lp.run(steps, target, |_| None, &mut |f| {
            progress((run_index as f64 + f) / 2.0)
        })?;
        let max = s.mid_range.iter().cloned().fold(0.0, f64::max);
        let at_limit = s.mid_range.iter().filter(|&&d| d > 0.98).count() as f64 / s.t.len() as f64;
        let final_mean = {
            let q = s.q.last().cloned().unwrap_or_default();
            mini.iter()
                .map(|&k| {
                    let l = model.joints()[k].limits;
                    (q[k] - 0.5 * (l.lower + l.upper)).abs() / (0.5 * (l.upper - l.lower))
                })
                .sum::<f64>()
                / mini.len() as f64
        };
        let track = s.task_error.iter().cloned().fold(0.0, f64::max);
        summary.push((format!("{label}.max_mid_range_distance"), max));
        summary.push((format!("{label}.final_mean_mid_range_distance"), final_mean));
        summary.push((format!("{label}.time_share_at_a_limit"), at_limit));
        summary.push((format!("{label}.max_tracking_error_m"), track));
        runs.push((label.to_string(), s));
    }
    Ok(ScenarioResult {
        name: "dextrous_coordination".into(),
        runs,
        summary,
    })
}

/// The effective mass measured by pushing: from rest at `q` under gravity compensation,
/// a force `f u` at the operational point for one rapier step of `dt`; returns
/// `f / (u · p̈)` with `p̈ = J_v Δq̇/dt`.
pub fn measured_effective_mass(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
    u: &Vector3<f64>,
    f: f64,
    dt: f64,
) -> Result<f64, SimError> {
    let n = model.dof();
    let mut data = Data::new(model);
    let g = gravity_forces(model, &mut data, q).map_err(err)?.clone();
    let mut tb = Testbed::new(model, dt)?;
    tb.set_state(q, &vec![0.0; n])?;
    let mut os = OpSpace::new(model, Task::position(*point)).map_err(err)?;
    os.compute_lambda(model, &mut data, q).map_err(err)?;
    let (_, p) = os.point_pose();
    let body = model.frames()[point.frame]
        .body
        .ok_or_else(|| SimError::Build("the operational point is on the fixed base".into()))?;
    let u = u.normalize();
    tb.step_with_force(g.as_slice(), Some((body, u * f, *p)))?;
    let qdd = nalgebra::DVector::from_vec(tb.qd()) / dt;
    let acc = os.jacobian() * qdd;
    Ok(f / u.dot(&Vector3::new(acc[0], acc[1], acc[2])))
}

fn predicted_pushed(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
    u: &Vector3<f64>,
) -> Result<f64, SimError> {
    let mut data = Data::new(model);
    let mut os = OpSpace::new(model, Task::position(*point)).map_err(err)?;
    os.compute_lambda(model, &mut data, q).map_err(err)?;
    os.effective_mass_pushed_along(u.as_slice()).map_err(err)
}

/// Scenario 3. At configuration `q`, along each base axis: the measured effective mass
/// of the whole system, against `1/(uᵀΛ⁻¹u)` of the whole, of the mini alone (its base
/// held fixed) and of the macro carrying the mini locked rigid.
pub fn effective_mass(
    model: &Model,
    frame: &str,
    first_mini_joint: &str,
    q: &[f64],
) -> Result<ScenarioResult, SimError> {
    let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
    let s = model.joint_index(first_mini_joint).map_err(err)?;
    let mini = model.subtree_model(s).map_err(err)?;
    let mini_point = mini.op_point(frame, [0.0; 3]).map_err(err)?;
    // The macro with the mini locked at q_m: lock every mini joint in a copy.
    let mut rigid = model.to_builder().map_err(err)?;
    for (k, j) in model.joints()[s..].iter().enumerate() {
        rigid = rigid.lock_joint(&j.name, q[s + k]);
    }
    let rigid = rigid.build().map_err(err)?;
    let rigid_point = rigid.op_point(frame, [0.0; 3]).map_err(err)?;
    let mut summary = Vec::new();
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).map_err(err)?;
    let base_rot = opspace_core::frame_rotation_position(
        model,
        &data,
        model
            .frame_id(&model.joints()[s].parent_link)
            .map_err(err)?,
    )
    .0;
    for (axis, u) in [
        ("x", Vector3::x()),
        ("y", Vector3::y()),
        ("z", Vector3::z()),
    ] {
        let measured = measured_effective_mass(model, &point, q, &u, 1.0, 1e-5)?;
        let whole = predicted_pushed(model, &point, q, &u)?;
        let mini_alone =
            predicted_pushed(&mini, &mini_point, &q[s..], &(base_rot.transpose() * u))?;
        let macro_rigid = predicted_pushed(&rigid, &rigid_point, &q[..s], &u)?;
        summary.push((format!("{axis}.measured_kg"), measured));
        summary.push((format!("{axis}.predicted_whole_kg"), whole));
        summary.push((format!("{axis}.mini_alone_kg"), mini_alone));
        summary.push((format!("{axis}.macro_with_rigid_mini_kg"), macro_rigid));
    }
    Ok(ScenarioResult {
        name: "effective_mass".into(),
        runs: Vec::new(),
        summary,
    })
}

/// Scenario 4. The six-prismatic structure of Figure 3 with its macro links' masses
/// scaled by each factor: the measured effective mass at the tool along x, y, z, and the
/// mini's own.
pub fn prismatic_sweep(
    urdf: &str,
    frame: &str,
    first_mini_joint: &str,
    factors: &[f64],
) -> Result<ScenarioResult, SimError> {
    let mut summary = Vec::new();
    for &f in factors {
        let text = scale_masses(urdf, "macro_", f);
        let model = ModelBuilder::from_urdf_str(&text)
            .map_err(err)?
            .build()
            .map_err(err)?;
        let point = model.op_point(frame, [0.0; 3]).map_err(err)?;
        let q = model.neutral();
        let s = model.joint_index(first_mini_joint).map_err(err)?;
        let mini = model.subtree_model(s).map_err(err)?;
        let mini_point = mini.op_point(frame, [0.0; 3]).map_err(err)?;
        for (axis, u) in [
            ("x", Vector3::x()),
            ("y", Vector3::y()),
            ("z", Vector3::z()),
        ] {
            let measured = measured_effective_mass(&model, &point, &q, &u, 1.0, 1e-4)?;
            let mini_alone = predicted_pushed(&mini, &mini_point, &q[s..], &u)?;
            summary.push((format!("factor_{f}.{axis}.measured_kg"), measured));
            summary.push((format!("factor_{f}.{axis}.mini_alone_kg"), mini_alone));
        }
        summary.push((
            format!("factor_{f}.macro_mass_kg"),
            model.moving_mass() - mini.moving_mass(),
        ));
    }
    Ok(ScenarioResult {
        name: "prismatic_sweep".into(),
        runs: Vec::new(),
        summary,
    })
}

/// Scales mass and inertia of the links whose name starts with `prefix`.
pub fn scale_masses(urdf: &str, prefix: &str, factor: f64) -> String {
    let mut out = String::new();
    let mut rest = urdf;
    while let Some(i) = rest.find("<link name=\"") {
        let (head, tail) = rest.split_at(i);
        out.push_str(head);
        let open_end = tail.find('>').map(|e| e + 1).unwrap_or(tail.len());
        let end = if tail[..open_end].ends_with("/>") {
            open_end
        } else {
            tail.find("</link>")
                .map(|e| e + "</link>".len())
                .unwrap_or(tail.len())
        };
        let block = &tail[..end];
        let name_start = "<link name=\"".len();
        let name = &block[name_start..name_start + block[name_start..].find('"').unwrap_or(0)];
        if name.starts_with(prefix) {
            out.push_str(&scale_block(block, factor));
        } else {
            out.push_str(block);
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    out
}

fn scale_block(block: &str, factor: f64) -> String {
    // Scale every numeric attribute of <mass> and <inertia>.
    let mut out = String::new();
    for line in block.lines() {
        let t = line.trim_start();
        if t.starts_with("<mass") || t.starts_with("<inertia") {
            let mut l = String::new();
            let mut parts = line.split('"');
            let mut inside = false;
            for p in parts.by_ref() {
                if inside {
                    match p.parse::<f64>() {
                        Ok(v) => l.push_str(&format!("{}", v * factor)),
                        Err(_) => l.push_str(p),
                    }
                } else {
                    l.push_str(p);
                }
                l.push('"');
                inside = !inside;
            }
            l.pop();
            out.push_str(&l);
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}
