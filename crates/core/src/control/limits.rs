//! The controller within the robot's limits: a two-level hierarchical QP in the joint
//! accelerations `q̈`, in the structure of the paper's controller (docs/control.md,
//! "Limits").
//!
//! * **Level 1, the task**: minimize `‖J q̈ + J̇q̇ − F*‖²` (plus `ε ‖q̈ − q̈₀‖²_A`, a
//!   damping that keeps the level defined where `J` loses rank).
//! * **Level 2, the null space**: minimize `‖q̈ − q̈₀‖²_A`, with `A q̈₀ + b + g = Γ₀`,
//!   keeping level 1's task acceleration (within a band of `slack`).
//!
//! Both subject to `A q̈ + b + g = Γ` (which eliminates `Γ`), the effort limits
//! `|Γᵢ| ≤ Γᵢ,max`, the velocity limits `|q̇ᵢ + q̈ᵢ Δt| ≤ q̇ᵢ,max` and the position limits
//! as acceleration bounds that can still stop before the limit (Del Prete, *Joint
//! position and velocity bounds in discrete-time acceleration/torque control of robot
//! manipulators*, RA-L 2018; see [`acceleration_bounds`]).
//!
//! With no inequality active, level 2's minimizer is `q̈₀ + J̄ (F* − J̇q̇ − J q̈₀)`, whose
//! torque is exactly `Jᵀ(Λ F* + μ + p) + Nᵀ Γ₀`: the paper's law (Eq. 11–12), to the
//! damping `ε` of level 1.

use nalgebra::DMatrix;

use super::actuation::Actuation;
use crate::error::{Error, Result};
use crate::math::qp::{Constraints, QpFailure, QpSolver};
use crate::model::Model;

/// The limits the controller keeps, per velocity coordinate (`+inf`, or `∓inf` for
/// positions, where there is none), and the parameters of their bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLimits {
    /// `|Γᵢ| ≤ effort[i]` (N·m or N); default the model's (URDF `effort`).
    pub effort: Vec<f64>,
    /// `|q̇ᵢ| ≤ velocity[i]` at the end of the step; default the model's (URDF `velocity`).
    pub velocity: Vec<f64>,
    /// Lower position limits; default the model's.
    pub lower: Vec<f64>,
    /// Upper position limits; default the model's.
    pub upper: Vec<f64>,
    /// The step `Δt` over which the velocity and position bounds look ahead (s): the
    /// control period. Default 1 ms.
    pub dt: f64,
    /// The fraction `κ` of a joint's effort limit its braking may count on: the position
    /// bound keeps each joint able to stop before its limit decelerating at
    /// `āᵢ = κ Γᵢ,max / Aᵢᵢ(q)` (in `(0, 1]`, default 0.5; `āᵢ = ∞` without an effort
    /// limit, where the bound is the plain one of stopping within one step).
    pub braking: f64,
    /// Level 1's damping `ε`, relative to `tr(JᵀJ)/tr(A)`: the task's least squares are
    /// damped by `ε ‖q̈ − q̈₀‖²_A`, which bounds `q̈` where `J` loses rank (default 1e-12).
    pub task_damping: f64,
    /// The fraction by which the velocity limits and the position ranges are tightened
    /// (`q̇_max (1 − margin)`; each position limit moved inwards by `margin` × half the
    /// range), to absorb a plant that integrates differently from the model (default 0;
    /// in `[0, 0.5)`).
    pub margin: f64,
    /// The band (relative to `1 + |F*ᵢ − J̇q̇ᵢ|`, in m/s² or rad/s²) within which level 2
    /// keeps level 1's task acceleration (default 1e-9).
    pub slack: f64,
}

impl ControlLimits {
    /// The model's limits with the default parameters.
    pub fn from_model(model: &Model) -> Self {
        Self {
            effort: model.effort_limits().to_vec(),
            velocity: model.velocity_limits().to_vec(),
            lower: model.lower_limits().to_vec(),
            upper: model.upper_limits().to_vec(),
            dt: 1e-3,
            braking: 0.5,
            task_damping: 1e-12,
            margin: 0.0,
            slack: 1e-9,
        }
    }

    /// No limit at all (the QP then only keeps the actuation: zero torque on the
    /// unactuated coordinates), with the default parameters.
    pub fn unbounded(model: &Model) -> Self {
        let n = model.dof();
        Self {
            effort: vec![f64::INFINITY; n],
            velocity: vec![f64::INFINITY; n],
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            ..Self::from_model(model)
        }
    }

    /// The same with the effort limit of joint `name` (a one-axis joint, or a velocity
    /// coordinate's name) set to `effort`.
    pub fn with_effort(mut self, model: &Model, name: &str, effort: f64) -> Result<Self> {
        self.effort[Self::coordinate(model, name)?] = effort;
        Ok(self)
    }

    /// The velocity coordinate whose limits `name` sets: a one-axis joint's, or a
    /// coordinate named as such (`root_joint.vx`); a joint of several coordinates is
    /// refused, since one value would limit only its first.
    pub fn coordinate(model: &Model, name: &str) -> Result<usize> {
        let k = model.idx_v(name)?;
        let nv = model.velocity_joint(k).kind.nv();
        if nv > 1 && model.velocity_name(k) != name {
            return Err(Error::InvalidState {
                what: format!(
                    "joint '{name}' has {nv} velocity coordinates: give the effort limit of each by its coordinate's name ('{}', …)",
                    model.velocity_name(k)
                ),
            });
        }
        Ok(k)
    }

    /// The bounds on `q̈ₖ` of coordinate `k` at position `qk` (the joint's angle or
    /// displacement) and velocity `vk`, with `A_kk = akk`: the position range and the
    /// velocity limit tightened by [`Self::margin`], braking within a fraction
    /// [`Self::braking`] of the effort (see [`acceleration_bounds`]). `(lo, hi,
    /// position_binds)`, either bound possibly infinite; `None` when the coordinate has no
    /// position or velocity limit.
    pub(crate) fn coordinate_bounds(
        &self,
        k: usize,
        qk: f64,
        vk: f64,
        akk: f64,
    ) -> Option<(f64, f64, [bool; 2])> {
        let (mut lower, mut upper) = (self.lower[k], self.upper[k]);
        if lower.is_finite() && upper.is_finite() {
            let inward = self.margin * 0.5 * (upper - lower);
            (lower, upper) = (lower + inward, upper - inward);
        }
        let vmax = self.velocity[k] * (1.0 - self.margin);
        if !(lower.is_finite() || upper.is_finite() || vmax.is_finite()) {
            return None;
        }
        let brake_max = if self.effort[k].is_finite() {
            self.effort[k] / akk
        } else {
            f64::INFINITY
        };
        Some(acceleration_bounds(
            qk,
            vk,
            lower,
            upper,
            vmax,
            self.dt,
            self.braking * brake_max,
            brake_max,
        ))
    }

    /// `Ok` when every length is the model's `nv` and every value is in range: limits
    /// positive (or `+inf`), `lower ≤ upper`, `dt` in `[1e-6, 1]` s, `braking` in `(0, 1]`,
    /// `task_damping` in `[1e-16, 1]`, `slack` in `(0, 1e-3]`.
    pub fn check(&self, model: &Model) -> Result<()> {
        let n = model.dof();
        for (argument, x) in [
            ("limits.effort", &self.effort),
            ("limits.velocity", &self.velocity),
            ("limits.lower", &self.lower),
            ("limits.upper", &self.upper),
        ] {
            if x.len() != n {
                return Err(Error::Dimension {
                    argument,
                    expected: n.to_string(),
                    actual: x.len().to_string(),
                });
            }
        }
        for k in 0..n {
            let name = model.velocity_name(k);
            for (what, x) in [("effort", self.effort[k]), ("velocity", self.velocity[k])] {
                if x.is_nan() || x <= 0.0 {
                    return Err(Error::InvalidState {
                        what: format!(
                            "the {what} limit of '{name}' is {}: limits must be positive (+inf for none)",
                            crate::error::short(x)
                        ),
                    });
                }
            }
            let (lo, hi) = (self.lower[k], self.upper[k]);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::InvalidState {
                    what: format!(
                        "the position limits of '{name}' are [{}, {}]: they must satisfy lower ≤ upper",
                        crate::error::short(lo),
                        crate::error::short(hi)
                    ),
                });
            }
        }
        for (name, x, ok, range) in [
            (
                "dt",
                self.dt,
                self.dt >= 1e-6 && self.dt <= 1.0,
                "[1e-6, 1] s",
            ),
            (
                "braking",
                self.braking,
                self.braking > 0.0 && self.braking <= 1.0,
                "(0, 1]",
            ),
            (
                "task_damping",
                self.task_damping,
                (1e-16..=1.0).contains(&self.task_damping),
                "[1e-16, 1]",
            ),
            (
                "slack",
                self.slack,
                self.slack > 0.0 && self.slack <= 1e-3,
                "(0, 1e-3]",
            ),
            (
                "margin",
                self.margin,
                (0.0..0.5).contains(&self.margin),
                "[0, 0.5)",
            ),
        ] {
            if !ok {
                return Err(Error::InvalidState {
                    what: format!(
                        "limits.{name} = {} is out of range: it must be in {range}",
                        crate::error::short(x)
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The bounds `lo ≤ q̈ ≤ hi` that keep one joint within its velocity and position limits
/// over the next step `dt`, able to stop before a position limit at the deceleration
/// `brake` it plans with (`+inf`: stop within the step), and never asked for more than
/// `brake_max` (the deceleration of its whole effort). The step is the one of
/// semi-implicit Euler, as rapier and MuJoCo integrate: `q̇⁺ = q̇ + Δt q̈`,
/// `q⁺ = q + Δt q̇⁺`.
///
/// * velocity: `(−q̇_max − q̇)/Δt ≤ q̈ ≤ (q̇_max − q̇)/Δt`;
/// * position: `q⁺ ≤ q_max`, i.e. `q̈ ≤ (q_max − q − Δt q̇)/Δt²`;
/// * viability (after Del Prete 2018): the velocity after the step must still allow
///   stopping before the limit at deceleration `ā`, `q̇⁺² ≤ 2ā (q_max − q − Δt q̇⁺)`,
///   that is `q̇⁺ ≤ −āΔt + √(ā²Δt² + 2ā (q_max − q))` and
///   `q̈ ≤ (−āΔt + √(ā²Δt² + 2ā (q_max − q)) − q̇)/Δt`. Braking at `ā` from there covers
///   at most `q̇⁺²/(2ā)` in discrete time too, so the joint stops short of the limit;
/// * past the limit (`q > q_max`, which a plant's integration can leave a joint at): a
///   return at `q̇⁺ ≤ −min(q̇_max, √(2ā (q − q_max)))`, the viability profile run
///   backwards, so that the way back keeps the velocity limit;
///
/// and their mirror images at the lower limit. No bound asks for a deceleration beyond
/// `brake_max`: a state from which even that cannot stop the joint in time (not viable
/// for `ā`, since `ā` is a fraction of it) is braked at `brake_max`, the limit then passed
/// by the least the effort allows, and the step stays feasible. When the velocity and
/// position bounds contradict, the position bounds alone are kept. Returns `(lo, hi,
/// position_binds)`, with `position_binds` telling for each side whether the position
/// (or viability) bound is the tighter.
#[allow(clippy::too_many_arguments)]
pub fn acceleration_bounds(
    q: f64,
    v: f64,
    lower: f64,
    upper: f64,
    vmax: f64,
    dt: f64,
    brake: f64,
    brake_max: f64,
) -> (f64, f64, [bool; 2]) {
    let floor = -brake_max.max(brake);
    let vel_hi = ((vmax - v) / dt).max(floor);
    let vel_lo = ((-vmax - v) / dt).min(-floor);
    let pos_hi = upper_position_bound(upper - q, v, dt, brake, vmax).max(floor);
    let pos_lo = (-upper_position_bound(q - lower, -v, dt, brake, vmax)).min(-floor);
    let (mut lo, mut hi) = (vel_lo.max(pos_lo), vel_hi.min(pos_hi));
    if lo > hi {
        lo = pos_lo.min(pos_hi);
        hi = pos_hi;
    }
    (lo, hi, [pos_lo >= vel_lo, pos_hi <= vel_hi])
}

/// The upper bound on `q̈` from the position limit `d` ahead (`d = q_max − q`, negative
/// past the limit), velocity `v`, step `dt`, planned braking `brake` and velocity limit
/// `vmax`.
fn upper_position_bound(d: f64, v: f64, dt: f64, brake: f64, vmax: f64) -> f64 {
    if d == f64::INFINITY {
        return f64::INFINITY;
    }
    if d < 0.0 {
        // Past the limit: back at the viability profile's speed, within the velocity
        // limit (within one step when neither bounds it).
        let back = (2.0 * brake * -d).sqrt().min(vmax).min(-d / dt);
        return (-back - v) / dt;
    }
    let plain = (d - dt * v) / (dt * dt);
    if !brake.is_finite() {
        return plain;
    }
    let disc = brake * brake * dt * dt + 2.0 * brake * d;
    let viable = (-brake * dt + disc.sqrt() - v) / dt;
    plain.min(viable)
}

/// What a row of the QP is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// `|Γᵢ| ≤ Γᵢ,max`.
    Effort,
    /// The velocity bound on `q̈ᵢ`.
    Velocity,
    /// The position (viability) bound on `q̈ᵢ`.
    Position,
}

impl ConstraintKind {
    /// `"effort"`, `"velocity"` or `"position"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ConstraintKind::Effort => "effort",
            ConstraintKind::Velocity => "velocity",
            ConstraintKind::Position => "position",
        }
    }
}

/// A limit the QP's solution touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActiveConstraint {
    /// Which limit.
    pub kind: ConstraintKind,
    /// The velocity coordinate.
    pub joint: usize,
    /// `true` at the upper limit, `false` at the lower.
    pub upper: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Row {
    Limit(ActiveConstraint),
    Task,
}

/// The QP's workspace, preallocated for a model and a task of `m` rows.
#[derive(Debug, Clone)]
pub(crate) struct LimitsQp {
    pub(crate) limits: ControlLimits,
    /// The coordinates without a motor: `Γᵢ = (A q̈ + b + g)ᵢ = 0` there.
    unactuated: Vec<usize>,
    solver: QpSolver,
    h: DMatrix<f64>,
    c: Vec<f64>,
    /// `A q̈₀`, formed once a step for both levels' linear terms.
    ma0: Vec<f64>,
    w: Vec<f64>,
    qdd: Vec<f64>,
    ineq: Constraints,
    eq: Constraints,
    tags: Vec<Row>,
    active: Vec<ActiveConstraint>,
    residuals: [f64; 2],
    iterations: usize,
    level2: bool,
}

/// The inputs of one solve, borrowed from the controller.
pub(crate) struct Step<'a> {
    pub(crate) model: &'a Model,
    pub(crate) q: &'a [f64],
    pub(crate) v: &'a [f64],
    /// `A(q)`, both triangles.
    pub(crate) mass: &'a DMatrix<f64>,
    /// `b + g`.
    pub(crate) h: &'a [f64],
    /// `A⁻¹(Γ₀ − b − g)`.
    pub(crate) a0: &'a [f64],
    /// The task rows of `J`, by column (`jcols[k][i]`).
    pub(crate) jcols: &'a [nalgebra::Vector6<f64>],
    /// `F* − J̇q̇`, the task acceleration level 1 asks of `J q̈`.
    pub(crate) r: &'a [f64],
}

impl LimitsQp {
    pub(crate) fn new(
        model: &Model,
        m: usize,
        limits: ControlLimits,
        actuation: &Actuation,
    ) -> Result<Self> {
        limits.check(model)?;
        actuation.check(model)?;
        let unactuated: Vec<usize> = actuation.unactuated_indices().collect();
        let n = model.dof();
        let rows = 4 * n + 2 * m;
        Ok(Self {
            limits,
            eq: Constraints::with_capacity(unactuated.len(), n),
            unactuated,
            solver: QpSolver::new(n, rows),
            h: DMatrix::zeros(n, n),
            c: vec![0.0; n],
            ma0: vec![0.0; n],
            w: vec![0.0; m],
            qdd: vec![0.0; n],
            ineq: Constraints::with_capacity(rows, n),
            tags: Vec::with_capacity(rows),
            active: Vec::with_capacity(rows),
            residuals: [f64::NAN; 2],
            iterations: 0,
            level2: true,
        })
    }

    pub(crate) fn active(&self) -> &[ActiveConstraint] {
        &self.active
    }

    pub(crate) fn residuals(&self) -> [f64; 2] {
        self.residuals
    }

    pub(crate) fn iterations(&self) -> usize {
        self.iterations
    }

    pub(crate) fn level2_solved(&self) -> bool {
        self.level2
    }

    /// Solves both levels; writes `Γ = A q̈ + b + g` into `tau`.
    pub(crate) fn solve(&mut self, s: &Step<'_>, tau: &mut [f64]) -> Result<()> {
        let n = s.model.dof();
        // Nothing of a previous step survives a failed one.
        self.active.clear();
        self.residuals = [f64::NAN; 2];
        self.level2 = false;
        let m = s.r.len();
        let lim = &self.limits;
        self.ineq.clear();
        self.tags.clear();
        // No motor: (A q̈)ᵢ = −hᵢ.
        self.eq.clear();
        for &k in &self.unactuated {
            self.eq.push_with(-s.h[k], |o| {
                for (c, x) in o.iter_mut().enumerate() {
                    *x = s.mass[(k, c)];
                }
            });
        }
        // Effort: −Γmax − h ≤ A q̈ ≤ Γmax − h.
        for k in 0..n {
            let e = lim.effort[k];
            if e.is_finite() && !self.unactuated.contains(&k) {
                let row = |out: &mut [f64], sign: f64| {
                    for (c, o) in out.iter_mut().enumerate() {
                        *o = sign * s.mass[(k, c)];
                    }
                };
                self.ineq.push_with(-e - s.h[k], |o| row(o, 1.0));
                self.tags.push(Row::Limit(ActiveConstraint {
                    kind: ConstraintKind::Effort,
                    joint: k,
                    upper: false,
                }));
                self.ineq.push_with(-e + s.h[k], |o| row(o, -1.0));
                self.tags.push(Row::Limit(ActiveConstraint {
                    kind: ConstraintKind::Effort,
                    joint: k,
                    upper: true,
                }));
            }
        }
        // Velocity and position: lo ≤ q̈ᵢ ≤ hi on the one-axis joints with limits.
        for k in 0..n {
            let qk = s.q[s.model.q_index(k)];
            let Some((lo, hi, position)) = lim.coordinate_bounds(k, qk, s.v[k], s.mass[(k, k)])
            else {
                continue;
            };
            let kind = |p: bool| {
                if p {
                    ConstraintKind::Position
                } else {
                    ConstraintKind::Velocity
                }
            };
            if lo.is_finite() {
                self.ineq.push_with(lo, |o| o[k] = 1.0);
                self.tags.push(Row::Limit(ActiveConstraint {
                    kind: kind(position[0]),
                    joint: k,
                    upper: false,
                }));
            }
            if hi.is_finite() {
                self.ineq.push_with(-hi, |o| o[k] = -1.0);
                self.tags.push(Row::Limit(ActiveConstraint {
                    kind: kind(position[1]),
                    joint: k,
                    upper: true,
                }));
            }
        }
        let hard = self.ineq.len();
        // Level 1: H = JᵀJ + εA, c = −Jᵀr − εA q̈₀.
        let (mut trj, mut tra) = (0.0, 0.0);
        for k in 0..n {
            trj += s.jcols[k].rows(0, m).norm_squared();
            tra += s.mass[(k, k)];
        }
        let eps = lim.task_damping * if trj > 0.0 { trj / tra } else { 1.0 };
        for c in 0..n {
            for r in c..n {
                let jj = s.jcols[r].rows(0, m).dot(&s.jcols[c].rows(0, m));
                self.h[(r, c)] = jj + eps * s.mass[(r, c)];
            }
        }
        for k in 0..n {
            self.ma0[k] = (0..n).map(|c| s.mass[(k, c)] * s.a0[c]).sum();
            self.c[k] = -s.jcols[k]
                .rows(0, m)
                .dot(&nalgebra::DVectorView::from_slice(s.r, m))
                - eps * self.ma0[k];
        }
        self.iterations = 0;
        // Where J has rank m < n the Hessian's smallest eigenvalues are ε times A's; when
        // rounding makes that indefinite, ε grows a hundredfold (at most five times).
        let mut eps = eps;
        let mut tries = 0;
        loop {
            match self.solver.solve(&self.h, &self.c, &self.eq, &self.ineq) {
                Err(QpFailure::NotConvex) if tries < 5 => {
                    tries += 1;
                    let more = 99.0 * eps;
                    eps *= 100.0;
                    for col in 0..n {
                        for r in col..n {
                            self.h[(r, col)] += more * s.mass[(r, col)];
                        }
                        self.c[col] -= more * self.ma0[col];
                    }
                }
                Err(f) => return Err(self.failure(s.model, f, 1)),
                Ok(_) => break,
            }
        }
        self.qdd.copy_from_slice(self.solver.solution());
        self.iterations += self.solver.iterations();
        let mut res1 = 0.0;
        for i in 0..m {
            let jq: f64 = (0..n).map(|k| s.jcols[k][i] * self.qdd[k]).sum();
            self.w[i] = jq - s.r[i];
            res1 += self.w[i] * self.w[i];
        }
        // Level 2: H = A, c = −A q̈₀, with level 1's task acceleration kept.
        for i in 0..m {
            let target = s.r[i] + self.w[i];
            let band = lim.slack * (1.0 + target.abs());
            self.ineq.push_with(target - band, |o| {
                for k in 0..n {
                    o[k] = s.jcols[k][i];
                }
            });
            self.tags.push(Row::Task);
            self.ineq.push_with(-target - band, |o| {
                for k in 0..n {
                    o[k] = -s.jcols[k][i];
                }
            });
            self.tags.push(Row::Task);
        }
        for c in 0..n {
            for r in c..n {
                self.h[(r, c)] = s.mass[(r, c)];
            }
            self.c[c] = -self.ma0[c];
        }
        // Level 1's solution meets every row of level 2, so level 2 fails only where its
        // rows are degenerate (near a singularity of J the band's rows are nearly
        // dependent); the step then keeps level 1's solution, which already minimizes
        // ε‖q̈ − q̈₀‖²_A among the task-optimal accelerations.
        self.level2 = self
            .solver
            .solve(&self.h, &self.c, &self.eq, &self.ineq)
            .is_ok();
        self.iterations += self.solver.iterations();
        if self.level2 {
            self.qdd.copy_from_slice(self.solver.solution());
        }
        // ‖q̈ − q̈₀‖_A.
        let mut res2 = 0.0;
        for r in 0..n {
            let mut row = 0.0;
            for c in 0..n {
                row += s.mass[(r, c)] * (self.qdd[c] - s.a0[c]);
            }
            res2 += (self.qdd[r] - s.a0[r]) * row;
        }
        self.residuals = [res1.sqrt(), res2.max(0.0).sqrt()];
        // The limits the solution touches: every hard row met with equality (to 1e-9 of
        // its scale), whether the solver holds it in its active set or another row
        // carries its multiplier (level 2's task band often does).
        self.active.clear();
        let xmax = self.qdd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..hard {
            let row = self.ineq.row(i);
            let scale = self
                .ineq
                .bound(i)
                .abs()
                .max(row.iter().map(|a| a.abs()).sum::<f64>() * xmax);
            if self.ineq.slack(i, &self.qdd) <= 1e-9 * scale {
                if let Row::Limit(a) = self.tags[i] {
                    self.active.push(a);
                }
            }
        }
        // Γ = A q̈ + b + g, within the effort limits (the QP meets them to its tolerance,
        // 1e-11 relative; the clamp removes that rounding).
        for k in 0..n {
            let t: f64 = (0..n).map(|c| s.mass[(k, c)] * self.qdd[c]).sum::<f64>() + s.h[k];
            let e = self.limits.effort[k];
            tau[k] = t.clamp(-e, e);
        }
        // Exactly zero where there is no motor (the QP meets it to its tolerance).
        for &k in &self.unactuated {
            tau[k] = 0.0;
        }
        Ok(())
    }

    /// The error of a failed level, naming the constraint.
    fn failure(&self, model: &Model, f: QpFailure, level: usize) -> Error {
        let describe = |i: usize| match self.tags.get(i) {
            Some(Row::Limit(a)) => format!(
                "the {} limit of '{}' ({} side)",
                a.kind.as_str(),
                model.velocity_name(a.joint),
                if a.upper { "upper" } else { "lower" }
            ),
            _ => "level 1's task acceleration".to_string(),
        };
        let what = match f {
            QpFailure::Infeasible(i) => {
                let others: Vec<String> = self
                    .solver
                    .conflicting_inequalities()
                    .map(describe)
                    .collect();
                if others.is_empty() {
                    format!("{} cannot be met", describe(i))
                } else {
                    format!(
                        "these limits cannot all be met at this state: {}",
                        conflict_list(&others, &describe(i))
                    )
                }
            }
            QpFailure::NotConvex => {
                return Error::Singular {
                    what: format!(
                        "limits, level {level}: the QP's Hessian is not positive definite (the mass matrix is nearly singular)"
                    ),
                }
            }
            QpFailure::DependentEquality(_) => {
                "the unactuated coordinates' dynamics contradict each other".into()
            }
            QpFailure::Size => {
                "the QP does not match its workspace".into()
            }
            QpFailure::IterationLimit => "the QP solver reached its iteration bound".into(),
        };
        Error::Infeasible {
            what: format!("limits, level {level}: {what}"),
        }
    }
}

/// `"a, b, …, last"` for the rows of an infeasibility certificate: at most six of
/// `others`, then `last` (the row that could not be added), then how many were left out
/// (`" and k more"`).
pub(crate) fn conflict_list(others: &[String], last: &str) -> String {
    let shown = others.len().min(6);
    let more = match others.len() - shown {
        0 => String::new(),
        k => format!(" and {k} more"),
    };
    let head: String = others[..shown].iter().map(|o| format!("{o}, ")).collect();
    format!("{head}{last}{more}")
}
