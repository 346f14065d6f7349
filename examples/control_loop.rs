//! A control loop embedded in a Rust process: the nine-DoF macro/mini system follows a
//! 0.6 m straight line with the dextrous dynamic coordination of paper §4, integrated
//! here with the articulated-body algorithm at 1 kHz, within its effort, velocity and
//! position limits (the controller's QP). Every step allocates nothing: the torque is
//! copied into a buffer made before the loop. At the end the example reports the largest
//! |τ|/τ_max and the smallest distance of any joint to its position limits.
//!
//! `cargo run --release --example control_loop`

use opspace::control::{ControlLimits, Controller, Gains, NullSpaceObjective, Target, Task};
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
        .monitor_joints(&model, &mini)?
        .with_limits(&model, ControlLimits::from_model(&model))?;
    let mut data = Data::new(&model);
    let (mut q, mut v) = (model.mid_range(), vec![0.0; model.dof()]);
    forward_kinematics(&model, &mut data, &q)?;
    let (rot0, pos0) = op_point_position(&model, &data, &tool)?;
    let dir = Vector3::new(0.5, 0.3, -0.2);
    let dt = 1e-3;
    let n = model.dof();
    let mut tau = vec![0.0; n];
    let (mut peak, mut margin) = (0.0f64, f64::INFINITY);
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
        tau.copy_from_slice(ctl.step(&model, &mut data, &q, &v, &target)?.as_slice());
        let qdd = aba(&model, &mut data, &q, &v, &tau)?;
        for k in 0..n {
            v[k] += dt * qdd[k];
            q[k] += dt * v[k];
            peak = peak.max(tau[k].abs() / model.effort_limits()[k]);
            margin = margin
                .min(q[k] - model.lower_limits()[k])
                .min(model.upper_limits()[k] - q[k]);
        }
        if i % 500 == 0 {
            let d = ctl.diagnostics();
            println!(
                "t = {t:4.2} s  position error {:6.2} mm  orientation error {:.1e} rad  mini distance to mid-range max {:.2} mean {:.2}",
                1e3 * d.position_error, d.orientation_error, d.max_mid_range_distance, d.mean_mid_range_distance
            );
        }
    }
    println!(
        "largest |τ|/τ_max {peak:.3}; smallest distance to a position limit {margin:.1e} (every joint inside its limits, to the QP's 1e-9: {})",
        margin >= -1e-9
    );
    if margin < -1e-9 || peak > 1.0 {
        return Err(Error::InvalidState {
            what: "the loop left the limits".into(),
        });
    }
    Ok(())
}
