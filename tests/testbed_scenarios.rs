//! The paper's claims in motion, in rapier.

use opspace::sim::scenarios::{
    dextrous, dynamic_consistency, effective_mass, limits, mobile, prismatic,
};
use opspace::sim::Outcome;

mod common;
use common::robot;

fn print<S: serde::Serialize>(r: &Outcome<S>) {
    println!("{}: {}", r.name, r.summary_json());
}

#[test]
fn null_space_torques_through_n_transpose_leave_the_path_unchanged() {
    for (name, frame, amplitude) in [("panda", "panda_hand", 20.0), ("spatial_9dof", "tool", 2.0)] {
        let model = robot(name);
        let mut dev = Vec::new();
        let mut diverged = Vec::new();
        for dt in [1e-3, 2.5e-4] {
            let options = dynamic_consistency::Options {
                frame: frame.into(),
                duration: 2.0,
                amplitude,
                dt,
            };
            let r = dynamic_consistency::run(&model, &options).unwrap();
            print(&r);
            let s = &r.summary;
            dev.push((s.deviation_consistent_m, s.deviation_pseudoinverse_m));
            assert!(s.max_tracking_error_m < 1e-2, "{name}: tracking");
            // Through Nᵀ the run never diverges; through the pseudoinverse projector it
            // may (the nine-DoF system's light mini does within 16–25 ms at either dt).
            assert_eq!(s.consistent_diverged_at_s, None, "{name}");
            diverged.push(s.pseudoinverse_diverged_at_s.is_some());
        }
        println!("{name}: deviation under null-space torques, Nᵀ: {:.2e} m (1 ms) → {:.2e} m (0.25 ms); I − JᵀJ⁺ᵀ: {:.2e} → {:.2e} m", dev[0].0, dev[1].0, dev[0].1, dev[1].1);
        // Through Nᵀ what remains is discretization: it shrinks with dt. Through the
        // pseudoinverse projector it is a dynamic effect: it does not.
        assert!(dev[1].0 < 0.5 * dev[0].0, "{name}: {dev:?}");
        assert!(dev[1].1 > 10.0 * dev[1].0, "{name}: {dev:?}");
        if !diverged.contains(&true) {
            assert!((dev[1].1 / dev[0].1 - 1.0).abs() < 0.5, "{name}: {dev:?}");
        } else {
            assert_eq!(diverged, [true, true], "{name}: diverges at one dt only");
        }
    }
}

#[test]
fn dextrous_potential_keeps_the_ten_dof_mini_away_from_its_limits_too() {
    let model = robot("artisan_10dof");
    let r = dextrous::run(&model, &dextrous::Options::default()).unwrap();
    print(&r);
    let without = r.summary.without_dextrous.time_share_at_a_limit;
    let with = r.summary.with_dextrous.time_share_at_a_limit;
    assert!(
        with < 0.5 * without.max(1e-9) || (with == 0.0 && without == 0.0),
        "with {with} vs without {without}"
    );
    assert!(
        r.summary.with_dextrous.final_mean_mid_range_distance
            < r.summary.without_dextrous.final_mean_mid_range_distance
    );
}

#[test]
fn dextrous_potential_keeps_the_mini_away_from_its_limits() {
    let model = robot("spatial_9dof");
    let r = dextrous::run(&model, &dextrous::Options::default()).unwrap();
    print(&r);
    let without = r.summary.without_dextrous.time_share_at_a_limit;
    let with = r.summary.with_dextrous.time_share_at_a_limit;
    assert!(
        without > 0.2,
        "without the potential the mini should sit on its limits: {without}"
    );
    assert!(with < 0.5 * without, "with {with} vs without {without}");
    assert!(
        r.summary.with_dextrous.final_mean_mid_range_distance
            < 0.7 * r.summary.without_dextrous.final_mean_mid_range_distance
    );
    assert!(
        r.summary.with_dextrous.max_tracking_error_m
            < r.summary.without_dextrous.max_tracking_error_m
    );
    // The time series as CSV: a header and one row per step.
    let dir = std::env::temp_dir().join(format!("opspace-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (label, series) in &r.runs {
        let path = dir.join(format!("{label}.csv"));
        series.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), series.t.len() + 1);
        let head = text.lines().next().unwrap();
        assert!(head.starts_with("t,q0,"));
        let width = head.split(',').count();
        assert!(
            text.lines().skip(1).all(|l| l.split(',').count() == width),
            "rows and header differ in width"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_end_effector_feels_the_light_mini_not_the_heavy_macro() {
    let model = robot("spatial_9dof");
    let q = model.mid_range();
    let options = effective_mass::Options {
        q: Some(q),
        ..Default::default()
    };
    let r = effective_mass::run(&model, &options).unwrap();
    print(&r);
    let s = &r.summary;
    for (axis, m) in [("x", &s.x), ("y", &s.y), ("z", &s.z)] {
        let measured = m.measured_kg;
        let whole = m.predicted_whole_kg;
        let mini = m.mini_alone_kg;
        let macro_rigid = m.macro_with_rigid_mini_kg;
        assert!(
            (measured - whole).abs() < 1e-3 * whole,
            "{axis}: measured {measured} vs 1/(uᵀΛ⁻¹u) {whole}"
        );
        assert!(
            whole <= mini * (1.0 + 1e-9),
            "{axis}: whole {whole} > mini {mini}"
        );
        assert!(
            macro_rigid > 10.0 * whole,
            "{axis}: macro with rigid mini {macro_rigid} vs {whole}"
        );
    }
}

#[test]
fn prismatic_structure_feels_exactly_the_mini_for_any_macro_mass() {
    let model = robot("cartesian_macro_mini");
    let options = prismatic::Options::default();
    assert_eq!(options.factors, [0.01, 1.0, 100.0]);
    let r = prismatic::run(&model, &options).unwrap();
    print(&r);
    for f in &r.summary.factors {
        for (axis, m) in [("x", &f.x), ("y", &f.y), ("z", &f.z)] {
            let (measured, mini) = (m.measured_kg, m.mini_alone_kg);
            assert!(
                (measured - mini).abs() < 1e-6 * mini,
                "factor {} {axis}: {measured} vs {mini}",
                f.factor
            );
        }
    }
    let light = r.summary.factors[0].macro_mass_kg;
    let heavy = r.summary.factors[2].macro_mass_kg;
    assert!(heavy / light > 9e3);
}

/// The hierarchy holds the tool (level 1) whatever level 2 asks; at equal priority the
/// conflict pulls the tool off its pose.
#[test]
fn priority_scenario_shows_the_hierarchy() {
    use opspace::sim::scenarios::priority;
    let model = robot("spatial_9dof");
    let r = priority::run(&model, &priority::Options::default()).unwrap();
    let (h, f) = (&r.summary.hierarchy, &r.summary.flat);
    println!(
        "{}",
        serde_json::to_string_pretty(&r.summary_json()).unwrap()
    );
    assert!(h.diverged_at_s.is_none() && f.diverged_at_s.is_none());
    assert!(
        h.max_tool_position_error_m < 1e-3,
        "{}",
        h.max_tool_position_error_m
    );
    assert!(h.max_tool_orientation_error_rad < 1e-2);
    assert!(f.max_tool_position_error_m > 10.0 * h.max_tool_position_error_m);
    // Level 2 still moves toward its target in the freedom level 1 leaves.
    assert!(h.secondary_error_end_m < h.secondary_error_start_m);
    assert_eq!(r.runs.len(), 2);
}

#[test]
fn mobile_manipulator_tool_feels_the_arm_not_the_base_or_its_gears() {
    let model = common::mobile_panda();
    assert_eq!((model.nq(), model.dof()), (12, 11));
    let r = mobile::run(&model, &mobile::Options::default()).unwrap();
    print(&r);
    let s = &r.summary;
    for (label, run) in [("plain", &s.plain), ("geared", &s.geared)] {
        let e = &run.effective_mass;
        for (axis, m) in [("x", &e.x), ("y", &e.y), ("z", &e.z)] {
            // Rapier's push measures what 1/(uᵀΛ_O⁻¹u) predicts ...
            let rel = (m.measured_kg - m.predicted_whole_kg).abs() / m.predicted_whole_kg;
            assert!(
                rel < 1e-6,
                "{label} {axis}: measured {} vs {}",
                m.measured_kg,
                m.predicted_whole_kg
            );
            // ... no more than the arm alone (Theorem 1 along one direction: the
            // pushed effective mass of the whole is at most the mini's) ...
            assert!(
                m.predicted_whole_kg <= m.mini_alone_kg * (1.0 + 1e-9),
                "{label} {axis}"
            );
            // ... and far less than the base pushed with the arm locked.
            assert!(
                m.macro_with_rigid_mini_kg > 5.0 * m.predicted_whole_kg,
                "{label} {axis}"
            );
        }
        for (r, lb) in run.theorem1_ratios.iter().zip(&run.theorem1_lower_bounds) {
            assert!(
                *r <= 1.0 + 1e-9 && *r >= lb - 1e-9,
                "{label}: {r} vs bound {lb}"
            );
        }
    }
    // The armature: the base pushed with the arm locked gets heavier by about the
    // armature (x, y: the base's translations carry it directly) ...
    assert!(
        s.geared.effective_mass.x.macro_with_rigid_mini_kg
            > s.plain.effective_mass.x.macro_with_rigid_mini_kg + 0.5 * s.macro_armature
    );
    // ... the tool's effective mass rises only toward the arm's, never past it, and the
    // arm alone is unchanged.
    for (g, p) in [
        (&s.geared.effective_mass.x, &s.plain.effective_mass.x),
        (&s.geared.effective_mass.y, &s.plain.effective_mass.y),
        (&s.geared.effective_mass.z, &s.plain.effective_mass.z),
    ] {
        assert!(g.predicted_whole_kg >= p.predicted_whole_kg * (1.0 - 1e-9));
        assert!(g.predicted_whole_kg <= g.mini_alone_kg * (1.0 + 1e-9));
        assert!((g.mini_alone_kg - p.mini_alone_kg).abs() < 1e-12 * p.mini_alone_kg);
    }
    let bad = mobile::Options {
        macro_armature: f64::NAN,
        ..Default::default()
    };
    assert!(mobile::run(&model, &bad)
        .unwrap_err()
        .to_string()
        .contains("macro_armature"));
}

/// The limits scenario in rapier (joint limits not enforced by the engine): the QP never
/// exceeds an effort, velocity or position limit and tracks at least as well as the
/// paper's law with its torques clipped, which does exceed them — on the Panda and on the
/// nine-DoF macro/mini system, whose light mini saturates first.
#[test]
fn the_qp_keeps_every_limit_where_clipping_does_not() {
    for (name, options) in [
        (
            "panda",
            limits::Options {
                frame: "panda_hand".into(),
                first_mini_joint: None,
                ..Default::default()
            },
        ),
        ("spatial_9dof", limits::Options::default()),
    ] {
        let model = robot(name);
        let r = limits::run(&model, &options).unwrap();
        print(&r);
        let (c, q) = (&r.summary.clipped, &r.summary.qp);
        assert_eq!(q.diverged_at_s, None, "{name}");
        assert_eq!(q.position_violations, 0, "{name}: position");
        assert_eq!(q.velocity_violations, 0, "{name}: velocity");
        assert_eq!(q.effort_violations, 0, "{name}: effort");
        assert_eq!(q.fallback_steps, 0, "{name}: every step computed");
        assert!(q.peak_requested_effort_ratio <= 1.0 + 1e-9, "{name}");
        assert!(
            c.peak_requested_effort_ratio > 2.0,
            "{name}: the law asks beyond the limits"
        );
        assert!(
            c.position_violations + c.velocity_violations > 0,
            "{name}: clipping alone exceeds a limit"
        );
        assert!(
            q.max_tool_error_second_half_m <= c.max_tool_error_second_half_m + 1e-3,
            "{name}: the QP tracks at least as well ({} vs {})",
            q.max_tool_error_second_half_m,
            c.max_tool_error_second_half_m
        );
    }
}
