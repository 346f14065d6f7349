//! The child frame of a multi-axis joint (floating, planar, spherical) from its
//! coordinates: what forward kinematics' scalar code and its vector twin both apply to a
//! multi-axis joint's first axis body.

use nalgebra::{Matrix3, Vector3};

use crate::math::spatial::Motion;
use crate::model::{Body, JointKind};

/// Pose and motion subspace of `b`, the axis body at position `pos` of a `kind` joint,
/// whose placement frame is `(m, p0)`; `q` is the whole configuration. The first axis
/// body takes the whole joint transform, the others sit at the same pose; each moves
/// along (or about) one of the child frame's axes.
#[inline]
pub(crate) fn multi_axis_pose(
    b: &Body,
    kind: JointKind,
    pos: u8,
    q: &[f64],
    m: &Matrix3<f64>,
    p0: &Vector3<f64>,
) -> (Matrix3<f64>, Vector3<f64>, Motion) {
    let (rot, p) = if pos == 0 {
        let (r, t) = joint_local(kind, &q[b.q_index..b.q_index + kind.nq()]);
        (m * r, p0 + m * t)
    } else {
        (*m, *p0)
    };
    let a: Vector3<f64> = rot.column(b.axis as usize).into();
    let s = if b.prismatic {
        Motion {
            w: Vector3::zeros(),
            v: a,
        }
    } else {
        Motion {
            w: a,
            v: p.cross(&a),
        }
    };
    (rot, p, s)
}

/// The child frame of a floating (`[x, y, z, qx, qy, qz, qw]`), planar
/// (`[x, y, cos θ, sin θ]`) or spherical (`[qx, qy, qz, qw]`) joint in its placement
/// frame: `(R, t)`, the child at `p0 + m t` rotated by `m R` for a placement `(m, p0)`.
/// The quaternion and the (cos, sin) pair are normalized (`Model::check_q` keeps them
/// near unit length).
#[inline]
pub(crate) fn joint_local(kind: JointKind, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    match kind {
        JointKind::Floating => (
            quaternion_rotation(&q[3..7]),
            Vector3::new(q[0], q[1], q[2]),
        ),
        JointKind::Spherical => (quaternion_rotation(q), Vector3::zeros()),
        _ => {
            let (c, s) = crate::math::spatial::unit_pair(q[2], q[3]);
            let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            (r, Vector3::new(q[0], q[1], 0.0))
        }
    }
}

/// The rotation matrix of the quaternion `[qx, qy, qz, qw]`, normalized: the usual
/// products scaled by `2/|q|²` (one division, no square root; the same rotation as
/// normalizing first).
#[inline]
fn quaternion_rotation(q: &[f64]) -> Matrix3<f64> {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let s = 2.0 / (x * x + y * y + z * z + w * w);
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let (xx, xy, xz) = (x * xs, x * ys, x * zs);
    let (yy, yz, zz) = (y * ys, y * zs, z * zs);
    Matrix3::new(
        1.0 - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - (xx + yy),
    )
}
