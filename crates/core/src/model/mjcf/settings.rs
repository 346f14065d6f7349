//! The document's settings: the `<compiler>` attributes that change how numbers and
//! inertias are read, the mesh assets (their files resolved against the model's folder
//! and `meshdir`) and the default classes — what the loader and the visual geoms read
//! a document with.

use std::path::Path;

use super::attrs::{self, bad, Units};
use super::defaults::{Defaults, Kind, View, MAIN};
use super::inertia::{Compiler, FromGeom, MeshAsset};
use super::tree::Element;
use crate::error::Result;

/// The document's `<compiler>` settings (its mesh assets' files resolved against
/// `folder` and `meshdir`) and its default classes.
pub(crate) fn settings(
    root: &Element,
    folder: Option<&Path>,
) -> Result<(Units, Compiler, Defaults)> {
    let mut units = Units::default();
    let mut compiler = Compiler::default();
    let mut meshdir: Option<String> = None;
    for c in root.children_named("compiler") {
        read_compiler(c, &mut units, &mut compiler, &mut meshdir)?;
    }
    let defaults = Defaults::read(root)?;
    let base = folder.map(Path::to_path_buf).unwrap_or_default();
    let mesh_base = match &meshdir {
        Some(d) => base.join(d),
        None => base.clone(),
    };
    for section in root.children_named("asset") {
        for m in section.children_named("mesh") {
            read_mesh(m, &defaults, &mesh_base, &mut compiler)?;
        }
    }
    Ok((units, compiler, defaults))
}

fn read_compiler(
    c: &Element,
    units: &mut Units,
    compiler: &mut Compiler,
    meshdir: &mut Option<String>,
) -> Result<()> {
    for (k, v) in &c.attrs {
        match k.as_str() {
            "angle" => {
                units.degrees = match v.trim() {
                    "degree" => true,
                    "radian" => false,
                    other => return Err(bad(c, k, format!("is '{other}', not degree or radian"))),
                }
            }
            "eulerseq" => units.eulerseq = attrs::eulerseq(c, v)?,
            "autolimits" => {
                compiler.autolimits = attrs::tristate(c, k, v)?
                    .ok_or_else(|| bad(c, k, "is 'auto', not true or false"))?
            }
            "inertiafromgeom" => {
                compiler.from_geom = match attrs::tristate(c, k, v)? {
                    Some(true) => FromGeom::Always,
                    Some(false) => FromGeom::Never,
                    None => FromGeom::Auto,
                }
            }
            "inertiagrouprange" => {
                let [lo, hi] = attrs::fixed::<2>(c, k, v)?;
                compiler.group_range = (lo as i64, hi as i64);
            }
            "boundmass" => compiler.boundmass = attrs::number(c, k, v)?,
            "boundinertia" => compiler.boundinertia = attrs::number(c, k, v)?,
            "balanceinertia" => {
                compiler.balanceinertia = attrs::tristate(c, k, v)?.unwrap_or(false)
            }
            "settotalmass" => compiler.settotalmass = attrs::number(c, k, v)?,
            "meshdir" => *meshdir = Some(v.clone()),
            "assetdir" if meshdir.is_none() => *meshdir = Some(v.clone()),
            "coordinate" if v.trim() == "global" => {
                return Err(bad(
                    c,
                    k,
                    "is 'global', which MuJoCo no longer reads; only local coordinates are",
                ))
            }
            _ => {}
        }
    }
    Ok(())
}

fn read_mesh(m: &Element, defaults: &Defaults, base: &Path, compiler: &mut Compiler) -> Result<()> {
    let v = View::new(m, Kind::Mesh, MAIN, defaults)?;
    let Some(file) = v.get("file") else {
        // A mesh given by its vertices in the file: no file to read.
        return Ok(());
    };
    let name = match m.attr("name") {
        Some(n) => n.to_string(),
        None => Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let three = |attr: &str| -> Result<Option<[f64; 3]>> {
        v.get(attr)
            .map(|t| attrs::fixed::<3>(m, attr, t))
            .transpose()
    };
    let mut options = crate::model::mesh::MeshOptions::default();
    if let Some(x) = three("scale")? {
        options.scale = x;
    }
    if let Some(x) = three("refpos")? {
        options.refpos = x;
    }
    if let Some(t) = v.get("refquat") {
        options.refquat = attrs::fixed::<4>(m, "refquat", t)?;
    }
    if let Some(t) = v.get("inertia") {
        options.inertia =
            crate::model::mesh::MeshInertia::from_keyword(t.trim()).ok_or_else(|| {
                bad(
                    m,
                    "inertia",
                    format!("is '{t}', not convex, exact, legacy or shell"),
                )
            })?;
    }
    compiler.meshes.insert(
        name,
        MeshAsset {
            file: base.join(file),
            options,
        },
    );
    Ok(())
}
