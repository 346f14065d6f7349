//! Default classes (`<default class="…">`, nested, the top one `main`) and how an
//! element's attribute is found: on the element, else in its class — the element's
//! `class`, else the `childclass` of its nearest enclosing body or frame, else `main` —
//! and that class's ancestors.

use std::collections::HashMap;

use super::tree::{parse_error, Element};
use crate::error::Result;

/// The kinds of element a default class holds defaults for, as the loader reads them;
/// every actuator shortcut (`motor`, `position`, …) sets the one actuator default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Kind {
    Joint,
    Geom,
    Site,
    Mesh,
    Material,
    Actuator,
}

/// The actuator elements (`<actuator>`'s children and their defaults).
pub(crate) const ACTUATORS: &[&str] = &[
    "general",
    "motor",
    "position",
    "velocity",
    "intvelocity",
    "damper",
    "cylinder",
    "muscle",
    "adhesion",
    "plugin",
];

impl Kind {
    fn of(tag: &str) -> Option<Kind> {
        match tag {
            "joint" => Some(Kind::Joint),
            "geom" => Some(Kind::Geom),
            "site" => Some(Kind::Site),
            "mesh" => Some(Kind::Mesh),
            "material" => Some(Kind::Material),
            t if ACTUATORS.contains(&t) => Some(Kind::Actuator),
            _ => None,
        }
    }
}

#[derive(Debug, Default)]
struct Class {
    parent: Option<String>,
    attrs: HashMap<Kind, Vec<(String, String)>>,
}

/// Every class of the document.
#[derive(Debug)]
pub(crate) struct Defaults {
    classes: HashMap<String, Class>,
}

/// The name of the top class.
pub(crate) const MAIN: &str = "main";

impl Defaults {
    /// The classes of the `<default>` sections among `root`'s children.
    pub fn read(root: &Element) -> Result<Defaults> {
        let mut d = Defaults {
            classes: HashMap::new(),
        };
        d.classes.insert(MAIN.to_string(), Class::default());
        for section in root.children_named("default") {
            let name = section.attr("class").unwrap_or(MAIN);
            d.define(section, name, None, 0)?;
        }
        Ok(d)
    }

    fn define(
        &mut self,
        el: &Element,
        name: &str,
        parent: Option<&str>,
        depth: usize,
    ) -> Result<()> {
        if depth > 64 {
            return Err(parse_error(
                &el.file,
                el.line,
                "default classes nested more than 64 deep",
            ));
        }
        if parent.is_some() && self.classes.contains_key(name) {
            return Err(parse_error(
                &el.file,
                el.line,
                format!("default class '{name}' is defined twice"),
            ));
        }
        let class = self.classes.entry(name.to_string()).or_default();
        if parent.is_some() {
            class.parent = parent.map(str::to_string);
        }
        for child in &el.children {
            if child.tag == "default" {
                let Some(sub) = child.attr("class") else {
                    return Err(parse_error(
                        &child.file,
                        child.line,
                        "a nested <default> needs a class attribute",
                    ));
                };
                let sub = sub.to_string();
                self.define(child, &sub, Some(name), depth + 1)?;
            } else if let Some(kind) = Kind::of(&child.tag) {
                let class = self.classes.get_mut(name).expect("defined above");
                let entry = class.attrs.entry(kind).or_default();
                for (k, v) in &child.attrs {
                    entry.retain(|(n, _)| n != k);
                    entry.push((k.clone(), v.clone()));
                }
            }
        }
        Ok(())
    }

    /// `true` when class `name` exists.
    pub fn has(&self, name: &str) -> bool {
        self.classes.contains_key(name)
    }

    /// Attribute `attr` of an element of kind `kind` in class `class` (or an ancestor).
    pub fn get<'a>(&'a self, kind: Kind, class: &str, attr: &str) -> Option<&'a str> {
        let mut c = Some(class);
        let mut hops = 0;
        while let Some(name) = c {
            let cl = self.classes.get(name)?;
            if let Some(v) = cl
                .attrs
                .get(&kind)
                .and_then(|a| a.iter().find(|(n, _)| n == attr))
            {
                return Some(v.1.as_str());
            }
            c = cl.parent.as_deref();
            hops += 1;
            if hops > 65 {
                return None;
            }
        }
        None
    }
}

/// An element seen through its class: its own attributes first, then its class's.
pub(crate) struct View<'a> {
    pub el: &'a Element,
    kind: Kind,
    class: &'a str,
    /// `None` for an element that takes no defaults (`<freejoint>`).
    defaults: Option<&'a Defaults>,
}

impl<'a> View<'a> {
    /// `el` of kind `kind`, `childclass` being the class its enclosing bodies give.
    pub fn new(
        el: &'a Element,
        kind: Kind,
        childclass: &'a str,
        defaults: &'a Defaults,
    ) -> Result<View<'a>> {
        let class = el.attr("class").unwrap_or(childclass);
        if !defaults.has(class) {
            return Err(parse_error(
                &el.file,
                el.line,
                format!("{}: unknown default class '{class}'", el.describe()),
            ));
        }
        Ok(View {
            el,
            kind,
            class,
            defaults: Some(defaults),
        })
    }

    /// `el` with its own attributes only (`<freejoint>` takes no defaults).
    pub fn plain(el: &'a Element, kind: Kind) -> View<'a> {
        View {
            el,
            kind,
            class: MAIN,
            defaults: None,
        }
    }

    /// Attribute `attr`, on the element or from its class.
    pub fn get(&self, attr: &str) -> Option<&'a str> {
        self.el
            .attr(attr)
            .or_else(|| self.defaults?.get(self.kind, self.class, attr))
    }
}
