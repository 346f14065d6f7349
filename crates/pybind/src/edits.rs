//! The steps from a loaded model to a derived one ([`Edit`]: another gravity, a link's
//! mass properties, a subtree, armature, …), as a model's origin records them and its
//! pickle carries them, and a link inertia's pickled form.

use opspace::nalgebra::{Matrix3, Vector3};
use opspace::{LinkInertia, Model};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// One step from a loaded model to a derived one.
#[derive(Clone, Debug)]
pub enum Edit {
    /// `Model::with_gravity`.
    Gravity([f64; 3]),
    /// `ModelBuilder::set_link_inertia` (rebuilding from the model's description).
    LinkInertia {
        link: String,
        inertia: Option<LinkInertia>,
    },
    /// `Model::subtree_model` at the named joint.
    Subtree(String),
    /// `Model::with_armature`.
    Armature(Vec<f64>),
    /// `Model::with_payload`.
    Payload {
        name: String,
        frame: String,
        inertia: LinkInertia,
    },
    /// `Model::without_payload`.
    Detach(String),
}

impl Edit {
    /// The model `model` becomes under this edit.
    pub fn apply(&self, model: &Model) -> opspace::Result<Model> {
        match self {
            Edit::Gravity(g) => model.clone().with_gravity(Vector3::from(*g)),
            Edit::LinkInertia { link, inertia } => {
                model.to_builder()?.set_link_inertia(link, *inertia).build()
            }
            Edit::Subtree(joint) => model.subtree_model(model.idx_v(joint)?),
            Edit::Armature(values) => model.clone().with_armature(values),
            Edit::Payload {
                name,
                frame,
                inertia,
            } => model.with_payload(name, frame, *inertia),
            Edit::Detach(name) => model.without_payload(name),
        }
    }

    /// The edit as a tuple of plain Python values (its pickle).
    pub fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        match self {
            Edit::Gravity(g) => ("gravity", g.to_vec()).into_pyobject(py),
            Edit::LinkInertia { link, inertia } => {
                let li = inertia.as_ref().map(inertia_tuple);
                ("link_inertia", link.as_str(), li).into_pyobject(py)
            }
            Edit::Subtree(j) => ("subtree", j.as_str()).into_pyobject(py),
            Edit::Armature(values) => ("armature", values.clone()).into_pyobject(py),
            Edit::Payload {
                name,
                frame,
                inertia,
            } => (
                "payload",
                name.as_str(),
                frame.as_str(),
                inertia_tuple(inertia),
            )
                .into_pyobject(py),
            Edit::Detach(name) => ("detach", name.as_str()).into_pyobject(py),
        }
    }

    /// The edit from its pickle (any malformed tuple an `OptionError` naming it).
    pub fn from_py(t: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_py_inner(t).map_err(|e| {
            if Python::attach(|py| e.is_instance_of::<crate::errors::Error>(py)) {
                e
            } else {
                crate::errors::option_err(format!("a malformed model edit in a pickle: {e}"))
            }
        })
    }

    fn from_py_inner(t: &Bound<'_, PyAny>) -> PyResult<Self> {
        let kind: String = t.get_item(0)?.extract()?;
        match kind.as_str() {
            "gravity" => {
                let g: Vec<f64> = t.get_item(1)?.extract()?;
                let g: [f64; 3] = g
                    .try_into()
                    .map_err(|_| crate::errors::option_err("gravity edit needs 3 numbers"))?;
                Ok(Edit::Gravity(g))
            }
            "link_inertia" => {
                let link: String = t.get_item(1)?.extract()?;
                let li: Option<InertiaTuple> = t.get_item(2)?.extract()?;
                let inertia = li.map(inertia_from_tuple).transpose()?;
                Ok(Edit::LinkInertia { link, inertia })
            }
            "payload" => Ok(Edit::Payload {
                name: t.get_item(1)?.extract()?,
                frame: t.get_item(2)?.extract()?,
                inertia: inertia_from_tuple(t.get_item(3)?.extract()?)?,
            }),
            "detach" => Ok(Edit::Detach(t.get_item(1)?.extract()?)),
            "subtree" => Ok(Edit::Subtree(t.get_item(1)?.extract()?)),
            "armature" => Ok(Edit::Armature(t.get_item(1)?.extract()?)),
            other => Err(crate::errors::option_err(format!(
                "unknown model edit '{other}' in a pickle"
            ))),
        }
    }
}

/// Mass properties as plain numbers: `(mass, com[3], inertia[9] row-major)`.
pub(crate) type InertiaTuple = (f64, Vec<f64>, Vec<f64>);

pub(crate) fn inertia_tuple(li: &LinkInertia) -> InertiaTuple {
    (
        li.mass,
        li.com.as_slice().to_vec(),
        li.inertia.transpose().as_slice().to_vec(),
    )
}

pub(crate) fn inertia_from_tuple((mass, com, i): InertiaTuple) -> PyResult<LinkInertia> {
    if com.len() != 3 || i.len() != 9 {
        return Err(crate::errors::option_err(
            "an inertia in a pickle needs (mass, com[3], inertia[9])",
        ));
    }
    Ok(LinkInertia::new(
        mass,
        Vector3::from_column_slice(&com),
        Matrix3::from_row_slice(&i),
    ))
}
