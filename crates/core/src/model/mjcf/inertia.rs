//! A body's mass properties: its `<inertial>` (`pos`, orientation, `mass`,
//! `diaginertia` or `fullinertia`), or — as `<compiler inertiafromgeom>` says — the sum of
//! its geoms' (each a solid of `density`, default 1000 kg/m³, or of the given `mass`),
//! then the compiler's `boundmass`, `boundinertia` and `balanceinertia` (`settotalmass` is
//! applied to the whole model by the caller).

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::{Matrix3, Vector3};

use super::attrs::{self, bad, Pose, Units};
use super::defaults::{Defaults, Kind, View};
use super::tree::Element;
use crate::error::Result;
use crate::model::LinkInertia;

/// When the geoms give a body's inertia (`inertiafromgeom`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FromGeom {
    /// Never: a body without `<inertial>` is massless.
    Never,
    /// Always, whatever `<inertial>` says.
    Always,
    /// When the body has no `<inertial>` (MJCF's default).
    Auto,
}

/// A mesh asset: its file and the attributes that change its mass properties.
#[derive(Debug, Clone)]
pub(crate) struct MeshAsset {
    pub file: PathBuf,
    pub options: crate::model::mesh::MeshOptions,
}

/// The `<compiler>` settings the model's structure and inertias depend on, and the
/// mesh assets.
#[derive(Debug, Clone)]
pub(crate) struct Compiler {
    pub autolimits: bool,
    pub from_geom: FromGeom,
    /// Geoms whose `group` is in this range give inertia.
    pub group_range: (i64, i64),
    pub boundmass: f64,
    pub boundinertia: f64,
    pub balanceinertia: bool,
    pub settotalmass: f64,
    pub meshes: HashMap<String, MeshAsset>,
    /// Which mesh files may be read for their inertia.
    pub mesh_files: MeshFiles,
    /// The links' mass properties are given by the caller
    /// ([`ModelBuilder::from_mjcf_str_with_links`](crate::ModelBuilder::from_mjcf_str_with_links)):
    /// mesh geoms are not read.
    pub links_given: bool,
}

/// Where the mesh files read for a geom's inertia may be, as the includes may.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum MeshFiles {
    /// Inside this folder (canonical), after symlinks.
    Inside(PathBuf),
    /// Anywhere the process may read.
    Anywhere,
    /// None: a document read from a string has no folder to find them in.
    NotRead,
}

impl MeshFiles {
    /// The rule of a document in `folder` under `policy`.
    pub fn of(folder: Option<&std::path::Path>, policy: super::tree::IncludePolicy) -> MeshFiles {
        use super::tree::IncludePolicy;
        match (folder, policy) {
            (_, IncludePolicy::Anywhere) => MeshFiles::Anywhere,
            (Some(f), IncludePolicy::ModelFolder) => {
                let f = if f.as_os_str().is_empty() {
                    std::path::Path::new(".")
                } else {
                    f
                };
                f.canonicalize()
                    .map_or(MeshFiles::NotRead, MeshFiles::Inside)
            }
            _ => MeshFiles::NotRead,
        }
    }

    /// `Err` with the reason when `file` may not be read.
    fn check(&self, file: &std::path::Path) -> std::result::Result<(), String> {
        match self {
            MeshFiles::Anywhere => Ok(()),
            MeshFiles::NotRead => {
                Err("a document read from a string without a folder has no mesh files".into())
            }
            MeshFiles::Inside(root) => match file.canonicalize() {
                Ok(real) if real.starts_with(root) => Ok(()),
                Ok(_) => Err(format!(
                    "'{}' is outside the model's folder '{}' (IncludePolicy::Anywhere allows it)",
                    file.display(),
                    root.display()
                )),
                Err(e) => Err(format!("cannot read '{}': {e}", file.display())),
            },
        }
    }
}

impl Default for Compiler {
    fn default() -> Self {
        Compiler {
            autolimits: true,
            from_geom: FromGeom::Auto,
            group_range: (0, 5),
            boundmass: 0.0,
            boundinertia: 0.0,
            balanceinertia: false,
            settotalmass: -1.0,
            meshes: HashMap::new(),
            mesh_files: MeshFiles::NotRead,
            links_given: false,
        }
    }
}

/// The mass properties of body `el` in its frame (`None`: massless). With `skipped`,
/// mesh geoms whose inertia cannot be computed are left out and named there (for a body
/// welded to the world, whose mass is only reported) instead of failing the load.
pub(crate) fn body_inertia(
    el: &Element,
    childclass: &str,
    defaults: &Defaults,
    units: &Units,
    compiler: &Compiler,
    skipped: Option<&mut Vec<String>>,
) -> Result<Option<LinkInertia>> {
    let inertial = el.children_named("inertial").next();
    let from_geoms = match compiler.from_geom {
        FromGeom::Never => false,
        FromGeom::Always => true,
        FromGeom::Auto => inertial.is_none(),
    };
    let li = if from_geoms {
        geoms_inertia(el, childclass, defaults, units, compiler, skipped)?
    } else if let Some(i) = inertial {
        Some(explicit(i, units)?)
    } else {
        None
    };
    Ok(li.map(|li| bounded(li, compiler)))
}

fn explicit(el: &Element, units: &Units) -> Result<LinkInertia> {
    let mass = match el.attr("mass") {
        Some(t) => attrs::number(el, "mass", t)?,
        None => return Err(bad(el, "mass", "is missing")),
    };
    let pos = match el.attr("pos") {
        Some(t) => attrs::vec3(el, "pos", t)?,
        None => return Err(bad(el, "pos", "is missing")),
    };
    let rot = attrs::orientation(el, units, |a| el.attr(a))?;
    let local = match (el.attr("diaginertia"), el.attr("fullinertia")) {
        (Some(d), None) => Matrix3::from_diagonal(&attrs::vec3(el, "diaginertia", d)?),
        (None, Some(f)) => {
            let [xx, yy, zz, xy, xz, yz] = attrs::fixed::<6>(el, "fullinertia", f)?;
            Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
        }
        (Some(_), Some(_)) => {
            return Err(bad(el, "fullinertia", "is given with diaginertia"));
        }
        (None, None) => return Err(bad(el, "diaginertia", "is missing (or fullinertia)")),
    };
    Ok(LinkInertia::new(mass, pos, rot * local * rot.transpose()))
}

/// The sum of the geoms' mass properties (`None` when they have none).
fn geoms_inertia(
    el: &Element,
    childclass: &str,
    defaults: &Defaults,
    units: &Units,
    compiler: &Compiler,
    mut skipped: Option<&mut Vec<String>>,
) -> Result<Option<LinkInertia>> {
    let mut parts: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = Vec::new();
    let ctx = Ctx {
        defaults,
        units,
        compiler,
    };
    collect_geoms(
        el,
        childclass,
        &ctx,
        &Pose::identity(),
        &mut parts,
        &mut skipped,
        0,
    )?;
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    if mass <= 0.0 {
        return Ok(None);
    }
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for (m, c, i) in &parts {
        let d = c - com;
        inertia += i + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * *m;
    }
    Ok(Some(LinkInertia::new(mass, com, inertia)))
}

/// What the geoms are read with.
struct Ctx<'a> {
    defaults: &'a Defaults,
    units: &'a Units,
    compiler: &'a Compiler,
}

/// The geoms of `el` and of the `<frame>`s in it, placed by `at`.
fn collect_geoms(
    el: &Element,
    childclass: &str,
    ctx: &Ctx<'_>,
    at: &Pose,
    parts: &mut Vec<(f64, Vector3<f64>, Matrix3<f64>)>,
    skipped: &mut Option<&mut Vec<String>>,
    depth: usize,
) -> Result<()> {
    let (defaults, units, compiler) = (ctx.defaults, ctx.units, ctx.compiler);
    for g in &el.children {
        if g.tag == "frame" {
            if depth > super::tree::MAX_BODY_DEPTH {
                return Err(bad(g, "pos", "is in frames nested too deep"));
            }
            let cc = g.attr("childclass").unwrap_or(childclass);
            let pos = match g.attr("pos") {
                Some(t) => attrs::vec3(g, "pos", t)?,
                None => Vector3::zeros(),
            };
            let rot = attrs::orientation(g, units, |a| g.attr(a))?;
            let inner = at.then(&Pose { rot, pos });
            collect_geoms(g, cc, ctx, &inner, parts, skipped, depth + 1)?;
            continue;
        }
        if g.tag != "geom" {
            continue;
        }
        let v = View::new(g, Kind::Geom, childclass, defaults)?;
        let group = match v.get("group") {
            Some(t) => attrs::number(g, "group", t)? as i64,
            None => 0,
        };
        if group < compiler.group_range.0 || group > compiler.group_range.1 {
            continue;
        }
        match geom(&v, units, compiler)? {
            Geom::Solid(m, c, i) => {
                parts.push((m, at.pos + at.rot * c, at.rot * i * at.rot.transpose()))
            }
            Geom::Massless => {}
            Geom::MeshUnavailable(_) if compiler.links_given => {}
            Geom::MeshUnavailable(e) => match skipped.as_deref_mut() {
                Some(list) => list.push(e.to_string()),
                None => return Err(e),
            },
        }
    }
    Ok(())
}

/// What a geom adds to its body.
enum Geom {
    /// Mass, centre of mass and inertia about it, in the body's (or frame's) frame.
    Solid(f64, Vector3<f64>, Matrix3<f64>),
    /// Nothing (no volume, no mass, a plane).
    Massless,
    /// A mesh whose inertia cannot be computed (its file missing or unreadable).
    MeshUnavailable(crate::error::Error),
}

/// One geom's mass properties.
fn geom(v: &View<'_>, units: &Units, compiler: &Compiler) -> Result<Geom> {
    let g = v.el;
    let kind = v.get("type").unwrap_or("sphere").trim();
    if matches!(kind, "plane" | "hfield" | "sdf") {
        return Ok(Geom::Massless);
    }
    let shell = match v.get("shellinertia") {
        Some(t) => attrs::tristate(g, "shellinertia", t)?.unwrap_or(false),
        None => false,
    };
    let mut size = [0.0; 3];
    if let Some(t) = v.get("size") {
        let s = attrs::numbers(g, "size", t)?;
        for (k, x) in s.iter().take(3).enumerate() {
            size[k] = *x;
        }
    }
    // The geom's frame: `fromto` (the segment's midpoint, z along it, its half-length
    // the size's last entry), else `pos` and orientation.
    let (rot, pos) = if let Some(ft) = g.attr("fromto").or_else(|| v.get("fromto")) {
        let f = attrs::fixed::<6>(g, "fromto", ft)?;
        let a = Vector3::new(f[0], f[1], f[2]);
        let b = Vector3::new(f[3], f[4], f[5]);
        let d = a - b;
        if d.norm() < 1e-12 {
            return Err(bad(g, "fromto", "has coincident ends"));
        }
        let half = d.norm() / 2.0;
        match kind {
            "capsule" | "cylinder" => size[1] = half,
            "box" | "ellipsoid" => {
                size[1] = size[0];
                size[2] = half;
            }
            _ => return Err(bad(g, "fromto", format!("is not allowed on a {kind} geom"))),
        }
        (
            crate::model::topology::align_z_to(&d.normalize()),
            (a + b) / 2.0,
        )
    } else {
        let pos = match v.get("pos") {
            Some(t) => attrs::vec3(g, "pos", t)?,
            None => Vector3::zeros(),
        };
        (attrs::orientation(g, units, |a| v.get(a))?, pos)
    };
    let (volume, com, unit) = match kind {
        "mesh" => {
            let Some(name) = v.get("mesh") else {
                return Err(bad(g, "mesh", "is missing on a mesh geom"));
            };
            let Some(asset) = compiler.meshes.get(name) else {
                return Ok(Geom::MeshUnavailable(bad(
                    g,
                    "mesh",
                    format!(
                        "names '{name}', not a mesh asset with a file (a mesh given by its vertices in the document is not read); give the body an <inertial>"
                    ),
                )));
            };
            if let Err(why) = compiler.mesh_files.check(&asset.file) {
                return Ok(Geom::MeshUnavailable(bad(
                    g,
                    "mesh",
                    format!("names mesh '{name}', whose file is not read: {why}"),
                )));
            }
            match crate::model::mesh::mesh_mass_properties(&asset.file, &asset.options) {
                Ok(p) => (p.volume, p.com, p.mujoco_inertia()),
                Err(e) => return Ok(Geom::MeshUnavailable(e)),
            }
        }
        other => {
            let Some(kind) = crate::model::geom_inertia::Primitive::from_mjcf(other) else {
                return Err(bad(
                    g,
                    "type",
                    format!("is '{other}', not a geom type with a volume"),
                ));
            };
            use crate::model::geom_inertia::{primitive_mass_properties_of, GeomInertia};
            let mode = if shell {
                GeomInertia::Shell
            } else {
                GeomInertia::Volume
            };
            let (vol, diag) = primitive_mass_properties_of(kind, size, mode);
            (vol, Vector3::zeros(), Matrix3::from_diagonal(&diag))
        }
    };
    let mass = match v.get("mass") {
        // MuJoCo gives a geom of (next to) no volume no mass, whatever its `mass`.
        Some(_) if volume <= 1e-14 => 0.0,
        Some(t) => attrs::number(g, "mass", t)?,
        None => {
            let density = match v.get("density") {
                Some(t) => attrs::number(g, "density", t)?,
                None => 1000.0,
            };
            density * volume
        }
    };
    if mass < 0.0 {
        return Err(bad(g, "mass", format!("gives a negative mass {mass}")));
    }
    if mass == 0.0 {
        return Ok(Geom::Massless);
    }
    // `unit` is per unit density: scaled to the geom's mass.
    let k = if volume > 0.0 { mass / volume } else { 0.0 };
    Ok(Geom::Solid(
        mass,
        pos + rot * com,
        rot * (unit * k) * rot.transpose(),
    ))
}

/// `boundmass`, `boundinertia` and `balanceinertia` applied to one body.
fn bounded(mut li: LinkInertia, c: &Compiler) -> LinkInertia {
    if c.boundmass > 0.0 && li.mass < c.boundmass {
        li.mass = c.boundmass;
    }
    if c.boundinertia > 0.0 || c.balanceinertia {
        let eig = nalgebra::SymmetricEigen::new(li.inertia);
        let mut d = eig.eigenvalues;
        for x in d.iter_mut() {
            if *x < c.boundinertia {
                *x = c.boundinertia;
            }
        }
        if c.balanceinertia && (d[0] + d[1] < d[2] || d[0] + d[2] < d[1] || d[1] + d[2] < d[0]) {
            let mean = d.sum() / 3.0;
            d = Vector3::repeat(mean);
        }
        li.inertia = eig.eigenvectors * Matrix3::from_diagonal(&d) * eig.eigenvectors.transpose();
    }
    li
}
