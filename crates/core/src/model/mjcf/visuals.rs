//! The geoms of an MJCF file as a viewer draws them: each geom of each body on the
//! frame the loader gives that body (the world's geoms on `world`), with its shape, its
//! pose in that frame, its mesh file, its colour, its group and whether it collides.
//!
//! The file is read as the loader reads it (includes, default classes, the
//! `<compiler>`'s units and `meshdir`/`assetdir`), and its bodies are walked by the
//! loader's walk, so the frame names are the model's. A geom's pose composes the
//! `<frame>`s around it with its own `pos` and orientation, or its `fromto` (the
//! segment's midpoint, `z` along it, the half-length folded into `size`). A mesh geom's
//! pose places the mesh file's own coordinates (times the asset's `scale`): MuJoCo
//! re-centres a mesh at its centre of mass internally and moves the geom's frame to
//! match, which leaves the drawn mesh where the file's coordinates put it.
//!
//! The colour is MuJoCo's: the geom's `rgba` (its own or its class's) when it is not
//! MuJoCo's default `0.5 0.5 0.5 1`, else its material's `rgba` (default `1 1 1 1`),
//! else the default.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};

use super::attrs::Pose;
use super::attrs::{self, bad};
use super::bodies::{PlacedGeom, Walk};
use super::defaults::{Defaults, Kind, View, MAIN};
use super::inertia::{Compiler, FromGeom};
use super::tree::{self, parse_error, Element, IncludePolicy};
use crate::error::Result;
use crate::model::ModelBuilder;

/// A geom's shape (its `type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomKind {
    /// `plane`: `size` is the half-lengths in x and y (0: infinite) and the grid spacing.
    Plane,
    /// `sphere`: `size[0]` is the radius.
    Sphere,
    /// `capsule`: radius and half-length of the cylinder between the caps, along z.
    Capsule,
    /// `ellipsoid`: the three semi-axes.
    Ellipsoid,
    /// `cylinder`: radius and half-length, along z.
    Cylinder,
    /// `box`: the three half-sizes.
    Box,
    /// `mesh`: the shape of a mesh asset ([`VisualGeom::mesh`]).
    Mesh,
    /// `hfield`: a height field (terrain; not described further).
    HeightField,
    /// `sdf`: a signed-distance field of a plugin (not described further).
    Sdf,
}

impl GeomKind {
    /// MJCF's name of the shape.
    pub fn as_str(&self) -> &'static str {
        match self {
            GeomKind::Plane => "plane",
            GeomKind::Sphere => "sphere",
            GeomKind::Capsule => "capsule",
            GeomKind::Ellipsoid => "ellipsoid",
            GeomKind::Cylinder => "cylinder",
            GeomKind::Box => "box",
            GeomKind::Mesh => "mesh",
            GeomKind::HeightField => "hfield",
            GeomKind::Sdf => "sdf",
        }
    }

    fn parse(text: &str) -> Option<GeomKind> {
        Some(match text {
            "plane" => GeomKind::Plane,
            "sphere" => GeomKind::Sphere,
            "capsule" => GeomKind::Capsule,
            "ellipsoid" => GeomKind::Ellipsoid,
            "cylinder" => GeomKind::Cylinder,
            "box" => GeomKind::Box,
            "mesh" => GeomKind::Mesh,
            "hfield" => GeomKind::HeightField,
            "sdf" => GeomKind::Sdf,
            _ => return None,
        })
    }
}

/// The mesh asset of a mesh geom.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualMesh {
    /// The asset's name (its `name`, else its file's stem).
    pub name: String,
    /// The mesh file: the model's folder, the compiler's `meshdir` (or `assetdir`) and the
    /// asset's `file` joined; `None` when there is no such file (see `unavailable`).
    pub file: Option<PathBuf>,
    /// Why `file` is `None`: the file is missing, or the asset has its vertices in the
    /// document.
    pub unavailable: Option<String>,
    /// The asset's `scale`, applied to the file's coordinates.
    pub scale: Vector3<f64>,
}

/// One geom of the model, as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualGeom {
    /// The geom's `name`, if it has one.
    pub name: Option<String>,
    /// The frame it is on: its body's frame name in the model (`world` for the world's).
    pub frame: String,
    /// Its shape.
    pub kind: GeomKind,
    /// `size` in MJCF's convention for `kind` (entries not given are 0), with a
    /// `fromto`'s half-length in it (a capsule's or cylinder's `size[1]`, a box's or
    /// ellipsoid's `size[2]`, whose `size[1]` is then `size[0]`).
    pub size: [f64; 3],
    /// Its orientation in the frame.
    pub rot: Matrix3<f64>,
    /// Its position in the frame.
    pub pos: Vector3<f64>,
    /// The mesh asset, for a mesh geom.
    pub mesh: Option<VisualMesh>,
    /// Its colour (module doc).
    pub rgba: [f64; 4],
    /// Its `group` (MuJoCo's viewer shows groups 0, 1 and 2).
    pub group: i64,
    /// Whether it takes part in collisions: `contype` or `conaffinity` is not 0.
    pub collides: bool,
}

/// MuJoCo's colour of a geom that sets none.
const DEFAULT_RGBA: [f64; 4] = [0.5, 0.5, 0.5, 1.0];
/// MuJoCo's colour of a material that sets none.
const MATERIAL_RGBA: [f64; 4] = [1.0, 1.0, 1.0, 1.0];

/// Every geom of every body of the MJCF file at `path`, in the document's order (its
/// includes under `includes`).
///
/// ```
/// # use opspace_core as opspace;
/// # let dir = std::env::temp_dir().join(format!("opspace-visuals-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir)?;
/// let file = dir.join("arm.xml");
/// std::fs::write(&file, r#"<mujoco><worldbody><body name="arm">
///   <joint axis="0 1 0"/>
///   <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05" rgba="1 0 0 1"/>
/// </body></worldbody></mujoco>"#)?;
/// let geoms = opspace::model::mjcf::visual_geoms(&file, Default::default())?;
/// assert_eq!(geoms[0].frame, "arm");
/// assert_eq!(geoms[0].size, [0.05, 0.25, 0.0]);
/// assert!((geoms[0].pos.z + 0.25).abs() < 1e-15);
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn visual_geoms(path: impl AsRef<Path>, includes: IncludePolicy) -> Result<Vec<VisualGeom>> {
    let path = path.as_ref();
    let text = crate::model::xml::read_bounded(path)?;
    let root = tree::read(&text, &path.display().to_string(), Some(path), includes)?;
    geoms_of(&root, path.parent())
}

fn geoms_of(root: &Element, folder: Option<&Path>) -> Result<Vec<VisualGeom>> {
    let (units, compiler, defaults) = super::settings::settings(root, folder)?;
    let materials = materials(root, &defaults)?;
    let inline = inline_meshes(root);
    // The walk names the frames; the bodies' masses are not needed (a mesh geom's is
    // not computed), so only `<inertial>`s are read.
    let mut names_only = compiler.clone();
    names_only.from_geom = FromGeom::Never;
    let mut walk = Walk::new(&units, &defaults, &names_only, ModelBuilder::new("visuals"));
    let mut worlds = root.children_named("worldbody").peekable();
    if worlds.peek().is_none() {
        return Err(parse_error(&root.file, root.line, "no <worldbody>"));
    }
    for w in worlds {
        walk.world(w)?;
    }
    let ctx = Ctx {
        defaults: &defaults,
        compiler: &compiler,
        materials: &materials,
        inline: &inline,
    };
    walk.geoms.iter().map(|g| geom(g, &walk, &ctx)).collect()
}

/// What a geom is read against.
struct Ctx<'a> {
    defaults: &'a Defaults,
    compiler: &'a Compiler,
    /// Each material's colour.
    materials: &'a HashMap<String, [f64; 4]>,
    /// The names of the mesh assets without a file (vertices in the document).
    inline: &'a [String],
}

fn rgba(el: &Element, text: &str) -> Result<[f64; 4]> {
    attrs::fixed::<4>(el, "rgba", text)
}

/// The colour of each `<material>` of the `<asset>` sections.
fn materials(root: &Element, defaults: &Defaults) -> Result<HashMap<String, [f64; 4]>> {
    let mut out = HashMap::new();
    for section in root.children_named("asset") {
        for m in section.children_named("material") {
            let v = View::new(m, Kind::Material, MAIN, defaults)?;
            let Some(name) = m.attr("name") else {
                continue;
            };
            let c = match v.get("rgba") {
                Some(t) => rgba(m, t)?,
                None => MATERIAL_RGBA,
            };
            out.insert(name.to_string(), c);
        }
    }
    Ok(out)
}

/// The names of the mesh assets given by their vertices (no `file`).
fn inline_meshes(root: &Element) -> Vec<String> {
    root.children_named("asset")
        .flat_map(|s| s.children_named("mesh"))
        .filter(|m| m.attr("file").is_none())
        .filter_map(|m| m.attr("name").map(str::to_string))
        .collect()
}

fn geom<'a>(p: &PlacedGeom<'a>, walk: &Walk<'a>, ctx: &Ctx<'a>) -> Result<VisualGeom> {
    let g = p.el;
    let v = View::new(g, Kind::Geom, p.childclass, ctx.defaults)?;
    let type_text = v.get("type").unwrap_or("sphere").trim();
    let Some(kind) = GeomKind::parse(type_text) else {
        return Err(bad(g, "type", format!("is '{type_text}', not a geom type")));
    };
    let mut size = [0.0; 3];
    if let Some(t) = v.get("size") {
        let s = attrs::numbers(g, "size", t)?;
        if s.len() > 3 {
            return Err(bad(
                g,
                "size",
                format!("holds {} numbers, at most 3", s.len()),
            ));
        }
        size[..s.len()].copy_from_slice(&s);
    }
    if let Some(ft) = v.get("fromto") {
        let f = attrs::fixed::<6>(g, "fromto", ft)?;
        let half = (Vector3::new(f[0], f[1], f[2]) - Vector3::new(f[3], f[4], f[5])).norm() / 2.0;
        if half < 1e-12 {
            return Err(bad(g, "fromto", "has coincident ends"));
        }
        match kind {
            GeomKind::Capsule | GeomKind::Cylinder => size[1] = half,
            GeomKind::Box | GeomKind::Ellipsoid => {
                size[1] = size[0];
                size[2] = half;
            }
            _ => {
                return Err(bad(
                    g,
                    "fromto",
                    format!("is not allowed on a {} geom", kind.as_str()),
                ))
            }
        }
    }
    let own: Pose = walk.pose_of(&|a| v.get(a), g)?;
    let pose = p.at.then(&own);
    let mesh = if kind == GeomKind::Mesh {
        Some(mesh(&v, ctx)?)
    } else {
        None
    };
    let own_rgba = match v.get("rgba") {
        Some(t) => rgba(g, t)?,
        None => DEFAULT_RGBA,
    };
    let rgba = match v.get("material") {
        Some(m) if own_rgba == DEFAULT_RGBA => match ctx.materials.get(m.trim()) {
            Some(c) => *c,
            None => return Err(bad(g, "material", format!("names '{m}', not a material"))),
        },
        _ => own_rgba,
    };
    let int = |a: &str, default: i64| -> Result<i64> {
        match v.get(a) {
            None => Ok(default),
            Some(t) => {
                let x = attrs::number(g, a, t)?;
                if x.fract() != 0.0 {
                    return Err(bad(g, a, format!("is {x}, not an integer")));
                }
                Ok(x as i64)
            }
        }
    };
    Ok(VisualGeom {
        name: g.attr("name").map(str::to_string),
        frame: p.link.clone(),
        kind,
        size,
        rot: pose.rot,
        pos: pose.pos,
        mesh,
        rgba,
        group: int("group", 0)?,
        collides: int("contype", 1)? != 0 || int("conaffinity", 1)? != 0,
    })
}

/// The mesh asset of mesh geom `v`.
fn mesh(v: &View<'_>, ctx: &Ctx<'_>) -> Result<VisualMesh> {
    let g = v.el;
    let Some(name) = v.get("mesh").map(str::trim) else {
        return Err(bad(g, "mesh", "is missing on a mesh geom"));
    };
    if let Some(asset) = ctx.compiler.meshes.get(name) {
        let found = asset.file.is_file();
        return Ok(VisualMesh {
            name: name.to_string(),
            file: found.then(|| asset.file.clone()),
            unavailable: (!found).then(|| format!("file '{}' not found", asset.file.display())),
            scale: Vector3::from(asset.options.scale),
        });
    }
    if ctx.inline.iter().any(|n| n == name) {
        return Ok(VisualMesh {
            name: name.to_string(),
            file: None,
            unavailable: Some("its vertices are in the document, not in a file".into()),
            scale: Vector3::repeat(1.0),
        });
    }
    Err(bad(g, "mesh", format!("names '{name}', not a mesh asset")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder of the test's own, removed at the end.
    struct Dir(PathBuf);
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    fn dir(tag: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("opspace-visuals-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(d.join("assets")).unwrap();
        Dir(d)
    }

    const DOC: &str = r#"<mujoco model="v">
  <compiler angle="degree" meshdir="assets"/>
  <default>
    <geom rgba="0.5 0.5 0.5 1"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="2" material="red"/></default>
    <default class="blue"><geom rgba="0 0 1 1"/><mesh scale="2 2 2"/></default>
  </default>
  <asset>
    <material name="red" rgba="1 0 0 1"/>
    <material name="plain"/>
    <mesh name="part" file="part.stl" scale="1 -1 1"/>
    <mesh file="other.stl" class="blue"/>
    <mesh name="gone" file="missing.stl"/>
    <mesh name="cube" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" material="plain"/>
    <body name="base" pos="0 0 1">
      <geom type="box" size="0.1 0.2 0.3"/>
      <body childclass="visual" pos="1 0 0">
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <joint axis="0 0 1"/>
        <geom name="seg" type="capsule" fromto="0 0 0 0 0 0.4" size="0.05"/>
        <frame pos="0 1 0" euler="0 0 90">
          <geom name="shell" type="mesh" mesh="part" pos="1 0 0"/>
          <geom type="mesh" mesh="other" class="blue"/>
        </frame>
        <geom type="mesh" mesh="gone" group="3"/>
        <geom type="mesh" mesh="cube" material="red" rgba="0 1 0 1"/>
        <geom type="ellipsoid" fromto="0 0 0 0 0.2 0" size="0.1"/>
      </body>
    </body>
  </worldbody>
</mujoco>"#;

    fn read(d: &Dir, text: &str) -> Result<Vec<VisualGeom>> {
        let f = d.0.join("robot.xml");
        std::fs::write(&f, text).unwrap();
        visual_geoms(&f, IncludePolicy::ModelFolder)
    }

    #[test]
    fn geoms_on_their_frames_with_classes_frames_fromto_and_meshdir() {
        let d = dir("main");
        for f in ["part.stl", "other.stl"] {
            std::fs::write(d.0.join("assets").join(f), "solid x\nendsolid x\n").unwrap();
        }
        let g = read(&d, DOC).unwrap();
        assert_eq!(g.len(), 8);
        let frames: Vec<&str> = g.iter().map(|x| x.frame.as_str()).collect();
        // The unnamed body is MuJoCo's body 2: `body2`, as the loader names it.
        assert_eq!(
            frames,
            ["world", "base", "body2", "body2", "body2", "body2", "body2", "body2"]
        );
        let model = crate::model::Model::from_mjcf_file(d.0.join("robot.xml")).unwrap();
        for x in &g {
            assert!(model.frame_names().any(|n| n == x.frame), "{}", x.frame);
        }
        // The world's plane: its material's default colour; it collides.
        assert_eq!(g[0].kind, GeomKind::Plane);
        assert_eq!(g[0].rgba, [1.0, 1.0, 1.0, 1.0]);
        assert!(g[0].collides && g[0].group == 0);
        // The body's box: its sizes as given, the default colour.
        assert_eq!(g[1].kind, GeomKind::Box);
        assert_eq!(g[1].size, [0.1, 0.2, 0.3]);
        assert_eq!(g[1].rgba, DEFAULT_RGBA);
        // The childclass: no collisions, group 2, the class's material.
        let seg = &g[2];
        assert_eq!(seg.name.as_deref(), Some("seg"));
        assert!(!seg.collides && seg.group == 2);
        assert_eq!(seg.rgba, [1.0, 0.0, 0.0, 1.0]);
        // fromto: the midpoint, z along the segment, the half-length as size[1].
        assert_eq!(seg.size, [0.05, 0.2, 0.0]);
        assert!((seg.pos - Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-15);
        assert!((seg.rot.column(2).abs() - Vector3::z()).norm() < 1e-12);
        // A mesh in a frame: the frame's pose composed with the geom's.
        let shell = &g[3];
        assert_eq!(shell.kind, GeomKind::Mesh);
        assert!((shell.pos - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
        assert!((shell.rot * Vector3::x() - Vector3::y()).norm() < 1e-12);
        let m = shell.mesh.as_ref().unwrap();
        assert_eq!(m.name, "part");
        assert_eq!(
            m.file.as_deref(),
            Some(d.0.join("assets/part.stl").as_path())
        );
        assert_eq!(m.scale, Vector3::new(1.0, -1.0, 1.0));
        assert!(m.unavailable.is_none());
        // A mesh named by its file's stem, its scale from the mesh's class; the geom's
        // class colour wins over the childclass's material.
        let other = g[4].mesh.as_ref().unwrap();
        assert_eq!(other.name, "other");
        assert_eq!(other.scale, Vector3::repeat(2.0));
        assert_eq!(g[4].rgba, [0.0, 0.0, 1.0, 1.0]);
        // A missing file and a mesh of vertices: listed, with the reason.
        let gone = g[5].mesh.as_ref().unwrap();
        assert!(
            gone.file.is_none() && gone.unavailable.as_deref().unwrap().contains("missing.stl")
        );
        assert_eq!(g[5].group, 3);
        let cube = g[6].mesh.as_ref().unwrap();
        assert!(cube.file.is_none() && cube.unavailable.as_deref().unwrap().contains("vertices"));
        // An rgba of the geom's own wins over its material.
        assert_eq!(g[6].rgba, [0.0, 1.0, 0.0, 1.0]);
        // An ellipsoid's fromto: size[1] = size[0], size[2] the half-length, z along y.
        assert_eq!(g[7].size, [0.1, 0.1, 0.1]);
        assert!((g[7].pos - Vector3::new(0.0, 0.1, 0.0)).norm() < 1e-15);
        assert!((g[7].rot.column(2).abs() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn a_site_named_like_a_body_leaves_the_body_its_name() {
        let d = dir("names");
        let g = read(
            &d,
            r#"<mujoco><worldbody><site name="hand"/>
               <body name="hand"><geom size="0.1"/></body></worldbody></mujoco>"#,
        )
        .unwrap();
        assert_eq!(g[0].frame, "hand");
        assert_eq!(g[0].kind, GeomKind::Sphere);
    }

    #[test]
    fn errors_name_the_element() {
        let d = dir("errors");
        let cases = [
            (r#"<geom type="blob"/>"#, "'type' is 'blob'"),
            (
                r#"<geom type="mesh" mesh="nope"/>"#,
                "names 'nope', not a mesh asset",
            ),
            (r#"<geom type="mesh"/>"#, "'mesh' is missing"),
            (r#"<geom material="nope"/>"#, "names 'nope', not a material"),
            (
                r#"<geom type="sphere" fromto="0 0 0 0 0 1" size="1"/>"#,
                "not allowed on a sphere",
            ),
            (
                r#"<geom type="capsule" fromto="0 0 0 0 0 0" size="1"/>"#,
                "coincident",
            ),
            (r#"<geom size="1 2 3 4"/>"#, "at most 3"),
            (r#"<geom group="1.5"/>"#, "not an integer"),
        ];
        for (geom, want) in cases {
            let doc =
                format!("<mujoco><worldbody><body name=\"b\">{geom}</body></worldbody></mujoco>");
            let e = read(&d, &doc).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains("<geom"), "{geom}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        let e = read(&d, "<mujoco/>").unwrap_err().to_string();
        assert!(e.contains("no <worldbody>"), "{e}");
    }
}
