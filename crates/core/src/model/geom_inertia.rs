//! The volume and inertia of the primitive solids MJCF geoms are made of, per unit
//! density, about their centre in their own frame (MJCF's size conventions: a sphere's
//! radius; a capsule's and a cylinder's radius and half-length along `z`; an
//! ellipsoid's three semi-axes; a box's three half-sides).

use nalgebra::Vector3;

/// A primitive solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Primitive {
    Sphere,
    Capsule,
    Cylinder,
    Ellipsoid,
    Box,
}

impl Primitive {
    /// The solid of MJCF geom type `name` (`None` for a mesh, plane, height field, …).
    pub fn from_mjcf(name: &str) -> Option<Primitive> {
        match name {
            "sphere" => Some(Primitive::Sphere),
            "capsule" => Some(Primitive::Capsule),
            "cylinder" => Some(Primitive::Cylinder),
            "ellipsoid" => Some(Primitive::Ellipsoid),
            "box" => Some(Primitive::Box),
            _ => None,
        }
    }
}

/// `(volume, principal moments per unit density about the centre)` of a primitive of
/// MJCF `size`.
pub(crate) fn primitive_mass_properties(kind: Primitive, size: [f64; 3]) -> (f64, Vector3<f64>) {
    use std::f64::consts::PI;
    let [a, b, c] = size;
    match kind {
        Primitive::Sphere => {
            let v = 4.0 / 3.0 * PI * a.powi(3);
            (v, Vector3::repeat(0.4 * v * a * a))
        }
        Primitive::Capsule => {
            // A cylinder of height h = 2b and two half-balls, each with its centre of
            // mass 3r/8 from its flat face.
            let (r, h) = (a, 2.0 * b);
            let vc = PI * r * r * h;
            let vs = 4.0 / 3.0 * PI * r.powi(3);
            let ix = vc * (r * r / 4.0 + h * h / 12.0)
                + vs * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0);
            let iz = vc * r * r / 2.0 + vs * 0.4 * r * r;
            (vc + vs, Vector3::new(ix, ix, iz))
        }
        Primitive::Cylinder => {
            let (r, h) = (a, 2.0 * b);
            let v = PI * r * r * h;
            let ix = v * (3.0 * r * r + h * h) / 12.0;
            (v, Vector3::new(ix, ix, v * r * r / 2.0))
        }
        Primitive::Ellipsoid => {
            let v = 4.0 / 3.0 * PI * a * b * c;
            (
                v,
                Vector3::new(
                    v * (b * b + c * c) / 5.0,
                    v * (a * a + c * c) / 5.0,
                    v * (a * a + b * b) / 5.0,
                ),
            )
        }
        Primitive::Box => {
            let v = 8.0 * a * b * c;
            (
                v,
                Vector3::new(
                    v * (b * b + c * c) / 3.0,
                    v * (a * a + c * c) / 3.0,
                    v * (a * a + b * b) / 3.0,
                ),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsule_of_no_length_is_a_sphere_and_a_box_matches_its_formula() {
        let (vs, is) = primitive_mass_properties(Primitive::Sphere, [0.3, 0.0, 0.0]);
        let (vc, ic) = primitive_mass_properties(Primitive::Capsule, [0.3, 0.0, 0.0]);
        assert!((vs - vc).abs() < 1e-15 && (is - ic).norm() < 1e-15);
        let (ve, ie) = primitive_mass_properties(Primitive::Ellipsoid, [0.3, 0.3, 0.3]);
        assert!((vs - ve).abs() < 1e-15 && (is - ie).norm() < 1e-15);
        // A 2×4×6 box: V = 48, Ixx = V (4² + 6²)/12.
        let (vb, ib) = primitive_mass_properties(Primitive::Box, [1.0, 2.0, 3.0]);
        assert_eq!(vb, 48.0);
        assert!((ib.x - 48.0 * (16.0 + 36.0) / 12.0).abs() < 1e-12);
        // A long capsule tends to its cylinder, per unit length.
        let (v1, i1) = primitive_mass_properties(Primitive::Capsule, [0.1, 1e3, 0.0]);
        let (v2, i2) = primitive_mass_properties(Primitive::Cylinder, [0.1, 1e3, 0.0]);
        assert!((v1 / v2 - 1.0).abs() < 1e-4 && (i1.x / i2.x - 1.0).abs() < 1e-3);
    }
}
