//! Spatial (6-D) vectors and rigid-body inertia, in the convention of Featherstone,
//! *Rigid Body Dynamics Algorithms* (2008), ch. 2.
//!
//! The algorithms of this crate work in the **world frame at the world origin**: a
//! motion vector `(ω, v₀)` holds the angular velocity and the velocity of the body-fixed
//! point that momentarily coincides with the world origin; a force vector `(n₀, f)` holds
//! the moment about the world origin and the resultant force. Joint motion subspaces,
//! inertias and velocities then need no frame transformation between bodies.
//!
//! This internal ordering (angular first) is Featherstone's; public Jacobians are
//! returned as `[v; ω]` (linear first), the convention of the paper.

use nalgebra::{
    Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// A spatial motion vector (twist or spatial acceleration), `(ω, v₀)`; laid out as the
/// six numbers `[ω; v₀]` (the vector kernels load them so).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct Motion {
    /// Angular part `ω`.
    pub w: Vector3<f64>,
    /// Linear part `v₀`: velocity of the body point at the world origin.
    pub v: Vector3<f64>,
}

/// A spatial force vector (wrench or momentum), `(n₀, f)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment about the world origin.
    pub n: Vector3<f64>,
    /// Resultant force.
    pub f: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            w: Vector3::zeros(),
            v: Vector3::zeros(),
        }
    }

    /// Spatial cross product for motions, `self ×ₘ m = (ω×ω', ω×v' + v×ω')`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// Spatial cross product for forces, `self ×* f = (ω×n + v×f, ω×f)`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// The power pairing `m · f = ω·n + v·f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }

    /// `self * s` for a scalar `s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }

    /// `self + o`.
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }

    /// Velocity (or acceleration field value) of the world point `p`: `v₀ + ω × p`.
    #[inline]
    pub fn linear_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.v + self.w.cross(p)
    }

    /// As a 6-vector `[ω; v₀]`.
    #[inline]
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(self.w.x, self.w.y, self.w.z, self.v.x, self.v.y, self.v.z)
    }

    /// From a 6-vector `[ω; v₀]`.
    #[inline]
    pub fn from_vector6(x: &Vector6<f64>) -> Self {
        Self {
            w: Vector3::new(x[0], x[1], x[2]),
            v: Vector3::new(x[3], x[4], x[5]),
        }
    }
}

impl Force {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self {
            n: Vector3::zeros(),
            f: Vector3::zeros(),
        }
    }

    /// `self + o`.
    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }

    /// As a 6-vector `[n₀; f]`.
    #[inline]
    pub fn to_vector6(&self) -> Vector6<f64> {
        Vector6::new(self.n.x, self.n.y, self.n.z, self.f.x, self.f.y, self.f.z)
    }

    /// From a 6-vector `[n₀; f]`.
    #[inline]
    pub fn from_vector6(x: &Vector6<f64>) -> Self {
        Self {
            n: Vector3::new(x[0], x[1], x[2]),
            f: Vector3::new(x[3], x[4], x[5]),
        }
    }
}

/// Rigid-body inertia about the world origin: mass `m`, first moment `h = m c`
/// (`c` the centre of mass) and rotational inertia `I₀ = I_c + m [c]×ᵀ[c]×` about
/// the origin. Ten numbers; composite inertias are plain sums.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    /// Mass.
    pub m: f64,
    /// First mass moment `m c`.
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin (symmetric).
    pub i: Matrix3<f64>,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl SpatialInertia {
    /// The zero inertia.
    #[inline]
    pub fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vector3::zeros(),
            i: Matrix3::zeros(),
        }
    }

    /// From mass, centre of mass `c` and rotational inertia `ic` about the centre of
    /// mass, all in the frame the result is expressed in.
    #[inline(always)]
    pub fn from_com(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Self {
        // I₀ = I_c + m (|c|² 1 − c cᵀ), written out on the symmetric entries.
        let (x, y, z) = (c.x, c.y, c.z);
        let (mx, my, mz) = (m * x, m * y, m * z);
        let i00 = ic[(0, 0)] + my * y + mz * z;
        let i11 = ic[(1, 1)] + mx * x + mz * z;
        let i22 = ic[(2, 2)] + mx * x + my * y;
        let i01 = ic[(0, 1)] - mx * y;
        let i02 = ic[(0, 2)] - mx * z;
        let i12 = ic[(1, 2)] - my * z;
        Self {
            m,
            h: Vector3::new(mx, my, mz),
            i: Matrix3::new(i00, i01, i02, i01, i11, i12, i02, i12, i22),
        }
    }

    /// The world-frame inertia of a body with mass `m`, centre of mass `com` and
    /// rotational inertia `ic` (about the centre of mass), both in a body frame at
    /// rotation `r` and position `p`: `c = p + R c_b`, `I_c = R I_b Rᵀ`.
    #[inline(always)]
    pub fn from_body(
        m: f64,
        com: &Vector3<f64>,
        ic: &Matrix3<f64>,
        r: &Matrix3<f64>,
        p: &Vector3<f64>,
    ) -> Self {
        let c = p + r * com;
        let t = r * ic;
        // Only the symmetric entries of T Rᵀ.
        let row = |i: usize, j: usize| {
            t[(i, 0)] * r[(j, 0)] + t[(i, 1)] * r[(j, 1)] + t[(i, 2)] * r[(j, 2)]
        };
        let (a00, a01, a02, a11, a12, a22) = (
            row(0, 0),
            row(0, 1),
            row(0, 2),
            row(1, 1),
            row(1, 2),
            row(2, 2),
        );
        let rot = Matrix3::new(a00, a01, a02, a01, a11, a12, a02, a12, a22);
        Self::from_com(m, &c, &rot)
    }

    /// Momentum of a body with this inertia moving with twist `v`:
    /// `(I₀ ω + h × v₀, m v₀ − h × ω)`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m - self.h.cross(&v.w),
        }
    }

    /// `self + o` (composite inertia).
    #[inline]
    pub fn add_assign(&mut self, o: &SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }

    /// The 6×6 matrix acting on `[ω; v₀]`: `[[I₀, [h]×], [−[h]×, m 1]]`.
    #[inline]
    pub fn to_matrix6(&self) -> Matrix6<f64> {
        let hx = skew(&self.h);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
        out[(3, 3)] = self.m;
        out[(4, 4)] = self.m;
        out[(5, 5)] = self.m;
        out
    }
}

/// Cross-product matrix: `skew(a) b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rotation matrix of URDF roll–pitch–yaw angles: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation of angle `theta` about the unit `axis` (Rodrigues).
pub fn axis_angle(axis: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The rotation vector (axis × angle) of a rotation matrix — the logarithm map of SO(3),
/// accurate near 0 (no `acos` of a number close to 1) and near π.
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let s = w.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = s.atan2(c);
    if c > -0.99 {
        // θ/sin θ is well conditioned away from π.
        if s < 1e-300 {
            return w;
        }
        return w * (theta / s);
    }
    // Near π: the symmetric part of R is c·1 + (1 − c) a aᵀ; take the best-conditioned
    // column of a aᵀ, and the sign from the antisymmetric part.
    let b = ((r + r.transpose()) * 0.5 - Matrix3::identity() * c) / (1.0 - c);
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut a: Vector3<f64> = b.column(k).into();
    a /= a.norm();
    if a.dot(&w) < 0.0 {
        a = -a;
    }
    a * theta
}

/// A `(cos θ, sin θ)` pair scaled to unit norm (the algorithms accept pairs within 1e-3
/// of it, `Model::check_q`).
#[inline(always)]
pub(crate) fn unit_pair(c: f64, s: f64) -> (f64, f64) {
    let r = (c * c + s * s).sqrt();
    (c / r, s / r)
}

/// The isometry of a rotation matrix and a translation.
pub(crate) fn iso(r: &Matrix3<f64>, p: &Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    Isometry3::from_parts(Translation3::from(*p), rot)
}
