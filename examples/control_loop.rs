//! A control loop embedded in a Rust process: the nine-DoF macro/mini system follows a
//! 0.6 m straight line with the dextrous dynamic coordination of paper §4, integrated
//! here with the articulated-body algorithm at 1 kHz. Every step allocates nothing.
//!
//! `cargo run --release --example control_loop`

use opspace::control::{Controller, Gains, NullSpaceObjective, Target, Task};
use opspace::nalgebra::{Vector3, Vector6};
use opspace::*;

fn main() -> Result<()> {
    let model = Model::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robots/spatial_9dof.urdf"
    ))?;
    let tool = model.op_point("tool", [0.0; 3])?;
    let mini: Vec<usize> = (model.idx_v("mini_joint1")?..model.dof()).collect();
    let mut ctl = Controller::new(&model, Task::pose(tool))?
        .with_gains(Gains::critically_damped(15.0, 15.0))
        .with_objective(NullSpaceObjective::dextrous(&model, &mini, 100.0)?)
        .with_objective(NullSpaceObjective::damping(10.0).mass_weighted())
        .monitor_joints(&model, &mini)?;
    let mut data = Data::new(&model);
    let (mut q, mut v) = (model.mid_range(), vec![0.0; model.dof()]);
    forward_kinematics(&model, &mut data, &q)?;
    let (rot0, pos0) = op_point_position(&model, &data, &tool)?;
    let dir = Vector3::new(0.5, 0.3, -0.2);
    let dt = 1e-3;
    for i in 0..4000 {
        let t = i as f64 * dt;
        let s = (t / 3.0).min(1.0);
        let p = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
        let pd = if t < 3.0 {
            (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / 3.0
        } else {
            0.0
        };
        let target = Target {
            position: pos0 + dir * p,
            rotation: rot0,
            velocity: Vector6::new(dir.x * pd, dir.y * pd, dir.z * pd, 0.0, 0.0, 0.0),
            acceleration: Vector6::zeros(),
        };
        let tau = ctl.step(&model, &mut data, &q, &v, &target)?.clone();
        let qdd = aba(&model, &mut data, &q, &v, tau.as_slice())?;
        for k in 0..model.dof() {
            v[k] += dt * qdd[k];
            q[k] += dt * v[k];
        }
        if i % 500 == 0 {
            let d = ctl.diagnostics();
            println!(
                "t = {t:4.2} s  position error {:6.2} mm  orientation error {:.1e} rad  mini distance to mid-range max {:.2} mean {:.2}",
                1e3 * d.position_error, d.orientation_error, d.max_mid_range_distance, d.mean_mid_range_distance
            );
        }
    }
    Ok(())
}
