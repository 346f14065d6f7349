//! Sparse factorization `A = Lᵀ L` of the joint-space kinetic energy matrix
//! (Featherstone 2008, §6.5, "LTL"), exploiting the branch-induced sparsity: `L` is
//! lower triangular and `Lₖᵢ ≠ 0` only when joint `i` supports joint `k`. It is a
//! Cholesky factorization taken from the leaves up, so tree robots (whose `A` has zero
//! blocks between branches) cost `O(n d²)` with `d` the depth, and it creates no fill-in.
//!
//! Everything that needs `A⁻¹` uses it through solves; `A⁻¹` itself is only formed by
//! [`mass_matrix_inverse`], on request.

pub(crate) mod x4;

use nalgebra::{DMatrix, DVector};

use crate::algorithms::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;

/// A pivot below this fraction of its own diagonal entry `Aₖₖ` is refused: the joint's
/// motion is then, to rounding, a combination of the motions below it (a structural
/// singularity, as a massless free-flyer's rotation about the axis of the joint it
/// carries), and `A⁻¹` would be noise.
pub const PIVOT_RTOL: f64 = 1e-12;

/// Factors `data.mass_matrix` (computed by [`crate::algorithms::crba::crba()`]) as `Lᵀ L`. Returns
/// [`Error::Singular`] naming the joint where a pivot is not positive, or below
/// [`PIVOT_RTOL`] of its diagonal entry. No dynamic memory allocation.
pub fn factorize(model: &Model, data: &mut Data) -> Result<()> {
    data.check(model)?;
    Data::check_dense(model)?;
    let n = model.dof();
    data.chol
        .as_mut_slice()
        .copy_from_slice(data.mass_matrix.as_slice());
    let h = data.chol.as_mut_slice();
    let supports = model.supports();
    // Column-major: entry (r, c) at r + c n.
    for k in (0..n).rev() {
        let d = h[k + k * n];
        let akk = data.mass_matrix[(k, k)];
        if d.is_nan() || d <= PIVOT_RTOL * akk || d.is_infinite() {
            data.chol_valid = false;
            return Err(Error::Singular {
                what: if d > 0.0 && d.is_finite() {
                    format!(
                        "the mass matrix is singular at joint '{}' (pivot {d:e}, {:.1e} of its diagonal {akk:e}): its motion is a combination of the joints it carries (a massless body?)",
                        model.velocity_name(k),
                        d / akk
                    )
                } else {
                    format!(
                        "the mass matrix is not positive definite at joint '{}' (pivot {d:e})",
                        model.velocity_name(k)
                    )
                },
            });
        }
        let lkk = d.sqrt();
        h[k + k * n] = lkk;
        let support = &supports[k];
        let ancestors = &support[..support.len() - 1];
        for &i in ancestors {
            h[k + i * n] /= lkk;
        }
        // Update the ancestors' block: H[i, j] −= L[k, i] L[k, j] for j ⪯ i ≺ k.
        for (ii, &i) in ancestors.iter().enumerate() {
            let lki = h[k + i * n];
            for &j in &ancestors[..=ii] {
                h[i + j * n] -= lki * h[k + j * n];
            }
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
    let n = model.dof();
    let l = l.as_slice();
    let supports = model.supports();
    for k in (0..n).rev() {
        let xk = x[k] / l[k + k * n];
        x[k] = xk;
        let support = &supports[k];
        for &i in &support[..support.len() - 1] {
            x[i] -= l[k + i * n] * xk;
        }
    }
}

/// `x ← L⁻¹ x` (solves `L y = x`), unchecked.
#[inline]
pub(crate) fn solve_l_unchecked(model: &Model, l: &DMatrix<f64>, x: &mut [f64]) {
    let n = model.dof();
    let l = l.as_slice();
    let supports = model.supports();
    for k in 0..n {
        let mut xk = x[k];
        let support = &supports[k];
        for &i in &support[..support.len() - 1] {
            xk -= l[k + i * n] * x[i];
        }
        x[k] = xk / l[k + k * n];
    }
}

/// `x ← A⁻¹ x` with the factor in `data` (after [`factorize`]).
/// No dynamic memory allocation.
pub fn solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<()> {
    data.check(model)?;
    check_factor(model, data, x.len(), "x")?;
    solve_lt_unchecked(model, &data.chol, x);
    solve_l_unchecked(model, &data.chol, x);
    Ok(())
}

/// `X ← A⁻¹ X` column by column (X has n rows). No dynamic memory allocation.
pub fn solve_matrix_in_place(model: &Model, data: &Data, x: &mut DMatrix<f64>) -> Result<()> {
    data.check(model)?;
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
    data.check(model)?;
    check_factor(model, data, x.len(), "x")?;
    solve_lt_unchecked(model, &data.chol, x);
    Ok(())
}

/// The factor `L` (lower triangular, `A = Lᵀ L`) as a new matrix.
pub fn factor_l(model: &Model, data: &Data) -> Result<DMatrix<f64>> {
    data.check(model)?;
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
    data.check(model)?;
    let mut x = DMatrix::identity(model.dof(), model.dof());
    solve_matrix_in_place(model, data, &mut x)?;
    Ok(x)
}

/// `A⁻¹ b` as a new vector (allocates).
pub fn solve(model: &Model, data: &Data, b: &DVector<f64>) -> Result<DVector<f64>> {
    data.check(model)?;
    let mut x = b.clone();
    solve_in_place(model, data, x.as_mut_slice())?;
    Ok(x)
}

/// A structural singularity of `A`: `Some(message)` when the mass matrix is singular
/// ([`PIVOT_RTOL`]) at each of three seeded random configurations — a joint whose motion
/// the others reproduce whatever the configuration (a massless free-flyer turning about
/// the axis of the joint it carries) — naming the joint; `None` for a model whose `A` is
/// regular at some configuration. Allocates a workspace (O(n²)); models of more than
/// 2,000 degrees of freedom are not checked (`None`). What `opspace inspect` lists among
/// the problems and the Python loader warns about.
pub fn structural_singularity(model: &Model) -> Option<String> {
    use rand::SeedableRng;
    if model.dof() == 0 || model.dof() > 2000 {
        return None;
    }
    let mut data = Data::new(model);
    let mut rng = rand::rngs::SmallRng::seed_from_u64(0x5eed);
    let mut last = None;
    for _ in 0..3 {
        let q = model.random_configuration(&mut rng);
        if crate::algorithms::crba::crba(model, &mut data, &q).is_err() {
            return None;
        }
        match factorize(model, &mut data) {
            Ok(()) => return None,
            Err(e) => last = Some(e.to_string()),
        }
    }
    last.map(|e| format!("the mass matrix is singular at every configuration tried: {e}"))
}
