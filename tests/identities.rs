//! Internal identities that any correct rigid-body dynamics must satisfy, on random
//! states of real arms, trees, random trees with prismatic joints and skew axes, and
//! floating and planar bases, ball joints (`common::identity_models`).

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, DVector, Vector3};
use opspace::spatial::rotation_log;
use opspace::*;

const SAMPLES: usize = 8;

/// `q ⊕ h·eᵢ`: a step along velocity coordinate `i` (for one-axis joints, `qᵢ + h`).
fn along(model: &Model, q: &[f64], i: usize, h: f64) -> Vec<f64> {
    let mut e = vec![0.0; model.dof()];
    e[i] = 1.0;
    model.integrate(q, &e, h).unwrap()
}

fn for_each_state(mut f: impl FnMut(&str, &Model, &mut Data, &[f64], &[f64])) {
    for (name, model) in identity_models() {
        let mut data = Data::new(&model);
        let mut r = rng(42);
        for _ in 0..SAMPLES {
            let q = model.random_configuration(&mut r);
            let v = random_vec(model.dof(), 2.0, &mut r);
            f(&name, &model, &mut data, &q, &v);
        }
    }
}

/// The models cover what the identities must hold on: one-axis joints only, free-flyers
/// (a URDF `floating` joint and `Base::Floating`), planar joints, spherical joints,
/// armature.
#[test]
fn the_models_cover_every_base_and_joint_kind() {
    let models = identity_models();
    assert!(!models.is_empty());
    let has = |f: &dyn Fn(&Model) -> bool| models.iter().any(|(_, m)| f(m));
    assert!(
        has(&|m| m.nq() == m.nv()),
        "a model with one-axis joints only"
    );
    assert!(
        has(&|m| m.root_link() == "floating_base_origin"),
        "a model on Base::Floating"
    );
    assert!(
        has(&|m| m.joints().iter().any(|j| j.kind == JointKind::Planar)),
        "a model with a planar joint"
    );
    assert!(
        has(&|m| m.joints().iter().any(|j| j.kind == JointKind::Floating)),
        "a model with a free-flyer"
    );
    assert!(
        has(&|m| m.joints().iter().any(|j| j.kind == JointKind::Spherical)),
        "a model with a spherical joint"
    );
    assert!(
        has(&|m| m.armature().any(|a| a > 0.0)),
        "a model with armature"
    );
}

#[test]
fn crba_columns_equal_rnea_with_unit_accelerations() {
    for_each_state(|name, model, data, q, v| {
        let n = model.dof();
        let a_mat = crba(model, data, q).unwrap().clone();
        let bias = rnea(model, data, q, v, &vec![0.0; n]).unwrap().clone();
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let col = rnea(model, data, q, v, &e).unwrap() - &bias;
            let err = (col - a_mat.column(i)).amax();
            assert!(
                err < 1e-10 * (1.0 + a_mat.amax()),
                "{name}: column {i} off by {err}"
            );
        }
        let asym = (&a_mat - a_mat.transpose()).amax();
        assert_eq!(asym, 0.0, "{name}: A not symmetric");
        assert!(
            a_mat.clone().cholesky().is_some(),
            "{name}: A not positive definite"
        );
    });
}

#[test]
fn half_vav_equals_kinetic_energy_of_bodies() {
    for_each_state(|name, model, data, q, v| {
        let a_mat = crba(model, data, q).unwrap().clone();
        let vv = DVector::from_column_slice(v);
        let t_crba = 0.5 * vv.dot(&(&a_mat * &vv));
        let t_bodies = kinetic_energy(model, data, q, v).unwrap();
        assert!(
            (t_crba - t_bodies).abs() < 1e-11 * (1.0 + t_bodies),
            "{name}: ½q̇ᵀAq̇ = {t_crba}, Σ bodies = {t_bodies}"
        );
    });
}

/// Position and rotation of an operational point at `q`.
fn point_pose(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    p: &OpPoint,
) -> (opspace::nalgebra::Matrix3<f64>, Vector3<f64>) {
    forward_kinematics(model, data, q).unwrap();
    op_point_position(model, data, p).unwrap()
}

#[test]
fn jacobian_equals_finite_differences_of_kinematics() {
    for_each_state(|name, model, data, q, _| {
        let n = model.dof();
        // The last frame, with an offset, is on the deepest branch walked last.
        let point = OpPoint {
            frame: model.frames().len() - 1,
            offset: Vector3::new(0.05, -0.03, 0.1),
        };
        let mut j = DMatrix::zeros(6, n);
        frame_jacobian(
            model,
            data,
            q,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut j,
        )
        .unwrap();
        let mut jl = DMatrix::zeros(6, n);
        frame_jacobian(model, data, q, &point, ReferenceFrame::Local, &mut jl).unwrap();
        let (r0, _) = point_pose(model, data, q, &point);
        let h = 1e-6;
        for i in 0..n {
            let (qp, qm) = (along(model, q, i, h), along(model, q, i, -h));
            let (rp, pp) = point_pose(model, data, &qp, &point);
            let (rm, pm) = point_pose(model, data, &qm, &point);
            let dv = (pp - pm) / (2.0 * h);
            let dw = rotation_log(&(rp * rm.transpose())) / (2.0 * h);
            for k in 0..3 {
                assert!((j[(k, i)] - dv[k]).abs() < 1e-7, "{name}: J_v[{k},{i}]");
                assert!((j[(k + 3, i)] - dw[k]).abs() < 1e-7, "{name}: J_ω[{k},{i}]");
            }
            // Local = Rᵀ · world-aligned, block by block.
            let lv = r0.transpose() * Vector3::new(j[(0, i)], j[(1, i)], j[(2, i)]);
            let lw = r0.transpose() * Vector3::new(j[(3, i)], j[(4, i)], j[(5, i)]);
            for k in 0..3 {
                assert!((jl[(k, i)] - lv[k]).abs() < 1e-12, "{name}: local J_v");
                assert!((jl[(k + 3, i)] - lw[k]).abs() < 1e-12, "{name}: local J_ω");
            }
        }
    });
}

#[test]
fn jdot_qdot_equals_finite_difference_of_jacobian_along_qdot() {
    for_each_state(|name, model, data, q, v| {
        let n = model.dof();
        let point = OpPoint {
            frame: model.frames().len() - 1,
            offset: Vector3::new(0.02, 0.04, -0.05),
        };
        let jd = frame_bias_acceleration(model, data, q, v, &point).unwrap();
        let h = 1e-6;
        let qp = model.integrate(q, v, h).unwrap();
        let qm = model.integrate(q, v, -h).unwrap();
        let mut jp = DMatrix::zeros(6, n);
        let mut jm = DMatrix::zeros(6, n);
        frame_jacobian(
            model,
            data,
            &qp,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut jp,
        )
        .unwrap();
        frame_jacobian(
            model,
            data,
            &qm,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut jm,
        )
        .unwrap();
        let fd = (jp - jm) / (2.0 * h) * DVector::from_column_slice(v);
        for k in 0..6 {
            assert!(
                (jd[k] - fd[k]).abs() < 1e-6 * (1.0 + fd[k].abs()),
                "{name}: J̇q̇[{k}] {} vs {}",
                jd[k],
                fd[k]
            );
        }
    });
}

#[test]
fn aba_equals_mass_matrix_solve_and_inverts_rnea() {
    for_each_state(|name, model, data, q, v| {
        let n = model.dof();
        let mut r = rng(7);
        let tau = random_vec(n, 10.0, &mut r);
        let qdd = aba(model, data, q, v, &tau).unwrap().clone();
        let nle = nonlinear_effects(model, data, q, v).unwrap().clone();
        let a_mat = crba(model, data, q).unwrap().clone();
        factorize(model, data).unwrap();
        let mut x = (DVector::from_column_slice(&tau) - &nle)
            .as_slice()
            .to_vec();
        solve_in_place(model, data, &mut x).unwrap();
        let dense = a_mat
            .clone()
            .cholesky()
            .unwrap()
            .solve(&(DVector::from_column_slice(&tau) - &nle));
        let scale = 1.0 + dense.amax();
        assert!(
            rel_err(qdd.as_slice(), dense.as_slice()) < 1e-9 * scale,
            "{name}: ABA vs dense solve"
        );
        assert!(
            rel_err(&x, dense.as_slice()) < 1e-9 * scale,
            "{name}: sparse LTL solve vs dense"
        );
        let back = rnea(model, data, q, v, qdd.as_slice()).unwrap();
        assert!(
            rel_err(back.as_slice(), &tau) < 1e-8,
            "{name}: RNEA(ABA(τ)) ≠ τ"
        );
    });
}

#[test]
fn sparse_factor_reproduces_mass_matrix() {
    for_each_state(|name, model, data, q, _| {
        let a_mat = crba(model, data, q).unwrap().clone();
        factorize(model, data).unwrap();
        let l = cholesky::factor_l(model, data).unwrap();
        let err = (l.transpose() * &l - &a_mat).amax();
        assert!(
            err < 1e-12 * (1.0 + a_mat.amax()),
            "{name}: LᵀL − A = {err}"
        );
        let inv = cholesky::mass_matrix_inverse(model, data).unwrap();
        let id = &a_mat * inv;
        let err = (id - DMatrix::identity(model.dof(), model.dof())).amax();
        assert!(err < 1e-9, "{name}: A A⁻¹ − I = {err}");
    });
}

#[test]
fn gravity_equals_gradient_of_potential_energy() {
    for_each_state(|name, model, data, q, _| {
        let g = gravity_forces(model, data, q).unwrap().clone();
        let h = 1e-6;
        for i in 0..model.dof() {
            let (qp, qm) = (along(model, q, i, h), along(model, q, i, -h));
            let fd = (potential_energy(model, data, &qp).unwrap()
                - potential_energy(model, data, &qm).unwrap())
                / (2.0 * h);
            assert!(
                (g[i] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                "{name}: g[{i}] {} vs ∂U/∂q {}",
                g[i],
                fd
            );
        }
    });
}

/// `b(q, q̇) = Ȧ q̇ − ½ ∂(q̇ᵀ A q̇)/∂q`: the Lagrangian form of the Coriolis and
/// centrifugal forces. Equivalent to the skew-symmetry of `Ȧ − 2C` for the Christoffel
/// `C` (no Coriolis matrix is exposed, so the identity is checked on `b` itself).
#[test]
fn bias_forces_follow_from_the_lagrangian() {
    for_each_state(|name, model, data, q, v| {
        // The Lagrangian form needs v = q̇: it does not hold for the child-frame
        // (quasi-)velocities of floating, planar and spherical joints (Boltzmann–Hamel
        // adds terms).
        if model.nq() != model.nv() {
            return;
        }
        let n = model.dof();
        let b = bias_forces(model, data, q, v).unwrap().clone();
        let vv = DVector::from_column_slice(v);
        let h = 1e-6;
        let shift = |s: f64| -> Vec<f64> { q.iter().zip(v).map(|(a, b)| a + s * b).collect() };
        let ap = crba(model, data, &shift(h)).unwrap().clone();
        let am = crba(model, data, &shift(-h)).unwrap().clone();
        let adot_v = (ap - am) / (2.0 * h) * &vv;
        for i in 0..n {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[i] += h;
            qm[i] -= h;
            let tp = vv.dot(&(crba(model, data, &qp).unwrap() * &vv));
            let tm = vv.dot(&(crba(model, data, &qm).unwrap() * &vv));
            let expected = adot_v[i] - 0.5 * (tp - tm) / (2.0 * h);
            assert!(
                (b[i] - expected).abs() < 1e-5 * (1.0 + expected.abs()),
                "{name}: b[{i}] {} vs {}",
                b[i],
                expected
            );
        }
    });
}

#[test]
fn equation_of_motion_splits_into_bias_and_gravity() {
    for_each_state(|name, model, data, q, v| {
        let b = bias_forces(model, data, q, v).unwrap().clone();
        let g = gravity_forces(model, data, q).unwrap().clone();
        let nle = nonlinear_effects(model, data, q, v).unwrap().clone();
        assert!(
            rel_err((b + g).as_slice(), nle.as_slice()) < 1e-12,
            "{name}"
        );
    });
}

#[test]
fn frames_of_fixed_links_move_with_their_body() {
    let model = robot("panda");
    let mut data = Data::new(&model);
    // panda_hand hangs on link8 / joint7 through fixed joints.
    let hand = model.frame_id("panda_hand").unwrap();
    assert_eq!(
        model.frames()[hand].body,
        Some(model.idx_v("panda_joint7").unwrap())
    );
    let q = model.mid_range();
    forward_kinematics(&model, &mut data, &q).unwrap();
    update_frame_placements(&model, &mut data).unwrap();
    let p = frame_pose(&model, &data, hand).unwrap();
    assert!((data.frame_pos[hand] - p.translation.vector).amax() < 1e-15);
}
