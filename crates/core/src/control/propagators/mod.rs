//! `Λ⁻¹ = J A⁻¹ Jᵀ` of a stack of operational points without forming `A`: the extended
//! force propagator algorithm (EFPA; P. M. Wensing, R. Featherstone, D. E. Orin, *A
//! reduced-order recursive algorithm for the computation of the operational-space inertia
//! matrix*, ICRA 2012), in the world frame of [`crate::math::spatial`].
//!
//! With zero velocity, gravity and joint torque, the articulated-body algorithm maps
//! forces `fₑ` applied at the operational points to body accelerations. Its inward pass
//! hands the parent of body `k` the bias `Pₖ pₖ`, with the force propagator
//! `Pₖ = 1 − Uₖ Dₖ⁻¹ Sₖᵀ` (`Uₖ = Iᴬₖ Sₖ`, `Dₖ = Sₖᵀ Uₖ` + armature); so the bias at `k`
//! is `−Σₑ Φₖₑ fₑ` over the points in `k`'s subtree, `Φₖₑ` the product of the propagators
//! from `e` up to `k`. Its outward pass gives `aₖ = Pₖᵀ a_parent + Sₖ Dₖ⁻¹ Sₖᵀ Σₑ Φₖₑ fₑ`.
//! Unrolled, the acceleration at point `l` is
//!
//! `Λ⁻¹ₗₑ = Σₖ (Sₖᵀ Φₖₗ)ᵀ Dₖ⁻¹ (Sₖᵀ Φₖₑ)` over the common ancestors `k` of `l` and `e`,
//!
//! a sum of rank-one terms `rₖᵀ rₖ / Dₖ` with the row `rₖ = Sₖᵀ [Φₖₑ …]` over the task
//! columns below `k`. One inward sweep builds everything: the articulated inertias of the
//! bodies whose subtree holds a point (and their descendants), then, per body, `rₖ`, the
//! update of `Λ⁻¹`'s block of the points below `k`, and the propagation `Φ ← Pₖ Φ`.
//!
//! The task columns are ordered by the body of their point, so that the points below any
//! body are one contiguous range of columns (subtrees are contiguous in body order): one
//! 6×m workspace holds every `Φ` in place. Each task row enters as the spatial force dual
//! to it — a unit force at the point (`(p × eᵢ, eᵢ)`) for a linear row, a unit moment for
//! an angular one — so `Λ⁻¹` comes out in the task's coordinates (`[v; ω]` at the point,
//! world axes). Cost: O(n) 6×6 updates for the articulated inertias, 12 flops per task
//! column per body on the points' support chains, and `w²/2` per body with `w` columns
//! below it — O(n + m·d + m²·d) against the sparse factor's O(n·d² + m·n·d + m²·n).

#[cfg(target_arch = "x86_64")]
mod avx2;

use nalgebra::{DMatrix, Vector3, Vector6};

use super::task::Task;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::op_point_unchecked;
use crate::error::{Error, Result};
use crate::model::{Model, NO_PARENT};

/// The precomputed layout and the workspace of the propagator sweep for one stack.
#[derive(Debug, Clone)]
pub(crate) struct Propagators {
    /// Stacked row of each column in body order.
    row_of: Vec<usize>,
    /// For each task in body order: (task index, first column).
    order: Vec<(usize, usize)>,
    /// Tasks (positions in `order`) whose point is on body `k`: `starts[k]..starts[k+1]`
    /// of `order` (body order makes them consecutive).
    starts: Vec<usize>,
    /// Columns of the points in body `k`'s subtree.
    ranges: Vec<(usize, usize)>,
    /// Bodies whose articulated inertia the sweep needs, in decreasing order.
    active: Vec<usize>,
    /// The column ranges of the roots' subtrees (non-empty): `Λ⁻¹` is zero outside their
    /// diagonal blocks, which are all the sweep writes.
    roots: Vec<(usize, usize)>,
    /// `Φ` for every column (6×m, spatial force `(n₀, f)` per column), row-major (row
    /// `i` is `phi[i·m..(i+1)·m]`): a body's work is then axpys along its column range.
    phi: Vec<f64>,
    /// `rₖ` (length m; the range of body `k` is used).
    r: Vec<f64>,
    /// `Λ⁻¹` in body order.
    lam_inv: DMatrix<f64>,
}

impl Propagators {
    pub(crate) fn new(model: &Model, tasks: &[Task], offsets: &[usize]) -> Self {
        let n = model.dof();
        let m = *offsets.last().unwrap_or(&0);
        let body_of = |t: &Task| model.frames()[t.point().frame].body;
        // Points on the world (no body) have zero Jacobian rows: they get columns (so
        // that Λ⁻¹ keeps its size) but no body, and are placed last.
        let mut idx: Vec<usize> = (0..tasks.len()).collect();
        idx.sort_by_key(|&t| body_of(&tasks[t]).unwrap_or(usize::MAX));
        let mut order = Vec::with_capacity(tasks.len());
        let mut row_of = Vec::with_capacity(m);
        for &t in &idx {
            order.push((t, row_of.len()));
            row_of.extend(offsets[t]..offsets[t + 1]);
        }
        // First position (in `order`) of the tasks on body k or later, for every k and n.
        let on_bodies = tasks.iter().filter(|t| body_of(t).is_some()).count();
        let mut starts = vec![on_bodies; n + 1];
        for (pos, &(t, _)) in order.iter().enumerate().rev() {
            if let Some(b) = body_of(&tasks[t]) {
                for s in starts.iter_mut().take(b + 1) {
                    *s = pos;
                }
            }
        }
        let col_at = |pos: usize| order.get(pos).map_or(m, |&(_, c)| c);
        let mut ranges = Vec::with_capacity(n);
        for k in 0..n {
            let end = model.subtree_end(k);
            ranges.push((col_at(starts[k]), col_at(starts[end + 1])));
        }
        // The articulated inertia of k is needed when k's subtree holds a point, and
        // then that of every body below it.
        let mut need = vec![false; n];
        for k in 0..n {
            let p = model.bodies[k].parent;
            need[k] = ranges[k].0 < ranges[k].1 || (p != NO_PARENT && need[p]);
        }
        let active = (0..n).rev().filter(|&k| need[k]).collect();
        let roots = (0..n)
            .filter(|&k| model.bodies[k].parent == NO_PARENT && ranges[k].0 < ranges[k].1)
            .map(|k| ranges[k])
            .collect();
        Self {
            row_of,
            order,
            starts,
            ranges,
            active,
            roots,
            phi: vec![0.0; 6 * m],
            r: vec![0.0; m],
            lam_inv: DMatrix::zeros(m, m),
        }
    }

    /// The operation count of this route ([`super::StackedOpSpace::route_costs`]).
    pub(crate) fn cost(&self, model: &Model) -> f64 {
        let mut c = 90.0 * self.active.len() as f64;
        for k in 0..model.dof() {
            let w = (self.ranges[k].1 - self.ranges[k].0) as f64;
            c += w * (12.0 + 0.5 * w);
        }
        c
    }

    /// `Λ⁻¹` of the stack into `out` (m×m, stacking order), from the kinematics and world
    /// inertias in `data` (`kinematics::fk_inertias_unchecked`). Uses `data.ia`,
    /// `data.uu`, `data.dd` as scratch. No allocation.
    pub(crate) fn lambda_inv(
        &mut self,
        model: &Model,
        data: &mut Data,
        tasks: &[Task],
        out: &mut DMatrix<f64>,
    ) -> Result<()> {
        // The articulated inertias, leaves first: Uₖ and Dₖ into data.uu, data.dd.
        let bad = articulated_sweep(model, data, &self.active);
        if let Some(k) = bad {
            return Err(Error::Singular {
                what: format!(
                    "articulated inertia about joint '{}' is {:e} (a massless subtree?)",
                    model.velocity_name(k),
                    data.dd[k]
                ),
            });
        }
        let m = self.r.len();
        let lam = self.lam_inv.as_mut_slice();
        for &(c0, c1) in &self.roots {
            for b in c0..c1 {
                lam[b * m + b..b * m + c1].fill(0.0);
            }
        }
        for &k in &self.active {
            let (c0, c1) = self.ranges[k];
            if c0 == c1 {
                continue;
            }
            // The columns of the points on body k itself enter here.
            for pos in self.starts[k]..self.starts[k + 1] {
                let (t, first) = self.order[pos];
                let task = &tasks[t];
                let (_, at) = op_point_unchecked(model, data, task.point());
                for (i, &row) in task.selected_rows().iter().enumerate() {
                    let f = unit_force(row, &at);
                    for (d, &x) in f.iter().enumerate() {
                        self.phi[d * m + first + i] = x;
                    }
                }
            }
            let s: [f64; 6] = data.s[k].to_vector6().into();
            let (u, inv_d): ([f64; 6], _) = (data.uu[k].into(), 1.0 / data.dd[k]);
            let lam = self.lam_inv.as_mut_slice();
            propagate_body(&mut self.phi, &mut self.r, lam, m, (c0, c1), &s, &u, inv_d);
        }
        // Mirror, and back to stacking order: the roots' blocks (the rest stays zero).
        let (src, dst) = (self.lam_inv.as_slice(), out.as_mut_slice());
        for &(c0, c1) in &self.roots {
            for b in c0..c1 {
                let rb = self.row_of[b];
                for (&x, &ra) in src[b * m + b..b * m + c1].iter().zip(&self.row_of[b..c1]) {
                    dst[rb * m + ra] = x;
                    dst[ra * m + rb] = x;
                }
            }
        }
        Ok(())
    }
}

/// One body's step over the task columns `c0..c1`: `rₖ = Sₖᵀ Φ` into `r`,
/// `Λ⁻¹ += rₖᵀ rₖ / Dₖ` (the block's lower triangle, by columns of `lam`, m×m),
/// `Φ ← Φ − Uₖ rₖ / Dₖ` (`phi` row-major, 6×m). The one dispatch point of this step:
/// vectorized along the columns when the CPU has AVX2 and FMA (any model: the work is
/// per column, not per joint type), the scalar loops otherwise.
#[inline]
#[allow(clippy::too_many_arguments)]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
fn propagate_body(
    phi: &mut [f64],
    r: &mut [f64],
    lam: &mut [f64],
    m: usize,
    cols: (usize, usize),
    s: &[f64; 6],
    u: &[f64; 6],
    inv_d: f64,
) {
    assert!(cols.0 <= cols.1 && cols.1 <= m && phi.len() >= 6 * m && r.len() >= m);
    assert!(lam.len() >= m * m);
    #[cfg(target_arch = "x86_64")]
    if crate::math::simd::available() {
        // SAFETY: `available` checked AVX2 and FMA; the bounds were checked above.
        unsafe { avx2::propagate_body(phi, r, lam, m, cols, s, u, inv_d) };
        return;
    }
    propagate_body_scalar(phi, r, lam, m, cols, s, u, inv_d);
}

/// The scalar twin of [`propagate_body`]'s vector kernel.
#[allow(clippy::too_many_arguments)]
fn propagate_body_scalar(
    phi: &mut [f64],
    r: &mut [f64],
    lam: &mut [f64],
    m: usize,
    (c0, c1): (usize, usize),
    s: &[f64; 6],
    u: &[f64; 6],
    inv_d: f64,
) {
    let r = &mut r[c0..c1];
    r.fill(0.0);
    for (i, &si) in s.iter().enumerate() {
        if si != 0.0 {
            for (x, &p) in r.iter_mut().zip(&phi[i * m + c0..i * m + c1]) {
                *x += si * p;
            }
        }
    }
    for (b, &rb) in (c0..c1).zip(r.iter()) {
        let rb = rb * inv_d;
        if rb != 0.0 {
            let col = &mut lam[b * m + b..b * m + c1];
            for (x, &ra) in col.iter_mut().zip(&r[b - c0..]) {
                *x += ra * rb;
            }
        }
    }
    for (i, &ui) in u.iter().enumerate() {
        let f = -ui * inv_d;
        if f != 0.0 {
            for (p, &x) in phi[i * m + c0..i * m + c1].iter_mut().zip(r.iter()) {
                *p += f * x;
            }
        }
    }
}

/// The articulated-inertia sweep over `active` (decreasing body order, closed under
/// taking children): `data.uu[k] = Iᴬₖ Sₖ`, `data.dd[k] = Sₖᵀ Iᴬₖ Sₖ` plus armature,
/// each body's `Iᴬ − U Uᵀ/D` added to its parent's. Returns the first body whose `D` is
/// not positive (kept in `data.dd`). The one dispatch point between the vector kernel
/// (when [`Model::vector_kernels`]) and the scalar code.
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
fn articulated_sweep(model: &Model, data: &mut Data, active: &[usize]) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        // SAFETY: `vector_kernels` checked AVX2 and FMA.
        return unsafe { avx2::articulated_sweep(model, data, active) }.err();
    }
    articulated_sweep_scalar(model, data, active)
}

/// The scalar twin of [`articulated_sweep`]'s vector kernel (`Uₖ`, `Dₖ` into `data.uu`,
/// `data.dd`).
fn articulated_sweep_scalar(model: &Model, data: &mut Data, active: &[usize]) -> Option<usize> {
    for &k in active {
        data.ia[k] = data.y[k].to_matrix6();
    }
    for &k in active {
        let s = data.s[k].to_vector6();
        // Uₖ = Iᴬₖ Sₖ (columns times entries), Dₖ = Sₖᵀ Uₖ + armature.
        let ia = data.ia[k];
        let mut u = Vector6::zeros();
        for (j, &sj) in s.iter().enumerate() {
            if sj != 0.0 {
                u += ia.column(j) * sj;
            }
        }
        let d = s.dot(&u) + model.bodies[k].armature;
        data.uu[k] = u;
        data.dd[k] = d;
        if d.is_nan() || d <= 0.0 {
            return Some(k);
        }
        let inv_d = 1.0 / d;
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            // Iᴬ_parent += Iᴬₖ − Uₖ Uₖᵀ / Dₖ, over the 36 numbers at once.
            let parent = data.ia[p].as_mut_slice();
            for (j, (pc, kc)) in parent
                .chunks_exact_mut(6)
                .zip(ia.as_slice().chunks_exact(6))
                .enumerate()
            {
                let f = inv_d * u[j];
                for i in 0..6 {
                    pc[i] += kc[i] - f * u[i];
                }
            }
        }
    }
    None
}

/// The spatial force `(n₀, f)` dual to task row `row` of `[v; ω]` at the world point `p`:
/// a unit force along axis `row` at `p` (`(p × eᵢ, eᵢ)`), or a unit moment (`(eᵢ, 0)`).
fn unit_force(row: usize, p: &Vector3<f64>) -> Vector6<f64> {
    let mut e = Vector3::zeros();
    e[row % 3] = 1.0;
    if row < 3 {
        let n0 = p.cross(&e);
        Vector6::new(n0.x, n0.y, n0.z, e.x, e.y, e.z)
    } else {
        Vector6::new(e.x, e.y, e.z, 0.0, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The propagator step's vector kernel against its scalar twin, on every range
    /// length from 0 to 13 (full groups of four and each masked tail) at every offset
    /// that fits, with the numbers outside the range checked untouched (bit for bit).
    #[cfg(target_arch = "x86_64")]
    #[test]
    #[allow(unsafe_code)]
    fn propagator_step_vector_kernel_is_the_scalar_code() {
        if !crate::math::simd::available() {
            eprintln!("no AVX2/FMA here (or OPSPACE_SIMD=0): nothing to compare");
            return;
        }
        use rand::Rng;
        let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(11);
        let mut next = || rng.random_range(-0.5..0.5);
        let m = 17;
        for w in 0..=13 {
            for c0 in 0..=m - w {
                let cols = (c0, c0 + w);
                let s: [f64; 6] = std::array::from_fn(|_| next());
                let u: [f64; 6] = std::array::from_fn(|_| next());
                let inv_d = 0.5 + next().abs();
                let phi: Vec<f64> = (0..6 * m).map(|_| next()).collect();
                let lam: Vec<f64> = (0..m * m).map(|_| next()).collect();
                let r: Vec<f64> = (0..m).map(|_| next()).collect();
                let (mut p1, mut l1, mut r1) = (phi.clone(), lam.clone(), r.clone());
                let (mut p2, mut l2, mut r2) = (phi.clone(), lam.clone(), r.clone());
                // SAFETY: `available` checked AVX2 and FMA; the sizes are the contract's.
                unsafe { avx2::propagate_body(&mut p1, &mut r1, &mut l1, m, cols, &s, &u, inv_d) };
                propagate_body_scalar(&mut p2, &mut r2, &mut l2, m, cols, &s, &u, inv_d);
                for (name, a, b) in [("phi", &p1, &p2), ("lam", &l1, &l2), ("r", &r1, &r2)] {
                    for (i, (x, y)) in a.iter().zip(b.iter()).enumerate() {
                        assert!(
                            (x - y).abs() <= 1e-14 * y.abs().max(1.0),
                            "{name}[{i}] w={w} c0={c0}: {x} vs {y}"
                        );
                    }
                }
                for i in (0..m).filter(|&c| c < cols.0 || c >= cols.1) {
                    assert_eq!(r1[i], r[i], "r[{i}] outside");
                    for row in 0..6 {
                        assert_eq!(p1[row * m + i], phi[row * m + i], "phi outside");
                    }
                    for j in 0..m {
                        assert_eq!(l1[i * m + j], lam[i * m + j], "lam column outside");
                    }
                }
            }
        }
    }

    /// The articulated-inertia sweep's vector kernel against its scalar twin, on every
    /// bundled robot it runs on, over all bodies. The recursion `Iᴬ − U Uᵀ/D` cancels,
    /// so fused multiply-adds move the last digits: agreement to 1e-11 relative (6e-13
    /// measured on the ten-joint chain).
    #[test]
    fn articulated_sweep_vector_kernel_is_the_scalar_code() {
        for (name, model) in crate::testing::vector_kernel_robots() {
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(5);
            let active: Vec<usize> = (0..model.dof()).rev().collect();
            for _ in 0..10 {
                let q = model.random_configuration(&mut rng);
                crate::algorithms::kinematics::fk_inertias_unchecked(&model, &mut d1, &q);
                crate::algorithms::kinematics::fk_inertias_unchecked(&model, &mut d2, &q);
                // A massless leaf (a sensor link) is refused by both, at the same body.
                let bad = articulated_sweep(&model, &mut d1, &active);
                assert_eq!(
                    bad,
                    articulated_sweep_scalar(&model, &mut d2, &active),
                    "{name}"
                );
                let checked = bad.map_or(0, |k| k + 1);
                for k in checked..model.dof() {
                    let scale = d2.dd[k].abs().max(1.0);
                    assert!((d1.dd[k] - d2.dd[k]).abs() <= 1e-11 * scale, "{name} D {k}");
                    let us = d2.uu[k].abs().max().max(1.0);
                    assert!(
                        (d1.uu[k] - d2.uu[k]).abs().max() <= 1e-11 * us,
                        "{name} U {k}: {} vs {}",
                        d1.uu[k].transpose(),
                        d2.uu[k].transpose()
                    );
                }
            }
        }
    }
}
