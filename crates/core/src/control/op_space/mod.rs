//! Operational-space quantities of a task (paper §2; Khatib 1987):
//!
//! * `Λ = (J A⁻¹ Jᵀ)⁻¹`, formed through the sparse factor `A = LᵀL`:
//!   `Y = L⁻ᵀ Jᵀ`, `Λ⁻¹ = Yᵀ Y` (no `A⁻¹` is ever formed);
//! * `J̄ = A⁻¹ Jᵀ Λ` (Eq. 13), the dynamically consistent generalized inverse;
//! * `Nᵀ = I − Jᵀ J̄ᵀ` (Eq. 11–12, with the text's `Jᵀ J^#` read as `Jᵀ J^#ᵀ`);
//! * `μ = J̄ᵀ b − Λ J̇ q̇` and `p = J̄ᵀ g`.
//!
//! Matrices are `m×m` (m ≤ 6 task rows) on the stack, `n×m` / `n×n` preallocated.

pub mod batch;
pub(crate) mod x4;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use super::regularization::Regularization;
use super::task::Task;
use crate::algorithms::cholesky::factorize;
use crate::algorithms::crba::crba_from_inertias;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{
    bias_acceleration_unchecked, jacobian_unchecked, op_point_unchecked, ReferenceFrame,
};
use crate::algorithms::kinematics::fk_inertias_unchecked;
use crate::algorithms::rnea::bias_gravity_sweep;
use crate::error::{check_vector, Error, Result};
use crate::math::dense::{cholesky, cholesky_inverse, sym_eigen, sym_eigenvalues};
use crate::model::Model;

/// Eigenvalues (largest first) and unit axes (matching columns) of a 3×3 inertia block.
/// Along axis `i` of the translational block of a pose task's `Λ`, `values[i]` is the mass
/// felt when the point is moved along it with the orientation held (`uᵀΛu`); the mass a
/// push meets there (`1/(uᵀΛ⁻¹u)`, orientation free) is the same only for a position
/// task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Principal values, largest first (kg for the translational block, kg·m² for the
    /// rotational one).
    pub values: Vector3<f64>,
    /// Principal axes in world coordinates, one per column: a rotation (right-handed,
    /// determinant +1).
    pub axes: Matrix3<f64>,
}

/// Which 3×3 block of a pose task's `Λ` an [`Ellipsoid`] describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InertiaBlock {
    /// Rows 0–2: the mass felt by the point (kg).
    Translational,
    /// Rows 3–5: the rotational inertia felt by the frame (kg·m²).
    Rotational,
}

/// A borrowed m×m matrix: what `lambda()` and `lambda_inv()` of both [`OpSpace`] (a
/// block of a stack 6×6 matrix) and [`crate::control::StackedOpSpace`] return, so that
/// code written for one task reads the stack the same way. No allocation.
pub type BlockView<'a> = nalgebra::DMatrixView<'a, f64, nalgebra::U1, nalgebra::Dyn>;

/// The leading m×m block of a 6×6 matrix as a [`BlockView`].
fn block(a: &Matrix6<f64>, m: usize) -> BlockView<'_> {
    use nalgebra::{Dyn, U1};
    BlockView::from_slice_with_strides_generic(a.as_slice(), Dyn(m), Dyn(m), U1, Dyn(6))
}

/// What a singular task's error suggests (an analysis that takes only the damped
/// regularization replaces it: `decomposition`).
pub(crate) const SINGULAR_HINT: &str = "use Regularization::Damped, Selective or Truncated";

/// The workspace and results of the operational-space quantities of one [`Task`].
/// Made once; every `compute*` call allocates nothing.
#[derive(Debug, Clone)]
pub struct OpSpace {
    /// The model this workspace was made for.
    model_id: u64,
    task: Task,
    m: usize,
    n: usize,
    regularization: Regularization,
    j6: DMatrix<f64>,
    j: DMatrix<f64>,
    jbar: DMatrix<f64>,
    chain: Vec<usize>,
    /// Columns of `J` (task rows, zero-padded to 6).
    jcols: Vec<Vector6<f64>>,
    /// Rows of `Y = L⁻ᵀ Jᵀ`, then of `Z = A⁻¹ Jᵀ` (n entries of 6, zero-padded).
    rows: Vec<Vector6<f64>>,
    /// Rows of `J̄`.
    jbar_rows: Vec<Vector6<f64>>,
    nt: DMatrix<f64>,
    lambda_inv: Matrix6<f64>,
    lambda: Matrix6<f64>,
    chol: Matrix6<f64>,
    rcond: f64,
    b: DVector<f64>,
    g: DVector<f64>,
    jdot_qdot: Vector6<f64>,
    mu: Vector6<f64>,
    p: Vector6<f64>,
    rot: Matrix3<f64>,
    pos: Vector3<f64>,
    xdot: Vector6<f64>,
}

impl OpSpace {
    /// A workspace for `task` on `model`, with [`Regularization::default`] (exact inverse,
    /// singular tasks refused).
    pub fn new(model: &Model, task: Task) -> Result<Self> {
        Data::check_dense(model)?;
        task.validate(model)?;
        let (m, n) = (task.dim(), model.dof());
        let chain = match model.frames()[task.point().frame].body {
            Some(b) => model.support(b).to_vec(),
            None => Vec::new(),
        };
        Ok(Self {
            model_id: model.id,
            task,
            m,
            n,
            regularization: Regularization::default(),
            j6: DMatrix::zeros(6, n),
            j: DMatrix::zeros(m, n),
            jbar: DMatrix::zeros(n, m),
            chain,
            jcols: vec![Vector6::zeros(); n],
            rows: vec![Vector6::zeros(); n],
            jbar_rows: vec![Vector6::zeros(); n],
            nt: DMatrix::identity(n, n),
            lambda_inv: Matrix6::zeros(),
            lambda: Matrix6::zeros(),
            chol: Matrix6::zeros(),
            rcond: 0.0,
            b: DVector::zeros(n),
            g: DVector::zeros(n),
            jdot_qdot: Vector6::zeros(),
            mu: Vector6::zeros(),
            p: Vector6::zeros(),
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
            xdot: Vector6::zeros(),
        })
    }

    /// `Ok` when `model` is the model this workspace was made for and `data` its
    /// workspace.
    pub(crate) fn check(&self, model: &Model, data: &Data) -> Result<()> {
        if model.id != self.model_id {
            return Err(Error::InvalidState {
                what: format!(
                    "this OpSpace was made for another model than '{}'",
                    model.name()
                ),
            });
        }
        self.regularization.check()?;
        data.check(model)
    }

    /// Sets how `Λ` is formed near singularities (a parameter out of range is an error
    /// of the next computation: [`Regularization::check`]).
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

    /// The regularization of `Λ`.
    pub fn regularization(&self) -> Regularization {
        self.regularization
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// Kinematics, `A`, its factor, `J` and `Λ` at `q` (no velocity terms, no `J̄`).
    /// No dynamic memory allocation.
    pub fn compute_lambda(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.check(model, data)?;
        model.check_q(q)?;
        fk_inertias_unchecked(model, data, q);
        self.lambda_from_kinematics(model, data)
    }

    /// `Λ` and `J̄` at `q`. No dynamic memory allocation.
    pub fn compute_lambda_jbar(&mut self, model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
        self.compute_lambda(model, data, q)?;
        self.jbar_from_lambda(model, data);
        Ok(())
    }

    /// Everything at `(q, q̇)`: `A`, `J`, `Λ`, `J̄`, `Nᵀ`, `b`, `g`, `J̇q̇`, `μ`, `p`, the
    /// point's pose and velocity. No dynamic memory allocation.
    pub fn compute(&mut self, model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<()> {
        self.compute_without_null_space(model, data, q, v)?;
        self.null_space_from_jbar();
        Ok(())
    }

    /// Like [`OpSpace::compute`] but without forming the n×n `Nᵀ` (use
    /// [`OpSpace::project_null_space`] to apply it in O(nm)). No dynamic memory allocation.
    pub fn compute_without_null_space(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<()> {
        self.compute_task_kinematics(model, data, q, v)?;
        self.lambda_from_jacobian(model, data)?;
        self.jbar_from_lambda(model, data);
        // μ = J̄ᵀ b − Λ J̇q̇, p = J̄ᵀ g, six task rows at a time.
        let (mut mu, mut p) = (Vector6::zeros(), Vector6::zeros());
        for k in 0..self.n {
            mu += self.jbar_rows[k] * self.b[k];
            p += self.jbar_rows[k] * self.g[k];
        }
        self.mu = mu - self.lambda * self.jdot_qdot;
        self.p = p;
        Ok(())
    }

    /// The task's kinematics without its inertia: `A(q)` and its factor, the pose, `J`,
    /// `ẋ = J q̇`, `J̇q̇`, `b` and `g` — what the controller's QP needs (`Λ`, `J̄`, `μ`,
    /// `p` and `Nᵀ` are left as they were). No allocation.
    pub fn compute_task_kinematics(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<()> {
        self.check(model, data)?;
        model.check_q(q)?;
        check_vector("v", v, self.n)?;
        fk_inertias_unchecked(model, data, q);
        self.jacobian_from_kinematics(model, data)?;
        bias_gravity_sweep(model, data, v, self.b.as_mut_slice(), self.g.as_mut_slice());
        let jd = bias_acceleration_unchecked(model, data, v, self.task.point());
        for (i, &r) in self.task.selected_rows().iter().enumerate() {
            self.jdot_qdot[i] = jd[r];
        }
        let mut xd = Vector6::zeros();
        for &k in &self.chain {
            xd += self.jcols[k] * v[k];
        }
        self.xdot = xd;
        Ok(())
    }

    /// `A(q)`, its factor, `J` (by columns and dense) and the pose.
    fn jacobian_from_kinematics(&mut self, model: &Model, data: &mut Data) -> Result<()> {
        crba_from_inertias(model, data);
        factorize(model, data)?;
        let (m, n) = (self.m, self.n);
        jacobian_unchecked(
            model,
            data,
            self.task.point(),
            ReferenceFrame::LocalWorldAligned,
            &mut self.j6,
        );
        let (rot, pos) = op_point_unchecked(model, data, self.task.point());
        self.rot = rot;
        self.pos = pos;
        let j6 = self.j6.as_slice();
        let rows_sel = self.task.selected_rows();
        for k in 0..n {
            let mut c = Vector6::zeros();
            for (i, &r) in rows_sel.iter().enumerate() {
                c[i] = j6[r + 6 * k];
            }
            self.jcols[k] = c;
        }
        for i in 0..m {
            for k in 0..n {
                self.j[(i, k)] = self.jcols[k][i];
            }
        }
        Ok(())
    }

    fn lambda_from_kinematics(&mut self, model: &Model, data: &mut Data) -> Result<()> {
        self.jacobian_from_kinematics(model, data)?;
        self.lambda_from_jacobian(model, data)
    }

    /// `Λ⁻¹` and `Λ` from the `J` and the factor of `A` that
    /// [`Self::jacobian_from_kinematics`] left.
    fn lambda_from_jacobian(&mut self, model: &Model, data: &Data) -> Result<()> {
        let n = self.n;
        self.rows.copy_from_slice(&self.jcols);
        // Y = L⁻ᵀ Jᵀ, all task columns at once (row k of Y is a 6-vector), on the
        // point's support chain only — Jᵀ and Y vanish elsewhere; Λ⁻¹ = Yᵀ Y.
        let l = data.chol.as_slice();
        let chain = &self.chain;
        for (pos, &k) in chain.iter().enumerate().rev() {
            let yk = self.rows[k] / l[k + k * n];
            self.rows[k] = yk;
            for &i in &chain[..pos] {
                self.rows[i] -= yk * l[k + i * n];
            }
        }
        let mut li = Matrix6::zeros();
        for &k in chain {
            let y = &self.rows[k];
            li.ger(1.0, y, y, 1.0);
        }
        self.lambda_inv = li;
        self.invert_lambda(model)
    }

    fn invert_lambda(&mut self, model: &Model) -> Result<()> {
        let m = self.m;
        match self.regularization {
            Regularization::None { rcond_min } => {
                match cholesky(&self.lambda_inv, m, &mut self.chol) {
                    Some(rc) if rc >= rcond_min => {
                        self.rcond = rc;
                        cholesky_inverse(&self.chol, m, &mut self.lambda);
                    }
                    other => {
                        self.rcond = other.unwrap_or(0.0);
                        return Err(self.singular(model));
                    }
                }
                self.check_condition(model, rcond_min)?;
            }
            Regularization::Damped { delta } => {
                let mut damped = self.lambda_inv;
                for i in 0..m {
                    damped[(i, i)] += delta * delta;
                }
                self.rcond = cholesky(&self.lambda_inv, m, &mut self.chol).unwrap_or(0.0);
                match cholesky(&damped, m, &mut self.chol) {
                    Some(_) => cholesky_inverse(&self.chol, m, &mut self.lambda),
                    None => {
                        return Err(Error::Singular {
                            what: format!(
                                "damped Λ⁻¹ + δ²I is not positive definite at the task's frame '{}' (δ = {delta:e} lost in Λ⁻¹'s rounding: a larger δ)",
                                model.frames()[self.task.point().frame].name
                            ),
                        })
                    }
                }
                // A δ so small that δ² is lost below Λ⁻¹'s rounding leaves the inverse
                // of a singular matrix: infinite entries, refused (never inf or NaN).
                if self.lambda.iter().any(|x| !x.is_finite()) {
                    return Err(Error::Singular {
                        what: format!(
                            "damped Λ⁻¹ + δ²I is singular to rounding at the task's frame '{}' (δ = {delta:e} too small)",
                            model.frames()[self.task.point().frame].name
                        ),
                    });
                }
            }
            reg @ (Regularization::Truncated { .. } | Regularization::Selective { .. }) => {
                let mut vals = [0.0; 6];
                let mut vecs = Matrix6::zeros();
                sym_eigen(&self.lambda_inv, m, &mut vals, &mut vecs);
                let smax = vals[0].max(0.0);
                self.rcond = if smax > 0.0 {
                    vals[m - 1].max(0.0) / smax
                } else {
                    0.0
                };
                self.lambda = Matrix6::zeros();
                for k in 0..m {
                    let w = reg.eigen_inverse(vals[k], smax);
                    if w != 0.0 {
                        for r in 0..m {
                            for c in 0..m {
                                self.lambda[(r, c)] += vecs[(r, k)] * vecs[(c, k)] * w;
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The exact reciprocal condition `1 / (‖Λ⁻¹‖₁ ‖Λ‖₁)` against `rcond_min`, after the
    /// inverse: the factor's pivot ratio can miss a Λ⁻¹ singular to rounding (its pivots
    /// 1e-8 apart where the eigenvalues are 1e-17 apart), whose inverse is then noise.
    fn check_condition(&mut self, model: &Model, rcond_min: f64) -> Result<()> {
        let m = self.m;
        let norm1 = |a: &Matrix6<f64>| {
            (0..m)
                .map(|c| (0..m).map(|r| a[(r, c)].abs()).sum::<f64>())
                .fold(0.0f64, f64::max)
        };
        let k = norm1(&self.lambda_inv) * norm1(&self.lambda);
        let rc = if k.is_finite() && k > 0.0 {
            1.0 / k
        } else {
            0.0
        };
        if rc < rcond_min {
            self.rcond = rc;
            return Err(self.singular(model));
        }
        Ok(())
    }

    fn singular(&self, model: &Model) -> Error {
        Error::Singular {
            what: format!(
                "the task at frame '{}' is singular (Λ⁻¹ reciprocal condition ≈ {:.1e}); {SINGULAR_HINT}",
                model.frames()[self.task.point().frame].name,
                self.rcond
            ),
        }
    }

    fn jbar_from_lambda(&mut self, model: &Model, data: &Data) {
        // Z = A⁻¹ Jᵀ = L⁻¹ Y (forward solve, six columns at once), then J̄ = Z Λ:
        // row k of J̄ is Λ z_k (Λ symmetric).
        let (m, n) = (self.m, self.n);
        let l = data.chol.as_slice();
        for k in 0..n {
            let mut zk = self.rows[k];
            for &i in &model.support(k)[..model.support(k).len() - 1] {
                zk -= self.rows[i] * l[k + i * n];
            }
            self.rows[k] = zk / l[k + k * n];
        }
        for k in 0..n {
            let r = self.lambda * self.rows[k];
            self.jbar_rows[k] = r;
            for c in 0..m {
                self.jbar[(k, c)] = r[c];
            }
        }
    }

    fn null_space_from_jbar(&mut self) {
        // Nᵀ = I − Jᵀ J̄ᵀ: Nᵀ[i, j] = δᵢⱼ − J_colᵢ · J̄_rowⱼ. Rows of joints off the
        // point's support chain are rows of the identity (J's columns vanish there),
        // set once at construction.
        let n = self.n;
        let nt = self.nt.as_mut_slice();
        for j in 0..n {
            let b = &self.jbar_rows[j];
            for &i in &self.chain {
                let d = if i == j { 1.0 } else { 0.0 };
                nt[i + n * j] = d - self.jcols[i].dot(b);
            }
        }
    }

    /// `out = Nᵀ γ = γ − Jᵀ (J̄ᵀ γ)`, in O(nm) without forming `Nᵀ` (after `J̄`).
    pub fn project_null_space(&self, gamma: &[f64], out: &mut [f64]) -> Result<()> {
        check_vector("gamma", gamma, self.n)?;
        if out.len() != self.n {
            return Err(Error::Dimension {
                argument: "out",
                expected: self.n.to_string(),
                actual: out.len().to_string(),
            });
        }
        let mut f = Vector6::zeros();
        for k in 0..self.n {
            f += self.jbar_rows[k] * gamma[k];
        }
        out.copy_from_slice(gamma);
        for &i in &self.chain {
            out[i] -= self.jcols[i].dot(&f);
        }
        Ok(())
    }

    /// Task dimension `m`.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// The task Jacobian `J` (m×n: the selected rows of `J_O`).
    pub fn jacobian(&self) -> &DMatrix<f64> {
        &self.j
    }

    /// Columns of the task Jacobian as 6-vectors (task rows first, zero-padded).
    pub fn jacobian_columns(&self) -> &[Vector6<f64>] {
        &self.jcols
    }

    /// The joints whose columns of `J` may be nonzero (the point's support chain).
    pub fn support_chain(&self) -> &[usize] {
        &self.chain
    }

    /// The full basic Jacobian `J_O` (6×n) at the operational point.
    pub fn full_jacobian(&self) -> &DMatrix<f64> {
        &self.j6
    }

    /// `Λ` (m×m), a view of the leading block of [`OpSpace::lambda6`] (no allocation;
    /// `.clone_owned()` makes a matrix of it).
    pub fn lambda(&self) -> BlockView<'_> {
        block(&self.lambda, self.m)
    }

    /// `Λ` as the leading m×m block of a stack 6×6 matrix (no allocation).
    pub fn lambda6(&self) -> &Matrix6<f64> {
        &self.lambda
    }

    /// `Λ⁻¹ = J A⁻¹ Jᵀ` (m×m), a view like [`OpSpace::lambda`].
    pub fn lambda_inv(&self) -> BlockView<'_> {
        block(&self.lambda_inv, self.m)
    }

    /// `Λ⁻¹` as the leading m×m block of a stack 6×6 matrix.
    pub fn lambda_inv6(&self) -> &Matrix6<f64> {
        &self.lambda_inv
    }

    /// `J̄ = A⁻¹ Jᵀ Λ` (n×m).
    pub fn jbar(&self) -> &DMatrix<f64> {
        &self.jbar
    }

    /// `Nᵀ = I − Jᵀ J̄ᵀ` (n×n), after [`OpSpace::compute`].
    pub fn null_space_transpose(&self) -> &DMatrix<f64> {
        &self.nt
    }

    /// `b(q, q̇)`, Coriolis and centrifugal joint forces (n).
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

    /// `μ = J̄ᵀ b − Λ J̇ q̇` (first m entries).
    pub fn mu(&self) -> &[f64] {
        &self.mu.as_slice()[..self.m]
    }

    /// `p = J̄ᵀ g` (first m entries).
    pub fn p(&self) -> &[f64] {
        &self.p.as_slice()[..self.m]
    }

    /// `J̇ q̇` on the task rows.
    pub fn jdot_qdot(&self) -> &[f64] {
        &self.jdot_qdot.as_slice()[..self.m]
    }

    /// Task velocity `ẋ = J q̇`.
    pub fn task_velocity(&self) -> &[f64] {
        &self.xdot.as_slice()[..self.m]
    }

    /// World rotation of the operational point's frame and the point's position: the
    /// old name of [`OpSpace::pose`]`(0)`.
    #[deprecated(since = "0.1.0", note = "use `pose(0)`, as on `StackedOpSpace`")]
    pub fn point_pose(&self) -> (&Matrix3<f64>, &Vector3<f64>) {
        self.pose(0)
    }

    /// World rotation of the frame of point `i` and the point's position, as
    /// [`StackedOpSpace::pose`](crate::control::StackedOpSpace::pose); one task has one
    /// point, `i = 0`.
    ///
    /// # Panics
    /// When `i ≠ 0`.
    pub fn pose(&self, i: usize) -> (&Matrix3<f64>, &Vector3<f64>) {
        assert_eq!(i, 0, "an OpSpace has one point (index 0)");
        (&self.rot, &self.pos)
    }

    /// The task, as a stack of one ([`StackedOpSpace::tasks`](crate::control::StackedOpSpace::tasks)).
    pub fn tasks(&self) -> &[Task] {
        std::slice::from_ref(&self.task)
    }

    /// The rows of task `i` (`0..m`; `i = 0`), as
    /// [`StackedOpSpace::rows_of`](crate::control::StackedOpSpace::rows_of).
    ///
    /// # Panics
    /// When `i ≠ 0`.
    pub fn rows_of(&self, i: usize) -> std::ops::Range<usize> {
        assert_eq!(i, 0, "an OpSpace has one task (index 0)");
        0..self.m
    }

    /// The cheap reciprocal-condition estimate of `Λ⁻¹` from its Cholesky pivots.
    pub fn rcond_estimate(&self) -> f64 {
        self.rcond
    }

    /// The 2-norm condition number `σ_max/σ_min` of `Λ⁻¹` (equal to that of `Λ`), from
    /// an eigen-decomposition; `inf` at a singularity.
    pub fn condition_number(&self) -> f64 {
        let mut vals = [0.0; 6];
        sym_eigenvalues(&self.lambda_inv, self.m, &mut vals);
        let smin = vals[self.m - 1];
        if smin <= 0.0 {
            f64::INFINITY
        } else {
            vals[0] / smin
        }
    }

    /// `uᵀ Λ u / uᵀu`: the effective mass of the paper's Figure 1 — the inertia felt
    /// when the point is **made to move along `u`** with the other task coordinates held
    /// (u in task coordinates, any nonzero length).
    pub fn effective_mass_moving_along(&self, u: &[f64]) -> Result<f64> {
        let u = scaled_direction(u, self.m)?;
        Ok(moving_mass(&self.lambda, &u[..self.m]))
    }

    /// `uᵀu / (uᵀ Λ⁻¹ u)`: the mass met by a **force applied along `u`**, the other task
    /// directions left free. Never larger than [`OpSpace::effective_mass_moving_along`].
    pub fn effective_mass_pushed_along(&self, u: &[f64]) -> Result<f64> {
        let u = scaled_direction(u, self.m)?;
        Ok(pushed_mass(&self.lambda_inv, &u[..self.m]))
    }

    /// Principal values and axes of the translational or rotational block of `Λ`; the
    /// task must hold those three rows.
    pub fn inertia_ellipsoid(&self, block: InertiaBlock) -> Result<Ellipsoid> {
        let off = if block == InertiaBlock::Rotational {
            if !self.task.has_orientation() {
                return Err(Error::Dimension {
                    argument: "task",
                    expected: "angular rows 3, 4, 5".into(),
                    actual: format!("{:?}", self.task.selected_rows()),
                });
            }
            self.m - 3
        } else {
            if !self.task.has_position() {
                return Err(Error::Dimension {
                    argument: "task",
                    expected: "linear rows 0, 1, 2".into(),
                    actual: format!("{:?}", self.task.selected_rows()),
                });
            }
            0
        };
        let mut block = Matrix6::zeros();
        for r in 0..3 {
            for c in 0..3 {
                block[(r, c)] = self.lambda[(off + r, off + c)];
            }
        }
        let mut vals = [0.0; 6];
        let mut vecs = Matrix6::zeros();
        sym_eigen(&block, 3, &mut vals, &mut vecs);
        let mut axes: Matrix3<f64> = vecs.fixed_view::<3, 3>(0, 0).into_owned();
        // A rotation (det +1), so that the axes convert to an orientation.
        if axes.determinant() < 0.0 {
            axes.column_mut(2).neg_mut();
        }
        Ok(Ellipsoid {
            values: Vector3::new(vals[0], vals[1], vals[2]),
            axes,
        })
    }
}

/// `u` checked (m finite numbers, not all zero) and divided by its largest magnitude:
/// the effective masses do not depend on `u`'s length, and `uᵀu` of a direction of
/// 1e-160 would underflow (its squares are below the smallest normal number).
pub(crate) fn scaled_direction(u: &[f64], m: usize) -> Result<[f64; 6]> {
    check_vector("direction", u, m)?;
    let big = u.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    if big == 0.0 {
        return Err(Error::Dimension {
            argument: "direction",
            expected: "a nonzero direction".into(),
            actual: "zero".into(),
        });
    }
    let mut d = [0.0; 6];
    for (d, x) in d.iter_mut().zip(u) {
        *d = x / big;
    }
    Ok(d)
}

/// `uᵀ Λ u / uᵀu` of a scaled direction `u` (m entries, [`scaled_direction`]).
pub(crate) fn moving_mass(lambda: &Matrix6<f64>, u: &[f64]) -> f64 {
    quad(lambda, u, u.len()) / u.iter().map(|x| x * x).sum::<f64>()
}

/// `uᵀu / (uᵀ Λ⁻¹ u)` of a scaled direction `u` (m entries, [`scaled_direction`]).
pub(crate) fn pushed_mass(lambda_inv: &Matrix6<f64>, u: &[f64]) -> f64 {
    u.iter().map(|x| x * x).sum::<f64>() / quad(lambda_inv, u, u.len())
}

fn quad(a: &Matrix6<f64>, u: &[f64], m: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..m {
        for j in 0..m {
            s += u[i] * a[(i, j)] * u[j];
        }
    }
    s
}
