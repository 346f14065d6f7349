//! MJCF (MuJoCo's XML) loading into a [`ModelBuilder`], read with `roxmltree`.
//!
//! What is read, and how it maps onto the model:
//! * **Bodies** (`<worldbody>`'s tree, `<frame>`s within it) become links named after
//!   them (an unnamed body `body{id}`, `id` MuJoCo's body id, the world being 0); the root
//!   link is `world`. Each `<site>` becomes a frame of its own name (an unnamed one
//!   `site{id}`; a name a body already has gets a `#1` suffix and a warning).
//! * **Joints** `hinge` (revolute), `slide` (prismatic), `ball` (spherical) and `free`
//!   (floating; on bodies of the world only), in MuJoCo's order (the document's), with
//!   `pos`, `axis`, `range` (`limited`, or `<compiler autolimits>`), `ref` (folded into
//!   the joint's placement so that `q` is MuJoCo's `qpos`), `armature`, and `damping`,
//!   `frictionloss`, `stiffness`, `springref` as [`JointDynamics`](super::JointDynamics).
//!   Several joints in one body form a chain as MuJoCo composes them (the walk's doc, in
//!   `bodies`). An unnamed joint is `joint{id}`.
//! * **Coordinates.** Hinge and slide: `q = qpos`. Ball: `q = [x, y, z, w]` where
//!   MuJoCo's `qpos` is `[w, x, y, z]`; same angular velocity (child frame). Free:
//!   `q = [x, y, z, qx, qy, qz, qw]` (MuJoCo `[x, y, z, w, x, y, z]`), and
//!   `v = [Rᵀ ṗ; ω]` — the linear velocity in the body frame, where MuJoCo's `qvel` has
//!   it in the world frame (`ṗ`).
//! * **Inertia**: `<inertial>` (`pos`, `quat`/`axisangle`/`euler`/`xyaxes`/`zaxis`,
//!   `mass`, `diaginertia`/`fullinertia`), or the geoms' as `inertiafromgeom` says
//!   (`auto`: for bodies without `<inertial>`), with `boundmass`, `boundinertia`,
//!   `balanceinertia` and `settotalmass`.
//! * **`<compiler>`**: `angle` (degrees by default), `eulerseq`, `autolimits`,
//!   `inertiafromgeom`, `inertiagrouprange`, `meshdir`/`assetdir`; `coordinate="global"`
//!   is refused. **`<option gravity>`** is the model's gravity (0 under `<flag
//!   gravity="disable"/>`).
//! * **Defaults**: `<default>` classes, nested, with `class` and `childclass`.
//! * **`<include file>`**: resolved relative to the including file, bounded in depth,
//!   cycles refused, kept in the model's folder unless [`IncludePolicy::Anywhere`].
//! * **Actuators** give effort limits (`actuators`' doc).
//! * **Keyframes** (`<keyframe><key name qpos>`) become named configurations
//!   ([`Model::named_configuration`](super::Model::named_configuration)), converted to
//!   `q`; `qpos0`, MuJoCo's reference configuration (each `ref`, each free body where the
//!   file places it), is one too.
//!
//! Not dynamics, or not modelled, and named in a warning when present: tendons,
//! equality constraints, height fields, plugins, flexes and composites, `gravcomp`, a
//! ball joint's range. Visual and collision-only data (materials, textures, cameras,
//! lights, contact pairs, sensors) are not read by the loader; [`visual_geoms`] lists
//! the geoms as a viewer draws them (shapes, poses, mesh files, colours, groups).

mod actuators;
mod attrs;
mod bodies;
mod defaults;
mod inertia;
mod keyframes;
mod settings;
mod tree;
mod visuals;

use std::path::Path;

pub use tree::{IncludePolicy, MAX_BODY_DEPTH, MAX_DEPTH, MAX_INCLUDE_DEPTH};
pub use visuals::{visual_geoms, GeomKind, VisualGeom, VisualMesh};

use self::attrs::bad;
use self::tree::Element;
use super::{JointOrder, Model, ModelBuilder};
use crate::error::Result;

impl ModelBuilder {
    /// A builder holding the robot of MJCF `text` (includes refused and mesh files not
    /// read: there is no folder to find them in; [`ModelBuilder::from_mjcf_str_in`] gives
    /// one).
    pub fn from_mjcf_str(text: &str) -> Result<ModelBuilder> {
        let root = tree::read(text, "<string>", None, IncludePolicy::Refuse)?;
        load(&root, None, IncludePolicy::Refuse, false)
    }

    /// A builder holding the robot of the MJCF file at `path` (includes kept inside its
    /// folder: [`ModelBuilder::from_mjcf_file_with`] chooses).
    pub fn from_mjcf_file(path: impl AsRef<Path>) -> Result<ModelBuilder> {
        Self::from_mjcf_file_with(path, IncludePolicy::ModelFolder)
    }

    /// A builder holding the robot of MJCF `text` whose includes and relative mesh files
    /// resolve against `folder` (both kept inside it, as for a file there).
    pub fn from_mjcf_str_in(text: &str, folder: impl AsRef<Path>) -> Result<ModelBuilder> {
        let folder = folder.as_ref();
        let root = tree::read_in(text, "<string>", folder, IncludePolicy::ModelFolder)?;
        load(&root, Some(folder), IncludePolicy::ModelFolder, false)
    }

    /// A builder holding the robot of MJCF `text` whose links' mass properties are
    /// `links` (link name, and `None` for a massless link) instead of what its inertials
    /// and geoms give: text written by [`expand_file`] with the links of the model it
    /// described ([`ModelBuilder::link_names`], [`ModelBuilder::link_inertia`]) loads
    /// without its included or mesh files, to the same model (what a Python pickle
    /// carries). Every link named must exist.
    pub fn from_mjcf_str_with_links(
        text: &str,
        links: &[(String, Option<crate::model::LinkInertia>)],
    ) -> Result<ModelBuilder> {
        let root = tree::read(text, "<string>", None, IncludePolicy::Refuse)?;
        let mut b = load(&root, None, IncludePolicy::Refuse, true)?;
        for (name, li) in links {
            let Some(slot) = b.links.iter_mut().find(|(n, _)| n == name) else {
                return Err(crate::error::Error::UnknownName {
                    kind: "link",
                    name: name.clone(),
                });
            };
            slot.1 = *li;
        }
        Ok(b)
    }

    /// [`ModelBuilder::from_mjcf_file`] with the given policy for its includes and the
    /// mesh files read for inertia.
    pub fn from_mjcf_file_with(
        path: impl AsRef<Path>,
        includes: IncludePolicy,
    ) -> Result<ModelBuilder> {
        let path = path.as_ref();
        load(&read_file(path, includes)?, path.parent(), includes, false)
    }
}

/// The document of the MJCF file at `path`, its includes in place under `includes`.
fn read_file(path: &Path, includes: IncludePolicy) -> Result<Element> {
    let text = super::xml::read_bounded(path)?;
    tree::read(&text, &path.display().to_string(), Some(path), includes)
}

/// The MJCF file at `path` as one document: each `<include>` replaced by what it
/// includes (under `includes`), comments dropped — text that loads without the
/// included files (mesh files still resolve against the file's folder).
pub fn expand_file(path: impl AsRef<Path>, includes: IncludePolicy) -> Result<String> {
    Ok(tree::to_xml(&read_file(path.as_ref(), includes)?))
}

/// [`ModelBuilder::from_mjcf_file_with`] and [`expand_file`] from one read of the
/// files: the description, and the document with its includes in place.
pub fn load_and_expand_file(
    path: impl AsRef<Path>,
    includes: IncludePolicy,
) -> Result<(ModelBuilder, String)> {
    let path = path.as_ref();
    let root = read_file(path, includes)?;
    Ok((
        load(&root, path.parent(), includes, false)?,
        tree::to_xml(&root),
    ))
}

impl Model {
    /// Loads MJCF text with the default options (see [`ModelBuilder::from_mjcf_str`]).
    ///
    /// ```
    /// # use opspace_core as opspace;
    /// let xml = r#"<mujoco><worldbody><body name="arm" pos="0 0 1">
    ///   <joint name="hinge" axis="0 1 0" range="-90 90"/>
    ///   <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05"/>
    /// </body></worldbody></mujoco>"#;
    /// let model = opspace::Model::from_mjcf_str(xml)?;
    /// assert_eq!(model.joint_names().collect::<Vec<_>>(), ["hinge"]);
    /// assert!((model.upper_limits()[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    /// # Ok::<(), opspace::Error>(())
    /// ```
    pub fn from_mjcf_str(text: &str) -> Result<Model> {
        ModelBuilder::from_mjcf_str(text)?.build()
    }

    /// Loads an MJCF file with the default options.
    pub fn from_mjcf_file(path: impl AsRef<Path>) -> Result<Model> {
        ModelBuilder::from_mjcf_file(path)?.build()
    }
}

/// The elements that change the dynamics in MuJoCo but are not modelled here.
const NOT_MODELLED: &[(&str, &str)] = &[
    ("tendon", "tendons"),
    ("equality", "equality constraints"),
    ("extension", "plugins"),
    ("deformable", "flexes and skins"),
];

/// The description of document `root` in `folder`, its includes and mesh files under
/// `policy`; with `links_given`, mesh geoms are not read and `settotalmass` is not
/// applied (the caller sets every link's mass properties).
fn load(
    root: &Element,
    folder: Option<&Path>,
    policy: IncludePolicy,
    links_given: bool,
) -> Result<ModelBuilder> {
    let (units, mut compiler, defaults) = settings::settings(root, folder)?;
    compiler.mesh_files = inertia::MeshFiles::of(folder, policy);
    compiler.links_given = links_given;
    let name = root.attr("model").unwrap_or("MuJoCo Model");
    let mut b = ModelBuilder::new(name).joint_order(JointOrder::Declared);
    let mut gravity = None;
    let mut gravity_off = false;
    for o in root.children_named("option") {
        if let Some(g) = o.attr("gravity") {
            gravity = Some(attrs::vec3(o, "gravity", g)?);
        }
        for f in o.children_named("flag") {
            if let Some(t) = f.attr("gravity") {
                gravity_off = match t.trim() {
                    "disable" => true,
                    "enable" => false,
                    other => {
                        return Err(bad(
                            f,
                            "gravity",
                            format!("is '{other}', not enable or disable"),
                        ))
                    }
                };
            }
        }
    }
    if gravity_off {
        b = b.gravity(nalgebra::Vector3::zeros());
    } else if let Some(g) = gravity {
        b = b.gravity(g);
    }
    for (tag, what) in NOT_MODELLED {
        let n: usize = root
            .children_named(tag)
            .map(|s| s.children.len().max(1))
            .sum();
        if n > 0 {
            b.warn(format!(
                "<{tag}>: {n} element{} ({what}) not modelled; the dynamics are the tree's alone",
                if n == 1 { "" } else { "s" }
            ));
        }
    }
    let empty_world = Element::empty("worldbody", root);
    let mut walk = bodies::Walk::new(&units, &defaults, &compiler, b);
    let mut worlds = root.children_named("worldbody").peekable();
    if worlds.peek().is_none() {
        // MuJoCo compiles a file without one (a fragment meant for inclusion) to an
        // empty world.
        walk.b
            .warn("no <worldbody>: the model is the world alone".to_string());
        walk.world(&empty_world)?;
    }
    for w in worlds {
        walk.world(w)?;
    }
    let coordinates = std::mem::take(&mut walk.coordinates);
    let mut b = std::mem::take(&mut walk.b);
    actuators::apply(root, &defaults, compiler.autolimits, &mut b)?;
    if compiler.settotalmass > 0.0 && !links_given {
        let total: f64 = b
            .links
            .iter()
            .filter_map(|(_, li)| li.map(|l| l.mass))
            .sum();
        if total > 0.0 {
            let k = compiler.settotalmass / total;
            for (_, li) in b.links.iter_mut() {
                if let Some(l) = li {
                    *l = l.scaled(k);
                }
            }
        }
    }
    let keys = keyframes::named_configurations(root, &coordinates)?;
    for (name, values) in keys {
        b = b.named_configuration(&name, values);
    }
    Ok(b)
}
