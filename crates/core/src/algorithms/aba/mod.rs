//! Articulated-Body Algorithm: forward dynamics `q̈ = A⁻¹(Γ − b − g)` in O(n)
//! (Featherstone 2008, §7.3), with articulated inertias accumulated in world
//! coordinates so that no transform is applied between bodies.

#[cfg(target_arch = "x86_64")]
mod avx2;
pub(crate) mod x4;

use nalgebra::{DVector, Vector6};

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::fk_inertias_unchecked;
use crate::error::{check_vector, Error, Result};
use crate::math::spatial::Motion;
use crate::model::{Model, NO_PARENT};

/// The smallest articulated inertia about a joint axis accepted, relative to the largest
/// diagonal entry of the articulated inertia it is taken from (which bounds every entry:
/// the matrix is positive semi-definite). Below it the pivot is rounding, not inertia: a
/// floating base over a massless root whose first joint moves along one of the base's
/// axes has no inertia in that direction, and its pivot comes out as ±1e-14 by the
/// rounding of the sum — a sign a test against zero alone would take for the answer.
pub(crate) const SINGULAR_PIVOT: f64 = 1e-12;

/// `true` when `d` (`Sᵀ Iᴬ S` plus armature) is NaN or not above [`SINGULAR_PIVOT`]
/// times the largest diagonal entry of `ia`.
#[inline]
pub(crate) fn singular_pivot(d: f64, ia: &nalgebra::Matrix6<f64>) -> bool {
    let scale = (0..6).map(|i| ia[(i, i)]).fold(0.0, f64::max);
    d.is_nan() || d <= SINGULAR_PIVOT * scale
}

/// Forward dynamics: the joint accelerations under torques `tau` at `(q, q̇)`, into
/// `data.qdd`. Returns [`Error::Singular`] naming the joint when an articulated inertia
/// about a joint axis is not positive (a massless subtree). No dynamic memory allocation.
pub fn aba<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<&'a DVector<f64>> {
    data.check(model)?;
    let n = model.dof();
    model.check_q(q)?;
    check_vector("v", v, n)?;
    check_vector("tau", tau, n)?;
    fk_inertias_unchecked(model, data, q);
    // Pass 1: velocities, velocity-product accelerations, rigid-body bias forces.
    bias_pass(model, data, v);
    // Pass 2: articulated inertias, leaves to root.
    articulated(model, data, tau).map_err(|(k, d)| Error::Singular {
        what: format!(
            "articulated inertia about joint '{}' is {d:e} (a massless subtree?)",
            model.velocity_name(k)
        ),
    })?;
    // Pass 3: accelerations, root to leaves.
    acceleration_pass(model, data);
    Ok(&data.qdd)
}

/// ABA's pass 2 — `data.uu`, `data.dd`, `data.u` of every joint and each body's
/// articulated inertia and bias force handed to its parent — the one dispatch point
/// between the vector kernel and the scalar code. `Err((k, d))`: joint k's pivot `d`
/// is singular ([`singular_pivot`]).
#[inline]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
fn articulated(
    model: &Model,
    data: &mut Data,
    tau: &[f64],
) -> std::result::Result<(), (usize, f64)> {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        debug_assert_eq!(tau.len(), model.dof());
        // SAFETY: `vector_kernels` checked AVX2 and FMA; `aba` checked `tau`'s length.
        return unsafe { avx2::articulated_pass(model, data, tau) };
    }
    articulated_scalar(model, data, tau)
}

/// The scalar pass 2 whatever the CPU (the vector kernel's reference).
fn articulated_scalar(
    model: &Model,
    data: &mut Data,
    tau: &[f64],
) -> std::result::Result<(), (usize, f64)> {
    let n = model.dof();
    for k in (0..n).rev() {
        let s = data.s[k].to_vector6();
        let u = data.ia[k] * s;
        // The armature adds to the joint's own inertia, not to the body's.
        let d = s.dot(&u) + model.bodies[k].armature;
        if singular_pivot(d, &data.ia[k]) {
            return Err((k, d));
        }
        let uk = tau[k] - s.dot(&data.pa[k]);
        data.uu[k] = u;
        data.dd[k] = d;
        data.u[k] = uk;
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            let inv_d = 1.0 / d;
            let mut ia = data.ia[k];
            ia.ger(-inv_d, &u, &u, 1.0);
            let c = data.c[k].to_vector6();
            let pa = data.pa[k] + ia * c + u * (uk * inv_d);
            data.ia[p] += ia;
            data.pa[p] += pa;
        }
    }
    Ok(())
}

/// ABA's pass 1: the bodies' twists, velocity-product accelerations `c`, rigid-body
/// inertias `Iᴬ` and bias forces `pᴬ` (before the leaves' hand-over).
fn bias_pass(model: &Model, data: &mut Data, v: &[f64]) {
    for (k, b) in model.bodies.iter().enumerate() {
        let sv = data.s[k].scale(v[k]);
        let vel = if b.parent == NO_PARENT {
            sv
        } else {
            data.v[b.parent].add(&sv)
        };
        data.v[k] = vel;
        data.c[k] = vel.cross_motion(&sv);
        if let Some(c) = crate::algorithms::kinematics::multi_axis_correction(model, data, k, v) {
            data.c[k] = data.c[k].add(&c);
        }
        let y = &data.y[k];
        data.ia[k] = y.to_matrix6();
        data.pa[k] = vel.cross_force(&y.mul_motion(&vel)).to_vector6();
    }
}

/// ABA's pass 3: `data.qdd` and the bodies' accelerations, root to leaves.
fn acceleration_pass(model: &Model, data: &mut Data) {
    let n = model.dof();
    let base = Motion {
        w: nalgebra::Vector3::zeros(),
        v: -model.gravity,
    }
    .to_vector6();
    for k in 0..n {
        let p = model.bodies[k].parent;
        let ap: Vector6<f64> = if p == NO_PARENT {
            base
        } else {
            data.a[p].to_vector6()
        };
        let a1 = ap + data.c[k].to_vector6();
        let qdd = (data.u[k] - data.uu[k].dot(&a1)) / data.dd[k];
        data.qdd[k] = qdd;
        data.a[k] = Motion::from_vector6(&(a1 + data.s[k].to_vector6() * qdd));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vector pass 2 against the scalar one, on every bundled robot it runs on, from
    /// the same pass 1: every `u`, `d` and handed-up `Iᴬ` to 1e-12 of the largest `Iᴬ`
    /// times the largest `|Iᴬ|/d` (`Iᴬ − u uᵀ/d` cancels along `S`, and a small pivot
    /// amplifies the rounding of both paths alike: 2.5e-12 of `|Iᴬ|` on iCub), and the
    /// `q̈` of pass 3 from each to 1e-12 in the equation of motion.
    #[test]
    fn vector_kernel_is_the_scalar_code() {
        for (name, model, qs) in crate::testing::vector_kernel_states() {
            let n = model.dof();
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            for (seed, q) in qs.iter().enumerate() {
                let mut rng = crate::testing::XorShift(seed as u64 + 1);
                let v: Vec<f64> = (0..n).map(|_| 3.0 * rng.next_unit() - 1.5).collect();
                let tau: Vec<f64> = (0..n).map(|_| 48.0 * rng.next_unit() - 24.0).collect();
                for d in [&mut d1, &mut d2] {
                    fk_inertias_unchecked(&model, d, q);
                    bias_pass(&model, d, &v);
                }
                let r1 = articulated(&model, &mut d1, &tau);
                let r2 = articulated_scalar(&model, &mut d2, &tau);
                assert_eq!(r1.is_ok(), r2.is_ok(), "{name}, seed {seed}");
                if r1.is_err() {
                    continue;
                }
                let close = |a: f64, b: f64, s: f64| (a - b).abs() <= 1e-12 * s.max(1e-300);
                // Iᴬ − u uᵀ/d cancels along S: errors are relative to the largest
                // articulated inertia, times the largest |Iᴬ|/d (a small pivot d takes
                // the rounding of d into u uᵀ/d, on both paths alike).
                let kappa = (0..n).fold(1.0f64, |m, k| m.max(d2.ia[k].amax() / d2.dd[k]));
                let s = kappa * d2.ia.iter().fold(0.0f64, |m, ia| m.max(ia.amax()));
                for k in 0..n {
                    assert!(close(d1.dd[k], d2.dd[k], s), "{name} d[{k}], seed {seed}");
                    assert!((d1.uu[k] - d2.uu[k]).amax() <= 1e-12 * s, "{name} u[{k}]");
                    assert!(
                        (d1.ia[k] - d2.ia[k]).amax() <= 1e-12 * s,
                        "{name} Iᴬ[{k}], seed {seed}: {:e} of {s:e} (κ = {kappa:e})",
                        (d1.ia[k] - d2.ia[k]).amax()
                    );
                }
                // q̈ in the equation of motion, as the batch tests: A (q̈₁ − q̈₂) against
                // |A| |q̈| (near-singular configurations amplify both paths' rounding
                // alike; q̈ itself is checked against Pinocchio in `tests/pinocchio.rs`).
                acceleration_pass(&model, &mut d1);
                acceleration_pass(&model, &mut d2);
                let dq = &d1.qdd - &d2.qdd;
                crate::algorithms::crba::crba_from_inertias(&model, &mut d2);
                let a = &d2.mass_matrix;
                let lhs = (a * dq).amax();
                let rhs = a.amax() * d2.qdd.amax().max(1.0);
                assert!(
                    lhs <= 1e-12 * rhs,
                    "{name} q̈, seed {seed}: {lhs:e} of {rhs:e}"
                );
            }
        }
    }
}
