//! A subtree of the model as a robot of its own: the mini-manipulator alone, its base
//! held fixed (paper §3: `A₂₂ = A_m(q_m)`, Eq. 3).

use nalgebra::{Matrix3, Vector3};

use super::topology::{Axis, ModelParts, NO_PARENT};
use super::{Frame, Model};
use crate::error::{Error, Result};

impl Model {
    /// The configuration coordinates of joint `k`'s subtree, contiguous in `q` (the
    /// subtree is `k..=subtree_end(k)` in pre-order): `q[model.subtree_q_range(k)]` is
    /// the configuration of [`Model::subtree_model`]`(k)`.
    ///
    /// # Panics
    /// If `k ≥ nv`.
    pub fn subtree_q_range(&self, k: usize) -> std::ops::Range<usize> {
        let e = self.subtree_end[k];
        let last = self.velocity_joint(e);
        self.bodies[k].q_index..last.idx_q + last.nq
    }

    /// `Ok` when velocity coordinate `k` is the first of its joint's: where a subtree
    /// (and a macro/mini split) may start.
    pub(crate) fn check_split(&self, k: usize) -> Result<()> {
        if k >= self.dof() {
            return Err(Error::UnknownName {
                kind: "joint",
                name: format!("#{k}"),
            });
        }
        let j = self.velocity_joint(k);
        if j.idx_v != k {
            return Err(Error::Assumption {
                name: self.axes[k].name.clone(),
                reason: format!(
                    "is an axis of the {} joint '{}', not the start of a subtree: split at '{}' itself (its first axis) or at a joint below it",
                    j.kind.as_str(),
                    j.name,
                    j.name
                ),
            });
        }
        Ok(())
    }

    /// The subtree rooted at joint `k` as a robot of its own, its base held fixed: the
    /// parent link of joint `k` becomes the fixed base and its frame the world frame
    /// (for the macro/mini analysis, the mini-manipulator alone, paper §3). Joints
    /// `k..=subtree_end(k)` become joints `0..`, in the same order; frames carried by
    /// those bodies keep their names, and the base link is frame 0. Gravity keeps its
    /// world vector.
    pub fn subtree_model(&self, k: usize) -> Result<Model> {
        self.check_split(k)?;
        let end = self.subtree_end[k];
        let base_link = self.velocity_joint(k).parent_link.clone();
        let base_frame = &self.frames[self.frame_index[&base_link]];
        // Placement of the old parent body frame in the base link frame: the inverse of
        // the base link's placement in its body.
        let (inv_rot, inv_pos) = (
            base_frame.rot.transpose(),
            -(base_frame.rot.transpose() * base_frame.pos),
        );
        let mut bodies = Vec::with_capacity(end + 1 - k);
        for i in k..=end {
            let mut b = self.bodies[i].clone();
            if i == k {
                b.parent = NO_PARENT;
                b.set_tree_placement(inv_rot * b.tree_rot, inv_pos + inv_rot * b.tree_pos);
            } else {
                b.parent -= k;
            }
            bodies.push(b);
        }
        let mut frames = vec![Frame {
            name: base_link.clone(),
            body: None,
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }];
        for f in &self.frames {
            if let Some(b) = f.body {
                if (k..=end).contains(&b) {
                    let mut f = f.clone();
                    f.body = Some(b - k);
                    frames.push(f);
                }
            }
        }
        let (j0, j1) = (self.axes[k].joint, self.axes[end].joint);
        Ok(Model::assemble(ModelParts {
            name: format!("{}[{}..]", self.name, self.velocity_joint(k).name),
            joints: self.joints[j0..=j1].to_vec(),
            axes: self.axes[k..=end]
                .iter()
                .map(|a| Axis {
                    name: a.name.clone(),
                    joint: a.joint - j0,
                })
                .collect(),
            bodies,
            frames,
            gravity: self.gravity,
            warnings: Vec::new(),
            base_mass: 0.0,
            root_link: base_link,
        }))
    }
}
