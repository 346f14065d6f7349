//! Several operational points as one task: the rows of each point's task stacked into
//! `J = [J₁; J₂; …]` of dimension `m = Σ mᵢ` (both hands of a humanoid: m = 12; hands and
//! feet: m = 24), with the operational-space quantities of the stack (paper §2; Khatib
//! 1987): `Λ = (J A⁻¹ Jᵀ)⁻¹` — which couples the points: pushing one hand moves the
//! other — `J̄ = A⁻¹JᵀΛ`, `Nᵀ = I − JᵀJ̄ᵀ`, `μ = J̄ᵀb − ΛJ̇q̇`, `p = J̄ᵀg`.
//!
//! Formed through the tree-sparse factor `A = LᵀL` as for one point (`Y = L⁻ᵀJᵀ`,
//! `Λ⁻¹ = YᵀY`), with m×m matrices of any size; everything is preallocated and no call
//! after [`StackedOpSpace::new`] allocates.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::dense::{gemm_nn, gemm_tn, regularized_inverse, InverseFailure, InverseScratch};
use super::task::{Regularization, Task};
use crate::cholesky::{factorize, solve_l_unchecked, solve_lt_unchecked};
use crate::crba::crba_from_inertias;
use crate::data::Data;
use crate::error::{check_vector, Error, Result};
use crate::jacobian::{
    bias_acceleration_unchecked, jacobian_unchecked, op_point_position, ReferenceFrame,
};
use crate::kinematics::fk_inertias_unchecked;
use crate::model::Model;
use crate::rnea::bias_gravity_sweep;

/// The workspace and results of a stack of [`Task`]s.
#[derive(Debug, Clone)]
pub struct StackedOpSpace {
    model_id: u64,
    tasks: Vec<Task>,
    /// First row of each task in the stack, and `m` at the end.
    offsets: Vec<usize>,
    m: usize,
    n: usize,
    regularization: Regularization,
    j6: DMatrix<f64>,
    j: DMatrix<f64>,
    /// `Y = L⁻ᵀJᵀ`, then `Z = A⁻¹Jᵀ` (n×m).
    y: DMatrix<f64>,
    lambda_inv: DMatrix<f64>,
    lambda: DMatrix<f64>,
    scratch: InverseScratch,
    rcond: f64,
    jbar: DMatrix<f64>,
    nt: DMatrix<f64>,
    b: DVector<f64>,
    g: DVector<f64>,
    jdot_qdot: DVector<f64>,
    mu: DVector<f64>,
    p: DVector<f64>,
    /// Pose of each point.
    poses: Vec<(Matrix3<f64>, Vector3<f64>)>,
}

impl StackedOpSpace {
    /// A workspace for the stack of `tasks` (at least one) on `model`, with
    /// [`Regularization::default`].
    pub fn new(model: &Model, tasks: &[Task]) -> Result<Self> {
        if tasks.is_empty() {
            return Err(Error::Dimension {
                argument: "tasks",
                expected: "at least one task".into(),
                actual: "0".into(),
            });
        }
        let mut offsets = Vec::with_capacity(tasks.len() + 1);
        let mut m = 0;
        for t in tasks {
            t.validate(model)?;
            offsets.push(m);
            m += t.dim();
        }
        offsets.push(m);
        let n = model.dof();
        let z = DMatrix::zeros;
        Ok(Self {
            model_id: model.id,
            tasks: tasks.to_vec(),
            offsets,
            m,
            n,
            regularization: Regularization::default(),
            j6: z(6, n),
            j: z(m, n),
            y: z(n, m),
            lambda_inv: z(m, m),
            lambda: z(m, m),
            scratch: InverseScratch::new(m),
            rcond: 0.0,
            jbar: z(n, m),
            nt: DMatrix::identity(n, n),
            b: DVector::zeros(n),
            g: DVector::zeros(n),
            jdot_qdot: DVector::zeros(m),
            mu: DVector::zeros(m),
            p: DVector::zeros(m),
            poses: vec![(Matrix3::identity(), Vector3::zeros()); tasks.len()],
        })
    }

    /// Sets how `Λ` is formed near singularities (checked by the next computation).
    pub fn with_regularization(mut self, r: Regularization) -> Self {
        self.regularization = r;
        self
    }

    /// Changes the regularization in place (no allocation).
    pub fn set_regularization(&mut self, r: Regularization) -> Result<()> {
        r.check()?;
        self.regularization = r;
        Ok(())
    }

    fn check(&self, model: &Model, data: &Data) -> Result<()> {
        if model.id != self.model_id {
            return Err(Error::InvalidState {
                what: format!(
                    "this StackedOpSpace was made for another model than '{}'",
                    model.name()
                ),
            });
        }
        self.regularization.check()?;
        data.check(model)
    }

    /// Kinematics, `A`, its factor, the stacked `J` and `Λ` at `q`. No allocation.
    pub fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.check(model, data)?;
        model.check_q(q)?;
        fk_inertias_unchecked(model, data, q);
        crba_from_inertias(model, data);
        factorize(model, data)?;
        for (t, task) in self.tasks.iter().enumerate() {
            let point = task.point();
            jacobian_unchecked(
                model,
                data,
                point,
                ReferenceFrame::LocalWorldAligned,
                &mut self.j6,
            );
            self.poses[t] = op_point_position(model, data, point);
            for (i, &r) in task.selected_rows().iter().enumerate() {
                let row = self.offsets[t] + i;
                for k in 0..self.n {
                    self.j[(row, k)] = self.j6[(r, k)];
                }
            }
        }
        // Y = L⁻ᵀ Jᵀ column by column; Λ⁻¹ = Yᵀ Y.
        self.j.transpose_to(&mut self.y);
        for c in 0..self.m {
            solve_lt_unchecked(model, &data.chol, self.y.column_mut(c).as_mut_slice());
        }
        gemm_tn(1.0, &self.y, &self.y, 0.0, &mut self.lambda_inv);
        self.invert(model)
    }

    fn invert(&mut self, model: &Model) -> Result<()> {
        invert_stack(
            &self.lambda_inv,
            self.regularization,
            &mut self.lambda,
            &mut self.scratch,
            &mut self.rcond,
            model,
            &self.tasks,
            |names, rcond| {
                format!(
                "the stacked task at frames {names:?} is singular (Λ⁻¹ reciprocal condition ≈ {rcond:.1e}); use Regularization::Damped or Truncated"
            )
            },
            "damped Λ⁻¹ is not positive definite",
        )
    }

    /// Everything at `(q, q̇)`: `A`, `J`, `Λ`, `J̄`, `Nᵀ`, `b`, `g`, `J̇q̇`, `μ`, `p`, the
    /// points' poses. No allocation.
    pub fn compute(&mut self, model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
        check_vector("v", v, self.n)?;
        self.compute_lambda(model, data, q)?;
        // Z = A⁻¹Jᵀ = L⁻¹Y, then J̄ = ZΛ.
        for c in 0..self.m {
            solve_l_unchecked(model, &data.chol, self.y.column_mut(c).as_mut_slice());
        }
        gemm_nn(1.0, &self.y, &self.lambda, 0.0, &mut self.jbar);
        // Nᵀ = I − JᵀJ̄ᵀ.
        let n = self.n;
        for c in 0..n {
            for r in 0..n {
                let mut s = 0.0;
                for i in 0..self.m {
                    s += self.j[(i, r)] * self.jbar[(c, i)];
                }
                self.nt[(r, c)] = if r == c { 1.0 } else { 0.0 } - s;
            }
        }
        bias_gravity_sweep(model, data, v, self.b.as_mut_slice(), self.g.as_mut_slice());
        for (t, task) in self.tasks.iter().enumerate() {
            let jd = bias_acceleration_unchecked(model, data, v, task.point());
            for (i, &r) in task.selected_rows().iter().enumerate() {
                self.jdot_qdot[self.offsets[t] + i] = jd[r];
            }
        }
        // μ = J̄ᵀb − ΛJ̇q̇, p = J̄ᵀg.
        for i in 0..self.m {
            let (mut mu, mut p) = (0.0, 0.0);
            for k in 0..n {
                mu += self.jbar[(k, i)] * self.b[k];
                p += self.jbar[(k, i)] * self.g[k];
            }
            for c in 0..self.m {
                mu -= self.lambda[(i, c)] * self.jdot_qdot[c];
            }
            self.mu[i] = mu;
            self.p[i] = p;
        }
        Ok(())
    }

    /// `out = Nᵀγ` (after [`StackedOpSpace::compute`]).
    pub fn project_null_space(&self, gamma: &[f64], out: &mut [f64]) -> Result<()> {
        check_vector("gamma", gamma, self.n)?;
        if out.len() != self.n {
            return Err(Error::Dimension {
                argument: "out",
                expected: self.n.to_string(),
                actual: out.len().to_string(),
            });
        }
        for (r, o) in out.iter_mut().enumerate() {
            *o = (0..self.n).map(|c| self.nt[(r, c)] * gamma[c]).sum();
        }
        Ok(())
    }

    /// The stacked task dimension `m = Σ mᵢ`.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// The tasks, in stacking order.
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }

    /// The rows of task `i` in the stack.
    pub fn rows_of(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i]..self.offsets[i + 1]
    }

    /// The stacked `J` (m×n).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.j
    }

    /// `Λ` (m×m).
    pub fn lambda(&self) -> &DMatrix<f64> {
        &self.lambda
    }

    /// `Λ⁻¹ = J A⁻¹ Jᵀ` (m×m).
    pub fn lambda_inv(&self) -> &DMatrix<f64> {
        &self.lambda_inv
    }

    /// `J̄` (n×m).
    pub fn jbar(&self) -> &DMatrix<f64> {
        &self.jbar
    }

    /// `Nᵀ` (n×n).
    pub fn null_space_transpose(&self) -> &DMatrix<f64> {
        &self.nt
    }

    /// `b(q, q̇)`.
    pub fn bias(&self) -> &DVector<f64> {
        &self.b
    }

    /// `g(q)`.
    pub fn gravity(&self) -> &DVector<f64> {
        &self.g
    }

    /// `J̇q̇` (m).
    pub fn jdot_qdot(&self) -> &DVector<f64> {
        &self.jdot_qdot
    }

    /// `μ` (m).
    pub fn mu(&self) -> &DVector<f64> {
        &self.mu
    }

    /// `p` (m).
    pub fn p(&self) -> &DVector<f64> {
        &self.p
    }

    /// Rotation and position of point `i` (world).
    pub fn pose(&self, i: usize) -> (&Matrix3<f64>, &Vector3<f64>) {
        (&self.poses[i].0, &self.poses[i].1)
    }

    /// Reciprocal-condition estimate of `Λ⁻¹` (1 perfect, 0 singular).
    pub fn rcond_estimate(&self) -> f64 {
        self.rcond
    }
}

/// `lambda = Λ` of a stack of `tasks` from its `lambda_inv` under `reg`
/// ([`regularized_inverse`]), with `rcond` its estimate; a singular stack is an error
/// naming its frames (`singular(names, rcond)`), a damped one that is not positive
/// definite the error `damped` (`rcond` kept). Shared by [`StackedOpSpace`] and the
/// levels of the priority hierarchy.
#[allow(clippy::too_many_arguments)]
pub(crate) fn invert_stack(
    lambda_inv: &DMatrix<f64>,
    reg: Regularization,
    lambda: &mut DMatrix<f64>,
    scratch: &mut InverseScratch,
    rcond: &mut f64,
    model: &Model,
    tasks: &[Task],
    singular: impl FnOnce(&[&str], f64) -> String,
    damped: &str,
) -> Result<()> {
    match regularized_inverse(lambda_inv, reg, lambda, scratch) {
        Ok(r) => {
            *rcond = r;
            Ok(())
        }
        Err(InverseFailure::Singular(r)) => {
            *rcond = r;
            let names: Vec<&str> = tasks
                .iter()
                .map(|t| model.frames()[t.point().frame].name.as_str())
                .collect();
            Err(Error::Singular {
                what: singular(&names, r),
            })
        }
        Err(InverseFailure::DampedNotPositive) => Err(Error::Singular {
            what: damped.into(),
        }),
    }
}
