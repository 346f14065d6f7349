//! A dense, strictly convex quadratic program solver: the dual active-set method of
//! Goldfarb and Idnani (*A numerically stable dual method for solving strictly convex
//! quadratic programs*, Math. Programming 27, 1983), in the form of `quadprog` and
//! `eiquadprog` (the solver of TSID):
//!
//! ```text
//! minimize ½ xᵀ H x + cᵀ x   subject to   E x = e,   C x ≥ d
//! ```
//!
//! with `H` symmetric positive definite. The method starts from the unconstrained
//! minimum `−H⁻¹c` and adds the most violated inequality, one at a time, keeping every
//! iterate optimal for the constraints already active (dual feasible); it ends when no
//! constraint is violated (the optimum) or when a violated constraint cannot be added
//! without dropping an equality or an active row that would be violated again (the
//! problem is infeasible, and that constraint is reported). The factorization is the
//! `J = L⁻ᵀQ`, `R` pair of the paper, updated by Givens rotations when a constraint is
//! added or dropped.
//!
//! Givens rotations take `√(c² + s²)` rather than `hypot`: the rows a controller builds
//! (and `opspace.solve_qp`, which scales each row by its largest coefficient) stay far
//! from the 1e154 where squaring overflows. Rows with one nonzero coefficient (bounds on
//! one variable) are kept as such and cost O(1) in the search for a violated row.
//!
//! Everything is preallocated by [`QpSolver::new`]; [`QpSolver::solve`] allocates
//! nothing and is deterministic (the same problem gives the same answer, bit for bit).
//! There is no warm start: the small problems of a control step (tens of variables and
//! rows) are solved from scratch in a few additions, and a cold start cannot carry a
//! stale active set from one step to the next. (Trying the last solution's active rows
//! first, before the most violated one, was measured: 15 % faster on a step repeated at
//! the same state, 58 % slower on the benchmark's varied states, whose stale hints are
//! added and dropped again.)

use nalgebra::DMatrix;

use super::dense::{cholesky_dyn, dot};

/// Linear constraints `aᵢ·x ≥ bᵢ` (or `= bᵢ`), stored row-major in preallocated space.
#[derive(Debug, Clone)]
pub struct Constraints {
    n: usize,
    rows: Vec<f64>,
    bounds: Vec<f64>,
    /// `Σ|aᵢⱼ|` of each row (the scale of its tolerance).
    l1: Vec<f64>,
    /// The one nonzero coefficient's index of a row that has one (a bound on one
    /// variable), `usize::MAX` otherwise: such rows cost O(1) instead of O(n).
    unit: Vec<usize>,
    /// The range of a row's nonzero coefficients (its dot products run over it only: a
    /// friction row of a contact force has three).
    span: Vec<(usize, usize)>,
    len: usize,
}

impl Constraints {
    /// Room for `capacity` rows over `n` variables.
    pub fn with_capacity(capacity: usize, n: usize) -> Self {
        Self {
            n,
            rows: vec![0.0; capacity * n],
            bounds: vec![0.0; capacity],
            l1: vec![0.0; capacity],
            unit: vec![usize::MAX; capacity],
            span: vec![(0, 0); capacity],
            len: 0,
        }
    }

    /// Removes every row (keeps the space).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` when there is no row.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The number of rows there is room for.
    pub fn capacity(&self) -> usize {
        self.bounds.len()
    }

    /// Appends the row `a·x ≥ bound` (or `=`), `a` written by `fill` into a zeroed slice
    /// of length `n`; returns the row's index, or `None` when the space is full.
    pub fn push_with(&mut self, bound: f64, fill: impl FnOnce(&mut [f64])) -> Option<usize> {
        if self.len == self.bounds.len() {
            return None;
        }
        let i = self.len;
        let row = &mut self.rows[i * self.n..(i + 1) * self.n];
        row.fill(0.0);
        fill(row);
        self.l1[i] = l1(row);
        let lo = row.iter().position(|v| *v != 0.0).unwrap_or(0);
        let hi = row.iter().rposition(|v| *v != 0.0).map_or(lo, |k| k + 1);
        self.span[i] = (lo, hi);
        self.unit[i] = if hi == lo + 1 { lo } else { usize::MAX };
        self.bounds[i] = bound;
        self.len += 1;
        Some(i)
    }

    /// Appends the row `a·x ≥ bound` (or `=`); `None` when the space is full.
    ///
    /// # Panics
    /// When `a` is not of length `n`.
    pub fn push(&mut self, a: &[f64], bound: f64) -> Option<usize> {
        assert_eq!(
            a.len(),
            self.n,
            "a constraint row has one entry per variable"
        );
        self.push_with(bound, |row| row.copy_from_slice(a))
    }

    /// Row `i`'s coefficients.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.n..(i + 1) * self.n]
    }

    /// Row `i`'s bound.
    pub fn bound(&self, i: usize) -> f64 {
        self.bounds[i]
    }

    /// `a_i·x − b_i`: row `i`'s slack at `x` (negative: violated).
    #[inline]
    pub fn slack(&self, i: usize, x: &[f64]) -> f64 {
        self.dot(i, x) - self.bounds[i]
    }

    /// `a_i·y`.
    #[inline]
    fn dot(&self, i: usize, y: &[f64]) -> f64 {
        match self.unit[i] {
            usize::MAX => {
                let (lo, hi) = self.span[i];
                dot(&self.row(i)[lo..hi], &y[lo..hi])
            }
            k => self.rows[i * self.n + k] * y[k],
        }
    }
}

/// Why [`QpSolver::solve`] found no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpFailure {
    /// `H` is not positive definite (its Cholesky factorization failed).
    NotConvex,
    /// Equality row `0` contradicts the ones before it (it depends on them, and its
    /// bound is not theirs).
    DependentEquality(usize),
    /// No point satisfies every constraint: inequality row `0` cannot be satisfied
    /// together with the equalities and the inequalities active at that point.
    Infeasible(usize),
    /// The problem does not fit the solver's preallocated sizes (variables, rows).
    Size,
    /// The iteration bound (10 × the number of rows + 10) was reached (degenerate
    /// cycling; not observed in practice).
    IterationLimit,
}

/// The solver and its workspace, for problems of `n` variables.
#[derive(Debug, Clone)]
pub struct QpSolver {
    n: usize,
    l: DMatrix<f64>,
    j: DMatrix<f64>,
    r: DMatrix<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    active: Vec<Active>,
    in_active: Vec<bool>,
    q: usize,
    r_norm: f64,
    iterations: usize,
    objective: f64,
    failed: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Active {
    Equality(usize),
    Inequality(usize),
}

/// Relative size below which the part of a constraint's normal outside the span of the
/// active normals (in the metric of `H⁻¹`) counts as zero: the constraint is then
/// linearly dependent on the active ones.
const DEPENDENT: f64 = 1e-11;
/// Relative violation of a row that counts as satisfied.
const FEASIBLE: f64 = 1e-11;
/// Relative violation of a row implied by the active rows that counts as their rounding.
const IMPLIED: f64 = 1e-8;

impl QpSolver {
    /// A solver for `n` variables with room for `max_inequalities` inequality rows.
    pub fn new(n: usize, max_inequalities: usize) -> Self {
        Self {
            n,
            l: DMatrix::zeros(n, n),
            j: DMatrix::zeros(n, n),
            r: DMatrix::zeros(n, n),
            x: vec![0.0; n],
            u: vec![0.0; n],
            d: vec![0.0; n],
            z: vec![0.0; n],
            rv: vec![0.0; n],
            active: vec![Active::Equality(0); n],
            in_active: vec![false; max_inequalities],
            q: 0,
            r_norm: 1.0,
            iterations: 0,
            objective: 0.0,
            failed: false,
        }
    }

    /// The number of variables.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The last solution.
    pub fn solution(&self) -> &[f64] {
        &self.x
    }

    /// The objective `½ xᵀHx + cᵀx` at the last solution.
    pub fn objective(&self) -> f64 {
        self.objective
    }

    /// The number of constraints added or dropped by the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// After [`QpFailure::Infeasible`]`(p)`: the active inequality rows that row `p`'s
    /// normal depends on — `a_p = Σ r_k a_k` with `r_k ≤ 0` on these rows proves that no
    /// point meets `p` and them together (with the active equalities). Empty after a
    /// success.
    pub fn conflicting_inequalities(&self) -> impl Iterator<Item = usize> + '_ {
        let failed = self.failed;
        self.active[..self.q]
            .iter()
            .zip(&self.rv)
            .filter_map(move |(a, &r)| match *a {
                Active::Inequality(i) if failed && r.abs() > 1e-12 => Some(i),
                _ => None,
            })
    }

    /// The inequality rows active at the last solution, with their multipliers (≥ 0),
    /// in the order they were added.
    pub fn active_inequalities(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.active[..self.q]
            .iter()
            .zip(&self.u)
            .filter_map(|(a, &u)| match *a {
                Active::Inequality(i) => Some((i, u)),
                Active::Equality(_) => None,
            })
    }

    /// Minimizes `½ xᵀHx + cᵀx` subject to `E x = e` (`equalities`) and `C x ≥ d`
    /// (`inequalities`); returns the minimizer. `H` must be symmetric positive definite
    /// (only its lower triangle is read). Allocates nothing.
    pub fn solve(
        &mut self,
        h: &DMatrix<f64>,
        c: &[f64],
        equalities: &Constraints,
        inequalities: &Constraints,
    ) -> Result<&[f64], QpFailure> {
        let n = self.n;
        if h.nrows() != n
            || h.ncols() != n
            || c.len() != n
            || (equalities.n != n && !equalities.is_empty())
            || (inequalities.n != n && !inequalities.is_empty())
            || inequalities.len() > self.in_active.len()
        {
            return Err(QpFailure::Size);
        }
        self.iterations = 0;
        self.failed = false;
        self.q = 0;
        self.r_norm = 0.0;
        self.in_active.fill(false);
        // H = L Lᵀ, J = L⁻ᵀ, x = −H⁻¹c.
        // (`cholesky_dyn` reads the lower triangle; an overflow to inf is not definite.)
        if !cholesky_dyn(h, &mut self.l) || (0..n).any(|i| !self.l[(i, i)].is_finite()) {
            return Err(QpFailure::NotConvex);
        }
        // J = L⁻ᵀ, upper triangular, column by column: `Lᵀ J = I` by back substitution,
        // J[r, i] = (δᵣᵢ − Σₖ₌ᵣ₊₁..ᵢ L[k, r] J[k, i]) / L[r, r] — each sum the dot product
        // of a column of L and a column of J, both contiguous.
        {
            let l = self.l.as_slice();
            let j = self.j.as_mut_slice();
            j.fill(0.0);
            let inv = &mut self.d;
            for (r, x) in inv.iter_mut().enumerate() {
                *x = 1.0 / l[r + r * n];
            }
            for i in 0..n {
                let col = &mut j[i * n..(i + 1) * n];
                col[i] = inv[i];
                // A row of L with only its diagonal (a variable H couples to none before
                // it, as a contact force under a diagonal regularization) gives a column
                // of J with only its diagonal.
                if (0..i).all(|k| l[i + k * n] == 0.0) {
                    continue;
                }
                for r in (0..i).rev() {
                    let s = dot(&l[r * n + r + 1..r * n + i + 1], &col[r + 1..i + 1]);
                    col[r] = -s * inv[r];
                }
            }
        }
        self.r.fill(0.0);
        // x = −J Jᵀ c.
        {
            let j = self.j.as_slice();
            for i in 0..n {
                self.d[i] = dot(&j[i * n..(i + 1) * n], c);
            }
            self.x.fill(0.0);
            for k in 0..n {
                let dk = self.d[k];
                for (x, jk) in self.x.iter_mut().zip(&j[k * n..(k + 1) * n]) {
                    *x -= jk * dk;
                }
            }
        }
        // The equalities, each made active by a full step; one that depends on those
        // before it is skipped when it is consistent with them (a repeated row) and
        // refused when it contradicts them.
        for i in 0..equalities.len() {
            self.directions(equalities, i);
            let (dn, d2) = self.split_norms();
            if d2 <= DEPENDENT * dn {
                let xmax = self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let scale = equalities.bound(i).abs().max(equalities.l1[i] * xmax);
                if equalities.slack(i, &self.x).abs() <= IMPLIED * scale {
                    continue;
                }
                return Err(QpFailure::DependentEquality(i));
            }
            let t = -equalities.slack(i, &self.x) / equalities.dot(i, &self.z);
            for k in 0..n {
                self.x[k] += t * self.z[k];
            }
            for k in 0..self.q {
                self.u[k] -= t * self.rv[k];
            }
            if !self.add_constraint() {
                return Err(QpFailure::DependentEquality(i));
            }
            self.u[self.q - 1] = t;
            self.active[self.q - 1] = Active::Equality(i);
        }
        let limit = 10 * (inequalities.len() + equalities.len()) + 10;
        loop {
            // The most violated inequality, relative to its scale.
            let xmax = self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut worst: Option<(usize, f64)> = None;
            for i in 0..inequalities.len() {
                if self.in_active[i] {
                    continue;
                }
                let s = inequalities.slack(i, &self.x);
                let scale = inequalities.bound(i).abs().max(inequalities.l1[i] * xmax);
                if s < -FEASIBLE * scale && worst.is_none_or(|(_, w)| s < w) {
                    worst = Some((i, s));
                }
            }
            let Some((p, mut s)) = worst else {
                break;
            };
            let a_l1 = inequalities.l1[p];
            let mut u_plus = 0.0;
            loop {
                self.iterations += 1;
                if self.iterations > limit {
                    return Err(QpFailure::IterationLimit);
                }
                self.directions(inequalities, p);
                // Partial (dual) step: the largest before an active inequality's
                // multiplier reaches zero.
                let mut t1 = f64::INFINITY;
                let mut drop = None;
                for k in 0..self.q {
                    if let Active::Inequality(_) = self.active[k] {
                        if self.rv[k] > 0.0 {
                            let ratio = self.u[k] / self.rv[k];
                            if ratio < t1 {
                                t1 = ratio;
                                drop = Some(k);
                            }
                        }
                    }
                }
                // Full (primal) step: the one that satisfies row p.
                let (dn, d2) = self.split_norms();
                let t2 = if d2 > DEPENDENT * dn {
                    -s / inequalities.dot(p, &self.z)
                } else {
                    f64::INFINITY
                };
                let t = t1.min(t2);
                if !t.is_finite() {
                    // Row p depends on the active rows and no active row can be dropped:
                    // infeasible, unless p is violated only by the rounding of the rows
                    // it depends on (a row implied by others, met to their tolerance),
                    // which is then left out.
                    let scale = inequalities.bound(p).abs().max(a_l1 * xmax);
                    if s >= -IMPLIED * scale {
                        self.in_active[p] = true;
                        break;
                    }
                    self.failed = true;
                    return Err(QpFailure::Infeasible(p));
                }
                if t2.is_finite() {
                    for k in 0..n {
                        self.x[k] += t * self.z[k];
                    }
                }
                for k in 0..self.q {
                    self.u[k] -= t * self.rv[k];
                }
                u_plus += t;
                if t2.is_finite() && t == t2 {
                    if !self.add_constraint() {
                        return Err(QpFailure::Infeasible(p));
                    }
                    self.u[self.q - 1] = u_plus;
                    self.active[self.q - 1] = Active::Inequality(p);
                    self.in_active[p] = true;
                    break;
                }
                let k = drop.expect("a finite partial step drops a constraint");
                self.delete_constraint(k);
                s = inequalities.slack(p, &self.x);
            }
        }
        let mut hx = 0.0;
        for i in 0..n {
            let mut row = h[(i, i)] * self.x[i];
            for k in 0..i {
                row += h[(i, k)] * self.x[k];
            }
            for k in i + 1..n {
                row += h[(k, i)] * self.x[k];
            }
            hx += self.x[i] * row;
        }
        self.objective = 0.5 * hx + dot(c, &self.x);
        Ok(&self.x)
    }

    /// `d = Jᵀa`, the primal direction `z = J₂d₂` (the columns of `J` past the active
    /// set) and the dual one `r = R⁻¹d₁`.
    fn directions(&mut self, c: &Constraints, row: usize) {
        let (n, q) = (self.n, self.q);
        let j = self.j.as_slice();
        match c.unit[row] {
            usize::MAX => {
                let (lo, hi) = c.span[row];
                let a = &c.row(row)[lo..hi];
                for i in 0..n {
                    self.d[i] = dot(&j[i * n + lo..i * n + hi], a);
                }
            }
            k => {
                let coef = c.rows[row * n + k];
                for i in 0..n {
                    self.d[i] = j[k + i * n] * coef;
                }
            }
        }
        self.z.fill(0.0);
        for k in q..n {
            let dk = self.d[k];
            for (z, jk) in self.z.iter_mut().zip(&j[k * n..(k + 1) * n]) {
                *z += jk * dk;
            }
        }
        for i in (0..q).rev() {
            let mut s = self.d[i];
            for k in i + 1..q {
                s -= self.r[(i, k)] * self.rv[k];
            }
            self.rv[i] = s / self.r[(i, i)];
        }
    }

    /// `(‖d‖, ‖d₂‖)`.
    fn split_norms(&self) -> (f64, f64) {
        let all: f64 = self.d.iter().map(|v| v * v).sum();
        let out: f64 = self.d[self.q..].iter().map(|v| v * v).sum();
        (all.sqrt(), out.sqrt())
    }

    /// Appends `d` (from [`Self::directions`]) to `R`, rotating `d₂` onto its first
    /// entry (and `J` with it); `false` when the new normal is dependent.
    fn add_constraint(&mut self) -> bool {
        let (n, q) = (self.n, self.q);
        for jj in (q + 1..n).rev() {
            let (mut cc, mut ss) = (self.d[jj - 1], self.d[jj]);
            // Nothing to rotate onto entry jj − 1 (a normal orthogonal to column jj).
            if ss == 0.0 {
                continue;
            }
            let h = (cc * cc + ss * ss).sqrt();
            self.d[jj] = 0.0;
            ss /= h;
            cc /= h;
            if cc < 0.0 {
                cc = -cc;
                ss = -ss;
                self.d[jj - 1] = -h;
            } else {
                self.d[jj - 1] = h;
            }
            let xny = ss / (1.0 + cc);
            let (left, right) = self.j.as_mut_slice().split_at_mut(jj * n);
            rotate(&mut left[(jj - 1) * n..], &mut right[..n], cc, ss, xny);
        }
        for i in 0..=q {
            self.r[(i, q)] = self.d[i];
        }
        self.q += 1;
        let diag = self.d[q].abs();
        let size = self.d[..=q].iter().fold(self.r_norm, |m, v| m.max(v.abs()));
        if diag <= f64::EPSILON * size {
            self.q -= 1;
            return false;
        }
        self.r_norm = self.r_norm.max(diag);
        true
    }

    /// Drops active constraint `l` (its position in the active set) and restores `R` to
    /// upper-triangular form.
    fn delete_constraint(&mut self, l: usize) {
        let n = self.n;
        if let Active::Inequality(i) = self.active[l] {
            self.in_active[i] = false;
        }
        for i in l..self.q - 1 {
            self.active[i] = self.active[i + 1];
            self.u[i] = self.u[i + 1];
            for row in 0..n {
                self.r[(row, i)] = self.r[(row, i + 1)];
            }
        }
        self.u[self.q - 1] = 0.0;
        for row in 0..n {
            self.r[(row, self.q - 1)] = 0.0;
        }
        self.q -= 1;
        let q = self.q;
        for jj in l..q {
            let (mut cc, mut ss) = (self.r[(jj, jj)], self.r[(jj + 1, jj)]);
            let h = (cc * cc + ss * ss).sqrt();
            if h == 0.0 {
                continue;
            }
            cc /= h;
            ss /= h;
            self.r[(jj + 1, jj)] = 0.0;
            if cc < 0.0 {
                self.r[(jj, jj)] = -h;
                cc = -cc;
                ss = -ss;
            } else {
                self.r[(jj, jj)] = h;
            }
            let xny = ss / (1.0 + cc);
            for k in jj + 1..q {
                let t1 = self.r[(jj, k)];
                let t2 = self.r[(jj + 1, k)];
                self.r[(jj, k)] = t1 * cc + t2 * ss;
                self.r[(jj + 1, k)] = xny * (t1 + self.r[(jj, k)]) - t2;
            }
            let (left, right) = self.j.as_mut_slice().split_at_mut((jj + 1) * n);
            rotate(&mut left[jj * n..], &mut right[..n], cc, ss, xny);
        }
    }
}

/// The Givens rotation of two columns of `J` (`a`, `b`: the first `a.len()` entries):
/// `a ← c a + s b`, `b ← ν (a_old + a_new) − b` with `ν = s / (1 + c)`.
#[inline]
fn rotate(a: &mut [f64], b: &mut [f64], c: f64, s: f64, nu: f64) {
    let n = b.len();
    for (x, y) in a[..n].iter_mut().zip(b.iter_mut()) {
        let (t1, t2) = (*x, *y);
        let new = t1 * c + t2 * s;
        *x = new;
        *y = nu * (t1 + new) - t2;
    }
}

fn l1(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::XorShift;

    fn uniform(rng: &mut XorShift, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * rng.next_unit()
    }

    fn spd(n: usize, rng: &mut XorShift) -> DMatrix<f64> {
        let m = DMatrix::from_fn(n, n, |_, _| uniform(rng, -1.0, 1.0));
        &m * m.transpose() + DMatrix::identity(n, n) * 0.1
    }

    #[test]
    fn unconstrained_minimum() {
        let mut rng = XorShift(3);
        let h = spd(5, &mut rng);
        let c: Vec<f64> = (0..5).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
        let mut s = QpSolver::new(5, 4);
        let none = Constraints::with_capacity(0, 5);
        let x = s.solve(&h, &c, &none, &none).unwrap().to_vec();
        let g = &h * nalgebra::DVector::from_column_slice(&x)
            + nalgebra::DVector::from_column_slice(&c);
        assert!(g.amax() < 1e-12, "gradient {}", g.amax());
    }

    #[test]
    fn box_by_hand() {
        // min ½|x|² − (2, −3)·x, 0 ≤ x ≤ 1 → (1, 0); multipliers 1 and 3.
        let h = DMatrix::identity(2, 2);
        let mut ineq = Constraints::with_capacity(4, 2);
        ineq.push(&[1.0, 0.0], 0.0);
        ineq.push(&[0.0, 1.0], 0.0);
        ineq.push(&[-1.0, 0.0], -1.0);
        ineq.push(&[0.0, -1.0], -1.0);
        let mut s = QpSolver::new(2, 4);
        let x = s
            .solve(&h, &[-2.0, 3.0], &Constraints::with_capacity(0, 2), &ineq)
            .unwrap()
            .to_vec();
        assert!((x[0] - 1.0).abs() < 1e-15 && x[1].abs() < 1e-15, "{x:?}");
        let mut act: Vec<(usize, f64)> = s.active_inequalities().collect();
        act.sort_by_key(|a| a.0);
        assert_eq!(act.len(), 2);
        assert_eq!((act[0].0, act[1].0), (1, 2));
        assert!((act[0].1 - 3.0).abs() < 1e-14 && (act[1].1 - 1.0).abs() < 1e-14);
    }

    #[test]
    fn infeasible_is_reported() {
        let h = DMatrix::identity(2, 2);
        let mut ineq = Constraints::with_capacity(2, 2);
        ineq.push(&[1.0, 1.0], 1.0);
        ineq.push(&[-1.0, -1.0], 0.0); // x0 + x1 ≤ 0 and ≥ 1
        let mut s = QpSolver::new(2, 2);
        let r = s.solve(&h, &[0.0, 0.0], &Constraints::with_capacity(0, 2), &ineq);
        assert!(matches!(r, Err(QpFailure::Infeasible(_))), "{r:?}");
    }

    #[test]
    fn equalities_and_kkt_on_random_problems() {
        let mut rng = XorShift(11);
        for trial in 0..300 {
            let n = 3 + trial % 8;
            let h = spd(n, &mut rng);
            let c: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -3.0, 3.0)).collect();
            let xf: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
            let meq = trial % 3;
            let mut eq = Constraints::with_capacity(meq, n);
            for _ in 0..meq {
                let a: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
                eq.push(&a, dot(&a, &xf));
            }
            let m = 2 * n;
            let mut ineq = Constraints::with_capacity(m, n);
            for _ in 0..m {
                let a: Vec<f64> = (0..n).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
                ineq.push(&a, dot(&a, &xf) - uniform(&mut rng, 0.0, 0.5));
            }
            let mut s = QpSolver::new(n, m);
            let x = s.solve(&h, &c, &eq, &ineq).unwrap().to_vec();
            // Primal feasibility.
            for i in 0..meq {
                assert!(eq.slack(i, &x).abs() < 1e-10, "trial {trial} eq {i}");
            }
            for i in 0..m {
                assert!(ineq.slack(i, &x) > -1e-10, "trial {trial} row {i}");
            }
            // Stationarity with the active multipliers: Hx + c = Σ uᵢ aᵢ (+ equalities).
            let mut g = &h * nalgebra::DVector::from_column_slice(&x)
                + nalgebra::DVector::from_column_slice(&c);
            for (i, u) in s.active_inequalities() {
                assert!(u >= -1e-12, "trial {trial}: negative multiplier {u}");
                assert!(ineq.slack(i, &x).abs() < 1e-9, "active row not tight");
                for k in 0..n {
                    g[k] -= u * ineq.row(i)[k];
                }
            }
            for (a, &u) in s.active[..s.q].iter().zip(&s.u) {
                if let Active::Equality(i) = *a {
                    for k in 0..n {
                        g[k] -= u * eq.row(i)[k];
                    }
                }
            }
            assert!(g.amax() < 1e-9, "trial {trial}: KKT residual {}", g.amax());
        }
    }
}
