//! Runs one algorithm in a tight loop on the Panda, for profilers (`perf record`):
//! `cargo run --release --example profile_loop -- crba`.
use opspace::*;
fn main() {
    let model = ModelBuilder::from_urdf_file("tests/fixtures/robots/panda.urdf")
        .unwrap()
        .lock_joint("panda_finger_joint1", 0.0)
        .lock_joint("panda_finger_joint2", 0.0)
        .build()
        .unwrap();
    let mut data = Data::new(&model);
    let mut q = vec![0.3; 7];
    let which = std::env::args().nth(1).unwrap_or("fk".into());
    let n = 5_000_000;
    let t = std::time::Instant::now();
    for i in 0..n {
        q[i % 7] += 1e-7;
        match which.as_str() {
            "fk" => forward_kinematics(&model, &mut data, &q).unwrap(),
            "crba" => drop(crba(&model, &mut data, &q).unwrap()),
            "rnea" => drop(rnea(&model, &mut data, &q, &q, &q).unwrap()),
            _ => drop(aba(&model, &mut data, &q, &q, &q).unwrap()),
        }
    }
    println!("{which}: {:?} per call", t.elapsed() / n as u32);
}
