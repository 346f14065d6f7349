//! Null-space objectives `Γ₀` of the dextrous dynamic coordination (paper §4), each a
//! joint torque added before projection through `Nᵀ`:
//!
//! * **Dextrous** (Eq. 14–15): `V = k_d Σ_{i mini} (qᵢ − (q̄ᵢ + q̲ᵢ)/2)²`, `Γ = −∇V`;
//! * **Joint limits**: an artificial potential acting only within `ρ₀` of a limit,
//!   `V = ½ η (1/ρ − 1/ρ₀)²` with `ρ` the distance to the limit (Khatib 1986), continued
//!   linearly below `ρ₀/20` (and past the limit) so that its torque is bounded by
//!   `7600 η/ρ₀³` ([`BARRIER_FLOOR`]); the controller's limits
//!   ([`super::limits`]) keep the joints inside their limits as constraints instead;
//! * **Damping**: the dissipative `Γ = −k_v q̇`, for asymptotic stability of the
//!   internal motions;
//! * **Posture**: `V = ½ k_p |q − q_ref|²` over chosen joints.
//!
//! Any objective can be made **mass-weighted** ([`NullSpaceObjective::mass_weighted`]):
//! its torque becomes `A(q)·(−∇V)` (or `−k_v A q̇`), so that its gain reads as an
//! acceleration gain whatever the links' inertias — needed when a light wrist and a
//! heavy arm share one gain, and for stable discrete-time damping.

use crate::error::{check_vector, Error, Result};
use crate::model::Model;

/// A null-space objective and whether its torque is weighted by `A(q)`.
#[derive(Debug, Clone, PartialEq)]
pub struct NullSpaceObjective {
    /// The objective.
    pub kind: ObjectiveKind,
    /// `true`: the torque is `A(q)` times the plain one.
    pub mass_weighted: bool,
}

/// The objectives. Build with [`NullSpaceObjective`]'s constructors; evaluation
/// allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectiveKind {
    /// Eq. 14: attraction of the listed joints to their mid-range.
    Dextrous {
        /// `k_d`.
        gain: f64,
        /// Joint indices (the mini's).
        joints: Vec<usize>,
        /// Their coordinates' indices in `q`.
        coords: Vec<usize>,
        /// Mid-range `(q̄ + q̲)/2` of each.
        mid: Vec<f64>,
    },
    /// Repulsion from the position limits of the listed joints.
    JointLimits {
        /// `η`.
        gain: f64,
        /// Distance of influence `ρ₀` (rad or m).
        influence: f64,
        /// Joint indices.
        joints: Vec<usize>,
        /// Their coordinates' indices in `q`.
        coords: Vec<usize>,
        /// Their lower limits.
        lower: Vec<f64>,
        /// Their upper limits.
        upper: Vec<f64>,
    },
    /// `Γ = −k_v q̇`.
    Damping {
        /// `k_v`.
        gain: f64,
    },
    /// Attraction to a reference posture.
    Posture {
        /// `k_p`.
        gain: f64,
        /// Reference configuration (length `nq`; only one-axis joints are attracted).
        reference: Vec<f64>,
        /// `(velocity, configuration)` indices of the one-axis joints, and whether the
        /// joint is continuous (its error the angle between two `(cos, sin)` pairs).
        coords: Vec<(usize, usize, bool)>,
    },
}

/// The position limits of bounded one-axis velocity coordinate `k`, or an error saying
/// it has none (a continuous joint, a floating, planar or spherical axis).
pub(crate) fn bounded(model: &Model, k: usize) -> Result<(f64, f64)> {
    let j = model.velocity_joint(k);
    if !j.limits.is_bounded() {
        return Err(Error::InvalidState {
            what: format!(
                "joint #{k} ('{}', a {} joint's) has no finite position limits, so no mid-range",
                model.velocity_name(k),
                j.kind.as_str()
            ),
        });
    }
    Ok((j.limits.lower, j.limits.upper))
}

/// The fraction of the influence distance `ρ₀` below which the joint-limit potential
/// continues linearly: its torque is largest there, `η (1/ρ_f − 1/ρ₀)/ρ_f²` with
/// `ρ_f = ρ₀/20`, i.e. `7600 η/ρ₀³`, and stays so up to the limit and past it.
pub const BARRIER_FLOOR: f64 = 0.05;

/// The largest gain accepted, of a task (`K_p` in 1/s², `K_v` in 1/s: a natural
/// frequency of 10⁵ rad/s, far beyond what a 1 kHz loop can realize) or of a null-space
/// objective.
pub const MAX_GAIN: f64 = 1e10;

/// `Ok` for a finite gain in `[0, MAX_GAIN]` — of a task or of a null-space objective;
/// the error names the gain by `what()`, called only then (a good gain costs no
/// allocation, so a control step may check).
pub fn check_gain(gain: f64, what: impl FnOnce() -> String) -> Result<()> {
    if gain.is_finite() && (0.0..=MAX_GAIN).contains(&gain) {
        Ok(())
    } else {
        Err(Error::InvalidState {
            what: format!(
                "{} = {}: gains must be finite, non-negative and at most {MAX_GAIN:e}",
                what(),
                crate::error::short(gain)
            ),
        })
    }
}

/// `Ok` when no velocity index of `joints` appears twice; the error names the joint.
pub(crate) fn check_distinct(model: &Model, what: &str, joints: &[usize]) -> Result<()> {
    for (i, &k) in joints.iter().enumerate() {
        if joints[..i].contains(&k) {
            let name = if k < model.dof() {
                model.velocity_name(k).to_string()
            } else {
                format!("#{k}")
            };
            return Err(Error::InvalidState {
                what: format!("{what}: joint '{name}' is given twice"),
            });
        }
    }
    Ok(())
}

impl NullSpaceObjective {
    fn plain(kind: ObjectiveKind) -> Self {
        Self {
            kind,
            mass_weighted: false,
        }
    }

    /// The same objective with its torque weighted by `A(q)`.
    pub fn mass_weighted(mut self) -> Self {
        self.mass_weighted = true;
        self
    }

    /// `"dextrous"`, `"joint limits"`, `"damping"` or `"posture"`, with
    /// `", mass-weighted"` when it is.
    pub fn name(&self) -> String {
        let kind = match self.kind {
            ObjectiveKind::Dextrous { .. } => "dextrous",
            ObjectiveKind::JointLimits { .. } => "joint limits",
            ObjectiveKind::Damping { .. } => "damping",
            ObjectiveKind::Posture { .. } => "posture",
        };
        if self.mass_weighted {
            format!("{kind}, mass-weighted")
        } else {
            kind.to_string()
        }
    }

    /// The objective's gain (`k_d`, `η`, `k_v` or `k_p`).
    pub fn gain(&self) -> f64 {
        match self.kind {
            ObjectiveKind::Dextrous { gain, .. }
            | ObjectiveKind::JointLimits { gain, .. }
            | ObjectiveKind::Damping { gain }
            | ObjectiveKind::Posture { gain, .. } => gain,
        }
    }

    /// Sets the objective's gain.
    pub(crate) fn set_gain(&mut self, g: f64) {
        match &mut self.kind {
            ObjectiveKind::Dextrous { gain, .. }
            | ObjectiveKind::JointLimits { gain, .. }
            | ObjectiveKind::Damping { gain }
            | ObjectiveKind::Posture { gain, .. } => *gain = g,
        }
    }

    /// Eq. 14 over `joints` (indices, at least one, each once), mid-ranges from the
    /// model's limits; `gain` finite, non-negative and at most [`MAX_GAIN`].
    pub fn dextrous(model: &Model, joints: &[usize], gain: f64) -> Result<Self> {
        check_gain(gain, || "the dextrous potential's gain".into())?;
        if joints.is_empty() {
            return Err(Error::InvalidState {
                what: "the dextrous potential needs at least one joint".into(),
            });
        }
        check_distinct(model, "the dextrous potential", joints)?;
        let mut mid = Vec::with_capacity(joints.len());
        for &k in joints {
            check_index(model, k)?;
            let (lo, hi) = bounded(model, k)?;
            mid.push(0.5 * (lo + hi));
        }
        Ok(Self::plain(ObjectiveKind::Dextrous {
            gain,
            joints: joints.to_vec(),
            coords: joints.iter().map(|&k| model.q_index(k)).collect(),
            mid,
        }))
    }

    /// Joint-limit avoidance on every bounded joint of the model.
    pub fn joint_limits(model: &Model, gain: f64, influence: f64) -> Result<Self> {
        check_gain(gain, || "the joint-limit potential's gain".into())?;
        if !(influence.is_finite() && influence > 0.0) {
            return Err(Error::Dimension {
                argument: "influence",
                expected: "a positive distance".into(),
                actual: influence.to_string(),
            });
        }
        let joints: Vec<usize> = (0..model.dof())
            .filter(|&k| model.velocity_joint(k).limits.is_bounded())
            .collect();
        let lower = joints
            .iter()
            .map(|&k| model.velocity_joint(k).limits.lower)
            .collect();
        let upper = joints
            .iter()
            .map(|&k| model.velocity_joint(k).limits.upper)
            .collect();
        Ok(Self::plain(ObjectiveKind::JointLimits {
            gain,
            influence,
            coords: joints.iter().map(|&k| model.q_index(k)).collect(),
            joints,
            lower,
            upper,
        }))
    }

    /// Joint damping `−k_v q̇`.
    pub fn damping(gain: f64) -> Self {
        Self::plain(ObjectiveKind::Damping { gain })
    }

    /// Posture attraction to `reference` (a configuration, length `nq`), on the one-axis
    /// joints (a floating, planar or spherical joint is left free); a continuous joint's
    /// error is the shortest angle from the reference.
    pub fn posture(model: &Model, reference: &[f64], gain: f64) -> Result<Self> {
        check_gain(gain, || "the posture objective's gain".into())?;
        check_vector("reference", reference, model.nq())?;
        model.check_q(reference).map_err(|e| match e {
            Error::InvalidState { what } => Error::InvalidState {
                what: format!("reference: {what}"),
            },
            other => other,
        })?;
        Ok(Self::plain(ObjectiveKind::Posture {
            gain,
            coords: (0..model.dof())
                .filter(|&k| model.velocity_joint(k).kind.nv() == 1)
                .map(|k| {
                    let continuous =
                        model.velocity_joint(k).kind == crate::model::JointKind::Continuous;
                    (k, model.q_index(k), continuous)
                })
                .collect(),
            reference: reference.to_vec(),
        }))
    }

    /// The potential `V(q)` (0 for damping).
    pub fn potential(&self, q: &[f64]) -> f64 {
        match &self.kind {
            ObjectiveKind::Dextrous {
                gain, coords, mid, ..
            } => {
                gain * coords
                    .iter()
                    .zip(mid)
                    .map(|(&k, m)| (q[k] - m) * (q[k] - m))
                    .sum::<f64>()
            }
            ObjectiveKind::JointLimits {
                gain,
                influence,
                coords,
                lower,
                upper,
                ..
            } => {
                let mut v = 0.0;
                for ((&k, lo), hi) in coords.iter().zip(lower).zip(upper) {
                    for rho in [q[k] - lo, hi - q[k]] {
                        if rho < *influence {
                            let floor = BARRIER_FLOOR * influence;
                            let r = rho.max(floor);
                            let d = 1.0 / r - 1.0 / influence;
                            v += 0.5 * gain * d * d;
                            if rho < floor {
                                // The tangent continued: V(ρ_f) + V'(ρ_f)(ρ − ρ_f).
                                v += gain * d / (r * r) * (floor - rho);
                            }
                        }
                    }
                }
                v
            }
            ObjectiveKind::Damping { .. } => 0.0,
            ObjectiveKind::Posture {
                gain,
                reference,
                coords,
            } => {
                0.5 * gain
                    * coords
                        .iter()
                        .map(|&(_, i, c)| posture_error(q, reference, i, c).powi(2))
                        .sum::<f64>()
            }
        }
    }

    /// Adds this objective's plain torque to `out`: `−∇V(q)` (Eq. 15), or `−k_v q̇` for
    /// damping — before any mass weighting, which the controller applies.
    /// No dynamic memory allocation.
    pub fn add_torque(&self, q: &[f64], v: &[f64], out: &mut [f64]) {
        match &self.kind {
            ObjectiveKind::Dextrous {
                gain,
                joints,
                coords,
                mid,
            } => {
                for ((&k, &i), m) in joints.iter().zip(coords).zip(mid) {
                    out[k] -= 2.0 * gain * (q[i] - m);
                }
            }
            ObjectiveKind::JointLimits {
                gain,
                influence,
                joints,
                coords,
                lower,
                upper,
            } => {
                for (((&k, &i), lo), hi) in joints.iter().zip(coords).zip(lower).zip(upper) {
                    // dV/dρ = −η (1/ρ − 1/ρ₀)/ρ²; ρ_lo = q − lo (dρ/dq = 1),
                    // ρ_hi = hi − q (dρ/dq = −1).
                    let rho_lo = q[i] - lo;
                    if rho_lo < *influence {
                        let r = rho_lo.max(BARRIER_FLOOR * influence);
                        out[k] += gain * (1.0 / r - 1.0 / influence) / (r * r);
                    }
                    let rho_hi = hi - q[i];
                    if rho_hi < *influence {
                        let r = rho_hi.max(BARRIER_FLOOR * influence);
                        out[k] -= gain * (1.0 / r - 1.0 / influence) / (r * r);
                    }
                }
            }
            ObjectiveKind::Damping { gain } => {
                for (o, x) in out.iter_mut().zip(v) {
                    *o -= gain * x;
                }
            }
            ObjectiveKind::Posture {
                gain,
                reference,
                coords,
            } => {
                for &(k, i, c) in coords {
                    out[k] -= gain * posture_error(q, reference, i, c);
                }
            }
        }
    }
}

/// `q ⊖ reference` of one one-axis joint at configuration index `i`: the difference, or
/// for a continuous joint the angle from `(cos θ_r, sin θ_r)` to `(cos θ, sin θ)`.
#[inline]
fn posture_error(q: &[f64], reference: &[f64], i: usize, continuous: bool) -> f64 {
    if continuous {
        let (c, s, cr, sr) = (q[i], q[i + 1], reference[i], reference[i + 1]);
        (cr * s - sr * c).atan2(cr * c + sr * s)
    } else {
        q[i] - reference[i]
    }
}

fn check_index(model: &Model, k: usize) -> Result<()> {
    if k >= model.dof() {
        return Err(Error::UnknownName {
            kind: "joint",
            name: format!("#{k}"),
        });
    }
    Ok(())
}
