//! The operational-space methods of `opspace.Model` (`task_inertia`,
//! `operational_space`, `effective_mass`, `inertia_ellipsoid`), on the task workspaces
//! of `crate::task_cache`.

use numpy::{PyArray1, PyArray2};
use opspace::control::{InertiaBlock, LambdaRoute, OpSpace, Regularization, StackedOpSpace};
use opspace::{Data, Model, OpPoint};
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;

use crate::convert::{point, regularization, to_np1, to_np2, vec1};
use crate::errors::map_err;
use crate::model::PyModel;
use crate::opset::PyOpSet;

/// The `route` argument of a stacked Λ.
fn lambda_route(route: &str) -> PyResult<LambdaRoute> {
    match route {
        "auto" => Ok(LambdaRoute::Auto),
        "sparse" => Ok(LambdaRoute::SparseFactor),
        "propagators" => Ok(LambdaRoute::Propagators),
        _ => Err(crate::errors::option_err(format!(
            "route must be 'auto', 'sparse' or 'propagators', got '{route}'"
        ))),
    }
}

/// A frame argument: one name, or several (a stacked task).
pub enum Frames {
    One(String),
    Many(Vec<String>),
}

impl Frames {
    pub fn from_py(x: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = x.extract::<String>() {
            return Ok(Frames::One(s));
        }
        let v: Vec<String> = x
            .extract()
            .map_err(|_| crate::errors::type_err("frame must be a name or a sequence of names"))?;
        if v.is_empty() {
            return Err(crate::errors::dim_err(
                "frame: a stacked task needs at least one frame".into(),
            ));
        }
        Ok(Frames::Many(v))
    }
}

/// The points of a stacked task: each frame with its offset (`offsets`: None, or one
/// 3-vector per frame).
pub fn stacked_points(
    model: &Model,
    frames: &[String],
    offsets: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<OpPoint>> {
    let offs: Vec<Option<Bound<'_, PyAny>>> = match offsets.filter(|o| !o.is_none()) {
        None => vec![None; frames.len()],
        Some(o) => {
            let list: Vec<Bound<'_, PyAny>> = o.try_iter()?.collect::<PyResult<_>>()?;
            if list.len() != frames.len() {
                return Err(crate::errors::dim_err(format!(
                    "argument 'offset' must hold one offset per frame ({}), got {}",
                    frames.len(),
                    list.len()
                )));
            }
            list.into_iter().map(Some).collect()
        }
    };
    frames
        .iter()
        .zip(&offs)
        .map(|(f, o)| point(model, f, o.as_ref()))
        .collect()
}

/// The `operational_space` dict of a computed stacked task.
pub fn stacked_dict(data: &Data, os: &StackedOpSpace) -> PyOpSet {
    PyOpSet::pack(
        data.mass_matrix(),
        os.jacobian(),
        &os.lambda(),
        os.jbar(),
        os.null_space_transpose(),
        [
            os.bias().as_slice(),
            os.gravity_forces().as_slice(),
            os.jdot_qdot(),
            os.mu(),
            os.p(),
        ],
    )
}

/// Principal values and axes of an inertia block, as NumPy arrays.
type Ellipsoid<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// The `operational_space` dict of a computed task.
pub fn set_dict(data: &Data, os: &OpSpace) -> PyOpSet {
    PyOpSet::pack(
        data.mass_matrix(),
        os.jacobian(),
        &os.lambda(),
        os.jbar(),
        os.null_space_transpose(),
        [
            os.bias().as_slice(),
            os.gravity_forces().as_slice(),
            os.jdot_qdot(),
            os.mu(),
            os.p(),
        ],
    )
}

#[pymethods]
impl PyModel {
    /// Λ = (J A⁻¹ Jᵀ)⁻¹ at `frame` (kg on linear rows, kg·m² on angular rows): (6, 6),
    /// or (3, 3) with position_only=True. `offset`: the point in `frame`'s axes (m).
    /// A list of frames stacks their tasks into one (m = Σ mᵢ: both hands of a humanoid
    /// give (12, 12), coupled), with `offset` None or one per frame.
    /// `regularization`: None (a singular task raises SingularError), ("damped", δ):
    /// Λ = (Λ⁻¹ + δ²I)⁻¹, ("selective", threshold): only the directions whose Λ⁻¹
    /// eigenvalue is below threshold·max are damped (bounded, the others exact), or
    /// ("truncated", rel_tol): directions whose Λ⁻¹ eigenvalue is
    /// below rel_tol·max get zero inertia.
    /// `route` (a stack): "auto" (the default: the cheaper of the two by operation count),
    /// "sparse" (the tree-sparse factor of A) or "propagators" (extended force
    /// propagators, no A formed); a single frame given with a route other than "auto" is
    /// taken as a stack of one.
    #[pyo3(signature = (q, frame, position_only=false, offset=None, regularization=None, route="auto"))]
    #[allow(clippy::too_many_arguments)]
    fn task_inertia<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
        regularization: Option<&Bound<'py, PyAny>>,
        route: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let reg = self::regularization(regularization)?;
            let route = lambda_route(route)?;
            let points = match Frames::from_py(frame)? {
                Frames::One(f) => {
                    let p = point(&self.model, &f, offset)?;
                    if route == LambdaRoute::Auto {
                        let ws = &mut *self.workspace();
                        let os = ws.tasks.get(&self.model, p, position_only, reg)?;
                        os.compute_lambda(&self.model, &mut ws.data, &q)
                            .map_err(map_err)?;
                        return Ok(to_np2(py, &os.lambda()));
                    }
                    vec![p]
                }
                Frames::Many(frames) => stacked_points(&self.model, &frames, offset)?,
            };
            let ws = &mut *self.workspace();
            let os = ws
                .tasks
                .get_stacked(&self.model, &points, position_only, reg)?;
            os.set_route(route);
            os.compute_lambda(&self.model, &mut ws.data, &q)
                .map_err(map_err)?;
            Ok(to_np2(py, &os.lambda()))
        })
    }

    /// Every operational-space quantity at `frame` in one call: a dict of arrays
    /// `A, J, Lambda, Jbar, NT, b, g, jdot_qdot, mu, p` (paper Eq. 6–12: `Λ`, the
    /// dynamically consistent inverse `J̄ = A⁻¹JᵀΛ`, `Nᵀ = I − JᵀJ̄ᵀ`, `μ = J̄ᵀb − ΛJ̇q̇`,
    /// `p = J̄ᵀg`). `regularization` as in `task_inertia`; a list of frames stacks their
    /// tasks (rows in the order of the frames).
    #[pyo3(signature = (q, v, frame, position_only=false, offset=None, regularization=None))]
    fn operational_space<'py>(
        &self,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::position_only)] position_only: bool,
        offset: Option<&Bound<'py, PyAny>>,
        regularization: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<PyOpSet> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let reg = self::regularization(regularization)?;
            let frame = match Frames::from_py(frame)? {
                Frames::One(f) => f,
                Frames::Many(frames) => {
                    let points = stacked_points(&self.model, &frames, offset)?;
                    let ws = &mut *self.workspace();
                    let os = ws
                        .tasks
                        .get_stacked(&self.model, &points, position_only, reg)?;
                    os.compute(&self.model, &mut ws.data, &q, &v)
                        .map_err(map_err)?;
                    return Ok(stacked_dict(&ws.data, os));
                }
            };
            let p = point(&self.model, &frame, offset)?;
            let ws = &mut *self.workspace();
            let os = ws.tasks.get(&self.model, p, position_only, reg)?;
            os.compute(&self.model, &mut ws.data, &q, &v)
                .map_err(map_err)?;
            Ok(set_dict(&ws.data, os))
        })
    }

    /// Effective masses (kg) at the point along `direction` (world axes, translational;
    /// any nonzero length: it is normalized, only its direction counts; a zero direction
    /// is a DimensionError naming `direction`): `(moving, pushed)` = `(uᵀΛu, 1/(uᵀΛ⁻¹u))`,
    /// `u` the unit direction, of the position task (m = 3): the mass felt moving the
    /// point along `u` with its orientation free, and the mass a push along `u` meets.
    /// `MacroMini.effective_masses` uses the pose task (m = 6), whose moving mass holds
    /// the orientation too and so is at least this one; the pushed masses are equal
    /// (Λ⁻¹'s translational block is the same for both tasks).
    #[pyo3(signature = (q, frame, direction, offset=None))]
    fn effective_mass(
        &self,
        q: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        direction: &Bound<'_, PyAny>,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(f64, f64)> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let u = vec1(direction, "direction", 3)?;
            let p = point(&self.model, &frame, offset)?;
            let ws = &mut *self.workspace();
            let os = ws
                .tasks
                .get(&self.model, p, true, Regularization::default())?;
            os.compute_lambda(&self.model, &mut ws.data, &q)
                .map_err(map_err)?;
            Ok((
                os.effective_mass_moving_along(&u).map_err(map_err)?,
                os.effective_mass_pushed_along(&u).map_err(map_err)?,
            ))
        })
    }

    /// Principal values (largest first) and axes (columns) of the translational or
    /// rotational block of Λ at `frame` (pose task): `(values (3,), axes (3, 3))`.
    #[pyo3(signature = (q, frame, rotational=false, offset=None))]
    fn inertia_ellipsoid<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        rotational: bool,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Ellipsoid<'py>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            let p = point(&self.model, &frame, offset)?;
            let block = if rotational {
                InertiaBlock::Rotational
            } else {
                InertiaBlock::Translational
            };
            let ws = &mut *self.workspace();
            let os = ws
                .tasks
                .get(&self.model, p, false, Regularization::default())?;
            os.compute_lambda(&self.model, &mut ws.data, &q)
                .map_err(map_err)?;
            let e = os.inertia_ellipsoid(block).map_err(map_err)?;
            Ok((to_np1(py, e.values.as_slice()), to_np2(py, &e.axes)))
        })
    }
}
