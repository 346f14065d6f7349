//! `mjcf_visual_geoms`: the geoms of an MJCF file as the viewer draws them, each an
//! `opspace.types.VisualGeom` (a dict whose keys are also attributes).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_np1, to_np2, typed};
use crate::errors::map_err;

/// Every geom of every body of the MJCF file at `path`, in the document's order, each a
/// `VisualGeom`: `name` (or None), `frame` (the body's frame name in the model loaded
/// from the file, "world" for the world's geoms), `kind` ("plane", "sphere", "capsule",
/// "ellipsoid", "cylinder", "box", "mesh", "hfield", "sdf"), `size` (MJCF's, a
/// `fromto`'s half-length folded in), `rot` and `pos` (the pose in the frame, the
/// `<frame>`s around the geom composed), for a mesh `mesh` (the asset's name), `file`
/// (the compiler's `meshdir` under the file's folder and the asset's file, or None with
/// the reason in `unavailable`) and `scale`, `rgba` (the geom's, or its material's as
/// MuJoCo chooses), `group` and `collides` (contype or conaffinity not 0). `includes`
/// as for `Model.from_mjcf`.
#[pyfunction]
#[pyo3(signature = (path, includes="model_folder"))]
pub fn mjcf_visual_geoms<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    includes: &str,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    crate::errors::guard(|| {
        let policy = crate::model::include_policy(includes)?;
        let geoms = py
            .detach(|| opspace::model::mjcf::visual_geoms(&path, policy))
            .map_err(map_err)?;
        geoms
            .iter()
            .map(|g| {
                let d = PyDict::new(py);
                d.set_item("name", g.name.as_deref())?;
                d.set_item("frame", &g.frame)?;
                d.set_item("kind", g.kind.as_str())?;
                d.set_item("size", to_np1(py, &g.size))?;
                d.set_item("rot", to_np2(py, &g.rot))?;
                d.set_item("pos", to_np1(py, g.pos.as_slice()))?;
                let m = g.mesh.as_ref();
                d.set_item("mesh", m.map(|m| m.name.as_str()))?;
                d.set_item(
                    "file",
                    m.and_then(|m| m.file.as_ref())
                        .map(|f| f.display().to_string()),
                )?;
                d.set_item("unavailable", m.and_then(|m| m.unavailable.as_deref()))?;
                d.set_item("scale", m.map(|m| to_np1(py, m.scale.as_slice())))?;
                d.set_item("rgba", to_np1(py, &g.rgba))?;
                d.set_item("group", g.group)?;
                d.set_item("collides", g.collides)?;
                typed(d, "VisualGeom")
            })
            .collect()
    })
}
