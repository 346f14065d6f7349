//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, §5.3), in world
//! coordinates, and the split of the joint-space equation of motion
//! `A(q) q̈ + b(q, q̇) + g(q) = Γ` (paper §2).

#[cfg(target_arch = "x86_64")]
mod avx2;
pub(crate) mod x4;

use nalgebra::DVector;

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::{fk_inertias_unchecked, fk_unchecked};
use crate::error::{check_vector, Result};
use crate::math::spatial::{Force, Motion};
use crate::model::{Model, NO_PARENT};

/// The inner RNEA sweep on kinematics already in `data`; `v`/`a` of `None` are zero.
/// The one dispatch point between the vector kernel and the scalar code.
#[inline]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
pub(crate) fn rnea_sweep(
    model: &Model,
    data: &mut Data,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    with_gravity: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        debug_assert!(v.is_none_or(|v| v.len() == model.dof()));
        debug_assert!(a.is_none_or(|a| a.len() == model.dof()));
        // SAFETY: `vector_kernels` checked AVX2 and FMA; every caller checked the
        // lengths of `v` and `a`.
        unsafe { avx2::rnea_sweep(model, data, v, a, with_gravity) };
        return;
    }
    rnea_sweep_scalar(model, data, v, a, with_gravity)
}

/// The scalar sweep whatever the CPU (the vector kernel's reference).
pub(crate) fn rnea_sweep_scalar(
    model: &Model,
    data: &mut Data,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    with_gravity: bool,
) {
    // One-axis joints only (the common case) compile without the multi-axis
    // velocity-product correction.
    if model.nq == model.bodies.len() {
        rnea_sweep_impl::<true>(model, data, v, a, with_gravity)
    } else {
        rnea_sweep_impl::<false>(model, data, v, a, with_gravity)
    }
}

#[inline(always)]
fn rnea_sweep_impl<const ONE_AXIS: bool>(
    model: &Model,
    data: &mut Data,
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    with_gravity: bool,
) {
    let base_acc = Motion {
        w: nalgebra::Vector3::zeros(),
        v: if with_gravity {
            -model.gravity
        } else {
            nalgebra::Vector3::zeros()
        },
    };
    for (k, b) in model.bodies.iter().enumerate() {
        let (vp, ap) = if b.parent == NO_PARENT {
            (Motion::zero(), base_acc)
        } else {
            (data.v[b.parent], data.a[b.parent])
        };
        let s = data.s[k];
        let (vel, mut acc) = match v {
            Some(v) => {
                let sv = s.scale(v[k]);
                let vel = vp.add(&sv);
                (vel, ap.add(&vel.cross_motion(&sv)))
            }
            None => (vp, ap),
        };
        data.v[k] = vel;
        if let (false, Some(v)) = (ONE_AXIS, v) {
            if let Some(c) = crate::algorithms::kinematics::multi_axis_correction(model, data, k, v)
            {
                acc = acc.add(&c);
            }
        }
        if let Some(a) = a {
            acc = acc.add(&s.scale(a[k]));
        }
        data.a[k] = acc;
        if b.massless {
            // No inertia, no force (the axis bodies of a multi-axis joint but its last).
            data.f[k] = Force::zero();
            continue;
        }
        let y = &data.y[k];
        let mut f = y.mul_motion(&acc);
        if v.is_some() {
            f = f.add(&vel.cross_force(&y.mul_motion(&vel)));
        }
        data.f[k] = f;
    }
    for k in (0..model.dof()).rev() {
        let f = data.f[k];
        data.tau[k] = data.s[k].dot(&f);
        if let Some(a) = a {
            // The rotor's reflected inertia (armature) acts on its joint alone.
            data.tau[k] += model.bodies[k].armature * a[k];
        }
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            data.f[p] = data.f[p].add(&f);
        }
    }
}

/// One sweep giving `b(q, q̇)` and `g(q)` separately, on kinematics and world inertias
/// already in `data`. Gravity acts on every body as the same spatial acceleration
/// `(0, −g)` when `q̇ = q̈ = 0`, so its body forces need no recursion of their own.
pub(crate) fn bias_gravity_sweep(
    model: &Model,
    data: &mut Data,
    v: &[f64],
    b_out: &mut [f64],
    g_out: &mut [f64],
) {
    let ag = Motion {
        w: nalgebra::Vector3::zeros(),
        v: -model.gravity,
    };
    for k in 0..model.bodies.len() {
        let (vel, acc) = crate::algorithms::kinematics::twist_and_bias_step(model, data, k, v);
        let y = &data.y[k];
        data.f[k] = y
            .mul_motion(&acc)
            .add(&vel.cross_force(&y.mul_motion(&vel)));
        data.fg[k] = y.mul_motion(&ag);
    }
    for k in (0..model.dof()).rev() {
        let (f, fg) = (data.f[k], data.fg[k]);
        b_out[k] = data.s[k].dot(&f);
        g_out[k] = data.s[k].dot(&fg);
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            data.f[p] = data.f[p].add(&f);
            data.fg[p] = data.fg[p].add(&fg);
        }
    }
}

/// Inverse dynamics `τ = A(q) q̈ + b(q, q̇) + g(q)` into `data.tau`.
/// No dynamic memory allocation.
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'a DVector<f64>> {
    data.check(model)?;
    let n = model.dof();
    model.check_q(q)?;
    check_vector("v", v, n)?;
    check_vector("a", a, n)?;
    fk_inertias_unchecked(model, data, q);
    rnea_sweep(model, data, Some(v), Some(a), true);
    Ok(&data.tau)
}

/// `b(q, q̇) + g(q)`: Coriolis, centrifugal and gravity forces (RNEA with `q̈ = 0`).
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<&'a DVector<f64>> {
    data.check(model)?;
    let n = model.dof();
    model.check_q(q)?;
    check_vector("v", v, n)?;
    fk_inertias_unchecked(model, data, q);
    rnea_sweep(model, data, Some(v), None, true);
    Ok(&data.tau)
}

/// `b(q, q̇)`: Coriolis and centrifugal forces alone (RNEA with `q̈ = 0`, no gravity).
pub fn bias_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<&'a DVector<f64>> {
    data.check(model)?;
    let n = model.dof();
    model.check_q(q)?;
    check_vector("v", v, n)?;
    fk_inertias_unchecked(model, data, q);
    rnea_sweep(model, data, Some(v), None, false);
    Ok(&data.tau)
}

/// `g(q)`: gravity forces (RNEA with `q̇ = q̈ = 0`); equals `∂U/∂q`, `U` the potential
/// energy.
pub fn gravity_forces<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
) -> Result<&'a DVector<f64>> {
    data.check(model)?;
    model.check_q(q)?;
    fk_inertias_unchecked(model, data, q);
    rnea_sweep(model, data, None, None, true);
    Ok(&data.tau)
}

/// Kinetic energy `Σₖ ½ mₖ |ṗ_cₖ|² + ½ ωₖᵀ I_cₖ ωₖ + ½ armatureₖ q̇ₖ²`, summed body by
/// body from the centre-of-mass velocities (an independent check of `½ q̇ᵀ A q̇`).
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<f64> {
    data.check(model)?;
    crate::algorithms::kinematics::forward_kinematics_velocity(model, data, q, v)?;
    let mut t = 0.0;
    for (k, b) in model.bodies.iter().enumerate() {
        let r = &data.rot[k];
        let c = data.pos[k] + r * b.com;
        let tw = &data.v[k];
        let vc = tw.linear_at(&c);
        let wl = r.tr_mul(&tw.w);
        t += 0.5 * b.mass * vc.norm_squared() + 0.5 * wl.dot(&(b.inertia * wl));
        t += 0.5 * b.armature * v[k] * v[k];
    }
    Ok(t)
}

/// Potential energy `U = −Σₖ mₖ gᵀ p_cₖ` in the gravity field of the model.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64> {
    data.check(model)?;
    model.check_q(q)?;
    fk_unchecked(model, data, q);
    let mut u = 0.0;
    for (k, b) in model.bodies.iter().enumerate() {
        let c = data.pos[k] + data.rot[k] * b.com;
        u -= b.mass * model.gravity.dot(&c);
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vector sweep against the scalar one, on every bundled robot it runs on, from
    /// the same kinematics, with and without velocities, accelerations and gravity: τ
    /// and the body forces to 1e-13 relative.
    #[test]
    fn vector_kernel_is_the_scalar_code() {
        for (name, model, qs) in crate::testing::vector_kernel_states() {
            let n = model.dof();
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            for (seed, q) in qs.iter().enumerate() {
                let mut rng = crate::testing::XorShift(seed as u64 + 1);
                let v: Vec<f64> = (0..n).map(|_| 3.0 * rng.next_unit() - 1.5).collect();
                let a: Vec<f64> = (0..n).map(|_| 4.8 * rng.next_unit() - 2.4).collect();
                for (vv, aa, g) in [
                    (Some(&v[..]), Some(&a[..]), true),
                    (None, None, true),
                    (Some(&v[..]), None, false),
                ] {
                    fk_inertias_unchecked(&model, &mut d1, q);
                    fk_inertias_unchecked(&model, &mut d2, q);
                    rnea_sweep(&model, &mut d1, vv, aa, g);
                    rnea_sweep_scalar(&model, &mut d2, vv, aa, g);
                    let scale = d2.tau.amax().max(1.0);
                    assert!(
                        (&d1.tau - &d2.tau).amax() <= 1e-13 * scale,
                        "{name} τ, seed {seed}: {}",
                        (&d1.tau - &d2.tau).amax()
                    );
                    for k in 0..n {
                        let (f1, f2) = (&d1.f[k], &d2.f[k]);
                        let err = (f1.n - f2.n).amax().max((f1.f - f2.f).amax());
                        let s = f2.n.amax().max(f2.f.amax()).max(1.0);
                        assert!(err <= 1e-13 * s, "{name} f[{k}], seed {seed}");
                    }
                }
            }
        }
    }
}
