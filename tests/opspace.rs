//! Operational-space quantities against dense formulas, and the paper's §4 claims:
//! dynamic consistency (Eq. 12), `J̄` of Eq. 13 and its least-kinetic-energy property.

mod common;

use common::*;
use opspace::control::{InertiaBlock, OpSpace, Regularization, Task};
use opspace::nalgebra::{DMatrix, DVector};
use opspace::*;

fn arms() -> Vec<(&'static str, Model, &'static str)> {
    vec![
        ("panda", robot("panda"), "panda_hand"),
        ("ur5", robot("ur5"), "tool0"),
        ("kinova", robot("kinova"), "j2s6s200_end_effector"),
        ("xarm7", robot("xarm7"), "link7"),
        ("talos", robot("talos"), "gripper_left_base_link"),
    ]
}

struct Dense {
    a: DMatrix<f64>,
    a_inv: DMatrix<f64>,
    j: DMatrix<f64>,
}

fn dense(model: &Model, data: &mut Data, os: &OpSpace, q: &[f64]) -> Dense {
    let a = crba(model, data, q).unwrap().clone();
    let a_inv = a.clone().cholesky().unwrap().inverse();
    Dense {
        a,
        a_inv,
        j: os.jacobian().clone(),
    }
}

fn for_each(mut f: impl FnMut(&str, &Model, &mut Data, &mut OpSpace, &[f64], &[f64])) {
    for (name, model, frame) in arms() {
        let point = model.op_point(frame, [0.0, 0.0, 0.05]).unwrap();
        for task in [
            Task::pose(point),
            Task::position(point),
            Task::rows(point, &[0, 2, 4]).unwrap(),
        ] {
            let mut os = OpSpace::new(&model, task).unwrap();
            let mut data = Data::new(&model);
            let mut r = rng(11);
            let mut done = 0;
            while done < 6 {
                let q = model.random_configuration(&mut r);
                let v = random_vec(model.dof(), 1.0, &mut r);
                if os.compute(&model, &mut data, &q, &v).is_err() {
                    continue; // a rare near-singular draw
                }
                f(name, &model, &mut data, &mut os, &q, &v);
                done += 1;
            }
        }
    }
}

#[test]
fn lambda_jbar_mu_p_match_dense_formulas() {
    for_each(|name, model, data, os, q, v| {
        let lam = os.lambda().clone_owned();
        let jbar = os.jbar().clone();
        let nt = os.null_space_transpose().clone();
        let (mu, p) = (os.mu().to_vec(), os.p().to_vec());
        let jd = DVector::from_column_slice(os.jdot_qdot());
        let d = dense(model, data, os, q);
        let lam_ref = (&d.j * &d.a_inv * d.j.transpose()).try_inverse().unwrap();
        let scale = lam_ref.amax();
        assert!((&lam - &lam_ref).amax() < 1e-9 * scale, "{name}: Λ");
        let jbar_ref = &d.a_inv * d.j.transpose() * &lam_ref;
        assert!(
            (&jbar - &jbar_ref).amax() < 1e-8 * (1.0 + jbar_ref.amax()),
            "{name}: J̄"
        );
        let n = model.dof();
        let nt_ref = DMatrix::identity(n, n) - d.j.transpose() * jbar_ref.transpose();
        assert!(
            (&nt - &nt_ref).amax() < 1e-8 * (1.0 + nt_ref.amax()),
            "{name}: Nᵀ"
        );
        let b = bias_forces(model, data, q, v).unwrap().clone();
        let g = gravity_forces(model, data, q).unwrap().clone();
        let mu_ref = jbar_ref.transpose() * &b - &lam_ref * &jd;
        let p_ref = jbar_ref.transpose() * &g;
        assert!(rel_err(&mu, mu_ref.as_slice()) < 1e-8, "{name}: μ");
        assert!(rel_err(&p, p_ref.as_slice()) < 1e-8, "{name}: p");
    });
}

#[test]
fn dynamic_consistency_and_generalized_inverse_identities() {
    for_each(|name, model, data, os, q, _| {
        let (m, n) = (os.dim(), model.dof());
        let jbar = os.jbar().clone();
        let nt = os.null_space_transpose().clone();
        let lam = os.lambda().clone_owned();
        let d = dense(model, data, os, q);
        // Eq. 12: J A⁻¹ Nᵀ = 0 (the text's "Jᵀ A⁻¹" is a typo).
        let c = &d.j * &d.a_inv * &nt;
        assert!(
            c.amax() < 1e-9 * (1.0 + (&d.j * &d.a_inv).amax()),
            "{name}: J A⁻¹ Nᵀ = {}",
            c.amax()
        );
        // J J̄ = I, Nᵀ idempotent, J̄ᵀ A J̄ = Λ.
        assert!(
            (&d.j * &jbar - DMatrix::identity(m, m)).amax() < 1e-9,
            "{name}: J J̄"
        );
        assert!(
            (&nt * &nt - &nt).amax() < 1e-9 * (1.0 + nt.amax()),
            "{name}: Nᵀ²"
        );
        assert!(
            (jbar.transpose() * &d.a * &jbar - &lam).amax() < 1e-9 * lam.amax(),
            "{name}: J̄ᵀAJ̄"
        );
        // The Moore–Penrose inverse is a generalized inverse too, but not dynamically
        // consistent: J A⁻¹ (I − Jᵀ J⁺ᵀ) ≠ 0 (Theorem "3": J̄ is the unique one).
        let jp = d.j.transpose() * (&d.j * d.j.transpose()).try_inverse().unwrap();
        let ntp = DMatrix::identity(n, n) - d.j.transpose() * jp.transpose();
        let cp = &d.j * &d.a_inv * &ntp;
        if m < n {
            assert!(
                cp.amax() > 1e-3 * (&d.j * &d.a_inv).amax(),
                "{name}: pseudo-inverse unexpectedly consistent"
            );
        } else {
            // Square J: the null space is empty and both inverses are J⁻¹.
            assert!(cp.amax() < 1e-9 * (1.0 + (&d.j * &d.a_inv).amax()) && nt.amax() < 1e-8);
        }
        // Nᵀ γ without forming Nᵀ.
        let mut r = rng(3);
        let gamma = random_vec(n, 5.0, &mut r);
        let mut out = vec![0.0; n];
        os.project_null_space(&gamma, &mut out).unwrap();
        let expected = &nt * DVector::from_column_slice(&gamma);
        assert!(
            rel_err(&out, expected.as_slice()) < 1e-10,
            "{name}: project_null_space"
        );
    });
}

/// `q̇ = J̄ ẋ` has the least kinetic energy among all joint velocities with `J q̇ = ẋ`.
#[test]
fn jbar_solution_minimizes_kinetic_energy() {
    for_each(|name, model, data, os, q, _| {
        let (m, n) = (os.dim(), model.dof());
        let jbar = os.jbar().clone();
        let d = dense(model, data, os, q);
        let mut r = rng(5);
        let xd = DVector::from_vec(random_vec(m, 1.0, &mut r));
        let best = &jbar * &xd;
        let t = |qd: &DVector<f64>| 0.5 * qd.dot(&(&d.a * qd));
        let t_best = t(&best);
        // Null-space motions of J: (I − J⁺J) z.
        let jp = d.j.transpose() * (&d.j * d.j.transpose()).try_inverse().unwrap();
        let p = DMatrix::identity(n, n) - &jp * &d.j;
        for _ in 0..10 {
            let z = DVector::from_vec(random_vec(n, 1.0, &mut r));
            let other = &best + &p * z;
            assert!((&d.j * &other - &xd).amax() < 1e-9);
            assert!(
                t(&other) >= t_best - 1e-12 * t_best,
                "{name}: {} < {}",
                t(&other),
                t_best
            );
        }
        let pinv_solution = &jp * &xd;
        assert!(t(&pinv_solution) >= t_best - 1e-12 * t_best, "{name}");
    });
}

#[test]
fn pushed_mass_never_exceeds_moving_mass() {
    for_each(|name, _model, _data, os, _q, _| {
        let m = os.dim();
        let mut r = rng(8);
        for _ in 0..10 {
            let u = random_vec(m, 1.0, &mut r);
            let moving = os.effective_mass_moving_along(&u).unwrap();
            let pushed = os.effective_mass_pushed_along(&u).unwrap();
            assert!(
                pushed <= moving * (1.0 + 1e-12) && pushed > 0.0,
                "{name}: {pushed} > {moving}"
            );
            // Only the direction counts, at any length (1e-160's squares underflow).
            for s in [1e-160, 1e-290, 1e8] {
                let us: Vec<f64> = u.iter().map(|x| x * s).collect();
                let (mv, pu) = (
                    os.effective_mass_moving_along(&us).unwrap(),
                    os.effective_mass_pushed_along(&us).unwrap(),
                );
                assert!(
                    (mv - moving).abs() <= 1e-13 * moving && (pu - pushed).abs() <= 1e-13 * pushed,
                    "{name}: scaled by {s}"
                );
            }
        }
        if os.task().has_position() {
            let e = os.inertia_ellipsoid(InertiaBlock::Translational).unwrap();
            assert!(e.values[0] >= e.values[1] && e.values[1] >= e.values[2] && e.values[2] > 0.0);
            let u = e.axes.column(0);
            let mut dir = vec![0.0; m];
            dir[..3].copy_from_slice(u.as_slice());
            let along = os.effective_mass_moving_along(&dir).unwrap();
            assert!(
                (along - e.values[0]).abs() < 1e-9 * along,
                "{name}: ellipsoid axis"
            );
        }
    });
}

#[test]
fn singular_tasks_are_refused_or_regularized() {
    let model = robot("ur5");
    let point = model.op_point("tool0", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    // Elbow straight and wrist aligned: the UR5's elbow and wrist singularities.
    let q = [0.3, -1.0, 0.0, 0.4, 0.0, 0.2];
    let v = [0.0; 6];
    let mut exact = OpSpace::new(&model, Task::pose(point)).unwrap();
    let e = exact.compute(&model, &mut data, &q, &v).unwrap_err();
    assert!(
        matches!(e, Error::Singular { .. }) && e.to_string().contains("tool0"),
        "{e}"
    );
    for reg in [
        Regularization::Damped { delta: 0.05 },
        Regularization::Truncated { rel_tol: 1e-8 },
    ] {
        let mut os = OpSpace::new(&model, Task::pose(point))
            .unwrap()
            .with_regularization(reg);
        os.compute(&model, &mut data, &q, &v).unwrap();
        assert!(os.lambda().iter().all(|x| x.is_finite()), "{reg:?}");
        assert!(
            os.condition_number() > 1e8,
            "{reg:?}: cond {}",
            os.condition_number()
        );
        assert!(os.jbar().iter().all(|x| x.is_finite()));
    }
    // Away from the singularity, damping only perturbs Λ slightly.
    let q = [0.3, -1.0, 1.2, 0.4, 0.9, 0.2];
    exact.compute(&model, &mut data, &q, &v).unwrap();
    let mut damped = OpSpace::new(&model, Task::pose(point))
        .unwrap()
        .with_regularization(Regularization::Damped { delta: 1e-4 });
    damped.compute(&model, &mut data, &q, &v).unwrap();
    assert!((exact.lambda() - damped.lambda()).amax() < 1e-3 * exact.lambda().amax());
    assert!(exact.condition_number() < 1e6);
}

/// A point-mass payload `m` held at the operational point adds exactly `m·I₃` to the
/// position task's `Λ` (Woodbury: `A' = A + m J_vᵀJ_v` gives
/// `(J_v A'⁻¹ J_vᵀ)⁻¹ = Λ + m I`); detaching it gives the original model back.
#[test]
fn a_point_payload_at_the_point_adds_its_mass_to_lambda() {
    use opspace::control::{OpSpace, Task};
    use opspace::nalgebra::{Matrix3, Vector3};
    let model = robot("panda");
    let offset = Vector3::new(0.01, -0.02, 0.1);
    let m = 1.7;
    let held = model
        .with_payload("cup", "panda_hand", LinkInertia::point_mass(m, offset))
        .unwrap();
    assert_eq!(held.payload_names(), vec!["cup".to_string()]);
    assert!(held.frame_id("cup").is_ok());
    assert!((held.moving_mass() - model.moving_mass() - m).abs() < 1e-12);
    let mut r = rng(11);
    let (mut d0, mut d1) = (Data::new(&model), Data::new(&held));
    let p0 = model.op_point("panda_hand", offset.into()).unwrap();
    let p1 = held.op_point("panda_hand", offset.into()).unwrap();
    let mut o0 = OpSpace::new(&model, Task::position(p0)).unwrap();
    let mut o1 = OpSpace::new(&held, Task::position(p1)).unwrap();
    for _ in 0..10 {
        let q = model.random_configuration(&mut r);
        o0.compute_lambda(&model, &mut d0, &q).unwrap();
        o1.compute_lambda(&held, &mut d1, &q).unwrap();
        let diff = o1.lambda() - o0.lambda() - Matrix3::identity() * m;
        let scale = o0.lambda().amax().max(1.0);
        assert!(diff.amax() < 1e-8 * scale, "{}", diff.amax());
    }
    // Detached: the same A as before, to the last bit of the merge.
    let back = held.without_payload("cup").unwrap();
    let q = model.random_configuration(&mut r);
    let a0 = crba(&model, &mut d0, &q).unwrap().clone();
    let mut d2 = Data::new(&back);
    let a2 = crba(&back, &mut d2, &q).unwrap().clone();
    assert!((a0 - a2).amax() < 1e-15);
    assert!(back.payload_names().is_empty());
    // Errors name what is wrong.
    let e = held.without_payload("mug").unwrap_err().to_string();
    assert!(e.contains("unknown payload 'mug'"), "{e}");
    let e = model
        .with_payload(
            "cup",
            "nowhere",
            LinkInertia::point_mass(1.0, Vector3::zeros()),
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("nowhere"), "{e}");
    let e = held
        .with_payload(
            "cup",
            "panda_hand",
            LinkInertia::point_mass(1.0, Vector3::zeros()),
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("'cup'") && e.contains("more than once"), "{e}");
    let e = model
        .with_payload(
            "lead",
            "panda_hand",
            LinkInertia::point_mass(-1.0, Vector3::zeros()),
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("'lead'"), "{e}");
}

/// `compute_lambda` refuses the stack as singular, naming `frame`.
fn refused_by_name(
    s: &mut opspace::control::StackedOpSpace,
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame: &str,
) {
    let e = s.compute_lambda(model, data, q).unwrap_err().to_string();
    assert!(e.contains(frame) && e.contains("singular"), "{e}");
}

/// Stacked tasks: one task alone gives `OpSpace`'s numbers; Talos's two hands (m = 12)
/// give the dense `(J A⁻¹ Jᵀ)⁻¹`, with the hands coupled; `J A⁻¹ Nᵀ = 0`; a stack whose
/// rows repeat is refused unless regularized.
#[test]
fn stacked_tasks_match_the_dense_formulas() {
    use opspace::control::{OpSpace, Regularization, StackedOpSpace, Task};
    let panda = robot("panda");
    let point = panda.op_point("panda_hand", [0.0, 0.0, 0.1]).unwrap();
    let mut r = rng(31);
    let q = panda.random_configuration(&mut r);
    let v = random_vec(panda.dof(), 1.0, &mut r);
    let mut data = Data::new(&panda);
    let mut one = OpSpace::new(&panda, Task::pose(point)).unwrap();
    let mut stack = StackedOpSpace::new(&panda, &[Task::pose(point)]).unwrap();
    one.compute(&panda, &mut data, &q, &v).unwrap();
    stack.compute(&panda, &mut data, &q, &v).unwrap();
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / b.amax().max(1.0);
    assert!(close(&stack.lambda().clone_owned(), &one.lambda().clone_owned()) < 1e-12);
    assert!(close(stack.jbar(), one.jbar()) < 1e-12);
    let dn = close(stack.null_space_transpose(), one.null_space_transpose());
    assert!(dn < 1e-9, "{dn}"); // Nᵀ = I − JᵀJ̄ᵀ cancels: rounding of J̄ᵀ times ‖J‖
    for i in 0..6 {
        assert!((stack.mu()[i] - one.mu()[i]).abs() < 1e-10 * (1.0 + one.mu()[i].abs()));
        assert!((stack.p()[i] - one.p()[i]).abs() < 1e-10 * (1.0 + one.p()[i].abs()));
    }
    // Both hands of Talos.
    let talos = robot("talos");
    let left = talos.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let right = talos.op_point("gripper_right_base_link", [0.0; 3]).unwrap();
    let mut data = Data::new(&talos);
    let mut hands = StackedOpSpace::new(&talos, &[Task::pose(left), Task::pose(right)]).unwrap();
    assert_eq!(hands.dim(), 12);
    assert_eq!(hands.rows_of(1), 6..12);
    let n = talos.dof();
    let mut worst_coupling: f64 = 0.0;
    for _ in 0..5 {
        let q = talos.random_configuration(&mut r);
        let v = random_vec(n, 1.0, &mut r);
        hands.compute(&talos, &mut data, &q, &v).unwrap();
        let a = crba(&talos, &mut data, &q).unwrap().clone();
        let a_inv = a.clone().try_inverse().unwrap();
        let j = hands.jacobian().clone();
        let lam = (&j * &a_inv * j.transpose()).try_inverse().unwrap();
        assert!(
            close(&hands.lambda().clone_owned(), &lam) < 1e-8,
            "{}",
            close(&hands.lambda().clone_owned(), &lam)
        );
        // Dynamic consistency of the stacked null space.
        let leak = &j * &a_inv * hands.null_space_transpose();
        assert!(leak.amax() < 1e-9 * (&j * &a_inv).amax(), "{}", leak.amax());
        worst_coupling = worst_coupling.max(lam.view((0, 6), (6, 6)).amax() / lam.amax());
    }
    assert!(
        worst_coupling > 1e-3,
        "the hands look uncoupled: {worst_coupling}"
    );
    // The same point twice: rank 6 of 12.
    let mut twice = StackedOpSpace::new(&talos, &[Task::pose(left), Task::pose(left)]).unwrap();
    let q = talos.random_configuration(&mut r);
    refused_by_name(&mut twice, &talos, &mut data, &q, "gripper_left_base_link");
    twice
        .set_regularization(Regularization::Truncated { rel_tol: 1e-9 })
        .unwrap();
    twice.compute_lambda(&talos, &mut data, &q).unwrap();
    let l = twice.lambda().clone_owned();
    assert!(l.iter().all(|x| x.is_finite()) && (&l - l.transpose()).amax() < 1e-9 * l.amax());
    // Its pseudo-inverse: Λ Λ⁻¹ Λ = Λ.
    let back = &l * twice.lambda_inv() * &l;
    assert!((back - &l).amax() < 1e-6 * l.amax());
    twice
        .set_regularization(Regularization::Damped { delta: 1e-3 })
        .unwrap();
    twice.compute_lambda(&talos, &mut data, &q).unwrap();
    assert!(twice.lambda().iter().all(|x| x.is_finite()));
    assert!(StackedOpSpace::new(&talos, &[]).is_err());
}

/// The two routes to a stack's `Λ⁻¹` agree: extended force propagators against the
/// sparse factor (and the dense `J A⁻¹ Jᵀ`) on Talos's hands (m = 12), hands and feet
/// (m = 24), on a floating trunk, with armature, with position-only and mixed-row tasks,
/// two tasks on one body, a task on the world and a single arm; `Auto` takes one of them.
#[test]
fn stacked_lambda_routes_agree() {
    use opspace::control::{LambdaRoute, StackedOpSpace, Task};
    let mut r = rng(57);
    let talos = robot("talos");
    let floating = common::floating_talos();
    let geared = talos
        .clone()
        .with_armature(&vec![0.3; talos.dof()])
        .unwrap();
    let panda = robot("panda");
    let p = |m: &Model, f: &str| m.op_point(f, [0.02, -0.01, 0.03]).unwrap();
    let hands = |m: &Model| {
        vec![
            Task::pose(p(m, "gripper_left_base_link")),
            Task::pose(p(m, "gripper_right_base_link")),
        ]
    };
    let limbs = |m: &Model| {
        let mut t = hands(m);
        t.push(Task::pose(p(m, "leg_left_6_link")));
        t.push(Task::pose(p(m, "leg_right_6_link")));
        t
    };
    let mixed = |m: &Model| {
        vec![
            Task::position(p(m, "gripper_right_base_link")),
            Task::pose(p(m, "torso_2_link")),
            Task::rows(p(m, "arm_left_4_link"), &[1, 2, 5]).unwrap(),
            Task::position(m.op_point("arm_left_4_link", [0.1, 0.0, 0.0]).unwrap()),
            Task::position(m.op_point("base_link", [0.0; 3]).unwrap()),
            Task::pose(p(m, "gripper_left_base_link")),
        ]
    };
    let cases: Vec<(&str, &Model, Vec<Task>)> = vec![
        ("talos hands", &talos, hands(&talos)),
        ("talos hands and feet", &talos, limbs(&talos)),
        ("floating talos hands and feet", &floating, limbs(&floating)),
        ("talos with armature", &geared, limbs(&geared)),
        ("talos mixed rows", &talos, mixed(&talos)),
        ("panda", &panda, vec![Task::pose(p(&panda, "panda_hand"))]),
    ];
    for (name, model, tasks) in cases {
        let mut data = Data::new(model);
        let reg = opspace::control::Regularization::Truncated { rel_tol: 1e-12 };
        let mut sparse = StackedOpSpace::new(model, &tasks)
            .unwrap()
            .with_route(LambdaRoute::SparseFactor)
            .with_regularization(reg);
        let mut prop = StackedOpSpace::new(model, &tasks)
            .unwrap()
            .with_route(LambdaRoute::Propagators)
            .with_regularization(reg);
        assert_eq!(sparse.route(), LambdaRoute::SparseFactor);
        assert_eq!(prop.route(), LambdaRoute::Propagators);
        let auto = StackedOpSpace::new(model, &tasks).unwrap();
        let (cs, cp) = auto.route_costs();
        assert!(cs > 0.0 && cp > 0.0, "{name}: {cs} {cp}");
        let expect = if cp < cs {
            LambdaRoute::Propagators
        } else {
            LambdaRoute::SparseFactor
        };
        assert_eq!(auto.route(), expect, "{name}");
        for _ in 0..8 {
            let q = model.random_configuration(&mut r);
            sparse.compute_lambda(model, &mut data, &q).unwrap();
            prop.compute_lambda(model, &mut data, &q).unwrap();
            let (a, b) = (prop.lambda_inv(), sparse.lambda_inv());
            let err = (a - b).amax() / b.amax();
            assert!(err < 1e-12, "{name}: Λ⁻¹ routes differ by {err:e}");
            assert_eq!(a.clone_owned(), a.transpose(), "{name}: symmetric");
            assert_eq!(prop.jacobian(), sparse.jacobian(), "{name}: J");
            // And the dense J A⁻¹ Jᵀ.
            let a_inv = crba(model, &mut data, &q)
                .unwrap()
                .clone()
                .try_inverse()
                .unwrap();
            let j = sparse.jacobian();
            let dense = j * a_inv * j.transpose();
            let err = (a - &dense).amax() / dense.amax();
            assert!(err < 1e-10, "{name}: Λ⁻¹ vs dense {err:e}");
            let (la, lb) = (prop.lambda(), sparse.lambda());
            assert!((la - lb).amax() <= 1e-8 * lb.amax(), "{name}: Λ");
        }
    }
}

/// A stack spanning branches of the fixed base (Talos's hands and feet, stacked
/// interleaved) is inverted block by block: `Λ` equals the whole inverse, damped and
/// undamped, and the reciprocal-condition estimate is that of the whole factor; a
/// singular block is still refused with the frames named.
#[test]
fn stacked_blocks_invert_as_the_whole() {
    use opspace::control::{LambdaRoute, Regularization, StackedOpSpace, Task};
    let talos = robot("talos");
    let p = |f: &str| Task::pose(talos.op_point(f, [0.0; 3]).unwrap());
    let tasks = [
        p("leg_left_6_link"),
        p("gripper_right_base_link"),
        p("leg_right_6_link"),
        p("gripper_left_base_link"),
    ];
    let mut r = rng(91);
    let mut data = Data::new(&talos);
    for route in [LambdaRoute::SparseFactor, LambdaRoute::Propagators] {
        let mut s = StackedOpSpace::new(&talos, &tasks)
            .unwrap()
            .with_route(route);
        for _ in 0..5 {
            let q = talos.random_configuration(&mut r);
            s.set_regularization(Regularization::default()).unwrap();
            s.compute_lambda(&talos, &mut data, &q).unwrap();
            let li = s.lambda_inv().clone_owned();
            // Block diagonal: a foot and a hand do not couple.
            assert_eq!(li.view((0, 6), (6, 6)).amax(), 0.0, "{route:?}");
            let whole = li.clone().try_inverse().unwrap();
            let err = (s.lambda() - &whole).amax() / whole.amax();
            assert!(err < 1e-10, "{route:?}: Λ off by {err:e}");
            let l = li.clone().cholesky().unwrap().l();
            let d: Vec<f64> = (0..24).map(|i| l[(i, i)] * l[(i, i)]).collect();
            let rc = d.iter().cloned().fold(f64::INFINITY, f64::min)
                / d.iter().cloned().fold(0.0, f64::max);
            assert!(
                (s.rcond_estimate() - rc).abs() <= 1e-12 * rc,
                "{route:?}: rcond"
            );
            let delta = 0.05;
            s.set_regularization(Regularization::Damped { delta })
                .unwrap();
            s.compute_lambda(&talos, &mut data, &q).unwrap();
            let damped = (li + DMatrix::identity(24, 24) * (delta * delta))
                .try_inverse()
                .unwrap();
            let err = (s.lambda() - &damped).amax() / damped.amax();
            assert!(err < 1e-10, "{route:?}: damped Λ off by {err:e}");
        }
        // A foot twice: its block is singular, and the stack is refused by name.
        let mut twice = StackedOpSpace::new(
            &talos,
            &[
                p("gripper_left_base_link"),
                p("leg_left_6_link"),
                p("leg_left_6_link"),
            ],
        )
        .unwrap()
        .with_route(route);
        let q = talos.random_configuration(&mut r);
        refused_by_name(&mut twice, &talos, &mut data, &q, "leg_left_6_link");
        twice
            .set_regularization(Regularization::Damped { delta: 1e-3 })
            .unwrap();
        twice.compute_lambda(&talos, &mut data, &q).unwrap();
        assert!(twice.lambda().iter().all(|x| x.is_finite()));
    }
}

/// Hostile stacks for the propagator route: a massless leaf below a point (Romeo's
/// grippers) is a `Singular` error naming the joint on the propagator route and a
/// `Singular` error on the sparse route, never NaN; a stack whose only point is on the
/// world is refused as singular, or damped to a finite Λ.
#[test]
fn stacked_routes_refuse_what_they_cannot_invert() {
    use opspace::control::{LambdaRoute, Regularization, StackedOpSpace, Task};
    let romeo = robot("romeo_laas_small");
    let mut data = Data::new(&romeo);
    let q = romeo.mid_range();
    let hands = [
        Task::pose(romeo.op_point("l_wrist", [0.0; 3]).unwrap()),
        Task::pose(romeo.op_point("r_wrist", [0.0; 3]).unwrap()),
    ];
    for route in [LambdaRoute::Propagators, LambdaRoute::SparseFactor] {
        let mut s = StackedOpSpace::new(&romeo, &hands)
            .unwrap()
            .with_route(route);
        let e = s.compute_lambda(&romeo, &mut data, &q).unwrap_err();
        assert!(matches!(e, Error::Singular { .. }), "{route:?}: {e}");
        if route == LambdaRoute::Propagators {
            assert!(e.to_string().contains("gripper_joint"), "{e}");
        }
        assert!(s.lambda().iter().all(|x| x.is_finite()), "{route:?}");
    }
    let panda = robot("panda");
    let mut data = Data::new(&panda);
    let base = panda.frames()[0].name.clone();
    let world = [Task::pose(panda.op_point(&base, [0.0; 3]).unwrap())];
    for route in [LambdaRoute::Propagators, LambdaRoute::SparseFactor] {
        let mut s = StackedOpSpace::new(&panda, &world)
            .unwrap()
            .with_route(route);
        let q = panda.mid_range();
        let e = s
            .compute_lambda(&panda, &mut data, &q)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("singular") && e.contains(&base),
            "{route:?}: {e}"
        );
        s.set_regularization(Regularization::Damped { delta: 1e-3 })
            .unwrap();
        s.compute_lambda(&panda, &mut data, &q).unwrap();
        assert!(s.lambda().iter().all(|x| x.is_finite()));
        // Truncation gives zero inertia along directions the point cannot move in.
        s.set_regularization(Regularization::Truncated { rel_tol: 1e-9 })
            .unwrap();
        s.compute_lambda(&panda, &mut data, &q).unwrap();
        assert_eq!(s.lambda().amax(), 0.0, "{route:?}");
    }
}
