//! The operational-space controller with dextrous dynamic coordination (paper §4;
//! Khatib 1987):
//!
//! `Γ = Jᵀ F + Nᵀ Γ₀`, `F = Λ F* + μ + p`,
//! `F* = ẍ_d + K_v (ẋ_d − ẋ) + K_p e`, with `e = [x_d − x; log(R_d Rᵀ)]` (the
//! orientation error is the rotation vector of `R_d Rᵀ`, world axes — no Euler angles),
//! and `Γ₀` the sum of the [`NullSpaceObjective`]s, projected through the dynamically
//! consistent `Nᵀ = I − Jᵀ J̄ᵀ` (Eq. 16) — or, for contrast, through `I − Jᵀ J⁺ᵀ`.
//!
//! With [`Controller::with_limits`] the same task and objectives go through the
//! hierarchical QP of [`super::limits`] instead, which keeps the effort, velocity and
//! position limits and equals the law above when none of them binds.
//!
//! **Gravity.** The law compensates gravity in the task space only (`p`); along the
//! self-motions `Nᵀ g` is left to the null-space objectives (the paper's choice: a
//! redundant arm holding a pose drifts in its null space under gravity).
//! [`GravityCompensation::Full`] adds `Nᵀ g`, so that `Γ` holds the whole of `g(q)`.
//!
//! **Near a singularity** `Λ` grows as `1/σ` with the smallest singular value of `J`:
//! with the default [`Regularization::None`] the step is refused
//! ([`Error::Singular`]) below `rcond_min`; [`Regularization::Damped`] or
//! [`Regularization::Truncated`] keep `Λ`, and so `Γ`, bounded through it; with limits
//! the QP needs no `Λ` (its level 1 is a damped least-squares problem) and `Γ` stays
//! within the effort limits. When a step cannot be computed at all,
//! [`Controller::fallback`] gives gravity compensation plus joint damping.

use nalgebra::{DVector, Matrix3, Matrix6, Vector3, Vector6};

use super::actuation::Actuation;
use super::limits::{ActiveConstraint, ControlLimits, LimitsQp, Step};
use super::null_space_objective::{check_distinct, check_gain, NullSpaceObjective};
use super::op_space::OpSpace;
use super::regularization::Regularization;
use super::task::Task;
use crate::algorithms::data::Data;
use crate::error::{Error, Result};
use crate::math::dense::{cholesky, cholesky_inverse};
use crate::math::spatial::rotation_log;
use crate::model::Model;

/// PD gains of the task (scalar per block).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Position stiffness `K_p` (1/s²).
    pub kp_position: f64,
    /// Position damping `K_v` (1/s).
    pub kv_position: f64,
    /// Orientation stiffness (1/s²).
    pub kp_orientation: f64,
    /// Orientation damping (1/s).
    pub kv_orientation: f64,
}

impl Gains {
    /// Critically damped gains of natural frequencies `wn_position`, `wn_orientation`
    /// (rad/s): `K_p = ω²`, `K_v = 2ω` — the unit-mass decoupled system `F*` commands.
    pub fn critically_damped(wn_position: f64, wn_orientation: f64) -> Self {
        Self {
            kp_position: wn_position * wn_position,
            kv_position: 2.0 * wn_position,
            kp_orientation: wn_orientation * wn_orientation,
            kv_orientation: 2.0 * wn_orientation,
        }
    }
}

impl Diagnostics {
    /// Every field NaN: what a step that failed leaves (no number of an earlier step
    /// survives it).
    pub fn unknown() -> Self {
        Self {
            position_error: f64::NAN,
            orientation_error: f64::NAN,
            lambda_rcond: f64::NAN,
            max_mid_range_distance: f64::NAN,
            mean_mid_range_distance: f64::NAN,
        }
    }
}

impl Default for Gains {
    fn default() -> Self {
        Self::critically_damped(20.0, 20.0)
    }
}

/// Which projector selects the null-space torques.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Projector {
    /// `Nᵀ = I − Jᵀ J̄ᵀ`: null-space torques cause no task acceleration (Eq. 12).
    #[default]
    DynamicallyConsistent,
    /// `I − Jᵀ J⁺ᵀ` with the Moore–Penrose `J⁺ = Jᵀ(JJᵀ)⁻¹`: static null space only; its
    /// torques do disturb the task (for comparison).
    Pseudoinverse,
}

/// How much of the gravity forces `g(q)` the controller compensates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GravityCompensation {
    /// The paper's: `p = J̄ᵀ g` in the task space only; `Nᵀ g` is not compensated.
    #[default]
    TaskSpace,
    /// All of `g(q)`: `Nᵀ g` is added to the null-space torque.
    Full,
}

/// A task-space reference: pose, twist `[v; ω]` and acceleration `[v̇; ω̇]`, world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Desired position of the operational point.
    pub position: Vector3<f64>,
    /// Desired rotation of its frame.
    pub rotation: Matrix3<f64>,
    /// Desired `[v; ω]`.
    pub velocity: Vector6<f64>,
    /// Desired `[v̇; ω̇]` (feed-forward).
    pub acceleration: Vector6<f64>,
}

impl Target {
    /// A pose to hold still.
    pub fn at_rest(position: Vector3<f64>, rotation: Matrix3<f64>) -> Self {
        Self {
            position,
            rotation,
            velocity: Vector6::zeros(),
            acceleration: Vector6::zeros(),
        }
    }
}

/// Quantities of the last step, for monitoring.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// `|x_d − x|` (m), over the task's linear rows.
    pub position_error: f64,
    /// `|log(R_d Rᵀ)|` (rad), over the task's angular rows.
    pub orientation_error: f64,
    /// Reciprocal-condition estimate of `Λ⁻¹` (1 is perfect, 0 singular); NaN with
    /// limits, whose QP forms no `Λ`.
    pub lambda_rcond: f64,
    /// Largest normalized distance of the monitored joints from mid-range:
    /// `max |qᵢ − midᵢ| / (half range)` (0 at mid-range, 1 at a limit).
    pub max_mid_range_distance: f64,
    /// Mean of the same over the monitored joints.
    pub mean_mid_range_distance: f64,
}

/// The controller: build once, then [`Controller::step`] allocates nothing.
#[derive(Debug, Clone)]
pub struct Controller {
    os: OpSpace,
    gains: Gains,
    projector: Projector,
    objectives: Vec<NullSpaceObjective>,
    monitored: Vec<(usize, f64, f64)>,
    tau: DVector<f64>,
    tau_task: DVector<f64>,
    gamma0: DVector<f64>,
    weighted: DVector<f64>,
    gamma_ns: DVector<f64>,
    error6: Vector6<f64>,
    fstar: Vector6<f64>,
    force: Vector6<f64>,
    jjt: Matrix6<f64>,
    jjt_l: Matrix6<f64>,
    jjt_inv: Matrix6<f64>,
    diag: Diagnostics,
    gravity: GravityCompensation,
    qp: Option<Box<LimitsQp>>,
    /// `false` when `qp` only keeps the actuation (no limits were asked for).
    limits_asked: bool,
    actuation: Actuation,
    h: DVector<f64>,
    a0: DVector<f64>,
    r: Vector6<f64>,
}

impl Controller {
    /// A controller of `task` with default gains, no null-space objective and the
    /// dynamically consistent projector.
    ///
    /// On a model with unactuated coordinates (a free-flyer: [`Actuation::from_model`])
    /// the paper's law has no torque to give them, and the controller runs through the
    /// QP of [`super::limits`] with no limit but `Γᵢ = 0` there (the robot is then
    /// floating: without contacts it falls while its joints serve the task; standing
    /// robots take [`super::WholeBodyController`]).
    pub fn new(model: &Model, task: Task) -> Result<Self> {
        let n = model.dof();
        let actuation = Actuation::from_model(model);
        let mut c = Self {
            os: OpSpace::new(model, task)?,
            gains: Gains::default(),
            projector: Projector::default(),
            objectives: Vec::new(),
            monitored: Vec::new(),
            tau: DVector::zeros(n),
            tau_task: DVector::zeros(n),
            gamma0: DVector::zeros(n),
            weighted: DVector::zeros(n),
            gamma_ns: DVector::zeros(n),
            error6: Vector6::zeros(),
            fstar: Vector6::zeros(),
            force: Vector6::zeros(),
            jjt: Matrix6::zeros(),
            jjt_l: Matrix6::zeros(),
            jjt_inv: Matrix6::zeros(),
            diag: Diagnostics::default(),
            gravity: GravityCompensation::default(),
            qp: None,
            limits_asked: false,
            actuation,
            h: DVector::zeros(n),
            a0: DVector::zeros(n),
            r: Vector6::zeros(),
        };
        c.set_limits(model, None)?;
        Ok(c)
    }

    /// Sets which coordinates have motors (default [`Actuation::from_model`]): the torque
    /// is zero on the others. Anything but full actuation runs through the QP.
    pub fn with_actuation(mut self, model: &Model, actuation: Actuation) -> Result<Self> {
        actuation.check(model)?;
        let limits = self.limits().cloned();
        self.actuation = actuation;
        self.set_limits(model, limits)?;
        Ok(self)
    }

    /// The actuated coordinates.
    pub fn actuation(&self) -> &Actuation {
        &self.actuation
    }

    /// Keeps `limits` (effort, velocity, position) through the hierarchical QP of
    /// [`super::limits`]; refused unless [`ControlLimits::check`] accepts them. The
    /// pseudoinverse projector has no QP form and is refused, as is a regularization of
    /// `Λ` other than the default (the QP forms no `Λ`).
    pub fn with_limits(mut self, model: &Model, limits: ControlLimits) -> Result<Self> {
        self.set_limits(model, Some(limits))?;
        Ok(self)
    }

    /// Switches the limits on (`Some`) or off (`None`: the paper's law) between steps.
    pub fn set_limits(&mut self, model: &Model, limits: Option<ControlLimits>) -> Result<()> {
        self.limits_asked = limits.is_some();
        let limits = match limits {
            None if self.actuation.is_full() => None,
            None => Some(ControlLimits::unbounded(model)),
            Some(l) => Some(l),
        };
        match limits {
            None => self.qp = None,
            Some(l) => {
                if self.os.regularization() != Regularization::default() {
                    return Err(no_regularization_with_limits());
                }
                if self.projector == Projector::Pseudoinverse {
                    return Err(qp_needs_consistent_projector());
                }
                if model.dof() != self.tau.len() {
                    return Err(Error::Dimension {
                        argument: "model",
                        expected: format!("the controller's model ({} DoF)", self.tau.len()),
                        actual: format!("{} DoF", model.dof()),
                    });
                }
                self.qp = Some(Box::new(LimitsQp::new(
                    model,
                    self.os.dim(),
                    l,
                    &self.actuation,
                )?));
            }
        }
        Ok(())
    }

    /// The limits kept, if any.
    pub fn limits(&self) -> Option<&ControlLimits> {
        self.qp
            .as_deref()
            .filter(|_| self.limits_asked)
            .map(|q| &q.limits)
    }

    /// The limits the last step's torque touches (empty without limits).
    pub fn active_constraints(&self) -> &[ActiveConstraint] {
        self.qp.as_deref().map(|q| q.active()).unwrap_or(&[])
    }

    /// The last step's residual of each QP level: `‖J q̈ + J̇q̇ − F*‖` (level 1, 0 when the
    /// task is met) and `‖q̈ − q̈₀‖_A` (level 2, how far the limits and the task move the
    /// joints from the null-space objectives' accelerations); `None` without limits.
    pub fn level_residuals(&self) -> Option<[f64; 2]> {
        self.qp.as_deref().map(|q| q.residuals())
    }

    /// `false` when the last step kept level 1's solution because level 2's problem was
    /// degenerate (near a singularity of `J`; see [`super::limits`]); `true` otherwise.
    pub fn level2_solved(&self) -> bool {
        self.qp.as_deref().is_none_or(|q| q.level2_solved())
    }

    /// The active-set changes of the last step's two QP solves (0 without limits).
    pub fn qp_iterations(&self) -> usize {
        self.qp.as_deref().map(|q| q.iterations()).unwrap_or(0)
    }

    /// Sets how much of `g(q)` is compensated.
    pub fn with_gravity_compensation(mut self, g: GravityCompensation) -> Self {
        self.gravity = g;
        self
    }

    /// How much of `g(q)` is compensated.
    pub fn gravity_compensation(&self) -> GravityCompensation {
        self.gravity
    }

    /// The documented fallback when a step cannot be computed: gravity compensation plus
    /// joint damping, `Γ = g(q) − k_v q̇`, each entry clamped to the effort limits (the
    /// controller's limits if set, else the model's), and 0 on the unactuated
    /// coordinates. No allocation.
    pub fn fallback(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        kv: f64,
    ) -> Result<&DVector<f64>> {
        check_gain(kv, || "the fallback's damping kv".into())?;
        crate::error::check_vector("v", v, model.dof())?;
        let g = crate::algorithms::rnea::gravity_forces(model, data, q)?;
        let effort = match self.qp.as_deref() {
            Some(qp) => &qp.limits.effort[..],
            None => model.effort_limits(),
        };
        for k in 0..self.tau.len() {
            self.tau[k] = if self.actuation.is_actuated(k) {
                (g[k] - kv * v[k]).clamp(-effort[k], effort[k])
            } else {
                0.0 // no motor there (a free-flyer)
            };
        }
        Ok(&self.tau)
    }

    /// Sets the gains.
    pub fn with_gains(mut self, gains: Gains) -> Self {
        self.gains = gains;
        self
    }

    /// Sets the null-space projector (the pseudoinverse one only without limits: with
    /// them it is ignored, and [`Controller::with_limits`] refuses it).
    pub fn with_projector(mut self, projector: Projector) -> Self {
        self.projector = projector;
        self
    }

    /// Sets the regularization of `Λ`.
    pub fn with_regularization(mut self, r: Regularization) -> Self {
        self.os = self.os.with_regularization(r);
        self
    }

    /// Adds a null-space objective.
    pub fn with_objective(mut self, objective: NullSpaceObjective) -> Self {
        self.objectives.push(objective);
        self
    }

    /// Joints whose distance to mid-range the diagnostics report (e.g. the mini's).
    pub fn monitor_joints(mut self, model: &Model, joints: &[usize]) -> Result<Self> {
        check_distinct(model, "monitor_joints", joints)?;
        self.monitored.clear();
        for &k in joints {
            if k >= model.dof() {
                return Err(Error::UnknownName {
                    kind: "joint",
                    name: format!("#{k}"),
                });
            }
            let (lo, hi) = super::null_space_objective::bounded(model, k)?;
            self.monitored.push((k, 0.5 * (lo + hi), 0.5 * (hi - lo)));
        }
        Ok(self)
    }

    /// Changes the gains between steps (no allocation); refused unless every gain is
    /// finite and non-negative.
    pub fn set_gains(&mut self, gains: Gains) -> Result<()> {
        check_gains(&gains)?;
        self.gains = gains;
        Ok(())
    }

    /// The gains.
    pub fn gains(&self) -> Gains {
        self.gains
    }

    /// Changes the regularization of `Λ` between steps (no allocation); refused with
    /// limits, whose QP forms no `Λ`.
    pub fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        if self.qp.is_some() {
            return Err(no_regularization_with_limits());
        }
        self.os.set_regularization(r)
    }

    /// The null-space objectives, in the order they were added.
    pub fn objectives(&self) -> &[NullSpaceObjective] {
        &self.objectives
    }

    /// Changes the gain of objective `index` between steps (no allocation); refused
    /// unless finite and non-negative.
    pub fn set_objective_gain(&mut self, index: usize, gain: f64) -> Result<()> {
        let count = self.objectives.len();
        let o = self
            .objectives
            .get_mut(index)
            .ok_or_else(|| Error::InvalidState {
                what: format!("no objective #{index}: the controller has {count}"),
            })?;
        check_gain(gain, || format!("objective #{index} gain"))?;
        o.set_gain(gain);
        Ok(())
    }

    /// Changes the reference of posture objective `index` between steps (copied in
    /// place: no allocation).
    pub fn set_posture_reference(&mut self, index: usize, reference: &[f64]) -> Result<()> {
        let count = self.objectives.len();
        match self.objectives.get_mut(index).map(|o| &mut o.kind) {
            Some(super::null_space_objective::ObjectiveKind::Posture { reference: r, .. }) => {
                crate::error::check_vector("reference", reference, r.len())?;
                r.copy_from_slice(reference);
                Ok(())
            }
            Some(_) => Err(Error::InvalidState {
                what: format!("objective #{index} is not a posture objective"),
            }),
            None => Err(Error::InvalidState {
                what: format!("no objective #{index}: the controller has {count}"),
            }),
        }
    }

    /// The operational-space quantities of the last step.
    pub fn opspace(&self) -> &OpSpace {
        &self.os
    }

    /// Diagnostics of the last step ([`Diagnostics::unknown`] after a step that failed).
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// `F*` of the last step (task rows).
    pub fn commanded_acceleration(&self) -> &[f64] {
        &self.fstar.as_slice()[..self.os.dim()]
    }

    /// The task part `Jᵀ F` of the last torque.
    pub fn task_torque(&self) -> &DVector<f64> {
        &self.tau_task
    }

    /// The projected null-space part of the last torque.
    pub fn null_space_torque(&self) -> &DVector<f64> {
        &self.gamma_ns
    }

    /// One control step at `(q, q̇)` toward `target`: returns `Γ` (length n).
    /// No dynamic memory allocation.
    pub fn step(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        target: &Target,
    ) -> Result<&DVector<f64>> {
        self.step_with(model, data, q, v, target, None)
    }

    /// `Ok` when every gain is finite and non-negative.
    fn check_gains(&self) -> Result<()> {
        check_gains(&self.gains)
    }

    /// Like [`Controller::step`] with an extra joint torque `gamma_extra` added to `Γ₀`
    /// before projection (e.g. a disturbance to be hidden in the null space).
    pub fn step_with(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        target: &Target,
        gamma_extra: Option<&[f64]>,
    ) -> Result<&DVector<f64>> {
        self.diag = Diagnostics::unknown();
        if let Some(g) = gamma_extra {
            crate::error::check_vector("gamma_extra", g, model.dof())?;
        }
        self.check_gains()?;
        check_target(target)?;
        if self.qp.is_some() {
            if self.os.regularization() != Regularization::default() {
                return Err(no_regularization_with_limits());
            }
            if self.projector == Projector::Pseudoinverse {
                return Err(qp_needs_consistent_projector());
            }
            self.os.compute_task_kinematics(model, data, q, v)?;
        } else {
            self.os.compute_without_null_space(model, data, q, v)?;
        }
        let m = self.os.dim();
        // Task error e = [x_d − x; log(R_d Rᵀ)].
        let (rot, pos) = self.os.pose(0);
        let ep = target.position - pos;
        let eo = rotation_log(&(target.rotation * rot.transpose()));
        self.error6 = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
        let rows = self.os.task().selected_rows();
        let xdot = self.os.task_velocity();
        let (mut pe, mut oe) = (0.0, 0.0);
        for (i, &r) in rows.iter().enumerate() {
            let (kp, kv) = if r < 3 {
                pe += self.error6[r] * self.error6[r];
                (self.gains.kp_position, self.gains.kv_position)
            } else {
                oe += self.error6[r] * self.error6[r];
                (self.gains.kp_orientation, self.gains.kv_orientation)
            };
            self.fstar[i] =
                target.acceleration[r] + kv * (target.velocity[r] - xdot[i]) + kp * self.error6[r];
        }
        if self.qp.is_some() {
            return self.step_limited(model, data, q, v, gamma_extra, pe, oe);
        }
        // F = Λ F* + μ + p, Γ_task = Jᵀ F.
        let lam = self.os.lambda6();
        let (mu, p) = (self.os.mu(), self.os.p());
        for i in 0..m {
            let mut f = mu[i] + p[i];
            for c in 0..m {
                f += lam[(i, c)] * self.fstar[c];
            }
            self.force[i] = f;
        }
        self.null_space_torque_input(data, q, v, gamma_extra);
        self.check_null_space_torque(model, q, v, gamma_extra.is_some())?;
        let jcols = self.os.jacobian_columns();
        let chain = self.os.support_chain();
        self.tau_task.as_mut_slice().fill(0.0);
        for &k in chain {
            self.tau_task[k] = jcols[k].dot(&self.force);
        }
        match self.projector {
            Projector::DynamicallyConsistent => {
                self.os
                    .project_null_space(self.gamma0.as_slice(), self.gamma_ns.as_mut_slice())?;
            }
            Projector::Pseudoinverse => {
                // (I − Jᵀ (JJᵀ)⁻¹ J) Γ₀.
                let mut jjt = Matrix6::zeros();
                let mut jg = Vector6::zeros();
                for &k in chain {
                    jjt.ger(1.0, &jcols[k], &jcols[k], 1.0);
                    jg += jcols[k] * self.gamma0[k];
                }
                self.jjt = jjt;
                if cholesky(&self.jjt, m, &mut self.jjt_l).is_none() {
                    return Err(Error::Singular {
                        what: "J Jᵀ is singular (pseudoinverse projector)".into(),
                    });
                }
                cholesky_inverse(&self.jjt_l, m, &mut self.jjt_inv);
                let y = self.jjt_inv * jg;
                self.gamma_ns.copy_from(&self.gamma0);
                for &k in chain {
                    self.gamma_ns[k] -= jcols[k].dot(&y);
                }
            }
        }
        self.tau.copy_from(&self.tau_task);
        self.tau += &self.gamma_ns;
        self.finish_step(model, q, pe, oe)?;
        Ok(&self.tau)
    }

    /// `Γ₀ = Σ plain objectives + A Σ mass-weighted ones (+ γ_extra, + g with full
    /// gravity compensation)`, into `gamma0`.
    fn null_space_torque_input(
        &mut self,
        data: &Data,
        q: &[f64],
        v: &[f64],
        gamma_extra: Option<&[f64]>,
    ) {
        self.gamma0.as_mut_slice().fill(0.0);
        self.weighted.as_mut_slice().fill(0.0);
        let mut any_weighted = false;
        for o in &self.objectives {
            if o.mass_weighted {
                any_weighted = true;
                o.add_torque(q, v, self.weighted.as_mut_slice());
            } else {
                o.add_torque(q, v, self.gamma0.as_mut_slice());
            }
        }
        if any_weighted {
            self.gamma0
                .gemv(1.0, data.mass_matrix(), &self.weighted, 1.0);
        }
        if let Some(g) = gamma_extra {
            for (a, b) in self.gamma0.iter_mut().zip(g) {
                *a += b;
            }
        }
        if self.gravity == GravityCompensation::Full {
            self.gamma0 += self.os.gravity_forces();
        }
    }

    /// `Ok` when `Γ₀` is within ±[`MAX_INPUT`](crate::MAX_INPUT); the error names the
    /// joint and the objective (or the extra torque) that contributes most to it.
    fn check_null_space_torque(
        &self,
        model: &Model,
        q: &[f64],
        v: &[f64],
        extra: bool,
    ) -> Result<()> {
        let bound = crate::error::MAX_INPUT;
        let Some(k) = self
            .gamma0
            .iter()
            .position(|x| !(x.is_finite() && x.abs() <= bound))
        else {
            return Ok(());
        };
        // The error path only: each objective's share at joint k.
        let mut largest = (f64::NEG_INFINITY, String::from("the extra torque"));
        for (i, o) in self.objectives.iter().enumerate() {
            let mut one = vec![0.0; model.dof()];
            o.add_torque(q, v, &mut one);
            let x = one[k].abs();
            if x > largest.0 || x.is_nan() {
                largest = (x, format!("objective #{i} ({})", o.name()));
            }
        }
        if extra && largest.0 <= bound {
            largest.1 = "the extra torque (gamma_extra)".into();
        }
        Err(Error::InvalidState {
            what: format!(
                "the null-space torque Γ₀ of '{}' is {}, beyond ±{bound:e}: from {} — lower its gain",
                model.velocity_name(k),
                crate::error::short(self.gamma0[k]),
                largest.1
            ),
        })
    }

    /// The step through the QP (after the task error and `F*`).
    fn step_limited(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        gamma_extra: Option<&[f64]>,
        pe: f64,
        oe: f64,
    ) -> Result<&DVector<f64>> {
        let m = self.os.dim();
        self.null_space_torque_input(data, q, v, gamma_extra);
        self.check_null_space_torque(model, q, v, gamma_extra.is_some())?;
        // h = b + g; q̈₀ = A⁻¹(Γ₀ − h); r = F* − J̇q̇.
        self.h.copy_from(self.os.bias());
        self.h += self.os.gravity_forces();
        self.a0.copy_from(&self.gamma0);
        self.a0 -= &self.h;
        crate::algorithms::cholesky::solve_in_place(model, data, self.a0.as_mut_slice())?;
        let jd = self.os.jdot_qdot();
        for i in 0..m {
            self.r[i] = self.fstar[i] - jd[i];
        }
        let qp = self
            .qp
            .as_deref_mut()
            .expect("step_limited runs with limits");
        let step = Step {
            model,
            q,
            v,
            mass: data.mass_matrix(),
            h: self.h.as_slice(),
            a0: self.a0.as_slice(),
            jcols: self.os.jacobian_columns(),
            r: &self.r.as_slice()[..m],
        };
        qp.solve(&step, self.tau.as_mut_slice())?;
        // The QP does not split Γ into Jᵀ F and Nᵀ Γ₀: the task torque is the whole Γ.
        self.tau_task.copy_from(&self.tau);
        self.gamma_ns.as_mut_slice().fill(0.0);
        self.finish_step(model, q, pe, oe)?;
        // The QP forms no Λ: its condition is not known.
        self.diag.lambda_rcond = f64::NAN;
        Ok(&self.tau)
    }

    /// `Ok` when every entry of `Γ` is finite (the error names the joint), then the
    /// diagnostics of the step.
    fn finish_step(&mut self, model: &Model, q: &[f64], pe: f64, oe: f64) -> Result<()> {
        if let Some(k) = self.tau.iter().position(|t| !t.is_finite()) {
            return Err(Error::InvalidState {
                what: format!(
                    "the joint torque of '{}' is not finite: the state or the target is out of the range the model can represent",
                    model.velocity_name(k)
                ),
            });
        }
        self.record_diagnostics(model, q, pe, oe);
        Ok(())
    }

    fn record_diagnostics(&mut self, model: &Model, q: &[f64], pe: f64, oe: f64) {
        let (mut dmax, mut dsum) = (0.0f64, 0.0);
        for &(k, mid, half) in &self.monitored {
            let d = (q[model.q_index(k)] - mid).abs() / half;
            dmax = dmax.max(d);
            dsum += d;
        }
        self.diag = Diagnostics {
            position_error: pe.sqrt(),
            orientation_error: oe.sqrt(),
            lambda_rcond: self.os.rcond_estimate(),
            max_mid_range_distance: dmax,
            mean_mid_range_distance: if self.monitored.is_empty() {
                0.0
            } else {
                dsum / self.monitored.len() as f64
            },
        };
    }
}

fn qp_needs_consistent_projector() -> Error {
    Error::InvalidState {
        what: "limits (and unactuated coordinates, which run through the same QP) need the dynamically consistent projector: the QP's level 2 is the null space in the metric of A".into(),
    }
}

fn no_regularization_with_limits() -> Error {
    Error::InvalidState {
        what: "a regularization of Λ has no effect with limits (or unactuated coordinates, which run through the same QP): the QP forms no Λ (its task level is damped least squares); leave the regularization at its default".into(),
    }
}

/// `Ok` when `r` is a rotation: orthonormal to 1e-6 and of determinant +1.
fn check_rotation(r: &Matrix3<f64>) -> Result<()> {
    if r.iter().any(|x| !x.is_finite()) {
        return Ok(()); // reported as a non-finite argument by the caller
    }
    let off = (r.transpose() * r - Matrix3::identity()).amax();
    if off > 1e-6 || r.determinant() < 0.0 {
        return Err(Error::InvalidState {
            what: format!(
                "target.rotation is not a rotation matrix (‖RᵀR − 1‖ = {off:.2e}, det = {:.3})",
                r.determinant()
            ),
        });
    }
    Ok(())
}

/// `Ok` for a target with finite entries and a rotation matrix.
pub(crate) fn check_target(target: &Target) -> Result<()> {
    check_rotation(&target.rotation)?;
    for (argument, x) in [
        ("target.position", target.position.as_slice()),
        ("target.rotation", target.rotation.as_slice()),
        ("target.velocity", target.velocity.as_slice()),
        ("target.acceleration", target.acceleration.as_slice()),
    ] {
        if let Some(index) = x
            .iter()
            .position(|v| !(v.is_finite() && v.abs() <= crate::error::MAX_INPUT))
        {
            return Err(Error::NonFinite { argument, index });
        }
    }
    Ok(())
}

pub use super::null_space_objective::MAX_GAIN;

/// `Ok` when every gain is finite, non-negative and at most [`MAX_GAIN`].
pub(crate) fn check_gains(g: &Gains) -> Result<()> {
    for (name, x) in [
        ("kp_position", g.kp_position),
        ("kv_position", g.kv_position),
        ("kp_orientation", g.kp_orientation),
        ("kv_orientation", g.kv_orientation),
    ] {
        check_gain(x, || format!("gain {name}"))?;
    }
    Ok(())
}
