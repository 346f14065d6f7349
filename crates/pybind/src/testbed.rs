//! `opspace.Testbed`: the rapier testbed, the same model simulated under joint torques.
//! Shared between threads behind a mutex (a call from another thread waits, or fails
//! with an `opspace.Error` if the testbed is in use); pickled as its model, options and
//! state.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArray2};
use opspace::sim::{ContactOptions, Testbed, TestbedOptions};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{to_np1, to_np2, vec1};
use crate::errors::sim_err;
use crate::model::PyModel;

/// The rapier testbed: the same model simulated under joint torques.
#[pyclass(name = "Testbed", module = "opspace")]
pub struct PyTestbed {
    tb: Mutex<Testbed>,
    model: PyModel,
    limits: bool,
    /// The model's joint damping and friction applied (`joint_dynamics`).
    joint_dynamics: bool,
    /// The contact options as given (the pickle), `None` without a ground.
    contacts: Option<ContactArgs>,
    /// What the collision shapes could not be made of (`contact_warnings`).
    contact_warnings: Vec<String>,
}

/// The Python contact options of a testbed.
#[derive(Clone)]
pub struct ContactArgs {
    ground_height: f64,
    friction: f64,
    restitution: f64,
    contact_links: Option<Vec<String>>,
    self_collisions: bool,
    mesh_dirs: Vec<PathBuf>,
    /// Shapes added to the URDF's: `(link, kind, sizes, origin)`.
    shapes: Vec<ShapeArg>,
}

/// A collision shape given in Python: `(link, "box" | "sphere" | "cylinder" |
/// "capsule", sizes, origin xyz or None)`; sizes: the box's three side lengths, the
/// sphere's radius, the cylinder's or capsule's radius and length.
pub type ShapeArg = (String, String, Vec<f64>, Option<Vec<f64>>);

/// The rapier shape of a Python shape argument.
fn shape(arg: &ShapeArg) -> PyResult<opspace::sim::CollisionShape> {
    use opspace::nalgebra::{Isometry3, Vector3};
    use opspace::sim::{CollisionShape, Geometry};
    let (link, kind, sizes, origin) = arg;
    let want = |n: usize| -> PyResult<()> {
        if sizes.len() == n {
            Ok(())
        } else {
            Err(crate::errors::dim_err(format!(
                "shape of '{link}': a {kind} takes {n} size(s), got {}",
                sizes.len()
            )))
        }
    };
    let geometry = match kind.as_str() {
        "box" => {
            want(3)?;
            Geometry::Box {
                size: Vector3::new(sizes[0], sizes[1], sizes[2]),
            }
        }
        "sphere" => {
            want(1)?;
            Geometry::Sphere { radius: sizes[0] }
        }
        "cylinder" => {
            want(2)?;
            Geometry::Cylinder {
                radius: sizes[0],
                length: sizes[1],
            }
        }
        "capsule" => {
            want(2)?;
            Geometry::Capsule {
                radius: sizes[0],
                length: sizes[1],
            }
        }
        other => {
            return Err(crate::errors::option_err(format!(
            "shape of '{link}': kind '{other}', expected 'box', 'sphere', 'cylinder' or 'capsule'"
        )))
        }
    };
    let o = origin.clone().unwrap_or_else(|| vec![0.0; 3]);
    if o.len() != 3 {
        return Err(crate::errors::dim_err(format!(
            "shape of '{link}': origin has {} entries, expected 3",
            o.len()
        )));
    }
    Ok(CollisionShape {
        link: link.clone(),
        geometry,
        origin: Isometry3::translation(o[0], o[1], o[2]),
        mesh: None,
    })
}

impl PyTestbed {
    /// The testbed, or an `opspace.Error` when another thread holds it.
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Testbed>> {
        match self.tb.try_lock() {
            Ok(g) => Ok(g),
            Err(std::sync::TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) => Err(crate::errors::Error::new_err(
                "this Testbed is being stepped by another thread; give each thread its own Testbed",
            )),
        }
    }
}

#[pymethods]
impl PyTestbed {
    /// `limits`: enforce the model's joint limits in rapier. `ground`: contacts with a
    /// ground at `ground_height` (m), Coulomb friction `friction`, `restitution`; the
    /// collision shapes are the model's URDF's (meshes as bounding boxes, looked up in
    /// `mesh_dirs`), of every link or of `contact_links`; `self_collisions` between
    /// links too; `shapes` adds collision shapes to links (`(link, "box" | "sphere" |
    /// "cylinder" | "capsule", sizes, origin xyz or None)`: a sole's box where the URDF's
    /// mesh is missing). `joint_dynamics`: apply the model's joint damping `−d q̇` and dry
    /// friction (`Model.damping`, `Model.friction`, from the URDF's `<dynamics>`); off by
    /// default, the rigid-body dynamics alone.
    #[new]
    #[pyo3(signature = (model, dt=1e-3, limits=false, ground=false, ground_height=0.0, friction=0.8, restitution=0.0, contact_links=None, self_collisions=false, mesh_dirs=None, shapes=None, joint_dynamics=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyModel,
        #[pyo3(from_py_with = crate::args::dt)] dt: f64,
        limits: bool,
        ground: bool,
        #[pyo3(from_py_with = crate::args::ground_height)] ground_height: f64,
        #[pyo3(from_py_with = crate::args::friction)] friction: f64,
        #[pyo3(from_py_with = crate::args::restitution)] restitution: f64,
        contact_links: Option<Vec<String>>,
        self_collisions: bool,
        mesh_dirs: Option<Vec<PathBuf>>,
        shapes: Option<Vec<ShapeArg>>,
        joint_dynamics: bool,
    ) -> PyResult<Self> {
        let args = ground.then(|| ContactArgs {
            ground_height,
            friction,
            restitution,
            contact_links,
            self_collisions,
            mesh_dirs: mesh_dirs.unwrap_or_default(),
            shapes: shapes.unwrap_or_default(),
        });
        let tb = Self::build(model, dt, limits, joint_dynamics, args)?;
        let cat = py.get_type::<crate::errors::ModelWarning>();
        for w in &tb.contact_warnings {
            let msg = std::ffi::CString::new(w.replace('\0', " ")).unwrap_or_default();
            PyErr::warn(py, &cat, &msg, 1)?;
        }
        Ok(tb)
    }

    /// The contact force on each colliding link as of the last step: a list of dicts
    /// `link`, `frame` (index), `force` (world, N), `normal_force` (N),
    /// `tangential_force` (world, N), `center_of_pressure` (world, m), `torque` (about
    /// the centre of pressure, N·m), `points`; empty without a ground.
    fn contact_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let tb = self.lock()?;
        let out = PyList::empty(py);
        for r in tb.contact_forces() {
            let d = PyDict::new(py);
            d.set_item("link", &r.link)?;
            d.set_item("frame", r.frame)?;
            d.set_item("force", to_np1(py, r.force.as_slice()))?;
            d.set_item("normal_force", r.normal_force)?;
            d.set_item(
                "tangential_force",
                to_np1(py, r.tangential_force.as_slice()),
            )?;
            d.set_item(
                "center_of_pressure",
                to_np1(py, r.center_of_pressure.as_slice()),
            )?;
            d.set_item("torque", to_np1(py, r.torque.as_slice()))?;
            d.set_item("points", r.points)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// (4, 4) homogeneous world pose of frame (link) `frame` at the current state.
    fn frame_pose<'py>(&self, py: Python<'py>, frame: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        crate::errors::guard(|| {
            let pose = self.lock()?.frame_pose(frame).map_err(sim_err)?;
            Ok(to_np2(py, &pose.to_homogeneous()))
        })
    }

    /// What the collision shapes could not be made of (a mesh not found or not read),
    /// one sentence each naming the link (also issued as `ModelWarning`s).
    #[getter]
    fn contact_warnings(&self) -> Vec<String> {
        self.contact_warnings.clone()
    }

    /// Sets joint positions (length `nq`) and velocities (length `nv`; child-frame
    /// twists for free-flyer and planar joints, angular velocities for spherical ones, as
    /// everywhere).
    fn set_state(&self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut tb = self.lock()?;
            let (nq, n) = (tb.nq(), tb.dof());
            tb.set_state(&vec1(q, "q", nq)?, &vec1(v, "v", n)?)
                .map_err(sim_err)
        })
    }

    /// One step under joint torques (length `nv`).
    fn step(&self, tau: &Bound<'_, PyAny>) -> PyResult<()> {
        crate::errors::guard(|| {
            let mut tb = self.lock()?;
            let n = tb.dof();
            tb.step(&vec1(tau, "tau", n)?).map_err(sim_err)
        })
    }

    /// Joint positions (length `nq`).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(to_np1(py, self.lock()?.q()))
    }

    /// Joint velocities (length `nv`).
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(to_np1(py, self.lock()?.v()))
    }

    /// Deprecated: the joint velocities `v` (the old spelling).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::errors::deprecated(py, c"Testbed.qd is deprecated: use Testbed.v")?;
        self.v(py)
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.time())
    }

    /// The time step.
    #[getter]
    fn dt(&self) -> PyResult<f64> {
        Ok(self.lock()?.dt())
    }

    /// Pickling: the model, the options and the state `(q, v, time)`; the unpickled
    /// testbed continues from that state (rapier keeps no other state for a multibody
    /// without contacts; with contacts the solver's warm-start impulses restart from
    /// zero).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let tb = self.lock()?;
        let ctor = py
            .import("opspace._native")?
            .getattr("_testbed_from_state")?;
        let c = self.contacts.as_ref();
        let args = (
            Py::new(py, self.model.share())?,
            tb.dt(),
            self.limits,
            tb.q().to_vec(),
            tb.v().to_vec(),
            tb.time(),
            (
                c.is_some(),
                c.map_or(0.0, |c| c.ground_height),
                c.map_or(0.8, |c| c.friction),
                c.map_or(0.0, |c| c.restitution),
                c.and_then(|c| c.contact_links.clone()),
                c.is_some_and(|c| c.self_collisions),
                c.map(|c| c.mesh_dirs.clone()).unwrap_or_default(),
            ),
            c.map(|c| c.shapes.clone()).unwrap_or_default(),
            self.joint_dynamics,
        )
            .into_pyobject(py)?;
        Ok((ctor, args))
    }
}

/// The contact options of a pickle: `(ground, ground_height, friction, restitution,
/// contact_links, self_collisions, mesh_dirs)`.
type ContactPickle = (bool, f64, f64, f64, Option<Vec<String>>, bool, Vec<PathBuf>);

impl PyTestbed {
    /// The testbed of `model` with the options.
    fn build(
        model: &PyModel,
        dt: f64,
        limits: bool,
        joint_dynamics: bool,
        contacts: Option<ContactArgs>,
    ) -> PyResult<Self> {
        crate::errors::guard(|| {
            let mut options = if limits {
                TestbedOptions::with_limits(dt)
            } else {
                TestbedOptions::free(dt)
            };
            options.joint_dynamics = joint_dynamics;
            let mut contact_warnings = Vec::new();
            if let Some(c) = &contacts {
                let Some(urdf) = model.urdf_text() else {
                    return Err(crate::errors::option_err(
                        "contacts read the collision shapes of a URDF; this model was loaded from MJCF (give the shapes with shapes=)".to_string(),
                    ));
                };
                let mut o =
                    ContactOptions::from_urdf_str(urdf, None, &c.mesh_dirs).map_err(sim_err)?;
                o.ground_height = c.ground_height;
                o.friction = c.friction;
                o.restitution = c.restitution;
                o.links = c.contact_links.clone();
                o.self_collisions = c.self_collisions;
                for s in &c.shapes {
                    o.shapes.push(shape(s)?);
                }
                // Only the colliding links' skipped meshes are worth a warning.
                if let Some(links) = &c.contact_links {
                    o.warnings
                        .retain(|w| links.iter().any(|l| w.contains(&format!("'{l}'"))));
                }
                contact_warnings = o.warnings.clone();
                options = options.with_contacts(o);
            }
            Ok(Self {
                tb: Mutex::new(Testbed::new(&model.model, options).map_err(sim_err)?),
                model: model.share(),
                limits,
                joint_dynamics,
                contacts,
                contact_warnings,
            })
        })
    }
}

/// A testbed from its pickle: the model, the options and the state.
#[pyfunction]
#[pyo3(signature = (model, dt, limits, q, v, time, contacts=None, shapes=None, joint_dynamics=false))]
#[allow(clippy::too_many_arguments)]
pub fn _testbed_from_state(
    model: &PyModel,
    #[pyo3(from_py_with = crate::args::dt)] dt: f64,
    limits: bool,
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::args::time)] time: f64,
    contacts: Option<ContactPickle>,
    shapes: Option<Vec<ShapeArg>>,
    joint_dynamics: bool,
) -> PyResult<PyTestbed> {
    let args = contacts.and_then(
        |(
            ground,
            ground_height,
            friction,
            restitution,
            contact_links,
            self_collisions,
            mesh_dirs,
        )| {
            ground.then_some(ContactArgs {
                ground_height,
                friction,
                restitution,
                contact_links,
                self_collisions,
                mesh_dirs,
                shapes: shapes.unwrap_or_default(),
            })
        },
    );
    let tb = PyTestbed::build(model, dt, limits, joint_dynamics, args)?;
    tb.set_state(q, v)?;
    crate::errors::guard(|| tb.lock()?.set_time(time).map_err(sim_err))?;
    Ok(tb)
}
