//! Contacts of a standing robot with its environment: where they are, how their forces
//! enter the dynamics and which forces friction allows.
//!
//! * A **point contact** ([`Contact::point`]) holds a point of a frame still: three
//!   constraint rows (`J_p q̈ + J̇_p q̇ = 0`, the point's linear acceleration) and a force
//!   `f ∈ R³` in world axes, generalized force `J_pᵀ f`.
//! * A **surface contact** ([`Contact::surface`]) holds a frame still (six rows, the
//!   frame's linear and angular acceleration): a rectangle `|x| ≤ a`, `|y| ≤ b` in the
//!   frame's `x–y` plane, centred on the contact point, its normal the frame's `z` axis
//!   (a foot's sole). Its force is a wrench `W = [f; τ] ∈ R⁶` at the centre (world
//!   axes), generalized force `J_cᵀ W`, kept in the rectangle's contact wrench cone: the
//!   wrenches four forces in their friction pyramids at the corners can make (sixteen
//!   rows, [`wrench_cone`]) — the centre of pressure inside the rectangle, the yaw
//!   torque bounded by friction — and `f_n ≥ f_min`.
//!
//! **Friction**: Coulomb's cone `‖f_t‖ ≤ μ f_n` replaced by the pyramid of
//! [`FRICTION_FACES`] = 4 faces inscribed in it, `|f_{t1}|, |f_{t2}| ≤ (μ/√2) f_n`
//! (tangents `t₁`, `t₂` orthogonal to the normal): every force the controller asks is
//! inside the true cone (a surface's wrench cone is built on the same pyramids at its
//! corners). The normal force is unilateral, `f_n ≥ f_min` (default 0), and at most
//! `f_max` (default unbounded).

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
            return Err(self.invalid(
                "friction",
                &format!("is {}: it must be in (0, 1000]", crate::error::short(mu)),
            ));
        }
        let (lo, hi) = (self.min_normal_force, self.max_normal_force);
        if !((0.0..=crate::error::MAX_INPUT).contains(&lo) && hi >= lo && !hi.is_nan()) {
            return Err(self.invalid(
                "normal force bounds",
                &format!(
                    "are [{}, {}]: they must satisfy 0 ≤ min ≤ max, min finite",
                    crate::error::short(lo),
                    crate::error::short(hi)
                ),
            ));
        }
        if let ContactShape::Surface {
            half_length,
            half_width,
        } = self.shape
        {
            for (n, x) in [("half_length", half_length), ("half_width", half_width)] {
                if !(x.is_finite() && x > 0.0 && x <= 1e3) {
                    return Err(self.invalid(
                        n,
                        &format!("is {}: it must be in (0, 1000] m", crate::error::short(x)),
                    ));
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

    /// The number of force variables: 3 (point: a force) or 6 (surface: a wrench).
    pub fn force_variables(&self) -> usize {
        match self.shape {
            ContactShape::Point { .. } => 3,
            ContactShape::Surface { .. } => 6,
        }
    }
}

/// The contact wrench cone of a rectangle `|x| ≤ a`, `|y| ≤ b` with friction pyramids
/// of coefficient `μ` (`|f_t1|, |f_t2| ≤ μ f_n`) at its corners: the wrenches
/// `w = [f; τ]` at its centre, in its frame, that four such corner forces can make —
/// exactly `Cᵢ·w ≥ 0` for the sixteen rows returned (Caron, Pham and Nakamura, *Stability
/// of surface contacts for humanoid robots: closed-form formulae of the contact wrench
/// cone for rectangular support areas*, ICRA 2015):
///
/// * `|f_x| ≤ μ f_z`, `|f_y| ≤ μ f_z` (sliding);
/// * `|τ_x| ≤ b f_z`, `|τ_y| ≤ a f_z` (the centre of pressure in the rectangle);
/// * `τ_min ≤ τ_z ≤ τ_max` (yaw friction), with
///   `τ_min = −μ(a + b) f_z + |b f_x − μ τ_x| + |a f_y − μ τ_y|` and
///   `τ_max = μ(a + b) f_z − |b f_x + μ τ_x| − |a f_y + μ τ_y|`, four rows each.
pub fn wrench_cone(a: f64, b: f64, mu: f64) -> [[f64; 6]; 16] {
    let mut rows = [[0.0; 6]; 16];
    rows[0] = [-1.0, 0.0, mu, 0.0, 0.0, 0.0];
    rows[1] = [1.0, 0.0, mu, 0.0, 0.0, 0.0];
    rows[2] = [0.0, -1.0, mu, 0.0, 0.0, 0.0];
    rows[3] = [0.0, 1.0, mu, 0.0, 0.0, 0.0];
    rows[4] = [0.0, 0.0, b, -1.0, 0.0, 0.0];
    rows[5] = [0.0, 0.0, b, 1.0, 0.0, 0.0];
    rows[6] = [0.0, 0.0, a, 0.0, -1.0, 0.0];
    rows[7] = [0.0, 0.0, a, 0.0, 1.0, 0.0];
    let mut i = 8;
    for s1 in [1.0, -1.0] {
        for s2 in [1.0, -1.0] {
            // τ_z − τ_min ≥ 0 and τ_max − τ_z ≥ 0 for one choice of the absolute values' signs.
            rows[i] = [-s1 * b, -s2 * a, mu * (a + b), s1 * mu, s2 * mu, 1.0];
            rows[i + 1] = [-s1 * b, -s2 * a, mu * (a + b), -s1 * mu, -s2 * mu, -1.0];
            i += 2;
        }
    }
    rows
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::qp::{Constraints, QpSolver};
    use crate::testing::XorShift;
    use nalgebra::DMatrix;

    fn uniform(r: &mut XorShift, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * r.next_unit()
    }

    /// The rectangle's corners `(±a, ±b, 0)`, counter-clockwise from `(a, b)`.
    fn corners(a: f64, b: f64) -> [Vector3<f64>; 4] {
        [
            Vector3::new(a, b, 0.0),
            Vector3::new(-a, b, 0.0),
            Vector3::new(-a, -b, 0.0),
            Vector3::new(a, -b, 0.0),
        ]
    }

    /// The wrench of four corner forces (frame axes, at the centre).
    fn wrench(a: f64, b: f64, f: &[Vector3<f64>; 4]) -> [f64; 6] {
        let mut w = [0.0; 6];
        for (c, fc) in corners(a, b).iter().zip(f) {
            let t = c.cross(fc);
            for k in 0..3 {
                w[k] += fc[k];
                w[3 + k] += t[k];
            }
        }
        w
    }

    #[test]
    fn corner_forces_in_their_pyramids_make_wrenches_in_the_cone_and_touch_its_faces() {
        let mut r = XorShift(5);
        let (a, b, mu) = (0.1, 0.06, 0.6);
        let cone = wrench_cone(a, b, mu);
        let dot = |c: &[f64; 6], w: &[f64; 6]| c.iter().zip(w).map(|(x, y)| x * y).sum::<f64>();
        let mut touched = [false; 16];
        for trial in 0..4000 {
            let mut f = [Vector3::zeros(); 4];
            for fc in &mut f {
                let n = uniform(&mut r, 0.0, 10.0);
                *fc = Vector3::new(
                    uniform(&mut r, -mu, mu) * n,
                    uniform(&mut r, -mu, mu) * n,
                    n,
                );
                // Some draws on the pyramids' edges, some corners unloaded.
                if trial % 3 == 0 {
                    fc.x = mu * n * fc.x.signum();
                    fc.y = mu * n * fc.y.signum();
                }
                if trial % 5 == 0 && uniform(&mut r, 0.0, 1.0) < 0.5 {
                    *fc = Vector3::zeros();
                }
            }
            let w = wrench(a, b, &f);
            let scale = 1.0 + w.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for (i, c) in cone.iter().enumerate() {
                let s = dot(c, &w);
                assert!(s >= -1e-12 * scale, "trial {trial}: row {i} = {s}");
                touched[i] |= s <= 1e-9 * scale;
            }
        }
        // Every face is reached: the cone is no larger than the corner forces make.
        assert!(touched.iter().all(|t| *t), "{touched:?}");
    }

    #[test]
    fn every_wrench_in_the_cone_is_made_by_corner_forces_in_their_pyramids() {
        let mut r = XorShift(8);
        let (a, b, mu) = (0.1, 0.06, 0.6);
        let cone = wrench_cone(a, b, mu);
        let dot = |c: &[f64; 6], w: &[f64; 6]| c.iter().zip(w).map(|(x, y)| x * y).sum::<f64>();
        let mut solver = QpSolver::new(12, 20);
        let h = DMatrix::identity(12, 12);
        let (mut inside, mut outside) = (0, 0);
        for _ in 0..3000 {
            let fz = uniform(&mut r, 0.1, 10.0);
            let w = [
                uniform(&mut r, -mu, mu) * fz,
                uniform(&mut r, -mu, mu) * fz,
                fz,
                uniform(&mut r, -b, b) * fz,
                uniform(&mut r, -a, a) * fz,
                uniform(&mut r, -mu * (a + b), mu * (a + b)) * fz,
            ];
            let in_cone = cone.iter().all(|c| dot(c, &w) >= 0.0);
            // Corner forces making w: Σ f = f, Σ c × f = τ, each in its pyramid.
            let mut eq = Constraints::with_capacity(6, 12);
            let cs = corners(a, b);
            for k in 0..6 {
                eq.push_with(w[k], |o| {
                    for (ci, c) in cs.iter().enumerate() {
                        for comp in 0..3 {
                            let mut e = Vector3::zeros();
                            e[comp] = 1.0;
                            o[3 * ci + comp] = if k < 3 { e[k] } else { c.cross(&e)[k - 3] };
                        }
                    }
                });
            }
            let mut ineq = Constraints::with_capacity(20, 12);
            for ci in 0..4 {
                let v = 3 * ci;
                ineq.push_with(0.0, |o| o[v + 2] = 1.0);
                for t in 0..2 {
                    ineq.push_with(0.0, |o| {
                        o[v + 2] = mu;
                        o[v + t] = -1.0;
                    });
                    ineq.push_with(0.0, |o| {
                        o[v + 2] = mu;
                        o[v + t] = 1.0;
                    });
                }
            }
            let made = solver.solve(&h, &[0.0; 12], &eq, &ineq).is_ok();
            assert_eq!(in_cone, made, "w = {w:?}");
            if in_cone {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        assert!(
            inside > 300 && outside > 300,
            "{inside} inside, {outside} outside"
        );
    }
}
