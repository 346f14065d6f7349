//! Scalar arguments (names, flags, counts) taken by their own extractors
//! (`#[pyo3(from_py_with = args::frame)]`), so that a value of the wrong type is an
//! `opspace.ArgumentTypeError` naming the argument, as an array of the wrong type is,
//! and not the bare `TypeError` or `OverflowError` of pyo3's built-in conversion.

use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;

use crate::errors::type_err;

/// The refusal of `x` for the argument `name`, which must be `what`.
fn refuse(x: &Bound<'_, PyAny>, name: &str, what: &str) -> PyErr {
    let got = x
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    type_err(format!("argument '{name}' must be {what}, got {got}"))
}

/// One extractor per argument name: `$f(x)` is `x` as `$ty`, or the refusal naming
/// `$name`.
macro_rules! extractors {
    ($($f:ident: $ty:ty = $name:literal, $what:literal;)*) => {$(
        #[doc = concat!("The argument `", $name, "`: ", $what, ".")]
        pub fn $f(x: &Bound<'_, PyAny>) -> PyResult<$ty> {
            x.extract::<$ty>().map_err(|_| refuse(x, $name, $what))
        }
    )*};
}

extractors! {
    frame: PyBackedStr = "frame", "a frame's name (str)";
    split: PyBackedStr = "split", "a joint's name (str)";
    position_only: bool = "position_only", "a bool";
    seed: u64 = "seed", "an integer in [0, 2⁶⁴)";
    count_opt: Option<usize> = "count", "a non-negative integer or None";
}

/// The argument `on_singular`: `'raise'` (`false`) or `'nan'` (`true`: a singular row is
/// filled with NaN); another string is an `OptionError`.
pub fn on_singular(x: &Bound<'_, PyAny>) -> PyResult<bool> {
    let s: PyBackedStr = x
        .extract()
        .map_err(|_| refuse(x, "on_singular", "'raise' or 'nan' (str)"))?;
    crate::convert::on_singular(&s)
}

/// The argument `reference`: the frame a Jacobian is expressed in
/// ([`crate::convert::reference`]'s names); another string is an `OptionError`.
pub fn reference(x: &Bound<'_, PyAny>) -> PyResult<opspace::ReferenceFrame> {
    let s: PyBackedStr = x.extract().map_err(|_| {
        refuse(
            x,
            "reference",
            "'world_aligned', 'local_world_aligned', 'local' or 'world' (str)",
        )
    })?;
    crate::convert::reference(&s)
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
        let kind: Option<PyBackedStr> = dtype.getattr("kind").and_then(|k| k.extract()).ok();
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

/// One extractor per real argument's name (`$f(x)`: [`real`]), and for an optional one
/// (`$opt(x)`: `None` or [`real`]).
macro_rules! reals {
    ($($f:ident),* ; $($opt:ident = $name:literal),*) => {
        $(
            #[doc = concat!("The argument `", stringify!($f), "`: a real number.")]
            pub fn $f(x: &Bound<'_, PyAny>) -> PyResult<f64> {
                real(x, stringify!($f))
            }
        )*
        $(
            #[doc = concat!("The argument `", $name, "`: a real number or None.")]
            pub fn $opt(x: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
                if x.is_none() {
                    return Ok(None);
                }
                real(x, $name).map(Some)
            }
        )*
    };
}

reals! {
    acceleration, amplitude, dt, duration, force, friction, gain, ground_height,
    half_length, half_width, influence, k_d, kc, kp, kv, macro_armature, margin, mass,
    max_normal_force, min_normal_force, omega, orientation, position, restitution, time,
    weight;
    braking_opt = "braking", damping_opt = "damping", duration_opt = "duration",
    limits_dt_opt = "limits_dt", limits_margin_opt = "limits_margin"
}

/// The argument `gains`: a pair `(kp, kd)` of real numbers (a tuple or a list).
pub fn gains(x: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    const WHAT: &str = "a pair (kp, kd) of real numbers";
    let items: Vec<Bound<'_, PyAny>> = if x.is_instance_of::<pyo3::types::PyTuple>()
        || x.is_instance_of::<pyo3::types::PyList>()
    {
        x.try_iter()?.collect::<PyResult<_>>()?
    } else {
        return Err(refuse(x, "gains", WHAT));
    };
    match items.as_slice() {
        [kp, kd] => Ok((real(kp, "gains")?, real(kd, "gains")?)),
        _ => Err(refuse(x, "gains", WHAT)),
    }
}
