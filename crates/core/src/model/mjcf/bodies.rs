//! The `<worldbody>` walk: each `<body>` a link, its joints a chain of joints from the
//! parent link (MuJoCo's composition, below), its `<inertial>` (or its geoms) the link's
//! inertia, and each `<site>` a frame on a massless link welded to its body.
//!
//! **Joints.** MuJoCo places a body at `X_B` (its `pos` and orientation) in its parent and
//! applies its joints in order, each in the frame the previous ones left: a hinge turns
//! by `q − ref` about `axis` through its anchor `pos` (`T(p) R(axis, q − ref) T(−p)`), a
//! ball turns by its quaternion about its anchor, a slide moves by `(q − ref)·axis`. The
//! chain here is the same product: joint `i`'s origin is what is left of the body's
//! placement times `T(pᵢ)`, with `R(axis, −ref)` (or `T(−ref·axis)`) folded in, so that
//! `q` is MuJoCo's `qpos` unchanged; a joint anchored off the body's origin ends on a
//! massless link `{body}/{joint}` and the body follows on a fixed joint `T(−pᵢ)`. A free
//! joint carries its body from the world frame directly (MuJoCo's `qpos` of a free
//! joint is the body's world pose; its quaternion is reordered, see the module doc).

use nalgebra::{Matrix3, Vector3};

use super::attrs::{self, bad, Pose, Units};
use super::defaults::{Defaults, Kind, View, MAIN};
use super::inertia::{body_inertia, Compiler};
use super::keyframes::Coordinate;
use super::tree::{parse_error, Element, MAX_BODY_DEPTH};
use crate::error::Result;
use crate::model::{JointDynamics, JointKind, JointSpec, JointSpecKind, Limits, ModelBuilder};

/// The walk's state: what it reads with and what it has made.
pub(super) struct Walk<'a> {
    pub units: &'a Units,
    pub defaults: &'a Defaults,
    pub compiler: &'a Compiler,
    pub b: ModelBuilder,
    /// The moving joints in MuJoCo's order, with what `qpos` holds for each.
    pub coordinates: Vec<Coordinate>,
    /// Every geom, in the document's order, with the link it is on.
    pub geoms: Vec<PlacedGeom<'a>>,
    /// Bodies seen (MuJoCo's body ids: the world is 0).
    bodies: usize,
    joints: usize,
    sites: usize,
    /// Every link name given out, for unique frame names.
    links: std::collections::HashSet<String>,
    /// The names the file gives (generated names avoid them; bodies keep theirs).
    names: Names,
    /// Every joint name given out.
    joint_names: std::collections::HashSet<String>,
    /// The links welded to the world (the world, and bodies without joints on them).
    static_links: std::collections::HashSet<String>,
    /// The tags ignored already warned about.
    warned: std::collections::HashSet<String>,
}

/// A geom as the walk meets it: the element, the link (body frame) it is on, the pose of
/// the frame its own pose is given in relative to the link (the `<frame>`s around it),
/// and the class its enclosing bodies and frames give.
pub(super) struct PlacedGeom<'a> {
    pub el: &'a Element,
    pub link: String,
    pub at: Pose,
    pub childclass: &'a str,
}

impl<'a> Walk<'a> {
    pub fn new(
        units: &'a Units,
        defaults: &'a Defaults,
        compiler: &'a Compiler,
        b: ModelBuilder,
    ) -> Self {
        Walk {
            units,
            defaults,
            compiler,
            b,
            coordinates: Vec::new(),
            geoms: Vec::new(),
            bodies: 1,
            joints: 0,
            sites: 0,
            links: std::collections::HashSet::new(),
            names: Names::default(),
            joint_names: std::collections::HashSet::new(),
            warned: std::collections::HashSet::new(),
            static_links: ["world".to_string()].into_iter().collect(),
        }
    }

    fn warn_once(&mut self, key: &str, message: String) {
        if self.warned.insert(key.to_string()) {
            self.b.warn(message);
        }
    }

    /// A generated name (`body{id}`, `site{id}`, `joint{id}`): `base`, or `base#k` when
    /// the file gives that name to something (the file's names are kept as given).
    fn generated(&self, base: String) -> String {
        let taken = |n: &str| {
            self.names.bodies.contains(n)
                || self.names.sites.contains(n)
                || self.names.joints.contains(n)
                || self.links.contains(n)
                || self.joint_names.contains(n)
        };
        if !taken(&base) {
            return base;
        }
        (1..)
            .map(|k| format!("{base}#{k}"))
            .find(|n| !taken(n))
            .unwrap_or(base)
    }

    /// A link name not given out yet: `name`, else `name` with a suffix (and a warning).
    /// Bodies have the first claim on their names: a site or joint link named as a body
    /// takes the suffix, wherever it comes in the file.
    fn unique_link(&mut self, name: String, el: &Element) -> String {
        let reserved = el.tag != "body" && self.names.bodies.contains(&name);
        if !reserved && self.links.insert(name.clone()) {
            return name;
        }
        let mut k = 1;
        loop {
            let alt = format!("{name}#{k}");
            if self.links.insert(alt.clone()) {
                self.b.warn(format!(
                    "{}: the frame name '{name}' is taken (a body and a site may share a name in MJCF); this frame is '{alt}'",
                    el.describe()
                ));
                return alt;
            }
            k += 1;
        }
    }

    /// The pose an element's `pos` and orientation give (`fromto` too, for geoms and
    /// sites: the midpoint, `z` along the segment).
    pub(super) fn pose_of(
        &self,
        view: &dyn Fn(&str) -> Option<&'a str>,
        el: &Element,
    ) -> Result<Pose> {
        if let Some(ft) = view("fromto") {
            let v = attrs::fixed::<6>(el, "fromto", ft)?;
            let a = Vector3::new(v[0], v[1], v[2]);
            let b = Vector3::new(v[3], v[4], v[5]);
            // MuJoCo's frame of a segment has its z from `to` toward `from`.
            let d = a - b;
            let rot = if d.norm() < 1e-12 {
                Matrix3::identity()
            } else {
                crate::model::topology::align_z_to(&d.normalize())
            };
            return Ok(Pose {
                rot,
                pos: (a + b) / 2.0,
            });
        }
        let pos = match view("pos") {
            Some(t) => attrs::vec3(el, "pos", t)?,
            None => Vector3::zeros(),
        };
        let rot = attrs::orientation(el, self.units, view)?;
        Ok(Pose { rot, pos })
    }

    /// Walks `<worldbody>`: its sites become frames on the world link, its bodies the tree.
    pub fn world(&mut self, world: &'a Element) -> Result<()> {
        // A document may have several `<worldbody>` sections (through includes): one world.
        if self.links.insert("world".to_string()) {
            self.b = std::mem::take(&mut self.b).link("world", None);
        }
        reserve_names(world, &mut self.names, 0)?;
        self.contents(world, "world", Pose::identity(), MAIN, 0)
    }

    /// The children of a body (or the world, or a `<frame>` in them) attached to link
    /// `link`, `at` being the pose of the frame the children's poses are given in,
    /// relative to `link`'s frame.
    fn contents(
        &mut self,
        el: &'a Element,
        link: &str,
        at: Pose,
        childclass: &'a str,
        depth: usize,
    ) -> Result<()> {
        for child in &el.children {
            match child.tag.as_str() {
                "body" => {
                    let p = self.body_placement(child, childclass)?;
                    self.body(child, link, at.then(&p), childclass, depth + 1)?;
                }
                "site" => self.site(child, link, at, childclass)?,
                "frame" => {
                    let cc = child.attr("childclass").unwrap_or(childclass);
                    self.check_class(child, cc)?;
                    let p = self.pose_of(&|a| child.attr(a), child)?;
                    self.contents(child, link, at.then(&p), cc, depth + 1)?;
                }
                "geom" => self.geoms.push(PlacedGeom {
                    el: child,
                    link: link.to_string(),
                    at,
                    childclass,
                }),
                // Read by the body, or not dynamics.
                "joint" | "freejoint" | "inertial" | "camera" | "light" => {}
                "composite" | "flexcomp" | "replicate" | "attach" | "plugin" | "skin" => {
                    let key = child.tag.clone();
                    self.warn_once(
                        &key,
                        format!(
                            "{}: <{}> is not read; the bodies it would make are not in the model",
                            child.describe(),
                            child.tag
                        ),
                    );
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn check_class(&self, el: &Element, class: &str) -> Result<()> {
        if self.defaults.has(class) {
            Ok(())
        } else {
            Err(parse_error(
                &el.file,
                el.line,
                format!("{}: unknown default class '{class}'", el.describe()),
            ))
        }
    }

    fn body_placement(&self, el: &'a Element, _childclass: &str) -> Result<Pose> {
        self.pose_of(&|a| el.attr(a), el)
    }

    fn site(&mut self, el: &'a Element, link: &str, at: Pose, childclass: &'a str) -> Result<()> {
        let v = View::new(el, Kind::Site, childclass, self.defaults)?;
        let p = self.pose_of(&|a| v.get(a), el)?;
        let id = self.sites;
        self.sites += 1;
        let name = match el.attr("name") {
            Some(n) => n.to_string(),
            None => self.generated(format!("site{id}")),
        };
        let name = self.unique_link(name, el);
        let pose = at.then(&p);
        let mut j = JointSpec::fixed(&format!("{name}_site"), link, &name);
        j.origin_rot = pose.rot;
        j.origin_pos = pose.pos;
        self.b = std::mem::take(&mut self.b).link(&name, None).joint(j);
        Ok(())
    }

    /// Body `el`, placed at `x_b` in link `parent`'s frame.
    fn body(
        &mut self,
        el: &'a Element,
        parent: &str,
        x_b: Pose,
        childclass: &'a str,
        depth: usize,
    ) -> Result<()> {
        if depth > MAX_BODY_DEPTH {
            return Err(parse_error(
                &el.file,
                el.line,
                format!("bodies nested more than {MAX_BODY_DEPTH} deep"),
            ));
        }
        let id = self.bodies;
        self.bodies += 1;
        let cc = el.attr("childclass").unwrap_or(childclass);
        self.check_class(el, cc)?;
        let name = match el.attr("name") {
            Some(n) => n.to_string(),
            None => self.generated(format!("body{id}")),
        };
        if name == "world" {
            return Err(parse_error(
                &el.file,
                el.line,
                "a body may not be named 'world' (the name of the world body)",
            ));
        }
        let name = self.unique_link(name, el);
        if el.attr("gravcomp").is_some_and(|g| g.trim() != "0") {
            self.b.warn(format!(
                "{}: gravcomp is not modelled (gravity acts on the body in full)",
                el.describe()
            ));
        }
        let has_joints = el
            .children
            .iter()
            .any(|c| c.tag == "joint" || c.tag == "freejoint");
        let fixed_to_world = self.static_links.contains(parent) && !has_joints;
        let mut skipped = Vec::new();
        let inertia = body_inertia(
            el,
            cc,
            self.defaults,
            self.units,
            self.compiler,
            fixed_to_world.then_some(&mut skipped),
        )?;
        for e in skipped {
            // A body welded to the world moves nothing: its mass is only reported.
            self.b.warn(format!(
                "{}: welded to the world, a geom is left out of the base's mass: {e}",
                el.describe()
            ));
        }
        if fixed_to_world {
            self.static_links.insert(name.clone());
        }
        self.b = std::mem::take(&mut self.b).link(&name, inertia);

        // The joints, in order.
        let mut joints: Vec<&'a Element> = Vec::new();
        for c in &el.children {
            if c.tag == "joint" || c.tag == "freejoint" {
                joints.push(c);
            }
        }
        let mut prev = parent.to_string();
        // What is left of the body's placement, in `prev`'s frame.
        let mut rest = x_b;
        let n = joints.len();
        for (i, jel) in joints.into_iter().enumerate() {
            let v = if jel.tag == "freejoint" {
                View::plain(jel, Kind::Joint)
            } else {
                View::new(jel, Kind::Joint, cc, self.defaults)?
            };
            let kind = if jel.tag == "freejoint" {
                "free"
            } else {
                v.get("type").unwrap_or("hinge").trim()
            };
            let jid = self.joints;
            self.joints += 1;
            let jname = match jel.attr("name") {
                Some(n) => n.to_string(),
                None => self.generated(format!("joint{jid}")),
            };
            if !self.joint_names.insert(jname.clone()) {
                return Err(parse_error(
                    &jel.file,
                    jel.line,
                    format!("{}: a second joint named '{jname}'", jel.describe()),
                ));
            }
            let last = i + 1 == n;
            if kind == "free" {
                if parent != "world" || n != 1 {
                    return Err(parse_error(
                        &jel.file,
                        jel.line,
                        format!(
                            "{}: a free joint must be the only joint of a body of the world",
                            jel.describe()
                        ),
                    ));
                }
                let mut j = JointSpec::floating(&jname, parent, &name);
                j.dynamics = self.dynamics(&v, false)?;
                self.coordinates.push(Coordinate {
                    joint: jname.clone(),
                    kind: JointKind::Floating,
                    qpos0: {
                        let q = nalgebra::UnitQuaternion::from_matrix(&x_b.rot);
                        let q = q.quaternion();
                        vec![x_b.pos.x, x_b.pos.y, x_b.pos.z, q.i, q.j, q.k, q.w]
                    },
                });
                self.armature(&v, &jname, 6)?;
                self.b = std::mem::take(&mut self.b).joint(j);
                rest = Pose::identity();
                prev = name.clone();
                break;
            }
            let anchor = match v.get("pos") {
                Some(t) => attrs::vec3(jel, "pos", t)?,
                None => Vector3::zeros(),
            };
            let axis = match v.get("axis") {
                Some(t) => attrs::vec3(jel, "axis", t)?,
                None => Vector3::z(),
            };
            let (jkind, angular) = match kind {
                "hinge" => (JointKind::Revolute, true),
                "slide" => (JointKind::Prismatic, false),
                "ball" => (JointKind::Spherical, true),
                other => {
                    return Err(bad(
                        jel,
                        "type",
                        format!("is '{other}', not hinge, slide, ball or free"),
                    ))
                }
            };
            if jkind != JointKind::Spherical && axis.norm() < 1e-10 {
                return Err(bad(jel, "axis", "is a zero vector"));
            }
            let axis = if jkind == JointKind::Spherical {
                Vector3::z()
            } else {
                axis.normalize()
            };
            let reference = match v.get("ref") {
                Some(t) if jkind != JointKind::Spherical => {
                    let r = attrs::number(jel, "ref", t)?;
                    if angular {
                        self.units.angle(r)
                    } else {
                        r
                    }
                }
                _ => 0.0,
            };
            let limits = self.limits(&v, jel, jkind)?;
            // The joint's origin: the rest of the placement, to the anchor, with `ref`.
            let origin = if jkind == JointKind::Prismatic {
                rest.then(&Pose::translation(-axis * reference))
            } else {
                let mut o = rest.then(&Pose::translation(anchor));
                if reference != 0.0 {
                    o.rot *= crate::math::spatial::axis_angle(&axis, -reference);
                }
                o
            };
            let off_anchor = jkind != JointKind::Prismatic && anchor.norm() > 0.0;
            let child = if last && !off_anchor {
                name.clone()
            } else {
                let n = format!("{name}/{jname}");
                self.unique_link(n, jel)
            };
            if child != name {
                self.b = std::mem::take(&mut self.b).link(&child, None);
            }
            let mut j = JointSpec {
                name: jname.clone(),
                kind: JointSpecKind::Moving(jkind),
                parent: prev.clone(),
                child: child.clone(),
                origin_rot: origin.rot,
                origin_pos: origin.pos,
                axis,
                limits,
                mimic: None,
                dynamics: self.dynamics(&v, jkind == JointKind::Revolute)?,
            };
            if jkind == JointKind::Spherical {
                j.axis = Vector3::z();
            }
            self.armature(&v, &jname, jkind.nv())?;
            self.b = std::mem::take(&mut self.b).joint(j);
            self.coordinates.push(Coordinate {
                joint: jname.clone(),
                kind: jkind,
                qpos0: if jkind == JointKind::Spherical {
                    vec![0.0, 0.0, 0.0, 1.0]
                } else {
                    vec![reference]
                },
            });
            prev = child;
            rest = if off_anchor {
                Pose::translation(-anchor)
            } else {
                Pose::identity()
            };
        }
        if prev != name {
            // The body on a fixed joint: its whole placement (no joint) or the
            // anchor's offset (the last joint off the body's origin).
            let mut j = JointSpec::fixed(&format!("{name}_weld"), &prev, &name);
            j.origin_rot = rest.rot;
            j.origin_pos = rest.pos;
            self.b = std::mem::take(&mut self.b).joint(j);
        }
        self.contents(el, &name, Pose::identity(), cc, depth)
    }

    fn armature(&mut self, v: &View<'_>, joint: &str, nv: usize) -> Result<()> {
        let Some(t) = v.get("armature") else {
            return Ok(());
        };
        let a = attrs::number(v.el, "armature", t)?;
        if a == 0.0 {
            return Ok(());
        }
        if nv == 1 {
            self.b = std::mem::take(&mut self.b).armature(joint, a);
        } else {
            let names: &[&str] = if nv == 6 {
                &["vx", "vy", "vz", "wx", "wy", "wz"]
            } else {
                &["wx", "wy", "wz"]
            };
            for s in names {
                self.b = std::mem::take(&mut self.b).armature(&format!("{joint}.{s}"), a);
            }
        }
        Ok(())
    }

    /// The joint's damping, friction and spring (`springref` in radians for a hinge, as
    /// `ref`).
    fn dynamics(&self, v: &View<'_>, hinge: bool) -> Result<JointDynamics> {
        let get = |a: &str| -> Result<f64> {
            match v.get(a) {
                Some(t) => attrs::number(v.el, a, t),
                None => Ok(0.0),
            }
        };
        let d = JointDynamics {
            damping: get("damping")?,
            friction: get("frictionloss")?,
            stiffness: get("stiffness")?,
            spring_reference: if hinge {
                self.units.angle(get("springref")?)
            } else {
                get("springref")?
            },
        };
        for (name, x) in [
            ("damping", d.damping),
            ("frictionloss", d.friction),
            ("stiffness", d.stiffness),
        ] {
            if x < 0.0 {
                return Err(bad(v.el, name, format!("is {x}, negative")));
            }
        }
        Ok(d)
    }

    /// The position limits of `range` (with `limited`, or `autolimits`), in radians for a
    /// hinge, and the joint's actuator force range as its effort limit.
    fn limits(&mut self, v: &View<'_>, el: &Element, kind: JointKind) -> Result<Limits> {
        let mut l = Limits::unbounded();
        let limited = match v.get("limited") {
            Some(t) => attrs::tristate(el, "limited", t)?,
            None => None,
        };
        let range = v.get("range");
        let limited = match limited {
            Some(x) => x,
            None => self.compiler.autolimits && range.is_some(),
        };
        if limited {
            let Some(r) = range else {
                return Err(bad(el, "limited", "is true but no range is given"));
            };
            let [lo, hi] = attrs::fixed::<2>(el, "range", r)?;
            if kind == JointKind::Spherical {
                self.b.warn(format!(
                    "{}: a ball joint's range (a cone of {hi} about the rest orientation) is not modelled",
                    el.describe()
                ));
            } else {
                if lo >= hi {
                    return Err(bad(el, "range", format!("is [{lo}, {hi}], empty")));
                }
                let k = if kind == JointKind::Revolute {
                    self.units.angle(1.0)
                } else {
                    1.0
                };
                l.lower = lo * k;
                l.upper = hi * k;
            }
        }
        let frc_limited = match v.get("actuatorfrclimited") {
            Some(t) => attrs::tristate(el, "actuatorfrclimited", t)?,
            None => None,
        };
        let frc = v.get("actuatorfrcrange");
        let frc_limited = frc_limited.unwrap_or(self.compiler.autolimits && frc.is_some());
        if frc_limited {
            if let Some(t) = frc {
                let [lo, hi] = attrs::fixed::<2>(el, "actuatorfrcrange", t)?;
                l.effort = lo.abs().max(hi.abs());
            }
        }
        Ok(l)
    }
}

/// The names the file gives bodies, sites and joints (bounded like the walk): a name
/// given twice to bodies, or twice to sites, is an error naming the second (MuJoCo
/// refuses them too).
fn reserve_names(el: &Element, names: &mut Names, depth: usize) -> Result<()> {
    if depth > 2 * MAX_BODY_DEPTH {
        return Ok(());
    }
    for c in &el.children {
        let Some(n) = c.attr("name") else {
            if c.tag == "body" || c.tag == "frame" {
                reserve_names(c, names, depth + 1)?;
            }
            continue;
        };
        let set = match c.tag.as_str() {
            "body" => Some(&mut names.bodies),
            "site" => Some(&mut names.sites),
            "joint" | "freejoint" => Some(&mut names.joints),
            _ => None,
        };
        if let Some(set) = set {
            if !set.insert(n.to_string()) && c.tag != "joint" && c.tag != "freejoint" {
                return Err(parse_error(
                    &c.file,
                    c.line,
                    format!("{}: a second {} named '{n}'", c.describe(), c.tag),
                ));
            }
        }
        if c.tag == "body" || c.tag == "frame" {
            reserve_names(c, names, depth + 1)?;
        }
    }
    Ok(())
}

/// The names a file gives.
#[derive(Default)]
pub(super) struct Names {
    bodies: std::collections::HashSet<String>,
    sites: std::collections::HashSet<String>,
    joints: std::collections::HashSet<String>,
}
