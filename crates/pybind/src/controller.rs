//! `opspace.Controller`: the operational-space controller with dextrous dynamic
//! coordination (paper §4), sharing the model of the `Model` it was made from.

use std::sync::Arc;

use numpy::PyArray1;
use opspace::control::null_space_objective::check_gain;
use opspace::control::{
    ControlLimits, Controller, Gains, GravityCompensation, NullSpaceObjective, Projector,
    Regularization, Target,
};
use opspace::nalgebra::{Vector3, Vector6};
use opspace::Data;
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{mat3, point, to_np1, vec1};
use crate::errors::map_err;
use crate::model::PyModel;
use crate::task_cache::task;

/// The operational-space controller with dextrous dynamic coordination (paper §4):
/// Γ = Jᵀ(Λ F* + μ + p) + Nᵀ Γ₀, with F* = ẍ_d + K_v (ẋ_d − ẋ) + K_p e.
///
/// Units (SI): positions in m, rotations as 3×3 matrices, velocities [v (m/s); ω
/// (rad/s)] and accelerations [m/s²; rad/s²] in world axes; the orientation error e is
/// the rotation vector of R_d Rᵀ (rad). `gains` are natural frequencies ω (rad/s) of
/// the decoupled unit-mass error dynamics, critically damped: K_p = ω² (1/s²),
/// K_v = 2ω (1/s). The torques Γ are in N·m (N for prismatic joints). Null-space
/// objective gains, for revolute joints (m for rad on prismatic ones): `add_dextrous`
/// k_d of V = k_d Σ(qᵢ − midᵢ)² and `add_posture` k_p of V = ½k_p|q − q_ref|² in
/// N·m/rad² (1/s² when mass_weighted), `add_damping` k_v of Γ = −k_v q̇ in N·m·s/rad
/// (1/s when mass_weighted), `add_joint_limits` η of V = ½η(1/ρ − 1/ρ₀)² in N·m·rad²
/// with `influence` ρ₀ in rad. Every setting can be changed between steps (`set_gains`,
/// `set_objective_gain`, `set_posture_reference`, `set_regularization`).
///
/// `limits=True` keeps the effort, velocity and position limits through a hierarchical
/// QP (`active_constraints`, `level_residuals`, `fallback`; see `__init__`), and
/// `gravity="full"` compensates gravity along the self-motions too. `gains` default
/// (20, 20) rad/s.
///
/// >>> ctl = opspace.Controller(model, "tool", gains=(15.0, 15.0))
/// >>> ctl.add_dextrous(list(range(3, 9)), 100.0)
/// >>> tau = ctl.step(q, v, position, rotation)
#[pyclass(name = "Controller", module = "opspace")]
pub struct PyController {
    /// The model, shared with the `Model` it was made from (and what the pickle carries).
    handle: PyModel,
    data: Data,
    ctl: Option<Controller>,
    /// The constructor's arguments and the objectives added since, in order: what a
    /// pickle replays.
    args: CtlArgs,
    steps: Vec<Step>,
}

/// `Controller(model, frame, position_only, offset, gains, projector, regularization)`,
/// the regularization as `("damped", δ)`, `("truncated", rel_tol)` or `None`.
type CtlArgs = (
    String,
    bool,
    Option<Vec<f64>>,
    (f64, f64),
    String,
    Option<(String, f64)>,
);

/// What a pickle holds of the constructor's arguments: [`CtlArgs`], or, from pickles of
/// the release before `regularization=`, the damping δ alone (a number) in its place.
type PickledArgs<'py> = (
    String,
    bool,
    Option<Vec<f64>>,
    (f64, f64),
    String,
    Option<Bound<'py, PyAny>>,
);

/// One call that configured a controller: `(method, joints, numbers, flag)`.
type Step = (String, Vec<usize>, Vec<f64>, bool);

impl PyController {
    /// Applies one configuring call and records it; a call refused leaves the controller
    /// as it was. Every step, from a method or from a pickle's recipe, is checked here:
    /// the count of joints and numbers it carries and the values of its gains.
    fn apply(&mut self, step: Step) -> PyResult<()> {
        let (kind, joints, x, flag) = &step;
        check_step(kind, joints, x, self.handle.model.nq())?;
        let model = Arc::clone(&self.handle.model);
        let objective = |o: NullSpaceObjective| if *flag { o.mass_weighted() } else { o };
        match kind.as_str() {
            "dextrous" => {
                let o = NullSpaceObjective::dextrous(&model, joints, x[0]).map_err(map_err)?;
                self.with(|c| Ok(c.with_objective(objective(o))))?;
            }
            "joint_limits" => {
                let o = NullSpaceObjective::joint_limits(&model, x[0], x[1]).map_err(map_err)?;
                self.with(|c| Ok(c.with_objective(o)))?;
            }
            "damping" => {
                let o = NullSpaceObjective::damping(x[0]);
                self.with(|c| Ok(c.with_objective(objective(o))))?;
            }
            "posture" => {
                let (gain, reference) = x.split_last().unwrap_or((&0.0, &[]));
                let o = NullSpaceObjective::posture(&model, reference, *gain).map_err(map_err)?;
                self.with(|c| Ok(c.with_objective(o)))?;
            }
            "monitor" => self.with(|c| c.monitor_joints(&model, joints).map_err(map_err))?,
            "set_gains" | "set_objective_gain" | "set_posture_reference" | "set_regularization" => {
                let ctl = self
                    .ctl
                    .as_mut()
                    .ok_or_else(|| crate::errors::Error::new_err("the controller was not made"))?;
                let r = match kind.as_str() {
                    "set_gains" => ctl.set_gains(Gains::critically_damped(x[0], x[1])),
                    "set_objective_gain" => ctl.set_objective_gain(joints[0], x[0]),
                    "set_posture_reference" => ctl.set_posture_reference(joints[0], x),
                    _ => ctl.set_regularization(match joints[0] {
                        1 => Regularization::Damped { delta: x[0] },
                        2 => Regularization::Truncated { rel_tol: x[0] },
                        3 => Regularization::Selective { threshold: x[0] },
                        _ => Regularization::default(),
                    }),
                };
                r.map_err(map_err)?;
                // A setting replaces the same setting made before (in place, so that a
                // replay meets it where the objective it names already exists): a
                // controller retuned at every step keeps a pickle of constant size.
                let same = |s: &Step| {
                    s.0 == *kind
                        && (kind == "set_gains" || kind == "set_regularization" || s.1 == *joints)
                };
                if let Some(old) = self.steps.iter_mut().find(|s| same(s)) {
                    *old = step;
                    return Ok(());
                }
            }
            "limits" => {
                let mut l = ControlLimits::from_model(&model);
                if let [dt, braking, margin, effort @ ..] = &x[..] {
                    l.dt = *dt;
                    l.braking = *braking;
                    l.margin = *margin;
                    for (&k, &e) in joints.iter().zip(effort) {
                        if k >= model.dof() {
                            return Err(crate::errors::option_err(format!(
                                "limits: no velocity coordinate #{k}"
                            )));
                        }
                        l.effort[k] = e;
                    }
                }
                self.with(|c| c.with_limits(&model, l).map_err(map_err))?;
            }
            "gravity" => {
                let g = if joints[0] == 1 {
                    GravityCompensation::Full
                } else {
                    GravityCompensation::TaskSpace
                };
                self.with(|c| Ok(c.with_gravity_compensation(g)))?;
            }
            other => {
                return Err(crate::errors::option_err(format!(
                    "unknown controller step '{other}'"
                )))
            }
        }
        self.steps.push(step);
        Ok(())
    }
}

/// A `Controller` from what its pickle holds: the constructor's arguments and the
/// configuring calls, replayed in order.
#[pyfunction]
pub fn _controller(
    model: &PyModel,
    args: PickledArgs<'_>,
    steps: Vec<Step>,
) -> PyResult<PyController> {
    Python::attach(|py| {
        let (frame, position_only, offset, gains, projector, reg) = args;
        let offset = offset.map(|o| numpy::PyArray1::from_vec(py, o).into_any());
        // An older pickle's damping δ is the damped regularization.
        let reg = match reg.as_ref().map(|r| r.extract::<f64>()) {
            Some(Ok(delta)) => Some(("damped", delta).into_pyobject(py)?.into_any()),
            _ => reg,
        };
        let mut c = PyController::new(
            py,
            model,
            pyo3::types::PyString::new(py, &frame).try_into()?,
            position_only,
            offset.as_ref(),
            gains,
            &projector,
            reg.as_ref(),
            None,
            false,
            None,
            None,
            None,
            None,
            "task",
        )?;
        for s in steps {
            c.apply(s)?;
        }
        Ok(c)
    })
}

/// A target from Python's arguments: `position` (3), `rotation` (3 × 3; `None`: the
/// identity), `velocity` and `acceleration` (`[v; ω]`, 6; `None`: zero).
pub fn target(
    position: &Bound<'_, PyAny>,
    rotation: Option<&Bound<'_, PyAny>>,
    velocity: Option<&Bound<'_, PyAny>>,
    acceleration: Option<&Bound<'_, PyAny>>,
) -> PyResult<Target> {
    crate::errors::guard(|| {
        let p = vec1(position, "position", 3)?;
        let rot = match rotation {
            Some(r) => mat3(r, "rotation")?,
            None => opspace::nalgebra::Matrix3::identity(),
        };
        let six = |x: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Vector6<f64>> {
            match x {
                Some(x) => Ok(Vector6::from_column_slice(&vec1(x, name, 6)?)),
                None => Ok(Vector6::zeros()),
            }
        };
        Ok(Target {
            position: Vector3::new(p[0], p[1], p[2]),
            rotation: rot,
            velocity: six(velocity, "velocity")?,
            acceleration: six(acceleration, "acceleration")?,
        })
    })
}

impl PyController {
    /// Replaces the controller by `f` of a copy of it: when `f` fails, the controller is
    /// left as it was (configuring calls are set-up, not the control loop).
    fn with(&mut self, f: impl FnOnce(Controller) -> PyResult<Controller>) -> PyResult<()> {
        let c = self
            .ctl
            .clone()
            .ok_or_else(|| crate::errors::Error::new_err("the controller was not made"))?;
        self.ctl = Some(f(c)?);
        Ok(())
    }
}

/// `Ok` when a configuring step has the numbers and joints its kind needs and finite,
/// non-negative gains (positive for an influence distance): checked before anything is
/// changed, whether the step comes from a method or a pickle's recipe.
fn check_step(kind: &str, joints: &[usize], x: &[f64], nq: usize) -> PyResult<()> {
    let (n_joints, n_numbers): (Option<usize>, Option<usize>) = match kind {
        "dextrous" => (None, Some(1)),
        "joint_limits" => (Some(0), Some(2)),
        "damping" => (Some(0), Some(1)),
        "posture" => (Some(0), Some(nq + 1)),
        "monitor" => (None, Some(0)),
        "set_gains" => (Some(0), Some(2)),
        "set_objective_gain" => (Some(1), Some(1)),
        "set_posture_reference" => (Some(1), Some(nq)),
        "set_regularization" => (Some(1), Some(1)),
        "limits" => (None, Some(3 + joints.len())),
        "gravity" => (Some(1), Some(0)),
        other => {
            return Err(crate::errors::option_err(format!(
                "unknown controller step '{other}'"
            )))
        }
    };
    if n_joints.is_some_and(|n| n != joints.len()) || n_numbers.is_some_and(|n| n != x.len()) {
        return Err(crate::errors::option_err(format!(
            "controller step '{kind}' takes {} joint indices and {} numbers, got {} and {}",
            n_joints.map_or("any number of".to_string(), |n| n.to_string()),
            n_numbers.map_or("any number of".to_string(), |n| n.to_string()),
            joints.len(),
            x.len()
        )));
    }
    // The core's one gain check (bounded by `MAX_GAIN`), for every objective's gain.
    let gain =
        |g: f64| check_gain(g, || format!("controller step '{kind}': gain")).map_err(map_err);
    match kind {
        "dextrous" | "damping" | "set_objective_gain" => gain(x[0])?,
        "posture" => gain(x[nq])?,
        "joint_limits" => {
            gain(x[0])?;
            if !(x[1].is_finite() && x[1] > 0.0) {
                return Err(crate::errors::option_err(format!(
                    "influence must be a finite positive distance, got {}",
                    x[1]
                )));
            }
        }
        "set_regularization" if !(0..=3).contains(&joints[0]) => {
            return Err(crate::errors::option_err(format!(
                "regularization code {} is not 0 (none), 1 (damped), 2 (truncated) or 3 (selective)",
                joints[0]
            )))
        }
        "gravity" if joints[0] > 1 => {
            return Err(crate::errors::option_err(format!(
                "gravity code {} is not 0 (task) or 1 (full)",
                joints[0]
            )))
        }
        _ => {}
    }
    Ok(())
}

#[pymethods]
impl PyController {
    /// `gains`: natural frequencies (position, orientation) in rad/s, critically damped;
    /// `projector`: "consistent" (Nᵀ, default) or "pseudoinverse" (I − JᵀJ⁺ᵀ);
    /// `regularization`: how Λ is formed near singularities, as `Model.task_inertia`'s
    /// and `MacroMini`'s: None (singular tasks raise SingularError), ("damped", δ) or
    /// ("truncated", rel_tol) or ("selective", threshold) — the last damps only the
    /// singular directions, keeping Γ bounded through a singularity and the other
    /// directions exact. `damping=δ` is the deprecated spelling of
    /// `regularization=("damped", δ)` (`add_damping` adds joint damping).
    ///
    /// `limits=True` keeps the model's effort, velocity and position limits through a
    /// hierarchical QP (level 1 the task, level 2 the null-space objectives in the
    /// metric of A), equal to the law above when no limit binds; `limits_dt` is the
    /// control period the velocity and position bounds look ahead (s, default 0.001),
    /// `braking` (default 0.5) the
    /// fraction of a joint's effort its stopping plans with, `limits_margin` (default 0) the
    /// fraction by which the velocity limits and position ranges are tightened (for a
    /// plant that integrates differently from the model: rapier needs about 0.005),
    /// `effort_limits` a `{joint name: N·m}` override. `gravity="full"` also compensates gravity along
    /// the self-motions (Nᵀg), which the paper's law ("task") leaves to the objectives.
    #[new]
    #[pyo3(signature = (model, frame, position_only=false, offset=None, gains=(20.0, 20.0), projector="consistent", regularization=None, *, damping=None, limits=false, limits_dt=None, braking=None, limits_margin=None, effort_limits=None, gravity="task"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyModel,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::args::gains)] gains: (f64, f64),
        projector: &str,
        regularization: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::args::damping_opt)] damping: Option<f64>,
        limits: bool,
        #[pyo3(from_py_with = crate::args::limits_dt_opt)] limits_dt: Option<f64>,
        #[pyo3(from_py_with = crate::args::braking_opt)] braking: Option<f64>,
        #[pyo3(from_py_with = crate::args::limits_margin_opt)] limits_margin: Option<f64>,
        effort_limits: Option<std::collections::HashMap<String, f64>>,
        gravity: &str,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let gravity_code = match gravity {
                "task" => 0,
                "full" => 1,
                other => {
                    return Err(crate::errors::option_err(format!(
                        "gravity must be 'task' or 'full', got '{other}'"
                    )))
                }
            };
            if !limits {
                for (name, given) in [
                    ("limits_dt", limits_dt.is_some()),
                    ("braking", braking.is_some()),
                    ("limits_margin", limits_margin.is_some()),
                    ("effort_limits", effort_limits.is_some()),
                ] {
                    if given {
                        return Err(crate::errors::option_err(format!(
                            "{name}= is used with limits=True"
                        )));
                    }
                }
            }
            if limits && damping.is_some() {
                return Err(crate::errors::option_err(
                    "damping= (the deprecated regularization=('damped', δ)) has no effect with limits=True: the QP forms no Λ",
                ));
            }
            if limits && regularization.is_some_and(|r| !r.is_none()) {
                return Err(crate::errors::option_err(
                    "regularization= has no effect with limits=True: the QP forms no Λ (its task level is damped least squares)",
                ));
            }
            let p = point(&model.model, &frame, offset)?;
            if !(gains.0.is_finite() && gains.1.is_finite() && gains.0 >= 0.0 && gains.1 >= 0.0) {
                return Err(crate::errors::option_err(format!(
                "gains must be finite and non-negative natural frequencies (rad/s), got {gains:?}"
            )));
            }
            let regularization = regularization.filter(|r| !r.is_none());
            let reg = match (damping, regularization) {
                (Some(_), Some(_)) => {
                    return Err(crate::errors::option_err(
                        "give regularization= or the deprecated damping=, not both",
                    ))
                }
                (Some(d), None) => {
                    crate::errors::deprecated(
                        py,
                        c"Controller(damping=δ) is deprecated: use regularization=('damped', δ) (add_damping adds joint damping)",
                    )?;
                    if !(d.is_finite() && d > 0.0) {
                        return Err(crate::errors::option_err(format!(
                            "damping must be finite and positive, got {d}"
                        )));
                    }
                    Regularization::Damped { delta: d }
                }
                (None, r) => crate::convert::regularization(r)?,
            };
            let proj = match projector {
                "consistent" => Projector::DynamicallyConsistent,
                "pseudoinverse" => Projector::Pseudoinverse,
                other => {
                    return Err(crate::errors::option_err(format!(
                        "projector must be 'consistent' or 'pseudoinverse', got '{other}'"
                    )))
                }
            };
            let ctl = Controller::new(&model.model, task(p, position_only))
                .map_err(map_err)?
                .with_gains(Gains::critically_damped(gains.0, gains.1))
                .with_projector(proj)
                .with_regularization(reg);
            let offset = offset.map(|o| vec1(o, "offset", 3)).transpose()?;
            Ok(Self {
                handle: model.share(),
                data: Data::new(&model.model),
                ctl: Some(ctl),
                args: (
                    frame.to_string(),
                    position_only,
                    offset,
                    gains,
                    projector.to_string(),
                    match reg {
                        Regularization::Damped { delta } => Some(("damped".into(), delta)),
                        Regularization::Truncated { rel_tol } => {
                            Some(("truncated".into(), rel_tol))
                        }
                        Regularization::Selective { threshold } => {
                            Some(("selective".into(), threshold))
                        }
                        Regularization::None { .. } => None,
                    },
                ),
                steps: Vec::new(),
            })
            .and_then(|mut c: Self| {
                if gravity_code == 1 {
                    c.apply(("gravity".into(), vec![1], vec![], false))?;
                }
                if limits {
                    let (mut joints, mut x) = (
                        Vec::new(),
                        vec![
                            limits_dt.unwrap_or(0.001),
                            braking.unwrap_or(0.5),
                            limits_margin.unwrap_or(0.0),
                        ],
                    );
                    let mut names: Vec<(&String, &f64)> = effort_limits.iter().flatten().collect();
                    names.sort_by(|a, b| a.0.cmp(b.0));
                    for (name, &e) in names {
                        // A joint of several coordinates is refused (each coordinate
                        // is named instead).
                        joints.push(
                            ControlLimits::coordinate(&c.handle.model, name).map_err(map_err)?,
                        );
                        x.push(e);
                    }
                    c.apply(("limits".into(), joints, x, false))?;
                }
                Ok(c)
            })
        })
    }

    /// The limits the last step's torque touches, as `(kind, joint, side)`: kind
    /// "effort", "velocity" or "position", the joint's name, side "upper" or "lower"
    /// (empty without limits).
    #[getter]
    fn active_constraints(&self) -> Vec<(&'static str, String, &'static str)> {
        self.ctl
            .as_ref()
            .map(|c| {
                c.active_constraints()
                    .iter()
                    .map(|a| {
                        (
                            a.kind.as_str(),
                            self.handle.model.velocity_name(a.joint).to_string(),
                            if a.upper { "upper" } else { "lower" },
                        )
                    })
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The last step's residual of each QP level, `(‖J q̈ + J̇q̇ − F*‖, ‖q̈ − q̈₀‖_A)`:
    /// 0 for level 1 when the task is met; None without limits.
    #[getter]
    fn level_residuals(&self) -> Option<(f64, f64)> {
        self.ctl
            .as_ref()
            .and_then(|c| c.level_residuals())
            .map(|[a, b]| (a, b))
    }

    /// `True` when the controller keeps the limits (`limits=True`).
    #[getter]
    fn limits(&self) -> bool {
        self.ctl.as_ref().is_some_and(|c| c.limits().is_some())
    }

    /// The fallback torque when a step cannot be computed (an InfeasibleError, a
    /// SingularError): gravity compensation plus joint damping, g(q) − kv q̇, clamped to
    /// the effort limits.
    #[pyo3(signature = (q, v, kv=1.0))]
    fn fallback<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::kv)] kv: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.handle.model.dof();
            let (q, v) = (vec1(q, "q", self.handle.model.nq())?, vec1(v, "v", n)?);
            let ctl = self
                .ctl
                .as_mut()
                .ok_or_else(|| crate::errors::Error::new_err("the controller was not made"))?;
            let tau = ctl
                .fallback(&self.handle.model, &mut self.data, &q, &v, kv)
                .map_err(map_err)?;
            Ok(to_np1(py, tau.as_slice()))
        })
    }

    /// Adds the dextrous potential of Eq. 14 over `joints`: joint names, or velocity
    /// indices (`idx_v`); each a bounded one-axis joint.
    #[pyo3(signature = (joints, gain, mass_weighted=false))]
    fn add_dextrous(
        &mut self,
        joints: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
        mass_weighted: bool,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let joints = crate::convert::joint_indices(&self.handle.model, joints)?;
            self.apply(("dextrous".into(), joints, vec![gain], mass_weighted))
        })
    }

    /// Adds joint-limit avoidance (acting within `influence` of a limit).
    fn add_joint_limits(
        &mut self,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
        #[pyo3(from_py_with = crate::args::influence)] influence: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            self.apply(("joint_limits".into(), vec![], vec![gain, influence], false))
        })
    }

    /// Adds joint damping −k q̇ (−k A q̇ when mass_weighted).
    #[pyo3(signature = (gain, mass_weighted=true))]
    fn add_damping(
        &mut self,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
        mass_weighted: bool,
    ) -> PyResult<()> {
        crate::errors::guard(|| self.apply(("damping".into(), vec![], vec![gain], mass_weighted)))
    }

    /// Adds attraction to a posture: `reference` is a configuration (length `nq`);
    /// only one-axis joints are attracted (a continuous joint along the shortest angle).
    fn add_posture(
        &mut self,
        reference: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut x = vec1(reference, "reference", self.handle.model.nq())?;
            x.push(gain);
            self.apply(("posture".into(), vec![], x, false))
        })
    }

    /// Joints whose distance to mid-range the diagnostics report: joint names, or
    /// velocity indices (`idx_v`); each a bounded one-axis joint.
    fn monitor_joints(&mut self, joints: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let joints = crate::convert::joint_indices(&self.handle.model, joints)?;
            self.apply(("monitor".into(), joints, vec![], false))
        })
    }

    /// Changes the task gains between steps: natural frequencies (rad/s) of the position
    /// and orientation errors, critically damped (K_p = ω², K_v = 2ω). No allocation on
    /// the Rust side.
    fn set_gains(
        &mut self,
        #[pyo3(from_py_with = crate::args::position)] position: f64,
        #[pyo3(from_py_with = crate::args::orientation)] orientation: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            self.apply((
                "set_gains".into(),
                vec![],
                vec![position, orientation],
                false,
            ))
        })
    }

    /// Changes the gain of null-space objective `index` (in the order they were added).
    fn set_objective_gain(
        &mut self,
        index: usize,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            self.apply(("set_objective_gain".into(), vec![index], vec![gain], false))
        })
    }

    /// Changes the reference configuration (length `nq`) of posture objective `index`.
    fn set_posture_reference(
        &mut self,
        index: usize,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let x = vec1(reference, "reference", self.handle.model.nq())?;
            self.apply(("set_posture_reference".into(), vec![index], x, false))
        })
    }

    /// Changes how Λ is formed near singularities: None, ("damped", δ) or
    /// ("truncated", rel_tol), as `Model.task_inertia`'s `regularization`.
    #[pyo3(signature = (regularization=None))]
    fn set_regularization(&mut self, regularization: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        crate::errors::guard(|| {
            let (code, value) = match crate::convert::regularization(regularization)? {
                Regularization::Damped { delta } => (1, delta),
                Regularization::Truncated { rel_tol } => (2, rel_tol),
                Regularization::Selective { threshold } => (3, threshold),
                Regularization::None { rcond_min } => (0, rcond_min),
            };
            self.apply(("set_regularization".into(), vec![code], vec![value], false))
        })
    }

    /// Pickling: the model, the constructor's arguments and the configuring calls.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py.import("opspace._native")?.getattr("_controller")?;
        let args = (
            Py::new(py, self.handle.share())?,
            self.args.clone(),
            self.steps.clone(),
        )
            .into_pyobject(py)?;
        Ok((ctor, args))
    }

    /// One control step: the joint torques Γ toward the target pose (and twist,
    /// acceleration `[v; ω]`, world axes); `extra` is added to Γ₀ before projection.
    #[pyo3(signature = (q, v, position, rotation, velocity=None, acceleration=None, extra=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        position: &Bound<'py, PyAny>,
        rotation: &Bound<'py, PyAny>,
        velocity: Option<&Bound<'py, PyAny>>,
        acceleration: Option<&Bound<'py, PyAny>>,
        extra: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.handle.model.dof();
            let (q, v) = (vec1(q, "q", self.handle.model.nq())?, vec1(v, "v", n)?);
            let t = target(position, Some(rotation), velocity, acceleration)?;
            let extra = match extra {
                Some(e) => Some(vec1(e, "extra", n)?),
                None => None,
            };
            let ctl = self
                .ctl
                .as_mut()
                .ok_or_else(|| crate::errors::Error::new_err("the controller was not made"))?;
            let tau = ctl
                .step_with(
                    &self.handle.model,
                    &mut self.data,
                    &q,
                    &v,
                    &t,
                    extra.as_deref(),
                )
                .map_err(map_err)?;
            Ok(to_np1(py, tau.as_slice()))
        })
    }

    /// Diagnostics of the last step (a `types.Diagnostics`: `d.position_error` or
    /// `d["position_error"]`).
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            let d = PyDict::new(py);
            if let Some(c) = &self.ctl {
                let g = c.diagnostics();
                d.set_item("position_error", g.position_error)?;
                d.set_item("orientation_error", g.orientation_error)?;
                d.set_item("lambda_rcond", g.lambda_rcond)?;
                d.set_item("max_mid_range_distance", g.max_mid_range_distance)?;
                d.set_item("mean_mid_range_distance", g.mean_mid_range_distance)?;
            }
            crate::convert::typed(d, "Diagnostics")
        })
    }
}
