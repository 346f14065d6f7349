//! Centroidal quantities: the centre of mass `c` of the moving bodies, its Jacobian
//! `J_c`, the centroidal momentum matrix `A_g(q)` and the centroidal momentum `h_g`,
//! and their bias terms `J̇_c q̇`, `Ȧ_g q̇` (Orin, Goswami and Lee, *Centroidal dynamics
//! of a humanoid robot*, Auton. Robots 35, 2013; Pinocchio's `centerOfMass`,
//! `jacobianCenterOfMass`, `ccrba`, `computeCentroidalMomentum` and
//! `computeCentroidalMomentumTimeVariation`).
//!
//! The centroidal momentum `h_g = [p; L_c]` is the linear momentum `p = M ċ` of the whole
//! moving robot and its angular momentum `L_c` about the centre of mass, in world axes;
//! `h_g = A_g(q) q̇`. Column `k` of `A_g` is the momentum of a unit rate of coordinate
//! `k`: the composite inertia of body `k`'s subtree times its motion subspace,
//! `Iᶜₖ Sₖ = (n₀ₖ, fₖ)` at the world origin, shifted to the centre of mass,
//! `A_g[:, k] = [fₖ; n₀ₖ − c × fₖ]`. Its top three rows are `M J_c`.
//!
//! The mass is that of the moving bodies, [`Model::moving_mass`]: links fixed to a
//! fixed base are left out, as Pinocchio leaves out its universe body. Joint armature
//! (rotor inertia) is not momentum of a body and is not counted.

use nalgebra::{DMatrix, Vector3, Vector6};

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::{fk_inertias_unchecked, fk_unchecked, update_inertias};
use crate::error::{check_vector, Error, Result};
use crate::math::spatial::{Force, Motion};
use crate::model::{Model, NO_PARENT};

/// The centre of mass of the moving bodies in the world frame at `q` (Pinocchio's
/// `centerOfMass(model, data, q)`). Computes the forward kinematics of `q`. Errors on a
/// model without moving mass. No dynamic memory allocation.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>> {
    data.check(model)?;
    model.check_q(q)?;
    let mass = check_mass(model)?;
    fk_unchecked(model, data, q);
    let mut first = Vector3::zeros();
    for (k, b) in model.bodies.iter().enumerate() {
        first += (data.pos[k] + data.rot[k] * b.com) * b.mass;
    }
    data.com = first / mass;
    Ok(data.com)
}

/// The 3×nv Jacobian of the centre of mass, `ċ = J_c q̇`, in world axes (Pinocchio's
/// `jacobianCenterOfMass`); also leaves `c` and `A_g` in `data`
/// ([`centroidal_from_kinematics`]). No dynamic memory allocation.
pub fn com_jacobian<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> Result<&'a DMatrix<f64>> {
    from_configuration(model, data, q, None)?;
    Ok(&data.com_jacobian)
}

/// The 6×nv centroidal momentum matrix `A_g(q)`, `h_g = A_g q̇`: linear momentum rows
/// first, then the angular momentum about the centre of mass, world axes (Pinocchio's
/// `ccrba` `Ag`). No dynamic memory allocation.
pub fn centroidal_momentum_matrix<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
) -> Result<&'a DMatrix<f64>> {
    from_configuration(model, data, q, None)?;
    Ok(&data.centroidal_matrix)
}

/// The centroidal momentum `h_g = A_g(q) q̇ = [p; L_c]` (Pinocchio's
/// `computeCentroidalMomentum` `hg`), summed body by body. No dynamic memory allocation.
pub fn centroidal_momentum(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vector6<f64>> {
    from_configuration(model, data, q, Some(v))?;
    Ok(data.centroidal_momentum)
}

/// `Ȧ_g q̇`: the rate of the centroidal momentum at `q̈ = 0` without gravity, so that
/// `ḣ_g = A_g q̈ + Ȧ_g q̇` (Pinocchio's `computeCentroidalMomentumTimeVariation` `dhg`
/// at zero acceleration, equal to `dccrba`'s `dAg q̇`). No dynamic memory allocation.
pub fn centroidal_momentum_bias(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vector6<f64>> {
    from_configuration(model, data, q, Some(v))?;
    Ok(data.centroidal_bias)
}

/// `J̇_c q̇`: the acceleration of the centre of mass at `q̈ = 0` without gravity, so that
/// `c̈ = J_c q̈ + J̇_c q̇` (Pinocchio's `centerOfMass(model, data, q, v, 0)` `acom[0]`);
/// the top rows of [`centroidal_momentum_bias`] over the mass. No dynamic memory
/// allocation.
pub fn com_bias_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vector3<f64>> {
    from_configuration(model, data, q, Some(v))?;
    Ok(data.com_bias)
}

/// Every centroidal quantity from the body poses already in `data` (after
/// [`crate::forward_kinematics`] of the state, or an algorithm that runs it), for a
/// control loop that has them: `c`, `J_c` and `A_g` always; with `v = Some(q̇)` also
/// `h_g`, `Ȧ_g q̇` and `J̇_c q̇` (the body twists are computed here from `q̇`, and
/// overwrite those in `data`). Read them with [`Data::com`], [`Data::com_jacobian`],
/// [`Data::centroidal_momentum_matrix`], [`Data::centroidal_momentum`],
/// [`Data::centroidal_momentum_bias`] and [`Data::com_bias_acceleration`].
///
/// Errors on a `Data` of another model, a `v` of the wrong length or with a non-finite
/// entry, and a model without moving mass. No dynamic memory allocation.
pub fn centroidal_from_kinematics(model: &Model, data: &mut Data, v: Option<&[f64]>) -> Result<()> {
    data.check(model)?;
    if let Some(v) = v {
        check_vector("v", v, model.dof())?;
    }
    let mass = check_mass(model)?;
    update_inertias(model, data);
    centroidal_unchecked(model, data, v, mass);
    Ok(())
}

/// Forward kinematics and world inertias of `q`, then every centroidal quantity.
fn from_configuration(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>) -> Result<()> {
    data.check(model)?;
    model.check_q(q)?;
    if let Some(v) = v {
        check_vector("v", v, model.dof())?;
    }
    let mass = check_mass(model)?;
    fk_inertias_unchecked(model, data, q);
    centroidal_unchecked(model, data, v, mass);
    Ok(())
}

/// The moving mass, or an error when there is none (the centre of mass is undefined).
fn check_mass(model: &Model) -> Result<f64> {
    let mass = model.moving_mass();
    if mass > 0.0 {
        Ok(mass)
    } else {
        Err(Error::Assumption {
            name: model.name().to_string(),
            reason: "the model has no moving mass, so its centre of mass is undefined".into(),
        })
    }
}

/// The centroidal quantities from the body poses, motion subspaces and world inertias
/// in `data`; `mass` is the (positive) moving mass.
fn centroidal_unchecked(model: &Model, data: &mut Data, v: Option<&[f64]>, mass: f64) {
    let n = model.dof();
    // Composite inertias from the leaves (children have larger indices), and their sum
    // over the roots: the whole moving robot.
    data.centroidal_yc.copy_from_slice(&data.y);
    let mut total_h = Vector3::zeros();
    for k in (0..n).rev() {
        let p = model.bodies[k].parent;
        if p == NO_PARENT {
            total_h += data.centroidal_yc[k].h;
        } else {
            let y = data.centroidal_yc[k];
            data.centroidal_yc[p].add_assign(&y);
        }
    }
    let c = total_h / mass;
    data.com = c;
    let ag = data.centroidal_matrix.as_mut_slice();
    let jc = data.com_jacobian.as_mut_slice();
    for k in 0..n {
        let Force { n: n0, f } = data.centroidal_yc[k].mul_motion(&data.s[k]);
        let l = n0 - c.cross(&f);
        ag[6 * k..6 * k + 6].copy_from_slice(&[f.x, f.y, f.z, l.x, l.y, l.z]);
        let fj = f / mass;
        jc[3 * k..3 * k + 3].copy_from_slice(&[fj.x, fj.y, fj.z]);
    }
    if let Some(v) = v {
        momentum_sweep(model, data, v, mass);
    }
}

/// Body twists and accelerations at `q̈ = 0` (no gravity), and the sums of the body
/// momenta `Iₖ vₖ` and of their rates `Iₖ aₖ + vₖ ×* Iₖ vₖ` at the world origin, shifted
/// to the centre of mass `data.com`.
fn momentum_sweep(model: &Model, data: &mut Data, v: &[f64], mass: f64) {
    let mut h = Force::zero();
    let mut dh = Force::zero();
    for (k, b) in model.bodies.iter().enumerate() {
        let sv = data.s[k].scale(v[k]);
        let (vel, mut acc) = if b.parent == NO_PARENT {
            (sv, Motion::zero())
        } else {
            let vel = data.v[b.parent].add(&sv);
            (vel, data.a[b.parent].add(&vel.cross_motion(&sv)))
        };
        data.v[k] = vel;
        if let Some(c) = crate::algorithms::kinematics::multi_axis_correction(model, data, k, v) {
            acc = acc.add(&c);
        }
        data.a[k] = acc;
        let y = &data.y[k];
        let hk = y.mul_motion(&vel);
        h = h.add(&hk);
        dh = dh.add(&y.mul_motion(&acc).add(&vel.cross_force(&hk)));
    }
    let c = data.com;
    // L_c = n₀ − c × p; its rate ṅ₀ − ċ × p − c × ṗ loses ċ × p = ċ × M ċ = 0.
    let l = h.n - c.cross(&h.f);
    let dl = dh.n - c.cross(&dh.f);
    data.centroidal_momentum = Vector6::new(h.f.x, h.f.y, h.f.z, l.x, l.y, l.z);
    data.centroidal_bias = Vector6::new(dh.f.x, dh.f.y, dh.f.z, dl.x, dl.y, dl.z);
    data.com_bias = dh.f / mass;
}
