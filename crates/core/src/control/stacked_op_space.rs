//! Several operational points as one task: the rows of each point's task stacked into
//! `J = [J₁; J₂; …]` of dimension `m = Σ mᵢ` (both hands of a humanoid: m = 12; hands and
//! feet: m = 24), with the operational-space quantities of the stack (paper §2; Khatib
//! 1987): `Λ = (J A⁻¹ Jᵀ)⁻¹` — which couples the points: pushing one hand moves the
//! other — `J̄ = A⁻¹JᵀΛ`, `Nᵀ = I − JᵀJ̄ᵀ`, `μ = J̄ᵀb − ΛJ̇q̇`, `p = J̄ᵀg`.
//!
//! `Λ⁻¹` is formed by one of two routes ([`LambdaRoute`]): through the tree-sparse factor
//! `A = LᵀL` as for one point (`Y = L⁻ᵀJᵀ`, `Λ⁻¹ = YᵀY`), or by extended force
//! propagators without forming `A` (see the `propagators` module: O(n + m·d + m²·d) for
//! depth d). m×m matrices of any size; everything is preallocated and no call after
//! [`StackedOpSpace::new`] allocates.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::op_space::{BlockView, SINGULAR_HINT};
use super::propagators::Propagators;
use super::regularization::{regularized_inverse, InverseFailure, InverseScratch, Regularization};
use super::task::Task;
use crate::algorithms::cholesky::{factorize, solve_l_unchecked, solve_lt_unchecked};
use crate::algorithms::crba::crba_from_inertias;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{bias_acceleration_unchecked, op_point_unchecked};
use crate::algorithms::kinematics::fk_inertias_unchecked;
use crate::algorithms::rnea::bias_gravity_sweep;
use crate::error::{check_vector, Error, Result};
use crate::math::dense::{cholesky_dyn, damp, gemm_nn, gemm_tn, pivot_range, sweep_inverse};
use crate::model::Model;

/// How [`StackedOpSpace::compute_lambda`] forms `Λ⁻¹ = J A⁻¹ Jᵀ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LambdaRoute {
    /// The cheaper of the two for this model and stack by the operation counts of
    /// [`StackedOpSpace::route_costs`] (fixed when the workspace is made).
    #[default]
    Auto,
    /// Through the tree-sparse factor of `A` (CRBA, `A = LᵀL`, `Y = L⁻ᵀJᵀ`, `Λ⁻¹ = YᵀY`):
    /// O(n·d² + m·n·d + m²·n). Also leaves `A` and its factor in `Data`.
    SparseFactor,
    /// By extended force propagators (EFPA, Wensing, Featherstone & Orin 2012): one inward
    /// sweep of articulated inertias, O(n + m·d + m²·d); `A` is not formed.
    Propagators,
}

/// The rows of a stack whose points hang from one branch of the fixed base (tasks on
/// different branches are dynamically decoupled: `Λ⁻¹` is zero between them), with the
/// workspace to invert that diagonal block of `Λ⁻¹` alone.
#[derive(Debug, Clone)]
struct Block {
    /// Stacked rows, increasing.
    rows: Vec<usize>,
    lam_inv: DMatrix<f64>,
    chol: DMatrix<f64>,
    work: DMatrix<f64>,
    lam: DMatrix<f64>,
}

/// The independent blocks of a stack: tasks grouped by the first body of their point's
/// support chain (the branch of the fixed base it hangs from; a point on the world is a
/// block of its own).
fn blocks(model: &Model, tasks: &[Task], offsets: &[usize]) -> Vec<Block> {
    let mut roots: Vec<Option<usize>> = Vec::new();
    let mut rows: Vec<Vec<usize>> = Vec::new();
    for (t, task) in tasks.iter().enumerate() {
        let root = model.frames()[task.point().frame]
            .body
            .map(|b| model.supports()[b][0]);
        let g = match roots.iter().position(|&r| r.is_some() && r == root) {
            Some(g) => g,
            None => {
                roots.push(root);
                rows.push(Vec::new());
                rows.len() - 1
            }
        };
        rows[g].extend(offsets[t]..offsets[t + 1]);
    }
    rows.into_iter()
        .map(|mut rows| {
            rows.sort_unstable();
            let k = rows.len();
            let z = || DMatrix::zeros(k, k);
            Block {
                rows,
                lam_inv: z(),
                chol: z(),
                work: z(),
                lam: z(),
            }
        })
        .collect()
}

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
    route: LambdaRoute,
    /// The route `Auto` takes (by `route_costs`).
    auto_route: LambdaRoute,
    costs: (f64, f64),
    propagators: Propagators,
    /// The independent diagonal blocks of `Λ⁻¹` (one when all points share a branch).
    blocks: Vec<Block>,
}

impl StackedOpSpace {
    /// A workspace for the stack of `tasks` (at least one) on `model`, with
    /// [`Regularization::default`].
    pub fn new(model: &Model, tasks: &[Task]) -> Result<Self> {
        Data::check_dense(model)?;
        if tasks.is_empty() || tasks.len() > MAX_TASKS {
            return Err(Error::Dimension {
                argument: "tasks",
                expected: format!("between 1 and {MAX_TASKS} tasks"),
                actual: tasks.len().to_string(),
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
        let propagators = Propagators::new(model, tasks, &offsets);
        let blocks = blocks(model, tasks, &offsets);
        let costs = (sparse_cost(model, m), propagators.cost(model));
        let auto_route = if costs.1 < costs.0 {
            LambdaRoute::Propagators
        } else {
            LambdaRoute::SparseFactor
        };
        Ok(Self {
            model_id: model.id,
            tasks: tasks.to_vec(),
            offsets,
            m,
            n,
            regularization: Regularization::default(),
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
            route: LambdaRoute::Auto,
            auto_route,
            costs,
            propagators,
            blocks,
        })
    }

    /// Chooses how [`StackedOpSpace::compute_lambda`] forms `Λ⁻¹`.
    pub fn with_route(mut self, route: LambdaRoute) -> Self {
        self.route = route;
        self
    }

    /// Changes the route in place (no allocation).
    pub fn set_route(&mut self, route: LambdaRoute) {
        self.route = route;
    }

    /// The route [`StackedOpSpace::compute_lambda`] takes: the one set, or for
    /// [`LambdaRoute::Auto`] the cheaper by [`StackedOpSpace::route_costs`].
    pub fn route(&self) -> LambdaRoute {
        match self.route {
            LambdaRoute::Auto => self.auto_route,
            r => r,
        }
    }

    /// The operation counts `Auto` compares, `(sparse factor, propagators)`, in
    /// multiply-adds (a body's 6×6 articulated-inertia update counted as 90, a CRBA
    /// body as 60 — their flop counts, rounded):
    ///
    /// - sparse factor: `60·n + Σₖ dₖ·(12 + dₖ) + 2·m·Σₖ dₖ + m²·n` (CRBA, the factor,
    ///   the m solves, the dense `YᵀY`), dₖ the depth of body k;
    /// - propagators: `90·a + Σₖ wₖ·(12 + wₖ/2)` (a: bodies whose subtree holds a point,
    ///   and their descendants; wₖ: task columns below body k).
    pub fn route_costs(&self) -> (f64, f64) {
        self.costs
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

    /// The current regularization.
    pub fn regularization(&self) -> Regularization {
        self.regularization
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

    /// Kinematics, the stacked `J`, the points' poses and `Λ` at `q`, by the
    /// [`StackedOpSpace::route`] (the sparse-factor route also leaves `A` and its factor
    /// in `data`). No allocation.
    pub fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        match self.route() {
            LambdaRoute::Propagators => self.lambda_by_propagators(model, data, q),
            _ => self.lambda_by_sparse_factor(model, data, q),
        }
    }

    fn lambda_by_propagators(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.check(model, data)?;
        model.check_q(q)?;
        fk_inertias_unchecked(model, data, q);
        self.stack_jacobians(model, data);
        self.propagators
            .lambda_inv(model, data, &self.tasks, &mut self.lambda_inv)?;
        self.invert(model)
    }

    /// Kinematics, `A`, its factor, the stacked `J` and `Λ` by the sparse factor.
    fn lambda_by_sparse_factor(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.check(model, data)?;
        model.check_q(q)?;
        fk_inertias_unchecked(model, data, q);
        crba_from_inertias(model, data);
        factorize(model, data)?;
        self.stack_jacobians(model, data);
        // Y = L⁻ᵀ Jᵀ column by column; Λ⁻¹ = Yᵀ Y.
        self.j.transpose_to(&mut self.y);
        for c in 0..self.m {
            solve_lt_unchecked(model, &data.chol, self.y.column_mut(c).as_mut_slice());
        }
        gemm_tn(1.0, &self.y, &self.y, 0.0, &mut self.lambda_inv);
        self.invert(model)
    }

    /// The stacked `J` and the points' poses from the kinematics in `data`: each task's
    /// rows written in place (`[v; ω]` at the point, world axes), zero off its chain.
    fn stack_jacobians(&mut self, model: &Model, data: &mut Data) {
        let m = self.m;
        // Only the entries of the support chains are written, the same ones every call:
        // the rest of `J` keeps the zeros it was made with.
        let j = self.j.as_mut_slice();
        for (t, task) in self.tasks.iter().enumerate() {
            let point = task.point();
            let (r, p) = op_point_unchecked(model, data, point);
            self.poses[t] = (r, p);
            let (off, rows) = (self.offsets[t], task.selected_rows());
            let Some(body) = model.frames()[point.frame].body else {
                continue;
            };
            for &k in &model.supports()[body] {
                let s = &data.s[k];
                let lin = s.linear_at(&p);
                let col = [lin.x, lin.y, lin.z, s.w.x, s.w.y, s.w.z];
                for (i, &row) in rows.iter().enumerate() {
                    j[k * m + off + i] = col[row];
                }
            }
        }
    }

    /// `Λ` from `Λ⁻¹` under the regularization. A stack spanning several branches of the
    /// fixed base is inverted block by block (Σ m_b³ instead of m³): its `Λ⁻¹` is block
    /// diagonal, so the factor of each block, taken in stacking order, has exactly the
    /// pivots of the whole one and the same reciprocal-condition estimate. Truncation
    /// compares eigenvalues across blocks and takes the whole matrix.
    fn invert(&mut self, model: &Model) -> Result<()> {
        let reg = self.regularization;
        if self.blocks.len() > 1
            && !matches!(
                reg,
                Regularization::Truncated { .. } | Regularization::Selective { .. }
            )
        {
            return self.invert_blocks(model, reg);
        }
        invert_stack(
            &self.lambda_inv,
            reg,
            &mut self.lambda,
            &mut self.scratch,
            &mut self.rcond,
            model,
            &self.tasks,
            singular_message,
            DAMPED_NOT_POSITIVE,
            0.0,
        )
    }

    fn invert_blocks(&mut self, model: &Model, reg: Regularization) -> Result<()> {
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        let mut definite = true;
        let m = self.m;
        let damped = matches!(reg, Regularization::Damped { .. });
        for b in &mut self.blocks {
            let (src, k) = (self.lambda_inv.as_slice(), b.rows.len());
            let dst = b.lam_inv.as_mut_slice();
            for (j, &rj) in b.rows.iter().enumerate() {
                let (d, s) = (&mut dst[j * k..j * k + k], &src[rj * m..rj * m + m]);
                for (x, &ri) in d.iter_mut().zip(&b.rows) {
                    *x = s[ri];
                }
            }
            if !definite {
                continue;
            }
            // Undamped, the sweep's pivots are the factor's and its result is Λ's block;
            // damped, the pivots come from the factor and the sweep inverts the damped
            // block below.
            let range = if damped {
                cholesky_dyn(&b.lam_inv, &mut b.chol).then(|| pivot_range(&b.chol))
            } else {
                sweep_inverse(&b.lam_inv, &mut b.lam)
            };
            match range {
                Some((l, h)) => {
                    lo = lo.min(l);
                    hi = hi.max(h);
                }
                None => definite = false,
            }
        }
        let rcond = if !definite {
            0.0
        } else if self.m == 0 {
            1.0
        } else {
            lo / hi
        };
        self.rcond = rcond;
        match reg {
            Regularization::Damped { delta } => {
                for b in &mut self.blocks {
                    damp(&b.lam_inv, delta, &mut b.work);
                    if sweep_inverse(&b.work, &mut b.lam).is_none() {
                        return Err(Error::Singular {
                            what: DAMPED_NOT_POSITIVE.into(),
                        });
                    }
                }
            }
            _ => {
                let rcond_min = match reg {
                    Regularization::None { rcond_min } => rcond_min,
                    _ => 0.0,
                };
                if !definite || rcond < rcond_min {
                    let names: Vec<&str> = self
                        .tasks
                        .iter()
                        .map(|t| model.frames()[t.point().frame].name.as_str())
                        .collect();
                    return Err(Error::Singular {
                        what: singular_message(&names, rcond),
                    });
                }
            }
        }
        let dst = self.lambda.as_mut_slice();
        dst.fill(0.0);
        for b in &self.blocks {
            let (src, k) = (b.lam.as_slice(), b.rows.len());
            for (j, &rj) in b.rows.iter().enumerate() {
                let (d, s) = (&mut dst[rj * m..rj * m + m], &src[j * k..j * k + k]);
                for (&x, &ri) in s.iter().zip(&b.rows) {
                    d[ri] = x;
                }
            }
        }
        Ok(())
    }

    /// Everything at `(q, q̇)`: `A`, `J`, `Λ`, `J̄`, `Nᵀ`, `b`, `g`, `J̇q̇`, `μ`, `p`, the
    /// points' poses. No allocation.
    pub fn compute(&mut self, model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
        check_vector("v", v, self.n)?;
        // J̄ needs the factor of A: the sparse route whatever the choice for Λ alone.
        self.lambda_by_sparse_factor(model, data, q)?;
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

    /// `Λ` (m×m), a view as [`OpSpace::lambda`](crate::control::OpSpace::lambda).
    pub fn lambda(&self) -> BlockView<'_> {
        self.lambda.view((0, 0), (self.m, self.m))
    }

    /// `Λ⁻¹ = J A⁻¹ Jᵀ` (m×m), a view as [`Self::lambda`].
    pub fn lambda_inv(&self) -> BlockView<'_> {
        self.lambda_inv.view((0, 0), (self.m, self.m))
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

    /// `g(q)` (n): the joint torques of gravity (N·m, N on prismatic joints), as
    /// [`gravity_forces`](crate::rnea::gravity_forces) gives them.
    pub fn gravity_forces(&self) -> &DVector<f64> {
        &self.g
    }

    /// `g(q)`: the old name of [`Self::gravity_forces`].
    #[deprecated(
        since = "0.1.0",
        note = "use `gravity_forces` (`gravity` names the gravity vector)"
    )]
    pub fn gravity(&self) -> &DVector<f64> {
        self.gravity_forces()
    }

    /// `J̇q̇` (m).
    pub fn jdot_qdot(&self) -> &[f64] {
        self.jdot_qdot.as_slice()
    }

    /// `μ = J̄ᵀ b − Λ J̇ q̇` (m).
    pub fn mu(&self) -> &[f64] {
        self.mu.as_slice()
    }

    /// `p = J̄ᵀ g` (m).
    pub fn p(&self) -> &[f64] {
        self.p.as_slice()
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

const DAMPED_NOT_POSITIVE: &str = "damped Λ⁻¹ is not positive definite";

fn singular_message(names: &[&str], rcond: f64) -> String {
    format!(
        "the stacked task at frames {names:?} is singular (Λ⁻¹ reciprocal condition ≈ {rcond:.1e}); {SINGULAR_HINT}"
    )
}

/// The operation count of the sparse-factor route ([`StackedOpSpace::route_costs`]).
fn sparse_cost(model: &Model, m: usize) -> f64 {
    let n = model.dof() as f64;
    let m = m as f64;
    let (mut sd, mut sd2) = (0.0, 0.0);
    for k in 0..model.dof() {
        let d = (model.depth[k] + 1) as f64;
        sd += d;
        sd2 += d * (12.0 + d);
    }
    60.0 * n + sd2 + 2.0 * m * sd + m * m * n
}

/// The most tasks a stack (or all the levels of a priority controller) may hold: 128,
/// a Λ of at most 768 × 768 — some thirty times a humanoid's hands-and-feet stack.
pub const MAX_TASKS: usize = 128;

/// `lambda = Λ` of a stack of `tasks` from its `lambda_inv` under `reg`
/// ([`regularized_inverse`]), with `rcond` its estimate; a singular stack is an error
/// naming its frames (`singular(names, rcond)`), a damped one that is not positive
/// definite the error `damped` (`rcond` kept), a truncation relative to `scale` when
/// larger than `lambda_inv`'s own. Shared by [`StackedOpSpace`] and the levels of the
/// priority hierarchy.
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
    scale: f64,
) -> Result<()> {
    match regularized_inverse(lambda_inv, reg, lambda, scratch, scale) {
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
