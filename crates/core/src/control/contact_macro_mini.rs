//! The macro/mini analysis of a standing robot: the operational-space inertia of a hand
//! with the feet (or other contacts) held, and Theorem 1 for it (docs/macro-mini.md,
//! "With contacts").
//!
//! Contacts `J_c q̈ + J̇_c q̇ = 0` (3 rows for a point, 6 for a surface) restrict the
//! accelerations to the null space of `J_c`; the joint-space inverse inertia seen by
//! forces there is
//!
//! ```text
//! A_c⁻¹ = A⁻¹ − A⁻¹ J_cᵀ (J_c A⁻¹ J_cᵀ)⁻¹ J_c A⁻¹ = A⁻¹ P_cᵀ,   P_c = I − J_cᵀ J̄_cᵀ,
//! ```
//!
//! (`J̄_c = A⁻¹ J_cᵀ Λ_cc`, `Λ_cc = (J_c A⁻¹ J_cᵀ)⁻¹`), the top-left block of the inverse
//! of the KKT matrix `[[A, J_cᵀ], [J_c, 0]]`. The contact-consistent operational-space
//! inertia of the task `J` is `Λ_c = (J A_c⁻¹ Jᵀ)⁻¹` (Sentis and Khatib's whole-body
//! inertia). Splitting the coordinates into the mini (the subtree of its first joint,
//! `A₂₂ = A_m` by Eq. 3) and the macro (everything else, the contacts on it):
//!
//! ```text
//! Λ_c⁻¹ = Λ_m⁻¹ + Λ̄_C,   Λ_m⁻¹ = J_m A₂₂⁻¹ J_mᵀ,   Λ̄_C = J (A_c⁻¹ − diag(0, A₂₂⁻¹)) Jᵀ,
//! ```
//!
//! Eq. 5 with `A⁻¹` replaced by `A_c⁻¹`. When no contact Jacobian involves a mini
//! coordinate, `A_c⁻¹ − diag(0, A₂₂⁻¹)` is positive semidefinite (`A_c⁻¹ = Z (ZᵀAZ)⁻¹ Zᵀ`
//! with `Z = diag(Z_M, I)` spanning the null space of `J_c`, and the inverse of a
//! positive definite matrix minus its lower-right block's inverse is semidefinite), so
//! Theorem 1 holds as in the free case: `1/(1 + ‖Λ̄_C‖ λ_k(Λ_m)) ≤ λ_k(Λ_c)/λ_k(Λ_m) ≤ 1`.
//! Holding the feet makes the macro stiffer, never lighter: `Λ_c ⪰ Λ_O`.

use nalgebra::{DMatrix, SymmetricEigen};

use super::contact::Contact;
use super::macro_mini::{mini_body, resolve_split, task_rows, Split};
use super::task::Task;
use crate::algorithms::crba::crba;
use crate::algorithms::data::Data;
use crate::algorithms::jacobian::{frame_jacobian, ReferenceFrame};
use crate::error::{Error, Result};
use crate::model::Model;

/// The results of [`ContactMacroMini::analyze`]; eigenvalues sorted largest first,
/// matrices in world axes.
#[derive(Debug, Clone)]
pub struct ContactMacroMiniAnalysis {
    /// `Λ_c = (J A_c⁻¹ Jᵀ)⁻¹`, the task's inertia with the contacts held (m × m).
    pub lambda_c: DMatrix<f64>,
    /// `Λ_O = (J A⁻¹ Jᵀ)⁻¹`, the same without contacts (m × m).
    pub lambda_o: DMatrix<f64>,
    /// `Λ_m = (J_m A₂₂⁻¹ J_mᵀ)⁻¹`, the mini's alone (m × m).
    pub lambda_m: DMatrix<f64>,
    /// `Λ̄_C = J (A_c⁻¹ − diag(0, A₂₂⁻¹)) Jᵀ` (m × m, positive semidefinite).
    pub lambda_bar_c: DMatrix<f64>,
    /// `A_c⁻¹ = A⁻¹ P_cᵀ` (n × n).
    pub a_c_inv: DMatrix<f64>,
    /// `‖Λ̄_C‖ = λ₁(Λ̄_C)`.
    pub lambda_bar_c_norm: f64,
    /// The eigenvalues of `Λ_c`.
    pub eig_c: Vec<f64>,
    /// The eigenvalues of `Λ_m`.
    pub eig_m: Vec<f64>,
    /// `λ_k(Λ_c) / λ_k(Λ_m)`.
    pub ratios: Vec<f64>,
    /// Theorem 1's lower bounds `1 / (1 + ‖Λ̄_C‖ λ_k(Λ_m))`.
    pub lower_bounds: Vec<f64>,
    /// `‖Λ_c⁻¹ − Λ_m⁻¹ − Λ̄_C‖ / ‖Λ_c⁻¹‖` (the decomposition's rounding).
    pub eq5_residual: f64,
}

/// The analysis of one task, split and set of contacts; [`ContactMacroMini::analyze`] at
/// any configuration. (An analysis, not a control-loop step: it allocates.)
#[derive(Debug, Clone)]
pub struct ContactMacroMini {
    task: Task,
    contacts: Vec<Contact>,
    /// The mini's coordinates `s..=e` (the subtree of its first joint).
    mini: (usize, usize),
    m: usize,
}

impl ContactMacroMini {
    /// The analysis of `task` (a pose or a position task on a frame the mini carries)
    /// with the mini starting at `split` and `contacts` held. Refused: no contact, a
    /// contact on the mini (its Jacobian would involve a mini coordinate, and the
    /// decomposition assumes the contacts hold the macro), a point not on the mini.
    pub fn new(model: &Model, task: Task, split: Split, contacts: Vec<Contact>) -> Result<Self> {
        task.validate(model)?;
        let m = task_rows(&task, "task")?;
        let (s, _) = resolve_split(model, &split)?;
        mini_body(model, task.point(), s)?;
        let e = model.subtree_end(s);
        if contacts.is_empty() {
            return Err(Error::InvalidState {
                what: "no contact: without contacts this is the macro/mini analysis (MacroMini)"
                    .into(),
            });
        }
        for c in &contacts {
            c.check()?;
            let frame = model
                .frames()
                .get(c.point.frame)
                .ok_or(Error::UnknownName {
                    kind: "frame",
                    name: format!("#{}", c.point.frame),
                })?;
            if let Some(b) = frame.body {
                if (s..=e).contains(&b) {
                    return Err(Error::Assumption {
                        name: c.name.clone(),
                        reason: format!(
                            "the contact is on the mini-manipulator starting at '{}': the analysis holds contacts on the macro",
                            model.velocity_name(s)
                        ),
                    });
                }
            }
        }
        Ok(Self {
            task,
            contacts,
            mini: (s, e),
            m,
        })
    }

    /// The mini's velocity coordinates (the subtree of its first joint).
    pub fn mini_coordinates(&self) -> std::ops::RangeInclusive<usize> {
        self.mini.0..=self.mini.1
    }

    /// The analysis at `q`.
    pub fn analyze(
        &self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
    ) -> Result<ContactMacroMiniAnalysis> {
        let n = model.dof();
        let a = crba(model, data, q)?.clone();
        let chol = a.clone().cholesky().ok_or_else(|| Error::Singular {
            what: "the mass matrix is not positive definite".into(),
        })?;
        let a_inv = chol.inverse();
        let mut j6 = DMatrix::zeros(6, n);
        // The contacts' rows.
        let rows: usize = self.contacts.iter().map(Contact::rows).sum();
        let mut jc = DMatrix::zeros(rows, n);
        let mut r = 0;
        for c in &self.contacts {
            frame_jacobian(
                model,
                data,
                q,
                &c.point,
                ReferenceFrame::LocalWorldAligned,
                &mut j6,
            )?;
            for i in 0..c.rows() {
                jc.row_mut(r + i).copy_from(&j6.row(i));
            }
            r += c.rows();
        }
        frame_jacobian(
            model,
            data,
            q,
            self.task.point(),
            ReferenceFrame::LocalWorldAligned,
            &mut j6,
        )?;
        let mut j = DMatrix::zeros(self.m, n);
        for (i, &row) in self.task.selected_rows().iter().take(self.m).enumerate() {
            j.row_mut(i).copy_from(&j6.row(row));
        }
        // A_c⁻¹ = A⁻¹ − A⁻¹J_cᵀ (J_c A⁻¹ J_cᵀ)⁻¹ J_c A⁻¹.
        let y = &a_inv * jc.transpose();
        let lcc_inv = &jc * &y;
        let lcc = lcc_inv.clone().cholesky().ok_or_else(|| Error::Singular {
            what: "the contacts' constraints are dependent (J_c A⁻¹ J_cᵀ is singular): two contacts hold the same motion".into(),
        })?;
        let a_c_inv = &a_inv - &y * lcc.solve(&y.transpose());
        let (s, e) = self.mini;
        let nm = e - s + 1;
        let a22 = a.view((s, s), (nm, nm)).into_owned();
        let a22_inv = a22.cholesky().ok_or_else(|| Error::Singular {
            what: "the mini's mass matrix A₂₂ is not positive definite".into(),
        })?;
        let jm = j.columns(s, nm).into_owned();
        let lm_inv = &jm * a22_inv.solve(&jm.transpose());
        let lc_inv = &j * &a_c_inv * j.transpose();
        let lo_inv = &j * &a_inv * j.transpose();
        // Λ̄_C from its definition (Eq. 5's check below compares it with Λ_c⁻¹ − Λ_m⁻¹).
        let mut a_bar_c = a_c_inv.clone();
        let a22_inverse = a22_inv.inverse();
        for c in 0..nm {
            for r in 0..nm {
                a_bar_c[(s + r, s + c)] -= a22_inverse[(r, c)];
            }
        }
        let lambda_bar_c = &j * &a_bar_c * j.transpose();
        let inv = |x: &DMatrix<f64>, what: &str| -> Result<DMatrix<f64>> {
            x.clone()
                .cholesky()
                .map(|c| c.inverse())
                .ok_or_else(|| Error::Singular {
                    what: format!("{what} is singular at this configuration"),
                })
        };
        let lambda_c = inv(&lc_inv, "the task with the contacts held (J A_c⁻¹ Jᵀ)")?;
        let lambda_o = inv(&lo_inv, "the task (J A⁻¹ Jᵀ)")?;
        let lambda_m = inv(&lm_inv, "the mini's task (J_m A₂₂⁻¹ J_mᵀ)")?;
        let eig = |x: &DMatrix<f64>| {
            let mut v: Vec<f64> = SymmetricEigen::new(x.clone())
                .eigenvalues
                .iter()
                .copied()
                .collect();
            v.sort_by(|a, b| b.total_cmp(a));
            v
        };
        let eig_c = eig(&lambda_c);
        let eig_m = eig(&lambda_m);
        let norm = eig(&lambda_bar_c)[0].max(0.0);
        let ratios = eig_c.iter().zip(&eig_m).map(|(c, m)| c / m).collect();
        let lower_bounds = eig_m.iter().map(|m| 1.0 / (1.0 + norm * m)).collect();
        // Eq. 5 with contacts: Λ_c⁻¹ = Λ_m⁻¹ + Λ̄_C.
        let eq5 = (&lc_inv - &lm_inv - &lambda_bar_c).amax() / lc_inv.amax();
        Ok(ContactMacroMiniAnalysis {
            lambda_c,
            lambda_o,
            lambda_m,
            lambda_bar_c,
            a_c_inv,
            lambda_bar_c_norm: norm,
            eig_c,
            eig_m,
            ratios,
            lower_bounds,
            eq5_residual: eq5,
        })
    }
}
