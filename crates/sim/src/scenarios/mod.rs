//! The testbed scenarios: the paper's claims in motion. Scenarios 1–7 drive every
//! coordinate of the model they are given, a free-flyer's too (a simulated actuated
//! base: the paper's macro is driven); scenario 8, [`standing`], is where a free-flyer is
//! unactuated and the robot stands on its contacts. One module per scenario, each
//! with an `Options` struct (`Default` gives the documented set-up), a typed `Summary`
//! (serialized by serde for the CLI's `*_summary.json` and for Python) and
//! `run(&model, &options)` returning an [`Outcome`] (labelled time series and the
//! summary); `run_with_progress` reports progress from 0 to 1.
//!
//! 1. [`dynamic_consistency`]: large random null-space torques leave the end-effector
//!    path unchanged through `Nᵀ` and disturb it through `I − Jᵀ J⁺ᵀ`.
//! 2. [`dextrous`]: a path longer than the mini's range, with and without the dextrous
//!    potential (Eq. 14–16), joint limits enforced by rapier.
//! 3. [`effective_mass`]: a known force pushes the end effector; the measured
//!    acceleration gives the effective mass, against `1/(uᵀΛ⁻¹u)` of the whole, of the
//!    mini alone and of the macro carrying a rigid mini.
//! 4. [`prismatic`]: for the six-prismatic structure, the measured effective mass
//!    equals the mini's whatever the macro's masses.
//! 5. [`priority`]: a task hierarchy holds the tool's pose while a lower level pulls
//!    another link toward an unreachable pose; at equal priority the tool is pulled off.
//! 6. [`mobile`]: a mobile manipulator (planar base, lifting torso, the Panda): the
//!    tool's measured effective mass against the arm alone and the base pushed with the
//!    arm locked, without and with a heavy macro armature.
//! 7. [`limits`]: an aggressive step of the tool, the paper's law with its torques
//!    clipped against the controller's QP within the effort, velocity and position
//!    limits.
//! 8. [`standing`]: floating robots standing on the ground under the whole-body
//!    controller (Talos reaching on both feet, Solo-12 shifting its trunk, the mobile
//!    Panda reaching on its actuated base).

pub mod dextrous;
pub mod dynamic_consistency;
pub mod effective_mass;
pub mod limits;
pub mod mobile;
pub mod priority;
pub mod prismatic;
pub mod standing;

use std::io::Write;

use nalgebra::{Matrix3, Vector3};
use opspace::control::{Controller, Target};
use opspace::{forward_kinematics, op_point_position, Data, Model, OpPoint};

use crate::bridge::{Testbed, TestbedOptions};
use crate::error::SimError;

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
    /// When the run was stopped because the simulation diverged (a joint position or
    /// velocity beyond ±[`DIVERGED`](crate::DIVERGED)): the time of the first state not recorded.
    pub diverged_at: Option<f64>,
}

impl Series {
    /// Appends one control step: time `t`, the tool's pose `(r, p)` and twist `xd`
    /// (world axes), its position error, the mid-range distance, the state and the
    /// applied torque.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record(
        &mut self,
        t: f64,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
        xd: [f64; 6],
        task_error: f64,
        mid_range: f64,
        q: Vec<f64>,
        qd: Vec<f64>,
        tau: Vec<f64>,
    ) {
        let quat = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(*r),
        );
        self.t.push(t);
        self.ee_position.push([p.x, p.y, p.z]);
        self.ee_orientation.push([quat.w, quat.i, quat.j, quat.k]);
        self.ee_velocity.push(xd);
        self.task_error.push(task_error);
        self.mid_range.push(mid_range);
        self.q.push(q);
        self.qd.push(qd);
        self.tau.push(tau);
    }
}

/// The names of a group of CSV columns: a prefix numbered from 0, or one per column.
enum Names {
    Indexed(&'static str),
    Given(&'static [&'static str]),
}

impl Series {
    /// The CSV's columns at row `i`, in order: one list that both the header and the rows
    /// are made from. `q` has `nq` columns, `qd` and `tau` have `nv` (their widths are
    /// those of row 0; a row of other widths is an error, not a shifted line).
    fn columns(&self, i: usize) -> [(Names, &[f64]); 9] {
        [
            (Names::Given(&["t"]), std::slice::from_ref(&self.t[i])),
            (Names::Indexed("q"), &self.q[i]),
            (Names::Indexed("qd"), &self.qd[i]),
            (Names::Indexed("tau"), &self.tau[i]),
            (Names::Given(&["x", "y", "z"]), &self.ee_position[i]),
            (
                Names::Given(&["qw", "qx", "qy", "qz"]),
                &self.ee_orientation[i],
            ),
            (
                Names::Given(&["vx", "vy", "vz", "wx", "wy", "wz"]),
                &self.ee_velocity[i],
            ),
            (
                Names::Given(&["task_error"]),
                std::slice::from_ref(&self.task_error[i]),
            ),
            (
                Names::Given(&["mid_range"]),
                std::slice::from_ref(&self.mid_range[i]),
            ),
        ]
    }

    /// The CSV header: `t`, `q0…q{nq−1}`, `qd0…qd{nv−1}`, `tau0…tau{nv−1}`, the tool's
    /// `x, y, z`, `qw, qx, qy, qz`, `vx … wz`, `task_error`, `mid_range` (empty for an
    /// empty series).
    pub fn csv_header(&self) -> Vec<String> {
        if self.t.is_empty() {
            return Vec::new();
        }
        let mut head = Vec::new();
        for (names, values) in self.columns(0) {
            match names {
                Names::Indexed(p) => head.extend((0..values.len()).map(|k| format!("{p}{k}"))),
                Names::Given(n) => head.extend(n.iter().map(|s| s.to_string())),
            }
        }
        head
    }

    /// Writes the series as CSV (one column per scalar, [`Series::csv_header`]); errors
    /// (`InvalidData`) if a row's width differs from the header's.
    pub fn write_csv(&self, path: &std::path::Path) -> std::io::Result<()> {
        let head = self.csv_header();
        let widths: Vec<usize> = if self.t.is_empty() {
            Vec::new()
        } else {
            self.columns(0).iter().map(|(_, v)| v.len()).collect()
        };
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "{}", head.join(","))?;
        let mut line = String::new();
        for i in 0..self.t.len() {
            line.clear();
            for (g, (_, values)) in self.columns(i).iter().enumerate() {
                if values.len() != widths[g] {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "row {i} has {} values in a group of {} columns",
                            values.len(),
                            widths[g]
                        ),
                    ));
                }
                for x in values.iter() {
                    if !line.is_empty() {
                        line.push(',');
                    }
                    use std::fmt::Write as _;
                    let _ = write!(line, "{x:.9e}");
                }
            }
            writeln!(f, "{line}")?;
        }
        Ok(())
    }
}

/// What a scenario returns: its name, its labelled runs and its typed summary.
#[derive(Debug, Clone)]
pub struct Outcome<S> {
    /// Scenario name (the prefix of its files: `NAME_LABEL.csv`, `NAME_summary.json`).
    pub name: &'static str,
    /// Labelled runs (empty for the scenarios that measure single steps).
    pub runs: Vec<(String, Series)>,
    /// The numbers the scenario shows.
    pub summary: S,
}

impl<S: serde::Serialize> Outcome<S> {
    /// The summary as JSON (what `NAME_summary.json` holds).
    pub fn summary_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.summary).unwrap_or(serde_json::Value::Null)
    }

    /// Writes each run as `DIR/NAME_LABEL.csv` and the summary as
    /// `DIR/NAME_summary.json`, creating `dir`; returns the paths written.
    pub fn write_files(&self, dir: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
        std::fs::create_dir_all(dir)?;
        let mut written = Vec::new();
        for (label, s) in &self.runs {
            let p = dir.join(format!("{}_{label}.csv", self.name));
            s.write_csv(&p)?;
            written.push(p);
        }
        let p = dir.join(format!("{}_summary.json", self.name));
        let text = serde_json::to_string_pretty(&self.summary)?;
        std::fs::write(&p, text + "\n")?;
        written.push(p);
        Ok(written)
    }
}

/// The number of control steps of a run of `duration` seconds at period `dt`, checked:
/// both finite and positive, and at most [`MAX_STEPS`] steps.
pub(crate) fn step_count(duration: f64, dt: f64) -> Result<usize, SimError> {
    crate::bridge::check_time_step(dt)?;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(SimError::Option {
            name: "duration",
            reason: format!("must be finite and positive, got {} s", short(duration)),
        });
    }
    // A whole number of steps up to rounding (600 s / 1 ms is 600000.0000000001).
    let exact = duration / dt;
    let steps = if (exact - exact.round()).abs() <= 1e-9 * exact.max(1.0) {
        exact.round()
    } else {
        exact.floor()
    };
    if steps > MAX_STEPS as f64 {
        return Err(SimError::Option {
            name: "duration",
            reason: format!(
                "{} s at dt = {} s is {} steps, more than the {MAX_STEPS} a run may take",
                short(duration),
                short(dt),
                short(steps)
            ),
        });
    }
    Ok(steps as usize)
}

pub(crate) use opspace::error::short;

/// The longest run a scenario accepts, in control steps (10 minutes of simulated
/// time at 1 kHz; the time series of such a run take about 1 GB for a 9-DoF robot).
pub const MAX_STEPS: usize = 600_000;

pub(crate) fn err(e: opspace::Error) -> SimError {
    SimError::Model(e)
}

/// A smooth (minimum-jerk) profile `s(t)` from 0 to 1 over `duration`, and its rates.
pub(crate) fn min_jerk(t: f64, duration: f64) -> (f64, f64, f64) {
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

/// A control loop on the testbed: the controller's torques applied step by step.
pub(crate) struct Loop<'a> {
    model: &'a Model,
    data: Data,
    tb: Testbed,
    ctl: Controller,
}

impl<'a> Loop<'a> {
    pub(crate) fn new(
        model: &'a Model,
        ctl: Controller,
        options: TestbedOptions,
        q0: &[f64],
    ) -> Result<Self, SimError> {
        let mut tb = Testbed::new(model, options)?;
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
    pub(crate) fn run(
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
            // A diverged state never gets here: `Testbed::step` reports it (below).
            let (q, qd) = (self.tb.q().to_vec(), self.tb.v().to_vec());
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
            let (r, p) = os.pose(0);
            let jq = os.full_jacobian() * nalgebra::DVector::from_column_slice(&qd);
            let d = self.ctl.diagnostics();
            s.record(
                t,
                r,
                p,
                [jq[0], jq[1], jq[2], jq[3], jq[4], jq[5]],
                d.position_error,
                d.max_mid_range_distance,
                q,
                qd,
                tau.as_slice().to_vec(),
            );
            match self.tb.step(tau.as_slice()) {
                Err(SimError::Diverged { time, .. }) => {
                    s.diverged_at = Some(time);
                    break;
                }
                r => r?,
            }
        }
        Ok(s)
    }
}

/// The operational point's rotation and position at `q`.
pub(crate) fn pose_at(
    model: &Model,
    point: &OpPoint,
    q: &[f64],
) -> Result<(Matrix3<f64>, Vector3<f64>), SimError> {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).map_err(err)?;
    op_point_position(model, &data, point).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The documented longest run is accepted (600 s / 1 ms is 600000.0000000001 in
    /// floating point), one step more is not, and long numbers print short.
    #[test]
    fn the_longest_documented_run_is_accepted() {
        assert_eq!(step_count(600.0, 1e-3).unwrap(), MAX_STEPS);
        assert_eq!(step_count(0.3, 1e-3).unwrap(), 300);
        let e = step_count(600.01, 1e-3).unwrap_err().to_string();
        assert!(e.contains("600010 steps"), "{e}");
        let e = step_count(1e308, 1e-3).unwrap_err().to_string();
        assert!(e.contains("1e308") && e.len() < 200, "{e}");
    }
}
