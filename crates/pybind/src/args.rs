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
