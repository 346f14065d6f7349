//! Composite-Rigid-Body Algorithm: the joint-space kinetic energy matrix `A(q)`
//! (Featherstone 2008, §6.2), with composite inertias summed in world coordinates.

use nalgebra::DMatrix;

use crate::data::Data;
use crate::error::{check_vector, Result};
use crate::kinematics::{fk_unchecked, update_inertias};
use crate::model::{Model, NO_PARENT};

/// Computes `A(q)`, the n×n joint-space kinetic energy matrix (`T = ½ q̇ᵀ A q̇`), into
/// `data.mass_matrix` with **both** triangles filled, and returns it. Also leaves the
/// forward kinematics of `q` in `data`. No dynamic memory allocation.
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> Result<&'a DMatrix<f64>> {
    check_vector("q", q, model.dof())?;
    fk_unchecked(model, data, q);
    crba_from_kinematics(model, data);
    Ok(&data.mass_matrix)
}

/// `A(q)` from the kinematics already in `data` (after [`crate::forward_kinematics`]).
pub fn crba_from_kinematics(model: &Model, data: &mut Data) {
    update_inertias(model, data);
    let n = model.dof();
    data.yc.copy_from_slice(&data.y);
    for k in (0..n).rev() {
        let p = model.bodies[k].parent;
        if p != NO_PARENT {
            let yk = data.yc[k];
            data.yc[p].add_assign(&yk);
        }
    }
    data.chol_valid = false;
    let a = &mut data.mass_matrix;
    for i in 0..n {
        // Composite-inertia force of a unit rate of joint i: F = Iᶜᵢ Sᵢ.
        let f = data.yc[i].mul_motion(&data.s[i]);
        a[(i, i)] = data.s[i].dot(&f);
        let mut j = model.bodies[i].parent;
        while j != NO_PARENT {
            let x = data.s[j].dot(&f);
            a[(i, j)] = x;
            a[(j, i)] = x;
            j = model.bodies[j].parent;
        }
    }
    // Entries between joints on different branches are structurally zero.
    for i in 0..n {
        for j in 0..i {
            if !model.is_ancestor(j, i) {
                a[(i, j)] = 0.0;
                a[(j, i)] = 0.0;
            }
        }
    }
}
