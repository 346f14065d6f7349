//! The bundled nine-DoF macro/mini system of the paper's Figure 2 (a heavy 3-DoF arm
//! carrying a light 6-DoF arm) at mid-range: `A(q)`, the basic Jacobian `J_O` of the
//! tool, the effective mass felt at the tool, and the macro/mini analysis of §3
//! (Theorem 1: the whole feels no heavier than the mini alone).
//!
//! `cargo run --release --example quickstart [-- ROBOT.urdf FRAME [FIRST_MINI_JOINT]]`

use opspace::control::{MacroMini, OpSpace, Split, Task};
use opspace::*;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = env!("CARGO_MANIFEST_DIR");
    let (path, frame, split) = match args.as_slice() {
        [] => (
            format!("{root}/robots/spatial_9dof.urdf"),
            "tool".to_string(),
            Some("mini_joint1".to_string()),
        ),
        [p, f] => (p.clone(), f.clone(), None),
        [p, f, s] => (p.clone(), f.clone(), Some(s.clone())),
        _ => {
            eprintln!("usage: quickstart [ROBOT.urdf FRAME [FIRST_MINI_JOINT]]");
            std::process::exit(2);
        }
    };
    let model = Model::from_urdf_file(&path)?;
    let mut data = Data::new(&model);
    println!(
        "robot '{}': {} joints {:?}",
        model.name(),
        model.dof(),
        model.joint_names().collect::<Vec<_>>()
    );
    for w in model.warnings() {
        println!("  warning: {w}");
    }
    let q = model.mid_range();
    println!("q = {q:.3?} (mid-range)");
    println!("A(q) ={:.4}", crba(&model, &mut data, &q)?);

    let point = model.op_point(&frame, [0.0; 3])?;
    let mut os = OpSpace::new(&model, Task::pose(point))?;
    os.compute_lambda(&model, &mut data, &q)?;
    println!(
        "J_O at '{frame}' ([v; ω] in base axes) ={:.4}",
        os.full_jacobian()
    );
    println!("Λ_O (pose task) ={:.4}", os.lambda());
    println!("effective mass at '{frame}' (kg), pose task:");
    for (name, u) in [
        ("x", [1.0, 0.0, 0.0]),
        ("y", [0.0, 1.0, 0.0]),
        ("z", [0.0, 0.0, 1.0]),
    ] {
        let dir = [u[0], u[1], u[2], 0.0, 0.0, 0.0];
        println!(
            "  along {name}: moving along it uᵀΛu = {:8.4}   pushed along it 1/(uᵀΛ⁻¹u) = {:8.4}",
            os.effective_mass_moving_along(&dir)?,
            os.effective_mass_pushed_along(&dir)?
        );
    }
    if let Some(split) = split {
        let mut data = Data::new(&model);
        let mut mm = MacroMini::new(&model, Task::pose(point), Split::Joint(split.clone()))?;
        let (n_macro, n_mini) = (mm.n_macro(), mm.n_mini());
        let mini_mass = mm.mini_model().moving_mass();
        let a = mm.analyze(&model, &mut data, &q)?;
        println!("macro/mini split at '{split}' (n_M = {n_macro}, n_m = {n_mini}):");
        println!("  λ_k(Λ_O)      {:.4?}", a.eig_o);
        println!("  λ_k(Λ_m(O))   {:.4?}", a.eig_m);
        println!("  ratio         {:.4?}", a.ratios);
        println!("  Theorem 1 ≥   {:.4?}", a.lower_bounds);
        println!(
            "  Eq. 5 residual {:.1e}, A₂₂ − A_m {:.1e}",
            a.eq5_residual, a.a22_residual
        );
        println!(
            "  macro mass {:.1} kg, mini mass {:.1} kg",
            model.moving_mass() - mini_mass,
            mini_mass
        );
    }
    Ok(())
}
