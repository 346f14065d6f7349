//! Conversions between Python objects and the library's slices and matrices: inputs are
//! any float array-like, converted once to contiguous float64 and checked (shape, NaN,
//! inf); outputs are new NumPy float64 arrays in C order (copies — nalgebra is
//! column-major, NumPy row-major).

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use opspace::control::Regularization;
use opspace::nalgebra::{Dim, Matrix, Matrix3, RawStorage};
use opspace::{Model, OpPoint, ReferenceFrame};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::{dim_err, map_err};

/// An `ArgumentTypeError` for an argument that NumPy cannot read as numbers (a dict, a
/// list of strings, ragged lists), with NumPy's reason.
fn not_numbers(py: Python<'_>, name: &str, e: PyErr) -> PyErr {
    crate::errors::type_err(format!(
        "argument '{name}' must be an array of numbers ({})",
        e.value(py)
    ))
}

/// An `ArgumentTypeError` for `None` where an array is expected (NumPy would read it as
/// one NaN, and the error would name a length of 1).
fn not_none(x: &Bound<'_, PyAny>, name: &str, what: &str) -> PyResult<()> {
    if x.is_none() {
        return Err(crate::errors::type_err(format!(
            "argument '{name}' must be {what}, not None"
        )));
    }
    Ok(())
}

/// What an array of NumPy dtype kind `kind` holds when it is not numbers `float64`
/// takes (`None` for numbers, and for objects, whose elements tell).
fn not_numbers_kind(kind: &str) -> Option<&'static str> {
    match kind {
        "c" => Some("complex numbers (pass numpy.real(x) if that is what is meant)"),
        "U" | "S" => Some("strings"),
        "b" => Some("booleans"),
        "M" | "m" => Some("dates or durations"),
        "V" => Some("raw bytes or records"),
        _ => None,
    }
}

/// What a masked array with masked entries is called in a refusal.
const MASKED: &str = "a masked array with masked entries (fill them first)";

/// `true` for a string or bytes, which NumPy would parse as numbers or read as a scalar.
fn is_text(x: &Bound<'_, PyAny>) -> bool {
    x.is_instance_of::<pyo3::types::PyString>() || x.is_instance_of::<pyo3::types::PyBytes>()
}

/// `x` as a contiguous float64 NumPy array of real numbers. Refused with an
/// `ArgumentTypeError` naming the argument, as numbers they are not: complex numbers
/// (whose imaginary part the conversion would drop, with no more than a warning),
/// strings (which NumPy would parse), booleans, dates and durations, raw bytes and
/// records, the same inside an object array (a pandas column of strings), and a masked
/// array with entries masked (the conversion would read the hidden values).
pub fn float64<'py>(x: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let py = x.py();
    let np = py.import("numpy")?;
    let refuse = |what: &str| {
        Err(crate::errors::type_err(format!(
            "argument '{name}' must be an array of real numbers, got {what}"
        )))
    };
    if is_text(x) {
        return refuse("a string");
    }
    let masked = np.getattr("ma")?;
    let masked_array = masked.getattr("MaskedArray")?;
    if x.is_instance_of::<pyo3::types::PyList>() || x.is_instance_of::<pyo3::types::PyTuple>() {
        // What NumPy's conversion of nested lists hides: booleans among numbers (read
        // as 1 and 0) and masked rows (their masks dropped).
        let boolean = np.getattr("bool_")?;
        if let Some(what) = hidden_in_lists(x, &np, &boolean, &masked, &masked_array, 0)? {
            return refuse(what);
        }
    } else {
        // A masked array, or an object whose `__array__` gives one: its mask, which
        // `asarray` drops.
        let any = if x.is_instance_of::<numpy::PyUntypedArray>() {
            Ok(x.clone())
        } else {
            np.call_method1("asanyarray", (x,))
        };
        if let Ok(any) = any {
            if any.is_instance(&masked_array)?
                && masked.call_method1("is_masked", (&any,))?.is_truthy()?
            {
                return refuse(MASKED);
            }
        }
    }
    let a = np
        .call_method1("asarray", (x,))
        .map_err(|e| not_numbers(py, name, e))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if let Some(what) = not_numbers_kind(&kind) {
        return refuse(what);
    }
    if kind == "O" {
        // Each element of an object array: a number, not one of the above (NumPy's
        // scalar types looked up once, not per element).
        let ty = |name: &str| np.getattr(name);
        let (complex, boolean) = (ty("complexfloating")?, ty("bool_")?);
        let (date, duration, array) = (ty("datetime64")?, ty("timedelta64")?, ty("ndarray")?);
        for item in a.call_method0("ravel")?.try_iter()? {
            let item = item?;
            let bad = if item.is_instance_of::<pyo3::types::PyComplex>()
                || item.is_instance(&complex)?
            {
                not_numbers_kind("c")
            } else if item.is_instance_of::<pyo3::types::PyString>()
                || item.is_instance_of::<pyo3::types::PyBytes>()
            {
                not_numbers_kind("U")
            } else if item.is_instance_of::<pyo3::types::PyBool>() || item.is_instance(&boolean)? {
                not_numbers_kind("b")
            } else if item.is_none() {
                Some("None (a missing value: fill it first)")
            } else if item.is_instance(&date)? || item.is_instance(&duration)? {
                not_numbers_kind("M")
            } else if item.is_instance(&array)? {
                // An array inside (a 0-d one, say): what its own kind says.
                let inner: String = item.getattr("dtype")?.getattr("kind")?.extract()?;
                if inner == "O" {
                    Some("nested objects")
                } else {
                    not_numbers_kind(&inner)
                }
            } else {
                None
            };
            if let Some(what) = bad {
                return refuse(what);
            }
        }
    }
    np.call_method1("ascontiguousarray", (a, "float64"))
        .map_err(|e| not_numbers(py, name, e))
}

/// What the nested lists or tuples `x` hold that their conversion to float64 would hide:
/// a boolean (read as 1 or 0) or a masked array with masked entries (its mask dropped);
/// `None` when nothing. Lists nested deeper than 32 are left to NumPy.
fn hidden_in_lists(
    x: &Bound<'_, PyAny>,
    np: &Bound<'_, PyAny>,
    boolean: &Bound<'_, PyAny>,
    masked: &Bound<'_, PyAny>,
    masked_array: &Bound<'_, PyAny>,
    depth: usize,
) -> PyResult<Option<&'static str>> {
    if depth > 32 {
        return Ok(None);
    }
    // The lists' and tuples' own iterators (the generic protocol costs twice as much).
    let items: Box<dyn Iterator<Item = Bound<'_, PyAny>>> =
        if let Ok(l) = x.cast::<pyo3::types::PyList>() {
            Box::new(l.iter())
        } else if let Ok(t) = x.cast::<pyo3::types::PyTuple>() {
            Box::new(t.iter())
        } else {
            return Ok(None);
        };
    for item in items {
        // Python floats and ints by their type alone (fast: most items are these).
        if item.is_exact_instance_of::<pyo3::types::PyFloat>() {
            continue;
        }
        if item.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(not_numbers_kind("b"));
        }
        if item.is_instance_of::<pyo3::types::PyInt>() {
            continue;
        }
        if item.is_instance_of::<pyo3::types::PyList>()
            || item.is_instance_of::<pyo3::types::PyTuple>()
        {
            if let Some(what) =
                hidden_in_lists(&item, np, boolean, masked, masked_array, depth + 1)?
            {
                return Ok(Some(what));
            }
        } else if item.is_instance(boolean)? {
            return Ok(not_numbers_kind("b"));
        } else {
            // An array or array-like row (a 0-d array, a pandas Series, a memoryview, an
            // object with `__array__`): its mask, and its dtype as NumPy reads it.
            let Ok(a) = np.call_method1("asanyarray", (&item,)) else {
                continue; // NumPy's own conversion names what it cannot read
            };
            if a.is_instance(masked_array)?
                && masked.call_method1("is_masked", (&a,))?.is_truthy()?
            {
                return Ok(Some(MASKED));
            }
            let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
            if kind == "b" {
                return Ok(not_numbers_kind("b"));
            }
        }
    }
    Ok(None)
}

/// A 1-D float64 vector from any array-like of numbers, length-checked.
pub fn vec1(x: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    not_none(x, name, &format!("an array of {n} numbers"))?;
    // SAFETY: a type check of a live object, with the GIL held.
    let exact = unsafe { numpy::npyffi::array::PyArray_CheckExact(x.py(), x.as_ptr()) } != 0;
    // A float64 array itself read directly; a subclass (a masked array) through
    // `float64`, which looks at what it hides.
    let direct = if exact {
        x.cast::<PyArray1<f64>>().ok()
    } else {
        None
    };
    let v: Vec<f64> = if let Some(a) = direct {
        if a.is_contiguous() {
            // SAFETY: the slice is copied at once, with the GIL held and no Rust borrow
            // of any array alive here, so nothing can write to it meanwhile. (This skips
            // rust-numpy's borrow registry, a shared table lookup per argument.)
            unsafe { a.as_slice() }
                .map_err(|e| dim_err(format!("argument '{name}': {e}")))?
                .to_vec()
        } else {
            a.readonly().as_array().to_vec()
        }
    } else {
        let np = x.py().import("numpy")?;
        let arr = float64(x, name)?;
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

/// The most numbers a batch's output may hold: 2²⁸ (2 GiB of float64) — ten million
/// rows of a nine-DoF Jacobian's 54, say. A larger batch is refused before anything is
/// allocated; split it into calls of fewer rows.
pub const MAX_BATCH_ELEMENTS: usize = 1 << 28;

/// `Ok` when an output of `shape` holds at most [`MAX_BATCH_ELEMENTS`] numbers.
pub fn check_batch_size(shape: &[usize]) -> PyResult<()> {
    let total = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d))
        .unwrap_or(usize::MAX);
    if total > MAX_BATCH_ELEMENTS {
        return Err(dim_err(format!(
            "a batch output of shape {shape:?} holds {total} numbers, more than the {MAX_BATCH_ELEMENTS} (2 GiB) a call may return; split the rows into several calls"
        )));
    }
    Ok(())
}

/// An (N, n) float64 array from any array-like, shape-checked.
pub fn mat2(x: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Array2<f64>> {
    not_none(x, name, &format!("an array of shape (N, {n})"))?;
    if is_text(x) {
        return Err(crate::errors::type_err(format!(
            "argument '{name}' must be an array of real numbers, got a string"
        )));
    }
    let wrong_shape = |shape: &[usize]| {
        dim_err(format!(
            "argument '{name}' must have shape (N, {n}), got {shape:?}"
        ))
    };
    let np = x.py().import("numpy")?;
    // The size is checked before anything is copied (a broadcast view of ten million
    // rows would otherwise be made contiguous first).
    if let Some(shape) = np
        .call_method1("shape", (x,))
        .ok()
        .and_then(|s| s.extract::<Vec<usize>>().ok())
    {
        // A scalar or a vector named by its own shape (`ascontiguousarray` makes a
        // scalar 1-D, whose shape would then be reported as [1]).
        if shape.is_empty() && x.extract::<f64>().is_err() {
            // Not an array and not a number either (a dict, a set, a generator).
            return Err(crate::errors::type_err(format!(
                "argument '{name}' must be an array of shape (N, {n}), got {}",
                x.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "another type".into())
            )));
        }
        if shape.len() != 2 {
            return Err(wrong_shape(&shape));
        }
        check_batch_size(&shape).map_err(|_| {
            dim_err(format!(
                "argument '{name}' of shape {shape:?} holds more than the {} numbers a batch may take; split it into several calls",
                MAX_BATCH_ELEMENTS
            ))
        })?;
    }
    let arr = float64(x, name)?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != n {
        return Err(wrong_shape(&shape));
    }
    let arr: PyReadonlyArray2<f64> = arr.extract()?;
    let a = arr.as_array().to_owned();
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        return Err(dim_err(format!(
            "argument '{name}' has a non-finite entry (NaN or inf) at row {}, column {}",
            i / n.max(1),
            i % n.max(1)
        )));
    }
    Ok(a)
}

/// A batch's rows: [`mat2`] with every entry also within ±[`opspace::MAX_INPUT`], as
/// each row's single call requires, the offending entry named by its batch argument,
/// row and column (not by the single call's argument).
pub fn batch_rows(x: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Array2<f64>> {
    let a = mat2(x, name, n)?;
    if let Some(i) = a.iter().position(|x| x.abs() > opspace::MAX_INPUT) {
        return Err(dim_err(format!(
            "argument '{name}' has an entry beyond ±{:e} at row {}, column {}",
            opspace::MAX_INPUT,
            i / n.max(1),
            i % n.max(1)
        )));
    }
    Ok(a)
}

/// A (3, 3) float64 matrix from any array-like.
pub fn mat3(x: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix3<f64>> {
    let r = float64(x, name)?;
    let shape: Vec<usize> = r.getattr("shape")?.extract()?;
    if shape != [3, 3] {
        return Err(dim_err(format!(
            "argument '{name}' must have shape (3, 3), got {shape:?}"
        )));
    }
    let r: PyReadonlyArray2<f64> = r.extract()?;
    let r = r.as_array();
    let m = Matrix3::from_fn(|i, j| r[(i, j)]);
    if m.iter().any(|x| !x.is_finite()) {
        return Err(dim_err(format!(
            "argument '{name}' has a non-finite entry (NaN or inf)"
        )));
    }
    Ok(m)
}

/// A new C-order NumPy array holding any nalgebra matrix (or view).
pub fn to_np2<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    let arr = PyArray2::<f64>::zeros(py, [r, c], false);
    // SAFETY: the array was just created here, is contiguous and not shared yet.
    let dst = unsafe { arr.as_slice_mut() }.expect("a new array is contiguous");
    for i in 0..r {
        for j in 0..c {
            dst[i * c + j] = m[(i, j)];
        }
    }
    arr
}

/// A new NumPy vector.
pub fn to_np1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// The `reference` keyword.
pub fn reference(name: &str) -> PyResult<ReferenceFrame> {
    match name {
        "world_aligned" | "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        "local" => Ok(ReferenceFrame::Local),
        "world" => Ok(ReferenceFrame::World),
        other => Err(crate::errors::option_err(format!(
            "reference must be 'world_aligned', 'local_world_aligned' (the same), 'local' or 'world', got '{other}'"
        ))),
    }
}

/// An operational point: a frame by name plus an optional offset in its axes.
pub fn point(model: &Model, frame: &str, offset: Option<&Bound<'_, PyAny>>) -> PyResult<OpPoint> {
    let o = match offset {
        Some(o) => vec1(o, "offset", 3)?,
        None => vec![0.0; 3],
    };
    model.op_point(frame, [o[0], o[1], o[2]]).map_err(map_err)
}

/// A JSON value (a typed summary serialized by serde) as Python objects: objects as
/// dicts, arrays as lists, numbers as floats or ints, `null` as `None`.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match n.as_i64() {
            Some(i) if n.is_i64() => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A `Λ` regularization as Python writes it (`regularization`'s inverse, for pickles).
pub fn regularization_to_py<'py>(
    py: Python<'py>,
    r: &Regularization,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(match *r {
        Regularization::Damped { delta } => ("damped", delta).into_pyobject(py)?.into_any(),
        Regularization::Truncated { rel_tol } => {
            ("truncated", rel_tol).into_pyobject(py)?.into_any()
        }
        Regularization::Selective { threshold } => {
            ("selective", threshold).into_pyobject(py)?.into_any()
        }
        Regularization::None { .. } => py.None().into_bound(py),
    })
}

/// A `Λ` regularization from Python: `None`, `("damped", delta)`,
/// `("selective", threshold)` or `("truncated", rel_tol)`.
pub fn regularization(x: Option<&Bound<'_, PyAny>>) -> PyResult<Regularization> {
    let Some(x) = x.filter(|x| !x.is_none()) else {
        return Ok(Regularization::default());
    };
    let bad = || {
        crate::errors::option_err(format!(
            "regularization must be None, ('damped', delta), ('selective', threshold) or ('truncated', rel_tol), got {x}"
        ))
    };
    let (kind, value): (String, Bound<'_, PyAny>) = x.extract().map_err(|_| bad())?;
    // A real number: not a bool, nor a complex one read as its real part.
    let value = real(&value, "regularization").map_err(|_| bad())?;
    let r = match kind.as_str() {
        "damped" => Regularization::Damped { delta: value },
        "truncated" => Regularization::Truncated { rel_tol: value },
        "selective" => Regularization::Selective { threshold: value },
        _ => return Err(bad()),
    };
    r.check()
        .map_err(|e| crate::errors::option_err(e.to_string()))?;
    Ok(r)
}

/// Velocity indices from a sequence of joint names (a one-axis joint's name, or a
/// velocity coordinate's, `"root_joint.wz"`) or indices (`idx_v`), in any mix.
pub fn joint_indices(model: &Model, x: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if x.extract::<String>().is_ok() {
        return Err(crate::errors::type_err(
            "joints must be a sequence of joint names or velocity indices, not one string",
        ));
    }
    let items: Vec<Bound<'_, PyAny>> = x
        .try_iter()
        .map_err(|_| {
            crate::errors::type_err("joints must be a sequence of joint names or velocity indices")
        })?
        .collect::<PyResult<_>>()?;
    items
        .iter()
        .map(|it| {
            if let Ok(name) = it.extract::<String>() {
                model.idx_v(&name).map_err(map_err)
            } else if let Ok(k) = it.extract::<usize>() {
                Ok(k)
            } else {
                Err(crate::errors::type_err(format!(
                    "joints: {it} is neither a joint name nor a velocity index"
                )))
            }
        })
        .collect()
}

/// `on_singular` of the batches: `"raise"` (false) or `"nan"` (true).
pub fn on_singular(x: &str) -> PyResult<bool> {
    match x {
        "raise" => Ok(false),
        "nan" => Ok(true),
        other => Err(crate::errors::option_err(format!(
            "on_singular must be 'raise' or 'nan', got '{other}'"
        ))),
    }
}

/// `d` as the typed result `opspace.types.<name>` (a `dict` subclass whose keys are also
/// attributes): mapping access (`r["ratios"]`, `dict(r)`, `**r`) as before, attribute
/// access (`r.ratios`) besides.
pub fn typed<'py>(d: Bound<'py, PyDict>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let py = d.py();
    py.import("opspace.types")?.getattr(name)?.call1((d,))
}

/// The refusal of `x` for the argument `name`, which must be `what`.
pub(crate) fn refuse(x: &Bound<'_, PyAny>, name: &str, what: &str) -> PyErr {
    let got = x
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    crate::errors::type_err(format!("argument '{name}' must be {what}, got {got}"))
}

/// A real number for the scalar argument `name`: a float, an int, or a NumPy real or
/// integer scalar (or 0-d array), or any other object with `__float__` but a bool, a
/// complex number (NumPy's converts to its real part with a mere warning) or a NumPy
/// array of another kind. Anything else is an `ArgumentTypeError` naming `name`.
pub(crate) fn real(x: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    const WHAT: &str = "a real number (float or int)";
    if let Ok(f) = x.cast::<pyo3::types::PyFloat>() {
        return Ok(f.value());
    }
    if x.is_instance_of::<pyo3::types::PyBool>() {
        return Err(refuse(x, name, WHAT));
    }
    if let Ok(dtype) = x.getattr("dtype") {
        // A NumPy scalar or array: only a real or integer one of no dimension.
        let kind: Option<pyo3::pybacked::PyBackedStr> =
            dtype.getattr("kind").and_then(|k| k.extract()).ok();
        let ndim: usize = x.getattr("ndim").and_then(|n| n.extract()).unwrap_or(1);
        if !matches!(kind.as_deref(), Some("f" | "i" | "u")) || ndim != 0 {
            return Err(refuse(x, name, WHAT));
        }
    }
    if x.hasattr("imag").unwrap_or(false) && !x.is_instance_of::<pyo3::types::PyInt>() {
        // A complex number of another library (or a real-valued object that has one).
        let imag: f64 = x
            .getattr("imag")
            .and_then(|i| i.extract())
            .map_err(|e| conversion(e, x, name, WHAT))?;
        if imag != 0.0 {
            return Err(refuse(x, name, WHAT));
        }
    }
    x.extract::<f64>().map_err(|e| conversion(e, x, name, WHAT))
}

/// A failed conversion of `x` as the refusal naming `name`; any other exception raised
/// on the way (a `KeyboardInterrupt`, a `MemoryError` in an object's `__float__`) as it
/// is.
fn conversion(e: PyErr, x: &Bound<'_, PyAny>, name: &str, what: &str) -> PyErr {
    let py = x.py();
    let failed = [
        py.get_type::<pyo3::exceptions::PyTypeError>(),
        py.get_type::<pyo3::exceptions::PyValueError>(),
        py.get_type::<pyo3::exceptions::PyOverflowError>(),
        py.get_type::<pyo3::exceptions::PyAttributeError>(),
    ];
    if failed.iter().any(|t| e.is_instance(py, t)) {
        refuse(x, name, what)
    } else {
        e
    }
}
