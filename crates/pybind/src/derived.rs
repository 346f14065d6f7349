//! Variants of a model made without re-parsing its URDF — another gravity, a link's
//! mass properties edited, the subtree from a joint on (the mini alone) — and the link
//! and body inertias they are read from. Each variant records its [`Edit`] in the
//! model's origin, so a pickle replays it on the other side.

use std::sync::Arc;

use opspace::nalgebra::{Matrix3, Vector3};
use opspace::LinkInertia;
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedStr;
use pyo3::types::PyDict;

use crate::convert::{mat3, to_np1, to_np2, vec1};
use crate::edits::Edit;
use crate::errors::map_err;
use crate::model::PyModel;

/// A `LinkInertia` from Python's `mass`, optional `com` (3,) and `inertia` (3, 3).
fn link_inertia(
    mass: f64,
    com: Option<&Bound<'_, PyAny>>,
    inertia: Option<&Bound<'_, PyAny>>,
) -> PyResult<LinkInertia> {
    let com = match com {
        Some(c) => Vector3::from_column_slice(&vec1(c, "com", 3)?),
        None => Vector3::zeros(),
    };
    let inertia = match inertia {
        Some(i) => mat3(i, "inertia")?,
        None => Matrix3::zeros(),
    };
    Ok(LinkInertia::new(mass, com, inertia))
}

impl PyModel {
    /// The model under `edit`, recorded in its origin (no URDF parsing).
    fn derive(&self, py: Python<'_>, edit: Edit) -> PyResult<PyModel> {
        let model = py.detach(|| edit.apply(&self.model)).map_err(map_err)?;
        let mut origin = self.origin().clone();
        origin.edits.push(edit);
        Ok(PyModel::wrap(Arc::new(model), Arc::new(origin)))
    }
}

/// A `types.LinkInertia` (`{"mass", "com", "inertia"}`) of NumPy values.
fn inertia_dict<'py>(py: Python<'py>, li: &LinkInertia) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    d.set_item("mass", li.mass)?;
    d.set_item("com", to_np1(py, li.com.as_slice()))?;
    d.set_item("inertia", to_np2(py, &li.inertia))?;
    crate::convert::typed(d, "LinkInertia")
}

#[pymethods]
impl PyModel {
    /// The gravity vector: gravity's acceleration in the world frame (m/s²), as Rust's
    /// `Model::gravity_vector` (`with_gravity` makes a model with another one; the joint
    /// torques it causes are `gravity_forces(q)`).
    #[getter]
    fn gravity_vector<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        to_np1(py, self.model.gravity_vector().as_slice())
    }

    /// A new model with gravity `g` (m/s², world frame): e.g. `[0, 0, 0]` to study the
    /// inertial terms alone.
    fn with_gravity(&self, py: Python<'_>, g: &Bound<'_, PyAny>) -> PyResult<PyModel> {
        crate::errors::guard(|| {
            let g = vec1(g, "g", 3)?;
            self.derive(py, Edit::Gravity([g[0], g[1], g[2]]))
        })
    }

    /// The armature of each joint (reflected rotor inertia: kg·m², kg for prismatic
    /// joints), in coordinate order.
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        to_np1(py, &self.model.armature().collect::<Vec<_>>())
    }

    /// A new model with armature `values` (one per joint, coordinate order): the
    /// reflected inertia `I_rotor · ratio²` of each actuator, added to the diagonal of
    /// `A(q)`, to RNEA's `τ` and to ABA exactly as Pinocchio's `model.armature`. For a
    /// macro/mini system the tool does not feel the macro's armature beyond the mini's
    /// inertia (Theorem 1 bounds it).
    fn with_armature(&self, py: Python<'_>, values: &Bound<'_, PyAny>) -> PyResult<PyModel> {
        crate::errors::guard(|| {
            let v = vec1(values, "values", self.model.dof())?;
            self.derive(py, Edit::Armature(v))
        })
    }

    /// The sub-robot from joint `joint` on, its base (the joint's parent link) held
    /// fixed and taken as the world frame: for a macro/mini system, the mini alone
    /// (paper Eq. 3, `A₂₂ = A_m`). Its joints keep their names and order.
    fn subtree(&self, py: Python<'_>, joint: &str) -> PyResult<PyModel> {
        crate::errors::guard(|| self.derive(py, Edit::Subtree(joint.to_string())))
    }

    /// A new model with the mass properties of URDF link `link` replaced: `mass` (kg),
    /// `com` (m, link frame) and `inertia` (3×3, kg·m², about the centre of mass in the
    /// link frame); `mass=0` with no `com`/`inertia` makes it massless. Checked like a
    /// URDF inertia. A sub-model (`subtree`) keeps no description to rebuild from: edit
    /// the whole model first, then take the subtree.
    #[pyo3(signature = (link, mass, com=None, inertia=None))]
    fn with_link_inertia(
        &self,
        py: Python<'_>,
        link: &str,
        #[pyo3(from_py_with = crate::args::mass)] mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyModel> {
        crate::errors::guard(|| {
            let li = match (mass, com, inertia) {
                (0.0, None, None) => None,
                (m, c, i) => Some(link_inertia(m, c, i)?),
            };
            self.derive(
                py,
                Edit::LinkInertia {
                    link: link.to_string(),
                    inertia: li,
                },
            )
        })
    }

    /// A new model holding a payload (a grasped object, a tool) rigidly at link `frame`:
    /// `mass` (kg), `com` (m) and `inertia` (3×3, kg·m², about the centre of mass) in
    /// `frame`'s axes and origin; no `com`/`inertia`: a point mass at the frame's origin.
    /// It becomes a frame named `name` and merges into the body carrying `frame`. For a
    /// point mass m at the operational point, the position task's Λ grows by exactly
    /// m·I₃. Rebuilt from the description (not for a real-time loop).
    #[pyo3(signature = (frame, mass, com=None, inertia=None, name="payload"))]
    fn with_payload(
        &self,
        py: Python<'_>,
        #[pyo3(from_py_with = crate::args::frame)] frame: PyBackedStr,
        #[pyo3(from_py_with = crate::args::mass)] mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<PyModel> {
        crate::errors::guard(|| {
            let edit = Edit::Payload {
                name: name.to_string(),
                frame: frame.to_string(),
                inertia: link_inertia(mass, com, inertia)?,
            };
            self.derive(py, edit)
        })
    }

    /// A new model with payload `name` detached (the model it was attached to).
    #[pyo3(signature = (name="payload"))]
    fn without_payload(&self, py: Python<'_>, name: &str) -> PyResult<PyModel> {
        crate::errors::guard(|| self.derive(py, Edit::Detach(name.to_string())))
    }

    /// The names of the attached payloads, in the order they were attached (Rust
    /// `Model::payload_names`).
    #[getter]
    fn payload_names(&self) -> Vec<String> {
        self.model.payload_names()
    }

    /// Deprecated: the names of the attached payloads, `payload_names`.
    #[getter]
    fn payloads(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        crate::errors::deprecated(py, c"Model.payloads is deprecated: use Model.payload_names")?;
        Ok(self.payload_names())
    }

    /// The URDF links' mass properties as described (before fixed links are merged):
    /// `{link: {"mass", "com", "inertia"}}`, massless links omitted; `com` in the link
    /// frame, `inertia` about the centre of mass in link axes.
    #[getter]
    fn link_inertias<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::errors::guard(|| {
            let b = self.model.to_builder().map_err(map_err)?;
            let d = PyDict::new(py);
            for name in b.link_names() {
                if let Some(li) = b.link_inertia(name) {
                    d.set_item(name, inertia_dict(py, li)?)?;
                }
            }
            Ok(d)
        })
    }

    /// The moving bodies' mass properties, one per joint in coordinate order (each the
    /// links welded to that joint's child, merged): a list of `{"mass", "com",
    /// "inertia"}` in the body frame (its z axis along the joint axis).
    fn body_inertias<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        (0..self.model.dof())
            .map(|k| inertia_dict(py, &self.model.body_inertia(k)))
            .collect()
    }
}
