//! Contacts of a standing robot with its environment: where they are, how their forces
//! enter the dynamics and which forces friction allows.
//!
//! * A **point contact** ([`Contact::point`]) holds a point of a frame still: three
//!   constraint rows (`J_p q̈ + J̇_p q̇ = 0`, the point's linear acceleration) and a force
//!   `f ∈ R³` in world axes, generalized force `J_pᵀ f`.
//! * A **surface contact** ([`Contact::surface`]) holds a frame still (six rows, the
//!   frame's linear and angular acceleration): a rectangle `|x| ≤ a`, `|y| ≤ b` in the
//!   frame's `x–y` plane, centred on the contact point, its normal the frame's `z` axis
//!   (a foot's sole). Its force is four forces `f₁ … f₄ ∈ R³` at the rectangle's corners
//!   (as TSID's `Contact6d`): the wrench at the centre is `W = [Σ fᵢ; Σ rᵢ × fᵢ]`, and
//!   forces inside their friction pyramids at the corners give exactly the wrenches whose
//!   centre of pressure lies in the rectangle, with a yaw torque bounded by friction (an
//!   inner approximation of the rectangle's wrench cone).
//!
//! **Friction**: Coulomb's cone `‖f_t‖ ≤ μ f_n` replaced by the pyramid of
//! [`FRICTION_FACES`] = 4 faces inscribed in it, `|f_{t1}|, |f_{t2}| ≤ (μ/√2) f_n`
//! (tangents `t₁`, `t₂` orthogonal to the normal): every force the controller asks is
//! inside the true cone. The normal force is unilateral, `f_n ≥ f_min` (default 0;
//! per corner `f_min / 4` on a surface), and at most `f_max` (default unbounded).

use nalgebra::Vector3;

use crate::algorithms::jacobian::OpPoint;
use crate::error::{Error, Result};
use crate::model::Model;

/// The number of faces of the friction pyramid that replaces each Coulomb cone.
pub const FRICTION_FACES: usize = 4;

/// The shape of a contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactShape {
    /// A point: one force in world axes, its normal fixed in the world.
    Point {
        /// The surface's unit normal in world axes (the ground: `+z`).
        normal: Vector3<f64>,
    },
    /// A rectangle in the frame's `x–y` plane, normal the frame's `z` axis.
    Surface {
        /// Half its extent along the frame's `x` axis (m).
        half_length: f64,
        /// Half its extent along the frame's `y` axis (m).
        half_width: f64,
    },
}

/// One contact: a name, a point on a frame, a shape and its friction.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// The contact's name (unique within a controller).
    pub name: String,
    /// The contact point: a frame and an offset in it (the rectangle's centre).
    pub point: OpPoint,
    /// Point or surface.
    pub shape: ContactShape,
    /// The friction coefficient `μ` (> 0).
    pub friction: f64,
    /// The least normal force `f_min ≥ 0` (N; a surface's total).
    pub min_normal_force: f64,
    /// The largest normal force (N; a surface's total; `+inf`: none).
    pub max_normal_force: f64,
}

impl Contact {
    /// A point contact on frame `frame` at `offset` (in the frame), against a surface of
    /// world normal `+z`, with friction `μ`.
    pub fn point(
        model: &Model,
        name: &str,
        frame: &str,
        offset: [f64; 3],
        friction: f64,
    ) -> Result<Self> {
        let c = Self {
            name: name.to_string(),
            point: model.op_point(frame, offset)?,
            shape: ContactShape::Point {
                normal: Vector3::z(),
            },
            friction,
            min_normal_force: 0.0,
            max_normal_force: f64::INFINITY,
        };
        c.check()?;
        Ok(c)
    }

    /// A surface contact: the rectangle `2 half_length × 2 half_width` in frame `frame`'s
    /// `x–y` plane centred at `offset`, with friction `μ`.
    pub fn surface(
        model: &Model,
        name: &str,
        frame: &str,
        offset: [f64; 3],
        half_length: f64,
        half_width: f64,
        friction: f64,
    ) -> Result<Self> {
        let c = Self {
            name: name.to_string(),
            point: model.op_point(frame, offset)?,
            shape: ContactShape::Surface {
                half_length,
                half_width,
            },
            friction,
            min_normal_force: 0.0,
            max_normal_force: f64::INFINITY,
        };
        c.check()?;
        Ok(c)
    }

    /// The point contact's surface normal (world axes; normalized).
    pub fn with_normal(mut self, normal: [f64; 3]) -> Result<Self> {
        let n = Vector3::from(normal);
        let norm = n.norm();
        if !(norm.is_finite() && norm > 1e-9) {
            return Err(self.invalid("normal", "must be a finite, nonzero vector"));
        }
        match &mut self.shape {
            ContactShape::Point { normal } => *normal = n / norm,
            ContactShape::Surface { .. } => {
                return Err(
                    self.invalid("normal", "a surface contact's normal is its frame's z axis")
                )
            }
        }
        Ok(self)
    }

    /// The bounds on the normal force (a surface's total), `0 ≤ min ≤ max`.
    pub fn with_normal_force_bounds(mut self, min: f64, max: f64) -> Result<Self> {
        self.min_normal_force = min;
        self.max_normal_force = max;
        self.check()?;
        Ok(self)
    }

    fn invalid(&self, what: &str, reason: &str) -> Error {
        Error::InvalidState {
            what: format!("contact '{}': {what} {reason}", self.name),
        }
    }

    /// `Ok` when the friction, the bounds and the rectangle are valid.
    pub fn check(&self) -> Result<()> {
        if self.name.is_empty() {
            return Err(Error::InvalidState {
                what: "a contact needs a name".into(),
            });
        }
        let mu = self.friction;
        if !(mu.is_finite() && mu > 0.0 && mu <= 1e3) {
            return Err(self.invalid("friction", &format!("is {mu}: it must be in (0, 1000]")));
        }
        let (lo, hi) = (self.min_normal_force, self.max_normal_force);
        if !(lo.is_finite()
            && lo >= 0.0
            && lo <= crate::error::MAX_INPUT
            && hi >= lo
            && !hi.is_nan())
        {
            return Err(self.invalid(
                "normal force bounds",
                &format!("are [{lo}, {hi}]: they must satisfy 0 ≤ min ≤ max, min finite"),
            ));
        }
        if let ContactShape::Surface {
            half_length,
            half_width,
        } = self.shape
        {
            for (n, x) in [("half_length", half_length), ("half_width", half_width)] {
                if !(x.is_finite() && x > 0.0 && x <= 1e3) {
                    return Err(self.invalid(n, &format!("is {x}: it must be in (0, 1000] m")));
                }
            }
        }
        Ok(())
    }

    /// The number of constraint rows: 3 (point) or 6 (surface).
    pub fn rows(&self) -> usize {
        match self.shape {
            ContactShape::Point { .. } => 3,
            ContactShape::Surface { .. } => 6,
        }
    }

    /// The number of force variables: 3 (point) or 12 (surface: 4 corners).
    pub fn force_variables(&self) -> usize {
        match self.shape {
            ContactShape::Point { .. } => 3,
            ContactShape::Surface { .. } => 12,
        }
    }

    /// The corners of a surface contact in its frame, relative to its centre (empty for a
    /// point).
    pub fn corners(&self) -> Vec<Vector3<f64>> {
        match self.shape {
            ContactShape::Point { .. } => Vec::new(),
            ContactShape::Surface {
                half_length: a,
                half_width: b,
            } => corners(a, b).to_vec(),
        }
    }
}

/// The rectangle's corners `(±a, ±b, 0)`, counter-clockwise from `(a, b)`.
pub(crate) fn corners(a: f64, b: f64) -> [Vector3<f64>; 4] {
    [
        Vector3::new(a, b, 0.0),
        Vector3::new(-a, b, 0.0),
        Vector3::new(-a, -b, 0.0),
        Vector3::new(a, -b, 0.0),
    ]
}

/// Two unit tangents completing the unit normal `n` to a right-handed basis.
pub(crate) fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = (helper - n * n.dot(&helper)).normalize();
    (t1, n.cross(&t1))
}
