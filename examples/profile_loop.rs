//! Runs one algorithm in a tight loop, for profilers (`perf record`):
//! `cargo run --release --example profile_loop -- crba [panda|talos]`.
use opspace::nalgebra::DMatrix;
use opspace::*;
fn main() {
    let which = std::env::args().nth(1).unwrap_or("fk".into());
    let robot = std::env::args().nth(2).unwrap_or("panda".into());
    let path = format!("{}/robots/{robot}.urdf", env!("CARGO_MANIFEST_DIR"));
    let model = ModelBuilder::from_urdf_file(path)
        .unwrap()
        .lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
        .build()
        .or_else(|_| {
            Model::from_urdf_file(format!(
                "{}/robots/{robot}.urdf",
                env!("CARGO_MANIFEST_DIR")
            ))
        })
        .unwrap();
    let frame = if robot == "panda" {
        "panda_hand"
    } else {
        "gripper_left_base_link"
    };
    let point = model.op_point(frame, [0.0; 3]).unwrap();
    let mut data = Data::new(&model);
    let n = model.dof();
    let mut q = vec![0.3; n];
    let mut j = DMatrix::zeros(6, n);
    let iters = 2_000_000;
    let t = std::time::Instant::now();
    for i in 0..iters {
        q[i % n] += 1e-7;
        match which.as_str() {
            "fk" => forward_kinematics(&model, &mut data, &q).unwrap(),
            "jacobian" => frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap(),
            "crba" => drop(crba(&model, &mut data, &q).unwrap()),
            "rnea" => drop(rnea(&model, &mut data, &q, &q, &q).unwrap()),
            _ => drop(aba(&model, &mut data, &q, &q, &q).unwrap()),
        }
    }
    println!(
        "{which} on {robot}: {:?} per call",
        t.elapsed() / iters as u32
    );
}
