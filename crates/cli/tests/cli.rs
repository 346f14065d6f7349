//! The command line on the bundled robots and on a real URDF: exit codes, --json output
//! that parses, one-line errors, and the demo (the README's first command).

use std::process::{Command, Stdio};

use opspace::control::{MacroMini, Split, Task};
use opspace::rand::{rngs::SmallRng, SeedableRng};

fn opspace(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_opspace"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn inspect_lists_the_tree_and_the_problems() {
    let (code, out, _) = opspace(&["inspect", "robots/panda.urdf"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("9 DoF") && out.contains("panda_joint4") && out.contains("mimics"),
        "{out}"
    );
    let (code, out, _) = opspace(&["inspect", "robots/talos.urdf", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dof"], 44);
    assert_eq!(v["joints"].as_array().unwrap().len(), 44);
    // Spherical joints (pybullet's humanoid): their quaternion and three angular
    // velocities, no axis.
    let humanoid = "tests/fixtures/pybullet_humanoid/humanoid.urdf";
    let (code, out, _) = opspace(&["inspect", humanoid]);
    assert_eq!(code, 0);
    let chest = out.lines().find(|l| l.contains(" chest [")).unwrap();
    assert!(
        chest.contains("[spherical]")
            && chest.contains("q = (qx, qy, qz, qw), v = (wx, wy, wz)")
            && !chest.contains("axis"),
        "{chest}"
    );
    let (code, out, _) = opspace(&["inspect", humanoid, "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let chest = &v["joints"][0];
    assert_eq!(chest["name"], "chest");
    assert_eq!(chest["type"], "spherical");
    assert_eq!(
        (chest["nq"].as_u64(), chest["nv"].as_u64()),
        (Some(4), Some(3))
    );
    assert_eq!(chest["velocity_names"][2], "chest.wz");
}

#[test]
fn inertia_reports_theorem_1_and_parses_as_json() {
    let (code, out, _) = opspace(&[
        "inertia",
        "robots/spatial_9dof.urdf",
        "--frame",
        "tool",
        "--split",
        "mini_joint1",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ratios = v["analysis"]["ratios"].as_array().unwrap();
    let bounds = v["analysis"]["lower_bounds"].as_array().unwrap();
    for (r, b) in ratios.iter().zip(bounds) {
        let (r, b) = (r.as_f64().unwrap(), b.as_f64().unwrap());
        assert!(r <= 1.0 + 1e-9 && r >= b * (1.0 - 1e-9));
    }
    assert!(v["effective_masses"]["x"]["whole_pushed"].as_f64().unwrap() > 0.0);
    let (code, out, _) = opspace(&[
        "inertia",
        "robots/spatial_9dof.urdf",
        "--frame",
        "tool",
        "--split",
        "mini_joint1",
        "--samples",
        "50",
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["ratio_stats"].as_array().unwrap().len(), 6);
    // The statistics are the library's own (`MacroMini::sample_theorem1`; the test and the
    // binary are compiled separately, so to rounding).
    let model = opspace::Model::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/spatial_9dof.urdf"
    ))
    .unwrap();
    let tool = model.op_point("tool", [0.0; 3]).unwrap();
    let mut mm =
        MacroMini::new(&model, Task::pose(tool), Split::Joint("mini_joint1".into())).unwrap();
    let mut data = opspace::Data::new(&model);
    let stats = mm
        .sample_theorem1(&model, &mut data, 50, &mut SmallRng::seed_from_u64(3))
        .unwrap();
    for (s, j) in stats
        .ratio_stats
        .iter()
        .zip(v["ratio_stats"].as_array().unwrap())
    {
        let close = |a: Option<f64>, b: Option<f64>| (a.unwrap() - b.unwrap()).abs() < 1e-12;
        assert!(close(j["median"].as_f64(), s.median), "{j} vs {s:?}");
        assert!(close(j["min"].as_f64(), s.min), "{j} vs {s:?}");
        assert_eq!(j["share_bound_tight"].as_f64(), Some(s.share_bound_tight));
    }
    assert!((v["min_margin"].as_f64().unwrap() - stats.min_margin.unwrap()).abs() < 1e-12);
    let (code, out, _) = opspace(&[
        "inertia",
        "robots/xarm7.urdf",
        "--frame",
        "link7",
        "--split",
        "joint2",
        "--q",
        "0,0.3,0.1,0.8,0.2,1.0,0.3",
    ]);
    assert_eq!(code, 0, "{out}");
}

#[test]
fn errors_are_one_line_with_a_non_zero_exit() {
    let dir = std::env::temp_dir().join(format!("opspace-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name='x'><link name='a'></robot>").unwrap();
    let (code, _, err) = opspace(&["inspect", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.starts_with("opspace: error: malformed URDF"), "{err}");
    let (code, _, err) = opspace(&[
        "inertia",
        "robots/spatial_9dof.urdf",
        "--frame",
        "tool",
        "--split",
        "macro_waist",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("n_M ≥ 1"), "{err}");
    let (code, _, err) = opspace(&[
        "inertia",
        "robots/spatial_9dof.urdf",
        "--frame",
        "nope",
        "--split",
        "mini_joint1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("unknown frame 'nope'"), "{err}");
    let (code, _, _) = opspace(&["inertia", "robots/spatial_9dof.urdf"]);
    assert_eq!(code, 2, "a usage error");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn simulate_writes_csv_and_the_demo_runs() {
    let dir = std::env::temp_dir().join(format!("opspace-cli-sim-{}", std::process::id()));
    let (code, out, _) = opspace(&["simulate", "effective-mass", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("x.measured_kg"));
    assert!(dir.join("effective_mass_summary.json").exists());
    let (code, out, _) = opspace(&[
        "simulate",
        "dynamic-consistency",
        "--duration",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}");
    let csv = std::fs::read_to_string(dir.join("dynamic_consistency_undisturbed.csv")).unwrap();
    // The mobile manipulator runs on its bundled robot (a planar base: nq ≠ nv).
    let (code, out, _) = opspace(&["simulate", "mobile", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("geared.effective_mass.x.measured_kg"), "{out}");
    assert!(dir.join("mobile_summary.json").exists());
    assert_eq!(csv.lines().count(), 501);
    let demo = dir.join("demo");
    let (code, out, _) = opspace(&["demo", "--out", demo.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}");
    for claim in [
        "[Theorem 1]",
        "[Corollary 2]",
        "[Reduced effective inertia",
        "[Mobile manipulator",
        "[Prismatic",
        "[Dynamic consistency",
        "[Dextrous coordination",
    ] {
        assert!(out.contains(claim), "{claim} missing from the demo report");
    }
    assert!(
        demo.join("report.txt").exists()
            && demo
                .join("dextrous_coordination_with_dextrous.csv")
                .exists()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_disk_is_an_error_line() {
    // `opspace inspect … | head -1`: the reader goes away after one line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_opspace"))
        .args(["inspect", "robots/talos.urdf"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.code() == Some(141) || out.status.success(),
        "status {:?}",
        out.status
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // `> /dev/full`.
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let out = Command::new(env!("CARGO_BIN_EXE_opspace"))
            .args(["inspect", "robots/talos.urdf"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.starts_with("opspace: error: writing the output"),
            "{err}"
        );
    }
}

#[test]
fn bad_options_are_errors_not_panics_or_endless_runs() {
    for (args, code, needle) in [
        (
            &["simulate", "dextrous", "--duration=-1.5"][..],
            1,
            "duration",
        ),
        (
            &["simulate", "dynamic-consistency", "--duration", "nan"],
            1,
            "duration",
        ),
        (
            &["simulate", "dynamic-consistency", "--duration", "inf"],
            1,
            "duration",
        ),
        (
            &["simulate", "dynamic-consistency", "--duration", "1e9"],
            1,
            "steps",
        ),
        (
            &[
                "inertia",
                "robots/spatial_9dof.urdf",
                "--frame",
                "tool",
                "--split",
                "mini_joint1",
                "--samples",
                "0",
            ],
            2,
            "--samples",
        ),
    ] {
        let (c, _, err) = opspace(args);
        assert_eq!(c, code, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn armature_option_reaches_the_analysis_and_inspect() {
    let ratios = |extra: &[&str]| -> Vec<f64> {
        let mut args = vec![
            "inertia",
            "robots/spatial_9dof.urdf",
            "--frame",
            "tool",
            "--split",
            "mini_joint1",
            "--json",
        ];
        args.extend_from_slice(extra);
        let (code, out, err) = opspace(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["analysis"]["ratios"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_f64().unwrap())
            .collect()
    };
    let plain = ratios(&[]);
    let geared = ratios(&[
        "--armature",
        "macro_waist=1e5,macro_shoulder=1e5,macro_elbow=1e5",
    ]);
    // A heavily geared macro: the tool feels the mini's inertia (ratios → 1), not more.
    for (p, g) in plain.iter().zip(&geared) {
        assert!(*g >= *p - 1e-12 && *g <= 1.0 + 1e-9, "{p} → {g}");
    }
    assert!(geared.iter().all(|g| *g > 0.999), "{geared:?}");
    let (code, out, _) = opspace(&[
        "inspect",
        "robots/ur5.urdf",
        "--json",
        "--armature",
        "elbow_joint=0.75",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joints"][2]["armature"].as_f64(), Some(0.75));
    let (code, out, _) = opspace(&[
        "inspect",
        "robots/ur5.urdf",
        "--json",
        "--payload",
        "tool0=2.5",
    ]);
    assert_eq!(code, 0);
    let with: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(with["payloads"][0].as_str(), Some("payload_tool0"));
    let gained = with["moving_mass"].as_f64().unwrap() - v["moving_mass"].as_f64().unwrap();
    assert!((gained - 2.5).abs() < 1e-12, "{gained}");
    let (code, _, err) = opspace(&["inspect", "robots/ur5.urdf", "--armature", "nope=1"]);
    assert_eq!(code, 1);
    assert!(err.contains("unknown joint 'nope'"), "{err}");
    let (code, _, err) = opspace(&["inspect", "robots/ur5.urdf", "--armature", "elbow_joint"]);
    assert_eq!(code, 2);
    assert!(err.contains("JOINT=VALUE"), "{err}");
}

#[test]
fn inertia_of_several_frames_is_the_stacked_analysis() {
    // Talos's two hands on a floating trunk: the free-flyer is the macro, the torso and
    // both arms the mini (everything else locked), m = 12.
    let urdf = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/talos.urdf"
    ))
    .unwrap();
    let lock: Vec<String> = urdf
        .split("<joint name=\"")
        .skip(1)
        .filter_map(|s| {
            let (name, rest) = s.split_once('"')?;
            let moving = ["revolute", "continuous", "prismatic"]
                .iter()
                .any(|t| rest.trim_start().starts_with(&format!("type=\"{t}\"")));
            (moving && !name.starts_with("arm_") && !name.starts_with("torso_"))
                .then(|| format!("{name}=0"))
        })
        .collect();
    assert!(lock.len() > 20);
    let lock = lock.join(",");
    let (code, out, err) = opspace(&[
        "inertia",
        "robots/talos.urdf",
        "--floating-base",
        "--lock",
        &lock,
        "--frame",
        "gripper_left_base_link,gripper_right_base_link",
        "--split",
        "torso_1_joint",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["m"].as_u64(), v["n_macro"].as_u64(), v["n_mini"].as_u64()),
        (Some(12), Some(6), Some(16))
    );
    let ratios = v["ratios"].as_array().unwrap();
    let bounds = v["lower_bounds"].as_array().unwrap();
    assert_eq!(ratios.len(), 12);
    for (r, b) in ratios.iter().zip(bounds) {
        let (r, b) = (r.as_f64().unwrap(), b.as_f64().unwrap());
        assert!(r <= 1.0 + 1e-9 && r >= b - 1e-9, "{r} vs {b}");
    }
    assert!(v["eq5_residual"].as_f64().unwrap() < 1e-9);
    // Samples, and the assumptions' errors name the joint at fault.
    let (code, out, _) = opspace(&[
        "inertia",
        "robots/talos.urdf",
        "--floating-base",
        "--lock",
        &lock,
        "--frame",
        "gripper_left_base_link,gripper_right_base_link",
        "--split",
        "torso_1_joint",
        "--samples",
        "50",
    ]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("m = 12") && out.contains("Eq. 5 residual"),
        "{out}"
    );
    let (code, _, err) = opspace(&[
        "inertia",
        "robots/talos.urdf",
        "--floating-base",
        "--frame",
        "gripper_left_base_link,gripper_right_base_link",
        "--split",
        "torso_1_joint",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("neither a macro joint"), "{err}");
    let (code, _, err) = opspace(&[
        "inertia",
        "robots/talos.urdf",
        "--frame",
        "a,,b",
        "--split",
        "torso_1_joint",
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn study_needs_a_spec_file() {
    let (code, _, err) = opspace(&["study", "no/such/spec.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is not a file"), "{err}");
}

#[test]
fn hostile_options_of_the_newer_surfaces_are_one_line_errors() {
    let dir = std::env::temp_dir().join(format!("opspace-cli-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("o");
    // A recording to a file that cannot be written: one line, exit 1, before any work.
    let (code, _, err) = opspace(&[
        "simulate",
        "dynamic-consistency",
        "--duration",
        "0.05",
        "--out",
        out.to_str().unwrap(),
        "--rerun",
        "/nonexistent-dir/x.rrd",
    ]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("x.rrd"), "{err}");
    // A joint given twice: refused, not the last one kept.
    for opt in ["--armature", "--lock"] {
        let (code, _, err) = opspace(&[
            "inspect",
            "robots/spatial_9dof.urdf",
            opt,
            "mini_joint1=0.1,mini_joint1=0.2",
        ]);
        assert_ne!(code, 0, "{opt}: {err}");
        assert!(err.contains("more than once"), "{opt}: {err}");
    }
    // A split at a later axis of a multi-axis joint: an error naming the joint.
    let (code, _, err) = opspace(&[
        "inertia",
        "robots/mobile_panda.urdf",
        "--frame",
        "tool",
        "--split",
        "base_joint.wz",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("base_joint") && !err.contains("panicked"),
        "{err}"
    );
    // A structural singularity is among the problems `inspect` reports.
    let (code, text, _) = opspace(&["inspect", "robots/spatial_9dof.urdf", "--floating-base"]);
    if code == 0 {
        assert!(text.contains("singular at every configuration"), "{text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
