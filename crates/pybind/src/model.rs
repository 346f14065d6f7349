//! `opspace.Model`: loading, names and limits, configurations, and pickling. The model
//! itself is immutable and shared (`Arc`) with every object made from it (`MacroMini`,
//! `Controller`, `Testbed`); the per-call workspace sits behind a mutex, so every method
//! takes `&self` and a batch call running on another thread never locks the model
//! against single calls. The algorithms are in `dynamics`, the variants of a model
//! (`with_gravity`, `subtree`, ...) in `derived`.

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use numpy::PyArray1;
use opspace::rand::{rngs::SmallRng, SeedableRng};
use opspace::{Base, Data, InertiaPolicy, MimicPolicy, Model, ModelBuilder};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{to_np1, vec1};
use crate::derived::Edit;
use crate::errors::map_err;
use crate::opspace::TaskCache;

/// The URDF text and options a model was loaded with, and the edits that derived it
/// since: what a pickle carries, so that a model unpickled on another machine (a process
/// pool, a Ray worker) needs no file.
#[derive(Clone)]
pub struct Origin {
    pub text: String,
    pub locked: Vec<(String, f64)>,
    pub mimic: String,
    pub floating: bool,
    pub inertia: String,
    pub edits: Vec<Edit>,
}

/// What a single call works in: the algorithms' buffers and the cached task workspaces.
pub struct Workspace {
    pub data: Data,
    pub tasks: TaskCache,
}

/// A robot model (immutable description plus its workspace).
///
/// >>> import opspace
/// >>> m = opspace.Model.from_urdf("robots/spatial_9dof.urdf")
/// >>> m.dof
/// 9
#[pyclass(name = "Model", module = "opspace")]
pub struct PyModel {
    pub model: Arc<Model>,
    /// What the model was loaded from: the URDF text and the options (the pickle).
    origin: Arc<Origin>,
    /// Made on the first single call: loading a model allocates nothing of size n².
    ws: OnceLock<Mutex<Workspace>>,
}

impl PyModel {
    /// A Python model around `model`, loaded from `origin`.
    pub fn wrap(model: Arc<Model>, origin: Arc<Origin>) -> Self {
        Self {
            model,
            origin,
            ws: OnceLock::new(),
        }
    }

    /// Another Python object for the same (immutable) model, with its own workspace.
    pub fn share(&self) -> Self {
        Self::wrap(Arc::clone(&self.model), Arc::clone(&self.origin))
    }

    /// The workspace (single calls hold the GIL, so it is never contended; a poisoned
    /// lock only means an earlier call failed, and every call overwrites what it reads).
    pub fn workspace(&self) -> MutexGuard<'_, Workspace> {
        self.ws
            .get_or_init(|| {
                Mutex::new(Workspace {
                    data: Data::new(&self.model),
                    tasks: TaskCache::default(),
                })
            })
            .lock()
            .unwrap_or_else(|p| p.into_inner())
    }

    /// The model `origin` describes: its URDF loaded with its options (the GIL
    /// released: parsing a large model takes a while), then its edits applied in order.
    pub fn load(py: Python<'_>, origin: Origin) -> PyResult<Self> {
        let mimic = match origin.mimic.as_str() {
            "independent" => MimicPolicy::Independent,
            "lock" => MimicPolicy::Lock,
            "refuse" => MimicPolicy::Refuse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mimic must be 'independent', 'lock' or 'refuse', got '{other}'"
                )))
            }
        };
        let inertia = match origin.inertia.as_str() {
            "warn" => InertiaPolicy::Warn,
            "refuse" => InertiaPolicy::Refuse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "inertia must be 'warn' or 'refuse', got '{other}'"
                )))
            }
        };
        let model = py
            .detach(|| {
                let mut b = ModelBuilder::from_urdf_str(&origin.text)?
                    .mimic_policy(mimic)
                    .inertia_policy(inertia);
                if origin.floating {
                    b = b.base(Base::Floating);
                }
                for (name, value) in &origin.locked {
                    b = b.lock_joint(name, *value);
                }
                let mut model = b.build()?;
                for e in &origin.edits {
                    model = e.apply(&model)?;
                }
                Ok::<_, opspace::Error>(model)
            })
            .map_err(map_err)?;
        Ok(Self::wrap(Arc::new(model), Arc::new(origin)))
    }

    /// What this model was loaded from.
    pub fn origin(&self) -> &Origin {
        &self.origin
    }

    /// Reads `locked_joints` (names, or name → value).
    fn locked(locked: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<(String, f64)>> {
        let mut list: Vec<(String, f64)> = Vec::new();
        if let Some(l) = locked {
            if let Ok(d) = l.cast::<PyDict>() {
                for (k, v) in d.iter() {
                    list.push((k.extract::<String>()?, v.extract::<f64>()?));
                }
            } else {
                for name in l.extract::<Vec<String>>()? {
                    list.push((name, 0.0));
                }
            }
        }
        Ok(list)
    }

    fn from_text(
        py: Python<'_>,
        text: String,
        locked: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
    ) -> PyResult<Self> {
        let origin = Origin {
            text,
            locked: Self::locked(locked)?,
            mimic: mimic.to_string(),
            floating: floating_base,
            inertia: inertia.to_string(),
            edits: Vec::new(),
        };
        Self::load(py, origin)
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file. `locked_joints`: joint names (or name → value) held fixed;
    /// `mimic`: "independent" (default), "lock" or "refuse"; `floating_base`: carry the
    /// root link on a free-flyer `root_joint` (q = [x, y, z, qx, qy, qz, qw, …],
    /// v = [v; ω, …] in the root's frame, as Pinocchio's) instead of fixing it;
    /// `inertia`: "warn" (default: accept inertias that break the triangle inequality
    /// or have a negative principal moment, with a warning) or "refuse".
    #[staticmethod]
    #[pyo3(signature = (path, locked_joints=None, mimic="independent", floating_base=false, inertia="warn"))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let text = std::fs::read_to_string(&path).map_err(|e| {
                map_err(opspace::Error::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })
            })?;
            Self::from_text(py, text, locked_joints, mimic, floating_base, inertia)
        })
    }

    /// Loads a URDF from its text (same options as `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (text, locked_joints=None, mimic="independent", floating_base=false, inertia="warn"))]
    fn from_urdf_string(
        py: Python<'_>,
        text: &str,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            Self::from_text(
                py,
                text.to_string(),
                locked_joints,
                mimic,
                floating_base,
                inertia,
            )
        })
    }

    /// Number of degrees of freedom (velocity coordinates).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Number of configuration coordinates (the length of `q`: 7 per floating joint, 4
    /// per planar joint, 1 per other joint).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates (the length of `v`, `a`, `tau`; = `dof`).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Robot name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Joint names in coordinate order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().map(String::from).collect()
    }

    /// Frame (link) names.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names().map(String::from).collect()
    }

    /// Lower position limits (-inf for continuous joints).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.lower_limits())
    }

    /// Upper position limits (+inf for continuous joints).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.upper_limits())
    }

    /// Velocity limits (rad/s or m/s; +inf where the URDF gives none).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.velocity_limits().collect::<Vec<_>>())
    }

    /// Effort limits (N·m or N; +inf where the URDF gives none).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.effort_limits().collect::<Vec<_>>())
    }

    /// Problems found while loading that did not prevent it.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings().to_vec()
    }

    /// The zero configuration whatever the limits (Pinocchio's `neutral`).
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.neutral())
    }

    /// Mid-range configuration (0 for unbounded joints).
    fn mid_range<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.mid_range())
    }

    /// `q ⊕ v·dt` (Pinocchio's `integrate(model, q, v·dt)`).
    #[pyo3(signature = (q, v, dt=1.0))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", self.model.nq())?, vec1(v, "v", n)?);
            let r = self.model.integrate(&q, &v, dt).map_err(map_err)?;
            Ok(to_np1(py, &r))
        })
    }

    /// `q1 ⊖ q0`: the `v` with `q0 ⊕ v = q1` (shortest rotation for continuous joints).
    fn difference<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let (a, b) = (
                vec1(q0, "q0", self.model.nq())?,
                vec1(q1, "q1", self.model.nq())?,
            );
            let r = self.model.difference(&a, &b).map_err(map_err)?;
            Ok(to_np1(py, &r))
        })
    }

    /// A configuration drawn uniformly within the position limits (joints without limits,
    /// or with a range of 1000 or more, in [-π, π)), from a generator seeded by `seed`:
    /// the same seed gives the same configuration, here and in Rust
    /// (`Model::random_configuration` with `SmallRng::seed_from_u64(seed)`).
    ///
    /// With `count`, `count` configurations drawn in turn from that one generator, as an
    /// array (count, nq) (row 0 is the configuration without `count`).
    #[pyo3(signature = (seed, count=None))]
    fn random_configuration<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        count: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut rng = SmallRng::seed_from_u64(seed);
        let Some(count) = count else {
            return Ok(to_np1(py, &self.model.random_configuration(&mut rng)).into_any());
        };
        const MAX: usize = 100_000_000;
        if count > MAX || count.saturating_mul(self.model.nq()) > 1 << 31 {
            return Err(crate::errors::dim_err(format!(
                "count {count} is more than a batch may hold"
            )));
        }
        let nq = self.model.nq();
        let mut buf = Vec::with_capacity(count * nq);
        for _ in 0..count {
            buf.extend_from_slice(&self.model.random_configuration(&mut rng));
        }
        use numpy::PyArrayMethods;
        Ok(PyArray1::from_vec(py, buf).reshape([count, nq])?.into_any())
    }

    /// Index of a joint in the coordinate vector.
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.model.joint_index(name).map_err(map_err))
    }

    fn __repr__(&self) -> String {
        format!("Model('{}', dof={})", self.model.name(), self.model.dof())
    }

    /// Pickling: the URDF text, the options and the edits since
    /// (`opspace._native._model_from_recipe`), so a model travels to process pools and
    /// cluster workers without its file.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py
            .import("opspace._native")?
            .getattr("_model_from_recipe")?;
        let o = &*self.origin;
        let locked = PyDict::new(py);
        for (k, v) in &o.locked {
            locked.set_item(k, v)?;
        }
        let edits = o
            .edits
            .iter()
            .map(|e| e.to_py(py))
            .collect::<PyResult<Vec<_>>>()?;
        let args = (
            o.text.as_str(),
            locked,
            o.mimic.as_str(),
            o.floating,
            o.inertia.as_str(),
            edits,
        )
            .into_pyobject(py)?;
        Ok((ctor, args))
    }

    /// The same model (models are immutable; the copy shares it and has its own workspace).
    fn __copy__(&self) -> Self {
        self.share()
    }

    /// As `__copy__`: nothing of a model can change.
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.share()
    }
}

/// A model from its pickle: the URDF text, the options and the edits.
#[pyfunction]
pub fn _model_from_recipe(
    py: Python<'_>,
    text: String,
    locked: &Bound<'_, PyAny>,
    mimic: String,
    floating: bool,
    inertia: String,
    edits: Vec<Bound<'_, PyAny>>,
) -> PyResult<PyModel> {
    crate::errors::guard(|| {
        let origin = Origin {
            text,
            locked: PyModel::locked(Some(locked))?,
            mimic,
            floating,
            inertia,
            edits: edits
                .iter()
                .map(Edit::from_py)
                .collect::<PyResult<Vec<_>>>()?,
        };
        PyModel::load(py, origin)
    })
}
