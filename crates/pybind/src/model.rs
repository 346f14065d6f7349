//! `opspace.Model`: loading, names and limits, and the rigid-body algorithms at one
//! configuration. The model itself is immutable and shared (`Arc`) with every object
//! made from it (`MacroMini`, `Controller`, `Testbed`); the per-call workspace sits
//! behind a mutex, so every method takes `&self` and a batch call running on another
//! thread never locks the model against single calls.

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use opspace::nalgebra::DMatrix;
use opspace::rand::{rngs::SmallRng, SeedableRng};
use opspace::{self as ops, Base, Data, MimicPolicy, Model, ModelBuilder};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{point, reference, to_np1, to_np2, vec1};
use crate::errors::map_err;
use crate::opspace::TaskCache;

/// The URDF text and options a model was loaded with: what a pickle carries, so that a
/// model unpickled on another machine (a process pool, a Ray worker) needs no file.
pub struct Origin {
    text: String,
    locked: Vec<(String, f64)>,
    mimic: String,
    floating: bool,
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
    fn wrap(model: Arc<Model>, origin: Arc<Origin>) -> Self {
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

    fn load(
        py: Python<'_>,
        text: String,
        locked: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
    ) -> PyResult<Self> {
        let policy = match mimic {
            "independent" => MimicPolicy::Independent,
            "lock" => MimicPolicy::Lock,
            "refuse" => MimicPolicy::Refuse,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mimic must be 'independent', 'lock' or 'refuse', got '{other}'"
                )))
            }
        };
        let mut lock_list: Vec<(String, f64)> = Vec::new();
        if let Some(l) = locked {
            if let Ok(d) = l.cast::<PyDict>() {
                for (k, v) in d.iter() {
                    lock_list.push((k.extract::<String>()?, v.extract::<f64>()?));
                }
            } else {
                for name in l.extract::<Vec<String>>()? {
                    lock_list.push((name, 0.0));
                }
            }
        }
        // Parsing and building a large model takes a while: other Python threads run.
        let model = py
            .detach(|| {
                let mut b = ModelBuilder::from_urdf_str(&text)?.mimic_policy(policy);
                if floating_base {
                    b = b.base(Base::Floating);
                }
                for (name, value) in &lock_list {
                    b = b.lock_joint(name, *value);
                }
                b.build()
            })
            .map_err(map_err)?;
        let origin = Origin {
            text,
            locked: lock_list,
            mimic: mimic.to_string(),
            floating: floating_base,
        };
        Ok(Self::wrap(Arc::new(model), Arc::new(origin)))
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file. `locked_joints`: joint names (or name → value) held fixed;
    /// `mimic`: "independent" (default), "lock" or "refuse"; `floating_base`: carry the
    /// root link on six joints (x, y, z, yaw, pitch, roll) instead of fixing it.
    #[staticmethod]
    #[pyo3(signature = (path, locked_joints=None, mimic="independent", floating_base=false))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let text = std::fs::read_to_string(&path).map_err(|e| {
                map_err(opspace::Error::Io {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })
            })?;
            Self::load(py, text, locked_joints, mimic, floating_base)
        })
    }

    /// Loads a URDF from its text (same options as `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (text, locked_joints=None, mimic="independent", floating_base=false))]
    fn from_urdf_string(
        py: Python<'_>,
        text: &str,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            Self::load(py, text.to_string(), locked_joints, mimic, floating_base)
        })
    }

    /// Number of degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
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
            let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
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
            let n = self.model.dof();
            let (a, b) = (vec1(q0, "q0", n)?, vec1(q1, "q1", n)?);
            let r = self.model.difference(&a, &b).map_err(map_err)?;
            Ok(to_np1(py, &r))
        })
    }

    /// A configuration drawn uniformly within the position limits (joints without limits,
    /// or with a range of 1000 or more, in [-π, π)), from a generator seeded by `seed`:
    /// the same seed gives the same configuration, here and in Rust
    /// (`Model::random_configuration` with `SmallRng::seed_from_u64(seed)`).
    fn random_configuration<'py>(&self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        let mut rng = SmallRng::seed_from_u64(seed);
        to_np1(py, &self.model.random_configuration(&mut rng))
    }

    /// Index of a joint in the coordinate vector.
    fn joint_index(&self, name: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.model.joint_index(name).map_err(map_err))
    }

    /// (4, 4) homogeneous pose of `frame` in the base frame at `q`.
    fn frame_pose<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.dof())?;
            let id = self.model.frame_id(frame).map_err(map_err)?;
            let ws = &mut *self.workspace();
            ops::forward_kinematics(&self.model, &mut ws.data, &q).map_err(map_err)?;
            let (r, p) = ops::frame_rotation_position(&self.model, &ws.data, id);
            let mut t = Array2::<f64>::eye(4);
            for i in 0..3 {
                for j in 0..3 {
                    t[(i, j)] = r[(i, j)];
                }
                t[(i, 3)] = p[i];
            }
            Ok(t.into_pyarray(py))
        })
    }

    /// (6, dof) Jacobian `[v; ω]` of the point at `offset` (frame axes) from `frame`;
    /// `reference`: "world_aligned" (the basic Jacobian J_O, default), "local", "world".
    #[pyo3(signature = (q, frame, offset=None, reference="world_aligned"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        offset: Option<&Bound<'py, PyAny>>,
        reference: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.dof())?;
            let p = point(&self.model, frame, offset)?;
            let rf = self::reference(reference)?;
            let mut j = DMatrix::zeros(6, self.model.dof());
            let ws = &mut *self.workspace();
            ops::frame_jacobian(&self.model, &mut ws.data, &q, &p, rf, &mut j).map_err(map_err)?;
            Ok(to_np2(py, &j))
        })
    }

    /// (6,) `J̇ q̇` of the point, world axes: its classical acceleration at q̈ = 0.
    #[pyo3(signature = (q, v, frame, offset=None))]
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &str,
        offset: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
            let p = point(&self.model, frame, offset)?;
            let ws = &mut *self.workspace();
            let a = ops::frame_bias_acceleration(&self.model, &mut ws.data, &q, &v, &p)
                .map_err(map_err)?;
            Ok(to_np1(py, a.as_slice()))
        })
    }

    /// (dof, dof) joint-space kinetic energy matrix A(q) (CRBA).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.dof())?;
            let ws = &mut *self.workspace();
            let a = ops::crba(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np2(py, a))
        })
    }

    /// Inverse dynamics τ = A q̈ + b + g (RNEA).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v, a) = (vec1(q, "q", n)?, vec1(v, "v", n)?, vec1(a, "a", n)?);
            let ws = &mut *self.workspace();
            let t = ops::rnea(&self.model, &mut ws.data, &q, &v, &a).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Gravity forces g(q).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.dof())?;
            let ws = &mut *self.workspace();
            let t = ops::gravity_forces(&self.model, &mut ws.data, &q).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// b(q, q̇) + g(q).
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
            let ws = &mut *self.workspace();
            let t = ops::nonlinear_effects(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Coriolis and centrifugal forces b(q, q̇).
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v) = (vec1(q, "q", n)?, vec1(v, "v", n)?);
            let ws = &mut *self.workspace();
            let t = ops::bias_forces(&self.model, &mut ws.data, &q, &v).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    /// Forward dynamics q̈ = A⁻¹(τ − b − g) (ABA).
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let n = self.model.dof();
            let (q, v, tau) = (vec1(q, "q", n)?, vec1(v, "v", n)?, vec1(tau, "tau", n)?);
            let ws = &mut *self.workspace();
            let t = ops::aba(&self.model, &mut ws.data, &q, &v, &tau).map_err(map_err)?;
            Ok(to_np1(py, t.as_slice()))
        })
    }

    fn __repr__(&self) -> String {
        format!("Model('{}', dof={})", self.model.name(), self.model.dof())
    }

    /// Pickling: the URDF text and the options (`Model.from_urdf_string(text, …)`), so a
    /// model travels to process pools and cluster workers without its file.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let ctor = py.get_type::<PyModel>().getattr("from_urdf_string")?;
        let locked = PyDict::new(py);
        for (k, v) in &self.origin.locked {
            locked.set_item(k, v)?;
        }
        let args = PyTuple::new(
            py,
            [
                self.origin.text.as_str().into_pyobject(py)?.into_any(),
                locked.into_any(),
                self.origin.mimic.as_str().into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, self.origin.floating)
                    .to_owned()
                    .into_any(),
            ],
        )?;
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
