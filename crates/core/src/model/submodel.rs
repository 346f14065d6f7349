//! A subtree of the model as a robot of its own: the mini-manipulator alone, its base
//! held fixed (paper §3: `A₂₂ = A_m(q_m)`, Eq. 3).

use nalgebra::{Matrix3, Vector3};

use super::topology::{ModelParts, NO_PARENT};
use super::{Frame, Model};
use crate::error::{Error, Result};

impl Model {
    /// The configuration coordinates of joint `k`'s subtree, contiguous in `q` (the
    /// subtree is `k..=subtree_end(k)` in pre-order): `q[model.subtree_q_range(k)]` is
    /// the configuration of [`Model::subtree_model`]`(k)`.
    pub fn subtree_q_range(&self, k: usize) -> std::ops::Range<usize> {
        let e = self.subtree_end[k];
        let last = &self.joints[e];
        // A multi-axis joint's coordinates start at its first axis' index.
        let nq = if last.kind.nv() > 1 {
            last.kind.nq()
        } else {
            1
        };
        self.bodies[k].q_index..self.bodies[e].q_index + nq
    }

    /// The subtree rooted at joint `k` as a robot of its own, its base held fixed: the
    /// parent link of joint `k` becomes the fixed base and its frame the world frame
    /// (for the macro/mini analysis, the mini-manipulator alone, paper §3). Joints
    /// `k..=subtree_end(k)` become joints `0..`, in the same order; frames carried by
    /// those bodies keep their names, and the base link is frame 0. Gravity keeps its
    /// world vector.
    pub fn subtree_model(&self, k: usize) -> Result<Model> {
        if k >= self.dof() {
            return Err(Error::UnknownName {
                kind: "joint",
                name: format!("#{k}"),
            });
        }
        let end = self.subtree_end[k];
        let base_link = self.joints[k].parent_link.clone();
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
        Ok(Model::assemble(ModelParts {
            name: format!("{}[{}..]", self.name, self.joints[k].name),
            joints: self.joints[k..=end].to_vec(),
            bodies,
            frames,
            gravity: self.gravity,
            warnings: Vec::new(),
            base_mass: 0.0,
            root_link: base_link,
        }))
    }
}
