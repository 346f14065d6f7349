//! The mass properties of MuJoCo's primitive geoms, as `mjCGeom::GetVolume` and
//! `mjCGeom::SetInertia` (`user_objects.cc`) compute them: the volume (or, for a shell,
//! the surface area) and the principal moments of inertia about the geom's centre in its
//! own axes, for unit density — multiply both by the density, or the moments by
//! `mass / volume` where the geom gives its mass.
//!
//! Sizes are MuJoCo's: half sizes. A sphere's `[r]`; a capsule's and a cylinder's
//! `[r, half-length]` along z; an ellipsoid's and a box's three semi-axes. A geom given by
//! `fromto` is converted by the caller (its frame at the midpoint, z along the segment,
//! half the length in `size[1]`, or in `size[2]` for a box or ellipsoid whose `size[1]`
//! becomes `size[0]`).

use nalgebra::Vector3;

/// The primitive geom types that carry mass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Primitive {
    /// `type="sphere"`, size `[r]`.
    Sphere,
    /// `type="capsule"`, size `[r, half-length]`: a cylinder with hemispherical caps.
    Capsule,
    /// `type="cylinder"`, size `[r, half-length]`.
    Cylinder,
    /// `type="ellipsoid"`, size `[a, b, c]`.
    Ellipsoid,
    /// `type="box"`, size: the half edges.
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

/// Whether the mass fills the volume or is spread over the surface (`shellinertia`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) enum GeomInertia {
    /// The volume (MuJoCo's default).
    #[default]
    Volume,
    /// A thin shell.
    Shell,
}

#[cfg(test)]
/// The volume and the principal moments about the centre, for unit density, of a solid
/// primitive (MuJoCo's default, `shellinertia="false"`).
pub(crate) fn primitive_mass_properties(kind: Primitive, size: [f64; 3]) -> (f64, Vector3<f64>) {
    primitive_mass_properties_of(kind, size, GeomInertia::Volume)
}

/// The volume (the area for a shell) and the principal moments about the centre, for
/// unit density, of a solid or shell primitive; MuJoCo's formulas, term for term.
pub(crate) fn primitive_mass_properties_of(
    kind: Primitive,
    size: [f64; 3],
    inertia: GeomInertia,
) -> (f64, Vector3<f64>) {
    use std::f64::consts::PI;
    let v = volume(kind, size, inertia);
    // `mass_` of MuJoCo at unit density.
    let mass = v;
    let [s0, s1, s2] = size;
    let i = match (kind, inertia) {
        (Primitive::Sphere, GeomInertia::Volume) => Vector3::repeat(2.0 * mass * s0 * s0 / 5.0),
        (Primitive::Sphere, GeomInertia::Shell) => Vector3::repeat(2.0 * mass * s0 * s0 / 3.0),
        (Primitive::Capsule, GeomInertia::Volume) => {
            let (r, height) = (s0, 2.0 * s1);
            let sphere_mass = mass * 4.0 * r / (4.0 * r + 3.0 * height);
            let cylinder_mass = mass - sphere_mass;
            let mut x = cylinder_mass * (3.0 * r * r + height * height) / 12.0;
            let mut z = cylinder_mass * r * r / 2.0;
            let sphere_inertia = 2.0 * sphere_mass * r * r / 5.0;
            x += sphere_inertia + sphere_mass * height * (3.0 * r + 2.0 * height) / 8.0;
            z += sphere_inertia;
            Vector3::new(x, x, z)
        }
        (Primitive::Capsule, GeomInertia::Shell) => {
            let (r, half, height) = (s0, s1, 2.0 * s1);
            let a_sphere = 4.0 * PI * r * r;
            let a_cylinder = 2.0 * PI * r * height;
            let sphere_mass = mass * a_sphere / (a_sphere + a_cylinder);
            let cylinder_mass = mass - sphere_mass;
            let mut x = cylinder_mass * (6.0 * r * r + height * height) / 12.0;
            let mut z = cylinder_mass * r * r;
            let sphere_inertia = 2.0 * sphere_mass * r * r / 3.0;
            let hs_com = r / 2.0;
            let hs_pos = half + hs_com;
            x += sphere_inertia + sphere_mass * (hs_pos * hs_pos - hs_com * hs_com);
            z += sphere_inertia;
            Vector3::new(x, x, z)
        }
        (Primitive::Cylinder, GeomInertia::Volume) => {
            let (r, height) = (s0, 2.0 * s1);
            let x = mass * (3.0 * r * r + height * height) / 12.0;
            Vector3::new(x, x, mass * r * r / 2.0)
        }
        (Primitive::Cylinder, GeomInertia::Shell) => {
            let (r, half, height) = (s0, s1, 2.0 * s1);
            let a_disk = PI * r * r;
            let a_cylinder = 2.0 * PI * r * height;
            let mass_disk = mass * a_disk / (2.0 * a_disk + a_cylinder);
            let mass_cylinder = mass - 2.0 * mass_disk;
            let disk_x = mass_disk * r * r / 4.0 + mass_disk * half * half;
            let disk_z = mass_disk * r * r / 2.0;
            let x = mass_cylinder * (6.0 * r * r + height * height) / 12.0 + 2.0 * disk_x;
            let z = mass_cylinder * r * r + 2.0 * disk_z;
            Vector3::new(x, x, z)
        }
        (Primitive::Ellipsoid, GeomInertia::Volume) => {
            let (q0, q1, q2) = (s0 * s0, s1 * s1, s2 * s2);
            Vector3::new(
                mass * (q1 + q2) / 5.0,
                mass * (q0 + q2) / 5.0,
                mass * (q0 + q1) / 5.0,
            )
        }
        (Primitive::Ellipsoid, GeomInertia::Shell) => {
            // MuJoCo's: a solid ellipsoid grown by 1e-6 minus the solid one, at the
            // density that gives the shell its mass.
            let (q0, q1, q2) = (s0 * s0, s1 * s1, s2 * s2);
            let eps = 1e-6;
            let va = 4.0 * PI * s0 * s1 * s2 / 3.0;
            let (ae, be, ce) = (s0 + eps, s1 + eps, s2 + eps);
            let vb = 4.0 * PI * ae * be * ce / 3.0;
            let density = mass / (vb - va);
            let (ma, mb) = (va * density, vb * density);
            Vector3::new(
                mb * (be * be + ce * ce) / 5.0 - ma * (q1 + q2) / 5.0,
                mb * (ae * ae + ce * ce) / 5.0 - ma * (q0 + q2) / 5.0,
                mb * (ae * ae + be * be) / 5.0 - ma * (q0 + q1) / 5.0,
            )
        }
        (Primitive::Box, GeomInertia::Volume) => {
            let (q0, q1, q2) = (s0 * s0, s1 * s1, s2 * s2);
            Vector3::new(
                mass * (q1 + q2) / 3.0,
                mass * (q0 + q2) / 3.0,
                mass * (q0 + q1) / 3.0,
            )
        }
        (Primitive::Box, GeomInertia::Shell) => {
            let (q0, q1, q2) = (s0 * s0, s1 * s1, s2 * s2);
            let (lx, ly, lz) = (2.0 * s0, 2.0 * s1, 2.0 * s2);
            let (a0, a1, a2) = (lx * ly, ly * lz, lz * lx);
            let total = 2.0 * (a0 + a1 + a2);
            let m0 = mass * a0 / total;
            let (ix0, iy0, iz0) = (
                m0 * ly * ly / 12.0,
                m0 * lx * lx / 12.0,
                m0 * (lx * lx + ly * ly) / 12.0,
            );
            let m1 = mass * a1 / total;
            let (ix1, iy1, iz1) = (
                m1 * (ly * ly + lz * lz) / 12.0,
                m1 * lz * lz / 12.0,
                m1 * ly * ly / 12.0,
            );
            let m2 = mass * a2 / total;
            let (ix2, iy2, iz2) = (
                m2 * lz * lz / 12.0,
                m2 * (lx * lx + lz * lz) / 12.0,
                m2 * lx * lx / 12.0,
            );
            Vector3::new(
                2.0 * (m0 * q2 + m2 * q1 + ix0 + ix1 + ix2),
                2.0 * (m0 * q2 + m1 * q0 + iy0 + iy1 + iy2),
                2.0 * (m1 * q0 + m2 * q1 + iz0 + iz1 + iz2),
            )
        }
    };
    (v, i)
}

/// MuJoCo's `GetVolume`: the volume, or the surface area of a shell (the ellipsoid's by
/// Thomsen's approximation).
fn volume(kind: Primitive, size: [f64; 3], inertia: GeomInertia) -> f64 {
    use std::f64::consts::PI;
    let [s0, s1, s2] = size;
    match (kind, inertia) {
        (Primitive::Sphere, GeomInertia::Volume) => 4.0 * PI * s0 * s0 * s0 / 3.0,
        (Primitive::Sphere, GeomInertia::Shell) => 4.0 * PI * s0 * s0,
        (Primitive::Capsule, GeomInertia::Volume) => {
            PI * (s0 * s0 * 2.0 * s1 + 4.0 * s0 * s0 * s0 / 3.0)
        }
        (Primitive::Capsule, GeomInertia::Shell) => 4.0 * PI * s0 * s0 + 2.0 * PI * s0 * 2.0 * s1,
        (Primitive::Cylinder, GeomInertia::Volume) => PI * s0 * s0 * 2.0 * s1,
        (Primitive::Cylinder, GeomInertia::Shell) => 2.0 * PI * s0 * s0 + 2.0 * PI * s0 * 2.0 * s1,
        (Primitive::Ellipsoid, GeomInertia::Volume) => 4.0 * PI * s0 * s1 * s2 / 3.0,
        (Primitive::Ellipsoid, GeomInertia::Shell) => {
            let p = 1.6075;
            let t = (s0 * s1).powf(p) + (s1 * s2).powf(p) + (s2 * s0).powf(p);
            4.0 * PI * (t / 3.0).powf(1.0 / p)
        }
        (Primitive::Box, GeomInertia::Volume) => s0 * s1 * s2 * 8.0,
        (Primitive::Box, GeomInertia::Shell) => 8.0 * (s0 * s1 + s1 * s2 + s2 * s0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() <= 1e-14 * b.norm()
    }

    #[test]
    fn solids_match_their_closed_forms() {
        let (v, i) = primitive_mass_properties(Primitive::Sphere, [0.2, 0.0, 0.0]);
        assert!((v - 4.0 / 3.0 * PI * 0.008).abs() < 1e-16);
        assert!(close(i, Vector3::repeat(0.4 * v * 0.04)));

        let (v, i) = primitive_mass_properties(Primitive::Box, [0.1, 0.2, 0.3]);
        assert!((v - 0.048).abs() < 1e-16);
        let (a, b, c) = (0.2f64, 0.4f64, 0.6f64);
        assert!(close(
            i,
            Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (v / 12.0)
        ));

        let (r, h) = (0.05, 0.3);
        let (v, i) = primitive_mass_properties(Primitive::Cylinder, [r, h / 2.0, 0.0]);
        assert!((v - PI * r * r * h).abs() < 1e-16);
        assert!(close(
            i,
            Vector3::new(
                v * (3.0 * r * r + h * h) / 12.0,
                v * (3.0 * r * r + h * h) / 12.0,
                v * r * r / 2.0
            )
        ));

        let (v, i) = primitive_mass_properties(Primitive::Ellipsoid, [0.1, 0.2, 0.3]);
        assert!((v - 4.0 / 3.0 * PI * 0.006).abs() < 1e-16);
        assert!(close(
            i,
            Vector3::new(0.04 + 0.09, 0.01 + 0.09, 0.01 + 0.04) * (v / 5.0)
        ));
    }

    #[test]
    fn capsule_is_a_cylinder_and_two_hemispheres() {
        // The exact capsule: cylinder plus two hemispheres whose centres of mass sit 3r/8
        // beyond the cylinder's ends (parallel axes from each hemisphere's own centre).
        let (r, half) = (0.04, 0.1);
        let (v, i) = primitive_mass_properties(Primitive::Capsule, [r, half, 0.0]);
        let h = 2.0 * half;
        let (mc, ms) = (PI * r * r * h, 4.0 / 3.0 * PI * r.powi(3));
        assert!((v - (mc + ms)).abs() < 1e-16);
        let iz = mc * r * r / 2.0 + 0.4 * ms * r * r;
        // A hemisphere about its own centre of mass: (2/5 − 9/64) m r², across the axis.
        let d = half + 3.0 * r / 8.0;
        let ix = mc * (3.0 * r * r + h * h) / 12.0 + ms * ((0.4 - 9.0 / 64.0) * r * r + d * d);
        assert!(close(i, Vector3::new(ix, ix, iz)), "{i} vs {ix} {iz}");
    }

    #[test]
    fn shells_match_their_closed_forms() {
        // A spherical shell: area 4πr², 2/3 m r².
        let (a, i) =
            primitive_mass_properties_of(Primitive::Sphere, [0.3, 0.0, 0.0], GeomInertia::Shell);
        assert!((a - 4.0 * PI * 0.09).abs() < 1e-15);
        assert!(close(i, Vector3::repeat(2.0 / 3.0 * a * 0.09)));
        // A cube's shell: each face a plate, by hand.
        let (a, i) =
            primitive_mass_properties_of(Primitive::Box, [0.5, 0.5, 0.5], GeomInertia::Shell);
        assert!((a - 6.0).abs() < 1e-15);
        let want = 2.0 * (1.0 / 6.0) + 4.0 * (1.0 / 12.0 + 0.25);
        assert!(close(i, Vector3::repeat(want)));
        // A closed cylinder: the side (2πrh, m(r²/2 + h²/12) across, m r² along) and two
        // disks (πr², m r²/4 + m (h/2)² across, m r²/2 along).
        let (r, h) = (0.1, 0.4);
        let (a, i) = primitive_mass_properties_of(
            Primitive::Cylinder,
            [r, h / 2.0, 0.0],
            GeomInertia::Shell,
        );
        let (side, disk) = (2.0 * PI * r * h, PI * r * r);
        assert!((a - (side + 2.0 * disk)).abs() < 1e-15);
        let ix = side * (r * r / 2.0 + h * h / 12.0) + 2.0 * disk * (r * r / 4.0 + h * h / 4.0);
        let iz = side * r * r + 2.0 * disk * r * r / 2.0;
        assert!(close(i, Vector3::new(ix, ix, iz)));
        // A spherical ellipsoid's shell is the sphere's to O(1e-6 / r), MuJoCo's growth step.
        let (a, i) =
            primitive_mass_properties_of(Primitive::Ellipsoid, [0.3, 0.3, 0.3], GeomInertia::Shell);
        assert!((a - 4.0 * PI * 0.09).abs() < 1e-12);
        assert!((i - Vector3::repeat(2.0 / 3.0 * a * 0.09)).norm() < 1e-5 * i.norm());
        // A capsule shell: the cylinder side and a sphere split at the ends, by hand.
        let (r, half) = (0.05, 0.2);
        let (a, i) =
            primitive_mass_properties_of(Primitive::Capsule, [r, half, 0.0], GeomInertia::Shell);
        let (side, sphere) = (2.0 * PI * r * 2.0 * half, 4.0 * PI * r * r);
        assert!((a - (side + sphere)).abs() < 1e-15);
        let iz = side * r * r + sphere * 2.0 * r * r / 3.0;
        assert!((i[2] - iz).abs() < 1e-15 * iz);
        // Across: the exact hemispherical shells (centre of mass r/2 from the end).
        let d = half + r / 2.0;
        let ix = side * (r * r / 2.0 + (2.0 * half).powi(2) / 12.0)
            + sphere * ((2.0 / 3.0 - 0.25) * r * r + d * d);
        assert!((i[0] - ix).abs() < 1e-14 * ix && i[0] == i[1]);
    }

    #[test]
    fn a_capsule_of_no_length_is_a_sphere_and_a_box_matches_its_formula() {
        let (vs, is) = primitive_mass_properties(Primitive::Sphere, [0.3, 0.0, 0.0]);
        let (vc, ic) = primitive_mass_properties(Primitive::Capsule, [0.3, 0.0, 0.0]);
        assert!((vs - vc).abs() < 1e-15 && (is - ic).norm() < 1e-15);
        let (ve, ie) = primitive_mass_properties(Primitive::Ellipsoid, [0.3, 0.3, 0.3]);
        assert!((vs - ve).abs() < 1e-15 && (is - ie).norm() < 1e-15);
        assert_eq!(Primitive::from_mjcf("capsule"), Some(Primitive::Capsule));
        assert_eq!(Primitive::from_mjcf("mesh"), None);
        // A long capsule tends to its cylinder, per unit length.
        let (v1, i1) = primitive_mass_properties(Primitive::Capsule, [0.1, 1e3, 0.0]);
        let (v2, i2) = primitive_mass_properties(Primitive::Cylinder, [0.1, 1e3, 0.0]);
        assert!((v1 / v2 - 1.0).abs() < 1e-4 && (i1.x / i2.x - 1.0).abs() < 1e-3);
    }
}
