//! Reading attribute values: numbers and vectors (finite, within bounds), and the
//! orientations of MJCF's spatial frames (`quat`, `axisangle`, `euler`, `xyaxes`,
//! `zaxis`) under the `<compiler>`'s `angle` and `eulerseq`.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::tree::{parse_error, Element};
use crate::error::{Error, Result};

/// The largest magnitude accepted in a number of the file (lengths, masses, gains, …;
/// the model's own checks bound masses, inertias and lengths further). Files use up to
/// 1e11 for a "locked" joint's damping.
pub(crate) const MAX_VALUE: f64 = 1e15;

/// The `<compiler>` settings that change how numbers are read.
#[derive(Debug, Clone)]
pub(crate) struct Units {
    /// `angle="degree"` (MJCF's default): angles in the file are degrees.
    pub degrees: bool,
    /// `eulerseq`: the three axes (0, 1, 2) and whether each rotates with the frame
    /// (lower case, intrinsic) or stays fixed (upper case, extrinsic).
    pub eulerseq: [(usize, bool); 3],
}

impl Default for Units {
    fn default() -> Self {
        Self {
            degrees: true,
            eulerseq: [(0, true), (1, true), (2, true)],
        }
    }
}

impl Units {
    /// An angle of the file in radians.
    pub fn angle(&self, x: f64) -> f64 {
        if self.degrees {
            x.to_radians()
        } else {
            x
        }
    }
}

/// The error of attribute `attr` of `el`.
pub(crate) fn bad(el: &Element, attr: &str, why: impl std::fmt::Display) -> Error {
    parse_error(
        &el.file,
        el.line,
        format!("{}: attribute '{attr}' {why}", el.describe()),
    )
}

/// The numbers of attribute value `text`, each finite and within ±[`MAX_VALUE`], at
/// most 64.
pub(crate) fn numbers(el: &Element, attr: &str, text: &str) -> Result<Vec<f64>> {
    numbers_at_most(el, attr, text, 64)
}

/// [`numbers`] for a vector of the model's size (a keyframe's `qpos`): at most a million.
pub(crate) fn numbers_any(el: &Element, attr: &str, text: &str) -> Result<Vec<f64>> {
    numbers_at_most(el, attr, text, 1_000_000)
}

fn numbers_at_most(el: &Element, attr: &str, text: &str, cap: usize) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for tok in text.split_ascii_whitespace() {
        let x: f64 = tok
            .parse()
            .map_err(|_| bad(el, attr, format!("holds '{tok}', not a number")))?;
        if !(x.is_finite() && x.abs() <= MAX_VALUE) {
            return Err(bad(
                el,
                attr,
                format!("holds {tok}, not a finite value within ±{MAX_VALUE:e}"),
            ));
        }
        out.push(x);
        if out.len() > cap {
            return Err(bad(el, attr, format!("holds more than {cap} numbers")));
        }
    }
    Ok(out)
}

/// Exactly `N` numbers.
pub(crate) fn fixed<const N: usize>(el: &Element, attr: &str, text: &str) -> Result<[f64; N]> {
    let v = numbers(el, attr, text)?;
    v.as_slice()
        .try_into()
        .map_err(|_| bad(el, attr, format!("holds {} numbers, expected {N}", v.len())))
}

/// A 3-vector.
pub(crate) fn vec3(el: &Element, attr: &str, text: &str) -> Result<Vector3<f64>> {
    Ok(Vector3::from(fixed::<3>(el, attr, text)?))
}

/// One number.
pub(crate) fn number(el: &Element, attr: &str, text: &str) -> Result<f64> {
    Ok(fixed::<1>(el, attr, text)?[0])
}

/// `true`/`false` (MJCF's booleans), or `auto` as `None`.
pub(crate) fn tristate(el: &Element, attr: &str, text: &str) -> Result<Option<bool>> {
    match text.trim() {
        "true" => Ok(Some(true)),
        "false" => Ok(Some(false)),
        "auto" => Ok(None),
        other => Err(bad(
            el,
            attr,
            format!("is '{other}', not true, false or auto"),
        )),
    }
}

/// The rotation of a frame given by whichever of `quat`, `axisangle`, `euler`, `xyaxes`
/// and `zaxis` `get` finds (at most one; the identity when none).
pub(crate) fn orientation<'a>(
    el: &Element,
    units: &Units,
    get: impl Fn(&str) -> Option<&'a str>,
) -> Result<Matrix3<f64>> {
    let given: Vec<&str> = ["quat", "axisangle", "euler", "xyaxes", "zaxis"]
        .into_iter()
        .filter(|a| get(a).is_some())
        .collect();
    if given.len() > 1 {
        return Err(bad(
            el,
            given[1],
            format!(
                "is given with '{}': a frame takes one orientation",
                given[0]
            ),
        ));
    }
    let Some(&which) = given.first() else {
        return Ok(Matrix3::identity());
    };
    let text = get(which).unwrap_or_default();
    let rot = match which {
        "quat" => {
            let [w, x, y, z] = fixed::<4>(el, which, text)?;
            let n = (w * w + x * x + y * y + z * z).sqrt();
            if n < 1e-10 {
                return Err(bad(el, which, "is a zero quaternion"));
            }
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
                .to_rotation_matrix()
                .into_inner()
        }
        "axisangle" => {
            let [x, y, z, a] = fixed::<4>(el, which, text)?;
            let axis = Vector3::new(x, y, z);
            if axis.norm() < 1e-10 {
                return Err(bad(el, which, "has a zero axis"));
            }
            crate::math::spatial::axis_angle(&axis.normalize(), units.angle(a))
        }
        "euler" => {
            let e = fixed::<3>(el, which, text)?;
            let mut r = Matrix3::identity();
            for (k, &(axis, intrinsic)) in units.eulerseq.iter().enumerate() {
                let rk =
                    crate::math::spatial::axis_angle(&Vector3::ith(axis, 1.0), units.angle(e[k]));
                r = if intrinsic { r * rk } else { rk * r };
            }
            r
        }
        "xyaxes" => {
            let v = fixed::<6>(el, which, text)?;
            let x = Vector3::new(v[0], v[1], v[2]);
            let y = Vector3::new(v[3], v[4], v[5]);
            if x.norm() < 1e-10 {
                return Err(bad(el, which, "has a zero x axis"));
            }
            let x = x.normalize();
            let y = y - x * x.dot(&y);
            if y.norm() < 1e-10 {
                return Err(bad(el, which, "has a y axis parallel to its x axis"));
            }
            let y = y.normalize();
            Matrix3::from_columns(&[x, y, x.cross(&y)])
        }
        _ => {
            let z = vec3(el, which, text)?;
            if z.norm() < 1e-10 {
                return Err(bad(el, which, "is a zero vector"));
            }
            crate::model::topology::align_z_to(&z.normalize())
        }
    };
    Ok(rot)
}

/// The `eulerseq` setting: three of `xyzXYZ`.
pub(crate) fn eulerseq(el: &Element, text: &str) -> Result<[(usize, bool); 3]> {
    let chars: Vec<char> = text.trim().chars().collect();
    let parse = |c: char| match c {
        'x' => Some((0, true)),
        'y' => Some((1, true)),
        'z' => Some((2, true)),
        'X' => Some((0, false)),
        'Y' => Some((1, false)),
        'Z' => Some((2, false)),
        _ => None,
    };
    match chars.as_slice() {
        [a, b, c] => match (parse(*a), parse(*b), parse(*c)) {
            (Some(a), Some(b), Some(c)) => Ok([a, b, c]),
            _ => Err(bad(
                el,
                "eulerseq",
                format!("is '{text}', not three of xyzXYZ"),
            )),
        },
        _ => Err(bad(
            el,
            "eulerseq",
            format!("is '{text}', not three of xyzXYZ"),
        )),
    }
}

/// A rigid placement (rotation, position).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pose {
    pub rot: Matrix3<f64>,
    pub pos: Vector3<f64>,
}

impl Pose {
    pub fn identity() -> Pose {
        Pose {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }
    pub fn then(&self, o: &Pose) -> Pose {
        Pose {
            rot: self.rot * o.rot,
            pos: self.pos + self.rot * o.pos,
        }
    }
    pub fn translation(p: Vector3<f64>) -> Pose {
        Pose {
            rot: Matrix3::identity(),
            pos: p,
        }
    }
}
