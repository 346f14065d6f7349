//! Whole-body control of a standing robot: one QP over the joint accelerations and the
//! contact forces, `x = [q̈; f]`, each step (docs/control.md, "Standing robots").
//!
//! ```text
//! minimize    Σₖ wₖ ‖Jₖ q̈ + J̇ₖq̇ − aₖ*‖² + ε_q ‖q̈‖² + ε_f ‖f‖²
//! subject to  (A q̈ + b + g − J_fᵀ f)ᵢ = 0               unactuated coordinates i
//!             J_c q̈ + J̇_c q̇ = −k_c J_c q̇                active contacts
//!             points' forces in their friction pyramids, surfaces' wrenches in
//!             their wrench cones, f_n ≥ f_min              (see super::contact)
//!             |τᵢ| ≤ τᵢ,max,  τ = S (A q̈ + b + g − J_fᵀ f)  actuated coordinates
//!             velocity and position bounds on q̈ᵢ        (super::limits::acceleration_bounds)
//! ```
//!
//! The tasks `k` are frame poses (positions, orientations: any rows of a [`Task`]), the
//! centre of mass, the centroidal angular momentum and a posture, each a PD law
//! `a* = a_d + K_v (ẋ_d − ẋ) + K_p (x_d − x)` with a weight `w`. Tasks of priority 0 are
//! solved first; tasks of priority 1, when there are any, are then solved keeping the
//! priority-0 task accelerations (within a band), as the limits' two levels do
//! ([`super::limits`]). The torque returned is `Sᵀ τ`: exactly zero on the unactuated
//! coordinates ([`Actuation`]).
//!
//! Contacts are declared at set-up ([`WholeBodyController::add_contact`] sizes the QP);
//! [`WholeBodyController::set_contact_active`] switches one off (a foot lifted) and on
//! again between steps without allocating: an inactive contact's forces appear in no
//! constraint and are zero.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use super::actuation::Actuation;
use super::contact::{tangents, wrench_cone, Contact, ContactShape};
use super::controller::{check_gains, check_target, Gains, Target};
use super::limits::{conflict_list, ControlLimits};
use super::null_space_objective::check_gain;
use super::task::Task;
use crate::algorithms::centroidal::centroidal_after_bias_sweep;
use crate::algorithms::crba::crba_from_inertias;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{
    bias_acceleration_unchecked, jacobian_unchecked, op_point_unchecked, ReferenceFrame,
};
use crate::algorithms::kinematics::fk_inertias_unchecked;
use crate::algorithms::rnea::bias_gravity_sweep;
use crate::error::{check_vector, Error, Result};
use crate::math::dense::dot;
use crate::math::qp::{Constraints, QpFailure, QpSolver};
use crate::math::spatial::rotation_log;
use crate::model::Model;

/// What a task controls.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskKind {
    /// Rows of a frame's pose (`[p; θ]` in world axes, as [`Task`]).
    Frame(Task),
    /// The centre of mass (3 rows, world axes).
    CenterOfMass,
    /// The centroidal angular momentum (3 rows; its rate is asked to be
    /// `K_v (k_d − k)`).
    AngularMomentum,
    /// These velocity coordinates' positions (one-axis joints).
    Posture(Vec<usize>),
}

/// A task of the whole-body controller.
#[derive(Debug, Clone)]
struct WbTask {
    name: String,
    kind: TaskKind,
    weight: f64,
    priority: usize,
    gains: Gains,
    /// Frame tasks: the pose target; CoM: position, velocity, acceleration in its first
    /// three entries; angular momentum: the desired momentum in `velocity[3..]`.
    target: Target,
    /// Posture: the reference position of each coordinate (NaN where none).
    reference: Vec<f64>,
    /// The task's rows of `J` (m × n) and `a* − J̇q̇`.
    j: DMatrix<f64>,
    /// A frame task's whole 6 × n Jacobian (0 × 0 for the others).
    j6: DMatrix<f64>,
    r: Vec<f64>,
    /// The position error's norm at the last step.
    error: f64,
    /// `false` for a frame or centre-of-mass task until its target is set.
    has_target: bool,
}

impl WbTask {
    fn dim(&self) -> usize {
        self.r.len()
    }
}

/// A declared contact and its per-step kinematics.
#[derive(Debug, Clone)]
struct Slot {
    contact: Contact,
    active: bool,
    /// The first of its force variables in `x` (after the `n` accelerations).
    var: usize,
    /// Its 6 × n Jacobian (world axes at the contact point).
    j: DMatrix<f64>,
    jd: Vector6<f64>,
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
    /// The wrench `[f; τ]` at the contact point in world axes, after a step.
    wrench: Vector6<f64>,
}

/// What an equality row of the QP is (for the error of dependent rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EqRow {
    Contact(usize),
    Unactuated(usize),
}

/// What a constraint row of the QP is (for the error of an infeasible step).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Row {
    Effort(usize, bool),
    Bound(usize, bool),
    Friction(usize),
    NormalMax(usize),
    Band,
}

/// The whole-body controller: build, declare contacts and tasks, then
/// [`WholeBodyController::step`] allocates nothing.
#[derive(Debug, Clone)]
pub struct WholeBodyController {
    n: usize,
    actuation: Actuation,
    limits: ControlLimits,
    contacts: Vec<Slot>,
    tasks: Vec<WbTask>,
    /// `ε_q`, `ε_f`.
    regularization: [f64; 2],
    /// `k_c`: the contacts' velocity damping (1/s).
    contact_damping: f64,
    nvar: usize,
    solver: QpSolver,
    hess: DMatrix<f64>,
    lin: Vec<f64>,
    eq: Constraints,
    ineq: Constraints,
    tags: Vec<Row>,
    /// What each equality row holds: a contact's (index) or an unactuated coordinate's.
    eq_tags: Vec<EqRow>,
    /// `J_fᵀ` (n × force variables): the generalized force of each force variable.
    jf: DMatrix<f64>,
    b: Vec<f64>,
    g: Vec<f64>,
    x: Vec<f64>,
    tau: DVector<f64>,
    iterations: usize,
    level2: bool,
}

/// The largest task weight.
pub const MAX_WEIGHT: f64 = 1e8;

impl WholeBodyController {
    /// A controller of `model` with its default actuation ([`Actuation::from_model`]),
    /// the model's limits ([`ControlLimits::from_model`]), no contact and no task.
    pub fn new(model: &Model) -> Result<Self> {
        let n = model.dof();
        let limits = ControlLimits::from_model(model);
        limits.check(model)?;
        let mut w = Self {
            n,
            actuation: Actuation::from_model(model),
            limits,
            contacts: Vec::new(),
            tasks: Vec::new(),
            regularization: [1e-6, 1e-8],
            contact_damping: 0.0,
            nvar: n,
            solver: QpSolver::new(n, 0),
            hess: DMatrix::zeros(0, 0),
            lin: Vec::new(),
            eq: Constraints::with_capacity(0, n),
            ineq: Constraints::with_capacity(0, n),
            tags: Vec::new(),
            eq_tags: Vec::new(),
            jf: DMatrix::zeros(n, 0),
            b: vec![0.0; n],
            g: vec![0.0; n],
            x: Vec::new(),
            tau: DVector::zeros(n),
            iterations: 0,
            level2: true,
        };
        w.allocate();
        Ok(w)
    }

    /// Sizes the QP for the declared contacts and tasks (set-up only).
    fn allocate(&mut self) {
        let n = self.n;
        let mut nf = 0;
        for s in &mut self.contacts {
            s.var = n + nf;
            nf += s.contact.force_variables();
        }
        let nvar = n + nf;
        let contact_rows: usize = self.contacts.iter().map(|s| s.contact.rows()).sum();
        let friction_rows: usize = self
            .contacts
            .iter()
            .map(|s| match s.contact.shape {
                ContactShape::Point { .. } => 6,
                ContactShape::Surface { .. } => 18,
            })
            .sum();
        let band_rows: usize = 2 * self
            .tasks
            .iter()
            .filter(|t| t.priority == 0)
            .map(|t| t.dim())
            .sum::<usize>();
        let ineq_rows = 4 * n + friction_rows + band_rows;
        let eq_rows = n + contact_rows;
        self.nvar = nvar;
        self.solver = QpSolver::new(nvar, ineq_rows);
        self.hess = DMatrix::zeros(nvar, nvar);
        self.lin = vec![0.0; nvar];
        self.eq = Constraints::with_capacity(eq_rows, nvar);
        self.ineq = Constraints::with_capacity(ineq_rows, nvar);
        self.tags = Vec::with_capacity(ineq_rows);
        self.eq_tags = Vec::with_capacity(eq_rows);
        self.jf = DMatrix::zeros(n, nf);
        self.x = vec![0.0; nvar];
    }

    /// The actuation (which coordinates have motors).
    pub fn actuation(&self) -> &Actuation {
        &self.actuation
    }

    /// Sets which coordinates have motors.
    pub fn set_actuation(&mut self, model: &Model, actuation: Actuation) -> Result<()> {
        self.check_model(model)?;
        actuation.check(model)?;
        self.actuation = actuation;
        Ok(())
    }

    /// The limits kept (effort on the actuated coordinates, velocity, position).
    pub fn limits(&self) -> &ControlLimits {
        &self.limits
    }

    /// Sets the limits kept.
    pub fn set_limits(&mut self, model: &Model, limits: ControlLimits) -> Result<()> {
        self.check_model(model)?;
        limits.check(model)?;
        self.limits = limits;
        Ok(())
    }

    /// Sets `ε_q` (on `‖q̈‖²`, default 1e-6) and `ε_f` (on `‖f‖²`, N⁻², default 1e-8):
    /// each in `[1e-12, 1]`. Both keep the QP strictly convex; `ε_f` also spreads the
    /// load between contacts, and biases the centre of mass's acceleration by about
    /// `−ε_f M² g / w` (`M` the robot's mass, `w` the CoM task's weight: 0.01 m/s² on
    /// Talos at the default, 0.4 m/s² at 1e-5).
    pub fn set_regularization(&mut self, acceleration: f64, force: f64) -> Result<()> {
        for (name, x) in [("acceleration", acceleration), ("force", force)] {
            if !(x.is_finite() && (1e-12..=1.0).contains(&x)) {
                return Err(Error::InvalidState {
                    what: format!("the {name} regularization is {x}: it must be in [1e-12, 1]"),
                });
            }
        }
        self.regularization = [acceleration, force];
        Ok(())
    }

    /// Sets `k_c ≥ 0`, the contacts' velocity damping: active contacts are asked
    /// `J_c q̈ + J̇_c q̇ = −k_c J_c q̇` (default 0).
    pub fn set_contact_damping(&mut self, kc: f64) -> Result<()> {
        check_gain(kc, || "the contact damping".into())?;
        self.contact_damping = kc;
        Ok(())
    }

    fn check_model(&self, model: &Model) -> Result<()> {
        if model.dof() != self.n {
            return Err(Error::Dimension {
                argument: "model",
                expected: format!("the controller's model ({} DoF)", self.n),
                actual: format!("{} DoF", model.dof()),
            });
        }
        Ok(())
    }

    fn contact_index(&self, name: &str) -> Result<usize> {
        self.contacts
            .iter()
            .position(|s| s.contact.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "contact",
                name: name.to_string(),
            })
    }

    fn task_index(&self, name: &str) -> Result<usize> {
        self.tasks
            .iter()
            .position(|t| t.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "task",
                name: name.to_string(),
            })
    }

    /// Declares a contact, active (set-up: resizes the QP).
    pub fn add_contact(&mut self, model: &Model, contact: Contact) -> Result<()> {
        self.check_model(model)?;
        contact.check()?;
        if contact.point.frame >= model.frames().len() {
            return Err(Error::UnknownName {
                kind: "frame",
                name: format!("#{}", contact.point.frame),
            });
        }
        if self.contact_index(&contact.name).is_ok() {
            return Err(Error::InvalidState {
                what: format!("a contact named '{}' is already declared", contact.name),
            });
        }
        if self.contacts.len() >= 16 {
            return Err(Error::InvalidState {
                what: "at most 16 contacts can be declared".into(),
            });
        }
        self.contacts.push(Slot {
            contact,
            active: true,
            var: 0,
            j: DMatrix::zeros(6, self.n),
            jd: Vector6::zeros(),
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
            wrench: Vector6::zeros(),
        });
        self.allocate();
        Ok(())
    }

    /// Removes a declared contact (set-up: resizes the QP).
    pub fn remove_contact(&mut self, name: &str) -> Result<()> {
        let i = self.contact_index(name)?;
        self.contacts.remove(i);
        self.allocate();
        Ok(())
    }

    /// Switches a declared contact on or off between steps (no allocation).
    pub fn set_contact_active(&mut self, name: &str, active: bool) -> Result<()> {
        let i = self.contact_index(name)?;
        self.contacts[i].active = active;
        if !active {
            self.contacts[i].wrench = Vector6::zeros();
        }
        Ok(())
    }

    /// The declared contacts and whether each is active.
    pub fn contacts(&self) -> impl ExactSizeIterator<Item = (&Contact, bool)> + '_ {
        self.contacts.iter().map(|s| (&s.contact, s.active))
    }

    /// The last step's wrench of contact `name` at its point, `[f; τ]` in world axes
    /// (zero when inactive).
    pub fn contact_wrench(&self, name: &str) -> Result<Vector6<f64>> {
        Ok(self.contacts[self.contact_index(name)?].wrench)
    }

    /// The last step's force variables of contact `name` (world axes): the force of a
    /// point contact (3 entries), the wrench `[f; τ]` of a surface at its centre (6).
    pub fn contact_force_variables(&self, name: &str) -> Result<&[f64]> {
        let s = &self.contacts[self.contact_index(name)?];
        Ok(&self.x[s.var..s.var + s.contact.force_variables()])
    }

    /// The last step's centre of pressure of surface contact `name`, in its frame's `x–y`
    /// plane relative to its centre (`None` for a point contact or without normal force).
    pub fn center_of_pressure(&self, name: &str) -> Result<Option<[f64; 2]>> {
        let s = &self.contacts[self.contact_index(name)?];
        if !matches!(s.contact.shape, ContactShape::Surface { .. }) {
            return Ok(None);
        }
        let f = s.rot.transpose() * s.wrench.fixed_rows::<3>(0);
        let t = s.rot.transpose() * s.wrench.fixed_rows::<3>(3);
        if f.z <= 0.0 {
            return Ok(None);
        }
        Ok(Some([-t.y / f.z, t.x / f.z]))
    }

    fn add_task(
        &mut self,
        name: &str,
        kind: TaskKind,
        m: usize,
        gains: Gains,
        weight: f64,
        priority: usize,
    ) -> Result<()> {
        if name.is_empty() {
            return Err(Error::InvalidState {
                what: "a task needs a name".into(),
            });
        }
        if self.task_index(name).is_ok() {
            return Err(Error::InvalidState {
                what: format!("a task named '{name}' is already declared"),
            });
        }
        check_weight(name, weight)?;
        if priority > 1 {
            return Err(Error::InvalidState {
                what: format!("task '{name}': priority {priority}: it must be 0 or 1"),
            });
        }
        check_gains(&gains)?;
        let kind_frame = matches!(kind, TaskKind::Frame(_));
        let needs_target = matches!(kind, TaskKind::Frame(_) | TaskKind::CenterOfMass);
        self.tasks.push(WbTask {
            name: name.to_string(),
            kind,
            weight,
            priority,
            gains,
            target: Target::at_rest(Vector3::zeros(), Matrix3::identity()),
            reference: vec![f64::NAN; self.n],
            j: DMatrix::zeros(m, self.n),
            j6: match kind_frame {
                true => DMatrix::zeros(6, self.n),
                false => DMatrix::zeros(0, 0),
            },
            r: vec![0.0; m],
            error: f64::NAN,
            has_target: !needs_target,
        });
        self.allocate();
        Ok(())
    }

    /// Adds a frame task (set-up): `task`'s rows of the pose of its point, PD `gains`,
    /// `weight` in `(0, 1e8]`, `priority` 0 or 1. Its target must be set
    /// ([`Self::set_frame_target`]) before the next step, which otherwise fails naming
    /// the task; the rows the task does not control of a target are ignored.
    pub fn add_frame_task(
        &mut self,
        model: &Model,
        name: &str,
        task: Task,
        gains: Gains,
        weight: f64,
        priority: usize,
    ) -> Result<()> {
        self.check_model(model)?;
        if task.point().frame >= model.frames().len() {
            return Err(Error::UnknownName {
                kind: "frame",
                name: format!("#{}", task.point().frame),
            });
        }
        let m = task.dim();
        self.add_task(name, TaskKind::Frame(task), m, gains, weight, priority)
    }

    /// Adds a centre-of-mass task (set-up) with PD gains `kp`, `kv`; its target must be
    /// set ([`Self::set_com_target`]) before the next step.
    pub fn add_com_task(
        &mut self,
        name: &str,
        kp: f64,
        kv: f64,
        weight: f64,
        priority: usize,
    ) -> Result<()> {
        let gains = Gains {
            kp_position: kp,
            kv_position: kv,
            ..Gains::default()
        };
        self.add_task(name, TaskKind::CenterOfMass, 3, gains, weight, priority)
    }

    /// Adds a centroidal angular-momentum task (set-up): its rate is asked to be
    /// `kv (k_d − k)`, `k_d = 0` until [`Self::set_angular_momentum_target`].
    pub fn add_angular_momentum_task(
        &mut self,
        name: &str,
        kv: f64,
        weight: f64,
        priority: usize,
    ) -> Result<()> {
        let gains = Gains {
            kp_position: 0.0,
            kv_position: kv,
            ..Gains::default()
        };
        self.add_task(name, TaskKind::AngularMomentum, 3, gains, weight, priority)
    }

    /// Adds a posture task (set-up) on every actuated one-axis joint, toward the
    /// configuration `reference` (`nq` entries), PD gains `kp`, `kv`.
    pub fn add_posture_task(
        &mut self,
        model: &Model,
        name: &str,
        reference: &[f64],
        kp: f64,
        kv: f64,
        weight: f64,
        priority: usize,
    ) -> Result<()> {
        self.check_model(model)?;
        model.check_q(reference)?;
        let coords: Vec<usize> = (0..self.n)
            .filter(|&k| {
                self.actuation.is_actuated(k) && model.joint_position(reference, k).is_some()
            })
            .collect();
        if coords.is_empty() {
            return Err(Error::InvalidState {
                what: format!("posture task '{name}': the model has no actuated one-axis joint"),
            });
        }
        let m = coords.len();
        let gains = Gains {
            kp_position: kp,
            kv_position: kv,
            ..Gains::default()
        };
        self.add_task(name, TaskKind::Posture(coords), m, gains, weight, priority)?;
        self.set_posture_reference(model, name, reference)
    }

    /// Removes a task (set-up).
    pub fn remove_task(&mut self, name: &str) -> Result<()> {
        let i = self.task_index(name)?;
        self.tasks.remove(i);
        self.allocate();
        Ok(())
    }

    /// The tasks' names, in the order they were added.
    pub fn task_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.tasks.iter().map(|t| t.name.as_str())
    }

    /// Sets a task's weight (between steps).
    pub fn set_task_weight(&mut self, name: &str, weight: f64) -> Result<()> {
        check_weight(name, weight)?;
        let i = self.task_index(name)?;
        self.tasks[i].weight = weight;
        Ok(())
    }

    /// Sets a task's PD gains (a frame task's four; the others read `kp_position` and
    /// `kv_position`).
    pub fn set_task_gains(&mut self, name: &str, gains: Gains) -> Result<()> {
        check_gains(&gains)?;
        let i = self.task_index(name)?;
        self.tasks[i].gains = gains;
        Ok(())
    }

    /// Sets a frame task's target.
    pub fn set_frame_target(&mut self, name: &str, target: &Target) -> Result<()> {
        check_target(target)?;
        let i = self.task_index(name)?;
        if !matches!(self.tasks[i].kind, TaskKind::Frame(_)) {
            return Err(wrong_kind(name, "a frame task"));
        }
        self.tasks[i].target = *target;
        self.tasks[i].has_target = true;
        Ok(())
    }

    /// Sets a centre-of-mass task's target position, velocity and acceleration.
    pub fn set_com_target(
        &mut self,
        name: &str,
        position: Vector3<f64>,
        velocity: Vector3<f64>,
        acceleration: Vector3<f64>,
    ) -> Result<()> {
        let i = self.task_index(name)?;
        if self.tasks[i].kind != TaskKind::CenterOfMass {
            return Err(wrong_kind(name, "a centre-of-mass task"));
        }
        let mut t = Target::at_rest(position, Matrix3::identity());
        t.velocity.fixed_rows_mut::<3>(0).copy_from(&velocity);
        t.acceleration
            .fixed_rows_mut::<3>(0)
            .copy_from(&acceleration);
        check_target(&t)?;
        self.tasks[i].target = t;
        self.tasks[i].has_target = true;
        Ok(())
    }

    /// Sets an angular-momentum task's desired momentum (kg·m²/s, world axes).
    pub fn set_angular_momentum_target(&mut self, name: &str, k: Vector3<f64>) -> Result<()> {
        let i = self.task_index(name)?;
        if self.tasks[i].kind != TaskKind::AngularMomentum {
            return Err(wrong_kind(name, "an angular-momentum task"));
        }
        let mut t = Target::at_rest(Vector3::zeros(), Matrix3::identity());
        t.velocity.fixed_rows_mut::<3>(3).copy_from(&k);
        check_target(&t)?;
        self.tasks[i].target = t;
        Ok(())
    }

    /// Sets a posture task's reference configuration (`nq` entries).
    pub fn set_posture_reference(
        &mut self,
        model: &Model,
        name: &str,
        reference: &[f64],
    ) -> Result<()> {
        self.check_model(model)?;
        model.check_q(reference)?;
        let i = self.task_index(name)?;
        let TaskKind::Posture(coords) = &self.tasks[i].kind else {
            return Err(wrong_kind(name, "a posture task"));
        };
        let coords = coords.clone();
        for k in coords {
            self.tasks[i].reference[k] = model.joint_position(reference, k).unwrap_or(0.0);
        }
        Ok(())
    }

    /// The last step's position error of task `name` (m, rad or kg·m²/s: the norm of its
    /// error; NaN before a step).
    pub fn task_error(&self, name: &str) -> Result<f64> {
        Ok(self.tasks[self.task_index(name)?].error)
    }

    /// The last step's joint accelerations `q̈` (length n).
    pub fn acceleration(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// The last step's torque `Sᵀ τ` (length n, zero on unactuated coordinates).
    pub fn torque(&self) -> &DVector<f64> {
        &self.tau
    }

    /// The last step's QP size: `(variables, equality rows, inequality rows)`.
    pub fn qp_size(&self) -> (usize, usize, usize) {
        (self.nvar, self.eq.len(), self.ineq.len())
    }

    /// The active-set changes of the last step's QP solves.
    pub fn qp_iterations(&self) -> usize {
        self.iterations
    }

    /// `false` when the last step kept the priority-0 solution because the priority-1
    /// problem was degenerate.
    pub fn level2_solved(&self) -> bool {
        self.level2
    }

    /// Sets the outputs (torque, accelerations, wrenches, task errors) to NaN, as a failed
    /// step leaves them (a caller whose inputs fail its own checks calls it too).
    pub fn clear_outputs(&mut self) {
        self.tau.fill(f64::NAN);
        self.x.fill(f64::NAN);
        for s in &mut self.contacts {
            s.wrench = Vector6::repeat(f64::NAN);
        }
        for t in &mut self.tasks {
            t.error = f64::NAN;
        }
    }

    /// One control step at `(q, q̇)`: returns `Sᵀ τ` (length `nv`, zero on the
    /// unactuated coordinates). After a step that fails, the accelerations, the
    /// wrenches, the centres of pressure and the task errors are NaN. No allocation.
    pub fn step(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<&DVector<f64>> {
        // Nothing of a previous step survives a failed one.
        self.clear_outputs();
        self.check_model(model)?;
        data.check(model)?;
        model.check_q(q)?;
        check_vector("v", v, self.n)?;
        if let Some(t) = self.tasks.iter().find(|t| !t.has_target) {
            return Err(Error::InvalidState {
                what: format!(
                    "task '{}' has no target yet: set it (set_frame_target, set_com_target) before the first step",
                    t.name
                ),
            });
        }
        for s in self.contacts.iter_mut().filter(|s| !s.active) {
            s.wrench = Vector6::zeros();
        }
        let n = self.n;
        // A, b, g, the body velocities.
        fk_inertias_unchecked(model, data, q);
        crba_from_inertias(model, data);
        bias_gravity_sweep(model, data, v, &mut self.b, &mut self.g);
        if self
            .tasks
            .iter()
            .any(|t| matches!(t.kind, TaskKind::CenterOfMass | TaskKind::AngularMomentum))
        {
            centroidal_after_bias_sweep(model, data)?;
        }
        // Contacts: J, J̇q̇, pose; J_fᵀ.
        self.jf.fill(0.0);
        for s in &mut self.contacts {
            if !s.active {
                continue;
            }
            jacobian_unchecked(
                model,
                data,
                &s.contact.point,
                ReferenceFrame::LocalWorldAligned,
                &mut s.j,
            );
            s.jd = bias_acceleration_unchecked(model, data, v, &s.contact.point);
            let (rot, pos) = op_point_unchecked(model, data, &s.contact.point);
            (s.rot, s.pos) = (rot, pos);
            let j = s.j.as_slice();
            match s.contact.shape {
                ContactShape::Point { .. } => {
                    for k in 0..n {
                        for a in 0..3 {
                            self.jf[(k, s.var - n + a)] = j[6 * k + a];
                        }
                    }
                }
                ContactShape::Surface { .. } => {
                    // The wrench's generalized force: J_cᵀ W.
                    for k in 0..n {
                        for a in 0..6 {
                            self.jf[(k, s.var - n + a)] = j[6 * k + a];
                        }
                    }
                }
            }
        }
        let mass = data.mass_matrix();
        self.eq.clear();
        self.eq_tags.clear();
        self.ineq.clear();
        self.tags.clear();
        let nf = self.nvar - n;
        // Active contacts: J_c q̈ = −J̇_c q̇ − k_c J_c q̇ (first: their rows involve q̈
        // alone, which the solver adds at less cost before the dynamics rows).
        let kc = self.contact_damping;
        for (ci, s) in self.contacts.iter().enumerate().filter(|(_, s)| s.active) {
            let j = s.j.as_slice();
            for a in 0..s.contact.rows() {
                let jv: f64 = (0..n).map(|k| j[6 * k + a] * v[k]).sum();
                self.eq.push_with(-s.jd[a] - kc * jv, |o| {
                    for k in 0..n {
                        o[k] = j[6 * k + a];
                    }
                });
                self.eq_tags.push(EqRow::Contact(ci));
            }
        }
        // Unactuated coordinates: (A q̈ − J_fᵀ f)_i = −(b + g)_i.
        for i in self.actuation.unactuated_indices() {
            let h = self.b[i] + self.g[i];
            let jf = &self.jf;
            self.eq.push_with(-h, |o| {
                for c in 0..n {
                    o[c] = mass[(i, c)];
                }
                for c in 0..nf {
                    o[n + c] = -jf[(i, c)];
                }
            });
            self.eq_tags.push(EqRow::Unactuated(i));
        }
        // Friction pyramids, wrench cones and normal-force bounds.
        for (ci, s) in self.contacts.iter().enumerate() {
            if !s.active {
                continue;
            }
            let mu = s.contact.friction / std::f64::consts::SQRT_2;
            let (fmin, fmax) = (s.contact.min_normal_force, s.contact.max_normal_force);
            let v0 = s.var;
            let mut push = |ineq: &mut Constraints, d: &[f64], bound: f64, tag| {
                ineq.push_with(bound, |o| {
                    o[v0..v0 + d.len()].copy_from_slice(d);
                });
                self.tags.push(tag);
            };
            match s.contact.shape {
                ContactShape::Point { normal } => {
                    let (t1, t2) = tangents(&normal);
                    push(&mut self.ineq, normal.as_slice(), fmin, Row::Friction(ci));
                    for t in [t1, t2] {
                        push(
                            &mut self.ineq,
                            (normal * mu - t).as_slice(),
                            0.0,
                            Row::Friction(ci),
                        );
                        push(
                            &mut self.ineq,
                            (normal * mu + t).as_slice(),
                            0.0,
                            Row::Friction(ci),
                        );
                    }
                    if fmax.is_finite() {
                        push(
                            &mut self.ineq,
                            (-normal).as_slice(),
                            -fmax,
                            Row::NormalMax(ci),
                        );
                    }
                }
                ContactShape::Surface {
                    half_length,
                    half_width,
                } => {
                    // The cone's rows in the contact frame, turned into world axes:
                    // c·[Rᵀf; Rᵀτ] = (R c_f)·f + (R c_τ)·τ.
                    let r = &s.rot;
                    let world = |c: &[f64; 6]| {
                        let f = r * Vector3::new(c[0], c[1], c[2]);
                        let t = r * Vector3::new(c[3], c[4], c[5]);
                        [f.x, f.y, f.z, t.x, t.y, t.z]
                    };
                    for c in wrench_cone(half_length, half_width, mu).iter() {
                        push(&mut self.ineq, &world(c), 0.0, Row::Friction(ci));
                    }
                    let nz = world(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
                    push(&mut self.ineq, &nz, fmin, Row::Friction(ci));
                    if fmax.is_finite() {
                        let neg = nz.map(|x| -x);
                        push(&mut self.ineq, &neg, -fmax, Row::NormalMax(ci));
                    }
                }
            }
        }
        // Effort on the actuated coordinates: |A_k q̈ + h_k − J_f,k f| ≤ τ_max.
        for &k in self.actuation.actuated_indices() {
            let e = self.limits.effort[k];
            if !e.is_finite() {
                continue;
            }
            let h = self.b[k] + self.g[k];
            for (sign, upper) in [(1.0, false), (-1.0, true)] {
                let jf = &self.jf;
                self.ineq.push_with(-e - sign * h, |o| {
                    for c in 0..n {
                        o[c] = sign * mass[(k, c)];
                    }
                    for c in 0..nf {
                        o[n + c] = -sign * jf[(k, c)];
                    }
                });
                self.tags.push(Row::Effort(k, upper));
            }
        }
        // Velocity and position bounds of the one-axis joints.
        for k in 0..n {
            let Some(qk) = model.joint_position(q, k) else {
                continue;
            };
            let Some((lo, hi, _)) = self.limits.coordinate_bounds(k, qk, v[k], mass[(k, k)]) else {
                continue;
            };
            if lo.is_finite() {
                self.ineq.push_with(lo, |o| o[k] = 1.0);
                self.tags.push(Row::Bound(k, false));
            }
            if hi.is_finite() {
                self.ineq.push_with(-hi, |o| o[k] = -1.0);
                self.tags.push(Row::Bound(k, true));
            }
        }
        // The tasks' rows.
        for t in &mut self.tasks {
            fill_task_rows(model, data, q, v, t);
        }
        // Priority 0, then priority 1 keeping priority 0's task accelerations.
        let two_levels = self.tasks.iter().any(|t| t.priority == 1);
        self.iterations = 0;
        self.level2 = true;
        self.objective(0, !two_levels);
        match self
            .solver
            .solve(&self.hess, &self.lin, &self.eq, &self.ineq)
        {
            Ok(x) => self.x.copy_from_slice(x),
            Err(f) => return Err(self.failure(model, f)),
        }
        self.iterations += self.solver.iterations();
        if two_levels {
            for t in self.tasks.iter().filter(|t| t.priority == 0) {
                for i in 0..t.dim() {
                    let jq: f64 = (0..n).map(|k| t.j[(i, k)] * self.x[k]).sum();
                    let band = self.limits.slack * (1.0 + jq.abs());
                    let row = |o: &mut [f64], sign: f64| {
                        for k in 0..n {
                            o[k] = sign * t.j[(i, k)];
                        }
                    };
                    self.ineq.push_with(jq - band, |o| row(o, 1.0));
                    self.tags.push(Row::Band);
                    self.ineq.push_with(-jq - band, |o| row(o, -1.0));
                    self.tags.push(Row::Band);
                }
            }
            self.objective(1, true);
            self.level2 = match self
                .solver
                .solve(&self.hess, &self.lin, &self.eq, &self.ineq)
            {
                Ok(x) => {
                    self.x.copy_from_slice(x);
                    true
                }
                Err(_) => false,
            };
            self.iterations += self.solver.iterations();
        }
        // τ = S (A q̈ + b + g − J_fᵀ f): zero on the unactuated coordinates.
        for k in 0..n {
            if !self.actuation.is_actuated(k) {
                self.tau[k] = 0.0;
                continue;
            }
            let mut t = self.b[k] + self.g[k];
            for c in 0..n {
                t += mass[(k, c)] * self.x[c];
            }
            for c in 0..nf {
                t -= self.jf[(k, c)] * self.x[n + c];
            }
            let e = self.limits.effort[k];
            self.tau[k] = t.clamp(-e, e);
        }
        if let Some(k) = self.tau.iter().position(|t| !t.is_finite()) {
            return Err(Error::InvalidState {
                what: format!(
                    "the joint torque of '{}' is not finite: the state is out of the range the model can represent",
                    model.velocity_name(k)
                ),
            });
        }
        // The contacts' wrenches at their points.
        for s in self.contacts.iter_mut().filter(|s| s.active) {
            let x = &self.x[s.var..s.var + s.contact.force_variables()];
            s.wrench = match s.contact.shape {
                ContactShape::Point { .. } => Vector6::new(x[0], x[1], x[2], 0.0, 0.0, 0.0),
                ContactShape::Surface { .. } => Vector6::from_column_slice(x),
            };
        }
        Ok(&self.tau)
    }

    /// The QP's objective for the tasks of `priority` (with the other level's tasks out),
    /// plus the regularization; `all` adds every task (one level).
    fn objective(&mut self, priority: usize, all: bool) {
        let n = self.n;
        self.hess.fill(0.0);
        self.lin.fill(0.0);
        for t in &self.tasks {
            if !(all || t.priority == priority) {
                continue;
            }
            let w = t.weight;
            let m = t.dim();
            if let TaskKind::Posture(coords) = &t.kind {
                // J selects coordinates: JᵀJ is diagonal.
                for (i, &k) in coords.iter().enumerate() {
                    self.hess[(k, k)] += w;
                    self.lin[k] -= w * t.r[i];
                }
                continue;
            }
            // H += w JᵀJ, c −= w Jᵀr over the nonzero columns of J (a frame's Jacobian
            // vanishes off its support chain), each a contiguous column of the m × n J.
            let j = t.j.as_slice();
            let nvar = self.nvar;
            let hess = self.hess.as_mut_slice();
            for c in 0..n {
                let jc = &j[c * m..(c + 1) * m];
                if jc.iter().all(|x| *x == 0.0) {
                    continue;
                }
                self.lin[c] -= w * dot(jc, &t.r);
                for r in c..n {
                    let jr = &j[r * m..(r + 1) * m];
                    hess[r + c * nvar] += w * dot(jr, jc);
                }
            }
        }
        let [eq, ef] = self.regularization;
        for k in 0..n {
            self.hess[(k, k)] += eq;
        }
        for k in n..self.nvar {
            self.hess[(k, k)] += ef;
        }
    }

    /// The error of an infeasible step, naming the constraints.
    fn failure(&self, model: &Model, f: QpFailure) -> Error {
        let describe = |i: usize| match self.tags.get(i) {
            Some(Row::Effort(k, upper)) => format!(
                "the effort limit of '{}' ({} side)",
                model.velocity_name(*k),
                if *upper { "upper" } else { "lower" }
            ),
            Some(Row::Bound(k, upper)) => format!(
                "the velocity or position limit of '{}' ({} side)",
                model.velocity_name(*k),
                if *upper { "upper" } else { "lower" }
            ),
            Some(Row::Friction(c)) => {
                format!(
                    "the friction cone of contact '{}'",
                    self.contacts[*c].contact.name
                )
            }
            Some(Row::NormalMax(c)) => format!(
                "the largest normal force of contact '{}'",
                self.contacts[*c].contact.name
            ),
            _ => "the priority-0 task accelerations".to_string(),
        };
        let what = match f {
            QpFailure::Infeasible(i) => {
                let mut others: Vec<String> = self
                    .solver
                    .conflicting_inequalities()
                    .map(describe)
                    .collect();
                others.dedup();
                format!(
                    "the contacts and limits cannot all be met at this state: {}",
                    conflict_list(&others, &describe(i))
                )
            }
            QpFailure::DependentEquality(i) => {
                let what = match self.eq_tags.get(i) {
                    Some(EqRow::Contact(c)) => {
                        format!("contact '{}'", self.contacts[*c].contact.name)
                    }
                    Some(EqRow::Unactuated(k)) => {
                        format!("the dynamics of unactuated '{}'", model.velocity_name(*k))
                    }
                    None => "a constraint".into(),
                };
                format!(
                    "{what} contradicts the constraints before it: contacts that hold the same motion (two on one frame), contacts the robot cannot keep at this state (a singular leg: straight knees), or unactuated coordinates no contact can push"
                )
            }
            QpFailure::NotConvex => "the QP's Hessian is not positive definite".into(),
            QpFailure::Size => "the QP does not match its workspace".into(),
            QpFailure::IterationLimit => "the QP solver reached its iteration bound".into(),
        };
        Error::Infeasible {
            what: format!("whole-body control: {what}"),
        }
    }
}

fn wrong_kind(name: &str, kind: &str) -> Error {
    Error::InvalidState {
        what: format!("task '{name}' is not {kind}"),
    }
}

fn check_weight(name: &str, w: f64) -> Result<()> {
    if !(w.is_finite() && w > 0.0 && w <= MAX_WEIGHT) {
        return Err(Error::InvalidState {
            what: format!("task '{name}': weight {w}: it must be in (0, {MAX_WEIGHT:e}]"),
        });
    }
    Ok(())
}

/// A task's rows `J` and `a* − J̇q̇` at the state in `data`.
fn fill_task_rows(model: &Model, data: &Data, q: &[f64], v: &[f64], t: &mut WbTask) {
    let n = model.dof();
    let g = &t.gains;
    let tg = &t.target;
    match &t.kind {
        TaskKind::Frame(task) => {
            jacobian_unchecked(
                model,
                data,
                task.point(),
                ReferenceFrame::LocalWorldAligned,
                &mut t.j6,
            );
            let (rot, pos) = op_point_unchecked(model, data, task.point());
            let ep = tg.position - pos;
            let eo = rotation_log(&(tg.rotation * rot.transpose()));
            let e = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
            let jd = bias_acceleration_unchecked(model, data, v, task.point());
            let j6 = t.j6.as_slice();
            let mut err = 0.0;
            for (i, &row) in task.selected_rows().iter().enumerate() {
                let mut xd = 0.0;
                for k in 0..n {
                    let jk = j6[6 * k + row];
                    t.j[(i, k)] = jk;
                    xd += jk * v[k];
                }
                let (kp, kv) = if row < 3 {
                    (g.kp_position, g.kv_position)
                } else {
                    (g.kp_orientation, g.kv_orientation)
                };
                let a = tg.acceleration[row] + kv * (tg.velocity[row] - xd) + kp * e[row];
                t.r[i] = a - jd[row];
                err += e[row] * e[row];
            }
            t.error = err.sqrt();
        }
        TaskKind::CenterOfMass => {
            let c = data.com();
            let mut err = 0.0;
            for i in 0..3 {
                let mut cd = 0.0;
                for k in 0..n {
                    let jk = data.com_jacobian()[(i, k)];
                    t.j[(i, k)] = jk;
                    cd += jk * v[k];
                }
                let e = tg.position[i] - c[i];
                err += e * e;
                let a =
                    tg.acceleration[i] + g.kv_position * (tg.velocity[i] - cd) + g.kp_position * e;
                t.r[i] = a - data.com_bias_acceleration()[i];
            }
            t.error = err.sqrt();
        }
        TaskKind::AngularMomentum => {
            let mut err = 0.0;
            for i in 0..3 {
                let mut k_now = 0.0;
                for k in 0..n {
                    let a = data.centroidal_momentum_matrix()[(3 + i, k)];
                    t.j[(i, k)] = a;
                    k_now += a * v[k];
                }
                let e = tg.velocity[3 + i] - k_now;
                err += e * e;
                t.r[i] = g.kv_position * e - data.centroidal_momentum_bias()[3 + i];
            }
            t.error = err.sqrt();
        }
        TaskKind::Posture(coords) => {
            let mut err = 0.0;
            for (i, &k) in coords.iter().enumerate() {
                for c in 0..n {
                    t.j[(i, c)] = 0.0;
                }
                t.j[(i, k)] = 1.0;
                let qk = model.joint_position(q, k).unwrap_or(0.0);
                let mut e = t.reference[k] - qk;
                if model.velocity_joint(k).kind == crate::model::JointKind::Continuous {
                    e = e.sin().atan2(e.cos());
                }
                err += e * e;
                t.r[i] = g.kp_position * e - g.kv_position * v[k];
            }
            t.error = err.sqrt();
        }
    }
}
