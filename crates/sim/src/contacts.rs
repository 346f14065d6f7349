//! Contacts in the testbed: collision shapes read from the URDF's `<collision>`
//! elements, a static ground, and the contact forces read back from rapier.
//!
//! * **Shapes.** The core's URDF reader ignores `<collision>` (the dynamics never reads
//!   it), so the shapes are read here from the URDF text with `quick-xml`: `<box>`,
//!   `<sphere>`, `<cylinder>` (URDF's axis is the link's `z`), `<capsule>` (the
//!   non-standard `radius`/`length` element some files use: `length` the cylinder part)
//!   and `<mesh>`, which becomes the axis-aligned bounding box (in the mesh's own frame,
//!   `scale` applied) of the vertices of its file: binary or ASCII STL and OBJ are read;
//!   a COLLADA (`.dae`) or any other mesh, or a file that cannot be found, is skipped
//!   with a warning that names the link ([`ContactOptions::warnings`]) — never
//!   silently.
//! * **Mesh files.** `package://pkg/rest` is looked up as `D/pkg/rest` and `D/rest` for
//!   every directory `D` that is an ancestor of the URDF's directory or one of the extra
//!   mesh directories, then as the bare file name in the extra mesh directories; a
//!   relative file name relative to the URDF's directory; `file://` and absolute paths
//!   as they are.
//! * **Placement.** Each shape goes on the rapier body of its link's moving body, at the
//!   link frame's placement in that body composed with the `<collision><origin>`.
//!   Colliders have density 0: the bodies keep exactly the model's mass properties.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use quick_xml::events::{BytesStart, Event};

use crate::error::SimError;

/// The largest mesh file read (bytes): 64 MiB.
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// A collision geometry, in its own frame (URDF's conventions).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Geometry {
    /// A box of full side lengths `size` (m), centred on the origin.
    Box {
        /// Full side lengths along x, y, z.
        size: Vector3<f64>,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A cylinder along `z`, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// A capsule along `z`: a cylinder of `length` with hemispherical caps.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylinder part (m).
        length: f64,
    },
}

/// One collision shape of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// The URDF link (a frame of the model).
    pub link: String,
    /// The geometry.
    pub geometry: Geometry,
    /// The geometry's frame in the link frame (`<collision><origin>`, composed with the
    /// bounding box's centre for a mesh).
    pub origin: Isometry3<f64>,
    /// The mesh file the box was made from, if any.
    pub mesh: Option<PathBuf>,
}

/// Contacts with a static ground (an option of [`TestbedOptions`](crate::TestbedOptions)).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactOptions {
    /// Height of the ground's surface (the world `z` of a horizontal plane, m; finite).
    pub ground_height: f64,
    /// Coulomb friction coefficient μ (finite, ≥ 0): the same on every collider, so the
    /// pair's coefficient is μ.
    pub friction: f64,
    /// Restitution in `[0, 1]` (default 0: no bounce).
    pub restitution: f64,
    /// The robot's collision shapes (from [`ContactOptions::from_urdf_str`] or
    /// [`ContactOptions::from_urdf_file`]; empty: only the ground).
    pub shapes: Vec<CollisionShape>,
    /// The links that collide (`None`: every link with a shape); each must be a frame of
    /// the model and have a shape.
    pub links: Option<Vec<String>>,
    /// Whether the robot's links collide with each other (default `false`: only with the
    /// ground, through rapier's collision groups).
    pub self_collisions: bool,
    /// Rapier's solver iterations (substeps) per step with contacts (default 4, in
    /// `1..=64`).
    pub solver_iterations: usize,
    /// Rapier's internal stabilization iterations per substep (default 2, in `0..=64`).
    pub stabilization_iterations: usize,
    /// What could not be turned into a shape (a mesh not found or not readable), one
    /// sentence per shape naming the link.
    pub warnings: Vec<String>,
}

impl Default for ContactOptions {
    fn default() -> Self {
        Self {
            ground_height: 0.0,
            friction: 0.8,
            restitution: 0.0,
            shapes: Vec::new(),
            links: None,
            self_collisions: false,
            solver_iterations: 4,
            stabilization_iterations: 2,
            warnings: Vec::new(),
        }
    }
}

impl ContactOptions {
    /// The default options (ground at 0, μ = 0.8) with the collision shapes of URDF
    /// `text`; relative mesh file names are looked up from `base_dir` (the URDF's
    /// directory), `package://` ones also in `mesh_dirs` (see the module docs).
    pub fn from_urdf_str(
        text: &str,
        base_dir: Option<&Path>,
        mesh_dirs: &[PathBuf],
    ) -> Result<Self, SimError> {
        let (shapes, warnings) = collision_shapes(text, base_dir, mesh_dirs)?;
        Ok(Self {
            shapes,
            warnings,
            ..Self::default()
        })
    }

    /// [`ContactOptions::from_urdf_str`] on the file at `path` (meshes looked up from
    /// its directory).
    pub fn from_urdf_file(path: impl AsRef<Path>, mesh_dirs: &[PathBuf]) -> Result<Self, SimError> {
        let path = path.as_ref();
        let text = opspace::model::xml::read_bounded(path)?;
        Self::from_urdf_str(&text, path.parent(), mesh_dirs)
    }

    /// Checks the numeric options (names the first one out of range).
    pub(crate) fn check(&self) -> Result<(), SimError> {
        let bad = |name: &'static str, reason: String| Err(SimError::Option { name, reason });
        if !(self.ground_height.is_finite() && self.ground_height.abs() <= 1e6) {
            return bad(
                "ground_height",
                format!("must be finite, within ±1e6 m, got {}", self.ground_height),
            );
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad(
                "friction",
                format!("must be finite and non-negative, got {}", self.friction),
            );
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return bad(
                "restitution",
                format!("must be in [0, 1], got {}", self.restitution),
            );
        }
        if !(1..=64).contains(&self.solver_iterations) {
            return bad(
                "solver_iterations",
                format!("must be in 1..=64, got {}", self.solver_iterations),
            );
        }
        if self.stabilization_iterations > 64 {
            return bad(
                "stabilization_iterations",
                format!("must be in 0..=64, got {}", self.stabilization_iterations),
            );
        }
        for s in &self.shapes {
            let ok = |x: f64| x.is_finite() && x > 0.0 && x <= 1e6;
            let fine = match s.geometry {
                Geometry::Box { size } => size.iter().all(|&x| ok(x)),
                Geometry::Sphere { radius } => ok(radius),
                Geometry::Cylinder { radius, length } => ok(radius) && ok(length),
                Geometry::Capsule { radius, length } => ok(radius) && (length == 0.0 || ok(length)),
            };
            let origin_ok = s.origin.translation.vector.iter().all(|x| x.is_finite())
                && s.origin.rotation.coords.iter().all(|x| x.is_finite());
            if !(fine && origin_ok) {
                return bad(
                    "shapes",
                    format!(
                        "link '{}': a shape's sizes must be finite and positive (at most 1e6 m) and its origin finite, got {:?}",
                        s.link, s.geometry
                    ),
                );
            }
        }
        Ok(())
    }
}

/// The contact force on one link, summed over its contact points, as of the last step
/// (the impulses of rapier's solver divided by the time step).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactReading {
    /// The link (a frame of the model).
    pub link: String,
    /// The link's frame index in the model.
    pub frame: usize,
    /// Total contact force on the link (world, N).
    pub force: Vector3<f64>,
    /// Sum of the normal forces (N, ≥ 0; along each contact's normal).
    pub normal_force: f64,
    /// Sum of the friction forces (world, N; tangent to the contacts).
    pub tangential_force: Vector3<f64>,
    /// Centre of pressure: the contact points averaged with their normal forces (world,
    /// m; the link's last one, or zero, when there is no normal force).
    pub center_of_pressure: Vector3<f64>,
    /// Moment of the contact forces about the centre of pressure (world, N·m).
    pub torque: Vector3<f64>,
    /// Number of contact points with a non-zero impulse.
    pub points: usize,
}

impl ContactReading {
    pub(crate) fn new(link: &str, frame: usize) -> Self {
        Self {
            link: link.to_string(),
            frame,
            force: Vector3::zeros(),
            normal_force: 0.0,
            tangential_force: Vector3::zeros(),
            center_of_pressure: Vector3::zeros(),
            torque: Vector3::zeros(),
            points: 0,
        }
    }
}

fn attr(e: &BytesStart<'_>, name: &str) -> Result<Option<String>, SimError> {
    for a in e.attributes() {
        let a = a.map_err(|err| urdf_err(format!("bad attribute: {err}")))?;
        if a.key.as_ref() == name.as_bytes() {
            let v = a
                .unescape_value()
                .map_err(|err| urdf_err(format!("bad attribute '{name}': {err}")))?;
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

fn urdf_err(message: String) -> SimError {
    SimError::Model(opspace::Error::UrdfParse { message })
}

fn numbers(s: &str, n: usize, what: &str, link: &str) -> Result<Vec<f64>, SimError> {
    let v: Result<Vec<f64>, _> = s.split_whitespace().map(str::parse::<f64>).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(urdf_err(format!(
            "link '{link}': <collision> {what} must be {n} finite numbers, got '{s}'"
        ))),
    }
}

fn number(e: &BytesStart<'_>, name: &str, link: &str, tag: &str) -> Result<f64, SimError> {
    let s = attr(e, name)?.ok_or_else(|| {
        urdf_err(format!(
            "link '{link}': <{tag}> in <collision> has no '{name}'"
        ))
    })?;
    Ok(numbers(&s, 1, &format!("<{tag} {name}>"), link)?[0])
}

/// A collision element being read.
#[derive(Default)]
struct Pending {
    origin: Option<Isometry3<f64>>,
    geometry: Option<Geometry>,
    /// A mesh: file name and scale.
    mesh: Option<(String, Vector3<f64>)>,
}

/// The collision shapes of URDF `text` and the warnings for the shapes skipped.
pub fn collision_shapes(
    text: &str,
    base_dir: Option<&Path>,
    mesh_dirs: &[PathBuf],
) -> Result<(Vec<CollisionShape>, Vec<String>), SimError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut shapes = Vec::new();
    let mut warnings = Vec::new();
    // The path of open element names.
    let mut path: Vec<Vec<u8>> = Vec::new();
    let mut link: Option<String> = None;
    let mut pending: Option<Pending> = None;
    loop {
        let ev = reader.read_event().map_err(|e| {
            urdf_err(format!(
                "XML error at byte {}: {e}",
                reader.buffer_position()
            ))
        })?;
        let (e, empty) = match &ev {
            Event::Start(e) => (Some(e.clone()), false),
            Event::Empty(e) => (Some(e.clone()), true),
            Event::End(_) => {
                let name = path.pop().unwrap_or_default();
                finish(
                    &name,
                    &path,
                    &mut link,
                    &mut pending,
                    &mut shapes,
                    &mut warnings,
                    base_dir,
                    mesh_dirs,
                )?;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let Some(e) = e else { continue };
        let name = e.name().as_ref().to_vec();
        let depth = path.len();
        let parent = path.last().map(|p| p.as_slice());
        match name.as_slice() {
            b"link" if depth == 1 => link = attr(&e, "name")?,
            b"collision" if parent == Some(b"link") && depth == 2 => {
                pending = Some(Pending::default())
            }
            b"origin" if parent == Some(b"collision") => {
                if let (Some(p), Some(l)) = (pending.as_mut(), link.as_deref()) {
                    let xyz = match attr(&e, "xyz")? {
                        Some(s) => numbers(&s, 3, "<origin xyz>", l)?,
                        None => vec![0.0; 3],
                    };
                    let rpy = match attr(&e, "rpy")? {
                        Some(s) => numbers(&s, 3, "<origin rpy>", l)?,
                        None => vec![0.0; 3],
                    };
                    p.origin = Some(Isometry3::from_parts(
                        Translation3::new(xyz[0], xyz[1], xyz[2]),
                        // URDF's rpy: R = Rz(y) Ry(p) Rx(r).
                        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
                    ));
                }
            }
            b"box" | b"sphere" | b"cylinder" | b"capsule" | b"mesh"
                if parent == Some(b"geometry")
                    && path.len() >= 2
                    && path[path.len() - 2] == b"collision" =>
            {
                if let (Some(p), Some(l)) = (pending.as_mut(), link.as_deref()) {
                    let tag = String::from_utf8_lossy(&name).into_owned();
                    match name.as_slice() {
                        b"box" => {
                            let s = attr(&e, "size")?.unwrap_or_default();
                            let v = numbers(&s, 3, "<box size>", l)?;
                            p.geometry = Some(Geometry::Box {
                                size: Vector3::new(v[0], v[1], v[2]),
                            });
                        }
                        b"sphere" => {
                            p.geometry = Some(Geometry::Sphere {
                                radius: number(&e, "radius", l, &tag)?,
                            })
                        }
                        b"cylinder" => {
                            p.geometry = Some(Geometry::Cylinder {
                                radius: number(&e, "radius", l, &tag)?,
                                length: number(&e, "length", l, &tag)?,
                            })
                        }
                        b"capsule" => {
                            p.geometry = Some(Geometry::Capsule {
                                radius: number(&e, "radius", l, &tag)?,
                                length: number(&e, "length", l, &tag)?,
                            })
                        }
                        _ => {
                            let file = attr(&e, "filename")?.unwrap_or_default();
                            let scale = match attr(&e, "scale")? {
                                Some(s) => {
                                    let v = numbers(&s, 3, "<mesh scale>", l)?;
                                    Vector3::new(v[0], v[1], v[2])
                                }
                                None => Vector3::repeat(1.0),
                            };
                            p.mesh = Some((file, scale));
                        }
                    }
                }
            }
            _ => {}
        }
        if empty {
            // An empty element closes at once.
            finish(
                &name,
                &path,
                &mut link,
                &mut pending,
                &mut shapes,
                &mut warnings,
                base_dir,
                mesh_dirs,
            )?;
        } else {
            path.push(name);
        }
    }
    Ok((shapes, warnings))
}

/// Closes element `name` (whose parent path is `path`).
#[allow(clippy::too_many_arguments)]
fn finish(
    name: &[u8],
    path: &[Vec<u8>],
    link: &mut Option<String>,
    pending: &mut Option<Pending>,
    shapes: &mut Vec<CollisionShape>,
    warnings: &mut Vec<String>,
    base_dir: Option<&Path>,
    mesh_dirs: &[PathBuf],
) -> Result<(), SimError> {
    match name {
        b"link" if path.len() == 1 => *link = None,
        b"collision" if path.len() == 2 => {
            let (Some(p), Some(l)) = (pending.take(), link.as_deref()) else {
                return Ok(());
            };
            let origin = p.origin.unwrap_or_else(Isometry3::identity);
            if let Some(geometry) = p.geometry {
                shapes.push(CollisionShape {
                    link: l.to_string(),
                    geometry,
                    origin,
                    mesh: None,
                });
            } else if let Some((file, scale)) = p.mesh {
                match mesh_box(&file, &scale, base_dir, mesh_dirs) {
                    Ok((path, lo, hi)) => {
                        let size = hi - lo;
                        if size.iter().all(|&x| x > 0.0) {
                            let centre = (lo + hi) / 2.0;
                            shapes.push(CollisionShape {
                                link: l.to_string(),
                                geometry: Geometry::Box { size },
                                origin: origin * Translation3::from(centre),
                                mesh: Some(path),
                            });
                        } else {
                            warnings.push(format!(
                                "link '{l}': the mesh '{file}' is flat (bounding box {size:?}); its collision shape is skipped"
                            ));
                        }
                    }
                    Err(why) => warnings.push(format!(
                        "link '{l}': mesh '{file}' {why}; its collision shape is skipped"
                    )),
                }
            } else {
                warnings.push(format!(
                    "link '{l}': a <collision> without a box, sphere, cylinder, capsule or mesh is skipped"
                ));
            }
        }
        _ => {}
    }
    Ok(())
}

/// Where a mesh file name points (the first existing candidate).
fn resolve(file: &str, base_dir: Option<&Path>, mesh_dirs: &[PathBuf]) -> Option<PathBuf> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(b) = base_dir {
        dirs.extend(b.ancestors().map(Path::to_path_buf));
    }
    dirs.extend(mesh_dirs.iter().cloned());
    if let Some(rest) = file.strip_prefix("package://") {
        let (pkg, tail) = rest.split_once('/').unwrap_or((rest, ""));
        for d in &dirs {
            if d.file_name().is_some_and(|n| n == pkg) {
                candidates.push(d.join(tail));
            }
            candidates.push(d.join(pkg).join(tail));
            candidates.push(d.join(tail));
        }
        if let Some(name) = Path::new(rest).file_name() {
            candidates.extend(mesh_dirs.iter().map(|d| d.join(name)));
        }
    } else if let Some(p) = file.strip_prefix("file://") {
        candidates.push(PathBuf::from(p));
    } else if Path::new(file).is_absolute() {
        candidates.push(PathBuf::from(file));
    } else {
        if let Some(b) = base_dir {
            candidates.push(b.join(file));
        }
        candidates.extend(mesh_dirs.iter().map(|d| d.join(file)));
        if let Some(name) = Path::new(file).file_name() {
            candidates.extend(mesh_dirs.iter().map(|d| d.join(name)));
        }
    }
    candidates.into_iter().find(|c| c.is_file())
}

/// The bounding box of a mesh file's vertices (scaled), with the file found.
fn mesh_box(
    file: &str,
    scale: &Vector3<f64>,
    base_dir: Option<&Path>,
    mesh_dirs: &[PathBuf],
) -> Result<(PathBuf, Vector3<f64>, Vector3<f64>), String> {
    let path = resolve(file, base_dir, mesh_dirs).ok_or_else(|| "was not found".to_string())?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let len = std::fs::metadata(&path).map_err(|e| e.to_string())?.len();
    if len > MAX_MESH_BYTES {
        return Err(format!(
            "is longer than {} MiB, the largest mesh read",
            MAX_MESH_BYTES >> 20
        ));
    }
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot be read: {e}"))?;
    let vertices = match ext.as_str() {
        "stl" => stl_vertices(&bytes),
        "obj" => obj_vertices(&bytes),
        "dae" => Err("is COLLADA (.dae), which the testbed does not read".to_string()),
        other => Err(format!("has an unknown mesh format '.{other}'")),
    }?;
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for v in &vertices {
        let v = v.component_mul(scale);
        lo = lo.inf(&v);
        hi = hi.sup(&v);
    }
    if vertices.is_empty() {
        return Err("has no vertices".into());
    }
    // A negative scale mirrors the box.
    Ok((path, lo.inf(&hi), hi.sup(&lo)))
}

fn finite_point(v: [f64; 3]) -> Result<Vector3<f64>, String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err("has a vertex that is not finite".into())
    }
}

/// The vertices of a binary or ASCII STL file.
fn stl_vertices(b: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    // Binary: an 80-byte header, a u32 count, 50 bytes a triangle (some binary files
    // begin with "solid" too: the size decides).
    if b.len() >= 84 {
        let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as usize;
        if n.checked_mul(50).and_then(|x| x.checked_add(84)) == Some(b.len()) {
            let mut out = Vec::with_capacity(3 * n);
            for t in 0..n {
                let base = 84 + 50 * t + 12;
                for k in 0..3 {
                    let mut v = [0.0; 3];
                    for (a, x) in v.iter_mut().enumerate() {
                        let o = base + 12 * k + 4 * a;
                        *x = f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as f64;
                    }
                    out.push(finite_point(v)?);
                }
            }
            return Ok(out);
        }
    }
    let text = std::str::from_utf8(b).map_err(|_| "is neither binary nor ASCII STL".to_string())?;
    if !text.trim_start().starts_with("solid") {
        return Err("is neither binary nor ASCII STL".into());
    }
    let mut out = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        if it.next() == Some("vertex") {
            let v: Vec<f64> = it.filter_map(|x| x.parse().ok()).collect();
            if v.len() != 3 {
                return Err(format!("has a bad vertex line '{}'", line.trim()));
            }
            out.push(finite_point([v[0], v[1], v[2]])?);
        }
    }
    Ok(out)
}

/// The vertices (`v x y z` lines) of an OBJ file.
fn obj_vertices(b: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(b);
    let mut out = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        if it.next() == Some("v") {
            let v: Vec<f64> = it.take(3).filter_map(|x| x.parse().ok()).collect();
            if v.len() != 3 {
                return Err(format!("has a bad vertex line '{}'", line.trim()));
            }
            out.push(finite_point([v[0], v[1], v[2]])?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_of_a_small_urdf() {
        let urdf = r#"<robot name="r">
          <link name="a"><collision><origin xyz="0 0 1" rpy="0 0 0"/><geometry><box size="1 2 3"/></geometry></collision>
            <visual><geometry><sphere radius="9"/></geometry></visual></link>
          <link name="b"><collision><geometry><cylinder radius="0.1" length="0.4"/></geometry></collision>
            <collision><geometry><sphere radius="0.2"/></geometry></collision>
            <collision><geometry><mesh filename="package://nowhere/m.stl"/></geometry></collision></link>
        </robot>"#;
        let (s, w) = collision_shapes(urdf, None, &[]).unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s[0].link, "a");
        assert_eq!(
            s[0].geometry,
            Geometry::Box {
                size: Vector3::new(1.0, 2.0, 3.0)
            }
        );
        assert_eq!(s[0].origin.translation.vector, Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(s[2].geometry, Geometry::Sphere { radius: 0.2 });
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("link 'b'") && w[0].contains("not found"),
            "{w:?}"
        );
    }

    #[test]
    fn stl_and_obj_boxes() {
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 2 0\nvertex -1 0 3\nendloop\nendfacet\nendsolid t\n";
        let v = stl_vertices(ascii.as_bytes()).unwrap();
        assert_eq!(v.len(), 3);
        let mut bin = vec![0u8; 84];
        bin[80] = 1;
        bin.extend_from_slice(&[0u8; 12]);
        for x in [0.0f32, 0.0, 0.0, 1.0, 2.0, 0.0, -1.0, 0.0, 3.0] {
            bin.extend_from_slice(&x.to_le_bytes());
        }
        bin.extend_from_slice(&[0u8; 2]);
        assert_eq!(stl_vertices(&bin).unwrap(), v);
        let obj = "# c\nv 0 0 0\nv 1 2 0\nvn 0 0 1\nv -1 0 3\nf 1 2 3\n";
        assert_eq!(obj_vertices(obj.as_bytes()).unwrap(), v);
    }
}
