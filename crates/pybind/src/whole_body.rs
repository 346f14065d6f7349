//! `opspace.WholeBodyController`: the QP controller of standing robots (actuation,
//! contacts, CoM / momentum / frame / posture tasks), sharing the model of the `Model`
//! it was made from.

use std::collections::HashMap;

use numpy::PyArray1;
use opspace::control::{Actuation, Contact, ControlLimits, Gains, Task, WholeBodyController};
use opspace::nalgebra::Vector3;
use opspace::Data;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{point, to_np1, vec1};
use crate::errors::map_err;
use crate::model::PyModel;

/// The whole-body controller of a standing robot: one QP per step over the joint
/// accelerations q̈ and the contact forces f,
///
///   minimize Σ w_k ‖J_k q̈ + J̇_k q̇ − a*_k‖² + ε_q‖q̈‖² + ε_f‖f‖²
///   subject to A q̈ + b + g = Sᵀτ + Σ J_cᵀ f (rows of the unactuated coordinates),
///   J_c q̈ + J̇_c q̇ = −k_c J_c q̇ for every active contact (k_c = 0 unless
///   `set_contact_damping`), a point's force in its friction pyramid (4 faces inscribed
///   in Coulomb's cone), a surface's wrench in the rectangle's contact wrench cone, the
///   effort limits on τ and the velocity and position limits as acceleration bounds.
///
/// `WholeBodyController(model, *, unactuated=None, actuated=None, effort_limits=None,
/// limits_dt=None)`: `unactuated` / `actuated` change the default actuation (every
/// coordinate but a free-flyer's) by joint or velocity-coordinate name (a name in
/// both is refused); `effort_limits` overrides the model's by coordinate name;
/// `limits_dt` (s, default 1e-3) is the control period the velocity and position
/// bounds look ahead.
///
/// `step(q, v)` returns the torque Sᵀτ (nv entries; exactly 0 on the unactuated
/// coordinates). Tasks of priority 0 are solved first, priority 1 after, keeping them;
/// frame and centre-of-mass tasks need a target before the first step. Contacts are
/// declared with `add_point_contact` / `add_surface_contact` and switched off and on
/// between steps with `set_contact_active` (a foot lifted) without reallocating. After
/// a failed step the accelerations, wrenches and task errors are NaN. Units SI; forces
/// and wrenches `[f; τ]` in world axes at the contact point. Not picklable (rebuild it
/// from its model and settings).
///
/// >>> w = opspace.WholeBodyController(model)
/// >>> w.add_surface_contact("left", "left_sole_link", 0.1, 0.06, friction=0.8)
/// >>> w.add_com_task("com", kp=100.0, kv=20.0)
/// >>> tau = w.step(q, v)
#[pyclass(name = "WholeBodyController", module = "opspace")]
pub struct PyWholeBody {
    handle: PyModel,
    data: Data,
    wbc: WholeBodyController,
}

fn gains(kp: f64, kv: f64) -> Gains {
    Gains {
        kp_position: kp,
        kv_position: kv,
        kp_orientation: kp,
        kv_orientation: kv,
    }
}

#[pymethods]
impl PyWholeBody {
    /// A controller of `model` with no contact and no task. `unactuated` and `actuated`
    /// override the default actuation (every coordinate but a free-flyer's) by joint or
    /// velocity-coordinate name; `effort_limits` overrides the model's by coordinate
    /// name; `limits_dt` is the control period the velocity and position bounds look
    /// ahead (s, default 1e-3).
    #[new]
    #[pyo3(signature = (model, *, unactuated=None, actuated=None, effort_limits=None, limits_dt=None))]
    fn new(
        model: &PyModel,
        unactuated: Option<Vec<String>>,
        actuated: Option<Vec<String>>,
        effort_limits: Option<HashMap<String, f64>>,
        #[pyo3(from_py_with = crate::args::limits_dt_opt)] limits_dt: Option<f64>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let m = &model.model;
            if let (Some(u), Some(a)) = (&unactuated, &actuated) {
                if let Some(both) = u.iter().find(|n| a.contains(n)) {
                    return Err(crate::errors::option_err(format!(
                        "'{both}' is both in unactuated and in actuated"
                    )));
                }
            }
            let mut wbc = WholeBodyController::new(m).map_err(map_err)?;
            let mut a = Actuation::from_model(m);
            if let Some(names) = &unactuated {
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                a = a.with_unactuated(m, &names).map_err(map_err)?;
            }
            if let Some(names) = &actuated {
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                a = a.with_actuated(m, &names).map_err(map_err)?;
            }
            wbc.set_actuation(m, a).map_err(map_err)?;
            let mut l = ControlLimits::from_model(m);
            let mut names: Vec<(String, f64)> =
                effort_limits.unwrap_or_default().into_iter().collect();
            names.sort_by(|a, b| a.0.cmp(&b.0));
            for (name, e) in names {
                let k = ControlLimits::coordinate(m, &name).map_err(map_err)?;
                if !wbc.actuation().is_actuated(k) {
                    return Err(crate::errors::option_err(format!(
                        "effort_limits: '{name}' has no motor (unactuated): it takes no torque to limit"
                    )));
                }
                l = l.with_effort(m, &name, e).map_err(map_err)?;
            }
            if let Some(dt) = limits_dt {
                l.dt = dt;
            }
            wbc.set_limits(m, l).map_err(map_err)?;
            Ok(Self {
                handle: model.share(),
                data: Data::new(m),
                wbc,
            })
        })
    }

    /// The velocity coordinates with a motor, by name.
    #[getter]
    fn actuated(&self) -> Vec<String> {
        let m = &self.handle.model;
        self.wbc
            .actuation()
            .actuated_indices()
            .iter()
            .map(|&k| m.velocity_name(k).to_string())
            .collect()
    }

    /// The selection matrix S (n_a × nv): τ = S Γ.
    fn selection_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        crate::convert::to_np2(py, &self.wbc.actuation().selection_matrix()).into_any()
    }

    /// Declares a point contact on `frame` (at `offset` in it) against a surface of world
    /// normal `normal` (default +z), friction μ, normal force within
    /// [min_normal_force, max_normal_force] N.
    #[pyo3(signature = (name, frame, friction=0.8, offset=None, normal=None, min_normal_force=0.0, max_normal_force=f64::INFINITY))]
    #[allow(clippy::too_many_arguments)]
    fn add_point_contact(
        &mut self,
        name: &str,
        frame: &str,
        #[pyo3(from_py_with = crate::args::friction)] friction: f64,
        offset: Option<&Bound<'_, PyAny>>,
        normal: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::args::min_normal_force)] min_normal_force: f64,
        #[pyo3(from_py_with = crate::args::max_normal_force)] max_normal_force: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let m = &self.handle.model;
            let p = point(m, frame, offset)?;
            let mut c =
                Contact::point(m, name, frame, p.offset.into(), friction).map_err(map_err)?;
            if let Some(n) = normal {
                let n = vec1(n, "normal", 3)?;
                c = c.with_normal([n[0], n[1], n[2]]).map_err(map_err)?;
            }
            c = c
                .with_normal_force_bounds(min_normal_force, max_normal_force)
                .map_err(map_err)?;
            self.wbc.add_contact(m, c).map_err(map_err)
        })
    }

    /// Declares a surface contact: the rectangle 2·half_length × 2·half_width in
    /// `frame`'s x–y plane centred at `offset`, normal the frame's z axis (a sole), its
    /// force a wrench in the rectangle's contact wrench cone (centre of pressure inside).
    #[pyo3(signature = (name, frame, half_length, half_width, friction=0.8, offset=None, min_normal_force=0.0, max_normal_force=f64::INFINITY))]
    #[allow(clippy::too_many_arguments)]
    fn add_surface_contact(
        &mut self,
        name: &str,
        frame: &str,
        #[pyo3(from_py_with = crate::args::half_length)] half_length: f64,
        #[pyo3(from_py_with = crate::args::half_width)] half_width: f64,
        #[pyo3(from_py_with = crate::args::friction)] friction: f64,
        offset: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::args::min_normal_force)] min_normal_force: f64,
        #[pyo3(from_py_with = crate::args::max_normal_force)] max_normal_force: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let m = &self.handle.model;
            let p = point(m, frame, offset)?;
            let c = Contact::surface(
                m,
                name,
                frame,
                p.offset.into(),
                half_length,
                half_width,
                friction,
            )
            .and_then(|c| c.with_normal_force_bounds(min_normal_force, max_normal_force))
            .map_err(map_err)?;
            self.wbc.add_contact(m, c).map_err(map_err)
        })
    }

    /// Removes a declared contact.
    fn remove_contact(&mut self, name: &str) -> PyResult<()> {
        self.wbc.remove_contact(name).map_err(map_err)
    }

    /// Switches a declared contact off (a foot lifted: its forces are 0) or on again.
    fn set_contact_active(&mut self, name: &str, active: bool) -> PyResult<()> {
        self.wbc.set_contact_active(name, active).map_err(map_err)
    }

    /// The declared contacts: name → whether active.
    #[getter]
    fn contacts(&self) -> HashMap<String, bool> {
        self.wbc
            .contacts()
            .map(|(c, a)| (c.name.clone(), a))
            .collect()
    }

    /// Adds a task on `frame`'s pose (or position only), PD `gains` (natural
    /// frequencies ω of position and orientation, critically damped: K_p = ω²,
    /// K_v = 2ω), `weight` in (0, 1e8], `priority` 0 or 1.
    #[pyo3(signature = (name, frame, position_only=false, offset=None, gains=(20.0, 20.0), weight=1.0, priority=0))]
    #[allow(clippy::too_many_arguments)]
    fn add_frame_task(
        &mut self,
        name: &str,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::args::gains)] gains: (f64, f64),
        #[pyo3(from_py_with = crate::args::weight)] weight: f64,
        priority: usize,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            for (what, w) in [("position", gains.0), ("orientation", gains.1)] {
                if !(w.is_finite() && (0.0..=1e5).contains(&w)) {
                    return Err(crate::errors::option_err(format!(
                        "task '{name}': the {what} gain ω = {} rad/s must be in [0, 1e5]",
                        opspace::error::short(w)
                    )));
                }
            }
            let m = &self.handle.model;
            let p = point(m, frame, offset)?;
            let task = if position_only {
                Task::position(p)
            } else {
                Task::pose(p)
            };
            self.wbc
                .add_frame_task(
                    m,
                    name,
                    task,
                    Gains::critically_damped(gains.0, gains.1),
                    weight,
                    priority,
                )
                .map_err(map_err)
        })
    }

    /// Sets a frame task's target pose (rotation default identity), twist and
    /// acceleration ([v; ω], world axes).
    #[pyo3(signature = (name, position, rotation=None, velocity=None, acceleration=None))]
    fn set_frame_target(
        &mut self,
        name: &str,
        position: &Bound<'_, PyAny>,
        rotation: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let t = crate::controller::target(position, rotation, velocity, acceleration)?;
            self.wbc.set_frame_target(name, &t).map_err(map_err)
        })
    }

    /// Adds a centre-of-mass task with PD gains K_p (1/s²), K_v (1/s).
    #[pyo3(signature = (name, kp=100.0, kv=20.0, weight=1.0, priority=0))]
    fn add_com_task(
        &mut self,
        name: &str,
        #[pyo3(from_py_with = crate::args::kp)] kp: f64,
        #[pyo3(from_py_with = crate::args::kv)] kv: f64,
        #[pyo3(from_py_with = crate::args::weight)] weight: f64,
        priority: usize,
    ) -> PyResult<()> {
        self.wbc
            .add_com_task(name, kp, kv, weight, priority)
            .map_err(map_err)
    }

    /// Sets a centre-of-mass task's target position (and velocity, acceleration).
    #[pyo3(signature = (name, position, velocity=None, acceleration=None))]
    fn set_com_target(
        &mut self,
        name: &str,
        position: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let three = |x: Option<&Bound<'_, PyAny>>, n: &str| -> PyResult<Vector3<f64>> {
                Ok(match x {
                    Some(x) => Vector3::from_column_slice(&vec1(x, n, 3)?),
                    None => Vector3::zeros(),
                })
            };
            self.wbc
                .set_com_target(
                    name,
                    three(Some(position), "position")?,
                    three(velocity, "velocity")?,
                    three(acceleration, "acceleration")?,
                )
                .map_err(map_err)
        })
    }

    /// Adds a centroidal angular-momentum task: its rate is asked to be K_v (k_d − k).
    #[pyo3(signature = (name, kv=10.0, weight=1.0, priority=0))]
    fn add_angular_momentum_task(
        &mut self,
        name: &str,
        #[pyo3(from_py_with = crate::args::kv)] kv: f64,
        #[pyo3(from_py_with = crate::args::weight)] weight: f64,
        priority: usize,
    ) -> PyResult<()> {
        self.wbc
            .add_angular_momentum_task(name, kv, weight, priority)
            .map_err(map_err)
    }

    /// Adds a posture task on every actuated one-axis joint toward the configuration
    /// `reference` (nq entries), PD gains K_p, K_v.
    #[pyo3(signature = (name, reference, kp=10.0, kv=6.0, weight=1e-3, priority=0))]
    fn add_posture_task(
        &mut self,
        name: &str,
        reference: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::kp)] kp: f64,
        #[pyo3(from_py_with = crate::args::kv)] kv: f64,
        #[pyo3(from_py_with = crate::args::weight)] weight: f64,
        priority: usize,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let m = &self.handle.model;
            let r = vec1(reference, "reference", m.nq())?;
            self.wbc
                .add_posture_task(m, name, &r, kp, kv, weight, priority)
                .map_err(map_err)
        })
    }

    /// Sets a posture task's reference configuration (nq entries).
    fn set_posture_reference(&mut self, name: &str, reference: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let m = &self.handle.model;
            let r = vec1(reference, "reference", m.nq())?;
            self.wbc.set_posture_reference(m, name, &r).map_err(map_err)
        })
    }

    /// Sets a task's weight.
    fn set_task_weight(
        &mut self,
        name: &str,
        #[pyo3(from_py_with = crate::args::weight)] weight: f64,
    ) -> PyResult<()> {
        self.wbc.set_task_weight(name, weight).map_err(map_err)
    }

    /// Sets a task's PD gains as K_p (1/s²) and K_v (1/s) themselves (a frame task's
    /// position and orientation alike; `add_frame_task`'s `gains` are natural
    /// frequencies ω, K_p = ω², K_v = 2ω).
    fn set_task_gains(
        &mut self,
        name: &str,
        #[pyo3(from_py_with = crate::args::kp)] kp: f64,
        #[pyo3(from_py_with = crate::args::kv)] kv: f64,
    ) -> PyResult<()> {
        self.wbc
            .set_task_gains(name, gains(kp, kv))
            .map_err(map_err)
    }

    /// Sets K_c ≥ 0 (1/s): active contacts are asked J_c q̈ + J̇_c q̇ = −K_c J_c q̇
    /// (default 0).
    fn set_contact_damping(
        &mut self,
        #[pyo3(from_py_with = crate::args::kc)] kc: f64,
    ) -> PyResult<()> {
        self.wbc.set_contact_damping(kc).map_err(map_err)
    }

    /// Sets an angular-momentum task's desired centroidal angular momentum (kg·m²/s,
    /// world axes; default 0).
    fn set_angular_momentum_target(&mut self, name: &str, k: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let k = vec1(k, "k", 3)?;
            self.wbc
                .set_angular_momentum_target(name, Vector3::new(k[0], k[1], k[2]))
                .map_err(map_err)
        })
    }

    /// A whole-body controller holds compiled per-step workspaces and does not pickle.
    fn __reduce__(&self) -> PyResult<()> {
        Err(crate::errors::type_err(
            "a WholeBodyController does not pickle: rebuild it from its model (which pickles) and its contacts and tasks",
        ))
    }

    /// Removes a task.
    fn remove_task(&mut self, name: &str) -> PyResult<()> {
        self.wbc.remove_task(name).map_err(map_err)
    }

    /// The tasks' names, in the order they were added.
    #[getter]
    fn tasks(&self) -> Vec<String> {
        self.wbc.task_names().map(str::to_string).collect()
    }

    /// Sets the regularization ε_q (on ‖q̈‖², default 1e-6) and ε_f (on ‖f‖², N⁻²,
    /// default 1e-8), each in [1e-12, 1]. ε_f biases the centre of mass's acceleration
    /// by about −ε_f M² g / w_com.
    fn set_regularization(
        &mut self,
        #[pyo3(from_py_with = crate::args::acceleration)] acceleration: f64,
        #[pyo3(from_py_with = crate::args::force)] force: f64,
    ) -> PyResult<()> {
        self.wbc
            .set_regularization(acceleration, force)
            .map_err(map_err)
    }

    /// One control step at (q, v): the torque Sᵀτ (nv entries, 0 on unactuated
    /// coordinates).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let m = &self.handle.model;
            let inputs = vec1(q, "q", m.nq()).and_then(|q| Ok((q, vec1(v, "v", m.dof())?)));
            let (q, v) = inputs.inspect_err(|_| self.wbc.clear_outputs())?;
            let tau = self.wbc.step(m, &mut self.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, tau.as_slice()))
        })
    }

    /// The last step's joint accelerations q̈ (nv).
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.wbc.acceleration())
    }

    /// The last step's contact wrenches: name → [f; τ] (6,) at the contact point, world
    /// axes (zeros when inactive).
    fn contact_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (c, _) in self.wbc.contacts() {
            let w = self.wbc.contact_wrench(&c.name).map_err(map_err)?;
            d.set_item(&c.name, to_np1(py, w.as_slice()))?;
        }
        Ok(d)
    }

    /// The last step's centre of pressure of a surface contact, (x, y) in its frame
    /// relative to its centre; None for a point contact or without normal force.
    fn center_of_pressure(&self, name: &str) -> PyResult<Option<(f64, f64)>> {
        Ok(self
            .wbc
            .center_of_pressure(name)
            .map_err(map_err)?
            .map(|[x, y]| (x, y)))
    }

    /// The last step's error norm of a task (m, rad, kg·m²/s; NaN before a step).
    fn task_error(&self, name: &str) -> PyResult<f64> {
        self.wbc.task_error(name).map_err(map_err)
    }
}

/// The macro/mini analysis with contacts held (a standing robot's hand, its feet on the
/// ground): `Λ_c = (J A_c⁻¹ Jᵀ)⁻¹` with `A_c⁻¹ = A⁻¹ − A⁻¹J_cᵀ(J_c A⁻¹ J_cᵀ)⁻¹J_c A⁻¹`,
/// the mini's `Λ_m` (the subtree of `first_mini_joint`), `Λ̄_C = J(A_c⁻¹ −
/// diag(0, A₂₂⁻¹))Jᵀ` and Theorem 1's ratios and lower bounds. `contacts`: (frame,
/// "point" | "surface") pairs, held by 3 or 6 rows. Returns a dict: `lambda_c`,
/// `lambda_o` (without contacts), `lambda_m`, `lambda_bar_c`, `a_c_inv`, `eig_c`,
/// `eig_m`, `ratios`, `lower_bounds`, `lambda_bar_c_norm`, `eq5_residual`.
#[pyfunction]
#[pyo3(signature = (model, q, frame, first_mini_joint, contacts, position_only=false, offset=None))]
#[allow(clippy::too_many_arguments)]
pub fn contact_macro_mini<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: &Bound<'py, PyAny>,
    frame: &str,
    first_mini_joint: &str,
    contacts: Vec<(String, String)>,
    position_only: bool,
    offset: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    crate::errors::guard(|| {
        use opspace::control::{ContactMacroMini, Split};
        let m = &model.model;
        let q = vec1(q, "q", m.nq())?;
        let p = point(m, frame, offset)?;
        let task = if position_only {
            Task::position(p)
        } else {
            Task::pose(p)
        };
        let mut held = Vec::new();
        for (i, (f, kind)) in contacts.iter().enumerate() {
            let name = f.clone();
            let c = match kind.as_str() {
                "point" => Contact::point(m, &name, f, [0.0; 3], 1.0),
                // The rectangle's size does not enter the inertia (only the six rows do).
                "surface" => Contact::surface(m, &name, f, [0.0; 3], 0.1, 0.1, 1.0),
                other => {
                    return Err(crate::errors::option_err(format!(
                        "contact {i} ('{f}'): kind '{other}', expected 'point' or 'surface'"
                    )))
                }
            }
            .map_err(map_err)?;
            held.push(c);
        }
        let mm = ContactMacroMini::new(m, task, Split::Joint(first_mini_joint.into()), held)
            .map_err(map_err)?;
        let mut data = Data::new(m);
        let a = mm.analyze(m, &mut data, &q).map_err(map_err)?;
        let d = PyDict::new(py);
        let np2 = |x: &opspace::nalgebra::DMatrix<f64>| crate::convert::to_np2(py, x);
        d.set_item("lambda_c", np2(&a.lambda_c))?;
        d.set_item("lambda_o", np2(&a.lambda_o))?;
        d.set_item("lambda_m", np2(&a.lambda_m))?;
        d.set_item("lambda_bar_c", np2(&a.lambda_bar_c))?;
        d.set_item("a_c_inv", np2(&a.a_c_inv))?;
        d.set_item("eig_c", to_np1(py, &a.eig_c))?;
        d.set_item("eig_m", to_np1(py, &a.eig_m))?;
        d.set_item("ratios", to_np1(py, &a.ratios))?;
        d.set_item("lower_bounds", to_np1(py, &a.lower_bounds))?;
        d.set_item("lambda_bar_c_norm", a.lambda_bar_c_norm)?;
        d.set_item("eq5_residual", a.eq5_residual)?;
        Ok(d)
    })
}
