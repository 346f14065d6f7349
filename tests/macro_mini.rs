//! The claims of paper §3 on the bundled macro/mini structures and on real arms, over
//! random configurations and random link masses (docs/paper-notes.md, "Claims checked", 1–4).

mod common;

use common::*;
use opspace::control::{MacroMini, Split, StackedMacroMini, Task};
use opspace::nalgebra::{DMatrix, SymmetricEigen, Vector3};
use opspace::*;

/// The model with each link's mass and inertia tensor scaled by a random factor in
/// `[lo, hi]` (log-uniform), through the builder — every tensor stays physical.
fn randomize_masses(model: &Model, lo: f64, hi: f64, rng: &mut SmallRng) -> Model {
    let mut b = model.to_builder().unwrap();
    let links: Vec<String> = b.link_names().map(String::from).collect();
    for l in links {
        if b.link_inertia(&l).is_some() {
            let f = (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp();
            b = b.scale_link_inertia(&l, f);
        }
    }
    b.build().unwrap()
}

struct Case {
    name: &'static str,
    /// The bundled robot (`common::robot`: the Panda with its fingers locked).
    robot: &'static str,
    frame: &'static str,
    split: &'static str,
    position_only: bool,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "spatial_9dof",
            robot: "spatial_9dof",
            frame: "tool",
            split: "mini_joint1",
            position_only: false,
        },
        Case {
            name: "artisan_10dof",
            robot: "artisan_10dof",
            frame: "tool",
            split: "mini_joint1",
            position_only: false,
        },
        Case {
            name: "cartesian",
            robot: "cartesian_macro_mini",
            frame: "tool",
            split: "mini_x_joint",
            position_only: true,
        },
        Case {
            name: "panda",
            robot: "panda",
            frame: "panda_hand",
            split: "panda_joint2",
            position_only: false,
        },
        Case {
            name: "xarm7",
            robot: "xarm7",
            frame: "link7",
            split: "joint2",
            position_only: false,
        },
        Case {
            name: "ur5_position",
            robot: "ur5",
            frame: "tool0",
            split: "wrist_1_joint",
            position_only: true,
        },
    ]
}

fn eigen_desc(m: &DMatrix<f64>) -> Vec<f64> {
    let mut e: Vec<f64> = SymmetricEigen::new(m.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(|a, b| b.total_cmp(a));
    e
}

#[test]
fn paper_section_3_claims_hold_on_random_states_and_masses() {
    let mut r = rng(2024);
    for case in cases() {
        let mut worst = [0.0f64; 4];
        let mut tightest = f64::INFINITY;
        let mut analyzed = 0;
        for trial in 0..4 {
            let base = robot(case.robot);
            let model = if trial == 0 {
                base
            } else {
                randomize_masses(&base, 0.2, 5.0, &mut r)
            };
            let point = model.op_point(case.frame, [0.03, 0.0, 0.02]).unwrap();
            let mut data = Data::new(&model);
            let task = if case.position_only {
                Task::position(point)
            } else {
                Task::pose(point)
            };
            let mut mm = MacroMini::new(&model, task, Split::Joint(case.split.into())).unwrap();
            let n_macro = mm.n_macro();
            let dim = mm.dim();
            for _ in 0..5 {
                let q = model.random_configuration(&mut r);
                let Ok(a) = mm.analyze(&model, &mut data, &q) else {
                    continue;
                }; // a singular draw
                analyzed += 1;
                let name = case.name;
                // Claim 1: A₂₂ = A_m (Eq. 3); Eq. 1.
                worst[0] = worst[0].max(a.a22_residual);
                worst[1] = worst[1].max(a.eq1_residual);
                assert!(
                    a.a22_residual < 1e-12,
                    "{name}: A22 − A_m = {}",
                    a.a22_residual
                );
                assert!(
                    a.eq1_residual < 1e-12,
                    "{name}: Eq. 1 residual {}",
                    a.eq1_residual
                );
                // Claim 2: Eq. 5 to rounding; Λ̄_C ⪰ 0; Ā_C ⪰ 0 of rank n_M.
                worst[2] = worst[2].max(a.eq5_residual);
                assert!(
                    a.eq5_residual < 1e-9,
                    "{name}: Eq. 5 residual {}",
                    a.eq5_residual
                );
                let ec = eigen_desc(&a.lambda_bar_c);
                assert!(
                    *ec.last().unwrap() > -1e-9 * ec[0].abs().max(1e-12),
                    "{name}: Λ̄_C not PSD: {ec:?}"
                );
                let inv_scale = a.a_bar_c_difference.amax().max(a.a_bar_c.amax());
                let diff = (&a.a_bar_c - &a.a_bar_c_difference).amax() / inv_scale;
                // The plain difference carries the rounding of A⁻¹: about cond(A)·ε.
                let ev = eigen_desc(&a.mass_matrix);
                let cond = ev[0] / ev[ev.len() - 1];
                assert!(diff < 100.0 * f64::EPSILON * cond, "{name}: Schur form of Ā_C differs from A⁻¹ − diag(0, A_m⁻¹) by {diff} (cond A = {cond:.1e})");
                let ea = eigen_desc(&a.a_bar_c);
                assert!(*ea.last().unwrap() > -1e-9 * ea[0], "{name}: Ā_C not PSD");
                let rank = ea.iter().filter(|&&x| x > 1e-9 * ea[0]).count();
                assert_eq!(
                    rank, n_macro,
                    "{name}: rank Ā_C = {rank}, n_M = {n_macro}: {ea:?}"
                );
                // Claim 3: Theorem 1.
                for k in 0..dim {
                    assert!(
                        a.ratios[k] <= 1.0 + 1e-9,
                        "{name}: ratio {k} = {}",
                        a.ratios[k]
                    );
                    assert!(
                        a.ratios[k] >= a.lower_bounds[k] * (1.0 - 1e-9),
                        "{name}: ratio {k} {} below bound {}",
                        a.ratios[k],
                        a.lower_bounds[k]
                    );
                    tightest = tightest.min(a.ratios[k] - a.lower_bounds[k]);
                }
                worst[3] = worst[3].max(a.ratios.iter().fold(0.0f64, |m, x| m.max(*x)));
            }
        }
        assert!(
            analyzed >= 15,
            "{}: only {analyzed} of 20 states were regular",
            case.name
        );
        println!(
            "{:14} max |A22−A_m| {:.1e}, Eq.1 {:.1e}, Eq.5 {:.1e}, largest ratio {:.4}, smallest margin over the bound {:.2e}",
            case.name, worst[0], worst[1], worst[2], worst[3], tightest
        );
    }
}

/// Corollary 2: for the six-prismatic structure with aligned axes, `Λ_O = Λ_m(O)`
/// whatever the masses — the macro's inertia is invisible at the end effector.
#[test]
fn prismatic_structure_has_exactly_the_mini_inertia_for_any_masses() {
    let mut r = rng(77);
    for trial in 0..10 {
        // Macro masses over four orders of magnitude.
        let base = robot("cartesian_macro_mini");
        let model = if trial == 0 {
            base
        } else {
            randomize_masses(&base, 0.01, 100.0, &mut r)
        };
        let point = model.op_point("tool", [0.01, -0.02, 0.0]).unwrap();
        let mut data = Data::new(&model);
        let mut mm = MacroMini::new(
            &model,
            Task::position(point),
            Split::Joint("mini_x_joint".into()),
        )
        .unwrap();
        for _ in 0..5 {
            let q = model.random_configuration(&mut r);
            let a = mm.analyze(&model, &mut data, &q).unwrap();
            let diff = (&a.lambda_o - &a.lambda_m).amax() / a.lambda_m.amax();
            assert!(diff < 1e-12, "Λ_O − Λ_m = {diff}");
            assert!(
                a.lambda_bar_c.amax() < 1e-12 * a.lambda_o.amax(),
                "Λ̄_C = {}",
                a.lambda_bar_c
            );
            for k in 0..3 {
                assert!((a.ratios[k] - 1.0).abs() < 1e-12);
            }
        }
    }
}

/// A prismatic macro carrying a *revolute* mini: only the Theorem 1 bounds hold, not
/// equality (docs/paper-notes.md: Corollaries 1–2 need the fully Cartesian structure).
#[test]
fn prismatic_macro_with_revolute_mini_is_not_equal_but_bounded() {
    let lnk = |m: f64, c: [f64; 3], s: [f64; 3]| {
        Some(LinkInertia::solid_box(
            m,
            Vector3::from(c),
            Vector3::from(s),
        ))
    };
    let model = ModelBuilder::new("prismatic_revolute")
        .link("base", None)
        .link("mx", lnk(40.0, [0.0; 3], [0.4, 0.4, 0.2]))
        .link("my", lnk(25.0, [0.0; 3], [0.3, 0.3, 0.3]))
        .link("mz", lnk(15.0, [0.0, 0.0, -0.2], [0.1, 0.1, 0.5]))
        .link("r1", lnk(0.5, [0.0, 0.0, 0.05], [0.04, 0.04, 0.1]))
        .link("r2", lnk(0.4, [0.1, 0.0, 0.0], [0.2, 0.04, 0.04]))
        .link("r3", lnk(0.3, [0.08, 0.0, 0.0], [0.16, 0.03, 0.03]))
        .link("tool", None)
        .joint(
            JointSpec::prismatic("px", "base", "mx")
                .axis([1.0, 0.0, 0.0])
                .limits(Limits::position(-1.0, 1.0)),
        )
        .joint(
            JointSpec::prismatic("py", "mx", "my")
                .axis([0.0, 1.0, 0.0])
                .limits(Limits::position(-1.0, 1.0)),
        )
        .joint(
            JointSpec::prismatic("pz", "my", "mz")
                .axis([0.0, 0.0, 1.0])
                .limits(Limits::position(-0.5, 0.5)),
        )
        .joint(
            JointSpec::revolute("r1", "mz", "r1")
                .origin([0.0, 0.0, -0.5], [0.0; 3])
                .limits(Limits::position(-1.0, 1.0)),
        )
        .joint(
            JointSpec::revolute("r2", "r1", "r2")
                .origin([0.0, 0.0, 0.1], [0.0; 3])
                .axis([0.0, 1.0, 0.0])
                .limits(Limits::position(-1.0, 0.2)),
        )
        .joint(
            JointSpec::revolute("r3", "r2", "r3")
                .origin([0.2, 0.0, 0.0], [0.0; 3])
                .axis([0.0, 1.0, 0.0])
                .limits(Limits::position(0.4, 1.6)),
        )
        .joint(JointSpec::fixed("t", "r3", "tool").origin([0.16, 0.0, 0.0], [0.0; 3]))
        .build()
        .unwrap();
    let point = model.op_point("tool", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let mut mm = MacroMini::new(&model, Task::position(point), Split::Joint("r1".into())).unwrap();
    let mut r = rng(4);
    let mut largest_gap: f64 = 0.0;
    for _ in 0..20 {
        let q = model.random_configuration(&mut r);
        let a = mm.analyze(&model, &mut data, &q).unwrap();
        let gap = (&a.lambda_o - &a.lambda_m_world).amax() / a.lambda_m_world.amax();
        largest_gap = largest_gap.max(gap);
        for k in 0..3 {
            assert!(a.ratios[k] <= 1.0 + 1e-9 && a.ratios[k] >= a.lower_bounds[k] * (1.0 - 1e-9));
        }
    }
    println!("prismatic macro + revolute mini: largest relative |Λ_O − ΩΛ_mΩᵀ| = {largest_gap:.3}");
    assert!(
        largest_gap > 1e-3,
        "equality held unexpectedly: {largest_gap}"
    );
}

#[test]
fn the_mini_alone_feels_lighter_than_the_macro_and_the_whole_follows_it() {
    let model = robot("spatial_9dof");
    let point = model.op_point("tool", [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let mut mm = MacroMini::new(
        &model,
        Task::pose(point),
        Split::Joint("mini_joint1".into()),
    )
    .unwrap();
    mm.analyze(&model, &mut data, &model.mid_range()).unwrap();
    for u in [Vector3::x(), Vector3::y(), Vector3::z()] {
        let [whole_moving, whole_pushed, mini_moving, mini_pushed] =
            mm.effective_masses(&u).unwrap();
        assert!(
            whole_pushed <= mini_pushed * (1.0 + 1e-9),
            "{u}: {whole_pushed} > {mini_pushed}"
        );
        assert!(whole_pushed <= whole_moving && mini_pushed <= mini_moving);
        // Tens of kilograms of macro, yet the end effector feels a few kilograms at most.
        assert!(whole_pushed < 5.0, "{u}: {whole_pushed}");
    }
}

#[test]
fn violated_assumptions_are_explained() {
    let model = robot("spatial_9dof");
    let tool = model.op_point("tool", [0.0; 3]).unwrap();
    let e = MacroMini::new(&model, Task::pose(tool), Split::Joint("macro_waist".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("n_M ≥ 1"), "{e}");
    let e = MacroMini::new(&model, Task::pose(tool), Split::Joint("mini_joint2".into()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("n_m = 5") && e.contains("m = 6") && e.contains("n_m ≥ m"),
        "{e}"
    );
    // A redundant mini (n_m = 6 > m = 3) is accepted: see the redundant-mini test.
    assert!(MacroMini::new(
        &model,
        Task::position(tool),
        Split::Joint("mini_joint1".into()),
    )
    .is_ok());
    let fore = model.op_point("macro_forearm", [0.0; 3]).unwrap();
    let e = MacroMini::new(&model, Task::pose(fore), Split::Joint("mini_joint1".into()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'macro_forearm'") && e.contains("not carried by the mini"),
        "{e}"
    );
    let by_link = MacroMini::new(
        &model,
        Task::pose(tool),
        Split::BaseLink("macro_forearm".into()),
    )
    .unwrap();
    assert_eq!(by_link.split(), model.idx_v("mini_joint1").unwrap());
    // The three axes of a planar joint are one joint starting at its parent link: the
    // split resolves to it (and here finds no macro below it).
    let planar = planar_panda();
    let hand = planar.op_point("panda_hand", [0.0; 3]).unwrap();
    let e = MacroMini::new(&planar, Task::pose(hand), Split::BaseLink("world".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no macro joint"), "{e}");
    // Named by the joint, not by its first coordinate.
    let joint = planar.velocity_joint(0).name.clone();
    assert!(
        e.contains(&format!("'{joint}'")) && !e.contains(".vx"),
        "{e}"
    );
    let talos = robot("talos");
    let p = talos.op_point("gripper_left_base_link", [0.0; 3]).unwrap();
    let e = MacroMini::new(
        &talos,
        Task::pose(p),
        Split::Joint("arm_left_2_joint".into()),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("neither a macro joint"), "{e}");
}

/// Geared macro joints: the armature is inertia the tool does not feel beyond the mini's.
/// It raises `A₁₁`, so the Schur complement grows, `Λ̄_C` shrinks, and `Λ_O` rises toward
/// `Λ_m(O)` — bounded by it whatever the armature (Theorem 1). Armature on the mini's own
/// joints enters `A_m` itself: Eq. 3 and Eq. 5 hold with it.
#[test]
fn macro_armature_is_bounded_by_the_mini_and_the_equations_hold_with_it() {
    let base = robot("spatial_9dof");
    let point = base.op_point("tool", [0.0; 3]).unwrap();
    let mut r = rng(9);
    let q = base.random_configuration(&mut r);
    let mut previous_gap = f64::INFINITY;
    for level in [0.0, 1.0, 100.0, 1e4, 1e6] {
        let mut arm = vec![level; 3];
        arm.extend([0.01, 0.02, 0.01, 0.005, 0.005, 0.002]); // geared mini joints too
        let model = base.clone().with_armature(&arm).unwrap();
        let mut data = Data::new(&model);
        let mut mm = MacroMini::new(
            &model,
            Task::pose(point),
            Split::Joint("mini_joint1".into()),
        )
        .unwrap();
        let a = mm.analyze(&model, &mut data, &q).unwrap();
        assert!(a.eq5_residual < 1e-9, "{level}: Eq. 5 {}", a.eq5_residual);
        assert!(a.a22_residual < 1e-12, "{level}: Eq. 3 {}", a.a22_residual);
        for k in 0..6 {
            assert!(a.ratios[k] <= 1.0 + 1e-9, "{level}: ratio {}", a.ratios[k]);
            assert!(a.ratios[k] >= a.lower_bounds[k] * (1.0 - 1e-9));
        }
        let gap = 1.0 - a.ratios.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            gap <= previous_gap + 1e-12,
            "{level}: {gap} > {previous_gap}"
        );
        previous_gap = gap;
    }
    // A macro held by a 1e6 armature leaves the tool exactly the mini's inertia.
    assert!(previous_gap < 1e-4, "{previous_gap}");
}

/// Redundant minis (`n_m > m`): Eq. 3, Eq. 5 and Theorem 1 with its bounds hold, since
/// they need only `A₂₂ = A_m` and `J_m` of full row rank — on the nine-DoF system with a
/// position task (`n_m = 6`, `m = 3`) and on a 7-DoF Panda carried by a rail
/// (`n_m = 7`, `m = 6`).
#[test]
fn redundant_minis_satisfy_eq5_and_theorem_1() {
    let nine = robot("spatial_9dof");
    let rail = panda_on_rail();
    assert_eq!(rail.joint_names().next(), Some("rail_joint"));
    // Mobile manipulators: a planar base (nq ≠ nv) and a lifting torso as the macro.
    let (tiago, mobile) = (planar_tiago(), mobile_panda());
    assert_eq!((tiago.nq(), tiago.dof()), (12, 11));
    let cases: [(&Model, &str, &str, bool); 4] = [
        (&nine, "tool", "mini_joint1", true),
        (&rail, "panda_hand", "panda_joint1", false),
        (&tiago, "arm_tool_link", "arm_1_joint", false),
        (&mobile, "tool", "panda_joint1", false),
    ];
    for (model, frame, split, position_only) in cases {
        let point = model.op_point(frame, [0.0, 0.0, 0.1]).unwrap();
        let task = if position_only {
            Task::position(point)
        } else {
            Task::pose(point)
        };
        let mut mm = MacroMini::new(model, task, Split::Joint(split.into())).unwrap();
        let dim = mm.dim();
        assert!(mm.n_mini() > dim, "{split}: not redundant");
        let mut data = Data::new(model);
        let mut r = rng(21);
        let (mut worst5, mut tight) = (0.0f64, 0usize);
        for _ in 0..40 {
            let q = model.random_configuration(&mut r);
            let a = match mm.analyze(model, &mut data, &q) {
                Ok(a) => a,
                Err(Error::Singular { .. }) => continue,
                Err(e) => panic!("{e}"),
            };
            worst5 = worst5.max(a.eq5_residual);
            assert!(a.a22_residual < 1e-12);
            for k in 0..dim {
                assert!(a.ratios[k] <= 1.0 + 1e-9, "{split}: {}", a.ratios[k]);
                assert!(a.ratios[k] >= a.lower_bounds[k] * (1.0 - 1e-9));
                if a.ratios[k] < 0.999 {
                    tight += 1;
                }
            }
        }
        println!("{split}: redundant mini, worst Eq. 5 residual {worst5:.1e}");
        assert!(worst5 < 1e-9, "{split}: Eq. 5 {worst5}");
        // The whole is strictly lighter somewhere: the macro matters.
        assert!(tight > 0, "{split}");
    }
}

/// Talos's description with `Base::Floating`.
fn talos_floating_base() -> ModelBuilder {
    robot_builder("talos").base(Base::Floating)
}

/// The model of description `b` with every moving joint locked at 0 except those `keep`
/// names (a prefix match) and the multi-axis joints.
fn keep_only(b: ModelBuilder, keep: &[&str]) -> Model {
    let all = b.build().unwrap();
    let mut b = all.to_builder().unwrap();
    for j in all.joints() {
        if j.kind.nv() == 1 && !keep.iter().any(|k| j.name.starts_with(k)) {
            b = b.lock_joint(&j.name, 0.0);
        }
    }
    b.build().unwrap()
}

#[test]
fn stacked_tasks_satisfy_eq5_and_theorem_1() {
    // One task: the stacked analysis is the single one.
    let nine = robot("spatial_9dof");
    let tool = nine.op_point("tool", [0.0; 3]).unwrap();
    let split = || Split::Joint("mini_joint1".into());
    let mut one = MacroMini::new(&nine, Task::pose(tool), split()).unwrap();
    let mut st = StackedMacroMini::new(&nine, &[Task::pose(tool)], split()).unwrap();
    let mut data = Data::new(&nine);
    let mut r = rng(5);
    for _ in 0..10 {
        let q = nine.random_configuration(&mut r);
        let a = one.analyze(&nine, &mut data, &q).unwrap().clone();
        let b = st.analyze(&nine, &mut data, &q).unwrap();
        for k in 0..6 {
            assert!((a.ratios[k] - b.ratios[k]).abs() < 1e-9 * a.ratios[k]);
            assert!((a.lower_bounds[k] - b.lower_bounds[k]).abs() < 1e-9);
        }
        assert!(
            (&a.lambda_bar_c - &b.lambda_bar_c).amax() < 1e-9 * a.lambda_bar_c.amax().max(1e-12)
        );
    }
    // A humanoid's two hands on a floating trunk (macro: the free-flyer; mini: the torso
    // and both arms; m = 12) and a dual-arm mobile manipulator (macro: TIAGo's planar
    // base; mini: the torso lift and both arms; m = 12).
    let talos = keep_only(talos_floating_base(), &["torso_", "arm_"]);
    assert_eq!((talos.nq(), talos.dof()), (7 + 16, 6 + 16));
    let dual = keep_only(
        with_root_joint("tiago_dual", "base_joint", "planar", "base_footprint"),
        &["torso_lift", "arm_"],
    );
    assert_eq!(dual.dof(), 3 + 1 + 14);
    let cases = [
        (
            &talos,
            ["gripper_left_base_link", "gripper_right_base_link"],
            "torso_1_joint",
        ),
        (
            &dual,
            ["arm_left_tool_link", "arm_right_tool_link"],
            "torso_lift_joint",
        ),
    ];
    for (model, frames, split) in cases {
        let tasks: Vec<Task> = frames
            .iter()
            .map(|f| Task::pose(model.op_point(f, [0.0; 3]).unwrap()))
            .collect();
        let mut mm = StackedMacroMini::new(model, &tasks, Split::Joint(split.into())).unwrap();
        assert_eq!(mm.dim(), 12);
        let mut data = Data::new(model);
        let mut r = rng(8);
        let (mut worst5, mut analyzed, mut tight) = (0.0f64, 0, 0);
        for _ in 0..30 {
            let q = model.random_configuration(&mut r);
            let a = match mm.analyze(model, &mut data, &q) {
                Ok(a) => a,
                Err(Error::Singular { .. }) => continue,
                Err(e) => panic!("{e}"),
            };
            analyzed += 1;
            worst5 = worst5.max(a.eq5_residual);
            assert!(a.a22_residual < 1e-12, "{split}: {}", a.a22_residual);
            for k in 0..12 {
                assert!(a.ratios[k] <= 1.0 + 1e-9, "{split}: ratio {}", a.ratios[k]);
                assert!(
                    a.ratios[k] >= a.lower_bounds[k] * (1.0 - 1e-9),
                    "{split}: {k}"
                );
                tight += usize::from(a.ratios[k] < 0.999);
            }
        }
        println!("{split}: two hands (m = 12), {analyzed} configurations, worst Eq. 5 residual {worst5:.1e}");
        assert!(
            analyzed >= 20 && worst5 < 1e-8,
            "{split}: {analyzed}, {worst5}"
        );
        assert!(tight > 0, "{split}: the macro never mattered");
    }
    // The assumptions, over the union of the chains.
    let e = StackedMacroMini::new(&nine, &[Task::pose(tool), Task::pose(tool)], split())
        .unwrap_err()
        .to_string();
    assert!(e.contains("n_m = 6") && e.contains("m = 12"), "{e}");
    let full = keep_only(talos_floating_base(), &["torso_", "arm_", "leg_"]);
    let hands: Vec<Task> = ["gripper_left_base_link", "gripper_right_base_link"]
        .iter()
        .map(|f| Task::pose(full.op_point(f, [0.0; 3]).unwrap()))
        .collect();
    let e = StackedMacroMini::new(&full, &hands, Split::Joint("arm_left_1_joint".into()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("gripper_right_base_link") && e.contains("not carried"),
        "{e}"
    );
    let e = StackedMacroMini::new(&full, &hands, Split::Joint("torso_1_joint".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("neither a macro joint"), "{e}");
    let e = StackedMacroMini::new(&nine, &[], split())
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least one task"), "{e}");
}

/// Truncation sets eigenvalues of `Λ` to zero, whose ratios Theorem 1 would divide, and
/// the selective regularization replaces the smallest: both analyses refuse either (set
/// in place, or given by value and met at `analyze` or `analyze_bounds`).
#[test]
fn the_analyses_refuse_a_truncated_regularization() {
    use opspace::control::Regularization;
    let nine = robot("spatial_9dof");
    let tool = nine.op_point("tool", [0.0; 3]).unwrap();
    let split = || Split::Joint("mini_joint1".into());
    let mut data = Data::new(&nine);
    let q = nine.mid_range();
    let mut mm = MacroMini::new(&nine, Task::pose(tool), split()).unwrap();
    let mut st = StackedMacroMini::new(&nine, &[Task::pose(tool)], split()).unwrap();
    for (bad, word) in [
        (Regularization::Truncated { rel_tol: 1e-4 }, "truncated"),
        (Regularization::Selective { threshold: 1e-3 }, "selective"),
    ] {
        let e = mm.set_regularization(bad).unwrap_err().to_string();
        assert!(e.contains(word), "{e}");
        assert!(st.set_regularization(bad).is_err(), "{word}");
        let mut by_value = MacroMini::new(&nine, Task::pose(tool), split())
            .unwrap()
            .with_regularization(bad);
        assert!(by_value.analyze(&nine, &mut data, &q).is_err(), "{word}");
        assert!(
            by_value.analyze_bounds(&nine, &mut data, &q).is_err(),
            "{word}"
        );
        let mut st_value = StackedMacroMini::new(&nine, &[Task::pose(tool)], split())
            .unwrap()
            .with_regularization(bad);
        assert!(st_value.analyze(&nine, &mut data, &q).is_err(), "{word}");
    }
    // Damped is taken by both.
    let damped = Regularization::Damped { delta: 1e-3 };
    mm.set_regularization(damped).unwrap();
    st.set_regularization(damped).unwrap();
    let (a, b) = (
        mm.analyze(&nine, &mut data, &q).unwrap().ratios.clone(),
        st.analyze(&nine, &mut data, &q).unwrap().ratios.clone(),
    );
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9));
}

/// `analyze_bounds` is `analyze` without its n×n matrices: the same numbers bit for bit,
/// the same effective masses after it, and no `last()` until the next `analyze`; its
/// `‖Λ̄_C‖` (from the n_M×n_M `ZᵀZ` when n_M < m) is λ₁ of the full `Λ̄_C`.
#[test]
fn bounds_are_the_analysis_without_its_matrices() {
    let mut r = rng(77);
    for case in cases() {
        let model = robot(case.robot);
        let point = model.op_point(case.frame, [0.03, 0.0, 0.02]).unwrap();
        let task = if case.position_only {
            Task::position(point)
        } else {
            Task::pose(point)
        };
        let mut mm = MacroMini::new(&model, task, Split::Joint(case.split.into())).unwrap();
        let mut data = Data::new(&model);
        let name = case.name;
        let u = Vector3::new(0.3, -0.4, 0.5);
        let mut compared = 0;
        for _ in 0..8 {
            let q = model.random_configuration(&mut r);
            let Ok(b) = mm.analyze_bounds(&model, &mut data, &q) else {
                continue;
            };
            assert!(mm.last().is_none(), "{name}: last() after analyze_bounds");
            let e1 = mm.effective_masses(&u).unwrap();
            let a = mm.analyze(&model, &mut data, &q).unwrap().clone();
            let m = b.m;
            assert_eq!(m, a.ratios.len());
            assert_eq!(&b.ratios[..m], &a.ratios[..], "{name}");
            assert_eq!(&b.lower_bounds[..m], &a.lower_bounds[..], "{name}");
            assert_eq!(&b.eig_o[..m], &a.eig_o[..], "{name}");
            assert_eq!(&b.eig_m[..m], &a.eig_m[..], "{name}");
            assert!(b.ratios[m..].iter().all(|&x| x == 0.0));
            assert_eq!(b.lambda_bar_c_norm, a.lambda_bar_c_norm);
            assert_eq!(b.eq5_residual, a.eq5_residual);
            assert_eq!(b.a22_residual, a.a22_residual);
            assert_eq!(e1, mm.effective_masses(&u).unwrap(), "{name}");
            let top = eigen_desc(&a.lambda_bar_c)[0].max(0.0);
            assert!(
                (b.lambda_bar_c_norm - top).abs() <= 1e-12 * top.max(1e-300),
                "{name}: ‖Λ̄_C‖ {} against λ₁ {top}",
                b.lambda_bar_c_norm
            );
            for k in 0..m {
                let (o, mi) = (eigen_desc(&a.lambda_o)[k], eigen_desc(&a.lambda_m)[k]);
                assert!(
                    (b.eig_o[k] - o).abs() <= 1e-12 * eigen_desc(&a.lambda_o)[0],
                    "{name}"
                );
                assert!(
                    (b.eig_m[k] - mi).abs() <= 1e-12 * eigen_desc(&a.lambda_m)[0],
                    "{name}"
                );
            }
            compared += 1;
        }
        assert!(compared > 0, "{name}: every draw singular");
    }
}

/// `MacroMini::analyze_batch` (four rows side by side) against `analyze_bounds` and
/// `effective_masses` row by row, on every case above and on floating, planar and
/// continuous roots (nq ≠ nv) and redundant minis: the same rows singular (NaN and
/// flagged), and every other number within rounding magnified by the conditions of
/// `A` and of the two `Λ`s — each eigenvalue within `κ (1e-13 + ε κ_A)` of its
/// matrix's largest, `κ` that matrix's condition; the ratios, bounds and masses
/// likewise; the residuals at rounding on both paths.
#[test]
fn analyze_batch_is_the_single_call_to_rounding() {
    let continuous = lock_panda_fingers(with_root_joint(
        "panda",
        "base",
        "continuous",
        "panda_link0",
    ))
    .build()
    .unwrap();
    let mut systems: Vec<(String, Model, &str, &str, bool)> = cases()
        .into_iter()
        .map(|c| {
            (
                c.name.to_string(),
                robot(c.robot),
                c.frame,
                c.split,
                c.position_only,
            )
        })
        .collect();
    systems.extend([
        (
            "nine position".into(),
            robot("spatial_9dof"),
            "tool",
            "mini_joint1",
            true,
        ),
        (
            "rail".into(),
            panda_on_rail(),
            "panda_hand",
            "panda_joint1",
            false,
        ),
        (
            "tiago planar".into(),
            planar_tiago(),
            "arm_tool_link",
            "arm_1_joint",
            false,
        ),
        (
            "mobile panda".into(),
            mobile_panda(),
            "tool",
            "panda_joint1",
            false,
        ),
        (
            "mobile panda position".into(),
            mobile_panda(),
            "tool",
            "panda_joint4",
            true,
        ),
        (
            "ur5 floating".into(),
            floating_base("ur5"),
            "tool0",
            "shoulder_pan_joint",
            false,
        ),
        (
            "panda continuous root".into(),
            continuous,
            "panda_hand",
            "panda_joint2",
            false,
        ),
    ]);
    let dirs = [Vector3::new(0.3, -0.4, 0.5), Vector3::new(0.0, 2.0, 0.0)];
    let eps = f64::EPSILON;
    for (name, model, frame, split, position_only) in &systems {
        let point = model.op_point(frame, [0.03, 0.0, 0.02]).unwrap();
        let task = if *position_only {
            Task::position(point)
        } else {
            Task::pose(point)
        };
        let mut mm = MacroMini::new(model, task, Split::Joint(split.to_string())).unwrap();
        let m = mm.dim();
        let width = mm.batch_width(dirs.len());
        let mut r = rng(5);
        let rows = 23;
        let qs: Vec<Vec<f64>> = (0..rows)
            .map(|_| model.random_configuration(&mut r))
            .collect();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let mut out = vec![0.0; rows * width];
        let mut batch = BatchData::new(model);
        let mut lanes = mm.clone();
        lanes
            .analyze_batch(model, &mut batch, &flat, &dirs, OnSingular::Nan, &mut out)
            .unwrap();
        let mut data = Data::new(model);
        let (mut regular, mut worst, mut lanes_rows, mut raw) = (0, 0.0f64, 0, 0.0f64);
        for (i, q) in qs.iter().enumerate() {
            let got = &out[i * width..(i + 1) * width];
            let b = match mm.analyze_bounds(model, &mut data, q) {
                Ok(b) => b,
                Err(Error::Singular { .. }) => {
                    assert_eq!(got[4 * m + 3], 1.0, "{name} row {i}: not flagged");
                    assert!(
                        got[..4 * m + 3].iter().all(|x| x.is_nan()),
                        "{name} row {i}"
                    );
                    continue;
                }
                Err(e) => panic!("{name} row {i}: {e}"),
            };
            assert_eq!(got[4 * m + 3], 0.0, "{name} row {i}: flagged");
            regular += 1;
            if i < rows - rows % 4 && got[..m] != b.ratios[..m] {
                lanes_rows += 1; // the lanes' rounding, not the single call's bits
            }
            let a = crba(model, &mut data, q).unwrap().clone();
            let ea = eigen_desc(&a);
            let kappa_a = ea[0] / ea[ea.len() - 1];
            let unit = 1e-13 + eps * kappa_a;
            let (ko, km) = (b.eig_o[0] / b.eig_o[m - 1], b.eig_m[0] / b.eig_m[m - 1]);
            let mut check = |what: &str, got: f64, want: f64, scale: f64, kappa: f64| {
                raw = raw.max((got - want).abs() / scale);
                let e = (got - want).abs() / (scale * kappa * unit);
                worst = worst.max(e);
                assert!(
                    e <= 1.0,
                    "{name} row {i} {what}: {got:e} against {want:e} ({e:.2} of the bound, κ {kappa:.1e}, κ_A {kappa_a:.1e})"
                );
            };
            for k in 0..m {
                check("eig_o", got[2 * m + k], b.eig_o[k], b.eig_o[0], ko);
                check("eig_m", got[3 * m + k], b.eig_m[k], b.eig_m[0], km);
                // ratio_k = λ_k(Λ_O)/λ_k(Λ_m): each relative error up to κ times the bound.
                check("ratio", got[k], b.ratios[k], b.ratios[k], ko + km);
                check("bound", got[m + k], b.lower_bounds[k], 1.0, ko + km);
            }
            // ‖Λ̄_C‖ against the scale of the Λ⁻¹ whose share it is.
            check(
                "‖Λ̄_C‖",
                got[4 * m + 1],
                b.lambda_bar_c_norm,
                1.0 / b.eig_o[m - 1],
                1.0,
            );
            for (what, k, want) in [
                ("Eq. 5", 4 * m, b.eq5_residual),
                ("Eq. 3", 4 * m + 2, b.a22_residual),
            ] {
                assert!(
                    got[k] <= 1e-11 * kappa_a.max(1.0) && want <= 1e-11 * kappa_a.max(1.0),
                    "{name} row {i} {what}: {:e} and {want:e}",
                    got[k]
                );
            }
            for (d, u) in dirs.iter().enumerate() {
                let e = mm.effective_masses(u).unwrap();
                for (j, want) in e.iter().enumerate() {
                    let kappa = if j < 2 { ko } else { km };
                    check("mass", got[4 * m + 4 + 4 * d + j], *want, *want, kappa);
                }
            }
        }
        assert!(
            regular > rows / 2,
            "{name}: {regular} regular rows of {rows}"
        );
        if opspace::vector_kernels() {
            assert!(lanes_rows > 0, "{name}: no row from the lanes");
        }
        eprintln!("{name}: {regular} rows ({lanes_rows} differ from the single call), worst {worst:.2e} of the bound, {raw:.1e} relative");
    }
}

/// `MacroMini::analyze_batch` on bad input: a bad row named (in a group of four and
/// among the rows left over, every row before it written), a singular row raised by its
/// row or flagged, a zero or non-finite direction, an output of another length and
/// another model's workspace refused.
#[test]
fn analyze_batch_names_bad_rows_and_refuses_bad_arguments() {
    let model = robot("spatial_9dof");
    let tool = model.op_point("tool", [0.0; 3]).unwrap();
    let mut mm =
        MacroMini::new(&model, Task::pose(tool), Split::Joint("mini_joint1".into())).unwrap();
    let (nq, width) = (model.nq(), mm.batch_width(1));
    let mut batch = BatchData::new(&model);
    let q0: Vec<f64> = model.mid_range().iter().map(|x| x + 0.3).collect();
    let mut qs: Vec<f64> = (0..6).flat_map(|_| q0.iter().copied()).collect();
    let x = [Vector3::x()];
    let mut out = vec![0.0; 6 * width];
    for bad in [2, 5] {
        let mut q = qs.clone();
        q[bad * nq + 1] = f64::NAN;
        out.fill(f64::NAN);
        let e = mm
            .analyze_batch(&model, &mut batch, &q, &x, OnSingular::Nan, &mut out)
            .unwrap_err();
        assert!(matches!(e, Error::InRow { row, .. } if row == bad), "{e}");
        assert!(
            out[..bad * width].iter().all(|x| x.is_finite()),
            "row {bad}"
        );
    }
    // The mini's wrist pitch at 0 (its two roll axes aligned): singular.
    let wrist = model
        .joint_names()
        .position(|j| j == "mini_joint5")
        .unwrap();
    qs[nq + wrist] = 0.0;
    let e = mm
        .analyze_batch(&model, &mut batch, &qs, &x, OnSingular::Raise, &mut out)
        .unwrap_err();
    assert!(
        matches!(e, Error::InRow { row: 1, ref source } if matches!(**source, Error::Singular { .. })),
        "{e}"
    );
    mm.analyze_batch(&model, &mut batch, &qs, &x, OnSingular::Nan, &mut out)
        .unwrap();
    let flags: Vec<f64> = out.chunks(width).map(|r| r[4 * 6 + 3]).collect();
    assert_eq!(flags, [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    assert!(
        out[width..2 * width - 4]
            .iter()
            .filter(|x| x.is_nan())
            .count()
            >= 4 * 6 + 3
    );
    for u in [Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 1.0)] {
        let e = mm
            .analyze_batch(
                &model,
                &mut batch,
                &qs,
                &[x[0], u],
                OnSingular::Nan,
                &mut out,
            )
            .unwrap_err();
        assert!(e.to_string().contains("direction 1"), "{e}");
    }
    let e = mm
        .analyze_batch(&model, &mut batch, &qs, &x, OnSingular::Nan, &mut out[1..])
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Dimension {
                argument: "out",
                ..
            }
        ),
        "{e}"
    );
    let e = mm
        .analyze_batch(&model, &mut batch, &qs[1..], &x, OnSingular::Nan, &mut out)
        .unwrap_err();
    assert!(e.to_string().contains("whole number of rows"), "{e}");
    let other = robot("panda");
    let e = mm
        .analyze_batch(
            &other,
            &mut BatchData::new(&other),
            &qs,
            &x,
            OnSingular::Nan,
            &mut out,
        )
        .unwrap_err();
    assert!(matches!(e, Error::InvalidState { .. }), "{e}");
}
