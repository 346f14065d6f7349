//! Loads a robot (the bundled Panda by default), and prints at one configuration its
//! joint-space kinetic energy matrix `A(q)`, the basic Jacobian `J_O` of the end
//! effector, and the effective mass felt at the end effector along the base axes.
//!
//! `cargo run --release --example quickstart [-- ROBOT.urdf FRAME]`

use opspace::nalgebra::{DMatrix, Matrix3, Vector3};
use opspace::*;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (path, frame) = match args.as_slice() {
        [p, f] => (p.clone(), f.clone()),
        [] => (
            concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda.urdf").to_string(),
            "panda_hand".to_string(),
        ),
        _ => {
            eprintln!("usage: quickstart [ROBOT.urdf FRAME]");
            std::process::exit(2);
        }
    };
    let mut builder = ModelBuilder::from_urdf_file(&path)?;
    if args.is_empty() {
        // The arm alone: the two finger joints held closed.
        builder = builder
            .lock_joint("panda_finger_joint1", 0.0)
            .lock_joint("panda_finger_joint2", 0.0);
    }
    let model = builder.build()?;
    let mut data = Data::new(&model);
    let n = model.dof();
    println!(
        "robot '{}': {n} joints {:?}",
        model.name(),
        model.joint_names()
    );
    for w in model.warnings() {
        println!("  warning: {w}");
    }
    let q = model.neutral();
    println!("q = {q:.3?} (mid-range)");

    let a = crba(&model, &mut data, &q)?.clone();
    println!("A(q) ={a:.4}");

    let point = model.op_point(&frame, [0.0; 3])?;
    let mut j = DMatrix::zeros(6, n);
    frame_jacobian(
        &model,
        &mut data,
        &q,
        &point,
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    )?;
    println!("J_O at '{frame}' ([v; ω] in base axes) ={j:.4}");

    // Position task: Λ⁻¹ = J_v A⁻¹ J_vᵀ = Yᵀ Y with Y = L⁻ᵀ J_vᵀ (A = LᵀL).
    crba(&model, &mut data, &q)?;
    factorize(&model, &mut data)?;
    let mut y = DMatrix::zeros(n, 3);
    for r in 0..3 {
        let mut col: Vec<f64> = (0..n).map(|c| j[(r, c)]).collect();
        cholesky::half_solve_in_place(&model, &data, &mut col)?;
        y.set_column(r, &opspace::nalgebra::DVector::from_vec(col));
    }
    let lambda_inv: Matrix3<f64> = Matrix3::from_iterator((y.transpose() * &y).iter().copied());
    let lambda = lambda_inv.try_inverse().ok_or(Error::Singular {
        what: format!("position task at '{frame}'"),
    })?;
    println!("effective mass at '{frame}' (kg):");
    for (name, u) in [
        ("x", Vector3::x()),
        ("y", Vector3::y()),
        ("z", Vector3::z()),
    ] {
        let along = u.dot(&(lambda * u));
        let felt = 1.0 / u.dot(&(lambda_inv * u));
        println!("  along {name}: uᵀΛu = {along:8.4}   1/(uᵀΛ⁻¹u) = {felt:8.4}");
    }
    Ok(())
}
