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
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{to_np1, vec1};
use crate::edits::Edit;
use crate::errors::map_err;
use crate::task_cache::TaskCache;

/// The format of a model's text.
#[derive(Clone, Debug, PartialEq)]
pub enum Format {
    /// URDF.
    Urdf,
    /// MJCF, its includes expanded; relative mesh files resolve against `folder`; with
    /// `links`, the links' mass properties as the model was first loaded with (a pickle
    /// loads without the mesh files).
    Mjcf {
        folder: Option<String>,
        links: Option<Vec<(String, Option<opspace::LinkInertia>)>>,
    },
}

/// The model text and options a model was loaded with, and the edits that derived it
/// since: what a pickle carries, so that a model unpickled on another machine (a process
/// pool, a Ray worker) needs no file (an MJCF model's includes are expanded in it).
#[derive(Clone)]
pub struct Origin {
    pub text: String,
    pub format: Format,
    /// `locked_joints`: exact names or glob patterns, with their values.
    pub locked: Vec<(String, f64)>,
    /// `keep_joints`: the patterns of the joints that move (`None`: all not locked).
    pub keep: Option<Vec<String>>,
    pub mimic: String,
    /// `"fixed"`, `"floating"` (`floating_base=True`) or `"planar"` (`planar_base=True`).
    pub base: String,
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
    /// The URDF text the model was loaded from (the testbed reads its collision
    /// shapes); `None` for a model loaded from MJCF.
    pub fn urdf_text(&self) -> Option<&str> {
        (self.origin.format == Format::Urdf).then_some(self.origin.text.as_str())
    }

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
        Self::load_from(py, origin, None)
    }

    /// [`PyModel::load`], from `builder` when given (the description already read from
    /// its file, whose errors and warnings then name the file and its lines) instead of
    /// `origin`'s text.
    fn load_from(py: Python<'_>, origin: Origin, builder: Option<ModelBuilder>) -> PyResult<Self> {
        let mimic = match origin.mimic.as_str() {
            "independent" => MimicPolicy::Independent,
            "lock" => MimicPolicy::Lock,
            "refuse" => MimicPolicy::Refuse,
            other => {
                return Err(crate::errors::option_err(format!(
                    "mimic must be 'independent', 'lock' or 'refuse', got '{other}'"
                )))
            }
        };
        let inertia = match origin.inertia.as_str() {
            "warn" => InertiaPolicy::Warn,
            "refuse" => InertiaPolicy::Refuse,
            other => {
                return Err(crate::errors::option_err(format!(
                    "inertia must be 'warn' or 'refuse', got '{other}'"
                )))
            }
        };
        let base = match origin.base.as_str() {
            "fixed" => Base::Fixed,
            "floating" => Base::Floating,
            "planar" => Base::Planar,
            other => {
                return Err(crate::errors::option_err(format!(
                    "base must be 'fixed', 'floating' or 'planar', got '{other}'"
                )))
            }
        };
        let model = py
            .detach(|| {
                let b = match (builder, &origin.format) {
                    (Some(b), _) => b,
                    (None, Format::Urdf) => ModelBuilder::from_urdf_str(&origin.text)?,
                    (
                        None,
                        Format::Mjcf {
                            links: Some(links), ..
                        },
                    ) => ModelBuilder::from_mjcf_str_with_links(&origin.text, links)?,
                    (
                        None,
                        Format::Mjcf {
                            folder: Some(f), ..
                        },
                    ) => ModelBuilder::from_mjcf_str_in(&origin.text, f)?,
                    (None, Format::Mjcf { folder: None, .. }) => {
                        ModelBuilder::from_mjcf_str(&origin.text)?
                    }
                };
                let mut b = b.mimic_policy(mimic).inertia_policy(inertia).base(base);
                for (pattern, value) in &origin.locked {
                    b = b.lock_joints_matching(pattern, *value);
                }
                if let Some(keep) = &origin.keep {
                    b = b.keep_only(keep);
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

    /// Reads `locked_joints` (names or patterns, or name or pattern → value).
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

    #[allow(clippy::too_many_arguments)]
    fn from_text(
        py: Python<'_>,
        text: String,
        format: Format,
        builder: Option<ModelBuilder>,
        locked: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
        planar_base: bool,
        keep: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let base = match (floating_base, planar_base) {
            (true, true) => {
                return Err(crate::errors::option_err(
                    "floating_base and planar_base exclude each other: give one of them",
                ))
            }
            (true, false) => "floating",
            (false, true) => "planar",
            (false, false) => "fixed",
        };
        let origin = Origin {
            text,
            format,
            locked: Self::locked(locked)?,
            keep,
            mimic: mimic.to_string(),
            base: base.to_string(),
            inertia: inertia.to_string(),
            edits: Vec::new(),
        };
        Self::load_from(py, origin, builder)
    }
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file. `locked_joints`: joint names or glob patterns (`*`, `?`,
    /// `[abc]`; held at 0), or a mapping name or pattern → value, of the joints held
    /// fixed (a pattern matching no moving joint is an error naming it); `keep_joints`:
    /// names or patterns of the only joints that move, every other revolute, continuous
    /// and prismatic joint held at its `locked_joints` value, else at 0 (the limit nearest
    /// to 0 when 0 is outside its limits; floating and planar joints keep moving);
    /// `mimic`: "independent" (default), "lock" or "refuse"; `floating_base`: carry the
    /// root link on a free-flyer `root_joint` (q = [x, y, z, qx, qy, qz, qw, …],
    /// v = [v; ω, …] in the root's frame, as Pinocchio's) instead of fixing it;
    /// `planar_base`: carry it on a planar `root_joint` in the world's xy plane
    /// (q = [x, y, cos θ, sin θ, …], v = [vx, vy, ω, …] in the root's frame, as
    /// Pinocchio's `JointModelPlanar`), not with `floating_base`; `inertia`: "warn"
    /// (default: accept inertias that break the triangle inequality or have a negative
    /// principal moment, with a warning) or "refuse".
    #[staticmethod]
    #[pyo3(signature = (path, locked_joints=None, mimic="independent", floating_base=false, inertia="warn", planar_base=false, keep_joints=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
        planar_base: bool,
        keep_joints: Option<Vec<String>>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let text = opspace::model::xml::read_bounded(&path).map_err(map_err)?;
            let m = Self::from_text(
                py,
                text,
                Format::Urdf,
                None,
                locked_joints,
                mimic,
                floating_base,
                inertia,
                planar_base,
                keep_joints,
            )?;
            crate::errors::warn_model(py, &m.model)?;
            Ok(m)
        })
    }

    /// Loads a URDF from its text (same options as `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (text, locked_joints=None, mimic="independent", floating_base=false, inertia="warn", planar_base=false, keep_joints=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_urdf_string(
        py: Python<'_>,
        text: &str,
        locked_joints: Option<&Bound<'_, PyAny>>,
        mimic: &str,
        floating_base: bool,
        inertia: &str,
        planar_base: bool,
        keep_joints: Option<Vec<String>>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let m = Self::from_text(
                py,
                text.to_string(),
                Format::Urdf,
                None,
                locked_joints,
                mimic,
                floating_base,
                inertia,
                planar_base,
                keep_joints,
            )?;
            crate::errors::warn_model(py, &m.model)?;
            Ok(m)
        })
    }

    /// Loads an MJCF (MuJoCo XML) file: bodies, joints (hinge, slide, ball, free),
    /// inertias, default classes, includes, actuator effort limits, sites as frames and
    /// keyframes as named configurations (docs/models.md lists what is read and how
    /// MuJoCo's `qpos`/`qvel` map onto `q`/`v`). `includes`: "model_folder" (default:
    /// included files must lie inside the file's folder, after symlinks), "anywhere" or
    /// "refuse". `locked_joints`, `keep_joints`, `floating_base`, `planar_base` and
    /// `inertia` as for `from_urdf`.
    #[staticmethod]
    #[pyo3(signature = (path, locked_joints=None, floating_base=false, inertia="warn", planar_base=false, keep_joints=None, includes="model_folder"))]
    fn from_mjcf(
        py: Python<'_>,
        path: std::path::PathBuf,
        locked_joints: Option<&Bound<'_, PyAny>>,
        floating_base: bool,
        inertia: &str,
        planar_base: bool,
        keep_joints: Option<Vec<String>>,
        includes: &str,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let policy = include_policy(includes)?;
            // The model from the file itself (its messages name the file's lines); the
            // document with its includes in place for the pickle.
            let (builder, text) = py
                .detach(|| opspace::model::mjcf::load_and_expand_file(&path, policy))
                .map_err(map_err)?;
            let folder = path
                .parent()
                .map(|p| {
                    if p.as_os_str().is_empty() {
                        std::path::Path::new(".")
                    } else {
                        p
                    }
                })
                .map(|p| p.display().to_string());
            let m = Self::from_text(
                py,
                text,
                Format::Mjcf {
                    folder,
                    links: Some(
                        builder
                            .link_names()
                            .map(|n| (n.to_string(), builder.link_inertia(n).copied()))
                            .collect(),
                    ),
                },
                Some(builder),
                locked_joints,
                "independent",
                floating_base,
                inertia,
                planar_base,
                keep_joints,
            )?;
            crate::errors::warn_model(py, &m.model)?;
            Ok(m)
        })
    }

    /// Loads MJCF from its text; `folder`: where its includes and relative mesh files
    /// resolve (without one, includes are refused). Other options as `from_mjcf`.
    #[staticmethod]
    #[pyo3(signature = (text, folder=None, locked_joints=None, floating_base=false, inertia="warn", planar_base=false, keep_joints=None))]
    fn from_mjcf_string(
        py: Python<'_>,
        text: &str,
        folder: Option<std::path::PathBuf>,
        locked_joints: Option<&Bound<'_, PyAny>>,
        floating_base: bool,
        inertia: &str,
        planar_base: bool,
        keep_joints: Option<Vec<String>>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let m = Self::from_text(
                py,
                text.to_string(),
                Format::Mjcf {
                    folder: folder.map(|f| f.display().to_string()),
                    links: None,
                },
                None,
                locked_joints,
                "independent",
                floating_base,
                inertia,
                planar_base,
                keep_joints,
            )?;
            crate::errors::warn_model(py, &m.model)?;
            Ok(m)
        })
    }

    /// The named configuration `name` (nq): an MJCF keyframe, or MJCF's "qpos0".
    fn named_configuration<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.model.named_configuration(name).map_err(map_err)?;
        Ok(to_np1(py, q))
    }

    /// The names of the named configurations.
    #[getter]
    fn named_configuration_names(&self) -> Vec<String> {
        self.model
            .named_configuration_names()
            .map(str::to_string)
            .collect()
    }

    /// Number of degrees of freedom (velocity coordinates).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Number of configuration coordinates (the length of `q`: 7 per floating joint, 4
    /// per planar or spherical joint, 2 per continuous joint, 1 per revolute or prismatic
    /// joint).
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

    /// The moving joints in tree order (Pinocchio's `model.joints[1:]`, `names[1:]`):
    /// each with its name, kind, place in `q` and `v` (`idx_q`, `nq`, `idx_v`, `nv`) and
    /// limits.
    #[getter]
    fn joints(&self) -> Vec<PyJoint> {
        self.model.joints().iter().map(PyJoint::from).collect()
    }

    /// Joint names in tree order (one per joint; a floating joint is one name).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().map(String::from).collect()
    }

    /// The names of the `nv` velocity coordinates, the order of `v`, `a`, `tau` and of
    /// the columns of `A` and `J`: a one-axis joint's name, `{joint}.vx` … `{joint}.wz`
    /// for a floating joint's axes (`.vx`, `.vy`, `.wz` for a planar one's, `.wx`, `.wy`,
    /// `.wz` for a spherical one's).
    #[getter]
    fn velocity_names(&self) -> Vec<String> {
        self.model.velocity_names().map(String::from).collect()
    }

    /// The names of the `nq` configuration coordinates, the order of `q`: a revolute or
    /// prismatic joint's name, `{joint}.cos` and `{joint}.sin` for a continuous joint,
    /// `{joint}.x`, `.y`, `.z`, `.qx`, `.qy`, `.qz`, `.qw` for a floating one,
    /// `{joint}.x`, `.y`, `.cos`, `.sin` for a planar one and `{joint}.qx`, `.qy`, `.qz`,
    /// `.qw` for a spherical one.
    #[getter]
    fn configuration_names(&self) -> Vec<String> {
        self.model.configuration_names()
    }

    /// Frame (link) names.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names().map(String::from).collect()
    }

    /// Lower position limits, one per velocity coordinate (nv; -inf for continuous
    /// joints and the axes of floating, planar and spherical joints).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.lower_limits())
    }

    /// Upper position limits, one per velocity coordinate (nv; +inf where unbounded).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.upper_limits())
    }

    /// Velocity limits, one per velocity coordinate (nv; rad/s or m/s; +inf where the
    /// URDF gives none).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.velocity_limits())
    }

    /// Effort limits, one per velocity coordinate (nv; N·m or N; +inf where the URDF
    /// gives none: `missing_effort_limits` names those joints).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, self.model.effort_limits())
    }

    /// The viscous damping coefficient of each velocity coordinate (nv; N·m·s/rad or
    /// N·s/m, the URDF's `<dynamics damping>`, 0 where none is given). Description only:
    /// the mass matrix, RNEA, ABA and `g` are rigid-body and ignore it; a `Testbed` with
    /// `joint_dynamics=True` applies it.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.damping().collect::<Vec<_>>())
    }

    /// The dry (Coulomb) friction of each velocity coordinate (nv; N·m or N, the URDF's
    /// `<dynamics friction>`, 0 where none is given), ignored by the rigid-body
    /// algorithms as `damping` is.
    #[getter]
    fn friction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        to_np1(py, &self.model.friction().collect::<Vec<_>>())
    }

    /// The one-axis joints without an effort limit.
    #[getter]
    fn missing_effort_limits(&self) -> Vec<String> {
        self.model
            .missing_effort_limits()
            .map(String::from)
            .collect()
    }

    /// Problems found while loading that did not prevent it (each also issued as an
    /// `opspace.ModelWarning` by `from_urdf` and `from_urdf_string`).
    /// The mass of the moving bodies (kg): what the centre of mass is of (links fixed to
    /// a fixed base left out).
    #[getter]
    fn moving_mass(&self) -> f64 {
        self.model.moving_mass()
    }

    /// The load warnings, each issued as an `opspace.ModelWarning` when the model was
    /// made: the model's own, then a mass matrix singular at every configuration tried
    /// (a massless body on a floating base), if it is.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        let mut w = self.model.warnings().to_vec();
        w.extend(opspace::cholesky::structural_singularity(&self.model));
        w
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
        #[pyo3(from_py_with = crate::args::dt)] dt: f64,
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
    /// or with a range of 1000 or more, in [-π, π); a floating or planar joint's position
    /// coordinates in [-1, 1], orientations uniform), from a generator seeded by `seed`:
    /// the same seed gives the same configuration, here and in Rust
    /// (`Model::random_configuration` with `SmallRng::seed_from_u64(seed)`).
    ///
    /// With `count`, `count` configurations drawn in turn from that one generator, as an
    /// array (count, nq) (row 0 is the configuration without `count`).
    #[pyo3(signature = (seed, count=None))]
    fn random_configuration<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::args::seed)] seed: u64,
        #[pyo3(from_py_with = crate::args::count_opt)] count: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut rng = SmallRng::seed_from_u64(seed);
        let Some(count) = count else {
            return Ok(to_np1(py, &self.model.random_configuration(&mut rng)).into_any());
        };
        crate::convert::check_batch_size(&[count, self.model.nq()])?;
        let nq = self.model.nq();
        let mut buf = Vec::with_capacity(count * nq);
        for _ in 0..count {
            buf.extend_from_slice(&self.model.random_configuration(&mut rng));
        }
        use numpy::PyArrayMethods;
        Ok(PyArray1::from_vec(py, buf).reshape([count, nq])?.into_any())
    }

    /// The index in `v` (`idx_v`) of joint `name`'s first velocity coordinate, or of
    /// the velocity coordinate `name` (`"root_joint.wz"`).
    fn idx_v(&self, name: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.model.idx_v(name).map_err(map_err))
    }

    /// The index in `q` (`idx_q`) of joint `name`'s first configuration coordinate, or of
    /// the configuration coordinate `name` (one of `configuration_names`:
    /// `"root_joint.qw"`).
    fn idx_q(&self, name: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.model.idx_q(name).map_err(map_err))
    }

    /// The index of joint `name` in `joints` (Pinocchio's `getJointId` minus one).
    fn joint_id(&self, name: &str) -> PyResult<usize> {
        crate::errors::guard(|| self.model.joint_id(name).map_err(map_err))
    }

    /// Deprecated: the velocity index of a joint, `idx_v(name)`.
    fn joint_index(&self, py: Python<'_>, name: &str) -> PyResult<usize> {
        crate::errors::deprecated(
            py,
            c"Model.joint_index returns a velocity index: use idx_v (or idx_q, joint_id)",
        )?;
        self.idx_v(name)
    }

    /// The configuration whose one-axis joints are at `positions` (nv entries: one angle
    /// or displacement per velocity coordinate; 0 on the axes of floating, planar and
    /// spherical joints, which are left at their neutral), continuous joints written as
    /// `(cos θ, sin θ)` — what a one-angle-per-joint vector (a joint-state message)
    /// becomes.
    fn configuration_from_positions<'py>(
        &self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let x = vec1(positions, "positions", self.model.dof())?;
            let q = self
                .model
                .configuration_from_positions(&x)
                .map_err(map_err)?;
            Ok(to_np1(py, &q))
        })
    }

    /// The angle or displacement of each one-axis velocity coordinate at `q` (nv; a
    /// continuous joint's `atan2(sin, cos)`; NaN on the axes of floating, planar and
    /// spherical joints, which have none): the inverse of `configuration_from_positions`.
    fn joint_positions<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::guard(|| {
            let q = vec1(q, "q", self.model.nq())?;
            self.model.check_q(&q).map_err(map_err)?;
            let out: Vec<f64> = (0..self.model.dof())
                .map(|k| self.model.joint_position(&q, k).unwrap_or(f64::NAN))
                .collect();
            Ok(to_np1(py, &out))
        })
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
            o.base.as_str(),
            o.inertia.as_str(),
            edits,
            o.keep.clone(),
            match &o.format {
                Format::Urdf => "urdf",
                Format::Mjcf { .. } => "mjcf",
            },
            match &o.format {
                Format::Mjcf { folder, .. } => folder.clone(),
                Format::Urdf => None,
            },
            match &o.format {
                Format::Mjcf {
                    links: Some(links), ..
                } => Some(
                    links
                        .iter()
                        .map(|(n, li)| (n.clone(), li.as_ref().map(crate::edits::inertia_tuple)))
                        .collect::<Vec<_>>(),
                ),
                _ => None,
            },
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

/// A moving joint of a model: its name, kind, its coordinates' place in `q` and `v`,
/// and its limits.
#[pyclass(name = "Joint", module = "opspace", frozen, get_all)]
#[derive(Clone)]
pub struct PyJoint {
    /// Joint name.
    name: String,
    /// "revolute", "continuous", "prismatic", "floating", "planar" or "spherical".
    kind: String,
    /// Index of the joint's first configuration coordinate in `q`.
    idx_q: usize,
    /// Number of configuration coordinates (1; 2 continuous; 4 planar or spherical; 7
    /// floating).
    nq: usize,
    /// Index of the joint's first velocity coordinate in `v`.
    idx_v: usize,
    /// Number of velocity coordinates (1; 3 planar or spherical; 6 floating).
    nv: usize,
    /// Lower position limit (-inf where unbounded).
    lower: f64,
    /// Upper position limit (+inf where unbounded).
    upper: f64,
    /// Velocity limit, or None where the URDF gives none.
    velocity_limit: Option<f64>,
    /// Effort limit, or None where the URDF gives none.
    effort_limit: Option<f64>,
    /// Parent link.
    parent_link: String,
    /// Child link.
    child_link: String,
    /// Viscous damping coefficient (the URDF's `<dynamics damping>`, 0 when absent).
    damping: f64,
    /// Dry friction (the URDF's `<dynamics friction>`, 0 when absent).
    friction: f64,
}

impl From<&opspace::Joint> for PyJoint {
    fn from(j: &opspace::Joint) -> Self {
        let l = &j.limits;
        Self {
            name: j.name.clone(),
            kind: j.kind.as_str().to_string(),
            idx_q: j.idx_q,
            nq: j.nq,
            idx_v: j.idx_v,
            nv: j.nv,
            lower: l.lower,
            upper: l.upper,
            velocity_limit: l.has_velocity().then_some(l.velocity),
            effort_limit: l.has_effort().then_some(l.effort),
            parent_link: j.parent_link.clone(),
            child_link: j.child_link.clone(),
            damping: j.dynamics.damping,
            friction: j.dynamics.friction,
        }
    }
}

#[pymethods]
impl PyJoint {
    fn __repr__(&self) -> String {
        format!(
            "Joint('{}', kind='{}', idx_q={}, nq={}, idx_v={}, nv={})",
            self.name, self.kind, self.idx_q, self.nq, self.idx_v, self.nv
        )
    }
}

/// A model from its pickle: the model text, the options, the edits and the format.
/// `base` is `"fixed"`, `"floating"` or `"planar"` (a pickle made before the planar
/// base has `floating_base`'s bool there, and no `keep`).
#[pyfunction]
#[pyo3(signature = (text, locked, mimic, base, inertia, edits, keep=None, format="urdf", folder=None, links=None))]
#[allow(clippy::too_many_arguments)]
pub fn _model_from_recipe(
    py: Python<'_>,
    text: String,
    locked: &Bound<'_, PyAny>,
    mimic: String,
    base: &Bound<'_, PyAny>,
    inertia: String,
    edits: Vec<Bound<'_, PyAny>>,
    keep: Option<Vec<String>>,
    format: &str,
    folder: Option<String>,
    links: Option<Vec<(String, Option<crate::edits::InertiaTuple>)>>,
) -> PyResult<PyModel> {
    crate::errors::guard(|| {
        let links = links
            .map(|l| {
                l.into_iter()
                    .map(|(n, li)| Ok((n, li.map(crate::edits::inertia_from_tuple).transpose()?)))
                    .collect::<PyResult<Vec<_>>>()
            })
            .transpose()?;
        let format = match format {
            "urdf" => Format::Urdf,
            "mjcf" => Format::Mjcf { folder, links },
            other => {
                return Err(crate::errors::option_err(format!(
                    "a model's format is 'urdf' or 'mjcf', not '{other}'"
                )))
            }
        };
        let base = match base.extract::<bool>() {
            Ok(true) => "floating".to_string(),
            Ok(false) => "fixed".to_string(),
            Err(_) => base.extract::<String>()?,
        };
        let origin = Origin {
            text,
            format,
            locked: PyModel::locked(Some(locked))?,
            keep,
            mimic,
            base,
            inertia,
            edits: edits
                .iter()
                .map(Edit::from_py)
                .collect::<PyResult<Vec<_>>>()?,
        };
        PyModel::load(py, origin)
    })
}

/// The `includes` keyword of the MJCF readers.
pub(crate) fn include_policy(includes: &str) -> PyResult<opspace::model::mjcf::IncludePolicy> {
    use opspace::model::mjcf::IncludePolicy;
    match includes {
        "model_folder" => Ok(IncludePolicy::ModelFolder),
        "anywhere" => Ok(IncludePolicy::Anywhere),
        "refuse" => Ok(IncludePolicy::Refuse),
        other => Err(crate::errors::option_err(format!(
            "includes must be 'model_folder', 'anywhere' or 'refuse', got '{other}'"
        ))),
    }
}
