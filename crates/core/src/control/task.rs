//! The operational task: which rows of the basic Jacobian `J_O` are controlled.

use crate::algorithms::jacobian::OpPoint;
use crate::error::{Error, Result};
use crate::model::Model;

/// A task of dimension `m ≤ 6` at an operational point: a selection of the rows of
/// `J_O = [J_v; J_ω]` (rows 0–2 linear velocity, 3–5 angular velocity, world axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    point: OpPoint,
    rows: [usize; 6],
    m: usize,
}

impl Task {
    /// Full pose: position and orientation, `m = 6`.
    pub fn pose(point: OpPoint) -> Self {
        Self {
            point,
            rows: [0, 1, 2, 3, 4, 5],
            m: 6,
        }
    }

    /// Position only, `m = 3`.
    pub fn position(point: OpPoint) -> Self {
        Self {
            point,
            rows: [0, 1, 2, 0, 0, 0],
            m: 3,
        }
    }

    /// Any selection of distinct rows of `J_O`, in increasing order (`0..6`).
    pub fn rows(point: OpPoint, rows: &[usize]) -> Result<Self> {
        if rows.is_empty()
            || rows.len() > 6
            || rows.windows(2).any(|w| w[0] >= w[1])
            || rows.iter().any(|&r| r > 5)
        {
            return Err(Error::Dimension {
                argument: "rows",
                expected: "1 to 6 increasing indices in 0..6".into(),
                actual: format!("{rows:?}"),
            });
        }
        let mut r = [0usize; 6];
        r[..rows.len()].copy_from_slice(rows);
        Ok(Self {
            point,
            rows: r,
            m: rows.len(),
        })
    }

    /// The task dimension `m`.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// The selected rows of `J_O`.
    pub fn selected_rows(&self) -> &[usize] {
        &self.rows[..self.m]
    }

    /// The operational point.
    pub fn point(&self) -> &OpPoint {
        &self.point
    }

    /// `true` when the task holds all three linear rows, first (as in `pose`/`position`).
    pub fn has_position(&self) -> bool {
        self.m >= 3 && self.rows[..3] == [0, 1, 2]
    }

    /// `true` when the task holds all three angular rows, last.
    pub fn has_orientation(&self) -> bool {
        self.m >= 3 && self.rows[self.m - 3..self.m] == [3, 4, 5]
    }

    pub(crate) fn validate(&self, model: &Model) -> Result<()> {
        // A known frame and a finite offset within ±1e9 m, as every Jacobian call checks.
        crate::algorithms::jacobian::check_point(model, &self.point)
    }
}
