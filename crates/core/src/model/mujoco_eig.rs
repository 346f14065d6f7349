//! MuJoCo's principal axes of an inertia tensor (`mjuu_eig3` of `user_util.cc`, MuJoCo
//! 3.17): a Jacobi iteration on a quaternion that stops when the largest off-diagonal
//! entry is at most `max(reltol, 4e-15)` times the largest entry of the tensor, then a
//! three-step bubble sort of the moments, largest first (swapping only where they differ
//! by more than `max(reltol, 1e-12)` times that entry).
//!
//! MuJoCo stores every body inertia it derives from a full tensor (`fullinertia`, or the
//! sum of several geoms; `reltol` 0, so to rounding) and every mesh's inertia
//! (`mjCMesh::Process`, [`MESH_RELTOL`]) in this principal form: the tensor it simulates
//! for a mesh geom is [`as_mujoco_stores`] of the true one, which differs from it by up
//! to about 1e-7 relative. A loader that must agree with MuJoCo beyond that uses these.

use nalgebra::{Matrix3, Vector3};

/// `kEigEPS`: the sort's tie margin, relative to the largest entry.
const EIG_EPS: f64 = 1e-12;
/// `kEigTOL`: the smallest off-diagonal tolerance, relative to the largest entry.
const EIG_TOL: f64 = 4e-15;
/// The `reltol` of a mesh's principal axes (`mjCMesh::Process`).
pub(crate) const MESH_RELTOL: f64 = 1e-7;
/// MuJoCo's `mjEPS`.
const MJ_EPS: f64 = 1e-14;

/// `mjuu_normvec` on a quaternion: normalised unless its norm is within `mjEPS` of 1.
fn normalize(q: &mut [f64; 4]) {
    let n2: f64 = q.iter().map(|x| x * x).sum();
    if n2 < MJ_EPS {
        return;
    }
    let n = n2.sqrt();
    if (n - 1.0).abs() > MJ_EPS {
        q.iter_mut().for_each(|x| *x /= n);
    }
}

/// `mjuu_quat2mat`, row-major.
fn quat2mat(q: &[f64; 4]) -> [f64; 9] {
    if *q == [1.0, 0.0, 0.0, 0.0] {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    let (q00, q01, q02, q03) = (q[0] * q[0], q[0] * q[1], q[0] * q[2], q[0] * q[3]);
    let (q11, q12, q13) = (q[1] * q[1], q[1] * q[2], q[1] * q[3]);
    let (q22, q23, q33) = (q[2] * q[2], q[2] * q[3], q[3] * q[3]);
    [
        q00 + q11 - q22 - q33,
        2.0 * (q12 - q03),
        2.0 * (q13 + q02),
        2.0 * (q12 + q03),
        q00 - q11 + q22 - q33,
        2.0 * (q23 - q01),
        2.0 * (q13 - q02),
        2.0 * (q23 + q01),
        q00 - q11 - q22 + q33,
    ]
}

/// `mjuu_mulquat` (normalised).
fn mulquat(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let mut t = [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ];
    normalize(&mut t);
    t
}

/// Row-major 3×3 product.
fn mulmat(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    let mut r = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
    r
}

/// MuJoCo's principal moments (largest first) and principal-axes quaternion
/// `[w, x, y, z]` of the symmetric `tensor` at tolerance `reltol`: the columns of `R(q)`
/// are the axes, and `R diag(moments) Rᵀ` the tensor MuJoCo keeps.
pub(crate) fn mujoco_eig3(tensor: &Matrix3<f64>, reltol: f64) -> (Vector3<f64>, [f64; 4]) {
    let mut mat = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            mat[3 * i + j] = tensor[(i, j)];
        }
    }
    let scale = mat.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = scale * reltol.max(EIG_TOL);
    let mut quat = [1.0, 0.0, 0.0, 0.0];
    let mut eig = [0.0; 3];
    for _ in 0..500 {
        let v = quat2mat(&quat);
        let vt = [v[0], v[3], v[6], v[1], v[4], v[7], v[2], v[5], v[8]];
        let d = mulmat(&mulmat(&vt, &mat), &v);
        eig = [d[0], d[4], d[8]];
        let (rk, ck, rotk) = if d[1].abs() > d[2].abs() && d[1].abs() > d[5].abs() {
            (0, 1, 2)
        } else if d[2].abs() > d[5].abs() {
            (0, 2, 1)
        } else {
            (1, 2, 0)
        };
        let off = d[3 * rk + ck];
        if off.abs() <= tol {
            break;
        }
        let tau = (d[4 * ck] - d[4 * rk]) / (2.0 * off);
        let t = if tau >= 0.0 {
            1.0 / (tau + (1.0 + tau * tau).sqrt())
        } else {
            -1.0 / (-tau + (1.0 + tau * tau).sqrt())
        };
        // The rotation by h = tan(angle / 2), accurate for small angles.
        let h = t / (1.0 + (1.0 + t * t).sqrt());
        let mut r = [1.0 / (1.0 + h * h).sqrt(), 0.0, 0.0, 0.0];
        r[rotk + 1] = if rotk == 1 { h } else { -h } * r[0];
        quat = mulquat(&quat, &r);
        normalize(&mut quat);
    }
    // Bubble sort, largest first (pairs 0-1, 1-2, 0-1), turning the frame with each swap.
    let eps = scale * reltol.max(EIG_EPS);
    for j in 0..3 {
        let j1 = j % 2;
        if eig[j1] + eps < eig[j1 + 1] {
            eig.swap(j1, j1 + 1);
            let mut r = [std::f64::consts::FRAC_1_SQRT_2, 0.0, 0.0, 0.0];
            r[(j1 + 2) % 3 + 1] = r[0];
            quat = mulquat(&quat, &r);
            normalize(&mut quat);
        }
    }
    (Vector3::from(eig), quat)
}

/// The rotation of a `[w, x, y, z]` quaternion as MuJoCo turns it into a matrix.
pub(crate) fn rotation(quat: &[f64; 4]) -> Matrix3<f64> {
    let m = quat2mat(quat);
    Matrix3::from_row_slice(&m)
}

#[cfg(test)]
/// The tensor MuJoCo keeps for `tensor`: `R diag(moments) Rᵀ` of [`mujoco_eig3`].
pub(crate) fn as_mujoco_stores(tensor: &Matrix3<f64>, reltol: f64) -> Matrix3<f64> {
    let (eig, q) = mujoco_eig3(tensor, reltol);
    let r = rotation(&q);
    r * Matrix3::from_diagonal(&eig) * r.transpose()
}

#[cfg(test)]
/// The quaternion as nalgebra's unit quaternion.
pub(crate) fn unit(quat: &[f64; 4]) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        quat[0], quat[1], quat[2], quat[3],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonalises_a_rotated_tensor() {
        let r = nalgebra::UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
        let d = Vector3::new(3.0, 2.0, 1.5);
        let t = r.to_rotation_matrix().matrix()
            * Matrix3::from_diagonal(&d)
            * r.to_rotation_matrix().matrix().transpose();
        let (eig, q) = mujoco_eig3(&t, 0.0);
        assert!((eig - d).norm() < 1e-13, "{eig}");
        assert!((as_mujoco_stores(&t, 0.0) - t).norm() < 1e-14 * t.norm());
        // The mesh tolerance stops early: within it, not to rounding.
        let early = as_mujoco_stores(&t, MESH_RELTOL);
        assert!((early - t).norm() < 3.0 * MESH_RELTOL * t.norm());
        assert!((rotation(&q) - unit(&q).to_rotation_matrix().matrix()).norm() < 1e-12);
        // Sorted largest first, from any order.
        let (eig, _) = mujoco_eig3(&Matrix3::from_diagonal(&Vector3::new(1.0, 3.0, 2.0)), 0.0);
        assert_eq!(eig, Vector3::new(3.0, 2.0, 1.0));
    }

    #[test]
    fn the_tolerance_is_relative() {
        // A tiny tensor is diagonalised like a large one.
        let t = Matrix3::new(2e-10, 5e-13, 0.0, 5e-13, 1e-10, 0.0, 0.0, 0.0, 1.5e-10);
        assert!((as_mujoco_stores(&t, 0.0) - t).norm() < 1e-14 * t.norm());
        // Off-diagonal entries within reltol of the largest entry are dropped.
        let diagonal = Matrix3::from_diagonal(&Vector3::new(2e-10, 1e-10, 1.5e-10));
        let kept = as_mujoco_stores(&t, 1e-2);
        assert!((kept - diagonal).norm() < 1e-24, "{kept}");
    }
}
