//! Configurations made from the model: the mid-range one and seeded random ones. Both
//! build a new vector (they allocate; the algorithms never do).

use rand::Rng;

use super::Model;

/// Ranges at least this wide are sampled as unbounded (`[−π, π]`): a joint whose URDF
/// limits say ±1e308 is effectively continuous, and a uniform draw over such a range
/// would be meaningless.
const SAMPLED_RANGE_MAX: f64 = 1e3;

impl Model {
    /// A configuration in the middle of the joint limits (0 for unbounded joints).
    pub fn neutral(&self) -> Vec<f64> {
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
