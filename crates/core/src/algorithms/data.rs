//! The preallocated workspace of every algorithm.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use crate::error::{Error, Result};
use crate::math::spatial::{Force, Motion, SpatialInertia};
use crate::model::Model;

/// Every output and scratch buffer of the algorithms, allocated once by
/// [`Data::new`]. No algorithm allocates afterwards.
///
/// Per-body quantities are expressed in the world frame at the world origin (see
/// [`crate::math::spatial`]). Fields named `out`-style (`mass_matrix`, `tau`, `qdd`, ...) are
/// what the algorithms return references to.
#[derive(Debug, Clone)]
pub struct Data {
    /// The identity of the model this workspace was made for ([`Data::check`]).
    model_id: u64,
    /// Body rotations in the world frame (`n` entries).
    pub(crate) rot: Vec<Matrix3<f64>>,
    /// Body origins in the world frame.
    pub(crate) pos: Vec<Vector3<f64>>,
    /// Joint motion subspace of each body in the world frame.
    pub(crate) s: Vec<Motion>,
    /// Body inertias in the world frame.
    pub(crate) y: Vec<SpatialInertia>,
    /// An aligned copy of the body rotations for the vector kernels ([`crate::math::simd`]).
    pub(crate) rot4: Vec<crate::math::simd::Columns>,
    /// The one-axis joints' positions gathered from `q` for the vector kernels when
    /// `nq ≠ nv`, one per sine/cosine slot (`Model::trig_slot`).
    pub(crate) angles: Vec<f64>,
    /// The sine/cosine slot of each body of a support chain, by its position in the
    /// chain (the vector kernel of a chain's kinematics).
    pub(crate) chain_slot: Vec<usize>,
    /// `sin qₖ`, `cos qₖ` for the vector kernels (length rounded up to a multiple of 4).
    pub(crate) sin: Vec<f64>,
    /// See `sin`.
    pub(crate) cos: Vec<f64>,
    /// Composite (subtree) inertias.
    pub(crate) yc: Vec<SpatialInertia>,
    /// Body twists.
    pub(crate) v: Vec<Motion>,
    /// Body spatial accelerations.
    pub(crate) a: Vec<Motion>,
    /// Velocity-product accelerations `vₖ ×ₘ Sₖ q̇ₖ`.
    pub(crate) c: Vec<Motion>,
    /// Body forces.
    pub(crate) f: Vec<Force>,
    /// Body gravity forces (fused bias/gravity sweep).
    pub(crate) fg: Vec<Force>,
    /// Articulated-body inertias (ABA, and the propagators of the stacked tasks).
    pub(crate) ia: Vec<Matrix6<f64>>,
    /// Articulated inertias in lanes for the vector kernels ([`crate::math::simd`]).
    pub(crate) ia4: Vec<crate::math::simd::Articulated>,
    /// Articulated bias forces (ABA).
    pub(crate) pa: Vec<Vector6<f64>>,
    /// `U = Iᴬ S` (ABA, and the propagators).
    pub(crate) uu: Vec<Vector6<f64>>,
    /// `D = Sᵀ Iᴬ S` (ABA, and the propagators).
    pub(crate) dd: Vec<f64>,
    /// `u = τ − Sᵀ pᴬ` (ABA).
    pub(crate) u: Vec<f64>,
    /// World rotation of every frame (after [`crate::update_frame_placements`]).
    pub frame_rot: Vec<Matrix3<f64>>,
    /// World position of every frame origin.
    pub frame_pos: Vec<Vector3<f64>>,
    /// The joint-space kinetic energy matrix `A(q)` (n×n, both triangles filled).
    pub(crate) mass_matrix: DMatrix<f64>,
    /// The sparse factor `L` of `A = Lᵀ L` in the lower triangle (see [`crate::algorithms::cholesky`]).
    pub(crate) chol: DMatrix<f64>,
    /// `true` once `chol` holds the factor of the current `mass_matrix`.
    pub(crate) chol_valid: bool,
    /// Joint torques (RNEA output), length n.
    pub tau: DVector<f64>,
    /// Joint accelerations (ABA output), length n.
    pub qdd: DVector<f64>,
    /// A 6×n Jacobian buffer for callers who do not keep their own.
    pub jacobian: DMatrix<f64>,
    /// Composite inertias of the centroidal sweep (kept apart from CRBA's `yc`).
    pub(crate) centroidal_yc: Vec<SpatialInertia>,
    /// Centre of mass of the moving bodies, world frame ([`crate::algorithms::centroidal`]).
    pub(crate) com: Vector3<f64>,
    /// The 3×n Jacobian of the centre of mass.
    pub(crate) com_jacobian: DMatrix<f64>,
    /// The 6×n centroidal momentum matrix `A_g` (linear rows first).
    pub(crate) centroidal_matrix: DMatrix<f64>,
    /// The centroidal momentum `h_g = A_g q̇`.
    pub(crate) centroidal_momentum: Vector6<f64>,
    /// `Ȧ_g q̇`.
    pub(crate) centroidal_bias: Vector6<f64>,
    /// `J̇_c q̇`.
    pub(crate) com_bias: Vector3<f64>,
}

/// The most degrees of freedom whose dense buffers (`A`, its factor: two n×n matrices)
/// a [`Data`] allocates: 4,096 (256 MiB). A larger model (a 20,000-link chain) gets a
/// workspace of O(n) memory, in which the recursive algorithms (kinematics, Jacobians,
/// RNEA, `g`, ABA) run and those that need `A` ([`crate::algorithms::crba::crba()`], the factorization and
/// the operational-space layer) return an error naming the bound.
pub const MAX_DENSE_DOF: usize = 4096;

impl Data {
    /// Allocates the workspace of `model`.
    pub fn new(model: &Model) -> Self {
        // The support chains, built here once so that no algorithm call allocates them.
        let _ = model.supports();
        // The CPU check and the read of `OPSPACE_SIMD` (which allocates when it is set),
        // made here so that no algorithm call does them.
        let _ = crate::math::simd::available();
        let n = model.dof();
        let nf = model.frames().len();
        // The n×n buffers, only for models within the dense bound.
        let dense = if n <= MAX_DENSE_DOF { n } else { 0 };
        Self {
            model_id: model.id,
            rot: vec![Matrix3::identity(); n],
            pos: vec![Vector3::zeros(); n],
            s: vec![Motion::zero(); n],
            y: vec![SpatialInertia::zero(); n],
            rot4: vec![crate::math::simd::Columns::default(); n],
            angles: vec![0.0; n],
            chain_slot: vec![0; n],
            sin: vec![0.0; n.div_ceil(4) * 4],
            cos: vec![0.0; n.div_ceil(4) * 4],
            yc: vec![SpatialInertia::zero(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            c: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            fg: vec![Force::zero(); n],
            ia: vec![Matrix6::zeros(); n],
            ia4: vec![crate::math::simd::Articulated::default(); n],
            pa: vec![Vector6::zeros(); n],
            uu: vec![Vector6::zeros(); n],
            dd: vec![0.0; n],
            u: vec![0.0; n],
            frame_rot: vec![Matrix3::identity(); nf],
            frame_pos: vec![Vector3::zeros(); nf],
            mass_matrix: DMatrix::zeros(dense, dense),
            chol: DMatrix::zeros(dense, dense),
            chol_valid: false,
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            jacobian: DMatrix::zeros(6, n),
            centroidal_yc: vec![SpatialInertia::zero(); n],
            com: Vector3::zeros(),
            com_jacobian: DMatrix::zeros(3, n),
            centroidal_matrix: DMatrix::zeros(6, n),
            centroidal_momentum: Vector6::zeros(),
            centroidal_bias: Vector6::zeros(),
            com_bias: Vector3::zeros(),
        }
    }

    /// `Ok` when this workspace was made for `model` (or a clone of it): every algorithm
    /// calls this first, so a `Data` of another model is an error, never a wrong result
    /// or a panic (Pinocchio's `checkData`).
    #[inline]
    pub fn check(&self, model: &Model) -> Result<()> {
        if self.model_id == model.id {
            Ok(())
        } else {
            Err(Error::InvalidState {
                what: format!(
                    "this Data was made for another model; make one for '{}' with Data::new(&model)",
                    model.name()
                ),
            })
        }
    }

    /// `Ok` when `model` is small enough for the dense buffers ([`MAX_DENSE_DOF`]): what
    /// the algorithms that need `A` check first, and a caller can check before it
    /// allocates for them.
    #[inline]
    pub fn check_dense(model: &Model) -> Result<()> {
        if model.dof() > MAX_DENSE_DOF {
            return Err(Error::InvalidState {
                what: format!(
                    "'{}' has {} degrees of freedom, more than the {MAX_DENSE_DOF} whose n×n mass matrix a workspace holds; the recursive algorithms (kinematics, Jacobians, RNEA, gravity, ABA) run on it",
                    model.name(),
                    model.dof()
                ),
            });
        }
        Ok(())
    }

    /// The joint-space kinetic energy matrix `A(q)` of the last [`crate::algorithms::crba::crba()`] call.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    /// The centre of mass of the last centroidal call
    /// ([`crate::algorithms::centroidal`]), world frame.
    pub fn com(&self) -> &Vector3<f64> {
        &self.com
    }

    /// The 3×nv Jacobian of the centre of mass of the last
    /// [`crate::algorithms::centroidal::centroidal_from_kinematics`] (or
    /// [`crate::algorithms::centroidal::com_jacobian`]) call.
    pub fn com_jacobian(&self) -> &DMatrix<f64> {
        &self.com_jacobian
    }

    /// The 6×nv centroidal momentum matrix `A_g` of the last
    /// [`crate::algorithms::centroidal::centroidal_from_kinematics`] (or
    /// [`crate::algorithms::centroidal::centroidal_momentum_matrix`]) call: linear
    /// momentum rows first, then angular momentum about the centre of mass.
    pub fn centroidal_momentum_matrix(&self) -> &DMatrix<f64> {
        &self.centroidal_matrix
    }

    /// The centroidal momentum `h_g = [p; L_c]` of the last centroidal call given `q̇`.
    pub fn centroidal_momentum(&self) -> &Vector6<f64> {
        &self.centroidal_momentum
    }

    /// `Ȧ_g q̇` of the last centroidal call given `q̇`.
    pub fn centroidal_momentum_bias(&self) -> &Vector6<f64> {
        &self.centroidal_bias
    }

    /// `J̇_c q̇` of the last centroidal call given `q̇`.
    pub fn com_bias_acceleration(&self) -> &Vector3<f64> {
        &self.com_bias
    }

    /// World rotation of body `k` after forward kinematics.
    ///
    /// # Panics
    /// If `k ≥ nv` (bodies are numbered as the velocity coordinates).
    pub fn body_rotation(&self, k: usize) -> &Matrix3<f64> {
        &self.rot[k]
    }

    /// World position of body `k`'s origin after forward kinematics.
    ///
    /// # Panics
    /// If `k ≥ nv` (bodies are numbered as the velocity coordinates).
    pub fn body_position(&self, k: usize) -> &Vector3<f64> {
        &self.pos[k]
    }

    /// Twist `(ω, v₀)` of body `k` after an algorithm that takes `q̇`.
    ///
    /// # Panics
    /// If `k ≥ nv` (bodies are numbered as the velocity coordinates).
    pub fn body_velocity(&self, k: usize) -> &Motion {
        &self.v[k]
    }

    /// Motion subspace of velocity coordinate `k` in the world frame, `(ω, v₀)` per unit rate.
    ///
    /// # Panics
    /// If `k ≥ nv` (bodies are numbered as the velocity coordinates).
    pub fn joint_subspace(&self, k: usize) -> &Motion {
        &self.s[k]
    }
}
