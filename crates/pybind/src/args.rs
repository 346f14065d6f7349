//! Scalar arguments (names, flags, counts) taken by their own extractors
//! (`#[pyo3(from_py_with = args::frame)]`), so that a value of the wrong type is an
//! `opspace.ArgumentTypeError` naming the argument, as an array of the wrong type is,
//! and not the bare `TypeError` or `OverflowError` of pyo3's built-in conversion.

use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;

use crate::convert::{real, refuse};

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
