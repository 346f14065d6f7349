//! Python bindings of opspace: conversions and error mapping only; the mathematics is
//! in `opspace-core`. Built by maturin into `opspace._native`.
//!
//! Arrays: inputs are 1-D/2-D float arrays or sequences (converted to contiguous
//! float64 once); outputs are new NumPy float64 arrays in C order (copies — nalgebra is
//! column-major, NumPy row-major).
#![allow(unsafe_code)] // pyo3's generated glue

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2};
use opspace_core::control::{
    Controller, Gains, MacroMini as CoreMacroMini, MacroMiniAnalysis, NullSpaceObjective, OpSpace,
    Projector, Regularization, Split, Target, Task,
};
use opspace_core::nalgebra::{DMatrix, Matrix3, Vector3, Vector6};
use opspace_core::{self as core, Data, MimicPolicy, ModelBuilder, OpPoint, ReferenceFrame};
use pyo3::exceptions::{PyException, PyLookupError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use rayon::prelude::*;

pyo3::create_exception!(
    opspace,
    Error,
    PyException,
    "Base class of every opspace error."
);
pyo3::create_exception!(
    opspace,
    UrdfError,
    Error,
    "A URDF or model description problem; the message names the element."
);
pyo3::create_exception!(
    opspace,
    SingularError,
    Error,
    "A singular mass matrix or operational-space task."
);

static DIMENSION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static UNKNOWN_NAME_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn derived(
    py: Python<'_>,
    name: &str,
    doc: &str,
    extra: Bound<'_, PyType>,
) -> PyResult<Py<PyType>> {
    let builtins = py.import("builtins")?;
    let dict = PyDict::new(py);
    dict.set_item("__doc__", doc)?;
    dict.set_item("__module__", "opspace")?;
    let bases = PyTuple::new(py, [py.get_type::<Error>().into_any(), extra.into_any()])?;
    let t = builtins.getattr("type")?.call1((name, bases, dict))?;
    Ok(t.cast_into::<PyType>()?.unbind())
}

fn raise(py: Python<'_>, cell: &PyOnceLock<Py<PyType>>, msg: String) -> PyErr {
    match cell.get(py) {
        Some(t) => PyErr::from_type(t.bind(py).clone(), msg),
        None => PyValueError::new_err(msg),
    }
}

fn map_err(e: core::Error) -> PyErr {
    Python::attach(|py| {
        let msg = e.to_string();
        match e {
            core::Error::Dimension { .. } | core::Error::NonFinite { .. } => {
                raise(py, &DIMENSION_ERROR, msg)
            }
            core::Error::UnknownName { .. } => raise(py, &UNKNOWN_NAME_ERROR, msg),
            core::Error::Singular { .. } => SingularError::new_err(msg),
            _ => UrdfError::new_err(msg),
        }
    })
}

fn dim_err(msg: String) -> PyErr {
    Python::attach(|py| raise(py, &DIMENSION_ERROR, msg))
}

/// A 1-D float64 vector from any array-like of numbers, length-checked.
fn vec1(x: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = if let Ok(a) = x.cast::<PyArray1<f64>>() {
        let r = a.readonly();
        match r.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => r.as_array().to_vec(),
        }
    } else {
        let np = x.py().import("numpy")?;
        let arr = np.call_method1("ascontiguousarray", (x, "float64"))?;
        let arr = arr.cast_into::<PyArray1<f64>>().map_err(|_| {
            let shape: String = np
                .call_method1("shape", (x,))
                .map(|s| s.to_string())
                .unwrap_or_default();
            dim_err(format!(
                "argument '{name}' must be 1-D of length {n}, got shape {shape}"
            ))
        })?;
        arr.readonly().as_array().to_vec()
    };
    if v.len() != n {
        return Err(dim_err(format!(
            "argument '{name}' has length {}, expected {n}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(dim_err(format!(
            "argument '{name}' has a non-finite entry (NaN or inf) at index {i}"
        )));
    }
    Ok(v)
}

/// An (N, n) float64 array from any array-like, shape-checked.
fn mat2(x: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Array2<f64>> {
    let np = x.py().import("numpy")?;
    let arr = np.call_method1("ascontiguousarray", (x, "float64"))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != n {
        return Err(dim_err(format!(
            "argument '{name}' must have shape (N, {n}), got {shape:?}"
        )));
    }
    let arr: PyReadonlyArray2<f64> = arr.extract()?;
    let a = arr.as_array().to_owned();
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(dim_err(format!(
            "argument '{name}' has a non-finite entry (NaN or inf) at flat index {i}"
        )));
    }
    Ok(a)
}

fn to_np2<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    // NumPy allocates; the column-major matrix is written in C order.
    let (r, c) = (m.nrows(), m.ncols());
    let arr = PyArray2::<f64>::zeros(py, [r, c], false);
    // SAFETY: the array was just created here, is contiguous and not shared yet.
    let dst = unsafe { arr.as_slice_mut() }.expect("a new array is contiguous");
    let src = m.as_slice();
    for j in 0..c {
        for i in 0..r {
            dst[i * c + j] = src[j * r + i];
        }
    }
    arr
}

fn to_np1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

fn reference(name: &str) -> PyResult<ReferenceFrame> {
    match name {
        "world_aligned" | "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        "local" => Ok(ReferenceFrame::Local),
        "world" => Ok(ReferenceFrame::World),
        other => Err(PyValueError::new_err(format!(
            "reference must be 'world_aligned', 'local' or 'world', got '{other}'"
        ))),
    }
}

/// Principal values and axes of an inertia block, as NumPy arrays.
type Ellipsoid<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Cache key of an operational-space workspace: frame, position-only, offset bits.
type TaskKey = (usize, bool, [u64; 3]);

/// A robot model (immutable description plus its workspace).
///
/// >>> import opspace
/// >>> m = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
/// >>> m.dof
/// 9
#[pyclass(name = "Model", module = "opspace")]
pub struct PyModel {
    model: core::Model,
    data: Data,
    /// Operational-space workspaces by (frame, position_only, offset bits), made once.
    tasks: std::collections::HashMap<TaskKey, OpSpace>,
}

fn point(model: &core::Model, frame: &str, offset: Option<&Bound<'_, PyAny>>) -> PyResult<OpPoint> {
    let o = match offset {
        Some(o) => vec1(o, "offset", 3)?,
        None => vec![0.0; 3],
    };
    model.op_point(frame, [o[0], o[1], o[2]]).map_err(map_err)
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file. `locked_joints`: joint names (or name → value) held fixed;
    /// `mimic`: "independent" (default), "lock" or "refuse"; `floating_base`: carry the
    /// root link on six joints (x, y, z, yaw, pitch, roll) instead of fixing it.
    #[staticmethod]
    #[pyo3(signature = (path, locked_joints=None, mimic="independent", floating_base=false))]
    fn from_urdf(
        path: std::path::PathBuf,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
    ) -> PyResult<Self> {
        let b = ModelBuilder::from_urdf_file(&path).map_err(map_err)?;
        Self::finish(b.floating_base(floating_base), locked_joints, mimic)
    }

    /// Loads a URDF from its text (same options as `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (text, locked_joints=None, mimic="independent", floating_base=false))]
    fn from_urdf_string(
        text: &str,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
    ) -> PyResult<Self> {
        let b = ModelBuilder::from_urdf_str(text).map_err(map_err)?;
        Self::finish(b.floating_base(floating_base), locked_joints, mimic)
    }

    /// Number of degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Joint names in coordinate order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Frame (link) names.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Lower position limits (-inf for continuous joints).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.lower_limits())
    }

    /// Upper position limits (+inf for continuous joints).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.upper_limits())
    }

    /// Problems found while loading that did not prevent it.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings().to_vec()
    }

    /// Mid-range configuration (0 for unbounded joints).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.neutral())
    }

    /// Index of a joint in the coordinate vector.
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        self.model.joint_index(name).map_err(map_err)
    }

    /// (4, 4) homogeneous pose of `frame` in the base frame at `q`.
    fn frame_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec1(q, "q", self.model.dof())?;
        let id = self.model.frame_id(frame).map_err(map_err)?;
        core::forward_kinematics(&self.model, &mut self.data, &q).map_err(map_err)?;
        let (r, p) = core::frame_rotation_position(&self.model, &self.data, id);
        let mut t = Array2::<f64>::eye(4);
        for i in 0..3 {
            for j in 0..3 {
                t[(i, j)] = r[(i, j)];
            }
            t[(i, 3)] = p[i];
        }
        Ok(t.into_pyarray(py))
    }

    /// (6, dof) Jacobian `[v; ω]` of the point at `offset` (frame axes) from `frame`;
    /// `reference`: "world_aligned" (the basic Jacobian J_O, default), "local", "world".
    #[pyo3(signature = (q, frame, offset=None, reference="world_aligned"))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        offset: Option<&Bound<'py, PyAny>>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec1(q, "q", self.model.dof())?;
        let p = point(&self.model, frame, offset)?;
        let mut j = DMatrix::zeros(6, self.model.dof());
        core::frame_jacobian(
            &self.model,
            &mut self.data,
            &q,
            &p,
            self::reference(reference)?,
            &mut j,
        )
        .map_err(map_err)?;
        Ok(to_np2(py, &j))
    }

    /// (6,) `J̇ q̇` of the point, world axes: its classical acceleration at q̈ = 0.
    #[pyo3(signature = (q, v, frame, offset=None))]
    fn jdot_qdot<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &str,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
        let p = point(&self.model, frame, offset)?;
        let a = core::frame_bias_acceleration(&self.model, &mut self.data, &q, &v, &p)
            .map_err(map_err)?;
        Ok(to_np1(py, a.as_slice()))
    }

    /// (dof, dof) joint-space kinetic energy matrix A(q) (CRBA).
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec1(q, "q", self.model.dof())?;
        let a = core::crba(&self.model, &mut self.data, &q).map_err(map_err)?;
        Ok(to_np2(py, a))
    }

    /// Inverse dynamics τ = A q̈ + b + g (RNEA).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v, a) = (vec1(q, "q", n)?, vec1(v, "v", n)?, vec1(a, "a", n)?);
        let t = core::rnea(&self.model, &mut self.data, &q, &v, &a).map_err(map_err)?;
        Ok(to_np1(py, t.as_slice()))
    }

    /// Gravity forces g(q).
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = vec1(q, "q", self.model.dof())?;
        let t = core::gravity_forces(&self.model, &mut self.data, &q).map_err(map_err)?;
        Ok(to_np1(py, t.as_slice()))
    }

    /// b(q, q̇) + g(q).
    fn nonlinear_effects<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
        let t = core::nonlinear_effects(&self.model, &mut self.data, &q, &v).map_err(map_err)?;
        Ok(to_np1(py, t.as_slice()))
    }

    /// Coriolis and centrifugal forces b(q, q̇).
    fn bias_forces<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
        let t = core::bias_forces(&self.model, &mut self.data, &q, &v).map_err(map_err)?;
        Ok(to_np1(py, t.as_slice()))
    }

    /// Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v, tau) = (vec1(q, "q", n)?, vec1(v, "v", n)?, vec1(tau, "tau", n)?);
        let t = core::aba(&self.model, &mut self.data, &q, &v, &tau).map_err(map_err)?;
        Ok(to_np1(py, t.as_slice()))
    }

    /// Λ = (J A⁻¹ Jᵀ)⁻¹ at `frame`: (6, 6), or (3, 3) with position_only=True.
    #[pyo3(signature = (q, frame, position_only=false, offset=None))]
    fn task_inertia<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = vec1(q, "q", self.model.dof())?;
        let (mut os, key) = self.opspace(frame, position_only, offset)?;
        let r = os
            .compute_lambda(&self.model, &mut self.data, &q)
            .map_err(map_err)
            .map(|_| to_np2(py, &os.lambda()));
        self.keep(key, os);
        r
    }

    /// Every operational-space quantity at `frame` in one call: a dict of arrays
    /// `A, J, Lambda, Jbar, NT, b, g, jdot_qdot, mu, p`.
    #[pyo3(signature = (q, v, frame, position_only=false, offset=None))]
    fn operational_space<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.model.dof();
        let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
        let (mut os, key) = self.opspace(frame, position_only, offset)?;
        if let Err(e) = os.compute(&self.model, &mut self.data, &q, &v) {
            self.keep(key, os);
            return Err(map_err(e));
        }
        let d = self.set_dict(py, &os);
        self.keep(key, os);
        d
    }

    /// Effective masses at the point along `direction` (world, translational):
    /// `(moving, pushed)` = `(uᵀΛu, 1/(uᵀΛ⁻¹u))` of the position task.
    #[pyo3(signature = (q, frame, direction, offset=None))]
    fn effective_mass(
        &mut self,
        q: &Bound<'_, PyAny>,
        frame: &str,
        direction: &Bound<'_, PyAny>,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(f64, f64)> {
        let q = vec1(q, "q", self.model.dof())?;
        let u = vec1(direction, "direction", 3)?;
        let (mut os, key) = self.opspace(frame, true, offset)?;
        let r = os
            .compute_lambda(&self.model, &mut self.data, &q)
            .map_err(map_err)
            .and_then(|_| {
                Ok((
                    os.effective_mass_moving_along(&u).map_err(map_err)?,
                    os.effective_mass_pushed_along(&u).map_err(map_err)?,
                ))
            });
        self.keep(key, os);
        r
    }
    /// Principal values (largest first) and axes (columns) of the translational or
    /// rotational block of Λ at `frame` (pose task): `(values (3,), axes (3, 3))`.
    #[pyo3(signature = (q, frame, rotational=false, offset=None))]
    fn inertia_ellipsoid<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        rotational: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Ellipsoid<'py>> {
        let q = vec1(q, "q", self.model.dof())?;
        let (mut os, key) = self.opspace(frame, false, offset)?;
        let r = os
            .compute_lambda(&self.model, &mut self.data, &q)
            .map_err(map_err)
            .and_then(|_| os.inertia_ellipsoid(rotational).map_err(map_err));
        self.keep(key, os);
        let e = r?;
        let axes = DMatrix::from_fn(3, 3, |i, j| e.axes[(i, j)]);
        Ok((to_np1(py, e.values.as_slice()), to_np2(py, &axes)))
    }

    /// A(q) for each row of `qs` (N, dof) → (N, dof, dof); the GIL is released and the
    /// rows are spread over all cores.
    fn mass_matrix_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let n = self.model.dof();
        let qs = mat2(qs, "qs", n)?;
        let count = qs.nrows();
        let flat_q: Vec<f64> = qs.iter().copied().collect();
        let model = &self.model;
        let mut out = vec![0.0; count * n * n];
        let res: Result<(), core::Error> = py.detach(|| {
            out.par_chunks_mut(n * n)
                .zip(flat_q.par_chunks(n))
                .with_min_len(64)
                .try_for_each_init(
                    || Data::new(model),
                    |data, (dst, q)| {
                        let a = core::crba(model, data, q)?;
                        // A is symmetric: its column-major storage is its row-major one.
                        dst.copy_from_slice(a.as_slice());
                        Ok(())
                    },
                )
        });
        res.map_err(map_err)?;
        Ok(Array3::from_shape_vec((count, n, n), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    /// The `operational_space` dict for each row of `qs`, `vs` (N, dof): stacked arrays
    /// with a leading N axis. GIL released, rows spread over all cores.
    #[pyo3(signature = (qs, vs, frame, position_only=false, offset=None))]
    fn operational_space_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        vs: &Bound<'py, PyAny>,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.model.dof();
        let qs = mat2(qs, "qs", n)?;
        let vs = mat2(vs, "vs", n)?;
        if qs.nrows() != vs.nrows() {
            return Err(dim_err(format!(
                "qs has {} rows but vs has {}",
                qs.nrows(),
                vs.nrows()
            )));
        }
        let p = point(&self.model, frame, offset)?;
        let task = if position_only {
            Task::position(p)
        } else {
            Task::pose(p)
        };
        let proto = OpSpace::new(&self.model, task).map_err(map_err)?;
        let m = proto.dim();
        let model = &self.model;
        let pairs: Vec<(Vec<f64>, Vec<f64>)> = qs
            .outer_iter()
            .zip(vs.outer_iter())
            .map(|(a, b)| (a.to_vec(), b.to_vec()))
            .collect();
        let out: Result<Vec<Vec<f64>>, core::Error> = py.detach(|| {
            pairs
                .par_iter()
                .map_init(
                    || (Data::new(model), proto.clone()),
                    |(data, os), (q, v)| {
                        os.compute(model, data, q, v)?;
                        let mut row =
                            Vec::with_capacity(n * n * 2 + 3 * m * n + m * m + 2 * n + 3 * m);
                        let push = |row: &mut Vec<f64>, mtx: &DMatrix<f64>| {
                            for i in 0..mtx.nrows() {
                                for j in 0..mtx.ncols() {
                                    row.push(mtx[(i, j)]);
                                }
                            }
                        };
                        push(&mut row, data.mass_matrix());
                        push(&mut row, os.jacobian());
                        push(&mut row, &os.lambda());
                        push(&mut row, os.jbar());
                        push(&mut row, os.null_space_transpose());
                        row.extend_from_slice(os.bias().as_slice());
                        row.extend_from_slice(os.gravity().as_slice());
                        row.extend_from_slice(os.mu());
                        row.extend_from_slice(os.p());
                        Ok(row)
                    },
                )
                .collect()
        });
        let out = out.map_err(map_err)?;
        let count = out.len();
        let d = PyDict::new(py);
        let shapes: [(&str, Vec<usize>); 9] = [
            ("A", vec![n, n]),
            ("J", vec![m, n]),
            ("Lambda", vec![m, m]),
            ("Jbar", vec![n, m]),
            ("NT", vec![n, n]),
            ("b", vec![n]),
            ("g", vec![n]),
            ("mu", vec![m]),
            ("p", vec![m]),
        ];
        let mut offset_in_row = 0;
        for (name, shape) in shapes {
            let size: usize = shape.iter().product();
            let mut flat = Vec::with_capacity(count * size);
            for row in &out {
                flat.extend_from_slice(&row[offset_in_row..offset_in_row + size]);
            }
            offset_in_row += size;
            let mut full = vec![count];
            full.extend(shape);
            let arr = numpy::ndarray::ArrayD::from_shape_vec(full, flat)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            d.set_item(name, arr.into_pyarray(py))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("Model('{}', dof={})", self.model.name(), self.model.dof())
    }
}

impl PyModel {
    fn finish(
        mut b: ModelBuilder,
        locked: Option<&Bound<'_, PyAny>>,
        mimic: &str,
    ) -> PyResult<Self> {
        b = b.mimic_policy(match mimic {
            "independent" => MimicPolicy::Independent,
            "lock" => MimicPolicy::Lock,
            "refuse" => MimicPolicy::Refuse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mimic must be 'independent', 'lock' or 'refuse', got '{other}'"
                )))
            }
        });
        if let Some(l) = locked {
            if let Ok(d) = l.cast::<PyDict>() {
                for (k, v) in d.iter() {
                    b = b.lock_joint(&k.extract::<String>()?, v.extract::<f64>()?);
                }
            } else {
                for name in l.extract::<Vec<String>>()? {
                    b = b.lock_joint(&name, 0.0);
                }
            }
        }
        let model = b.build().map_err(map_err)?;
        let data = Data::new(&model);
        Ok(Self {
            model,
            data,
            tasks: Default::default(),
        })
    }

    /// The cached workspace of a task (taken out of the cache; put back with `keep`).
    fn opspace(
        &mut self,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(OpSpace, TaskKey)> {
        let p = point(&self.model, frame, offset)?;
        let key = (
            p.frame,
            position_only,
            [
                p.offset.x.to_bits(),
                p.offset.y.to_bits(),
                p.offset.z.to_bits(),
            ],
        );
        if let Some(os) = self.tasks.remove(&key) {
            return Ok((os, key));
        }
        let task = if position_only {
            Task::position(p)
        } else {
            Task::pose(p)
        };
        Ok((OpSpace::new(&self.model, task).map_err(map_err)?, key))
    }

    fn set_dict<'py>(&self, py: Python<'py>, os: &OpSpace) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("A", to_np2(py, self.data.mass_matrix()))?;
        d.set_item("J", to_np2(py, os.jacobian()))?;
        d.set_item("Lambda", to_np2(py, &os.lambda()))?;
        d.set_item("Jbar", to_np2(py, os.jbar()))?;
        d.set_item("NT", to_np2(py, os.null_space_transpose()))?;
        d.set_item("b", to_np1(py, os.bias().as_slice()))?;
        d.set_item("g", to_np1(py, os.gravity().as_slice()))?;
        d.set_item("jdot_qdot", to_np1(py, os.jdot_qdot()))?;
        d.set_item("mu", to_np1(py, os.mu()))?;
        d.set_item("p", to_np1(py, os.p()))?;
        Ok(d)
    }

    fn keep(&mut self, key: TaskKey, os: OpSpace) {
        if self.tasks.len() < 64 {
            self.tasks.insert(key, os);
        }
    }
}

/// The macro/mini analysis of the paper's §3.
///
/// >>> mm = opspace.MacroMini(model, frame="tool", split="mini_joint1")
/// >>> r = mm.analyze(model.neutral())
/// >>> bool((r.ratios <= 1 + 1e-9).all())
/// True
#[pyclass(name = "MacroMini", module = "opspace")]
pub struct PyMacroMini {
    inner: CoreMacroMini,
}

/// The result of `MacroMini.analyze` (eigenvalues sorted largest first).
#[pyclass(name = "MacroMiniResult", module = "opspace", get_all)]
pub struct PyMacroMiniResult {
    /// Λ_O of the whole (m×m).
    lambda_o: Py<PyArray2<f64>>,
    /// Λ_m(O) of the mini alone, in its base axes.
    lambda_m: Py<PyArray2<f64>>,
    /// Ω Λ_m(O) Ωᵀ (world axes).
    lambda_m_world: Py<PyArray2<f64>>,
    /// Ω (m×m).
    omega: Py<PyArray2<f64>>,
    /// V (6×6).
    v_shift: Py<PyArray2<f64>>,
    /// Ā_C (n×n).
    a_bar_c: Py<PyArray2<f64>>,
    /// Λ̄_C (m×m).
    lambda_bar_c: Py<PyArray2<f64>>,
    /// ‖Λ̄_C‖.
    lambda_bar_c_norm: f64,
    /// λ_k(Λ_O).
    eig_o: Py<PyArray1<f64>>,
    /// λ_k(Λ_m(O)).
    eig_m: Py<PyArray1<f64>>,
    /// λ_k(Λ_O)/λ_k(Λ_m(O)).
    ratios: Py<PyArray1<f64>>,
    /// Theorem 1's lower bounds.
    lower_bounds: Py<PyArray1<f64>>,
    /// Eq. 5 residual.
    eq5_residual: f64,
    /// ‖A₂₂ − A_m‖/‖A_m‖.
    a22_residual: f64,
    /// Eq. 1 residual.
    eq1_residual: f64,
}

fn result(py: Python<'_>, a: &MacroMiniAnalysis) -> PyMacroMiniResult {
    PyMacroMiniResult {
        lambda_o: to_np2(py, &a.lambda_o).unbind(),
        lambda_m: to_np2(py, &a.lambda_m).unbind(),
        lambda_m_world: to_np2(py, &a.lambda_m_world).unbind(),
        omega: to_np2(py, &a.omega).unbind(),
        v_shift: to_np2(py, &a.v_shift).unbind(),
        a_bar_c: to_np2(py, &a.a_bar_c).unbind(),
        lambda_bar_c: to_np2(py, &a.lambda_bar_c).unbind(),
        lambda_bar_c_norm: a.lambda_bar_c_norm,
        eig_o: to_np1(py, &a.eig_o).unbind(),
        eig_m: to_np1(py, &a.eig_m).unbind(),
        ratios: to_np1(py, &a.ratios).unbind(),
        lower_bounds: to_np1(py, &a.lower_bounds).unbind(),
        eq5_residual: a.eq5_residual,
        a22_residual: a.a22_residual,
        eq1_residual: a.eq1_residual,
    }
}

#[pymethods]
impl PyMacroMini {
    /// `split`: the name of the first mini joint; `frame`: the operational point's link.
    #[new]
    #[pyo3(signature = (model, frame, split, position_only=false, offset=None))]
    fn new(
        model: &PyModel,
        frame: &str,
        split: &str,
        position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let p = point(&model.model, frame, offset)?;
        let inner = CoreMacroMini::new(
            &model.model,
            p,
            Split::Joint(split.to_string()),
            position_only,
        )
        .map_err(map_err)?;
        Ok(Self { inner })
    }

    /// n_M.
    #[getter]
    fn n_macro(&self) -> usize {
        self.inner.n_macro()
    }

    /// n_m.
    #[getter]
    fn n_mini(&self) -> usize {
        self.inner.n_mini()
    }

    /// Every quantity of §3 at `q`.
    fn analyze(&mut self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<PyMacroMiniResult> {
        let q = vec1(q, "q", self.inner.model().dof())?;
        let a = self.inner.analyze(&q).map_err(map_err)?;
        Ok(result(py, a))
    }

    /// After `analyze`: `(whole_moving, whole_pushed, mini_moving, mini_pushed)` effective
    /// masses along the world direction.
    fn effective_masses(&self, direction: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64, f64)> {
        let u = vec1(direction, "direction", 3)?;
        let m = self
            .inner
            .effective_masses(&Vector3::new(u[0], u[1], u[2]))
            .map_err(map_err)?;
        Ok((m[0], m[1], m[2], m[3]))
    }
}

/// The operational-space controller with dextrous dynamic coordination (paper §4).
///
/// >>> ctl = opspace.Controller(model, "tool", gains=(15.0, 15.0))
/// >>> ctl.add_dextrous(list(range(3, 9)), 100.0)
/// >>> tau = ctl.step(q, v, position, rotation)
#[pyclass(name = "Controller", module = "opspace")]
pub struct PyController {
    model: core::Model,
    data: Data,
    ctl: Option<Controller>,
}

fn target(
    position: &Bound<'_, PyAny>,
    rotation: &Bound<'_, PyAny>,
    velocity: Option<&Bound<'_, PyAny>>,
    acceleration: Option<&Bound<'_, PyAny>>,
) -> PyResult<Target> {
    let p = vec1(position, "position", 3)?;
    let np = rotation.py().import("numpy")?;
    let r = np.call_method1("ascontiguousarray", (rotation, "float64"))?;
    let shape: Vec<usize> = r.getattr("shape")?.extract()?;
    if shape != [3, 3] {
        return Err(dim_err(format!(
            "argument 'rotation' must have shape (3, 3), got {shape:?}"
        )));
    }
    let r: PyReadonlyArray2<f64> = r.extract()?;
    let r = r.as_array();
    let rot = Matrix3::from_fn(|i, j| r[(i, j)]);
    let six = |x: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Vector6<f64>> {
        match x {
            Some(x) => Ok(Vector6::from_column_slice(&vec1(x, name, 6)?)),
            None => Ok(Vector6::zeros()),
        }
    };
    Ok(Target {
        position: Vector3::new(p[0], p[1], p[2]),
        rotation: rot,
        velocity: six(velocity, "velocity")?,
        acceleration: six(acceleration, "acceleration")?,
    })
}

impl PyController {
    fn with(&mut self, f: impl FnOnce(Controller) -> PyResult<Controller>) -> PyResult<()> {
        let c = self
            .ctl
            .take()
            .ok_or_else(|| PyValueError::new_err("controller in an invalid state"))?;
        match f(c) {
            Ok(c) => {
                self.ctl = Some(c);
                Ok(())
            }
            Err(e) => Err(e),
        }
    }
}

#[pymethods]
impl PyController {
    /// `gains`: natural frequencies (position, orientation) in rad/s, critically damped;
    /// `projector`: "consistent" (Nᵀ, default) or "pseudoinverse" (I − JᵀJ⁺ᵀ);
    /// `damping`: δ of a damped Λ near singularities (None: singular tasks raise).
    #[new]
    #[pyo3(signature = (model, frame, position_only=false, offset=None, gains=(20.0, 20.0), projector="consistent", damping=None))]
    fn new(
        model: &PyModel,
        frame: &str,
        position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
        gains: (f64, f64),
        projector: &str,
        damping: Option<f64>,
    ) -> PyResult<Self> {
        let p = point(&model.model, frame, offset)?;
        let task = if position_only {
            Task::position(p)
        } else {
            Task::pose(p)
        };
        let proj = match projector {
            "consistent" => Projector::DynamicallyConsistent,
            "pseudoinverse" => Projector::Pseudoinverse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "projector must be 'consistent' or 'pseudoinverse', got '{other}'"
                )))
            }
        };
        let mut ctl = Controller::new(&model.model, task)
            .map_err(map_err)?
            .with_gains(Gains::critically_damped(gains.0, gains.1))
            .with_projector(proj);
        if let Some(delta) = damping {
            ctl = ctl.with_regularization(Regularization::Damped { delta });
        }
        Ok(Self {
            model: model.model.clone(),
            data: Data::new(&model.model),
            ctl: Some(ctl),
        })
    }

    /// Adds the dextrous potential of Eq. 14 over `joints` (indices).
    #[pyo3(signature = (joints, gain, mass_weighted=false))]
    fn add_dextrous(&mut self, joints: Vec<usize>, gain: f64, mass_weighted: bool) -> PyResult<()> {
        let o = NullSpaceObjective::dextrous(&self.model, &joints, gain).map_err(map_err)?;
        let o = if mass_weighted { o.mass_weighted() } else { o };
        self.with(|c| Ok(c.with_objective(o)))
    }

    /// Adds joint-limit avoidance (acting within `influence` of a limit).
    fn add_joint_limits(&mut self, gain: f64, influence: f64) -> PyResult<()> {
        let o = NullSpaceObjective::joint_limits(&self.model, gain, influence).map_err(map_err)?;
        self.with(|c| Ok(c.with_objective(o)))
    }

    /// Adds joint damping −k q̇ (−k A q̇ when mass_weighted).
    #[pyo3(signature = (gain, mass_weighted=true))]
    fn add_damping(&mut self, gain: f64, mass_weighted: bool) -> PyResult<()> {
        let o = NullSpaceObjective::damping(gain);
        let o = if mass_weighted { o.mass_weighted() } else { o };
        self.with(|c| Ok(c.with_objective(o)))
    }

    /// Adds attraction to a posture.
    fn add_posture(&mut self, reference: &Bound<'_, PyAny>, gain: f64) -> PyResult<()> {
        let r = vec1(reference, "reference", self.model.dof())?;
        let o = NullSpaceObjective::posture(&self.model, &r, gain).map_err(map_err)?;
        self.with(|c| Ok(c.with_objective(o)))
    }

    /// Joints whose distance to mid-range the diagnostics report.
    fn monitor_joints(&mut self, joints: Vec<usize>) -> PyResult<()> {
        let model = self.model.clone();
        self.with(|c| c.monitor_joints(&model, &joints).map_err(map_err))
    }

    /// One control step: the joint torques Γ toward the target pose (and twist,
    /// acceleration `[v; ω]`, world axes); `extra` is added to Γ₀ before projection.
    #[pyo3(signature = (q, v, position, rotation, velocity=None, acceleration=None, extra=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        position: &Bound<'py, PyAny>,
        rotation: &Bound<'py, PyAny>,
        velocity: Option<&Bound<'py, PyAny>>,
        acceleration: Option<&Bound<'py, PyAny>>,
        extra: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dof();
        let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
        let t = target(position, rotation, velocity, acceleration)?;
        let extra = match extra {
            Some(e) => Some(vec1(e, "extra", n)?),
            None => None,
        };
        let ctl = self
            .ctl
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("controller in an invalid state"))?;
        let tau = ctl
            .step_with(&self.model, &mut self.data, &q, &v, &t, extra.as_deref())
            .map_err(map_err)?;
        Ok(to_np1(py, tau.as_slice()))
    }

    /// Diagnostics of the last step.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        if let Some(c) = &self.ctl {
            let g = c.diagnostics();
            d.set_item("position_error", g.position_error)?;
            d.set_item("orientation_error", g.orientation_error)?;
            d.set_item("lambda_rcond", g.lambda_rcond)?;
            d.set_item("max_mid_range_distance", g.max_mid_range_distance)?;
            d.set_item("mean_mid_range_distance", g.mean_mid_range_distance)?;
        }
        Ok(d)
    }
}

/// The rapier testbed: the same model simulated under joint torques.
#[pyclass(name = "Testbed", module = "opspace", unsendable)]
pub struct PyTestbed {
    tb: opspace_sim::Testbed,
}

fn sim_err(e: opspace_sim::SimError) -> PyErr {
    match e {
        opspace_sim::SimError::Model(e) => map_err(e),
        opspace_sim::SimError::Dimension { .. } => dim_err(e.to_string()),
        opspace_sim::SimError::Build(m) => Error::new_err(m),
    }
}

#[pymethods]
impl PyTestbed {
    /// `limits`: enforce the model's joint limits in rapier.
    #[new]
    #[pyo3(signature = (model, dt=1e-3, limits=false))]
    fn new(model: &PyModel, dt: f64, limits: bool) -> PyResult<Self> {
        let tb = if limits {
            opspace_sim::Testbed::with_limits(&model.model, dt)
        } else {
            opspace_sim::Testbed::new(&model.model, dt)
        };
        Ok(Self {
            tb: tb.map_err(sim_err)?,
        })
    }

    /// Sets joint positions and velocities.
    fn set_state(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.tb.dof();
        self.tb
            .set_state(&vec1(q, "q", n)?, &vec1(v, "v", n)?)
            .map_err(sim_err)
    }

    /// One step under joint torques.
    fn step(&mut self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.tb.dof();
        self.tb.step(&vec1(tau, "tau", n)?).map_err(sim_err)
    }

    /// Joint positions.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.tb.q())
    }

    /// Joint velocities.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.tb.qd())
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> f64 {
        self.tb.time()
    }
}

fn scenario_dict<'py>(
    py: Python<'py>,
    r: &opspace_sim::ScenarioResult,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &r.name)?;
    let summary = PyDict::new(py);
    for (k, v) in &r.summary {
        summary.set_item(k, v)?;
    }
    d.set_item("summary", summary)?;
    let runs = PyDict::new(py);
    for (label, s) in &r.runs {
        let run = PyDict::new(py);
        let rows = |x: &Vec<Vec<f64>>| -> PyResult<Bound<'py, PyArray2<f64>>> {
            let cols = x.first().map(|r| r.len()).unwrap_or(0);
            let flat: Vec<f64> = x.iter().flatten().copied().collect();
            Ok(Array2::from_shape_vec((x.len(), cols), flat)
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py))
        };
        run.set_item("t", to_np1(py, &s.t))?;
        run.set_item("q", rows(&s.q)?)?;
        run.set_item("qd", rows(&s.qd)?)?;
        run.set_item("tau", rows(&s.tau)?)?;
        run.set_item(
            "ee_position",
            rows(&s.ee_position.iter().map(|x| x.to_vec()).collect())?,
        )?;
        run.set_item(
            "ee_orientation",
            rows(&s.ee_orientation.iter().map(|x| x.to_vec()).collect())?,
        )?;
        run.set_item(
            "ee_velocity",
            rows(&s.ee_velocity.iter().map(|x| x.to_vec()).collect())?,
        )?;
        run.set_item("task_error", to_np1(py, &s.task_error))?;
        run.set_item("mid_range", to_np1(py, &s.mid_range))?;
        runs.set_item(label, run)?;
    }
    d.set_item("runs", runs)?;
    Ok(d)
}

/// Testbed scenario 1 (see the Rust `opspace_sim::scenarios` docs): a dict with
/// `name`, `summary` and `runs` (time series as arrays).
#[pyfunction]
#[pyo3(signature = (model, frame, duration=2.0, amplitude=20.0, dt=1e-3))]
fn scenario_dynamic_consistency<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    duration: f64,
    amplitude: f64,
    dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let r = py
        .detach(|| {
            opspace_sim::scenarios::dynamic_consistency(
                &model.model,
                frame,
                duration,
                amplitude,
                dt,
            )
        })
        .map_err(sim_err)?;
    scenario_dict(py, &r)
}

/// Testbed scenario 2: dextrous coordination along a line, with and without V_dextrous.
#[pyfunction]
#[pyo3(signature = (model, frame, first_mini_joint, displacement, duration=3.0, k_d=100.0))]
fn scenario_dextrous_coordination<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    first_mini_joint: &str,
    displacement: &Bound<'py, PyAny>,
    duration: f64,
    k_d: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = vec1(displacement, "displacement", 3)?;
    let r = py
        .detach(|| {
            opspace_sim::scenarios::dextrous_coordination(
                &model.model,
                frame,
                first_mini_joint,
                Vector3::new(d[0], d[1], d[2]),
                duration,
                k_d,
            )
        })
        .map_err(sim_err)?;
    scenario_dict(py, &r)
}

/// Testbed scenario 4: the six-prismatic structure with its macro masses scaled by
/// each factor (the URDF text is rescaled): measured effective masses against the mini's.
#[pyfunction]
#[pyo3(signature = (urdf_text, frame, first_mini_joint, factors))]
fn scenario_prismatic_sweep<'py>(
    py: Python<'py>,
    urdf_text: &str,
    frame: &str,
    first_mini_joint: &str,
    factors: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let r = opspace_sim::scenarios::prismatic_sweep(urdf_text, frame, first_mini_joint, &factors)
        .map_err(sim_err)?;
    scenario_dict(py, &r)
}

/// Testbed scenario 3: effective mass measured by pushing, against the predictions.
#[pyfunction]
fn scenario_effective_mass<'py>(
    py: Python<'py>,
    model: &PyModel,
    frame: &str,
    first_mini_joint: &str,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let q = vec1(q, "q", model.model.dof())?;
    let r = opspace_sim::scenarios::effective_mass(&model.model, frame, first_mini_joint, &q)
        .map_err(sim_err)?;
    scenario_dict(py, &r)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("SingularError", py.get_type::<SingularError>())?;
    let dim = derived(
        py,
        "DimensionError",
        "A wrong shape or length, or a NaN/inf input.",
        py.get_type::<PyValueError>(),
    )?;
    let unk = derived(
        py,
        "UnknownNameError",
        "A frame, joint or link name that the model does not have.",
        py.get_type::<PyLookupError>(),
    )?;
    m.add("DimensionError", dim.bind(py))?;
    m.add("UnknownNameError", unk.bind(py))?;
    let _ = DIMENSION_ERROR.set(py, dim);
    let _ = UNKNOWN_NAME_ERROR.set(py, unk);
    m.add_class::<PyModel>()?;
    m.add_class::<PyMacroMini>()?;
    m.add_class::<PyMacroMiniResult>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyTestbed>()?;
    m.add_function(wrap_pyfunction!(scenario_dynamic_consistency, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_dextrous_coordination, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_effective_mass, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_prismatic_sweep, m)?)?;
    Ok(())
}
