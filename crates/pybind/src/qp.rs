//! `opspace.solve_qp`: the dense QP solver behind the controller's limits
//! (`opspace::qp::QpSolver`, Goldfarb–Idnani), for checking it and for users' own
//! small QPs.

use numpy::PyArray1;
use opspace::nalgebra::DMatrix;
use opspace::qp::{Constraints, QpFailure, QpSolver};
use pyo3::prelude::*;

use crate::convert::{mat2, to_np1, vec1};
use crate::errors::{dim_err, option_err};

/// The most variables `solve_qp` takes (its matrices are dense).
const MAX_VARIABLES: usize = 4096;

/// `(a, b)` as rows of `a x ≥ b` (or `=`) over `n` variables.
fn rows(x: Option<&Bound<'_, PyAny>>, name: &str, n: usize) -> PyResult<Constraints> {
    let Some(x) = x.filter(|x| !x.is_none()) else {
        return Ok(Constraints::with_capacity(0, n));
    };
    let (a, b): (Bound<'_, PyAny>, Bound<'_, PyAny>) = x.extract().map_err(|_| {
        option_err(format!(
            "{name} must be a pair (A, b) of an (m, {n}) array and an (m,) array"
        ))
    })?;
    let a = mat2(&a, name, n)?;
    let b = vec1(&b, name, a.nrows())?;
    if let Some((i, _)) = a.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(dim_err(format!(
            "argument '{name}': A has a non-finite entry at row {}",
            i / n.max(1)
        )));
    }
    // Each row scaled by its largest coefficient (the same constraint), so that rows of
    // any magnitude, 1e-300 or 1e300, meet the solver's relative tolerances.
    let mut c = Constraints::with_capacity(a.nrows(), n);
    for (r, &bound) in a.rows().into_iter().zip(&b) {
        let size = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let k = if size > 0.0 { 1.0 / size } else { 1.0 };
        if !(bound * k).is_finite() {
            return Err(dim_err(format!(
                "argument '{name}': a row's bound {bound:e} is out of scale with its coefficients"
            )));
        }
        c.push_with(bound * k, |o| {
            for (o, v) in o.iter_mut().zip(r.iter()) {
                *o = *v * k;
            }
        });
    }
    Ok(c)
}

/// Minimizes ½ xᵀHx + cᵀx subject to E x = e and C x ≥ d, with H symmetric positive
/// definite (its lower triangle is read): the dual active-set method of Goldfarb and
/// Idnani, as the controller's limits solve it. `equalities` and `inequalities` are
/// pairs `(E, e)`, `(C, d)` (or None). Returns `(x, active)`: the minimizer and the
/// indices of the inequality rows active at it. An infeasible problem raises
/// InfeasibleError naming the inequality row that cannot be met; an H that is not
/// positive definite, SingularError.
#[pyfunction]
#[pyo3(signature = (hessian, linear, inequalities=None, equalities=None))]
pub fn solve_qp<'py>(
    py: Python<'py>,
    hessian: &Bound<'py, PyAny>,
    linear: &Bound<'py, PyAny>,
    inequalities: Option<&Bound<'py, PyAny>>,
    equalities: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Vec<usize>)> {
    crate::errors::guard(|| {
        let np = py.import("numpy")?;
        let n = np
            .call_method1("shape", (linear,))?
            .extract::<Vec<usize>>()
            .ok()
            .filter(|s| s.len() == 1)
            .map(|s| s[0])
            .ok_or_else(|| dim_err("argument 'linear' must be 1-D".into()))?;
        if n == 0 || n > MAX_VARIABLES {
            return Err(dim_err(format!(
                "solve_qp takes 1 to {MAX_VARIABLES} variables, got {n}"
            )));
        }
        let c = vec1(linear, "linear", n)?;
        let h = mat2(hessian, "hessian", n)?;
        if h.nrows() != n {
            return Err(dim_err(format!(
                "argument 'hessian' must have shape ({n}, {n}), matching 'linear' of length {n}; got ({}, {n})",
                h.nrows()
            )));
        }
        if h.iter().any(|v| !v.is_finite()) {
            return Err(dim_err("argument 'hessian' has a non-finite entry".into()));
        }
        let h = DMatrix::from_fn(n, n, |r, col| h[(r, col)]);
        let ineq = rows(inequalities, "inequalities", n)?;
        let eq = rows(equalities, "equalities", n)?;
        let mut s = QpSolver::new(n, ineq.len());
        match s.solve(&h, &c, &eq, &ineq) {
            Ok(x) => {
                let x = to_np1(py, x);
                let mut active: Vec<usize> = s.active_inequalities().map(|(i, _)| i).collect();
                active.sort_unstable();
                Ok((x, active))
            }
            Err(f) => Err(match f {
                QpFailure::Infeasible(i) => crate::errors::InfeasibleError::new_err(format!(
                    "infeasible: inequality row {i} cannot be met together with the rows active with it"
                )),
                QpFailure::NotConvex => crate::errors::SingularError::new_err(
                    "singular: the hessian is not positive definite",
                ),
                QpFailure::DependentEquality(i) => crate::errors::InfeasibleError::new_err(
                    format!("infeasible: equality row {i} contradicts the ones before it"),
                ),
                QpFailure::Size | QpFailure::IterationLimit => {
                    crate::errors::Error::new_err(format!("the QP solver failed: {f:?}"))
                }
            }),
        }
    })
}
