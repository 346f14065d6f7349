//! `opspace.Model`'s kinematics and dynamics at one configuration: frame poses, the
//! Jacobian and `J̇q̇`, `A(q)` and its inverse or a solve through its tree-sparse factor,
//! RNEA and its parts, ABA, and the energies. Each call reuses the model's workspace.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use opspace::nalgebra::DMatrix;
use opspace::{self as ops};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;

use crate::convert::{point, to_np1, to_np2, vec1};
use crate::errors::map_err;
use crate::model::PyModel;

#[pymethods]
impl PyModel {
    /// (4, 4) homogeneous pose of `frame` in the world frame at `q` (a fixed base's root
    /// link frame; for a floating or planar base, the fixed `floating_base_origin` it
    /// moves from).
    fn frame_pose<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let id = self.model.frame_id(&frame).map_err(map_err)?;
            let ws = &mut *self.workspace();
            ops::forward_kinematics(&self.model, &mut ws.data, &q).map_err(map_err)?;
            let (r, p) =
                ops::frame_rotation_position(&self.model, &ws.data, id).map_err(map_err)?;
            let mut t = Array2::<f64>::eye(4);
            for i in 0..3 {
                for j in 0..3 {
                    t[(i, j)] = r[(i, j)];
                }
                t[(i, 3)] = p[i];
            }
            Ok(t.into_pyarray(py))
        })
    }

    /// (6, dof) Jacobian `[v; ω]` of the point at `offset` (frame axes) from `frame`;
    /// `reference`: "world_aligned" (the basic Jacobian J_O, default), "local", "world".
    #[pyo3(
        signature = (q, frame, offset=None, reference=opspace::ReferenceFrame::LocalWorldAligned),
        text_signature = "(self, q, frame, offset=None, reference='world_aligned')"
    )]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        offset: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::reference)] reference: opspace::ReferenceFrame,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let p = point(&self.model, &frame, offset)?;
            let rf = reference;
            let mut j = DMatrix::zeros(6, self.model.dof());
            let ws = &mut *self.workspace();
            ops::frame_jacobian(&self.model, &mut ws.data, &q, &p, rf, &mut j).map_err(map_err)?;
            Ok(to_np2(py, &j))
        })
    }

    /// (6,) `J̇ q̇` of the point, world axes: its classical acceleration at q̈ = 0.
    #[pyo3(signature = (q, v, frame, offset=None))]
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let p = point(&self.model, &frame, offset)?;
            let ws = &mut *self.workspace();
            let a = ops::frame_bias_acceleration(&self.model, &mut ws.data, &q, &v, &p)
                .map_err(map_err)?;
            Ok(to_np1(py, a.as_slice()))
        })
    }

    /// (dof, dof) joint-space kinetic energy matrix A(q) (CRBA).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            let a = ops::crba(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np2(py, a))
        })
    }

    /// Inverse dynamics τ = A q̈ + b + g (RNEA).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v, a) = (
                vec1(q, "q", self.model.nq())?,
                vec1(v, "v", n)?,
                vec1(a, "a", n)?,
            );
            let ws = &mut *self.workspace();
            let t = ops::rnea(&self.model, &mut ws.data, &q, &v, &a).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Gravity forces g(q): the joint torques (N·m, N on prismatic joints) that hold the
    /// robot against gravity at `q` (Rust `gravity_forces`; the gravity vector itself is
    /// `gravity_vector`).
    fn gravity_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            let t = ops::gravity_forces(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Deprecated: the gravity forces g(q), `gravity_forces(q)`.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::deprecated(
            py,
            c"Model.gravity(q) is deprecated: use Model.gravity_forces(q) (Model.gravity_vector is the gravity vector)",
        )?;
        self.gravity_forces(py, q)
    }

    /// b(q, q̇) + g(q).
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let ws = &mut *self.workspace();
            let t = ops::nonlinear_effects(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Coriolis and centrifugal forces b(q, q̇).
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let ws = &mut *self.workspace();
            let t = ops::bias_forces(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA).
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v, tau) = (
                vec1(q, "q", self.model.nq())?,
                vec1(v, "v", n)?,
                vec1(tau, "tau", n)?,
            );
            let ws = &mut *self.workspace();
            let t = ops::aba(&self.model, &mut ws.data, &q, &v, &tau).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// `A(q)⁻¹ x` through the tree-sparse factor of `A` (no inverse formed): `x` of shape
    /// (dof,) or (dof, k), the result the same shape.
    fn solve<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let q = vec1(q, "q", self.model.nq())?;
            let arr = crate::convert::float64(x, "x")?;
            let ndim: usize = arr.getattr("ndim")?.extract()?;
            let ws = &mut *self.workspace();
            ops::crba(&self.model, &mut ws.data, &q).map_err(map_err)?;
            ops::factorize(&self.model, &mut ws.data).map_err(map_err)?;
            if ndim == 1 {
                let mut b = vec1(&arr, "x", n)?;
                ops::solve_in_place(&self.model, &ws.data, &mut b).map_err(map_err)?;
                return Ok(to_np1(py, &b).into_any());
            }
            // (n, k): solved column by column, as the columns of a column-major matrix.
            let cols = crate::convert::mat2(&arr.getattr("T")?, "x.T", n)?;
            let k = cols.nrows();
            let mut m = DMatrix::from_row_slice(k, n, cols.as_slice().unwrap_or(&[])).transpose();
            ops::cholesky::solve_matrix_in_place(&self.model, &ws.data, &mut m).map_err(map_err)?;
            Ok(to_np2(py, &m).into_any())
        })
    }

    /// The explicit inverse `A(q)⁻¹` (dof, dof); prefer `solve` for products.
    fn mass_matrix_inverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            ops::crba(&self.model, &mut ws.data, &q).map_err(map_err)?;
            ops::factorize(&self.model, &mut ws.data).map_err(map_err)?;
            let inv = ops::cholesky::mass_matrix_inverse(&self.model, &ws.data).map_err(map_err)?;
            Ok(to_np2(py, &inv))
        })
    }

    /// Kinetic energy (J) at `(q, v)`, summed body by body (equal to `½ vᵀ A(q) v`).
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<f64> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let ws = &mut *self.workspace();
            ops::kinetic_energy(&self.model, &mut ws.data, &q, &v).map_err(map_err)
        })
    }

    /// Potential energy (J) in the model's gravity field, `−Σ mₖ gᵀ p_cₖ` (zero at the
    /// world origin), whose gradient is `gravity_forces(q)`.
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let ws = &mut *self.workspace();
            ops::potential_energy(&self.model, &mut ws.data, &q).map_err(map_err)
        })
    }
}
