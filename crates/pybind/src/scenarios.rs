//! The testbed scenarios as Python functions: each runs the Rust scenario with the GIL
//! released and returns a dict `{"name", "summary", "runs"}` — the typed summary as
//! nested dicts (the same fields as the CLI's `*_summary.json`), each run's time series
//! as arrays.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use opspace::nalgebra::Vector3;
use opspace::sim::scenarios::{
    dextrous, dynamic_consistency, effective_mass, limits, mobile, priority, prismatic, standing,
};
use opspace::sim::Outcome;
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;
use pyo3::types::PyDict;
use serde::Serialize;

use crate::convert::{json_to_py, to_np1, vec1};
use crate::errors::sim_err;
use crate::model::PyModel;

fn rows<'py, const N: usize>(py: Python<'py>, x: &[[f64; N]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = x.iter().flatten().copied().collect();
    Array2::from_shape_vec((x.len(), N), flat)
        .expect("rows of equal length")
        .into_pyarray(py)
}

fn rows_dyn<'py>(py: Python<'py>, x: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = x.first().map(|r| r.len()).unwrap_or(0);
    let flat: Vec<f64> = x.iter().flatten().copied().collect();
    Ok(Array2::from_shape_vec((x.len(), cols), flat)
        .map_err(|e| crate::errors::option_err(e.to_string()))?
        .into_pyarray(py))
}

fn outcome_dict<'py, S: Serialize>(py: Python<'py>, r: &Outcome<S>) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    d.set_item("name", r.name)?;
    d.set_item("summary", json_to_py(py, &r.summary_json())?)?;
    let runs = PyDict::new(py);
    for (label, s) in &r.runs {
        let run = PyDict::new(py);
        run.set_item("t", to_np1(py, &s.t))?;
        run.set_item("q", rows_dyn(py, &s.q)?)?;
        run.set_item("v", rows_dyn(py, &s.qd)?)?;
        run.set_item("tau", rows_dyn(py, &s.tau)?)?;
        run.set_item("ee_position", rows(py, &s.ee_position))?;
        run.set_item("ee_orientation", rows(py, &s.ee_orientation))?;
        run.set_item("ee_velocity", rows(py, &s.ee_velocity))?;
        run.set_item("task_error", to_np1(py, &s.task_error))?;
        run.set_item("mid_range", to_np1(py, &s.mid_range))?;
        runs.set_item(label, crate::convert::typed(run, "Run")?)?;
    }
    d.set_item("runs", runs)?;
    crate::convert::typed(d, "Scenario")
}

/// Testbed scenario 1: null-space torques through Nᵀ against I − JᵀJ⁺ᵀ while the end
/// effector follows a circle (see `opspace::sim::scenarios::dynamic_consistency`).
#[pyfunction]
#[pyo3(signature = (model, frame, duration=2.0, amplitude=2.0, dt=1e-3))]
pub fn scenario_dynamic_consistency<'py>(
    py: Python<'py>,
    model: &PyModel,
    #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
    #[pyo3(from_py_with = crate::args::duration)] duration: f64,
    #[pyo3(from_py_with = crate::args::amplitude)] amplitude: f64,
    #[pyo3(from_py_with = crate::args::dt)] dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let options = dynamic_consistency::Options {
            frame: frame.to_string(),
            duration,
            amplitude,
            dt,
        };
        let m = &*model.model;
        let r = py
            .detach(|| dynamic_consistency::run(m, &options))
            .map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 2: dextrous coordination along a line, with and without V_dextrous.
#[pyfunction]
#[pyo3(signature = (model, frame, first_mini_joint, displacement, duration=3.0, k_d=100.0))]
pub fn scenario_dextrous_coordination<'py>(
    py: Python<'py>,
    model: &PyModel,
    #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
    first_mini_joint: &str,
    displacement: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::args::duration)] duration: f64,
    #[pyo3(from_py_with = crate::args::k_d)] k_d: f64,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let d = vec1(displacement, "displacement", 3)?;
        let options = dextrous::Options {
            frame: frame.to_string(),
            first_mini_joint: first_mini_joint.into(),
            displacement: Vector3::new(d[0], d[1], d[2]),
            duration,
            k_d,
        };
        let m = &*model.model;
        let r = py.detach(|| dextrous::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 3: effective mass measured by pushing, against the predictions.
#[pyfunction]
pub fn scenario_effective_mass<'py>(
    py: Python<'py>,
    model: &PyModel,
    #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
    first_mini_joint: &str,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let options = effective_mass::Options {
            frame: frame.to_string(),
            first_mini_joint: first_mini_joint.into(),
            q: Some(vec1(q, "q", model.model.nq())?),
        };
        let m = &*model.model;
        let r = py
            .detach(|| effective_mass::run(m, &options))
            .map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 4: the six-prismatic structure with its macro links' masses and
/// inertias (links named `macro_prefix…`) scaled by each factor: measured effective
/// masses against the mini's.
#[pyfunction]
#[pyo3(signature = (model, frame, first_mini_joint, factors, macro_prefix="macro_"))]
pub fn scenario_prismatic_sweep<'py>(
    py: Python<'py>,
    model: &PyModel,
    #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
    first_mini_joint: &str,
    factors: Vec<f64>,
    macro_prefix: &str,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let options = prismatic::Options {
            frame: frame.to_string(),
            first_mini_joint: first_mini_joint.into(),
            macro_prefix: macro_prefix.into(),
            factors,
        };
        let m = &*model.model;
        let r = py.detach(|| prismatic::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 5: a task hierarchy (the tool's pose, then `secondary`'s pose,
/// unreachable with the tool held) against the same two tasks at equal priority.
#[pyfunction]
#[pyo3(signature = (model, frame="tool", secondary="mini_link3", duration=2.0, dt=1e-3))]
pub fn scenario_priority<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    secondary: &str,
    #[pyo3(from_py_with = crate::args::duration)] duration: f64,
    #[pyo3(from_py_with = crate::args::dt)] dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let options = priority::Options {
            frame: frame.into(),
            secondary: secondary.into(),
            duration,
            dt,
        };
        let m = &*model.model;
        let r = py.detach(|| priority::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 7: an aggressive step of `frame` by `step` (m, world axes) at
/// natural frequency `omega` (rad/s), in rapier with the joint limits not enforced: the
/// paper's law with its torques clipped to the effort limits ("clipped") against the
/// controller's QP within the effort, velocity and position limits ("qp", with the
/// limits tightened by `margin` for rapier); both with a mass-weighted posture (10) and
/// damping (5) objective and Λ damped (δ = 1e-3). The summary counts the steps beyond
/// each limit and, with `first_mini_joint` (default: "mini_joint1" when the model has
/// it, else none), the macro's and the mini's mean |τ|/τ_max.
#[pyfunction]
#[pyo3(signature = (model, frame="tool", first_mini_joint=None, step=(0.0, 0.4, 0.0), omega=40.0, duration=2.0, dt=1e-3, margin=0.005))]
#[allow(clippy::too_many_arguments)]
pub fn scenario_limits<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    first_mini_joint: Option<&str>,
    step: (f64, f64, f64),
    #[pyo3(from_py_with = crate::args::omega)] omega: f64,
    #[pyo3(from_py_with = crate::args::duration)] duration: f64,
    #[pyo3(from_py_with = crate::args::dt)] dt: f64,
    #[pyo3(from_py_with = crate::args::margin)] margin: f64,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let first_mini_joint = match first_mini_joint {
            Some(j) => Some(j.to_string()),
            None => model
                .model
                .idx_v("mini_joint1")
                .is_ok()
                .then(|| "mini_joint1".to_string()),
        };
        let options = limits::Options {
            frame: frame.into(),
            first_mini_joint,
            step: [step.0, step.1, step.2],
            omega,
            duration,
            dt,
            margin,
        };
        let m = &*model.model;
        let r = py.detach(|| limits::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 8: a floating robot standing on the rapier ground under the
/// whole-body controller (`WholeBodyController`) for `duration` s (default the preset's;
/// the motion goes out and back once over the run, so a shorter run is a faster one).
/// `stance` names the preset: "talos" (both feet, the left hand reaching 20 cm forward
/// and back over 10 s; load Talos with `floating_base=True` and its grippers locked,
/// `locked_joints` of every `gripper_*` joint), "solo" (Solo-12 on four point feet
/// shifting its trunk 5 cm sideways over 4 s, `floating_base=True`) or "mobile" (the
/// mobile Panda reaching on its actuated planar base). The summary gives the tracking
/// error, the foot slip and sinking, the centre of mass's margin in the support polygon,
/// the friction the testbed measured relative to μ, the peak |τ|/τ_max and the largest
/// torque on an unactuated coordinate.
#[pyfunction]
#[pyo3(signature = (model, stance="talos", duration=None))]
pub fn scenario_standing<'py>(
    py: Python<'py>,
    model: &PyModel,
    stance: &str,
    #[pyo3(from_py_with = crate::args::duration_opt)] duration: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let mut options = match stance {
            "talos" => standing::Options::talos(),
            "solo" => standing::Options::solo(),
            "mobile" => standing::Options::mobile_panda(),
            other => {
                return Err(crate::errors::option_err(format!(
                    "stance '{other}': expected 'talos', 'solo' or 'mobile'"
                )))
            }
        };
        if let Some(d) = duration {
            options.duration = d;
        }
        let m = &*model.model;
        let r = py.detach(|| standing::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}

/// Testbed scenario 6: a mobile manipulator (`robots/mobile_panda.urdf`: a planar base,
/// a lifting torso, the Panda). The tool's effective mass measured by pushing in rapier
/// against the arm alone and the base pushed with the arm locked, without and with
/// `macro_armature` (kg, kg·m²) on every macro axis; Theorem 1's ratios of the pose task.
/// `q` of length `nq` (default: the mid-range configuration).
#[pyfunction]
#[pyo3(signature = (model, frame="tool", first_mini_joint="panda_joint1", q=None, macro_armature=100.0))]
pub fn scenario_mobile<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    first_mini_joint: &str,
    q: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = crate::args::macro_armature)] macro_armature: f64,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let options = mobile::Options {
            frame: frame.into(),
            first_mini_joint: first_mini_joint.into(),
            q: q.map(|q| vec1(q, "q", model.model.nq())).transpose()?,
            macro_armature,
        };
        let m = &*model.model;
        let r = py.detach(|| mobile::run(m, &options)).map_err(sim_err)?;
        outcome_dict(py, &r)
    })
}
