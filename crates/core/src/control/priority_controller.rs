//! Several tasks in a strict priority hierarchy (Khatib 1987; Sentis & Khatib 2005):
//! level `k` acts in the dynamically consistent null space of every level above it.
//!
//! With `N_{<k}` the joint-space null-space projector of the levels above `k` (`I` for
//! the first), the level's prioritized Jacobian is `J_{k|<k} = J_k N_{<k}`, its inertia
//! `Λ_{k|<k} = (J_{k|<k} A⁻¹ J_{k|<k}ᵀ)⁻¹`, and its force
//!
//! `F_k = Λ_{k|<k} (ẍ*_k − J̇_k q̇ − J_k A⁻¹ (Γ_{<k} − b − g))`,
//!
//! where `Γ_{<k} = Σ_{j<k} J_{j|<j}ᵀ F_j` are the torques of the levels above, so the
//! level's acceleration `J_k q̈ + J̇_k q̇` is its command `ẍ*_k` whenever the levels above
//! leave the freedom for it. Then `N_{<k+1} = N_{<k} (I − J̄_{k|<k} J_{k|<k})` with
//! `J̄ = A⁻¹ Jᵀ Λ`. Because `J_j A⁻¹ J_{k|<k}ᵀ = J_j N_{<k} A⁻¹ J_kᵀ = 0` for `j < k`, a
//! lower level's torques cause no acceleration of a higher level's coordinates. The
//! null-space objectives act last, through `N_{<K}ᵀ` of all levels.
//!
//! A lower level in conflict with a higher one loses rank in `J_{k|<k}`: its `Λ` is
//! formed with [`PriorityController::with_lower_regularization`] (truncated by
//! default: the blocked directions get no force). Dense n×n algebra, preallocated: no
//! step allocates.

use nalgebra::{DMatrix, DVector, Vector6};

use super::controller::{Gains, Target};
use super::null_space_objective::NullSpaceObjective;
use super::regularization::InverseScratch;
use super::regularization::Regularization;
use super::stacked_op_space::invert_stack;
use super::task::Task;
use crate::algorithms::cholesky::{factorize, solve_matrix_in_place};
use crate::algorithms::crba::crba_from_inertias;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{
    bias_acceleration_unchecked, jacobian_unchecked, op_point_unchecked, ReferenceFrame,
};
use crate::algorithms::kinematics::fk_inertias_unchecked;
use crate::algorithms::rnea::bias_gravity_sweep;
use crate::error::{check_vector, Error, Result};
use crate::math::dense::gemm_nn;
use crate::math::spatial::rotation_log;
use crate::model::Model;

/// One level of the hierarchy: its tasks (stacked at equal priority) and their gains.
#[derive(Debug, Clone)]
struct Level {
    tasks: Vec<Task>,
    offsets: Vec<usize>,
    m: usize,
    gains: Gains,
    j6: DMatrix<f64>,
    /// `J_k` and `J_{k|<k}` (m×n).
    j: DMatrix<f64>,
    jp: DMatrix<f64>,
    /// `J_{k|<k}ᵀ` and `A⁻¹ J_{k|<k}ᵀ`, then `J̄_{k|<k}` (n×m).
    jpt: DMatrix<f64>,
    z: DMatrix<f64>,
    jbar: DMatrix<f64>,
    lambda_inv: DMatrix<f64>,
    lambda: DMatrix<f64>,
    scratch: InverseScratch,
    jdot_qdot: DVector<f64>,
    fstar: DVector<f64>,
    rhs: DVector<f64>,
    force: DVector<f64>,
    /// Largest position and orientation error over the level's points, last step.
    errors: (f64, f64),
    rcond: f64,
}

/// The controller of a task hierarchy; build once, then [`PriorityController::step`]
/// allocates nothing.
#[derive(Debug, Clone)]
pub struct PriorityController {
    model_id: u64,
    n: usize,
    levels: Vec<Level>,
    objectives: Vec<NullSpaceObjective>,
    first_regularization: Regularization,
    lower_regularization: Regularization,
    a_inv: DMatrix<f64>,
    n_prec: DMatrix<f64>,
    tmp: DMatrix<f64>,
    tau: DVector<f64>,
    tau_levels: DVector<f64>,
    w: DVector<f64>,
    gamma0: DVector<f64>,
    weighted: DVector<f64>,
    b: DVector<f64>,
    g: DVector<f64>,
}

impl PriorityController {
    /// A hierarchy with one level per entry of `levels`, highest priority first; each
    /// level is its tasks (stacked, equal priority) and their gains.
    pub fn new(model: &Model, levels: &[(Vec<Task>, Gains)]) -> Result<Self> {
        Data::check_dense(model)?;
        let total: usize = levels.iter().map(|(t, _)| t.len()).sum();
        if total > super::stacked_op_space::MAX_TASKS {
            return Err(Error::Dimension {
                argument: "levels",
                expected: format!(
                    "at most {} tasks in all",
                    super::stacked_op_space::MAX_TASKS
                ),
                actual: total.to_string(),
            });
        }
        if levels.is_empty() || levels.iter().any(|(t, _)| t.is_empty()) {
            return Err(Error::Dimension {
                argument: "levels",
                expected: "at least one level, each with at least one task".into(),
                actual: format!(
                    "{:?}",
                    levels.iter().map(|(t, _)| t.len()).collect::<Vec<_>>()
                ),
            });
        }
        let n = model.dof();
        let z = DMatrix::zeros;
        let mut out = Vec::with_capacity(levels.len());
        for (tasks, gains) in levels {
            super::controller::check_gains(gains)?;
            let mut offsets = Vec::with_capacity(tasks.len() + 1);
            let mut m = 0;
            for t in tasks {
                t.validate(model)?;
                offsets.push(m);
                m += t.dim();
            }
            offsets.push(m);
            out.push(Level {
                tasks: tasks.clone(),
                offsets,
                m,
                gains: *gains,
                j6: z(6, n),
                j: z(m, n),
                jp: z(m, n),
                jpt: z(n, m),
                z: z(n, m),
                jbar: z(n, m),
                lambda_inv: z(m, m),
                lambda: z(m, m),
                scratch: InverseScratch::new(m),
                jdot_qdot: DVector::zeros(m),
                fstar: DVector::zeros(m),
                rhs: DVector::zeros(m),
                force: DVector::zeros(m),
                errors: (0.0, 0.0),
                rcond: 0.0,
            });
        }
        Ok(Self {
            model_id: model.id,
            n,
            levels: out,
            objectives: Vec::new(),
            first_regularization: Regularization::default(),
            lower_regularization: Regularization::Truncated { rel_tol: 1e-9 },
            a_inv: z(n, n),
            n_prec: DMatrix::identity(n, n),
            tmp: z(n, n),
            tau: DVector::zeros(n),
            tau_levels: DVector::zeros(n),
            w: DVector::zeros(n),
            gamma0: DVector::zeros(n),
            weighted: DVector::zeros(n),
            b: DVector::zeros(n),
            g: DVector::zeros(n),
        })
    }

    /// Adds a null-space objective, acting below every level.
    pub fn with_objective(mut self, objective: NullSpaceObjective) -> Self {
        self.objectives.push(objective);
        self
    }

    /// Adds a null-space objective in place (allocates: set up, not in a loop).
    pub fn add_objective(&mut self, objective: NullSpaceObjective) {
        self.objectives.push(objective);
    }

    /// Changes how the lower levels' `Λ` are formed (no allocation).
    pub fn set_lower_regularization(&mut self, r: Regularization) -> Result<()> {
        r.check()?;
        self.lower_regularization = r;
        Ok(())
    }

    /// How the first level's `Λ` is formed (default: exact; a singular task is an error).
    pub fn with_first_regularization(mut self, r: Regularization) -> Self {
        self.first_regularization = r;
        self
    }

    /// How the lower levels' `Λ` are formed (default: truncated at 1e-9, so directions a
    /// higher level blocks get no force).
    pub fn with_lower_regularization(mut self, r: Regularization) -> Self {
        self.lower_regularization = r;
        self
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Number of points (targets) of level `k`.
    pub fn points(&self, k: usize) -> usize {
        self.levels[k].tasks.len()
    }

    /// Changes the gains of level `k` between steps (no allocation).
    pub fn set_gains(&mut self, k: usize, gains: Gains) -> Result<()> {
        super::controller::check_gains(&gains)?;
        let count = self.levels.len();
        self.levels
            .get_mut(k)
            .ok_or_else(|| Error::InvalidState {
                what: format!("no level #{k}: the controller has {count}"),
            })?
            .gains = gains;
        Ok(())
    }

    /// `J_{k|<k}` of the last step (m_k×n).
    pub fn prioritized_jacobian(&self, k: usize) -> &DMatrix<f64> {
        &self.levels[k].jp
    }

    /// `J_k` of the last step (m_k×n).
    pub fn jacobian(&self, k: usize) -> &DMatrix<f64> {
        &self.levels[k].j
    }

    /// `J̇_k q̇` of the last step.
    pub fn jdot_qdot(&self, k: usize) -> &DVector<f64> {
        &self.levels[k].jdot_qdot
    }

    /// The commanded acceleration `ẍ*_k` of the last step.
    pub fn commanded_acceleration(&self, k: usize) -> &DVector<f64> {
        &self.levels[k].fstar
    }

    /// Largest position (m) and orientation (rad) error of level `k`'s points, last step.
    pub fn errors(&self, k: usize) -> (f64, f64) {
        self.levels[k].errors
    }

    /// Reciprocal-condition estimate of level `k`'s `Λ⁻¹_{k|<k}` (0 when a higher level
    /// blocks a direction).
    pub fn rcond(&self, k: usize) -> f64 {
        self.levels[k].rcond
    }

    /// One step toward `targets` — one per point, levels in order, each level's points
    /// in order: returns `Γ`. No allocation.
    pub fn step(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
        targets: &[Target],
    ) -> Result<&DVector<f64>> {
        if model.id != self.model_id {
            return Err(Error::InvalidState {
                what: format!(
                    "this PriorityController was made for another model than '{}'",
                    model.name()
                ),
            });
        }
        data.check(model)?;
        let n = self.n;
        model.check_q(q)?;
        check_vector("v", v, n)?;
        let expected: usize = self.levels.iter().map(|l| l.tasks.len()).sum();
        if targets.len() != expected {
            return Err(Error::Dimension {
                argument: "targets",
                expected: format!("{expected} (one per point)"),
                actual: targets.len().to_string(),
            });
        }
        for t in targets {
            super::controller::check_target(t)?;
        }
        self.first_regularization.check()?;
        self.lower_regularization.check()?;
        fk_inertias_unchecked(model, data, q);
        crba_from_inertias(model, data);
        factorize(model, data)?;
        self.a_inv.fill_with_identity();
        solve_matrix_in_place(model, data, &mut self.a_inv)?;
        bias_gravity_sweep(model, data, v, self.b.as_mut_slice(), self.g.as_mut_slice());
        self.n_prec.fill_with_identity();
        self.tau_levels.as_mut_slice().fill(0.0);
        let mut next_target = 0;
        for (k, level) in self.levels.iter_mut().enumerate() {
            // J_k, J̇_k q̇ and the command ẍ*_k, point by point.
            let (mut pe, mut oe) = (0.0f64, 0.0f64);
            for (t, task) in level.tasks.iter().enumerate() {
                let target = &targets[next_target];
                next_target += 1;
                let point = task.point();
                jacobian_unchecked(
                    model,
                    data,
                    point,
                    ReferenceFrame::LocalWorldAligned,
                    &mut level.j6,
                );
                let jd = bias_acceleration_unchecked(model, data, v, point);
                let (rot, pos) = op_point_unchecked(model, data, point);
                let ep = target.position - pos;
                let eo = rotation_log(&(target.rotation * rot.transpose()));
                let e = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
                let mut xdot = Vector6::<f64>::zeros();
                for c in 0..n {
                    for r in 0..6 {
                        xdot[r] += level.j6[(r, c)] * v[c];
                    }
                }
                for (i, &r) in task.selected_rows().iter().enumerate() {
                    let row = level.offsets[t] + i;
                    for c in 0..n {
                        level.j[(row, c)] = level.j6[(r, c)];
                    }
                    level.jdot_qdot[row] = jd[r];
                    let (kp, kv) = if r < 3 {
                        pe = pe.max(ep.norm());
                        (level.gains.kp_position, level.gains.kv_position)
                    } else {
                        oe = oe.max(eo.norm());
                        (level.gains.kp_orientation, level.gains.kv_orientation)
                    };
                    level.fstar[row] =
                        target.acceleration[r] + kv * (target.velocity[r] - xdot[r]) + kp * e[r];
                }
            }
            level.errors = (pe, oe);
            // J_{k|<k} = J_k N_{<k}; Z = A⁻¹ J_{k|<k}ᵀ; Λ⁻¹ = J_{k|<k} Z.
            gemm_nn(1.0, &level.j, &self.n_prec, 0.0, &mut level.jp);
            level.jp.transpose_to(&mut level.jpt);
            gemm_nn(1.0, &self.a_inv, &level.jpt, 0.0, &mut level.z);
            gemm_nn(1.0, &level.jp, &level.z, 0.0, &mut level.lambda_inv);
            let reg = if k == 0 {
                self.first_regularization
            } else {
                self.lower_regularization
            };
            // The level's own scale, max diag(J_k A⁻¹ J_kᵀ) before projection: what a
            // truncation of the projected Λ⁻¹ is relative to.
            let mut scale = 0.0f64;
            for r in 0..level.m {
                let mut sr = 0.0;
                for i in 0..n {
                    let mut t = 0.0;
                    for c in 0..n {
                        t += self.a_inv[(i, c)] * level.j[(r, c)];
                    }
                    sr += level.j[(r, i)] * t;
                }
                scale = scale.max(sr);
            }
            invert(level, reg, model, scale)?;
            gemm_nn(1.0, &level.z, &level.lambda, 0.0, &mut level.jbar);
            // rhs = ẍ* − J̇q̇ − J A⁻¹ (Γ_{<k} − b − g); F = Λ rhs.
            for i in 0..n {
                self.tau[i] = self.tau_levels[i] - self.b[i] - self.g[i];
            }
            for i in 0..n {
                let mut s = 0.0;
                for c in 0..n {
                    s += self.a_inv[(i, c)] * self.tau[c];
                }
                self.w[i] = s;
            }
            for r in 0..level.m {
                let mut s = level.fstar[r] - level.jdot_qdot[r];
                for c in 0..n {
                    s -= level.j[(r, c)] * self.w[c];
                }
                level.rhs[r] = s;
            }
            for r in 0..level.m {
                let mut f = 0.0;
                for c in 0..level.m {
                    f += level.lambda[(r, c)] * level.rhs[c];
                }
                level.force[r] = f;
            }
            for i in 0..n {
                let mut s = 0.0;
                for r in 0..level.m {
                    s += level.jp[(r, i)] * level.force[r];
                }
                self.tau_levels[i] += s;
            }
            // N_{<k+1} = N_{<k} (I − J̄ J_{k|<k}) = N_{<k} − (N_{<k} J̄) J_{k|<k}.
            gemm_nn(1.0, &self.n_prec, &level.jbar, 0.0, &mut level.z);
            gemm_nn(-1.0, &level.z, &level.jp, 0.0, &mut self.tmp);
            self.n_prec += &self.tmp;
        }
        // Γ₀ through N_{<K}ᵀ.
        self.gamma0.as_mut_slice().fill(0.0);
        self.weighted.as_mut_slice().fill(0.0);
        for o in &self.objectives {
            if o.mass_weighted {
                o.add_torque(q, v, self.weighted.as_mut_slice());
            } else {
                o.add_torque(q, v, self.gamma0.as_mut_slice());
            }
        }
        let a = data.mass_matrix();
        for i in 0..n {
            let mut s = 0.0;
            for c in 0..n {
                s += a[(i, c)] * self.weighted[c];
            }
            self.gamma0[i] += s;
        }
        for i in 0..n {
            let mut s = 0.0;
            for c in 0..n {
                s += self.n_prec[(c, i)] * self.gamma0[c];
            }
            self.tau[i] = self.tau_levels[i] + s;
        }
        if let Some(index) = self.tau.iter().position(|x| !x.is_finite()) {
            return Err(Error::Singular {
                what: format!(
                    "the hierarchy's torque is not finite at joint '{}'",
                    model.velocity_name(index)
                ),
            });
        }
        Ok(&self.tau)
    }
}

/// `Λ = (Λ⁻¹)⁻¹` of a level under `reg`, a truncation relative to `scale` (the level's
/// unprojected `J A⁻¹ Jᵀ`) when larger than the projected `Λ⁻¹`'s own.
fn invert(level: &mut Level, reg: Regularization, model: &Model, scale: f64) -> Result<()> {
    invert_stack(
        &level.lambda_inv,
        reg,
        &mut level.lambda,
        &mut level.scratch,
        &mut level.rcond,
        model,
        &level.tasks,
        |names, rcond| {
            format!(
            "the level with frames {names:?} is singular (reciprocal condition ≈ {rcond:.1e}); use a Damped or Truncated regularization"
        )
        },
        "a damped level Λ⁻¹ is not positive definite",
        scale,
    )
}
