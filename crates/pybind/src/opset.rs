//! `opspace.OperationalSpaceResult`: what `Model.operational_space` returns — every
//! quantity packed into one Rust buffer at the call, each NumPy array made when it is
//! first asked for (a read-only mapping with attribute access too), so that the call
//! itself costs the computation and one small object.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use opspace::nalgebra::{DMatrix, Dim, Matrix, RawStorage};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// The keys, in order, with their shapes in terms of `n` (velocities) and `m` (rows).
const KEYS: [&str; 10] = [
    "A",
    "J",
    "Lambda",
    "Jbar",
    "NT",
    "b",
    "g",
    "jdot_qdot",
    "mu",
    "p",
];

fn shape(key: usize, n: usize, m: usize) -> (usize, Option<usize>) {
    match key {
        0 | 4 => (n, Some(n)),
        1 => (m, Some(n)),
        2 => (m, Some(m)),
        3 => (n, Some(m)),
        5 | 6 => (n, None),
        _ => (m, None),
    }
}

/// The numbers of all the quantities, `None` if that overflows.
fn checked_total(n: usize, m: usize) -> Option<usize> {
    (0..KEYS.len()).try_fold(0usize, |acc, k| {
        let (r, c) = shape(k, n, m);
        acc.checked_add(r.checked_mul(c.unwrap_or(1))?)
    })
}

fn len(key: usize, n: usize, m: usize) -> usize {
    let (r, c) = shape(key, n, m);
    r * c.unwrap_or(1)
}

/// The operational-space quantities at one state (paper Eq. 6–12): `A, J, Lambda, Jbar,
/// NT, b, g, jdot_qdot, mu, p`, as `r["Lambda"]` or `r.Lambda`. A read-only mapping
/// (`dict(r)`, `r.keys()`, `**r` work); each access returns a new array (copy it once
/// if you read a quantity in a loop). Pickles.
#[pyclass(name = "OperationalSpaceResult", module = "opspace", frozen)]
pub struct PyOpSet {
    n: usize,
    m: usize,
    /// The quantities in `KEYS` order, matrices row-major.
    buf: Vec<f64>,
}

/// Appends `x` row-major.
fn push_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    buf: &mut Vec<f64>,
    x: &Matrix<f64, R, C, S>,
) {
    let (r, c) = x.shape();
    for i in 0..r {
        for j in 0..c {
            buf.push(x[(i, j)]);
        }
    }
}

impl PyOpSet {
    /// Packs the quantities (matrices in `KEYS` order, then the vectors).
    #[allow(clippy::too_many_arguments)]
    pub fn pack<
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<f64, R2, C2>,
    >(
        a: &DMatrix<f64>,
        j: &DMatrix<f64>,
        lambda: &Matrix<f64, R1, C1, S1>,
        jbar: &Matrix<f64, R2, C2, S2>,
        nt: &DMatrix<f64>,
        vectors: [&[f64]; 5],
    ) -> Self {
        let (n, m) = (a.nrows(), j.nrows());
        let total: usize = (0..KEYS.len()).map(|k| len(k, n, m)).sum();
        let mut buf = Vec::with_capacity(total);
        push_matrix(&mut buf, a);
        push_matrix(&mut buf, j);
        push_matrix(&mut buf, lambda);
        push_matrix(&mut buf, jbar);
        push_matrix(&mut buf, nt);
        for v in vectors {
            buf.extend_from_slice(v);
        }
        debug_assert_eq!(buf.len(), total);
        Self { n, m, buf }
    }

    fn index(key: &str) -> PyResult<usize> {
        KEYS.iter()
            .position(|k| *k == key)
            .ok_or_else(|| crate::errors::key_err(key.to_string()))
    }

    fn array<'py>(&self, py: Python<'py>, key: usize) -> Bound<'py, PyAny> {
        let (n, m) = (self.n, self.m);
        let start: usize = (0..key).map(|k| len(k, n, m)).sum();
        let data = &self.buf[start..start + len(key, n, m)];
        match shape(key, n, m) {
            (r, Some(c)) => {
                let arr = PyArray2::<f64>::zeros(py, [r, c], false);
                // SAFETY: the array was just created here, is contiguous and not shared.
                unsafe { arr.as_slice_mut() }
                    .expect("a new array is contiguous")
                    .copy_from_slice(data);
                arr.into_any()
            }
            (_, None) => PyArray1::from_slice(py, data).into_any(),
        }
    }
}

#[pymethods]
impl PyOpSet {
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        Ok(self.array(py, Self::index(key)?))
    }

    fn __len__(&self) -> usize {
        KEYS.len()
    }

    fn __contains__(&self, key: &Bound<'_, PyAny>) -> bool {
        key.extract::<String>()
            .map(|k| KEYS.contains(&k.as_str()))
            .unwrap_or(false)
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        PyList::new(py, KEYS)?
            .into_any()
            .try_iter()
            .map(Bound::into_any)
    }

    /// The keys, in order.
    fn keys(&self) -> Vec<&'static str> {
        KEYS.to_vec()
    }

    /// The arrays, in key order.
    fn values<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyAny>> {
        (0..KEYS.len()).map(|k| self.array(py, k)).collect()
    }

    /// `(key, array)` pairs, in key order.
    fn items<'py>(&self, py: Python<'py>) -> Vec<(&'static str, Bound<'py, PyAny>)> {
        (0..KEYS.len())
            .map(|k| (KEYS[k], self.array(py, k)))
            .collect()
    }

    /// The array of `key`, or `default` when there is no such key.
    #[pyo3(signature = (key, default=None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> Bound<'py, PyAny> {
        match Self::index(key) {
            Ok(k) => self.array(py, k),
            Err(_) => default.unwrap_or_else(|| py.None().into_bound(py)),
        }
    }

    /// A plain dict of new arrays.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, key) in KEYS.iter().enumerate() {
            d.set_item(key, self.array(py, k))?;
        }
        Ok(d)
    }

    /// Joint-space kinetic energy matrix (n, n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 0)
    }
    /// Task Jacobian (m, n).
    #[getter(J)]
    fn j<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 1)
    }
    /// Λ = (J A⁻¹ Jᵀ)⁻¹ (m, m).
    #[getter(Lambda)]
    fn lambda<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 2)
    }
    /// J̄ = A⁻¹ Jᵀ Λ (n, m).
    #[getter(Jbar)]
    fn jbar<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 3)
    }
    /// Nᵀ = I − Jᵀ J̄ᵀ (n, n).
    #[getter(NT)]
    fn nt<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 4)
    }
    /// Coriolis and centrifugal torques (n,).
    #[getter(b)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 5)
    }
    /// Gravity torques (n,).
    #[getter(g)]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 6)
    }
    /// J̇q̇ (m,).
    #[getter(jdot_qdot)]
    fn jdot_qdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 7)
    }
    /// μ = J̄ᵀ b − Λ J̇q̇ (m,).
    #[getter(mu)]
    fn mu<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 8)
    }
    /// p = J̄ᵀ g (m,).
    #[getter(p)]
    fn p<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.array(py, 9)
    }

    fn __repr__(&self) -> String {
        format!(
            "OperationalSpaceResult(n={}, m={}, keys={:?})",
            self.n, self.m, KEYS
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let f = py
            .import("opspace._native")?
            .getattr("_operational_space_result")?;
        let args = PyTuple::new(
            py,
            [
                me.n.into_pyobject(py)?.into_any(),
                me.m.into_pyobject(py)?.into_any(),
                PyList::new(py, &me.buf)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [f, args.into_any()])
    }
}

/// Rebuilds an `OperationalSpaceResult` from its pickle.
#[pyfunction]
pub fn _operational_space_result(n: usize, m: usize, buf: Vec<f64>) -> PyResult<PyOpSet> {
    // Sizes from a pickle are untrusted: a wrapped product must not let a short buffer
    // through.
    let total = checked_total(n, m);
    if total != Some(buf.len()) {
        return Err(crate::errors::option_err(format!(
            "an OperationalSpaceResult of n = {n}, m = {m} does not have {} numbers",
            buf.len()
        )));
    }
    Ok(PyOpSet { n, m, buf })
}
