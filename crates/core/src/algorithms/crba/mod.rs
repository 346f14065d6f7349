//! Composite-Rigid-Body Algorithm: the joint-space kinetic energy matrix `A(q)`
//! (Featherstone 2008, §6.2), with composite inertias summed in world coordinates.

#[cfg(target_arch = "x86_64")]
mod avx2;
pub(crate) mod x4;

use nalgebra::DMatrix;

use crate::algorithms::data::Data;
use crate::algorithms::kinematics::{fk_inertias_unchecked, fk_unchecked};
use crate::error::Result;
use crate::math::spatial::SpatialInertia;
use crate::model::{Model, NO_PARENT};

/// Computes `A(q)`, the n×n joint-space kinetic energy matrix (`T = ½ q̇ᵀ A q̇`), into
/// `data.mass_matrix` with **both** triangles filled, and returns it. Also leaves the
/// forward kinematics of `q` in `data`. No dynamic memory allocation.
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> Result<&'a DMatrix<f64>> {
    data.check(model)?;
    Data::check_dense(model)?;
    model.check_q(q)?;
    if model.vector_kernels() {
        fk_inertias_unchecked(model, data, q);
        composite_sweep(model, data);
    } else {
        fk_unchecked(model, data, q);
        crba_impl(model, data, false);
    }
    Ok(&data.mass_matrix)
}

/// `A(q)` from the kinematics already in `data` (after [`crate::forward_kinematics`]).
///
/// Entries between joints on different branches are structural zeros: set once by
/// [`Data::new`] and never written, which is why the matrix is read-only
/// ([`Data::mass_matrix`]). Errors on a `Data` of another model.
pub fn crba_from_kinematics<'a>(model: &Model, data: &'a mut Data) -> Result<&'a DMatrix<f64>> {
    data.check(model)?;
    Data::check_dense(model)?;
    crba_impl(model, data, false);
    Ok(&data.mass_matrix)
}

/// `A(q)` reusing the world inertias `data.y` (already updated by the caller).
pub(crate) fn crba_from_inertias(model: &Model, data: &mut Data) {
    composite_sweep(model, data);
}

/// The composite-inertia sweep from the world inertias `data.y` (the one dispatch point
/// between the vector kernel and the scalar code).
#[inline]
#[allow(unsafe_code)] // the call into the vector kernel (see its SAFETY)
fn composite_sweep(model: &Model, data: &mut Data) {
    #[cfg(target_arch = "x86_64")]
    if model.vector_kernels() {
        // SAFETY: `vector_kernels` checked AVX2 and FMA.
        unsafe { avx2::crba_sweep(model, data) };
        return;
    }
    crba_impl(model, data, true);
}

/// The scalar sweep whatever the CPU (the vector kernel's reference).
#[cfg(test)]
pub(crate) fn crba_scalar_from_inertias(model: &Model, data: &mut Data) {
    crba_impl(model, data, true);
}

#[inline(always)]
fn crba_impl(model: &Model, data: &mut Data, cached_inertias: bool) {
    let n = model.dof();
    data.chol_valid = false;
    // One sweep from the leaves: body k's composite inertia is its own world inertia
    // plus what its children (all of index > k) left in yc[k]; the child k+1, visited
    // just before, hands its composite over in registers when k is its parent.
    for (y, &branch) in data.yc.iter_mut().zip(&model.branches) {
        if branch {
            *y = SpatialInertia::zero();
        }
    }
    let mut carry = SpatialInertia::zero();
    let mut carry_to = NO_PARENT;
    let a = data.mass_matrix.as_mut_slice();
    let supports = model.supports();
    for k in (0..n).rev() {
        let b = &model.bodies[k];
        let mut yc = if cached_inertias {
            data.y[k]
        } else {
            SpatialInertia::from_body(b.mass, &b.com, &b.inertia, &data.rot[k], &data.pos[k])
        };
        if model.branches[k] {
            yc.add_assign(&data.yc[k]);
        }
        if carry_to == k {
            yc.add_assign(&carry);
        }
        // Composite-inertia force of a unit rate of joint k: F = Iᶜₖ Sₖ, and
        // A[k, j] = Sⱼ · F for every joint j that supports k (column-major storage).
        let f = yc.mul_motion(&data.s[k]);
        a[k * n + k] = data.s[k].dot(&f) + b.armature;
        let support = &supports[k];
        for &j in &support[..support.len() - 1] {
            let x = data.s[j].dot(&f);
            a[j * n + k] = x;
            a[k * n + j] = x;
        }
        let p = b.parent;
        if p != NO_PARENT && p + 1 == k {
            carry = yc;
            carry_to = p;
        } else {
            carry_to = NO_PARENT;
            if p != NO_PARENT {
                data.yc[p].add_assign(&yc);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The vector sweep against the scalar one, on every bundled robot it runs on, from
    /// the same world inertias: `A` to 1e-14 relative, and exactly symmetric.
    #[test]
    fn vector_kernel_is_the_scalar_code() {
        for (name, model, qs) in crate::testing::vector_kernel_states() {
            let (mut d1, mut d2) = (Data::new(&model), Data::new(&model));
            for (seed, q) in qs.iter().enumerate() {
                fk_inertias_unchecked(&model, &mut d1, q);
                fk_inertias_unchecked(&model, &mut d2, q);
                composite_sweep(&model, &mut d1);
                crba_scalar_from_inertias(&model, &mut d2);
                let (a1, a2) = (&d1.mass_matrix, &d2.mass_matrix);
                let scale = a2.abs().max();
                assert!(
                    (a1 - a2).abs().max() <= 1e-14 * scale,
                    "{name} A, seed {seed}"
                );
                assert_eq!(a1, &a1.transpose(), "{name}: A symmetric");
            }
        }
    }
}
