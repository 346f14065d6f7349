//! Articulated-Body Algorithm: forward dynamics `q̈ = A⁻¹(Γ − b − g)` in O(n)
//! (Featherstone 2008, §7.3), with articulated inertias accumulated in world
//! coordinates so that no transform is applied between bodies.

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
    // Pass 2: articulated inertias, leaves to root.
    for k in (0..n).rev() {
        let s = data.s[k].to_vector6();
        let u = data.ia[k] * s;
        // The armature adds to the joint's own inertia, not to the body's.
        let d = s.dot(&u) + model.bodies[k].armature;
        if singular_pivot(d, &data.ia[k]) {
            return Err(Error::Singular {
                what: format!(
                    "articulated inertia about joint '{}' is {d:e} (a massless subtree?)",
                    model.velocity_name(k)
                ),
            });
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
    // Pass 3: accelerations, root to leaves.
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
    Ok(&data.qdd)
}
