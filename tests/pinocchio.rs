//! Agreement with Pinocchio, an independent implementation, on real robots of
//! example-robot-data (Panda with fingers locked, UR5, Kinova Jaco with continuous
//! joints, xArm7, the trees Baxter and Talos, the humanoids iCub and Romeo, and the
//! mobile manipulators TIAGo, TIAGo without hand and TIAGo dual).
//!
//! The fixtures in `tests/fixtures/pinocchio/` were computed by Pinocchio from the URDF
//! copies in `robots/`. Regenerate them with
//! `.venv/bin/python tools/pinocchio_reference.py`; the README's test command re-runs
//! it with `--check` against the installed Pinocchio.

mod common;

use common::*;
use opspace::nalgebra::DMatrix;
use opspace::*;
use serde_json::Value;

const TOL: f64 = 1e-9;

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matf(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vecf).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// The robots whose fixture a test below checks.
const CHECKED: &[&str] = &[
    "panda",
    "ur5",
    "kinova",
    "xarm7",
    "baxter",
    "talos",
    "icub",
    "icub_reduced",
    "romeo_laas_small",
    "tiago",
    "tiago_no_hand",
    "tiago_dual",
    "anymal",
    "go2",
];

fn check_robot(name: &str) {
    assert!(CHECKED.contains(&name), "{name}: not listed in CHECKED");
    let text =
        std::fs::read_to_string(root().join(format!("tests/fixtures/pinocchio/{name}.json")))
            .unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    let model = robot(name);
    let names: Vec<String> = fx["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    // Map the fixture's joint order to ours by name.
    assert_eq!(names.len(), model.dof(), "{name}: DoF");
    let perm: Vec<usize> = names.iter().map(|n| model.idx_v(n).unwrap()).collect();
    let to_ours = |x: &[f64]| {
        let mut y = vec![0.0; x.len()];
        for (i, &p) in perm.iter().enumerate() {
            y[p] = x[i];
        }
        y
    };
    let point = model
        .op_point(fx["frame"].as_str().unwrap(), [0.0; 3])
        .unwrap();
    let mut data = Data::new(&model);
    let n = model.dof();
    let mut jac = DMatrix::zeros(6, n);
    let mut worst = [0.0f64; 10];
    for s in fx["samples"].as_array().unwrap() {
        // The fixtures give one angle per joint; continuous joints take (cos, sin).
        let q = model
            .configuration_from_positions(&to_ours(&vecf(&s["q"])))
            .unwrap();
        let v = to_ours(&vecf(&s["v"]));
        let a = to_ours(&vecf(&s["a"]));
        let tau = to_ours(&vecf(&s["tau"]));
        let reorder = |m: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(m.nrows(), n);
            for (i, &p) in perm.iter().enumerate() {
                out.set_column(p, &m.column(i));
            }
            out
        };
        let reorder_sq = |m: &DMatrix<f64>| {
            let mut out = DMatrix::zeros(n, n);
            for (i, &p) in perm.iter().enumerate() {
                for (j, &r) in perm.iter().enumerate() {
                    out[(p, r)] = m[(i, j)];
                }
            }
            out
        };
        let a_ref = reorder_sq(&matf(&s["mass_matrix"]));
        let a_ours = crba(&model, &mut data, &q).unwrap().clone();
        worst[0] = worst[0].max(rel_to_size(a_ours.as_slice(), a_ref.as_slice()));

        frame_jacobian(
            &model,
            &mut data,
            &q,
            &point,
            ReferenceFrame::LocalWorldAligned,
            &mut jac,
        )
        .unwrap();
        let j_ref = reorder(&matf(&s["jacobian_lwa"]));
        worst[1] = worst[1].max(rel_to_size(jac.as_slice(), j_ref.as_slice()));
        frame_jacobian(
            &model,
            &mut data,
            &q,
            &point,
            ReferenceFrame::Local,
            &mut jac,
        )
        .unwrap();
        let j_ref = reorder(&matf(&s["jacobian_local"]));
        worst[2] = worst[2].max(rel_to_size(jac.as_slice(), j_ref.as_slice()));

        forward_kinematics(&model, &mut data, &q).unwrap();
        let pose = frame_pose(&model, &data, point.frame).unwrap();
        let r_ref = matf(&s["frame_rotation"]);
        let t_ref = vecf(&s["frame_translation"]);
        let r = pose.rotation.to_rotation_matrix();
        worst[3] = worst[3].max(rel_to_size(r.matrix().as_slice(), r_ref.as_slice()));
        worst[3] = worst[3].max(rel_to_size(pose.translation.vector.as_slice(), &t_ref));

        let t = rnea(&model, &mut data, &q, &v, &a).unwrap();
        worst[4] = worst[4].max(rel_to_size(t.as_slice(), &to_ours(&vecf(&s["rnea"]))));
        let g = gravity_forces(&model, &mut data, &q).unwrap();
        worst[5] = worst[5].max(rel_to_size(g.as_slice(), &to_ours(&vecf(&s["gravity"]))));
        let nle = nonlinear_effects(&model, &mut data, &q, &v).unwrap();
        worst[6] = worst[6].max(rel_to_size(nle.as_slice(), &to_ours(&vecf(&s["nle"]))));
        if s["aba"].is_null() {
            // Pinocchio's ABA is NaN here (a massless leaf): ours must say so.
            let e = aba(&model, &mut data, &q, &v, &tau).unwrap_err();
            assert!(matches!(e, Error::Singular { .. }), "{name}: {e}");
        } else {
            // Forward dynamics is a solve with A: its forward error carries cond(A) (iCub's
            // light hands make it 1e8), so the check is on the residuals
            // ‖A q̈ + b + g − τ‖ / ‖τ‖: ours is never worse than Pinocchio's (by 1e-9).
            let qdd = aba(&model, &mut data, &q, &v, &tau).unwrap().clone();
            let qdd_ref = to_ours(&vecf(&s["aba"]));
            let scale = max_abs(&tau).max(1.0);
            let nle_q = nonlinear_effects(&model, &mut data, &q, &v)
                .unwrap()
                .clone();
            let resid = |x: &[f64]| {
                let r = &a_ours * opspace::nalgebra::DVector::from_column_slice(x) + &nle_q
                    - opspace::nalgebra::DVector::from_column_slice(&tau);
                r.amax() / scale
            };
            worst[7] = worst[7].max(resid(qdd.as_slice()) - resid(&qdd_ref));
            worst[9] = worst[9].max(rel_to_size(qdd.as_slice(), &qdd_ref));
        }
        let jd = frame_bias_acceleration(&model, &mut data, &q, &v, &point).unwrap();
        worst[8] = worst[8].max(rel_to_size(jd.as_slice(), &vecf(&s["jdot_qdot"])));
    }
    let labels = [
        "mass matrix",
        "jacobian LWA",
        "jacobian LOCAL",
        "frame pose",
        "rnea",
        "gravity",
        "nle",
        "aba residual beyond Pinocchio's",
        "jdot_qdot",
        "aba (forward)",
    ];
    for (l, w) in labels.iter().zip(worst) {
        println!("{name:8} {l:15} max rel. error {w:.2e}");
        if l != &"aba (forward)" {
            assert!(w < TOL, "{name}: {l} differs from Pinocchio by {w:e}");
        }
    }
}

/// Every fixture is of a bundled robot and is checked by a test here.
#[test]
fn every_fixture_is_a_bundled_robot_checked_here() {
    let fixtures = fixture_robots();
    assert!(
        !fixtures.is_empty(),
        "no fixture in tests/fixtures/pinocchio"
    );
    let bundled = bundled_robots();
    for name in &fixtures {
        assert!(
            bundled.contains(name),
            "{name}: a fixture without robots/{name}.urdf"
        );
        assert!(
            CHECKED.contains(&name.as_str()),
            "{name}: a fixture no test checks"
        );
    }
}

#[test]
fn panda_matches_pinocchio() {
    check_robot("panda");
}

#[test]
fn ur5_matches_pinocchio() {
    check_robot("ur5");
}

#[test]
fn kinova_with_continuous_joints_matches_pinocchio() {
    check_robot("kinova");
}

#[test]
fn xarm7_matches_pinocchio() {
    check_robot("xarm7");
}

#[test]
fn baxter_tree_matches_pinocchio() {
    check_robot("baxter");
}

#[test]
fn talos_tree_44_dof_matches_pinocchio() {
    check_robot("talos");
}

// Real robots that the loader once refused, though Pinocchio loads them.

#[test]
fn icub_with_a_texture_without_file_matches_pinocchio() {
    check_robot("icub");
    check_robot("icub_reduced");
}

#[test]
fn romeo_matches_pinocchio() {
    check_robot("romeo_laas_small");
}

#[test]
fn tiago_mobile_manipulators_with_negative_antenna_inertias_match_pinocchio() {
    for name in ["tiago", "tiago_no_hand", "tiago_dual"] {
        let m = robot(name);
        assert!(
            m.warnings()
                .iter()
                .any(|w| w.contains("base_antenna_left_link") && w.contains("-3.534856e-8")),
            "{name}: {:?}",
            m.warnings()
        );
        check_robot(name);
    }
}

// Quadrupeds (benchmarked on a free-flyer; their free-flyer is checked against
// Pinocchio's by the Python tests).

#[test]
fn anymal_matches_pinocchio() {
    check_robot("anymal");
}

#[test]
fn go2_with_rotor_links_matches_pinocchio() {
    check_robot("go2");
}
