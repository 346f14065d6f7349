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
use crate::algorithms::kinematics::{
    fk_inertias_unchecked, fk_unchecked, twist_and_bias_step, update_inertias,
};
use crate::error::{check_vector, Error, Result};
use crate::math::spatial::Force;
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
        momentum_sweep(model, data, Twists::From(v), mass);
    }
}

/// Where the momentum sweep takes the body twists and their accelerations at `q̈ = 0`.
#[derive(Clone, Copy)]
enum Twists<'a> {
    /// Computed from `q̇` ([`twist_and_bias_step`]).
    From(&'a [f64]),
    /// Those in `data`, left there by a sweep of the same step (RNEA's bias sweep).
    InData,
}

/// Every centroidal quantity, the momentum and its bias included, from the world
/// inertias, twists and bias accelerations in `data` that the bias sweep of
/// [`crate::algorithms::rnea`] (`bias_gravity_sweep`) left there — a controller that has
/// run it pays neither the inertias nor the twists again. Errors on a model without
/// moving mass.
pub(crate) fn centroidal_after_bias_sweep(model: &Model, data: &mut Data) -> Result<()> {
    let mass = check_mass(model)?;
    centroidal_unchecked(model, data, None, mass);
    momentum_sweep(model, data, Twists::InData, mass);
    Ok(())
}

/// The sums of the body momenta `Iₖ vₖ` and of their rates `Iₖ aₖ + vₖ ×* Iₖ vₖ` at the
/// world origin, with the body twists and accelerations at `q̈ = 0` (no gravity) of
/// `twists`, shifted to the centre of mass `data.com`.
fn momentum_sweep(model: &Model, data: &mut Data, twists: Twists<'_>, mass: f64) {
    let mut h = Force::zero();
    let mut dh = Force::zero();
    for k in 0..model.bodies.len() {
        let (vel, acc) = match twists {
            Twists::From(v) => twist_and_bias_step(model, data, k, v),
            Twists::InData => (data.v[k], data.a[k]),
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::rnea::bias_gravity_sweep;
    use crate::testing::XorShift;

    /// The controller's entry, after the bias sweep, gives the numbers of the public one
    /// (to rounding), on every bundled robot and on a free-flyer.
    #[test]
    fn after_the_bias_sweep_equals_from_kinematics() {
        let mut rng = XorShift(4);
        let mut models: Vec<(String, Model)> = crate::testing::bundled_robots();
        let talos = format!("{}/../../robots/talos.urdf", env!("CARGO_MANIFEST_DIR"));
        let floating = crate::model::ModelBuilder::from_urdf_file(&talos)
            .unwrap()
            .base(crate::model::Base::Floating)
            .build()
            .unwrap();
        models.push(("floating talos".into(), floating));
        for (name, m) in models {
            let n = m.dof();
            let q = m.random_configuration(
                &mut <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(3),
            );
            let v: Vec<f64> = (0..n).map(|_| 2.0 * rng.next_unit() - 1.0).collect();
            let mut d1 = Data::new(&m);
            fk_inertias_unchecked(&m, &mut d1, &q);
            centroidal_from_kinematics(&m, &mut d1, Some(&v)).unwrap();
            let mut d2 = Data::new(&m);
            fk_inertias_unchecked(&m, &mut d2, &q);
            let (mut b, mut g) = (vec![0.0; n], vec![0.0; n]);
            bias_gravity_sweep(&m, &mut d2, &v, &mut b, &mut g);
            centroidal_after_bias_sweep(&m, &mut d2).unwrap();
            // The public entry remakes the world inertias with the scalar code; the
            // bias sweep's come from the vector kernel where it runs: equal to rounding.
            let close = |a: &[f64], b: &[f64], what: &str| {
                let scale = a.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                let diff = a
                    .iter()
                    .zip(b)
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                assert!(diff <= 1e-13 * scale, "{name}: {what} differs by {diff:e}");
            };
            close(
                d1.centroidal_matrix.as_slice(),
                d2.centroidal_matrix.as_slice(),
                "A_g",
            );
            close(
                d1.com_jacobian.as_slice(),
                d2.com_jacobian.as_slice(),
                "J_com",
            );
            close(
                d1.centroidal_bias.as_slice(),
                d2.centroidal_bias.as_slice(),
                "Ȧ_g q̇",
            );
            close(d1.com_bias.as_slice(), d2.com_bias.as_slice(), "J̇_com q̇");
            close(
                d1.centroidal_momentum.as_slice(),
                d2.centroidal_momentum.as_slice(),
                "h_g",
            );
        }
    }
}
