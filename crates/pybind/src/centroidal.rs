//! `opspace.Model`'s centroidal quantities at one state: the centre of mass, its
//! Jacobian and `J̇_c q̇`, the centroidal momentum matrix `A_g`, the momentum `h_g` and
//! `Ȧ_g q̇`. Each call reuses the model's workspace.

use numpy::{PyArray1, PyArray2};
use opspace::{self as ops};
use pyo3::prelude::*;

use crate::convert::{to_np1, to_np2, vec1};
use crate::errors::map_err;
use crate::model::PyModel;

#[pymethods]
impl PyModel {
    /// (3,) centre of mass of the moving bodies at `q`, world frame (links fixed to a
    /// fixed base left out, as Pinocchio's `centerOfMass`).
    fn center_of_mass<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            let c = ops::center_of_mass(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np1(py, c.as_slice()))
        })
    }

    /// (3, dof) Jacobian of the centre of mass, `ċ = J_c v`, world axes.
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            let j = ops::com_jacobian(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np2(py, j))
        })
    }

    /// (6, dof) centroidal momentum matrix A_g(q), `h_g = A_g v`: linear momentum rows
    /// first, then the angular momentum about the centre of mass, world axes
    /// (Pinocchio's `ccrba`).
    fn centroidal_momentum_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            let a =
                ops::centroidal_momentum_matrix(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np2(py, a))
        })
    }

    /// (6,) centroidal momentum `h_g = A_g(q) v = [p; L_c]`: linear momentum, angular
    /// momentum about the centre of mass, world axes.
    fn centroidal_momentum<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (
                vec1(q, "q", self.model.nq())?,
                vec1(v, "v", self.model.dof())?,
            );
            let ws = &mut *self.workspace();
            let h = ops::centroidal_momentum(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, h.as_slice()))
        })
    }

    /// (6,) `Ȧ_g v`: the rate of the centroidal momentum at q̈ = 0 without gravity, so
    /// that `ḣ_g = A_g q̈ + Ȧ_g v` (Pinocchio's `computeCentroidalMomentumTimeVariation`
    /// at zero acceleration).
    fn centroidal_momentum_bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (
                vec1(q, "q", self.model.nq())?,
                vec1(v, "v", self.model.dof())?,
            );
            let ws = &mut *self.workspace();
            let b = ops::centroidal_momentum_bias(&self.model, &mut ws.data, &q, &v)
                .map_err(map_err)?;
            Ok(to_np1(py, b.as_slice()))
        })
    }

    /// (3,) `J̇_c v` of the centre of mass, world axes: its acceleration at q̈ = 0
    /// without gravity (Rust `com_bias_acceleration`).
    fn com_jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (q, v) = (
                vec1(q, "q", self.model.nq())?,
                vec1(v, "v", self.model.dof())?,
            );
            let ws = &mut *self.workspace();
            let a =
                ops::com_bias_acceleration(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, a.as_slice()))
        })
    }
}
