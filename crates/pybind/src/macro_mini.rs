//! `opspace.MacroMini` and its result `opspace.MacroMiniResult` (paper §3).

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use opspace::control::Regularization;
use opspace::control::{MacroMini, MacroMiniAnalysis, Split, StackedMacroMini};
use opspace::nalgebra::Vector3;
use opspace::rand::{rngs::SmallRng, SeedableRng};
use opspace::Data;
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{batch_rows, point, to_np1, to_np2, vec1};
use crate::errors::map_err;
use crate::model::PyModel;
use crate::task_cache::task;

/// The macro/mini analysis of the paper's §3.
///
/// >>> mm = opspace.MacroMini(model, frame="tool", split="mini_joint1")
/// >>> r = mm.analyze(model.mid_range())
/// >>> bool((r.ratios <= 1 + 1e-9).all())
/// True
#[pyclass(name = "MacroMini", module = "opspace")]
pub struct PyMacroMini {
    /// The model, shared with the `Model` it was made from.
    model: PyModel,
    /// The analysis and its workspace. Locked only while the GIL is held (a batch copies
    /// the analysis before it releases the GIL), so threads sharing one `MacroMini`
    /// take turns and never see a borrow error.
    state: Mutex<(MacroMini, Data)>,
    /// `m`, `n_M`, `n_m`, fixed at construction.
    dims: (usize, usize, usize),
    /// The constructor's arguments (the pickle).
    args: (String, String, bool, Option<Vec<f64>>, Regularization),
}

/// The result of `MacroMini.analyze` (eigenvalues sorted largest first): each quantity as
/// an attribute or a key (`r.ratios` or `r["ratios"]`); a read-only mapping (`dict(r)`,
/// `r.keys()`, `**r` work). Pickles.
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

impl PyMacroMiniResult {
    /// The field `key`, or a `ResultKeyError` naming the keys.
    fn field<'py>(slf: &Bound<'py, Self>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        if RESULT_FIELDS.contains(&key) {
            slf.getattr(key)
        } else {
            Err(crate::errors::key_err(format!(
                "MacroMiniResult has no key '{key}' (keys: {})",
                RESULT_FIELDS.join(", ")
            )))
        }
    }
}

#[pymethods]
impl PyMacroMiniResult {
    fn __getitem__<'py>(slf: &Bound<'py, Self>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        Self::field(slf, key)
    }

    fn __len__(&self) -> usize {
        RESULT_FIELDS.len()
    }

    /// The headline numbers: Theorem 1's ratios and bounds, ‖Λ̄_C‖, the Eq. 5 residual.
    fn __repr__(&self, py: Python<'_>) -> String {
        let list = |a: &Py<PyArray1<f64>>| {
            let v: Vec<String> = a
                .bind(py)
                .to_vec()
                .unwrap_or_default()
                .iter()
                .map(|x| format!("{x:.4}"))
                .collect();
            format!("[{}]", v.join(", "))
        };
        format!(
            "MacroMiniResult(ratios={}, lower_bounds={}, lambda_bar_c_norm={:.4}, eq5_residual={:.1e})",
            list(&self.ratios),
            list(&self.lower_bounds),
            self.lambda_bar_c_norm,
            self.eq5_residual
        )
    }

    fn __contains__(&self, key: &Bound<'_, PyAny>) -> bool {
        key.extract::<String>()
            .is_ok_and(|k| RESULT_FIELDS.contains(&k.as_str()))
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pyo3::types::PyList::new(py, RESULT_FIELDS)?
            .try_iter()?
            .into_any())
    }

    /// The keys, in order.
    fn keys(&self) -> Vec<&'static str> {
        RESULT_FIELDS.to_vec()
    }

    /// The values, in key order.
    fn values<'py>(slf: &Bound<'py, Self>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        RESULT_FIELDS.iter().map(|k| slf.getattr(*k)).collect()
    }

    /// `(key, value)` pairs, in key order.
    fn items<'py>(slf: &Bound<'py, Self>) -> PyResult<Vec<(&'static str, Bound<'py, PyAny>)>> {
        RESULT_FIELDS
            .iter()
            .map(|k| Ok((*k, slf.getattr(*k)?)))
            .collect()
    }

    /// The value of `key`, or `default` when there is no such key.
    #[pyo3(signature = (key, default=None))]
    fn get<'py>(
        slf: &Bound<'py, Self>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        match Self::field(slf, key) {
            Ok(v) => Ok(v),
            Err(_) => Ok(default.unwrap_or_else(|| slf.py().None().into_bound(slf.py()))),
        }
    }

    /// A plain dict of the values.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(slf.py());
        for k in RESULT_FIELDS {
            d.set_item(k, slf.getattr(k)?)?;
        }
        Ok(d)
    }

    /// Pickling: every field, rebuilt by `opspace._native._macro_mini_result`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let state = PyDict::new(py);
        for name in RESULT_FIELDS {
            state.set_item(name, slf.getattr(name)?)?;
        }
        let ctor = py
            .import("opspace._native")?
            .getattr("_macro_mini_result")?;
        Ok((ctor, PyTuple::new(py, [state])?))
    }
}

/// The fields of `MacroMiniResult`, in declaration order.
const RESULT_FIELDS: [&str; 15] = [
    "lambda_o",
    "lambda_m",
    "lambda_m_world",
    "omega",
    "v_shift",
    "a_bar_c",
    "lambda_bar_c",
    "lambda_bar_c_norm",
    "eig_o",
    "eig_m",
    "ratios",
    "lower_bounds",
    "eq5_residual",
    "a22_residual",
    "eq1_residual",
];

/// A `MacroMiniResult` from the fields its pickle holds.
#[pyfunction]
pub fn _macro_mini_result(state: &Bound<'_, PyDict>) -> PyResult<PyMacroMiniResult> {
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
        state
            .get_item(k)?
            .ok_or_else(|| crate::errors::key_err(k.to_string()))
    };
    let r = PyMacroMiniResult {
        lambda_o: get("lambda_o")?.extract()?,
        lambda_m: get("lambda_m")?.extract()?,
        lambda_m_world: get("lambda_m_world")?.extract()?,
        omega: get("omega")?.extract()?,
        v_shift: get("v_shift")?.extract()?,
        a_bar_c: get("a_bar_c")?.extract()?,
        lambda_bar_c: get("lambda_bar_c")?.extract()?,
        lambda_bar_c_norm: get("lambda_bar_c_norm")?.extract()?,
        eig_o: get("eig_o")?.extract()?,
        eig_m: get("eig_m")?.extract()?,
        ratios: get("ratios")?.extract()?,
        lower_bounds: get("lower_bounds")?.extract()?,
        eq5_residual: get("eq5_residual")?.extract()?,
        a22_residual: get("a22_residual")?.extract()?,
        eq1_residual: get("eq1_residual")?.extract()?,
    };
    r.freeze(state.py())?;
    Ok(r)
}

impl PyMacroMiniResult {
    /// Makes every array read-only: the result is a value, and an in-place edit of one
    /// of its arrays (`r.ratios.sort()`) would change it and its pickle.
    fn freeze(&self, py: Python<'_>) -> PyResult<()> {
        let kw = PyDict::new(py);
        kw.set_item("write", false)?;
        let m2 = [
            &self.lambda_o,
            &self.lambda_m,
            &self.lambda_m_world,
            &self.omega,
            &self.v_shift,
            &self.a_bar_c,
            &self.lambda_bar_c,
        ];
        for a in m2 {
            a.bind(py).call_method("setflags", (), Some(&kw))?;
        }
        for a in [&self.eig_o, &self.eig_m, &self.ratios, &self.lower_bounds] {
            a.bind(py).call_method("setflags", (), Some(&kw))?;
        }
        Ok(())
    }
}

fn result(py: Python<'_>, a: &MacroMiniAnalysis) -> PyResult<PyMacroMiniResult> {
    let r = PyMacroMiniResult {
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
    };
    r.freeze(py)?;
    Ok(r)
}

impl PyMacroMini {
    /// The analysis and its workspace (a poisoned lock only means an earlier call
    /// failed; every call overwrites what it reads).
    fn lock(&self) -> std::sync::MutexGuard<'_, (MacroMini, Data)> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl PyMacroMini {
    /// `split`: the name of the first mini joint; `frame`: the operational point's link;
    /// `regularization`: of both Λ_O and Λ_m: None (default: a singular Λ is a
    /// `SingularError` that says which of the two it is) or `("damped", δ)`; truncation
    /// is refused (it zeroes eigenvalues whose ratios Theorem 1 compares).
    #[new]
    #[pyo3(signature = (model, frame, split, position_only=false, offset=None, regularization=None))]
    fn new(
        model: &PyModel,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        #[pyo3(from_py_with = crate::args::split)] split: PyBackedStr,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'_, PyAny>>,
        regularization: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let p = point(&model.model, &frame, offset)?;
            let reg = crate::convert::regularization(regularization)?;
            opspace::control::check_macro_mini_regularization(reg)
                .map_err(|e| crate::errors::option_err(e.to_string()))?;
            let inner = MacroMini::new(
                &model.model,
                task(p, position_only),
                Split::Joint(split.to_string()),
            )
            .map_err(map_err)?
            .with_regularization(reg);
            let offset = offset.map(|o| vec1(o, "offset", 3)).transpose()?;
            Ok(Self {
                model: model.share(),
                dims: (inner.dim(), inner.n_macro(), inner.n_mini()),
                state: Mutex::new((inner, Data::new(&model.model))),
                args: (
                    frame.to_string(),
                    split.to_string(),
                    position_only,
                    offset,
                    reg,
                ),
            })
        })
    }

    /// Pickling: the model and the constructor's arguments.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let (frame, split, position_only, offset, reg) = &self.args;
        let args = (
            Py::new(py, self.model.share())?,
            frame.as_str(),
            split.as_str(),
            *position_only,
            offset.clone(),
            crate::convert::regularization_to_py(py, reg)?,
        )
            .into_pyobject(py)?;
        Ok((py.get_type::<PyMacroMini>().into_any(), args))
    }

    /// The frame, the split, m, n_M and n_m.
    fn __repr__(&self) -> String {
        let (frame, split, ..) = &self.args;
        let (m, nmac, nm) = self.dims;
        format!("MacroMini(frame='{frame}', split='{split}', m={m}, n_macro={nmac}, n_mini={nm})")
    }

    /// n_M.
    #[getter]
    fn n_macro(&self) -> usize {
        self.dims.1
    }

    /// n_m.
    #[getter]
    fn n_mini(&self) -> usize {
        self.dims.2
    }

    /// Every quantity of §3 at `q`.
    fn analyze(&self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<PyMacroMiniResult> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.model.nq())?;
            let mut st = self.lock();
            let (inner, data) = &mut *st;
            let a = inner
                .analyze(&self.model.model, data, &q)
                .map_err(map_err)?;
            result(py, a)
        })
    }

    /// The analysis of every row of `qs` (N, nq) at once, in parallel with the GIL
    /// released, four rows side by side (each row what `analyze` gives to rounding
    /// magnified by the conditions of A and of the two Λ, not bit for bit): a dict of
    /// arrays `ratios`, `lower_bounds`, `eig_o`, `eig_m` (N, m), `eq5_residual`,
    /// `lambda_bar_c_norm`, `a22_residual`, `singular` (N,) and, with `directions` (D, 3)
    /// world directions (nonzero, any length),
    /// `effective_masses` (N, D, 4): whole moving, whole pushed, mini moving, mini pushed
    /// (kg). `on_singular="raise"` names a singular row in a SingularError (the lowest,
    /// with any number of workers);
    /// `"nan"` fills its row with NaN and marks it in `singular`.
    #[pyo3(
        signature = (qs, directions=None, on_singular=false),
        text_signature = "(self, qs, directions=None, on_singular='raise')"
    )]
    fn analyze_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
        directions: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::args::on_singular)] on_singular: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            let nan_rows = on_singular;
            let model = &*self.model.model;
            let qs = batch_rows(qs, "qs", model.nq())?;
            // Each direction as given (the effective masses do not depend on its length):
            // each row's numbers are then those of `effective_masses(u)`, bit for bit.
            let dirs: Vec<Vector3<f64>> = match directions {
                None => Vec::new(),
                Some(d) => {
                    let d = batch_rows(d, "directions", 3)?;
                    (0..d.nrows())
                        .map(|i| {
                            let u = Vector3::new(d[(i, 0)], d[(i, 1)], d[(i, 2)]);
                            if u.iter().all(|x| *x == 0.0) {
                                Err(crate::errors::dim_err(format!(
                                    "directions: row {i} is the zero vector"
                                )))
                            } else {
                                Ok(u)
                            }
                        })
                        .collect::<PyResult<_>>()?
                }
            };
            let (rows, m, nd) = (qs.nrows(), self.dims.0, dirs.len());
            let proto = self.lock().0.clone();
            let width = proto.batch_width(nd);
            // Rows in parallel by groups of four (computed side by side), in blocks with a
            // check for Ctrl-C between them (the batches' one row loop).
            let out = crate::batch::output(py, None, &[rows, width])?;
            let (qsl, nq) = (qs.as_slice().expect("contiguous"), model.nq());
            let on_singular = if nan_rows {
                opspace::OnSingular::Nan
            } else {
                opspace::OnSingular::Raise
            };
            crate::batch::for_row_groups(
                py,
                &out,
                rows,
                4,
                16,
                || (proto.clone(), opspace::BatchData::new(model)),
                |(mm, batch): &mut (MacroMini, opspace::BatchData), r, n, dst| {
                    mm.analyze_batch(
                        model,
                        batch,
                        &qsl[r * nq..(r + n) * nq],
                        &dirs,
                        on_singular,
                        dst,
                    )
                    .map_err(|e| crate::batch::shift_row(e, r))
                },
            )?;
            let view = out.0.readonly();
            let buf = view
                .as_slice()
                .map_err(|e| crate::errors::dim_err(format!("the batch's output: {e}")))?;
            let col = |start: usize, len: usize| -> Vec<f64> {
                let mut v = Vec::with_capacity(rows * len);
                for r in 0..rows {
                    v.extend_from_slice(&buf[r * width + start..r * width + start + len]);
                }
                v
            };
            let arr2 = |start: usize, cols: usize| -> PyResult<Bound<'py, PyAny>> {
                Ok(numpy::PyArray1::from_vec(py, col(start, cols))
                    .reshape([rows, cols])?
                    .into_any())
            };
            let d = PyDict::new(py);
            d.set_item("ratios", arr2(0, m)?)?;
            d.set_item("lower_bounds", arr2(m, m)?)?;
            d.set_item("eig_o", arr2(2 * m, m)?)?;
            d.set_item("eig_m", arr2(3 * m, m)?)?;
            d.set_item("eq5_residual", numpy::PyArray1::from_vec(py, col(4 * m, 1)))?;
            d.set_item(
                "lambda_bar_c_norm",
                numpy::PyArray1::from_vec(py, col(4 * m + 1, 1)),
            )?;
            d.set_item(
                "a22_residual",
                numpy::PyArray1::from_vec(py, col(4 * m + 2, 1)),
            )?;
            let singular: Vec<bool> = col(4 * m + 3, 1).iter().map(|x| *x == 1.0).collect();
            d.set_item("singular", numpy::PyArray1::from_vec(py, singular))?;
            // With `directions` given (even none of them), the key is there: (N, D, 4).
            if directions.is_some() {
                let e =
                    numpy::PyArray1::from_vec(py, col(4 * m + 4, 4 * nd)).reshape([rows, nd, 4])?;
                d.set_item("effective_masses", e)?;
            }
            crate::convert::typed(d, "MacroMiniBatch")
        })
    }

    /// After `analyze`: `(whole_moving, whole_pushed, mini_moving, mini_pushed)` effective
    /// masses along the world direction.
    fn effective_masses(&self, direction: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64, f64)> {
        crate::errors::guard(|| {
            let u = vec1(direction, "direction", 3)?;
            let m = self
                .lock()
                .0
                .effective_masses(&Vector3::new(u[0], u[1], u[2]))
                .map_err(map_err)?;
            Ok((m[0], m[1], m[2], m[3]))
        })
    }

    /// Theorem 1 over `samples` random configurations within the limits (seeded): a
    /// dict with `samples, analyzed, singular, min_ratio, max_ratio, min_margin,
    /// max_eq5_residual` and `ratio_stats` (per direction `k`: `min, median, max,
    /// share_bound_tight`). The same numbers as `opspace inertia --samples`.
    #[pyo3(signature = (samples, seed=1))]
    fn sample_theorem1<'py>(
        &self,
        py: Python<'py>,
        samples: usize,
        #[pyo3(from_py_with = crate::args::seed)] seed: u64,
    ) -> PyResult<Bound<'py, PyAny>> {
        crate::errors::guard(|| {
            let mut rng = SmallRng::seed_from_u64(seed);
            let mut st = self.lock();
            let (inner, data) = &mut *st;
            // Ctrl-C is seen every 4,096 samples (the GIL is held: a signal handler's
            // exception is raised here).
            let mut signal: Option<PyErr> = None;
            let mut stop = || match py.check_signals() {
                Ok(()) => false,
                Err(e) => {
                    signal = Some(e);
                    true
                }
            };
            let s =
                inner.sample_theorem1_until(&self.model.model, data, samples, &mut rng, &mut stop);
            drop(st);
            if let Some(e) = signal {
                return Err(e);
            }
            let s = s.map_err(map_err)?;
            let d = PyDict::new(py);
            d.set_item("samples", s.samples)?;
            d.set_item("analyzed", s.analyzed)?;
            d.set_item("singular", s.singular)?;
            d.set_item("min_ratio", s.min_ratio)?;
            d.set_item("max_ratio", s.max_ratio)?;
            d.set_item("min_margin", s.min_margin)?;
            d.set_item("max_eq5_residual", s.max_eq5_residual)?;
            let per = s
                .ratio_stats
                .iter()
                .map(|r| {
                    let e = PyDict::new(py);
                    e.set_item("k", r.k)?;
                    e.set_item("min", r.min)?;
                    e.set_item("median", r.median)?;
                    e.set_item("max", r.max)?;
                    e.set_item("share_bound_tight", r.share_bound_tight)?;
                    crate::convert::typed(e, "RatioStatistics")
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("ratio_stats", per)?;
            crate::convert::typed(d, "Theorem1Statistics")
        })
    }
}

/// The macro/mini analysis of several operational points at once (the tasks stacked:
/// `m = Σ mᵢ`, each a pose, or a position with `position_only`) under one split whose
/// mini carries every frame: a dict with `lambda_o`, `lambda_m` (mini base axes),
/// `lambda_m_world`, `omega`, `lambda_bar_c`, `eig_o`, `eig_m`, `ratios`,
/// `lower_bounds` (Theorem 1, largest eigenvalue first), `lambda_bar_c_norm`,
/// `eq5_residual`, `a22_residual`. `q` has length `nq`. `regularization`: of both
/// Λ_O and Λ_m, None or `("damped", δ)`, as `MacroMini`'s.
#[pyfunction]
#[pyo3(signature = (model, q, frames, split, position_only=false, regularization=None))]
pub fn stacked_macro_mini<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: &Bound<'py, PyAny>,
    frames: Vec<String>,
    #[pyo3(from_py_with = crate::args::split)] split: PyBackedStr,
    #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
    regularization: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    crate::errors::guard(|| {
        let m = &*model.model;
        let q = vec1(q, "q", m.nq())?;
        let reg = crate::convert::regularization(regularization)?;
        opspace::control::check_macro_mini_regularization(reg)
            .map_err(|e| crate::errors::option_err(e.to_string()))?;
        let tasks = frames
            .iter()
            .map(|f| Ok(task(point(m, f, None)?, position_only)))
            .collect::<PyResult<Vec<_>>>()?;
        let mut mm = StackedMacroMini::new(m, &tasks, Split::Joint(split.to_string()))
            .map_err(map_err)?
            .with_regularization(reg);
        let mut data = Data::new(m);
        let a = mm.analyze(m, &mut data, &q).map_err(map_err)?;
        let d = PyDict::new(py);
        d.set_item("lambda_o", to_np2(py, &a.lambda_o))?;
        d.set_item("lambda_m", to_np2(py, &a.lambda_m))?;
        d.set_item("lambda_m_world", to_np2(py, &a.lambda_m_world))?;
        d.set_item("omega", to_np2(py, &a.omega))?;
        d.set_item("lambda_bar_c", to_np2(py, &a.lambda_bar_c))?;
        d.set_item("eig_o", to_np1(py, &a.eig_o))?;
        d.set_item("eig_m", to_np1(py, &a.eig_m))?;
        d.set_item("ratios", to_np1(py, &a.ratios))?;
        d.set_item("lower_bounds", to_np1(py, &a.lower_bounds))?;
        d.set_item("lambda_bar_c_norm", a.lambda_bar_c_norm)?;
        d.set_item("eq5_residual", a.eq5_residual)?;
        d.set_item("a22_residual", a.a22_residual)?;
        crate::convert::typed(d, "StackedMacroMini")
    })
}
