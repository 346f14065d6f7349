//! # opspace-core
//!
//! The core of opspace (pure Rust): rigid-body dynamics of kinematic trees loaded from
//! URDF, for the operational-space analysis of O. Khatib, *Reduced Effective Inertia in
//! Macro-/Mini-Manipulator Systems*. Users depend on the `opspace` crate, which
//! re-exports this crate's whole API; the examples here are written with its paths.
//!
//! * [`Model`]: the immutable tree (revolute, continuous, prismatic, floating, planar and spherical joints; fixed links
//!   merged; every link a named [`Frame`]), from URDF or [`ModelBuilder`].
//! * [`Data`]: every buffer, allocated once; no algorithm allocates afterwards.
//! * Algorithms, each in its own module, all `algo(model, data, q, ...)`:
//!   [`forward_kinematics`], [`frame_jacobian`] (the basic Jacobian `J_O`, `[v; ω]` in
//!   world axes), [`frame_bias_acceleration`] (`J̇ q̇`), [`crba()`] (`A(q)`), [`rnea()`] /
//!   [`bias_forces`] / [`gravity_forces`] / [`nonlinear_effects`], [`aba()`], the
//!   tree-sparse factorization of `A` in [`cholesky`], and the centre of mass and
//!   centroidal momentum in [`centroidal`] ([`center_of_mass`], [`com_jacobian`],
//!   [`centroidal_momentum_matrix`], [`centroidal_from_kinematics`], ...).
//!
//! ```
//! # use opspace_core as opspace;
//! use opspace::*;
//! let urdf = r#"<robot name="r"><link name="base"/>
//!   <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="2"/>
//!     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
//!   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
//!     <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
//! </robot>"#;
//! let model = Model::from_urdf_str(urdf)?;
//! let mut data = Data::new(&model);
//! let a = crba(&model, &mut data, &[0.3])?;
//! assert!((a[(0, 0)] - (0.01 + 2.0 * 0.25)).abs() < 1e-12);
//! # Ok::<(), opspace::Error>(())
//! ```

#![deny(missing_docs)]

// The layers, bottom up: the general mathematics (no model), the model, the rigid-body
// algorithms on a model and its `Data`, the control layer. A module imports only from
// its own layer and the ones below (`tests/house.rs` checks that no file imports take
// part in a cycle).
pub mod algorithms;
pub mod control;
pub mod error;
pub mod math;
pub mod model;
#[cfg(test)]
mod testing;

pub use algorithms::{aba, batch, centroidal, cholesky, crba, data, jacobian, kinematics, rnea};
pub use math::simd::vector_kernels;
pub use math::{qp, spatial};

pub use aba::aba;
pub use batch::{aba_batch, crba_batch, jacobian_batch, rnea_batch, BatchData};
pub use centroidal::{
    center_of_mass, centroidal_from_kinematics, centroidal_momentum, centroidal_momentum_bias,
    centroidal_momentum_matrix, com_bias_acceleration, com_jacobian,
};
pub use cholesky::{factorize, solve_in_place};
pub use control::{task_inertia_batch, OnSingular};
pub use crba::{crba, crba_from_kinematics};
pub use data::{Data, MAX_DENSE_DOF};
pub use error::{Error, Result, MAX_INPUT};
pub use jacobian::{
    frame_bias_acceleration, frame_jacobian, get_frame_jacobian, op_point_position, OpPoint,
    ReferenceFrame,
};
pub use kinematics::{
    forward_kinematics, forward_kinematics_velocity, frame_pose, frame_rotation_position,
    update_frame_placements,
};
pub use model::{
    format::Format, Base, Frame, InertiaPolicy, Joint, JointDynamics, JointKind, JointOrder,
    JointSpec, JointSpecKind, JointValues, Limits, LinkInertia, Mimic, MimicPolicy, Model,
    ModelBuilder,
};
pub use rnea::{
    bias_forces, gravity_forces, kinetic_energy, nonlinear_effects, potential_energy, rnea,
};

/// Re-export of the linear-algebra crate used in the public API.
pub use nalgebra;
/// Re-export of the random-number crate of [`Model::random_configuration`].
pub use rand;
