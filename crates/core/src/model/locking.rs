//! Locking joints by pattern: [`ModelBuilder::lock_joints_matching`] and
//! [`ModelBuilder::keep_only`] turned, at build time, into the exact list of
//! [`ModelBuilder::lock_joint`] that the compiler checks (names existing and moving,
//! values within the limits, one value per joint).

use super::builder::ModelBuilder;
use super::glob::matches;
use super::joint::{JointKind, JointSpec, JointSpecKind};
use crate::error::{invalid, Error, Result};

/// `b` with its lock patterns and kept-joint patterns expanded into exact locks.
///
/// * Each `(pattern, value)` of `lock_patterns` locks every moving joint whose name it
///   matches at `value`; a pattern matching none is [`Error::NoMatch`]. A joint matched
///   by several patterns (or named exactly too) at one value is locked once; at
///   different values the compiler's "locked more than once" error names it.
/// * With a keep list, every moving one-axis joint (revolute, continuous, prismatic)
///   that no keep pattern matches and no lock gives a value to is locked at its neutral
///   value, 0 — or at the limit nearest to 0 when 0 is outside the joint's position
///   limits. Floating, planar and spherical joints are never locked by it (they cannot be
///   held at one scalar); a keep pattern may match them (they move anyway). A keep
///   pattern matching no moving joint is [`Error::NoMatch`]; a joint both kept and
///   locked is an error naming it.
/// * An armature set on a joint locked here is dropped (a locked rotor does not move).
pub(super) fn resolve_locks(mut b: ModelBuilder) -> Result<ModelBuilder> {
    if b.lock_patterns.is_empty() && b.keep.is_none() {
        return Ok(b);
    }
    let moving: Vec<(&JointSpec, JointKind)> = b
        .joints
        .iter()
        .filter_map(|j| match j.kind {
            JointSpecKind::Moving(k) => Some((j, k)),
            JointSpecKind::Fixed => None,
        })
        .collect();
    let mut added: Vec<(String, f64)> = Vec::new();
    // The value already given to `name` (exactly or by an earlier pattern).
    let given = |added: &[(String, f64)], name: &str| {
        b.locked
            .iter()
            .chain(added)
            .find(|(n, _)| n == name)
            .map(|x| x.1)
    };
    for (pattern, value) in &b.lock_patterns {
        let mut hit = false;
        for (j, _) in moving.iter().filter(|(j, _)| matches(pattern, &j.name)) {
            hit = true;
            if given(&added, &j.name) != Some(*value) {
                added.push((j.name.clone(), *value));
            }
        }
        if !hit {
            return Err(Error::NoMatch {
                option: "locked joints",
                pattern: pattern.clone(),
            });
        }
    }
    if let Some(keep) = &b.keep {
        let mut kept = vec![false; moving.len()];
        for pattern in keep {
            let mut hit = false;
            for (i, (j, _)) in moving.iter().enumerate() {
                if matches(pattern, &j.name) {
                    kept[i] = true;
                    hit = true;
                }
            }
            if !hit {
                return Err(Error::NoMatch {
                    option: "kept joints",
                    pattern: pattern.clone(),
                });
            }
        }
        for (i, (j, kind)) in moving.iter().enumerate() {
            let locked = given(&added, &j.name).is_some();
            if kept[i] && locked {
                return Err(invalid(
                    "joint",
                    &j.name,
                    "is both kept and locked; keep it or give it a locked value, not both",
                ));
            }
            if kept[i] || locked || kind.nv() > 1 {
                continue;
            }
            let l = &j.limits;
            let neutral = if *kind == JointKind::Continuous {
                0.0
            } else {
                // The limit nearest to 0 when 0 is outside them (no NaN: a NaN limit is
                // the compiler's error).
                0.0_f64.max(l.lower).min(l.upper)
            };
            added.push((j.name.clone(), if neutral.is_nan() { 0.0 } else { neutral }));
        }
    }
    b.armature
        .retain(|(n, _)| !added.iter().any(|(a, _)| a == n));
    b.locked.extend(added);
    b.lock_patterns.clear();
    b.keep = None;
    Ok(b)
}
