//! The cache of task workspaces that `opspace.Model`'s operational-space methods share:
//! a task's `OpSpace` is made on first use and kept, so repeated calls at the same frame
//! allocate nothing on the Rust side.

use std::collections::HashMap;

use opspace::control::{OpSpace, Regularization, StackedOpSpace, Task};
use opspace::{Model, OpPoint};
use pyo3::prelude::*;

use crate::errors::map_err;

/// The key of a cached task: frame, position-only, the offset's bits.
type TaskKey = (usize, bool, [u64; 3]);

/// Task workspaces by [`TaskKey`], at most [`TaskCache::CAPACITY`] of them.
#[derive(Default)]
pub struct TaskCache {
    tasks: HashMap<TaskKey, OpSpace>,
    stacked: HashMap<Vec<TaskKey>, StackedOpSpace>,
}

fn key(p: &OpPoint, position_only: bool) -> TaskKey {
    (
        p.frame,
        position_only,
        [
            p.offset.x.to_bits(),
            p.offset.y.to_bits(),
            p.offset.z.to_bits(),
        ],
    )
}

impl TaskCache {
    /// Beyond this many tasks, new ones are made per call and not kept.
    const CAPACITY: usize = 64;

    /// The workspace of the task at `p` (position or pose), made on first use, set to
    /// form `Λ` with `reg`.
    pub fn get(
        &mut self,
        model: &Model,
        p: OpPoint,
        position_only: bool,
        reg: Regularization,
    ) -> PyResult<&mut OpSpace> {
        let key = key(&p, position_only);
        if !self.tasks.contains_key(&key) && self.tasks.len() >= Self::CAPACITY {
            self.tasks.clear();
        }
        let os = match self.tasks.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(OpSpace::new(model, task(p, position_only)).map_err(map_err)?)
            }
        };
        os.set_regularization(reg).map_err(map_err)?;
        Ok(os)
    }

    /// The workspace of the stack of tasks at `points`, made on first use.
    pub fn get_stacked(
        &mut self,
        model: &Model,
        points: &[OpPoint],
        position_only: bool,
        reg: Regularization,
    ) -> PyResult<&mut StackedOpSpace> {
        let k: Vec<TaskKey> = points.iter().map(|p| key(p, position_only)).collect();
        if !self.stacked.contains_key(&k) && self.stacked.len() >= Self::CAPACITY {
            self.stacked.clear();
        }
        let os = match self.stacked.entry(k) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                let tasks: Vec<Task> = points.iter().map(|p| task(*p, position_only)).collect();
                e.insert(StackedOpSpace::new(model, &tasks).map_err(map_err)?)
            }
        };
        os.set_regularization(reg).map_err(map_err)?;
        Ok(os)
    }
}

/// `Task::position` or `Task::pose` at `p`.
pub fn task(p: OpPoint, position_only: bool) -> Task {
    if position_only {
        Task::position(p)
    } else {
        Task::pose(p)
    }
}
