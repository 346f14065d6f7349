//! The standing scenarios in rapier: the whole-body controller keeps floating robots on
//! their feet for the whole run, with the numbers the scenario documents.

mod common;

use common::*;
use opspace::sim::scenarios::standing;

#[test]
fn talos_reaches_on_both_feet_for_ten_seconds() {
    let m = standing::talos_model(robot_builder("talos")).unwrap();
    let o = standing::run(&m, &standing::Options::talos()).unwrap();
    let s = &o.summary;
    println!("{}", serde_json::to_string_pretty(&s).unwrap());
    assert_eq!(s.diverged_at_s, None);
    assert!((s.simulated_s - 10.0).abs() < 1e-9);
    assert_eq!(s.failed_steps, 0);
    assert_eq!(s.max_unactuated_torque, 0.0);
    assert!(s.peak_effort_ratio <= 1.0 + 1e-9);
    assert!(
        s.max_foot_slip_m.unwrap() < 1e-3,
        "slip {:?}",
        s.max_foot_slip_m
    );
    assert!(s.min_com_support_margin_m.unwrap() > 0.0);
    assert!(s.max_friction_ratio.unwrap() <= 1.0);
    assert!(s.max_tracking_error_m < 0.02);
    let (mut w, q0) = standing::controller(&m, &standing::Options::talos()).unwrap();
    let mut data = opspace::Data::new(&m);
    w.step(&m, &mut data, &q0, &vec![0.0; m.dof()]).unwrap();
    println!("Talos QP size {:?}", w.qp_size());
}

#[test]
fn solo_shifts_its_trunk_on_four_feet() {
    let m = floating_base("solo12");
    let o = standing::run(&m, &standing::Options::solo()).unwrap();
    let s = &o.summary;
    println!("{}", serde_json::to_string_pretty(&s).unwrap());
    assert_eq!(s.diverged_at_s, None);
    assert_eq!(s.failed_steps, 0);
    assert_eq!(s.max_unactuated_torque, 0.0);
    assert!(
        s.max_foot_slip_m.unwrap() < 1e-3,
        "slip {:?}",
        s.max_foot_slip_m
    );
    assert!(s.min_com_support_margin_m.unwrap() > 0.0);
    assert!(s.max_tracking_error_m < 0.01);
    let (mut w, q0) = standing::controller(&m, &standing::Options::solo()).unwrap();
    let mut data = opspace::Data::new(&m);
    w.step(&m, &mut data, &q0, &vec![0.0; m.dof()]).unwrap();
    println!("Solo QP size {:?}", w.qp_size());
}

#[test]
fn the_mobile_panda_reaches_on_its_actuated_base() {
    let m = planar_panda();
    let o = standing::run(&m, &standing::Options::mobile_panda()).unwrap();
    let s = &o.summary;
    println!("{}", serde_json::to_string_pretty(&s).unwrap());
    assert_eq!(s.diverged_at_s, None);
    assert_eq!(s.failed_steps, 0);
    assert!(s.max_tracking_error_m < 0.01);
}
