//! Sparse factorization `A = Lᵀ L` of the joint-space kinetic energy matrix
//! (Featherstone 2008, §6.5, "LTL"), exploiting the branch-induced sparsity: `L` is
//! lower triangular and `Lₖᵢ ≠ 0` only when joint `i` supports joint `k`. It is a
//! Cholesky factorization taken from the leaves up, so tree robots (whose `A` has zero
//! blocks between branches) cost `O(n d²)` with `d` the depth, and it creates no fill-in.
//!
//! Everything that needs `A⁻¹` uses it through solves; `A⁻¹` itself is only formed by
//! [`mass_matrix_inverse`], on request.

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::{Model, NO_PARENT};

/// Factors `data.mass_matrix` (computed by [`crate::crba`]) as `Lᵀ L`. Returns
/// [`Error::Singular`] naming the joint where a pivot is not positive.
/// No dynamic memory allocation.
pub fn factorize(model: &Model, data: &mut Data) -> Result<()> {
    let n = model.dof();
    data.chol.copy_from(&data.mass_matrix);
    let h = &mut data.chol;
    for k in (0..n).rev() {
        let d = h[(k, k)];
        if !(d > 0.0) || !d.is_finite() {
            data.chol_valid = false;
            return Err(Error::Singular {
                what: format!(
                    "the mass matrix is not positive definite at joint '{}' (pivot {d:e})",
                    model.joints[k].name
                ),
            });
        }
        let lkk = d.sqrt();
        h[(k, k)] = lkk;
        let mut i = model.bodies[k].parent;
        while i != NO_PARENT {
            h[(k, i)] /= lkk;
            i = model.bodies[i].parent;
        }
        let mut i = model.bodies[k].parent;
        while i != NO_PARENT {
            let lki = h[(k, i)];
            let mut j = i;
            while j != NO_PARENT {
                h[(i, j)] -= lki * h[(k, j)];
                j = model.bodies[j].parent;
            }
            i = model.bodies[i].parent;
        }
    }
    data.chol_valid = true;
    Ok(())
}

fn check_factor(model: &Model, data: &Data, len: usize, argument: &'static str) -> Result<()> {
    if !data.chol_valid {
        return Err(Error::Singular {
            what: "the mass matrix has not been factorized (call crba then factorize)".into(),
        });
    }
    if len != model.dof() {
        return Err(Error::Dimension {
            argument,
            expected: model.dof().to_string(),
            actual: len.to_string(),
        });
    }
    Ok(())
}

/// `x ← L⁻ᵀ x` (solves `Lᵀ y = x`), unchecked.
#[inline]
pub(crate) fn solve_lt_unchecked(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    for k in (0..model.dof()).rev() {
        let xk = x[k] / l[(k, k)];
        x[k] = xk;
        let mut i = model.bodies[k].parent;
        while i != NO_PARENT {
            x[i] -= l[(k, i)] * xk;
            i = model.bodies[i].parent;
        }
    }
}

/// `x ← L⁻¹ x` (solves `L y = x`), unchecked.
#[inline]
pub(crate) fn solve_l_unchecked(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    for k in 0..model.dof() {
        let mut xk = x[k];
        let mut i = model.bodies[k].parent;
        while i != NO_PARENT {
            xk -= l[(k, i)] * x[i];
            i = model.bodies[i].parent;
        }
        x[k] = xk / l[(k, k)];
    }
}

/// `x ← A⁻¹ x` with the factor in `data` (after [`factorize`]).
/// No dynamic memory allocation.
pub fn solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<()> {
    check_factor(model, data, x.len(), "x")?;
    solve_lt_unchecked(model, &data.chol, x);
    solve_l_unchecked(model, &data.chol, x);
    Ok(())
}

/// `X ← A⁻¹ X` column by column (X has n rows). No dynamic memory allocation.
pub fn solve_matrix_in_place(model: &Model, data: &Data, x: &mut DMatrix<f64>) -> Result<()> {
    check_factor(model, data, x.nrows(), "X")?;
    for mut col in x.column_iter_mut() {
        let s = col.as_mut_slice();
        solve_lt_unchecked(model, &data.chol, s);
        solve_l_unchecked(model, &data.chol, s);
    }
    Ok(())
}

/// `x ← L⁻ᵀ x`, the half-solve used to form `J A⁻¹ Jᵀ = Yᵀ Y` with `Y = L⁻ᵀ Jᵀ`.
pub fn half_solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<()> {
    check_factor(model, data, x.len(), "x")?;
    solve_lt_unchecked(model, &data.chol, x);
    Ok(())
}

/// The factor `L` (lower triangular, `A = Lᵀ L`) as a new matrix.
pub fn factor_l(model: &Model, data: &Data) -> Result<DMatrix<f64>> {
    check_factor(model, data, model.dof(), "L")?;
    let n = model.dof();
    Ok(DMatrix::from_fn(n, n, |i, j| {
        if j <= i && model.is_ancestor(j, i) {
            data.chol[(i, j)]
        } else {
            0.0
        }
    }))
}

/// The explicit inverse `A⁻¹` (allocates; prefer [`solve_in_place`]).
pub fn mass_matrix_inverse(model: &Model, data: &Data) -> Result<DMatrix<f64>> {
    let mut x = DMatrix::identity(model.dof(), model.dof());
    solve_matrix_in_place(model, data, &mut x)?;
    Ok(x)
}

/// `A⁻¹ b` as a new vector (allocates).
pub fn solve(model: &Model, data: &Data, b: &DVector<f64>) -> Result<DVector<f64>> {
    let mut x = b.clone();
    solve_in_place(model, data, x.as_mut_slice())?;
    Ok(x)
}
