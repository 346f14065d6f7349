//! Configurations made from the model — the neutral (zero) one, the mid-range one,
//! seeded random ones — and the two maps between configurations and velocities,
//! `integrate` (`q ⊕ v`) and `difference` (`q₁ ⊖ q₀`), with Pinocchio's meanings. They
//! build new vectors (they allocate; the algorithms never do).

use rand::Rng;

use super::{JointKind, Model};

/// Ranges at least this wide are sampled as unbounded (`[−π, π]`): a joint whose URDF
/// limits say ±1e308 is effectively continuous, and a uniform draw over such a range
/// would be meaningless.
const SAMPLED_RANGE_MAX: f64 = 1e3;

impl Model {
    /// The zero configuration, whatever the limits — what Pinocchio's `neutral` is (every
    /// joint at its URDF zero; the Panda's joint 4, limited to [−3.07, −0.07], is 0 too;
    /// a floating or spherical joint at the identity, `qw = 1`; a planar or continuous
    /// one at `cos θ = 1`).
    pub fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for j in &self.joints {
            match j.kind {
                JointKind::Floating => q[j.idx_q + 6] = 1.0,
                JointKind::Spherical => q[j.idx_q + 3] = 1.0,
                JointKind::Planar => q[j.idx_q + 2] = 1.0,
                JointKind::Continuous => q[j.idx_q] = 1.0,
                _ => {}
            }
        }
        q
    }

    /// The position of one-axis velocity coordinate `k` in configuration `q`: a revolute
    /// joint's angle or a prismatic joint's displacement (`q[q_index(k)]`), a continuous
    /// joint's angle `atan2(sin θ, cos θ)` in `(−π, π]`; `None` for the axes of floating,
    /// planar and spherical joints, which have no such coordinate. `q` is not checked (see
    /// [`Model::check_q`]).
    ///
    /// # Panics
    /// If `k ≥ nv` or `q` is shorter than `nq`.
    #[inline]
    pub fn joint_position(&self, q: &[f64], k: usize) -> Option<f64> {
        let b = &self.bodies[k];
        if b.multi.is_some() {
            None
        } else if b.continuous {
            Some(q[b.q_index + 1].atan2(q[b.q_index]))
        } else {
            Some(q[b.q_index])
        }
    }

    /// The configuration whose one-axis joints are at `positions` (one per velocity
    /// coordinate, `nv` entries: an angle, or a displacement), continuous joints written
    /// as their `(cos θ, sin θ)`; the entries of floating, planar and spherical joints'
    /// axes must be 0, and those joints are at their neutral. The inverse of [`Model::joint_position`]
    /// over every coordinate (what a configuration written with one angle per joint,
    /// e.g. from a joint-state message, becomes).
    pub fn configuration_from_positions(
        &self,
        positions: &[f64],
    ) -> crate::error::Result<Vec<f64>> {
        crate::error::check_vector("positions", positions, self.dof())?;
        let mut q = self.neutral();
        for (k, b) in self.bodies.iter().enumerate() {
            let x = positions[k];
            if b.multi.is_some() {
                if x != 0.0 {
                    return Err(crate::error::Error::InvalidState {
                        what: format!(
                            "positions[{k}] is {x} on '{}', an axis of a {} joint, which has no position of its own; give 0 there",
                            self.axes[k].name,
                            self.velocity_joint(k).kind.as_str()
                        ),
                    });
                }
            } else if b.continuous {
                let (s, c) = x.sin_cos();
                q[b.q_index] = c;
                q[b.q_index + 1] = s;
            } else {
                q[b.q_index] = x;
            }
        }
        Ok(q)
    }

    /// `q ⊕ v·dt`: the configuration reached from `q` moving at `v` for `dt` — `q + v·dt`
    /// for one-axis joints, the exponential of the child-frame twist for floating
    /// (SE(3)) and planar (SE(2)) joints and of the child-frame angular velocity for
    /// spherical (SO(3)) ones (`q · exp(v·dt)`), as Pinocchio's `integrate`. Errors on wrong
    /// lengths or non-finite entries.
    pub fn integrate(&self, q: &[f64], v: &[f64], dt: f64) -> crate::error::Result<Vec<f64>> {
        self.check_q(q)?;
        crate::error::check_vector("v", v, self.dof())?;
        crate::error::check_vector("dt", &[dt], 1)?;
        let mut out = q.to_vec();
        let mut k = 0;
        while k < self.bodies.len() {
            let b = &self.bodies[k];
            let qi = b.q_index;
            match b.multi {
                Some((kind, _)) => {
                    let nv = kind.nv();
                    let w: Vec<f64> = v[k..k + nv].iter().map(|x| x * dt).collect();
                    lie::integrate(
                        kind,
                        &q[qi..qi + kind.nq()],
                        &w,
                        &mut out[qi..qi + kind.nq()],
                    );
                    k += nv;
                }
                None if b.continuous => {
                    // Rotate (cos θ, sin θ) by v·dt (normalized, as Pinocchio).
                    let (c0, s0) = crate::math::spatial::unit_pair(q[qi], q[qi + 1]);
                    let (s, c) = (v[k] * dt).sin_cos();
                    out[qi] = c0 * c - s0 * s;
                    out[qi + 1] = s0 * c + c0 * s;
                    k += 1;
                }
                None => {
                    out[qi] = q[qi] + v[k] * dt;
                    k += 1;
                }
            }
        }
        Ok(out)
    }

    /// `q₁ ⊖ q₀`: the velocity `v` with `q₀ ⊕ v = q₁`; for continuous joints the shortest
    /// rotation from `(cos θ₀, sin θ₀)` to `(cos θ₁, sin θ₁)`, in `(−π, π]` (as
    /// Pinocchio's `difference`); for floating and planar joints the logarithm of
    /// `M₀⁻¹M₁`, for spherical joints that of `R₀ᵀR₁` (the rotation of angle in `[0, π]`).
    pub fn difference(&self, q0: &[f64], q1: &[f64]) -> crate::error::Result<Vec<f64>> {
        self.check_q(q0).map_err(|e| rename(e, "q0"))?;
        self.check_q(q1).map_err(|e| rename(e, "q1"))?;
        let mut out = vec![0.0; self.dof()];
        let mut k = 0;
        while k < self.bodies.len() {
            let b = &self.bodies[k];
            let qi = b.q_index;
            match b.multi {
                Some((kind, _)) => {
                    let nq = kind.nq();
                    let nv = kind.nv();
                    lie::difference(
                        kind,
                        &q0[qi..qi + nq],
                        &q1[qi..qi + nq],
                        &mut out[k..k + nv],
                    );
                    k += nv;
                }
                None if b.continuous => {
                    // atan2 of the relative rotation R(θ₀)ᵀ R(θ₁).
                    let (c0, s0, c1, s1) = (q0[qi], q0[qi + 1], q1[qi], q1[qi + 1]);
                    out[k] = (c0 * s1 - s0 * c1).atan2(c0 * c1 + s0 * s1);
                    k += 1;
                }
                None => {
                    out[k] = q1[qi] - q0[qi];
                    k += 1;
                }
            }
        }
        Ok(out)
    }

    /// A configuration in the middle of the joint limits (0 for unbounded joints; the
    /// neutral pose for continuous, floating, planar and spherical joints).
    pub fn mid_range(&self) -> Vec<f64> {
        let mut q = self.neutral();
        for j in &self.joints {
            if j.nq == 1 && j.limits.is_bounded() {
                q[j.idx_q] = 0.5 * (j.limits.lower + j.limits.upper);
            }
        }
        q
    }

    /// A configuration drawn uniformly within the position limits, joint by joint in
    /// tree order; joints without limits (or with a range of 1000 or more) are drawn in
    /// `[−π, π)` (a continuous joint's angle, then written as `(cos θ, sin θ)`); a
    /// floating joint's position in `[−1, 1]³` with a uniformly random orientation, a
    /// spherical joint's orientation uniformly random, a planar joint's position in
    /// `[−1, 1]²` with a uniform angle. The same
    /// `rng` state gives the same configuration:
    ///
    /// ```
    /// # use opspace_core as opspace;
    /// use opspace::rand::{rngs::SmallRng, SeedableRng};
    /// # let urdf = r#"<robot name="r"><link name="base"/><link name="l1"><inertial><mass value="1"/>
    /// #   <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
    /// #   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    /// #   <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    /// let model = opspace::Model::from_urdf_str(urdf)?;
    /// let mut rng = SmallRng::seed_from_u64(7);
    /// let q = model.random_configuration(&mut rng);
    /// assert!(q[0] >= -1.0 && q[0] <= 1.0);
    /// assert_eq!(q, model.random_configuration(&mut SmallRng::seed_from_u64(7)));
    /// # Ok::<(), opspace::Error>(())
    /// ```
    pub fn random_configuration<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let pi = std::f64::consts::PI;
        let mut q = vec![0.0; self.nq];
        for j in &self.joints {
            let qi = j.idx_q;
            match j.kind {
                JointKind::Floating => {
                    for x in &mut q[qi..qi + 3] {
                        *x = rng.random_range(-1.0..=1.0);
                    }
                    q[qi + 3..qi + 7].copy_from_slice(&uniform_quaternion(rng));
                }
                JointKind::Spherical => {
                    q[qi..qi + 4].copy_from_slice(&uniform_quaternion(rng));
                }
                JointKind::Planar => {
                    q[qi] = rng.random_range(-1.0..=1.0);
                    q[qi + 1] = rng.random_range(-1.0..=1.0);
                    let t: f64 = rng.random_range(-pi..pi);
                    q[qi + 2] = t.cos();
                    q[qi + 3] = t.sin();
                }
                JointKind::Continuous => {
                    let t: f64 = rng.random_range(-pi..pi);
                    q[qi] = t.cos();
                    q[qi + 1] = t.sin();
                }
                JointKind::Revolute | JointKind::Prismatic => {
                    let l = &j.limits;
                    q[qi] = if l.is_bounded() && l.upper - l.lower < SAMPLED_RANGE_MAX {
                        rng.random_range(l.lower..=l.upper)
                    } else {
                        rng.random_range(-pi..pi)
                    };
                }
            }
        }
        q
    }
}

/// An error about `q` as one about `name`.
fn rename(e: crate::error::Error, name: &'static str) -> crate::error::Error {
    match e {
        crate::error::Error::Dimension {
            expected, actual, ..
        } => crate::error::Error::Dimension {
            argument: name,
            expected,
            actual,
        },
        crate::error::Error::NonFinite { index, .. } => crate::error::Error::NonFinite {
            argument: name,
            index,
        },
        other => other,
    }
}

/// The exponential and logarithm of the floating (SE(3)), planar (SE(2)) and spherical
/// (SO(3)) joints, in their child frames (Pinocchio's conventions).
mod lie {
    use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

    use super::JointKind;
    use crate::math::spatial::{rotation_log, skew};

    fn se3_exp(rho: &Vector3<f64>, w: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        let th = w.norm();
        let wx = skew(w);
        let (r, v) = if th < 1e-8 {
            (Matrix3::identity() + wx, Matrix3::identity() + 0.5 * wx)
        } else {
            let (s, c) = th.sin_cos();
            let r = Matrix3::identity() + (s / th) * wx + ((1.0 - c) / (th * th)) * wx * wx;
            let v = Matrix3::identity()
                + ((1.0 - c) / (th * th)) * wx
                + ((th - s) / (th * th * th)) * wx * wx;
            (r, v)
        };
        (r, v * rho)
    }

    fn se3_log(r: &Matrix3<f64>, t: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let w = rotation_log(r);
        let th = w.norm();
        let wx = skew(&w);
        let vinv = if th < 1e-8 {
            Matrix3::identity() - 0.5 * wx
        } else {
            let (s, c) = th.sin_cos();
            Matrix3::identity() - 0.5 * wx
                + (1.0 / (th * th)) * (1.0 - th * s / (2.0 * (1.0 - c))) * wx * wx
        };
        (vinv * t, w)
    }

    /// `exp(ω)` as a unit quaternion: the rotation by `|ω|` about `ω` (Pinocchio's
    /// `quaternion::exp3`), `w = cos(θ/2)`, `xyz = sin(θ/2)/θ · ω`, the ratio from its
    /// Taylor series near 0.
    fn so3_exp(w: &Vector3<f64>) -> UnitQuaternion<f64> {
        let t2 = w.norm_squared();
        let (c, k) = if t2 < 1e-12 {
            (1.0 - t2 / 8.0, 0.5 - t2 / 48.0)
        } else {
            let t = t2.sqrt();
            let (s, c) = (0.5 * t).sin_cos();
            (c, s / t)
        };
        UnitQuaternion::new_normalize(Quaternion::new(c, k * w[0], k * w[1], k * w[2]))
    }

    /// `log(r)`: the rotation vector of angle in `[0, π]` (Pinocchio's `quaternion::log3`,
    /// the quaternion taken with `w ≥ 0`), `θ = 2 atan2(|xyz|, w)`, `ω = θ/|xyz| · xyz`,
    /// the ratio from its Taylor series near 0.
    fn so3_log(r: &UnitQuaternion<f64>) -> Vector3<f64> {
        let c = r.quaternion().coords; // (i, j, k, w)
        let sign = if c[3] < 0.0 { -1.0 } else { 1.0 };
        let (v, w) = (Vector3::new(c[0], c[1], c[2]) * sign, c[3] * sign);
        let n2 = v.norm_squared();
        let k = if n2 < 1e-12 {
            // 2 atan(n/w)/n = (2/w)(1 − n²/(3w²) + …).
            (2.0 / w) * (1.0 - n2 / (3.0 * w * w))
        } else {
            let n = n2.sqrt();
            2.0 * n.atan2(w) / n
        };
        v * k
    }

    fn quat(q: &[f64]) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
    }

    /// `out = q ⊕ w` for one joint (`w` already scaled by `dt`).
    pub(super) fn integrate(kind: JointKind, q: &[f64], w: &[f64], out: &mut [f64]) {
        if kind == JointKind::Spherical {
            let r = quat(q) * so3_exp(&Vector3::new(w[0], w[1], w[2]));
            let c = r.quaternion().coords; // (i, j, k, w)
            out.copy_from_slice(&[c[0], c[1], c[2], c[3]]);
        } else if kind == JointKind::Floating {
            let r0 = quat(&q[3..7]);
            let (dr, dt) = se3_exp(
                &Vector3::new(w[0], w[1], w[2]),
                &Vector3::new(w[3], w[4], w[5]),
            );
            let p = Vector3::new(q[0], q[1], q[2]) + r0 * dt;
            let r = r0 * UnitQuaternion::from_matrix(&dr);
            out[..3].copy_from_slice(p.as_slice());
            let c = r.quaternion().coords; // (i, j, k, w)
            out[3..7].copy_from_slice(&[c[0], c[1], c[2], c[3]]);
        } else {
            let th0 = q[3].atan2(q[2]);
            let (vx, vy, dth) = (w[0], w[1], w[2]);
            let (a, b) = if dth.abs() < 1e-8 {
                (1.0 - dth * dth / 6.0, 0.5 * dth)
            } else {
                (dth.sin() / dth, (1.0 - dth.cos()) / dth)
            };
            let (tx, ty) = (a * vx - b * vy, b * vx + a * vy);
            let (s0, c0) = th0.sin_cos();
            out[0] = q[0] + c0 * tx - s0 * ty;
            out[1] = q[1] + s0 * tx + c0 * ty;
            let th = th0 + dth;
            out[2] = th.cos();
            out[3] = th.sin();
        }
    }

    /// `out = q₁ ⊖ q₀` for one joint.
    pub(super) fn difference(kind: JointKind, q0: &[f64], q1: &[f64], out: &mut [f64]) {
        if kind == JointKind::Spherical {
            let w = so3_log(&(quat(q0).inverse() * quat(q1)));
            out.copy_from_slice(w.as_slice());
        } else if kind == JointKind::Floating {
            let (r0, r1) = (quat(&q0[3..7]), quat(&q1[3..7]));
            let rel = r0.inverse() * r1;
            let t = r0.inverse()
                * (Vector3::new(q1[0], q1[1], q1[2]) - Vector3::new(q0[0], q0[1], q0[2]));
            let (rho, w) = se3_log(&rel.to_rotation_matrix().into_inner(), &t);
            out[..3].copy_from_slice(rho.as_slice());
            out[3..6].copy_from_slice(w.as_slice());
        } else {
            let th0 = q0[3].atan2(q0[2]);
            let th1 = q1[3].atan2(q1[2]);
            let mut dth = th1 - th0;
            let tau = 2.0 * std::f64::consts::PI;
            dth -= tau * ((dth + std::f64::consts::PI) / tau).floor();
            let (s0, c0) = th0.sin_cos();
            let (dx, dy) = (q1[0] - q0[0], q1[1] - q0[1]);
            let (tx, ty) = (c0 * dx + s0 * dy, -s0 * dx + c0 * dy);
            let (a, b) = if dth.abs() < 1e-8 {
                (1.0 - dth * dth / 6.0, 0.5 * dth)
            } else {
                (dth.sin() / dth, (1.0 - dth.cos()) / dth)
            };
            // Invert [[a, −b], [b, a]].
            let d = a * a + b * b;
            out[0] = (a * tx + b * ty) / d;
            out[1] = (-b * tx + a * ty) / d;
            out[2] = dth;
        }
    }
}

impl Model {
    /// `Ok` when `q` has `nq` finite entries within ±[`MAX_INPUT`](crate::MAX_INPUT),
    /// the positions of floating and planar joints within
    /// ±[`MAX_BASE_POSITION`](super::MAX_BASE_POSITION), and each floating or spherical
    /// joint's quaternion (each planar or continuous joint's `(cos θ, sin θ)`) has a norm
    /// within 1e-3 of 1 — the algorithms normalize it;
    /// farther off, it is more likely a wrong layout than rounding (an angle where a
    /// `(cos θ, sin θ)` pair belongs).
    pub fn check_q(&self, q: &[f64]) -> crate::error::Result<()> {
        crate::error::check_vector("q", q, self.nq)?;
        if self.q_blocks_ok(q) {
            return Ok(());
        }
        Err(self.q_blocks_error(q))
    }

    /// `true` when every row of `qs` (rows of `nq`) passes [`Model::check_q`]: the
    /// finite test over all the rows at once, then each row's positions and norms (only
    /// on models with multi-coordinate joints). The batches' test of a group of rows.
    pub(crate) fn q_rows_valid(&self, qs: &[f64]) -> bool {
        debug_assert!(self.nq > 0 && qs.len().is_multiple_of(self.nq));
        crate::error::within(qs)
            && (self.nq == self.bodies.len()
                || qs.chunks_exact(self.nq).all(|q| self.q_blocks_ok(q)))
    }

    /// The error of a `q` that [`Model::q_blocks_ok`] refuses: the first joint whose
    /// position or unit block is out, with its numbers. Apart, so that the test is
    /// inlined where it runs and the messages are made only here.
    #[cold]
    #[inline(never)]
    fn q_blocks_error(&self, q: &[f64]) -> crate::error::Error {
        for j in self.checked_joints.iter().map(|&j| &self.joints[j]) {
            let (positions, at, len) = j.kind.q_blocks();
            let at = j.idx_q + at;
            if let Some(i) = (j.idx_q..j.idx_q + positions).find(|&i| !base_position_ok(q[i])) {
                return crate::error::Error::InvalidState {
                    what: format!(
                        "q[{i}] = {} is joint '{}''s position beyond ±{:e} m, where the dynamics lose their accuracy; move the world origin nearer the robot",
                        q[i],
                        j.name,
                        super::MAX_BASE_POSITION
                    ),
                };
            }
            if !unit_block_ok(&q[at..], len) {
                let norm = q[at..at + len].iter().map(|x| x * x).sum::<f64>().sqrt();
                return crate::error::Error::InvalidState {
                    what: format!(
                        "q[{at}..{}] of joint '{}' has norm {norm}; a {} joint's {} must have unit norm",
                        at + len,
                        j.name,
                        j.kind.as_str(),
                        if len == 4 { "quaternion (qx, qy, qz, qw)" } else { "(cos θ, sin θ)" }
                    ),
                };
            }
        }
        crate::error::Error::InvalidState {
            what: "q: a joint's position or unit block is out of range".into(),
        }
    }

    /// `true` when the positions of `q`'s floating and planar joints are within
    /// ±[`MAX_BASE_POSITION`](super::MAX_BASE_POSITION) and each unit block (a
    /// quaternion, a `(cos θ, sin θ)` pair) has a norm within 1e-3 of 1 — the algorithms
    /// normalize it; farther off, it is more likely a wrong layout than rounding. No
    /// message is made: the batches ask this of every row.
    #[inline]
    pub(crate) fn q_blocks_ok(&self, q: &[f64]) -> bool {
        if self.nq == self.bodies.len() {
            // Revolute and prismatic joints only: no unit-norm blocks to check.
            return true;
        }
        self.checked_joints.iter().all(|&j| {
            let j = &self.joints[j];
            let (positions, at, len) = j.kind.q_blocks();
            let q = &q[j.idx_q..];
            q[..positions].iter().all(|&x| base_position_ok(x)) && unit_block_ok(&q[at..], len)
        })
    }
}

/// A floating or planar joint's position within
/// ±[`MAX_BASE_POSITION`](super::MAX_BASE_POSITION).
#[inline]
fn base_position_ok(x: f64) -> bool {
    x.abs() <= super::MAX_BASE_POSITION
}

/// The unit block of `len` numbers (4, 2, or 0 for none) at the start of `x` has a norm
/// within 1e-3 of 1.
#[inline]
fn unit_block_ok(x: &[f64], len: usize) -> bool {
    match len {
        4 => unit_norm_ok::<4>(x),
        2 => unit_norm_ok::<2>(x),
        _ => true,
    }
}

/// `|‖x‖ − 1| ≤ 1e-3` for a block of `N` numbers, on the squared norm (the square
/// root only for a message).
#[inline]
fn unit_norm_ok<const N: usize>(x: &[f64]) -> bool {
    let norm2 = x[..N].iter().map(|x| x * x).sum::<f64>();
    (0.999 * 0.999..=1.001 * 1.001).contains(&norm2)
}

/// A uniformly distributed unit quaternion `[qx, qy, qz, qw]`: a 4-vector drawn in the
/// unit ball, normalized.
fn uniform_quaternion<R: Rng + ?Sized>(rng: &mut R) -> [f64; 4] {
    loop {
        let c: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let n2: f64 = c.iter().map(|x| x * x).sum();
        if n2 > 1e-6 && n2 <= 1.0 {
            let n = n2.sqrt();
            return c.map(|x| x / n);
        }
    }
}
