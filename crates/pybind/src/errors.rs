//! The exception hierarchy (`opspace.Error` and its subclasses) and the mapping of
//! every Rust error onto it: no Rust error reaches Python as anything else.

use opspace::sim::SimError;
use pyo3::exceptions::{PyException, PyLookupError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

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
    "A model description problem (URDF or MJCF); the message names the element."
);
pyo3::create_exception!(
    opspace,
    ModelWarning,
    pyo3::exceptions::PyUserWarning,
    "A problem found while loading a model that did not prevent it (Model.warnings lists them)."
);
pyo3::create_exception!(
    opspace,
    SingularError,
    Error,
    "A singular mass matrix or operational-space task."
);

pyo3::create_exception!(
    opspace,
    InfeasibleError,
    Error,
    "The limits a controller keeps cannot all be met at this state; the message names the limit (Controller.fallback gives a torque to send instead)."
);

/// `DimensionError(Error, ValueError)` and `UnknownNameError(Error, LookupError)`, made
/// at import (two bases, which `create_exception!` cannot express).
static DIMENSION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static UNKNOWN_NAME_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static ASSUMPTION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static OPTION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static KEY_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static TYPE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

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

/// Adds the exception types to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("UrdfError", py.get_type::<UrdfError>())?;
    m.add("SingularError", py.get_type::<SingularError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("ModelWarning", py.get_type::<ModelWarning>())?;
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
    let assumption = derived(
        py,
        "AssumptionError",
        "The model or task does not meet an analysis's assumptions (the macro/mini \
         analysis: n_M >= 1, n_m >= m, a serial macro/mini chain carrying the point).",
        py.get_type::<PyValueError>(),
    )?;
    let option = derived(
        py,
        "OptionError",
        "An option or argument value outside its allowed set or range (a bad gain, \
         regularization, policy name or recipe).",
        py.get_type::<PyValueError>(),
    )?;
    let key = derived(
        py,
        "ResultKeyError",
        "A key that a result mapping does not have.",
        py.get_type::<pyo3::exceptions::PyKeyError>(),
    )?;
    let typ = derived(
        py,
        "ArgumentTypeError",
        "An argument of the wrong type (a number where a name is expected, ...).",
        py.get_type::<pyo3::exceptions::PyTypeError>(),
    )?;
    m.add("DimensionError", dim.bind(py))?;
    m.add("UnknownNameError", unk.bind(py))?;
    m.add("AssumptionError", assumption.bind(py))?;
    m.add("OptionError", option.bind(py))?;
    m.add("ResultKeyError", key.bind(py))?;
    m.add("ArgumentTypeError", typ.bind(py))?;
    let _ = DIMENSION_ERROR.set(py, dim);
    let _ = UNKNOWN_NAME_ERROR.set(py, unk);
    let _ = ASSUMPTION_ERROR.set(py, assumption);
    let _ = OPTION_ERROR.set(py, option);
    let _ = KEY_ERROR.set(py, key);
    let _ = TYPE_ERROR.set(py, typ);
    Ok(())
}

fn raise(py: Python<'_>, cell: &PyOnceLock<Py<PyType>>, msg: String) -> PyErr {
    match cell.get(py) {
        Some(t) => PyErr::from_type(t.bind(py).clone(), msg),
        None => Error::new_err(msg),
    }
}

/// A library error as the matching Python exception.
pub fn map_err(e: opspace::Error) -> PyErr {
    map_err_at(e, None)
}

/// The error of row `row` of a batch call: the same exception, its message prefixed
/// with the row.
pub fn map_row_err((row, e): (usize, opspace::Error)) -> PyErr {
    map_err_at(e, Some(row))
}

/// The Rust spellings that library messages may hold, and what a Python caller writes
/// instead.
const PYTHON_NAMES: &[(&str, &str)] = &[
    (
        "use Regularization::Damped, Selective or Truncated",
        "pass regularization=('damped', δ), ('selective', threshold) or ('truncated', rel_tol), or choose another frame or position_only=True",
    ),
    ("call MacroMini::analyze first", "call MacroMini.analyze first"),
    (
        "(choose MimicPolicy::Independent or Lock)",
        "(pass mimic='independent' or mimic='lock')",
    ),
    ("locked joints: pattern", "locked_joints: pattern"),
    ("kept joints: pattern", "keep_joints: pattern"),
    ("Regularization::Damped", "regularization=('damped', δ)"),
    ("Regularization::Truncated", "regularization=('truncated', rel_tol)"),
    ("Regularization::Selective", "regularization=('selective', threshold)"),
];

/// `msg` with the Rust spellings of [`PYTHON_NAMES`] in their Python form.
fn pythonize(mut msg: String) -> String {
    for (rust, python) in PYTHON_NAMES {
        if msg.contains(rust) {
            msg = msg.replace(rust, python);
        }
    }
    msg
}

fn map_err_at(e: opspace::Error, row: Option<usize>) -> PyErr {
    if let opspace::Error::InRow { row, source } = e {
        return map_err_at(*source, Some(row));
    }
    Python::attach(|py| {
        let msg = pythonize(match row {
            Some(r) => format!("row {r}: {e}"),
            None => e.to_string(),
        });
        match e {
            opspace::Error::Dimension { .. } | opspace::Error::NonFinite { .. } => {
                raise(py, &DIMENSION_ERROR, msg)
            }
            opspace::Error::UnknownName { .. } | opspace::Error::NoMatch { .. } => {
                raise(py, &UNKNOWN_NAME_ERROR, msg)
            }
            opspace::Error::Assumption { .. } => raise(py, &ASSUMPTION_ERROR, msg),
            opspace::Error::Singular { .. } => SingularError::new_err(msg),
            opspace::Error::Infeasible { .. } => InfeasibleError::new_err(msg),
            // A value outside its allowed set or range (a gain, an index, a
            // (cos θ, sin θ) pair off unit norm, ...), or a call made too early.
            opspace::Error::InvalidState { .. } => raise(py, &OPTION_ERROR, msg),
            _ => UrdfError::new_err(msg),
        }
    })
}

/// A testbed error as the matching Python exception.
pub fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Model(e) => map_err(e),
        SimError::Dimension { .. } => dim_err(e.to_string()),
        SimError::Option { .. } => option_err(e.to_string()),
        _ => Error::new_err(e.to_string()),
    }
}

/// `OptionError(msg)` (an `opspace.Error` and a `ValueError`).
pub fn option_err(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| raise(py, &OPTION_ERROR, msg.into()))
}

/// `ResultKeyError(key)` (an `opspace.Error` and a `KeyError`).
pub fn key_err(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| raise(py, &KEY_ERROR, msg.into()))
}

/// `ArgumentTypeError(msg)` (an `opspace.Error` and a `TypeError`).
pub fn type_err(msg: impl Into<String>) -> PyErr {
    Python::attach(|py| raise(py, &TYPE_ERROR, msg.into()))
}

/// `DimensionError(msg)`.
pub fn dim_err(msg: String) -> PyErr {
    Python::attach(|py| raise(py, &DIMENSION_ERROR, msg))
}

/// Runs the body of a Python entry point, turning a Rust panic — a bug, should one ever
/// happen — into `opspace.Error` instead of pyo3's `PanicException` (which derives from
/// `BaseException` and escapes `except Exception`).
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(Error::new_err(format!(
                "internal error in opspace (please report it): {what}"
            )))
        }
    }
}

/// A deliberate panic inside an entry point, for the test that no panic reaches Python
/// as `PanicException`.
#[pyfunction]
pub fn _internal_panic_for_tests() -> PyResult<()> {
    guard(|| panic!("a deliberate panic"))
}

/// Issues a `DeprecationWarning` with `msg` (naming the new spelling) at the caller's
/// line.
pub fn deprecated(py: Python<'_>, msg: &std::ffi::CStr) -> PyResult<()> {
    let cat = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    PyErr::warn(py, &cat, msg, 1)
}

/// Issues each of `model`'s load warnings, and a structural singularity of its mass
/// matrix (`opspace::cholesky::structural_singularity`), as an `opspace.ModelWarning`.
pub fn warn_model(py: Python<'_>, model: &opspace::Model) -> PyResult<()> {
    let cat = py.get_type::<ModelWarning>();
    let singular = opspace::cholesky::structural_singularity(model);
    for w in model.warnings().iter().chain(singular.as_ref()) {
        let msg = std::ffi::CString::new(w.replace('\0', " ")).unwrap_or_default();
        // Level 1: the line that called the loader (a native call has no frame of
        // its own; 2 was its caller's caller, `sys:1` at a script's top level).
        PyErr::warn(py, &cat, &msg, 1)?;
    }
    Ok(())
}
