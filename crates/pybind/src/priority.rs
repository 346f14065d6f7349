//! `opspace.PriorityController`: tasks in a strict priority hierarchy, each level in the
//! dynamically consistent null space of the levels above it.

use numpy::PyArray1;
use opspace::control::null_space_objective::check_gain;
use opspace::control::{Gains, NullSpaceObjective, PriorityController, Regularization, Target};
use opspace::nalgebra::{Vector3, Vector6};
use opspace::Data;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{mat3, point, regularization, to_np1, to_np2, vec1};
use crate::errors::{dim_err, map_err};
use crate::model::PyModel;
use crate::task_cache::task;

/// Tasks in a strict priority hierarchy (Khatib; Sentis & Khatib): `levels` lists, from
/// the highest priority down, the frames of each level (stacked at equal priority).
/// Level k acts in the dynamically consistent null space of the levels above: its
/// torques cause no acceleration of their coordinates, and it gets its own commanded
/// acceleration in the directions they leave free (a blocked direction gets no force).
/// The null-space objectives (`add_damping`, `add_posture`) act below every level.
///
/// `position_only`: one flag for all, or one per level; `gains`: natural frequencies
/// (rad/s) of position and orientation, critically damped (K_p = ω², K_v = 2ω), one
/// pair for all or one per level. `step` takes one target position (m, world) and
/// rotation (3×3) per frame, levels in order, and returns Γ (N·m).
///
/// >>> ctl = opspace.PriorityController(model, [["tool"], ["mini_link3"]], position_only=[False, True])
/// >>> tau = ctl.step(q, v, [p_tool, p_link], [R_tool, np.eye(3)])
#[pyclass(name = "PriorityController", module = "opspace")]
pub struct PyPriorityController {
    handle: PyModel,
    data: Data,
    ctl: PriorityController,
    /// What the pickle carries: the levels, their flags and gains, the objectives and
    /// settings added since.
    levels: Vec<Vec<String>>,
    position_only: Vec<bool>,
    gains: Vec<(f64, f64)>,
    lower: Option<(String, f64)>,
    objectives: Vec<(String, Vec<f64>, bool)>,
}

/// One flag or one per level.
fn per_level<T: Clone + for<'a, 'py> FromPyObject<'a, 'py>>(
    x: &Bound<'_, PyAny>,
    count: usize,
    name: &str,
) -> PyResult<Vec<T>> {
    if let Ok(one) = x.extract::<T>() {
        return Ok(vec![one; count]);
    }
    let v: Vec<T> = x.extract().map_err(|_| {
        crate::errors::option_err(format!("{name} must be one value or one per level"))
    })?;
    if v.len() != count {
        return Err(dim_err(format!(
            "argument '{name}' has {} entries for {count} levels",
            v.len()
        )));
    }
    Ok(v)
}

/// `gains`: one pair `(kp, kd)` for every level, or one pair per level, each of real
/// numbers ([`crate::args::gains`]).
fn level_gains(x: &Bound<'_, PyAny>, count: usize) -> PyResult<Vec<(f64, f64)>> {
    let sequence = |x: &Bound<'_, PyAny>| {
        x.is_instance_of::<pyo3::types::PyTuple>() || x.is_instance_of::<pyo3::types::PyList>()
    };
    if !sequence(x) {
        return crate::args::gains(x).map(|g| vec![g; count]); // refused, naming `gains`
    }
    let items: Vec<Bound<'_, PyAny>> = x.try_iter()?.collect::<PyResult<_>>()?;
    if !items.iter().all(sequence) {
        return crate::args::gains(x).map(|g| vec![g; count]);
    }
    let v = items
        .iter()
        .map(crate::args::gains)
        .collect::<PyResult<Vec<_>>>()?;
    if v.len() != count {
        return Err(dim_err(format!(
            "argument 'gains' has {} entries for {count} levels",
            v.len()
        )));
    }
    Ok(v)
}

impl PyPriorityController {
    fn build(
        model: &PyModel,
        levels: Vec<Vec<String>>,
        position_only: Vec<bool>,
        gains: Vec<(f64, f64)>,
    ) -> PyResult<Self> {
        let m = &model.model;
        let mut spec = Vec::with_capacity(levels.len());
        for ((frames, &pos), &(wp, wo)) in levels.iter().zip(&position_only).zip(&gains) {
            let tasks = frames
                .iter()
                .map(|f| Ok(task(point(m, f, None)?, pos)))
                .collect::<PyResult<Vec<_>>>()?;
            spec.push((tasks, Gains::critically_damped(wp, wo)));
        }
        let ctl = PriorityController::new(m, &spec).map_err(map_err)?;
        Ok(Self {
            handle: model.share(),
            data: Data::new(m),
            ctl,
            levels,
            position_only,
            gains,
            lower: None,
            objectives: Vec::new(),
        })
    }

    /// Adds objective `kind` with numbers `x`: checked here (count, finite non-negative
    /// gain), whether from a method or from a pickle's recipe.
    fn add(&mut self, kind: &str, x: Vec<f64>, flag: bool) -> PyResult<()> {
        let model = &self.handle.model;
        let expected = match kind {
            "damping" => 1,
            "posture" => model.nq() + 1,
            other => {
                return Err(crate::errors::option_err(format!(
                    "unknown objective '{other}' (damping or posture)"
                )))
            }
        };
        if x.len() != expected {
            return Err(crate::errors::option_err(format!(
                "objective '{kind}' takes {expected} numbers, got {}",
                x.len()
            )));
        }
        let gain = x[x.len() - 1];
        check_gain(gain, || format!("objective '{kind}': gain")).map_err(map_err)?;
        let o = match kind {
            "damping" => {
                let o = NullSpaceObjective::damping(x[0]);
                if flag {
                    o.mass_weighted()
                } else {
                    o
                }
            }
            "posture" => {
                let (gain, reference) = x.split_last().unwrap_or((&0.0, &[]));
                NullSpaceObjective::posture(model, reference, *gain).map_err(map_err)?
            }
            other => {
                return Err(crate::errors::option_err(format!(
                    "unknown objective '{other}'"
                )))
            }
        };
        self.ctl.add_objective(o);
        self.objectives.push((kind.to_string(), x, flag));
        Ok(())
    }
}

#[pymethods]
impl PyPriorityController {
    #[new]
    #[pyo3(signature = (model, levels, position_only=None, gains=None))]
    fn new(
        model: &PyModel,
        levels: Vec<Vec<String>>,
        position_only: Option<&Bound<'_, PyAny>>,
        gains: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let count = levels.len();
            let pos = match position_only {
                Some(p) => per_level::<bool>(p, count, "position_only")?,
                None => vec![false; count],
            };
            let g = match gains {
                Some(g) => level_gains(g, count)?,
                None => vec![(20.0, 20.0); count],
            };
            Self::build(model, levels, pos, g)
        })
    }

    /// Adds joint damping −k q̇ (−k A q̇ when mass_weighted) below every level.
    #[pyo3(signature = (gain, mass_weighted=true))]
    fn add_damping(
        &mut self,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
        mass_weighted: bool,
    ) -> PyResult<()> {
        crate::errors::guard(|| self.add("damping", vec![gain], mass_weighted))
    }

    /// Adds attraction to a posture (`reference` a configuration of length `nq`; k_p in
    /// N·m/rad²) below every level.
    fn add_posture(
        &mut self,
        reference: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::args::gain)] gain: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut x = vec1(reference, "reference", self.handle.model.nq())?;
            x.push(gain);
            self.add("posture", x, false)
        })
    }

    /// How the lower levels' Λ is formed: ("truncated", rel_tol) (the default, 1e-9:
    /// blocked directions get no force) or ("damped", δ).
    fn set_lower_regularization(&mut self, regularization: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let r = self::regularization(Some(regularization))?;
            let (kind, value) = match r {
                Regularization::Damped { delta } => ("damped", delta),
                Regularization::Truncated { rel_tol } => ("truncated", rel_tol),
                Regularization::Selective { threshold } => ("selective", threshold),
                Regularization::None { .. } => return Err(crate::errors::option_err(
                    "lower levels need a regularization: ('damped', δ) or ('truncated', rel_tol)",
                )),
            };
            self.ctl.set_lower_regularization(r).map_err(map_err)?;
            self.lower = Some((kind.to_string(), value));
            Ok(())
        })
    }

    /// Changes the gains of level `level` between steps (natural frequencies, rad/s).
    fn set_gains(
        &mut self,
        level: usize,
        #[pyo3(from_py_with = crate::args::position)] position: f64,
        #[pyo3(from_py_with = crate::args::orientation)] orientation: f64,
    ) -> PyResult<()> {
        crate::errors::guard(|| {
            self.ctl
                .set_gains(level, Gains::critically_damped(position, orientation))
                .map_err(map_err)?;
            self.gains[level] = (position, orientation);
            Ok(())
        })
    }

    /// Number of levels.
    #[getter]
    fn levels(&self) -> usize {
        self.ctl.levels()
    }

    /// Largest position (m) and orientation (rad) error of level `level`'s frames at the
    /// last step.
    fn errors(&self, level: usize) -> PyResult<(f64, f64)> {
        if level >= self.ctl.levels() {
            return Err(dim_err(format!("no level {level}")));
        }
        Ok(self.ctl.errors(level))
    }

    /// `J_{k|<k}` of the last step: level k's Jacobian restricted to what the levels
    /// above leave free.
    fn prioritized_jacobian<'py>(
        &self,
        py: Python<'py>,
        level: usize,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        if level >= self.ctl.levels() {
            return Err(dim_err(format!("no level {level}")));
        }
        Ok(to_np2(py, self.ctl.prioritized_jacobian(level)))
    }

    /// One step: one target `positions[i]` (m, world) and `rotations[i]` (3×3) per frame,
    /// levels in order (the rotation is ignored by position-only levels); returns Γ.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        positions: Vec<Bound<'py, PyAny>>,
        rotations: Vec<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.handle.model.dof();
            let (q, v) = (vec1(q, "q", self.handle.model.nq())?, vec1(v, "v", n)?);
            if positions.len() != rotations.len() {
                return Err(dim_err(format!(
                    "{} positions but {} rotations",
                    positions.len(),
                    rotations.len()
                )));
            }
            let targets = positions
                .iter()
                .zip(&rotations)
                .enumerate()
                .map(|(i, (p, r))| {
                    // Named with the level's index: `positions[1]`, `rotations[0]`.
                    let p = vec1(p, &format!("positions[{i}]"), 3)?;
                    Ok(Target {
                        position: Vector3::new(p[0], p[1], p[2]),
                        rotation: mat3(r, &format!("rotations[{i}]"))?,
                        velocity: Vector6::zeros(),
                        acceleration: Vector6::zeros(),
                    })
                })
                .collect::<PyResult<Vec<_>>>()?;
            let tau = self
                .ctl
                .step(&self.handle.model, &mut self.data, &q, &v, &targets)
                .map_err(map_err)?;
            Ok(to_np1(py, tau.as_slice()))
        })
    }

    /// Pickling: the model, the levels, and the objectives and settings.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py
            .import("opspace._native")?
            .getattr("_priority_controller")?;
        let args = (
            Py::new(py, self.handle.share())?,
            self.levels.clone(),
            self.position_only.clone(),
            self.gains.clone(),
            self.lower.clone(),
            self.objectives.clone(),
        )
            .into_pyobject(py)?;
        Ok((ctor, args))
    }

    fn __repr__(&self) -> String {
        format!("PriorityController(levels={:?})", self.levels)
    }
}

/// A `PriorityController` from its pickle.
#[pyfunction]
pub fn _priority_controller(
    model: &PyModel,
    levels: Vec<Vec<String>>,
    position_only: Vec<bool>,
    gains: Vec<(f64, f64)>,
    lower: Option<(String, f64)>,
    objectives: Vec<(String, Vec<f64>, bool)>,
) -> PyResult<PyPriorityController> {
    Python::attach(|py| {
        crate::errors::guard(|| {
            if position_only.len() != levels.len() || gains.len() != levels.len() {
                return Err(crate::errors::option_err(format!(
                "a priority controller recipe needs one position_only flag and one gain pair per level ({}), got {} and {}",
                levels.len(),
                position_only.len(),
                gains.len()
            )));
            }
            let mut c = PyPriorityController::build(model, levels, position_only, gains)?;
            if let Some((kind, value)) = lower {
                let t = PyTuple::new(
                    py,
                    [
                        kind.into_pyobject(py)?.into_any(),
                        value.into_pyobject(py)?.into_any(),
                    ],
                )?;
                c.set_lower_regularization(t.as_any())?;
            }
            for (kind, x, flag) in objectives {
                c.add(&kind, x, flag)?;
            }
            Ok(c)
        })
    })
}
