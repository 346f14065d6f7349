//! Configurations made from the model — the neutral (zero) one, the mid-range one,
//! seeded random ones — and the two maps between configurations and velocities,
//! `integrate` (`q ⊕ v`) and `difference` (`q₁ ⊖ q₀`), with Pinocchio's meanings. They
//! build new vectors (they allocate; the algorithms never do).

use rand::Rng;

use super::Model;

/// Ranges at least this wide are sampled as unbounded (`[−π, π]`): a joint whose URDF
/// limits say ±1e308 is effectively continuous, and a uniform draw over such a range
/// would be meaningless.
const SAMPLED_RANGE_MAX: f64 = 1e3;

impl Model {
    /// The zero configuration, whatever the limits — what Pinocchio's `neutral` is (every
    /// joint at its URDF zero; the Panda's joint 4, limited to [−3.07, −0.07], is 0 too).
    pub fn neutral(&self) -> Vec<f64> {
        vec![0.0; self.dof()]
    }

    /// `q ⊕ v·dt`: the configuration reached from `q` moving at `v` for `dt` (every
    /// coordinate is an angle or a length, so this is `q + v·dt`). Errors on wrong
    /// lengths or non-finite entries.
    pub fn integrate(&self, q: &[f64], v: &[f64], dt: f64) -> crate::Result<Vec<f64>> {
        crate::error::check_vector("q", q, self.dof())?;
        crate::error::check_vector("v", v, self.dof())?;
        crate::error::check_vector("dt", &[dt], 1)?;
        Ok(q.iter().zip(v).map(|(q, v)| q + v * dt).collect())
    }

    /// `q₁ ⊖ q₀`: the velocity `v` with `q₀ ⊕ v = q₁`; for continuous joints the shortest
    /// rotation, in `[−π, π)` (as Pinocchio's `difference` on their cos/sin coordinates).
    pub fn difference(&self, q0: &[f64], q1: &[f64]) -> crate::Result<Vec<f64>> {
        crate::error::check_vector("q0", q0, self.dof())?;
        crate::error::check_vector("q1", q1, self.dof())?;
        Ok(self
            .joints
            .iter()
            .zip(q0.iter().zip(q1))
            .map(|(j, (a, b))| {
                let d = b - a;
                if j.kind == super::JointKind::Continuous {
                    let tau = 2.0 * std::f64::consts::PI;
                    d - tau * ((d + std::f64::consts::PI) / tau).floor()
                } else {
                    d
                }
            })
            .collect())
    }

    /// A configuration in the middle of the joint limits (0 for unbounded joints).
    pub fn mid_range(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                if j.limits.is_bounded() {
                    0.5 * (j.limits.lower + j.limits.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// A configuration drawn uniformly within the position limits, joint by joint in
    /// coordinate order; joints without limits (or with a range of 1000 or more) are
    /// drawn in `[−π, π)`. The same `rng` state gives the same configuration:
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
        self.joints
            .iter()
            .map(|j| {
                let l = &j.limits;
                if l.is_bounded() && l.upper - l.lower < SAMPLED_RANGE_MAX {
                    rng.random_range(l.lower..=l.upper)
                } else {
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
                }
            })
            .collect()
    }
}
