//! Effort limits from `<actuator>`: an actuator on a joint bounds the joint's torque by
//! `|gear| · F`, `F` its force bound — `forcerange` when force-limited, and for a motor
//! (force = control) also `ctrlrange` when control-limited. The joint's limit is the sum
//! over its actuators (unbounded if any is), capped by the joint's own
//! `actuatorfrcrange`. Actuators on tendons, sites or bodies bound no single joint and
//! are named in a warning.

use std::collections::HashMap;

use super::attrs::{self};
use super::defaults::{Defaults, Kind, View, ACTUATORS, MAIN};
use super::tree::{parse_error, Element};
use crate::error::Result;
use crate::model::ModelBuilder;

/// Applies the actuators of every `<actuator>` section among `root`'s children to the
/// joints' effort limits.
pub(crate) fn apply(
    root: &Element,
    defaults: &Defaults,
    autolimits: bool,
    b: &mut ModelBuilder,
) -> Result<()> {
    // Joint → the sum of its actuators' bounds.
    let mut bound: HashMap<String, f64> = HashMap::new();
    let mut other = Vec::new();
    for section in root.children_named("actuator") {
        for a in &section.children {
            if !ACTUATORS.contains(&a.tag.as_str()) {
                continue;
            }
            let v = View::new(a, Kind::Actuator, MAIN, defaults)?;
            let joint = v.get("joint").or_else(|| v.get("jointinparent"));
            let Some(joint) = joint else {
                other.push(a.describe());
                continue;
            };
            if !b.joints.iter().any(|j| j.name == joint) {
                return Err(parse_error(
                    &a.file,
                    a.line,
                    format!(
                        "{}: names joint '{joint}', which does not exist",
                        a.describe()
                    ),
                ));
            }
            let gear = match v.get("gear") {
                Some(t) => attrs::numbers(a, "gear", t)?
                    .first()
                    .copied()
                    .unwrap_or(1.0),
                None => 1.0,
            };
            let range = |limited: &str, range: &str| -> Result<Option<f64>> {
                let l = match v.get(limited) {
                    Some(t) => attrs::tristate(a, limited, t)?,
                    None => None,
                };
                let r = v.get(range);
                if l.unwrap_or(autolimits && r.is_some()) {
                    let Some(r) = r else {
                        return Err(attrs::bad(
                            a,
                            limited,
                            format!("is true but no {range} is given"),
                        ));
                    };
                    let [lo, hi] = attrs::fixed::<2>(a, range, r)?;
                    Ok(Some(lo.abs().max(hi.abs())))
                } else {
                    Ok(None)
                }
            };
            let force = range("forcelimited", "forcerange")?;
            let motor = a.tag == "motor"
                || (a.tag == "general"
                    && v.get("biastype").is_none_or(|t| t.trim() == "none")
                    && v.get("gaintype").is_none_or(|t| t.trim() == "fixed"));
            let ctrl = if motor {
                let gain = match v.get("gainprm") {
                    Some(t) if a.tag == "general" => attrs::numbers(a, "gainprm", t)?
                        .first()
                        .copied()
                        .unwrap_or(1.0),
                    _ => 1.0,
                };
                range("ctrllimited", "ctrlrange")?.map(|c| c * gain.abs())
            } else {
                None
            };
            let f = match (force, ctrl) {
                (Some(f), Some(c)) => f.min(c),
                (Some(f), None) | (None, Some(f)) => f,
                (None, None) => f64::INFINITY,
            };
            *bound.entry(joint.to_string()).or_insert(0.0) += gear.abs() * f;
        }
    }
    for j in b.joints.iter_mut() {
        if let Some(&f) = bound.get(&j.name) {
            j.limits.effort = if j.limits.effort.is_finite() {
                j.limits.effort.min(f)
            } else {
                f
            };
        }
    }
    if !other.is_empty() {
        b.warn(format!(
            "{} actuator{} not on a joint (on a tendon, site or body) bound no joint's effort: {}",
            other.len(),
            if other.len() == 1 { "" } else { "s" },
            other.join(", ")
        ));
    }
    Ok(())
}
