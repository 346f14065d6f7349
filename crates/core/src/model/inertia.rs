//! Mass properties: a link's inertia as URDF gives it, the checks every tensor passes
//! at load, and the exact merging of the links that fixed joints weld into one body.

use nalgebra::{Matrix3, Vector3};

use crate::error::Result;

use crate::error::invalid;

/// The largest mass of a link (kg): a thousand tonnes, far beyond any robot link, and
/// small enough that `A(q)` keeps its precision when light links ride on heavy ones.
pub const MAX_MASS: f64 = 1e6;
/// The largest entry of a link's inertia tensor (kg·m²).
pub const MAX_INERTIA: f64 = 1e6;
/// The largest distance (m) of a joint origin from its parent link's frame, of a centre
/// of mass from its link's frame, and of any link frame from the root.
pub const MAX_LENGTH: f64 = 1e4;

/// What to do with inertia tensors that are positive semidefinite but violate the
/// triangle inequality of principal moments (`I₁ + I₂ ≥ I₃`), or that have a negative
/// principal moment, which no physical body has but published URDFs do (Pinocchio
/// loads them). Negative masses and non-finite or out-of-range numbers are always refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertiaPolicy {
    /// Accept, and record a warning naming the link in [`Model::warnings`](super::Model::warnings).
    #[default]
    Warn,
    /// Refuse the model with an error naming the link.
    Refuse,
}

/// Mass properties of a link in its own frame: URDF's `<inertial>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in the link frame (kg·m²).
    pub inertia: Matrix3<f64>,
}

impl LinkInertia {
    /// A point mass at `com`.
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia: Matrix3::zeros(),
        }
    }

    /// Mass, centre of mass and inertia about the centre of mass in the link frame.
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self { mass, com, inertia }
    }

    /// URDF form: `<origin xyz rpy>` of the inertial frame and the six tensor entries
    /// in that frame. The tensor is rotated into the link frame: `R I Rᵀ`.
    pub fn from_urdf(
        mass: f64,
        xyz: Vector3<f64>,
        rpy: Vector3<f64>,
        ixx: f64,
        ixy: f64,
        ixz: f64,
        iyy: f64,
        iyz: f64,
        izz: f64,
    ) -> Self {
        let r = crate::math::spatial::rpy_to_matrix(rpy.x, rpy.y, rpy.z);
        let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        Self {
            mass,
            com: xyz,
            inertia: r * i * r.transpose(),
        }
    }

    /// The same body with mass and rotational inertia multiplied by `factor` (centre of
    /// mass unchanged): a link made of a denser or lighter material.
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            mass: self.mass * factor,
            com: self.com,
            inertia: self.inertia * factor,
        }
    }

    /// A solid box of `size` (full edge lengths) centred at `com`, axes along the link's.
    pub fn solid_box(mass: f64, com: Vector3<f64>, size: Vector3<f64>) -> Self {
        let (a, b, c) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let k = mass / 12.0;
        Self {
            mass,
            com,
            inertia: Matrix3::from_diagonal(&Vector3::new(k * (b + c), k * (a + c), k * (a + b))),
        }
    }
}

pub(crate) fn check_inertia(
    name: &str,
    li: &LinkInertia,
    policy: InertiaPolicy,
    warnings: &mut Vec<String>,
) -> Result<()> {
    if !li.mass.is_finite() || li.com.iter().any(|x| !x.is_finite()) {
        return Err(invalid(
            "link",
            name,
            "mass or centre of mass is not finite",
        ));
    }
    if li.mass < 0.0 {
        return Err(invalid("link", name, format!("negative mass {}", li.mass)));
    }
    if li.inertia.iter().any(|x| !x.is_finite()) {
        return Err(invalid("link", name, "inertia tensor is not finite"));
    }
    if li.mass > MAX_MASS {
        return Err(invalid(
            "link",
            name,
            format!(
                "mass {:e} kg is above the {MAX_MASS:e} kg a model may hold",
                li.mass
            ),
        ));
    }
    if li.inertia.abs().max() > MAX_INERTIA {
        return Err(invalid(
            "link",
            name,
            format!("an inertia entry is above the {MAX_INERTIA:e} kg·m² a model may hold"),
        ));
    }
    if li.com.abs().max() > MAX_LENGTH {
        return Err(invalid(
            "link",
            name,
            format!("centre of mass farther than {MAX_LENGTH:e} m from the link frame"),
        ));
    }
    let sym = (li.inertia - li.inertia.transpose()).abs().max();
    let scale = li.inertia.abs().max();
    if sym > 1e-9 * scale.max(1e-300) {
        return Err(invalid("link", name, "inertia tensor is not symmetric"));
    }
    let eig = nalgebra::SymmetricEigen::new(li.inertia).eigenvalues;
    let tol = 1e-12 + 1e-9 * scale;
    let (emin, emax) = (eig.min(), eig.max());
    if emin < -tol {
        // Published URDFs have these (TIAGo's antenna links: −3.5e-8 kg·m²) and Pinocchio
        // loads them; the link is kept as given, which can make `A(q)` indefinite (then
        // factorizing it reports `Error::Singular`).
        let msg = format!(
            "inertia tensor is not positive semidefinite (principal moments {:.6e}, {:.6e}, {:.6e}); kept as given",
            eig[0], eig[1], eig[2]
        );
        match policy {
            InertiaPolicy::Refuse => return Err(invalid("link", name, msg)),
            InertiaPolicy::Warn => warnings.push(format!("link '{name}': {msg}")),
        }
    }
    let sum = eig[0] + eig[1] + eig[2];
    if emax > 0.5 * sum + tol {
        let msg = format!(
            "inertia violates the triangle inequality: principal moments {:.6e}, {:.6e}, {:.6e} (largest exceeds the sum of the other two)",
            eig[0], eig[1], eig[2]
        );
        match policy {
            InertiaPolicy::Refuse => return Err(invalid("link", name, msg)),
            InertiaPolicy::Warn => warnings.push(format!("link '{name}': {msg}")),
        }
    }
    if li.mass == 0.0 && scale > 0.0 {
        warnings.push(format!(
            "link '{name}': zero mass with a nonzero rotational inertia"
        ));
    }
    Ok(())
}

/// The mass properties of one body summed link by link about the body's origin (mass,
/// first moment `h = m c`, rotational inertia about the origin; Featherstone §2.13),
/// then put back in centre-of-mass form by [`BodyInertiaSum::finish`].
#[derive(Debug, Clone, Default)]
pub(crate) struct BodyInertiaSum {
    m: f64,
    h: Vector3<f64>,
    i: Matrix3<f64>,
}

impl BodyInertiaSum {
    /// Adds a link whose frame sits at `pos`, rotated by `rot`, in the body frame.
    pub(crate) fn add(&mut self, li: &LinkInertia, rot: &Matrix3<f64>, pos: &Vector3<f64>) {
        let c = pos + rot * li.com;
        let ic = rot * li.inertia * rot.transpose();
        let si = crate::math::spatial::SpatialInertia::from_com(li.mass, &c, &ic);
        self.m += si.m;
        self.h += si.h;
        self.i += si.i;
    }

    /// `(mass, centre of mass, inertia about the centre of mass)` in the body frame
    /// (parallel-axis theorem: `I_c = I_o − m (|c|² 1 − c cᵀ)`).
    pub(crate) fn finish(&self) -> (f64, Vector3<f64>, Matrix3<f64>) {
        if self.m <= 0.0 {
            return (self.m, Vector3::zeros(), self.i);
        }
        let c = self.h / self.m;
        let cc = c.dot(&c);
        let mut ic = self.i;
        for r in 0..3 {
            for s in 0..3 {
                ic[(r, s)] += self.m * c[r] * c[s];
            }
            ic[(r, r)] -= self.m * cc;
        }
        (self.m, c, 0.5 * (ic + ic.transpose()))
    }
}
