//! Keyframes: MuJoCo's `qpos` of each `<key>` (and `qpos0`, its reference
//! configuration) in this library's layout, as named configurations.

use super::attrs::{self, bad};
use super::tree::Element;
use crate::error::Result;
use crate::model::{JointKind, JointValues};

/// A moving joint in MuJoCo's order and what its `qpos` entries become.
#[derive(Debug, Clone)]
pub(crate) struct Coordinate {
    pub joint: String,
    pub kind: JointKind,
    /// MuJoCo's reference configuration of the joint, in this library's layout.
    pub qpos0: Vec<f64>,
}

impl Coordinate {
    pub fn nq_mujoco(&self) -> usize {
        self.kind.nq()
    }

    /// MuJoCo's `qpos` entries of the joint in this library's layout.
    pub fn convert(&self, qpos: &[f64]) -> Vec<f64> {
        match self.kind {
            JointKind::Spherical => vec![qpos[1], qpos[2], qpos[3], qpos[0]],
            JointKind::Floating => vec![
                qpos[0], qpos[1], qpos[2], qpos[4], qpos[5], qpos[6], qpos[3],
            ],
            _ => qpos.to_vec(),
        }
    }
}

/// `qpos0` and the keyframes among `root`'s children, joint by joint in this library's
/// layout; `coordinates` are the moving joints in MuJoCo's order.
pub(crate) fn named_configurations(
    root: &Element,
    coordinates: &[Coordinate],
) -> Result<Vec<(String, JointValues)>> {
    let qpos0: Vec<(String, Vec<f64>)> = coordinates
        .iter()
        .map(|c| (c.joint.clone(), c.qpos0.clone()))
        .collect();
    let mut keys: Vec<(String, JointValues)> = vec![("qpos0".into(), qpos0.clone())];
    let nq_mj: usize = coordinates.iter().map(Coordinate::nq_mujoco).sum();
    for section in root.children_named("keyframe") {
        for (i, k) in section.children_named("key").enumerate() {
            let name = k
                .attr("name")
                .map(str::to_string)
                .unwrap_or_else(|| format!("key{i}"));
            let values = match k.attr("qpos") {
                None => qpos0.clone(),
                Some(t) => {
                    let q = attrs::numbers_any(k, "qpos", t)?;
                    if q.len() != nq_mj {
                        return Err(bad(
                            k,
                            "qpos",
                            format!("holds {} numbers, the model has nq = {nq_mj}", q.len()),
                        ));
                    }
                    let mut at = 0;
                    coordinates
                        .iter()
                        .map(|c| {
                            let n = c.nq_mujoco();
                            let v = c.convert(&q[at..at + n]);
                            at += n;
                            (c.joint.clone(), v)
                        })
                        .collect()
                }
            };
            if name == "qpos0" {
                // The file's own `qpos0` takes the place of MuJoCo's reference one.
                keys.retain(|(n, _)| *n != name);
            } else if keys.iter().any(|(n, _)| *n == name) {
                return Err(bad(k, "name", format!("'{name}' is given to a second key")));
            }
            keys.push((name, values));
        }
    }
    Ok(keys)
}
