//! The mass properties of a triangle mesh, as MuJoCo computes them for a mesh geom
//! (`mjCMesh::Process`, `ComputeVolume`, `ComputeInertia` of `user_mesh.cc`): the volume
//! (the area for `inertia="shell"`), the centre of mass and the inertia tensor about it,
//! in the mesh file's own axes after `refpos`, `refquat` and `scale`, for unit density.
//!
//! * **Files.** Binary and ASCII STL, Wavefront OBJ (`v` and `f` lines; `v/vt/vn` and
//!   negative indices; quads split on their shorter diagonal and larger polygons fanned,
//!   as tinyobjloader does; only the first group or object that has faces, as MuJoCo reads
//!   only tinyobjloader's first shape) and MuJoCo's binary MSH. Reading is bounded: at most
//!   [`MAX_MESH_BYTES`] bytes and [`MAX_TRIANGLES`] triangles.
//! * **Precision.** MuJoCo stores vertices as `f32`; they are rounded to `f32` here too
//!   before anything is computed in `f64`, so that the numbers agree to rounding.
//! * **Modes** ([`MeshInertia`]). `legacy` (MuJoCo's default) adds the absolute volume of
//!   each triangle's pyramid — first from the area-weighted centroid of the faces (for the
//!   centre of mass), then from the centre of mass (for the volume and the inertia) — so an
//!   inconsistently oriented or open mesh still gets a positive volume; `exact` adds signed
//!   volumes and refuses inconsistently oriented faces; `shell` spreads the mass over the
//!   surface (area-weighted, with MuJoCo's centre of mass of a surface: each face counted
//!   at ¾ of its centroid plus ¼ of the face centroid). `convex` needs the convex hull,
//!   which is not computed here: it is refused with a clear error.
//! * **The geom's frame.** MuJoCo moves a mesh geom's frame to the mesh's centre of mass and
//!   principal axes (and stores the principal moments); the body's inertia is the same
//!   physical tensor either way, which is what [`MassProperties`] gives: the full tensor
//!   about the centre of mass in the mesh axes. [`MassProperties::principal`] gives MuJoCo's
//!   form (the moments and the rotation to the principal axes).
//!
//! Every failure is an [`Error`] naming the file: unreadable, truncated or malformed data,
//! non-finite vertices, out-of-range indices, a surface area or volume too small, or an
//! inertia whose principal moments break the triangle inequality (MuJoCo's checks, with its
//! tolerances).

use std::path::Path;

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};

/// The largest mesh file read (bytes): 256 MiB, the cap of the description files.
pub(crate) const MAX_MESH_BYTES: u64 = 256 << 20;

/// The most triangles a mesh may have (after polygons are split): 5,000,000 — 25 times
/// MuJoCo's own STL limit (200,000).
pub(crate) const MAX_TRIANGLES: usize = 5_000_000;

/// MuJoCo's `mjMINVAL`: the smallest area, volume or length it divides by.
const MIN_VAL: f64 = 1e-15;

/// How the mass of a mesh is distributed (`<mesh inertia="...">`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum MeshInertia {
    /// The convex hull's volume (refused: the hull is not computed).
    Convex,
    /// The enclosed volume, signed pyramid volumes (consistent orientation required).
    Exact,
    /// MuJoCo's default: absolute pyramid volumes.
    #[default]
    Legacy,
    /// A thin shell: the mass spread over the surface.
    Shell,
}

impl MeshInertia {
    /// The mode of an `inertia` attribute's keyword, or `None` for another word.
    pub(crate) fn from_keyword(word: &str) -> Option<Self> {
        match word {
            "convex" => Some(Self::Convex),
            "exact" => Some(Self::Exact),
            "legacy" => Some(Self::Legacy),
            "shell" => Some(Self::Shell),
            _ => None,
        }
    }
}

/// The `<mesh>` attributes that change the mass properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeshOptions {
    /// Per-axis scale, applied last (`scale`).
    pub scale: [f64; 3],
    /// Subtracted from every vertex first (`refpos`).
    pub refpos: [f64; 3],
    /// Then every vertex is rotated by its inverse (`refquat`, `[w, x, y, z]`).
    pub refquat: [f64; 4],
    /// The mass distribution (`inertia`).
    pub inertia: MeshInertia,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            scale: [1.0; 3],
            refpos: [0.0; 3],
            refquat: [1.0, 0.0, 0.0, 0.0],
            inertia: MeshInertia::Legacy,
        }
    }
}

/// The file format a mesh came from (MSH files' faces are flipped differently under a
/// mirroring scale).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum MeshFormat {
    /// Binary or ASCII STL.
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// MuJoCo's binary MSH.
    Msh,
}

/// An indexed triangle mesh, vertices in `f32` as MuJoCo stores them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TriangleMesh {
    /// Vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles, as indices into `vertices` (checked to be in range).
    pub faces: Vec<[u32; 3]>,
    /// The format read.
    pub format: MeshFormat,
}

/// A mesh's mass properties for unit density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MassProperties {
    /// The volume (m³), or the surface area (m²) for [`MeshInertia::Shell`]: the mass at
    /// unit density.
    pub volume: f64,
    /// The centre of mass, in the mesh axes.
    pub com: Vector3<f64>,
    /// The inertia tensor about the centre of mass, in the mesh axes, for unit density
    /// (multiply by the density, or by `mass / volume`).
    pub inertia: Matrix3<f64>,
}

impl MassProperties {
    #[cfg(test)]
    /// The principal moments (largest first, as MuJoCo's `mjuu_eig3`) and the rotation
    /// whose columns are the principal axes in the mesh axes: MuJoCo's re-oriented geom
    /// frame (its orientation up to the order and sign of the axes).
    pub(crate) fn principal(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        principal(&self.inertia)
    }

    /// The inertia tensor MuJoCo gives the mesh geom (unit density, mesh axes): the
    /// principal moments and axes of its `mjuu_eig3` (see [`crate::model::mujoco_eig`]),
    /// through the sizes of the equivalent box as `mjCMesh::Process` and
    /// `mjCGeom::SetInertia` compute them. It differs from [`MassProperties::inertia`] by
    /// up to about 1e-7 relative: the Jacobi iteration stops at
    /// [`MESH_RELTOL`](crate::model::mujoco_eig::MESH_RELTOL).
    pub(crate) fn mujoco_inertia(&self) -> Matrix3<f64> {
        use crate::model::mujoco_eig::{mujoco_eig3, rotation, MESH_RELTOL};
        let (e, q) = mujoco_eig3(&self.inertia, MESH_RELTOL);
        let v = self.volume;
        let b = [
            0.5 * (6.0 * (e[1] + e[2] - e[0]) / v).sqrt(),
            0.5 * (6.0 * (e[0] + e[2] - e[1]) / v).sqrt(),
            0.5 * (6.0 * (e[0] + e[1] - e[2]) / v).sqrt(),
        ];
        let d = Vector3::new(
            v * (b[1] * b[1] + b[2] * b[2]) / 3.0,
            v * (b[0] * b[0] + b[2] * b[2]) / 3.0,
            v * (b[0] * b[0] + b[1] * b[1]) / 3.0,
        );
        let r = rotation(&q);
        r * Matrix3::from_diagonal(&d) * r.transpose()
    }
}

/// The mass properties of the mesh file at `path` under `options`.
pub(crate) fn mesh_mass_properties(path: &Path, options: &MeshOptions) -> Result<MassProperties> {
    let mesh = read_mesh(path)?;
    mass_properties(&mesh, options, &path.display().to_string())
}

/// Reads a mesh file, its format chosen by the extension (`.stl`, `.obj`, `.msh`, any
/// case), at most [`MAX_MESH_BYTES`].
pub(crate) fn read_mesh(path: &Path) -> Result<TriangleMesh> {
    let name = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let parse: fn(&[u8], &str) -> Result<TriangleMesh> = match ext.as_str() {
        "stl" => parse_stl,
        "obj" => parse_obj,
        "msh" => parse_msh,
        _ => {
            return Err(invalid(
                &name,
                "not a mesh file MuJoCo reads here (the extension must be .stl, .obj or .msh)",
            ))
        }
    };
    let bytes = read_bytes(path)?;
    parse(&bytes, &name)
}

/// The bytes of a file, refused past [`MAX_MESH_BYTES`] without reading further.
fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let io = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    crate::model::xml::check_regular_file(path)?;
    let f = std::fs::File::open(path).map_err(io)?;
    let mut buf = Vec::new();
    f.take(MAX_MESH_BYTES + 1)
        .read_to_end(&mut buf)
        .map_err(io)?;
    if buf.len() as u64 > MAX_MESH_BYTES {
        return Err(Error::Io {
            path: path.display().to_string(),
            message: format!(
                "longer than {} MiB, the largest mesh read",
                MAX_MESH_BYTES >> 20
            ),
        });
    }
    Ok(buf)
}

/// The error of a malformed or unusable mesh file.
fn invalid(name: &str, reason: impl Into<String>) -> Error {
    Error::InvalidElement {
        kind: "mesh file",
        name: name.to_string(),
        reason: reason.into(),
    }
}

fn too_many(name: &str) -> Error {
    invalid(
        name,
        format!("more than {MAX_TRIANGLES} triangles, the most read"),
    )
}

/// Parses an STL file: binary when its size is exactly that of its triangle count
/// (84 + 50 n bytes), ASCII when it starts with `solid` otherwise. Binary vertices are
/// merged where their bits are equal, as MuJoCo's STL decoder does.
pub(crate) fn parse_stl(bytes: &[u8], name: &str) -> Result<TriangleMesh> {
    let binary_count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64)
        .filter(|&n| 84 + 50 * n == bytes.len() as u64);
    let mut merged = VertexMerger::default();
    let mut faces = Vec::new();
    if let Some(n) = binary_count {
        let n = n as usize;
        if n == 0 {
            return Err(invalid(name, "a binary STL with no triangles"));
        }
        if n > MAX_TRIANGLES {
            return Err(too_many(name));
        }
        faces.reserve(n);
        for t in 0..n {
            let mut face = [0u32; 3];
            for (j, slot) in face.iter_mut().enumerate() {
                let at = 84 + 50 * t + 12 * (j + 1);
                let c = |k: usize| {
                    let b = &bytes[at + 4 * k..at + 4 * k + 4];
                    f32::from_le_bytes([b[0], b[1], b[2], b[3]])
                };
                *slot = merged.index([c(0), c(1), c(2)]);
            }
            faces.push(face);
        }
    } else {
        let text = String::from_utf8_lossy(bytes);
        if !text.trim_start().starts_with("solid") {
            let n = if bytes.len() >= 84 {
                u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]).to_string()
            } else {
                "no".to_string()
            };
            return Err(invalid(
                name,
                format!(
                    "neither a binary STL ({n} triangles in its header, {} bytes where 84 + 50 per triangle are needed) nor an ASCII one (starting with `solid`)",
                    bytes.len()
                ),
            ));
        }
        let mut tokens = text.split_ascii_whitespace();
        let mut corner: Vec<u32> = Vec::with_capacity(3);
        while let Some(tok) = tokens.next() {
            if tok != "vertex" {
                continue;
            }
            let mut c = [0f32; 3];
            for x in c.iter_mut() {
                let t = tokens.next().ok_or_else(|| {
                    invalid(
                        name,
                        "an ASCII STL `vertex` with fewer than three coordinates",
                    )
                })?;
                *x = parse_coordinate(t).ok_or_else(|| {
                    invalid(
                        name,
                        // The file's text is not quoted: a message must not show a
                        // file's contents.
                        "an ASCII STL vertex coordinate is not a number".to_string(),
                    )
                })?;
            }
            corner.push(merged.index(c));
            if corner.len() == 3 {
                if faces.len() == MAX_TRIANGLES {
                    return Err(too_many(name));
                }
                faces.push([corner[0], corner[1], corner[2]]);
                corner.clear();
            }
        }
        if !corner.is_empty() {
            return Err(invalid(
                name,
                "an ASCII STL whose vertex count is not a multiple of three",
            ));
        }
        if faces.is_empty() {
            return Err(invalid(name, "an ASCII STL with no `vertex` lines"));
        }
    }
    Ok(TriangleMesh {
        vertices: merged.vertices,
        faces,
        format: MeshFormat::Stl,
    })
}

/// Vertices merged by their bit patterns (MuJoCo's STL decoder).
#[derive(Default)]
struct VertexMerger {
    vertices: Vec<[f32; 3]>,
    index: std::collections::HashMap<[u32; 3], u32>,
}

impl VertexMerger {
    fn index(&mut self, v: [f32; 3]) -> u32 {
        let key = [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
        let next = self.vertices.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.vertices.push(v);
            next
        })
    }
}

/// A coordinate as MuJoCo keeps it: parsed as `f64`, rounded to `f32`.
fn parse_coordinate(token: &str) -> Option<f32> {
    token.parse::<f64>().ok().map(|x| x as f32)
}

/// Parses a Wavefront OBJ file: its `v` lines (the first three numbers) and the `f` lines
/// of its first group or object that has faces (`o` and `g` start a new one); quads split
/// on the shorter diagonal (ties on 1–3), larger polygons fanned from their first vertex.
pub(crate) fn parse_obj(bytes: &[u8], name: &str) -> Result<TriangleMesh> {
    let text =
        std::str::from_utf8(bytes).map_err(|e| invalid(name, format!("not UTF-8 text: {e}")))?;
    let mut vertices: Vec<[f32; 3]> = Vec::new();
    // Polygons as 0-based vertex indices, checked when the file is read through.
    let mut polygons: Vec<(usize, Vec<i64>)> = Vec::new();
    let mut corners = 0usize;
    let mut first_shape_done = false;
    let mut shape_has_faces = false;
    for (line_no, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("v") => {
                let mut c = [0f32; 3];
                for x in c.iter_mut() {
                    let t = it.next().ok_or_else(|| {
                        invalid(
                            name,
                            format!(
                                "line {}: a `v` line with fewer than three coordinates",
                                line_no + 1
                            ),
                        )
                    })?;
                    *x = parse_coordinate(t).ok_or_else(|| {
                        invalid(
                            name,
                            format!("line {}: a vertex coordinate is not a number", line_no + 1),
                        )
                    })?;
                }
                if vertices.len() >= 3 * MAX_TRIANGLES {
                    return Err(invalid(
                        name,
                        format!("more than {} vertices, the most read", 3 * MAX_TRIANGLES),
                    ));
                }
                vertices.push(c);
            }
            Some("o") | Some("g") if shape_has_faces => first_shape_done = true,
            Some("f") => {
                let mut poly = Vec::new();
                for t in it {
                    let first = t.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|_| {
                        invalid(
                            name,
                            format!("line {}: a face index is not an integer", line_no + 1),
                        )
                    })?;
                    // 1-based, or negative: counted back from the vertices read so far.
                    let k = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        vertices.len() as i64 + i
                    } else {
                        return Err(invalid(
                            name,
                            format!("line {}: face index 0 (indices start at 1)", line_no + 1),
                        ));
                    };
                    poly.push(k);
                }
                if poly.len() < 3 {
                    return Err(invalid(
                        name,
                        format!(
                            "line {}: a face with fewer than three vertices",
                            line_no + 1
                        ),
                    ));
                }
                if first_shape_done {
                    continue;
                }
                shape_has_faces = true;
                corners += poly.len() - 2;
                if corners > MAX_TRIANGLES {
                    return Err(too_many(name));
                }
                polygons.push((line_no + 1, poly));
            }
            _ => {}
        }
    }
    let n = vertices.len() as i64;
    let mut faces = Vec::with_capacity(corners);
    for (line, poly) in &polygons {
        if let Some(&k) = poly.iter().find(|&&k| k < 0 || k >= n) {
            return Err(invalid(
                name,
                format!(
                    "line {line}: face index {} is out of range ({n} vertices)",
                    k + 1
                ),
            ));
        }
        let p: Vec<u32> = poly.iter().map(|&k| k as u32).collect();
        if p.len() == 4 {
            let d = |a: u32, b: u32| {
                let (u, v) = (vertices[a as usize], vertices[b as usize]);
                // In `f32`, as tinyobjloader.
                let e = [v[0] - u[0], v[1] - u[1], v[2] - u[2]];
                e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
            };
            if d(p[0], p[2]) < d(p[1], p[3]) {
                faces.push([p[0], p[1], p[2]]);
                faces.push([p[0], p[2], p[3]]);
            } else {
                faces.push([p[0], p[1], p[3]]);
                faces.push([p[1], p[2], p[3]]);
            }
        } else {
            for k in 1..p.len() - 1 {
                faces.push([p[0], p[k], p[k + 1]]);
            }
        }
    }
    Ok(TriangleMesh {
        vertices,
        faces,
        format: MeshFormat::Obj,
    })
}

/// Parses MuJoCo's binary MSH: four `i32` counts (vertices, normals, texture coordinates,
/// faces), then the vertices, normals and texture coordinates as `f32` and the faces as
/// `i32` triples; the size must be exactly that.
pub(crate) fn parse_msh(bytes: &[u8], name: &str) -> Result<TriangleMesh> {
    if bytes.len() < 16 {
        return Err(invalid(name, "an MSH file shorter than its 16-byte header"));
    }
    let int =
        |at: usize| i32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let (nv, nn, nt, nf) = (int(0), int(4), int(8), int(12));
    if nv < 4 || nf < 0 || nn < 0 || nt < 0 || (nn > 0 && nn != nv) || (nt > 0 && nt != nv) {
        return Err(invalid(
            name,
            format!("invalid MSH counts ({nv} vertices, {nn} normals, {nt} texture coordinates, {nf} faces)"),
        ));
    }
    let (nv, nn, nt, nf) = (nv as u64, nn as u64, nt as u64, nf as u64);
    if nf as usize > MAX_TRIANGLES || nv as usize > 3 * MAX_TRIANGLES {
        return Err(too_many(name));
    }
    let expected = 16 + 4 * (3 * nv + 3 * nn + 2 * nt + 3 * nf);
    if bytes.len() as u64 != expected {
        return Err(invalid(
            name,
            format!(
                "an MSH file of {} bytes where its counts need {expected}",
                bytes.len()
            ),
        ));
    }
    let float =
        |at: usize| f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let vertices = (0..nv as usize)
        .map(|i| {
            let at = 16 + 12 * i;
            [float(at), float(at + 4), float(at + 8)]
        })
        .collect::<Vec<_>>();
    let face_at = 16 + 4 * (3 * nv + 3 * nn + 2 * nt) as usize;
    let mut faces = Vec::with_capacity(nf as usize);
    for t in 0..nf as usize {
        let mut face = [0u32; 3];
        for (j, slot) in face.iter_mut().enumerate() {
            let k = int(face_at + 12 * t + 4 * j);
            if k < 0 || k as u64 >= nv {
                return Err(invalid(
                    name,
                    format!("face {t}: vertex index {k} is out of range ({nv} vertices)"),
                ));
            }
            *slot = k as u32;
        }
        faces.push(face);
    }
    Ok(TriangleMesh {
        vertices,
        faces,
        format: MeshFormat::Msh,
    })
}

/// A triangle's area, unit normal and centroid (MuJoCo's `triangle`: a face whose doubled
/// area is below [`MIN_VAL`] has area 0).
fn triangle(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> (f64, Vector3<f64>, Vector3<f64>) {
    let center = Vector3::new(
        (a.x + b.x + c.x) / 3.0,
        (a.y + b.y + c.y) / 3.0,
        (a.z + b.z + c.z) / 3.0,
    );
    let n = (b - a).cross(&(c - a));
    let len = n.dot(&n).sqrt();
    if len < MIN_VAL {
        return (0.0, n, center);
    }
    (0.5 * len, n / len, center)
}

/// The mass properties of `mesh` under `options`; `name` names it in the errors.
pub(crate) fn mass_properties(
    mesh: &TriangleMesh,
    options: &MeshOptions,
    name: &str,
) -> Result<MassProperties> {
    let mode = options.inertia;
    if mode == MeshInertia::Convex {
        return Err(invalid(
            name,
            "inertia=\"convex\" needs the mesh's convex hull, which is not computed: use inertia=\"exact\", \"legacy\" or \"shell\" (or an explicit <inertial>)",
        ));
    }
    if mesh.vertices.len() < 4 {
        return Err(invalid(
            name,
            format!("{} vertices, at least 4 are needed", mesh.vertices.len()),
        ));
    }
    if mesh.faces.is_empty() {
        return Err(invalid(
            name,
            "no faces: MuJoCo would use the convex hull of the vertices, which is not computed",
        ));
    }
    let nv = mesh.vertices.len();
    if let Some((t, k)) = mesh
        .faces
        .iter()
        .enumerate()
        .find_map(|(t, f)| f.iter().find(|&&k| k as usize >= nv).map(|&k| (t, k)))
    {
        return Err(invalid(
            name,
            format!("face {t}: vertex index {k} is out of range ({nv} vertices)"),
        ));
    }
    if let Some(i) = mesh
        .vertices
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(invalid(name, format!("vertex {i} is not finite")));
    }
    if let Some(i) = mesh
        .vertices
        .iter()
        .position(|v| v.iter().any(|x| x.abs() > (1u32 << 30) as f32))
    {
        return Err(invalid(
            name,
            format!("vertex {i} exceeds ±2³⁰, MuJoCo's bound"),
        ));
    }
    if options
        .scale
        .iter()
        .chain(&options.refpos)
        .chain(&options.refquat)
        .any(|x| !x.is_finite())
    {
        return Err(invalid(name, "a non-finite scale, refpos or refquat"));
    }
    let raw: Vec<Vector3<f64>> = mesh
        .vertices
        .iter()
        .map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();

    // MuJoCo's orientation check (exact mode only): a directed edge shared by two faces
    // of non-negligible area (on the vertices as read).
    if mode == MeshInertia::Exact {
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * mesh.faces.len());
        for f in &mesh.faces {
            let (a, _, _) = triangle(
                &raw[f[0] as usize],
                &raw[f[1] as usize],
                &raw[f[2] as usize],
            );
            if a > MIN_VAL.sqrt() {
                edges.extend([(f[0], f[1]), (f[1], f[2]), (f[2], f[0])]);
            }
        }
        edges.sort_unstable();
        if let Some(w) = edges.windows(2).find(|w| w[0] == w[1]) {
            return Err(invalid(
                name,
                format!(
                    "faces have inconsistent orientation (two share the directed edge from vertex {} to {}, 1-based), which inertia=\"exact\" refuses",
                    w[0].0 + 1,
                    w[0].1 + 1
                ),
            ));
        }
    }

    // A mirroring scale flips the faces (MuJoCo's `Process`; an MSH file's are flipped
    // once more on reading, so they end as in the file).
    let [sx, sy, sz] = options.scale;
    let flip = sx * sy * sz <= 0.0 && mesh.format != MeshFormat::Msh;
    let faces: Vec<[usize; 3]> = mesh
        .faces
        .iter()
        .map(|f| {
            let f = [f[0] as usize, f[1] as usize, f[2] as usize];
            if flip {
                [f[0], f[2], f[1]]
            } else {
                f
            }
        })
        .collect();

    // refpos, then refquat (vertices rotated by its inverse), then scale.
    let refpos = Vector3::from(options.refpos);
    let [w, x, y, z] = options.refquat;
    let q = Quaternion::new(w, x, y, z);
    let rotation = if q.norm() > 0.0 && options.refquat != [1.0, 0.0, 0.0, 0.0] {
        Some(UnitQuaternion::from_quaternion(q).to_rotation_matrix())
    } else {
        None
    };
    let verts: Vec<Vector3<f64>> = raw
        .iter()
        .map(|v| {
            let mut p = v - refpos;
            if let Some(r) = &rotation {
                p = r.matrix().transpose() * p;
            }
            Vector3::new(p.x * sx, p.y * sy, p.z * sz)
        })
        .collect();
    let tri = |f: &[usize; 3]| triangle(&verts[f[0]], &verts[f[1]], &verts[f[2]]);

    // The area-weighted centroid of the faces.
    let mut facecen = Vector3::zeros();
    let mut area = 0.0;
    for f in &faces {
        let (a, _, c) = tri(f);
        facecen += a * c;
        area += a;
    }
    if area < MIN_VAL {
        return Err(invalid(
            name,
            "the surface area is too small (degenerate faces)",
        ));
    }
    facecen /= area;

    // The centre of mass: pyramids from the face centroid (faces for a shell).
    let mut com = Vector3::zeros();
    let mut total = 0.0;
    for f in &faces {
        let (a, n, c) = tri(f);
        let weight = match mode {
            MeshInertia::Shell => a,
            MeshInertia::Legacy => ((c - facecen).dot(&n) * a / 3.0).abs(),
            _ => (c - facecen).dot(&n) * a / 3.0,
        };
        total += weight;
        com += weight * (c * 0.75 + facecen * 0.25);
    }
    if total < MIN_VAL {
        return Err(invalid(
            name,
            match (mode, total < 0.0) {
                (MeshInertia::Shell, _) => "the surface area is too small".to_string(),
                (_, true) => format!(
                    "the enclosed volume is negative ({total:e}): the faces are oriented inward"
                ),
                _ => {
                    "the enclosed volume is too small (a flat or open mesh): try inertia=\"shell\""
                        .to_string()
                }
            },
        ));
    }
    com /= total;

    // The second moments about the centre of mass (pyramids from it), and the volume again.
    let mut p = [0.0f64; 6];
    const K: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
    let mut volume = 0.0;
    let c_div = if mode == MeshInertia::Shell {
        12.0
    } else {
        20.0
    };
    for f in &faces {
        let d = verts[f[0]] - com;
        let e = verts[f[1]] - com;
        let g = verts[f[2]] - com;
        let (a, n, c) = triangle(&d, &e, &g);
        let mut v = match mode {
            MeshInertia::Shell => a,
            _ => c.dot(&n) * a / 3.0,
        };
        if mode == MeshInertia::Legacy {
            v = v.abs();
        }
        volume += v;
        for (j, &(r, s)) in K.iter().enumerate() {
            p[j] += v / c_div
                * (2.0 * (d[r] * d[s] + e[r] * e[s] + g[r] * g[s])
                    + d[r] * e[s]
                    + d[s] * e[r]
                    + d[r] * g[s]
                    + d[s] * g[r]
                    + e[r] * g[s]
                    + e[s] * g[r]);
        }
    }
    let inertia = Matrix3::new(
        p[1] + p[2],
        -p[3],
        -p[4],
        -p[3],
        p[0] + p[2],
        -p[5],
        -p[4],
        -p[5],
        p[0] + p[1],
    );
    if !(volume.is_finite()
        && inertia.iter().all(|x| x.is_finite())
        && com.iter().all(|x| x.is_finite()))
    {
        return Err(invalid(
            name,
            "the mass properties overflow (coordinates too large)",
        ));
    }
    // MuJoCo's checks of the principal moments, with its tolerances.
    let (eig, _) = principal(&inertia);
    if eig[2] <= 0.0 {
        return Err(invalid(
            name,
            "a principal moment of inertia is not positive",
        ));
    }
    let (atol, rtol) = (1e-9, 1e-6);
    let breaks = |a: f64, b: f64, c: f64| a + b < c * (1.0 - rtol) - atol;
    if breaks(eig[0], eig[1], eig[2])
        || breaks(eig[0], eig[2], eig[1])
        || breaks(eig[1], eig[2], eig[0])
    {
        return Err(invalid(
            name,
            "the principal moments of inertia break the triangle inequality",
        ));
    }
    Ok(MassProperties {
        volume,
        com,
        inertia,
    })
}

/// The eigenvalues of a symmetric tensor, largest first, and the rotation whose columns
/// are the matching eigenvectors (a right-handed frame).
fn principal(inertia: &Matrix3<f64>) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let eig = inertia.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let values = Vector3::new(
        eig.eigenvalues[order[0]],
        eig.eigenvalues[order[1]],
        eig.eigenvalues[order[2]],
    );
    let mut axes = Matrix3::from_columns(&[
        eig.eigenvectors.column(order[0]).into_owned(),
        eig.eigenvectors.column(order[1]).into_owned(),
        eig.eigenvectors.column(order[2]).into_owned(),
    ]);
    if axes.determinant() < 0.0 {
        let c = -axes.column(2).into_owned();
        axes.set_column(2, &c);
    }
    let rotation = Rotation3::from_matrix_unchecked(axes);
    (values, UnitQuaternion::from_rotation_matrix(&rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// The unit cube [0, 1]³ as 12 outward triangles.
    fn cube() -> TriangleMesh {
        let mut vertices = Vec::new();
        for i in 0..8 {
            vertices.push([(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32]);
        }
        // Quads of the six faces, counter-clockwise seen from outside.
        let quads = [
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let mut faces = Vec::new();
        for q in quads {
            faces.push([q[0], q[1], q[2]]);
            faces.push([q[0], q[2], q[3]]);
        }
        TriangleMesh {
            vertices,
            faces,
            format: MeshFormat::Obj,
        }
    }

    fn cube_obj() -> String {
        let mut s = String::from("# unit cube\no cube\n");
        for i in 0..8 {
            s += &format!("v {} {} {}\n", i & 1, (i >> 1) & 1, (i >> 2) & 1);
        }
        s += "vn 0 0 1\nvt 0 0\n";
        // One quad with v/vt/vn, one with negative indices, the rest plain.
        s += "f 1/1/1 3/1/1 4/1/1 2/1/1\nf -4 -3 -1 -2\nf 1 2 6 5\nf 3 7 8 4\nf 1//1 5//1 7//1 3//1\nf 2 4 8 6\n";
        s
    }

    fn binary_stl(mesh: &TriangleMesh) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(mesh.faces.len() as u32).to_le_bytes());
        for f in &mesh.faces {
            b.extend_from_slice(&[0u8; 12]);
            for &k in f {
                for x in mesh.vertices[k as usize] {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
        b
    }

    fn ascii_stl(mesh: &TriangleMesh) -> String {
        let mut s = String::from("solid cube\n");
        for f in &mesh.faces {
            s += "facet normal 0 0 0\nouter loop\n";
            for &k in f {
                let v = mesh.vertices[k as usize];
                s += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
            }
            s += "endloop\nendfacet\n";
        }
        s + "endsolid cube\n"
    }

    fn props(mesh: &TriangleMesh, inertia: MeshInertia) -> MassProperties {
        let options = MeshOptions {
            inertia,
            ..MeshOptions::default()
        };
        mass_properties(mesh, &options, "test").unwrap()
    }

    #[test]
    fn unit_cube_in_every_mode() {
        for mode in [MeshInertia::Exact, MeshInertia::Legacy] {
            let p = props(&cube(), mode);
            assert!(rel(p.volume, 1.0) < 1e-14);
            assert!((p.com - Vector3::repeat(0.5)).norm() < 1e-15);
            assert!((p.inertia - Matrix3::identity() / 6.0).norm() < 1e-15);
        }
        // A shell of the unit cube: area 6, each face's second moments by hand.
        let p = props(&cube(), MeshInertia::Shell);
        assert!(rel(p.volume, 6.0) < 1e-14);
        assert!((p.com - Vector3::repeat(0.5)).norm() < 1e-15);
        // About the x axis: the two x faces (area 1, ∫(y²+z²) = 1/6 each), the four others
        // (∫ over a face at distance ½ along y or z: 1/12 + 1/4).
        let ixx = 2.0 * (1.0 / 6.0) + 4.0 * (1.0 / 12.0 + 0.25);
        assert!((p.inertia - Matrix3::identity() * ixx).norm() < 1e-14);
    }

    #[test]
    fn scale_refpos_and_refquat() {
        let options = MeshOptions {
            scale: [2.0, 3.0, 4.0],
            ..MeshOptions::default()
        };
        let p = mass_properties(&cube(), &options, "test").unwrap();
        assert!(rel(p.volume, 24.0) < 1e-14);
        assert!((p.com - Vector3::new(1.0, 1.5, 2.0)).norm() < 1e-14);
        let m = 24.0;
        let want =
            Matrix3::from_diagonal(&Vector3::new(9.0 + 16.0, 4.0 + 16.0, 4.0 + 9.0)) * (m / 12.0);
        assert!((p.inertia - want).norm() < 1e-12);
        // A mirroring scale keeps the volume positive in exact mode.
        let options = MeshOptions {
            scale: [-1.0, 1.0, 1.0],
            inertia: MeshInertia::Exact,
            ..MeshOptions::default()
        };
        let p = mass_properties(&cube(), &options, "test").unwrap();
        assert!(
            rel(p.volume, 1.0) < 1e-14 && (p.com - Vector3::new(-0.5, 0.5, 0.5)).norm() < 1e-15
        );
        // refpos moves the centre of mass; refquat (90° about z) rotates it by the inverse.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let options = MeshOptions {
            refpos: [0.5, 0.0, 0.0],
            refquat: [s, 0.0, 0.0, s],
            ..MeshOptions::default()
        };
        let p = mass_properties(&cube(), &options, "test").unwrap();
        assert!(
            (p.com - Vector3::new(0.5, 0.0, 0.5)).norm() < 1e-15,
            "{}",
            p.com
        );
    }

    #[test]
    fn tetrahedron_closed_form() {
        // The corner tetrahedron of [0, a]³: volume a³/6, centre a/4 (1, 1, 1), and
        // inertia about the centre: diagonal a⁵/80, off-diagonal a⁵/480 (= m a²/80 · …).
        let a = 2.0f32;
        let mesh = TriangleMesh {
            vertices: vec![[0.0, 0.0, 0.0], [a, 0.0, 0.0], [0.0, a, 0.0], [0.0, 0.0, a]],
            faces: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            format: MeshFormat::Stl,
        };
        let a = a as f64;
        let m = a.powi(3) / 6.0;
        for mode in [MeshInertia::Exact, MeshInertia::Legacy] {
            let p = props(&mesh, mode);
            assert!(rel(p.volume, m) < 1e-14);
            assert!((p.com - Vector3::repeat(a / 4.0)).norm() < 1e-15);
            // About the corner: ∫x² = a⁵/60, ∫xy = a⁵/120; shifted to the centre.
            let (xx, xy) = (
                a.powi(5) / 60.0 - m * a * a / 16.0,
                a.powi(5) / 120.0 - m * a * a / 16.0,
            );
            let want = Matrix3::new(2.0 * xx, -xy, -xy, -xy, 2.0 * xx, -xy, -xy, -xy, 2.0 * xx);
            assert!(
                (p.inertia - want).norm() < 1e-14 * want.norm(),
                "{} vs {}",
                p.inertia,
                want
            );
        }
    }

    /// A UV sphere of radius r (n rings, 2n segments), outward triangles.
    fn sphere(r: f64, n: usize) -> TriangleMesh {
        let mut vertices = vec![[0.0, 0.0, r as f32]];
        for i in 1..n {
            let th = std::f64::consts::PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let ph = std::f64::consts::PI * j as f64 / n as f64;
                vertices.push([
                    (r * th.sin() * ph.cos()) as f32,
                    (r * th.sin() * ph.sin()) as f32,
                    (r * th.cos()) as f32,
                ]);
            }
        }
        vertices.push([0.0, 0.0, -r as f32]);
        let ring = |i: usize, j: usize| (1 + (i - 1) * 2 * n + j % (2 * n)) as u32;
        let south = (vertices.len() - 1) as u32;
        let mut faces = Vec::new();
        for j in 0..2 * n {
            faces.push([0, ring(1, j), ring(1, j + 1)]);
            faces.push([south, ring(n - 1, j + 1), ring(n - 1, j)]);
        }
        for i in 1..n - 1 {
            for j in 0..2 * n {
                faces.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                faces.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        TriangleMesh {
            vertices,
            faces,
            format: MeshFormat::Obj,
        }
    }

    #[test]
    fn sphere_converges_to_closed_form() {
        let r = 0.3;
        let p = props(&sphere(r, 96), MeshInertia::Exact);
        let v = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!(rel(p.volume, v) < 2e-3, "{} vs {v}", p.volume);
        assert!(p.com.norm() < 1e-9);
        let i = 0.4 * v * r * r;
        for k in 0..3 {
            assert!(
                rel(p.inertia[(k, k)], i) < 4e-3,
                "{} vs {i}",
                p.inertia[(k, k)]
            );
        }
        // Legacy agrees with exact on a convex, consistently oriented mesh.
        let l = props(&sphere(r, 96), MeshInertia::Legacy);
        assert!(
            rel(l.volume, p.volume) < 1e-12
                && (l.inertia - p.inertia).norm() < 1e-12 * p.inertia.norm()
        );
        // The shell tends to 2/3 m r² with m the area.
        let s = props(&sphere(r, 96), MeshInertia::Shell);
        let area = 4.0 * std::f64::consts::PI * r * r;
        assert!(rel(s.volume, area) < 2e-3);
        assert!(rel(s.inertia[(0, 0)], 2.0 / 3.0 * area * r * r) < 4e-3);
    }

    #[test]
    fn obj_and_stl_of_one_mesh_agree() {
        let want = props(&cube(), MeshInertia::Legacy);
        let obj = parse_obj(cube_obj().as_bytes(), "cube.obj").unwrap();
        assert_eq!(obj.faces.len(), 12);
        let bin = parse_stl(&binary_stl(&cube()), "cube.stl").unwrap();
        assert_eq!(bin.vertices.len(), 8, "binary STL vertices merged");
        let asc = parse_stl(ascii_stl(&cube()).as_bytes(), "cube.stl").unwrap();
        for m in [&obj, &bin, &asc] {
            let p = props(m, MeshInertia::Exact);
            assert!((p.volume - want.volume).abs() < 1e-15);
            assert!((p.com - want.com).norm() < 1e-15);
            assert!((p.inertia - want.inertia).norm() < 1e-15);
        }
        // A sphere written as OBJ and read back.
        let s = sphere(0.1, 12);
        let mut text = String::new();
        for v in &s.vertices {
            text += &format!("v {:e} {:e} {:e}\n", v[0], v[1], v[2]);
        }
        for f in &s.faces {
            text += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
        }
        let a = props(
            &parse_obj(text.as_bytes(), "s.obj").unwrap(),
            MeshInertia::Legacy,
        );
        let b = props(
            &parse_stl(&binary_stl(&s), "s.stl").unwrap(),
            MeshInertia::Legacy,
        );
        assert!(
            rel(a.volume, b.volume) < 1e-14
                && (a.inertia - b.inertia).norm() < 1e-14 * a.inertia.norm()
        );
    }

    #[test]
    fn obj_reads_only_the_first_shape_with_faces() {
        let mut text = cube_obj();
        text += "o second\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -1 -2 -3\n";
        let m = parse_obj(text.as_bytes(), "two.obj").unwrap();
        assert_eq!(m.faces.len(), 12);
        assert_eq!(m.vertices.len(), 11);
    }

    #[test]
    fn principal_axes_of_a_box() {
        let options = MeshOptions {
            scale: [1.0, 2.0, 3.0],
            ..MeshOptions::default()
        };
        let p = mass_properties(&cube(), &options, "t").unwrap();
        let (eig, q) = p.principal();
        assert!(eig[0] >= eig[1] && eig[1] >= eig[2]);
        let r = q.to_rotation_matrix();
        let back = r.matrix() * Matrix3::from_diagonal(&eig) * r.matrix().transpose();
        assert!((back - p.inertia).norm() < 1e-12);
        // MuJoCo's form of a box-shaped mesh: already principal, so unchanged.
        assert!((p.mujoco_inertia() - p.inertia).norm() < 1e-14 * p.inertia.norm());
        // A rotated tetrahedron: within MuJoCo's early stop of the true tensor.
        let t = TriangleMesh {
            vertices: vec![
                [0.1, 0.0, 0.0],
                [1.0, 0.2, 0.0],
                [0.0, 1.3, 0.1],
                [0.2, 0.0, 0.7],
            ],
            faces: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
            format: MeshFormat::Stl,
        };
        let p = mass_properties(&t, &MeshOptions::default(), "t").unwrap();
        let m = p.mujoco_inertia();
        assert!(
            (m - p.inertia).norm() < 3e-7 * p.inertia.norm(),
            "{m} vs {}",
            p.inertia
        );
    }

    #[test]
    fn hostile_inputs_are_clear_errors() {
        let e = |r: Result<TriangleMesh>| r.unwrap_err().to_string();
        // Truncated binary STL (not ASCII either).
        let mut b = binary_stl(&cube());
        b.truncate(b.len() - 7);
        assert!(e(parse_stl(&b, "t.stl")).contains("neither a binary STL"));
        assert!(e(parse_stl(b"", "t.stl")).contains("neither"));
        assert!(e(parse_stl(b"solid x\nvertex 1 2\n", "t.stl")).contains("fewer than three"));
        assert!(e(parse_stl(b"solid x\nvertex 1 2 nope\n", "t.stl")).contains("not a number"));
        assert!(e(parse_stl(b"solid x\nvertex 1 2 3\n", "t.stl")).contains("multiple of three"));
        // A header claiming a billion triangles is refused by the size, not allocated.
        let mut h = vec![0u8; 84];
        h[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(e(parse_stl(&h, "t.stl")).contains("neither"));
        assert!(e(parse_obj(b"v 0 0 0\nf 1 2 3\n", "t.obj")).contains("out of range"));
        assert!(e(parse_obj(b"v 0 0 0\nf 0 1 1\n", "t.obj")).contains("index 0"));
        assert!(e(parse_obj(b"v 0 0 0\nf 1 -5 1\n", "t.obj")).contains("out of range"));
        assert!(e(parse_obj(b"v 0 0\n", "t.obj")).contains("fewer than three"));
        assert!(e(parse_obj(b"f 1 2\n", "t.obj")).contains("fewer than three"));
        assert!(e(parse_obj(&[0xff, 0xfe], "t.obj")).contains("UTF-8"));
        assert!(e(parse_msh(&[1, 2, 3], "t.msh")).contains("header"));
        let mut msh = Vec::new();
        for n in [4i32, 0, 0, 1] {
            msh.extend_from_slice(&n.to_le_bytes());
        }
        msh.extend_from_slice(&[0u8; 48]);
        msh.extend_from_slice(&[0, 0, 0, 0, 1, 0, 0, 0, 9, 0, 0, 0]);
        assert!(e(parse_msh(&msh, "t.msh")).contains("out of range"));
        msh.pop();
        assert!(e(parse_msh(&msh, "t.msh")).contains("bytes"));

        let p = |m: &TriangleMesh, mode| {
            let o = MeshOptions {
                inertia: mode,
                ..MeshOptions::default()
            };
            mass_properties(m, &o, "t").unwrap_err().to_string()
        };
        let mut nan = cube();
        nan.vertices[3][1] = f32::NAN;
        assert!(p(&nan, MeshInertia::Legacy).contains("not finite"));
        let mut big = cube();
        big.vertices[3][1] = 1e30;
        assert!(p(&big, MeshInertia::Legacy).contains("2³⁰"));
        // A flat mesh: zero volume.
        let flat = TriangleMesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            faces: vec![[0, 1, 2], [1, 3, 2]],
            format: MeshFormat::Obj,
        };
        assert!(p(&flat, MeshInertia::Exact).contains("too small"));
        assert!(p(&flat, MeshInertia::Legacy).contains("too small"));
        // …whose shell is a (flat) plate: its principal moments meet A + B = C.
        assert!(mass_properties(
            &flat,
            &MeshOptions {
                inertia: MeshInertia::Shell,
                ..MeshOptions::default()
            },
            "t"
        )
        .is_ok());
        // All faces degenerate.
        let mut degenerate = flat.clone();
        degenerate.vertices = vec![[0.0; 3]; 4];
        assert!(p(&degenerate, MeshInertia::Shell).contains("surface area"));
        // Inward faces: exact refuses a negative volume, legacy does not care.
        let mut inward = cube();
        for f in &mut inward.faces {
            f.swap(1, 2);
        }
        assert!(p(&inward, MeshInertia::Exact).contains("negative"));
        assert!(mass_properties(&inward, &MeshOptions::default(), "t").is_ok());
        // One flipped face: exact sees the inconsistent orientation.
        let mut mixed = cube();
        mixed.faces[0].swap(1, 2);
        assert!(p(&mixed, MeshInertia::Exact).contains("inconsistent orientation"));
        assert!(p(&cube(), MeshInertia::Convex).contains("convex hull"));
        let mut few = cube();
        few.vertices.truncate(3);
        few.faces = vec![[0, 1, 2]];
        assert!(p(&few, MeshInertia::Legacy).contains("at least 4"));
        let mut oob = cube();
        oob.faces[5][2] = 99;
        assert!(p(&oob, MeshInertia::Legacy).contains("out of range"));
        let mut none = cube();
        none.faces.clear();
        assert!(p(&none, MeshInertia::Legacy).contains("no faces"));
        assert!(
            MeshInertia::from_keyword("exact") == Some(MeshInertia::Exact)
                && MeshInertia::from_keyword("x").is_none()
        );
    }

    #[test]
    fn files_are_read_by_extension_and_bounded() {
        let dir = std::env::temp_dir().join(format!("opspace-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let stl = dir.join("cube.STL");
        std::fs::write(&stl, binary_stl(&cube())).unwrap();
        let p = mesh_mass_properties(&stl, &MeshOptions::default()).unwrap();
        assert!(rel(p.volume, 1.0) < 1e-14);
        let obj = dir.join("cube.obj");
        std::fs::write(&obj, cube_obj()).unwrap();
        assert!(
            rel(
                mesh_mass_properties(&obj, &MeshOptions::default())
                    .unwrap()
                    .volume,
                1.0
            ) < 1e-14
        );
        let other = dir.join("cube.ply");
        std::fs::write(&other, "ply").unwrap();
        assert!(read_mesh(&other)
            .unwrap_err()
            .to_string()
            .contains(".stl, .obj or .msh"));
        let missing = read_mesh(&dir.join("missing.stl")).unwrap_err().to_string();
        assert!(
            missing.contains("cannot read") && missing.contains("missing.stl"),
            "{missing}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
