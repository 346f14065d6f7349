//! # opspace
//!
//! Rigid-body dynamics and operational-space control, built around O. Khatib's
//! *Reduced Effective Inertia in Macro-/Mini-Manipulator Systems*: load a robot from
//! URDF into an immutable [`Model`], make a [`Data`] workspace from it, and run the
//! algorithms — [`forward_kinematics`], [`frame_jacobian`] (the basic Jacobian `J_O`,
//! `[v; ω]` in world axes), [`frame_bias_acceleration`] (`J̇q̇`), [`crba()`] (`A(q)`),
//! [`rnea()`], [`aba()`] and the tree-sparse factorization of `A` in [`cholesky`] — and the
//! operational-space layer in [`control`] (`Λ`, `J̄`, `Nᵀ`, `μ`, `p`, the macro/mini
//! analysis and Theorem 1, the dextrous potential, the controller).
//!
//! This crate is the one to depend on. It re-exports the core's whole API; with the
//! `sim` feature it adds the rapier testbed as [`sim`] (`opspace::sim::Testbed`, the
//! scenarios of `opspace::sim::scenarios`).
//!
//! ```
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

pub use opspace_core::*;

/// The rapier testbed (feature `sim`): the same [`Model`] simulated as a rapier
/// multibody under the controller's torques, and the paper's scenarios.
#[cfg(feature = "sim")]
pub use opspace_sim as sim;
