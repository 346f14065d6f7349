//! The paper's claims in motion, in rapier.

use nalgebra::Vector3;
use opspace_core::*;
use opspace_sim::scenarios;

mod common;
use common::robot;

fn print(r: &scenarios::ScenarioResult) {
    for (k, v) in &r.summary {
        println!("{}: {k} = {v:.6e}", r.name);
    }
}

#[test]
fn null_space_torques_through_n_transpose_leave_the_path_unchanged() {
    for (name, frame, amplitude) in [("panda", "panda_hand", 20.0), ("spatial_9dof", "tool", 2.0)] {
        let model = robot(name);
        let mut dev = Vec::new();
        for dt in [1e-3, 2.5e-4] {
            let r = scenarios::dynamic_consistency(&model, frame, 2.0, amplitude, dt).unwrap();
            print(&r);
            dev.push((
                r.get("deviation_consistent_m").unwrap(),
                r.get("deviation_pseudoinverse_m").unwrap(),
            ));
            assert!(
                r.get("max_tracking_error_m").unwrap() < 1e-2,
                "{name}: tracking"
            );
        }
        println!("{name}: deviation under null-space torques, Nᵀ: {:.2e} m (1 ms) → {:.2e} m (0.25 ms); I − JᵀJ⁺ᵀ: {:.2e} → {:.2e} m", dev[0].0, dev[1].0, dev[0].1, dev[1].1);
        // Through Nᵀ what remains is discretization: it shrinks with dt. Through the
        // pseudoinverse projector it is a dynamic effect: it does not.
        assert!(dev[1].0 < 0.5 * dev[0].0, "{name}: {dev:?}");
        assert!(dev[1].1 > 10.0 * dev[1].0, "{name}: {dev:?}");
        assert!((dev[1].1 / dev[0].1 - 1.0).abs() < 0.5, "{name}: {dev:?}");
    }
}

#[test]
fn dextrous_potential_keeps_the_ten_dof_mini_away_from_its_limits_too() {
    let model = robot("artisan_10dof");
    let r = scenarios::dextrous_coordination(
        &model,
        "tool",
        "mini_joint1",
        Vector3::new(0.5, 0.3, -0.2),
        3.0,
        100.0,
    )
    .unwrap();
    print(&r);
    let without = r.get("without_dextrous.time_share_at_a_limit").unwrap();
    let with = r.get("with_dextrous.time_share_at_a_limit").unwrap();
    assert!(
        with < 0.5 * without.max(1e-9) || (with == 0.0 && without == 0.0),
        "with {with} vs without {without}"
    );
    assert!(
        r.get("with_dextrous.final_mean_mid_range_distance")
            .unwrap()
            < r.get("without_dextrous.final_mean_mid_range_distance")
                .unwrap()
    );
}

#[test]
fn dextrous_potential_keeps_the_mini_away_from_its_limits() {
    let model = robot("spatial_9dof");
    let r = scenarios::dextrous_coordination(
        &model,
        "tool",
        "mini_joint1",
        Vector3::new(0.5, 0.3, -0.2),
        3.0,
        100.0,
    )
    .unwrap();
    print(&r);
    let without = r.get("without_dextrous.time_share_at_a_limit").unwrap();
    let with = r.get("with_dextrous.time_share_at_a_limit").unwrap();
    assert!(
        without > 0.2,
        "without the potential the mini should sit on its limits: {without}"
    );
    assert!(with < 0.5 * without, "with {with} vs without {without}");
    assert!(
        r.get("with_dextrous.final_mean_mid_range_distance")
            .unwrap()
            < 0.7
                * r.get("without_dextrous.final_mean_mid_range_distance")
                    .unwrap()
    );
    assert!(
        r.get("with_dextrous.max_tracking_error_m").unwrap()
            < r.get("without_dextrous.max_tracking_error_m").unwrap()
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
    let q = model.neutral();
    let r = scenarios::effective_mass(&model, "tool", "mini_joint1", &q).unwrap();
    print(&r);
    for axis in ["x", "y", "z"] {
        let measured = r.get(&format!("{axis}.measured_kg")).unwrap();
        let whole = r.get(&format!("{axis}.predicted_whole_kg")).unwrap();
        let mini = r.get(&format!("{axis}.mini_alone_kg")).unwrap();
        let macro_rigid = r.get(&format!("{axis}.macro_with_rigid_mini_kg")).unwrap();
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
    let urdf = std::fs::read_to_string(format!(
        "{}/../../robots/cartesian_macro_mini.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let factors = [0.01, 1.0, 100.0];
    let r = scenarios::prismatic_sweep(&urdf, "tool", "mini_x_joint", &factors).unwrap();
    print(&r);
    for f in factors {
        for axis in ["x", "y", "z"] {
            let measured = r.get(&format!("factor_{f}.{axis}.measured_kg")).unwrap();
            let mini = r.get(&format!("factor_{f}.{axis}.mini_alone_kg")).unwrap();
            assert!(
                (measured - mini).abs() < 1e-6 * mini,
                "factor {f} {axis}: {measured} vs {mini}"
            );
        }
    }
    let light = r.get("factor_0.01.macro_mass_kg").unwrap();
    let heavy = r.get("factor_100.macro_mass_kg").unwrap();
    assert!(heavy / light > 9e3);
}
