//! `opspace demo`: the paper's claims on the two bundled macro/mini systems, each line
//! with the number that shows it; the scenarios' CSV files, summaries and plots, and
//! the printed report (`report.txt`), in `--out`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use opspace::control::{MacroMini, Split, Task};
use opspace::rand::{rngs::SmallRng, SeedableRng};
use opspace::{Data, Model};
use serde_json::Value;

use super::simulate::{run_scenario, Report, Scenario};
use crate::error::CliResult;
use crate::output::{create_dir, write_file, Out};
use crate::{plots, robots};

/// Arguments of `demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory for the CSV files and the report.
    #[arg(long, default_value = "demo-output")]
    pub out: PathBuf,
    /// Also write a Rerun recording (the nine-DoF system, its ellipsoids, the runs).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
}

/// The printed lines, kept for `report.txt`.
struct Lines {
    out: Out,
    text: String,
}

impl Lines {
    fn line(&mut self, s: String) -> CliResult {
        self.out.line(&s)?;
        self.text.push_str(&s);
        self.text.push('\n');
        Ok(())
    }
}

/// Runs a scenario on a bundled robot, writes its files into `dir` and returns its
/// summary as JSON.
fn scenario(which: Scenario, model: &Model, split: &str, dir: &Path) -> CliResult<Value> {
    let r: Report = run_scenario(which, model, "tool", split, None)?;
    r.write(dir)?;
    Ok(r.outcome.summary)
}

/// A number of a summary by its path (`["x", "measured_kg"]`); NaN when absent.
fn at(v: &Value, path: &[&str]) -> f64 {
    path.iter()
        .try_fold(v, |v, k| match k.parse::<usize>() {
            Ok(i) => v.get(i),
            Err(_) => v.get(k),
        })
        .and_then(Value::as_f64)
        .unwrap_or(f64::NAN)
}

/// Runs `demo`.
pub fn run(args: Args) -> CliResult {
    let t0 = Instant::now();
    let out_dir = &args.out;
    let mut r = Lines {
        out: Out::stdout(),
        text: String::new(),
    };
    let nine = robots::from_text(robots::SPATIAL_9DOF)?;
    let cart = robots::from_text(robots::CARTESIAN)?;
    let split9 = nine.idx_v("mini_joint1")?;
    let mini_mass = nine.subtree_model(split9)?.moving_mass();
    r.line(
        "opspace demo — Khatib, Reduced Effective Inertia in Macro-/Mini-Manipulator Systems"
            .to_string(),
    )?;
    r.line(format!(
        "robots: '{}' ({} DoF, macro {:.0} kg + mini {:.1} kg), '{}' ({} DoF)",
        nine.name(),
        nine.dof(),
        nine.moving_mass() - mini_mass,
        mini_mass,
        cart.name(),
        cart.dof()
    ))?;
    // Theorem 1 over samples.
    let tool = nine.op_point("tool", [0.0; 3])?;
    let mut mm = MacroMini::new(&nine, Task::pose(tool), Split::Joint("mini_joint1".into()))?;
    let mut data = Data::new(&nine);
    let stats = mm.sample_theorem1(&nine, &mut data, 200, &mut SmallRng::seed_from_u64(1))?;
    let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
    r.line(format!(
        "[Theorem 1] λ_k(Λ_O)/λ_k(Λ_m(O)) over {} random configurations of the 9-DoF system: {:.4} … {:.6} (≤ 1: the whole is no heavier than the mini); every ratio above its lower bound (smallest margin {:.2e}); Eq. 5 residual ≤ {:.1e}",
        stats.analyzed, f(stats.min_ratio), f(stats.max_ratio), f(stats.min_margin), f(stats.max_eq5_residual)
    ))?;
    // Corollary 2.
    let ctool = cart.op_point("tool", [0.0; 3])?;
    let mut cm = MacroMini::new(
        &cart,
        Task::position(ctool),
        Split::Joint("mini_x_joint".into()),
    )?;
    let mut cdata = Data::new(&cart);
    let a = cm.analyze(&cart, &mut cdata, &cart.mid_range())?;
    let diff = (&a.lambda_o - &a.lambda_m).amax() / a.lambda_m.amax();
    r.line(format!(
        "[Corollary 2] six-prismatic structure: |Λ_O − Λ_m(O)| / |Λ_m(O)| = {diff:.1e} (identical)"
    ))?;
    create_dir(out_dir)?;
    // The scenarios.
    let s = scenario(Scenario::EffectiveMass, &nine, "mini_joint1", out_dir)?;
    r.line(format!(
        "[Reduced effective inertia, rapier] pushing the tool along x: measured {:.4} kg = 1/(uᵀΛ_O⁻¹u) {:.4} kg; mini alone {:.4} kg; the macro carrying the mini locked rigid {:.2} kg",
        at(&s, &["x", "measured_kg"]), at(&s, &["x", "predicted_whole_kg"]),
        at(&s, &["x", "mini_alone_kg"]), at(&s, &["x", "macro_with_rigid_mini_kg"])
    ))?;
    let mobile = robots::from_text(robots::MOBILE_PANDA)?;
    let s = scenario(Scenario::Mobile, &mobile, "panda_joint1", out_dir)?;
    r.line(format!(
        "[Mobile manipulator, rapier] planar base + lifting torso ({:.0} kg) carrying the Panda ({:.1} kg), pushing the tool along x: measured {:.3} kg; the arm alone {:.3} kg; the base pushed with the arm locked {:.1} kg. With {:.0} kg / kg·m² of armature on every base and torso axis: the tool {:.3} kg, the locked-arm base {:.1} kg",
        at(&s, &["macro_mass_kg"]), at(&s, &["mini_mass_kg"]),
        at(&s, &["plain", "effective_mass", "x", "measured_kg"]),
        at(&s, &["plain", "effective_mass", "x", "mini_alone_kg"]),
        at(&s, &["plain", "effective_mass", "x", "macro_with_rigid_mini_kg"]),
        at(&s, &["macro_armature"]),
        at(&s, &["geared", "effective_mass", "x", "measured_kg"]),
        at(&s, &["geared", "effective_mass", "x", "macro_with_rigid_mini_kg"])
    ))?;
    let s = scenario(Scenario::Prismatic, &cart, "mini_x_joint", out_dir)?;
    let fx = |i: &str, k: &str| at(&s, &["factors", i, "x", k]);
    r.line(format!(
        "[Prismatic, rapier] measured effective mass along x with the macro at {:.1} kg, {:.0} kg, {:.0} kg: {:.4}, {:.4}, {:.4} kg; the mini's: {:.4} kg",
        at(&s, &["factors", "0", "macro_mass_kg"]), at(&s, &["factors", "1", "macro_mass_kg"]),
        at(&s, &["factors", "2", "macro_mass_kg"]), fx("0", "measured_kg"), fx("1", "measured_kg"),
        fx("2", "measured_kg"), fx("1", "mini_alone_kg")
    ))?;
    let s = scenario(Scenario::DynamicConsistency, &nine, "mini_joint1", out_dir)?;
    let pseudo = match s.get("pseudoinverse_diverged_at_s").and_then(Value::as_f64) {
        Some(t) => format!(
            "{:.0} mm through I − JᵀJ⁺ᵀ within {:.0} ms, after which that simulation diverges",
            1e3 * at(&s, &["deviation_pseudoinverse_m"]),
            1e3 * t
        ),
        None => format!(
            "{:.0} mm through I − JᵀJ⁺ᵀ",
            1e3 * at(&s, &["deviation_pseudoinverse_m"])
        ),
    };
    r.line(format!(
        "[Dynamic consistency, rapier] tool path change under large null-space torques: {:.2} mm through Nᵀ, {pseudo}",
        1e3 * at(&s, &["deviation_consistent_m"])
    ))?;
    let s = scenario(Scenario::Dextrous, &nine, "mini_joint1", out_dir)?;
    r.line(format!(
        "[Dextrous coordination, rapier] 0.62 m path: without V_dextrous the mini sits at a limit {:.0} % of the time and the tool strays {:.0} mm; with it {:.0} % and {:.0} mm",
        100.0 * at(&s, &["without_dextrous", "time_share_at_a_limit"]),
        1e3 * at(&s, &["without_dextrous", "max_tracking_error_m"]),
        100.0 * at(&s, &["with_dextrous", "time_share_at_a_limit"]),
        1e3 * at(&s, &["with_dextrous", "max_tracking_error_m"])
    ))?;
    let s = scenario(Scenario::Limits, &nine, "mini_joint1", out_dir)?;
    r.line(format!(
        "[Within the limits, rapier] a 40 cm step at ω = 40 rad/s: the paper's law clipped to the effort limits asks {:.1}× them and goes {:.2} rad past a position limit ({:.0} steps beyond one, {:.0} beyond a velocity limit); the QP {:.0} and {:.0} steps beyond them (smallest margin {:.1} mm), the macro taking the load (mean |τ|/τ_max {:.2} macro, {:.3} mini)",
        at(&s, &["clipped", "peak_requested_effort_ratio"]),
        -at(&s, &["clipped", "min_position_margin"]),
        at(&s, &["clipped", "position_violations"]),
        at(&s, &["clipped", "velocity_violations"]),
        at(&s, &["qp", "position_violations"]),
        at(&s, &["qp", "velocity_violations"]),
        1e3 * at(&s, &["qp", "min_position_margin"]),
        at(&s, &["qp", "macro_mean_effort_ratio"]),
        at(&s, &["qp", "mini_mean_effort_ratio"])
    ))?;
    // Standing robots: whole-body control with contacts in rapier.
    let talos = robots::talos(&Default::default())?;
    let s = scenario(Scenario::StandingTalos, &talos, "", out_dir)?;
    r.line(format!(
        "[Standing humanoid, rapier] Talos on both feet for {:.0} s, its left hand reaching 20 cm forward and back: hand error ≤ {:.1} mm, feet slip ≤ {:.2} mm, the centre of mass ≥ {:.0} mm inside the support polygon, friction used ≤ {:.1} % of the cone, |τ|/τ_max ≤ {:.2}, free-flyer torque {:.0}",
        at(&s, &["simulated_s"]),
        1e3 * at(&s, &["max_tracking_error_m"]),
        1e3 * at(&s, &["max_foot_slip_m"]),
        1e3 * at(&s, &["min_com_support_margin_m"]),
        100.0 * at(&s, &["max_friction_ratio"]),
        at(&s, &["peak_effort_ratio"]),
        at(&s, &["max_unactuated_torque"])
    ))?;
    let solo_options = robots::ModelOptions {
        floating_base: true,
        ..Default::default()
    };
    let solo = robots::from_text_with(robots::SOLO12, &solo_options)?;
    let s = scenario(Scenario::StandingSolo, &solo, "", out_dir)?;
    r.line(format!(
        "[Standing quadruped, rapier] Solo-12 on four feet shifting its trunk 5 cm sideways and back in {:.0} s: centre-of-mass error ≤ {:.1} mm, feet slip ≤ {:.2} mm, the centre of mass ≥ {:.0} mm inside the support polygon",
        at(&s, &["simulated_s"]),
        1e3 * at(&s, &["max_tracking_error_m"]),
        1e3 * at(&s, &["max_foot_slip_m"]),
        1e3 * at(&s, &["min_com_support_margin_m"])
    ))?;
    let s = scenario(Scenario::StandingMobile, &mobile, "", out_dir)?;
    r.line(format!(
        "[Mobile manipulator under whole-body control, rapier] the Panda's hand reaching 20 cm forward on the actuated planar base: error ≤ {:.2} mm, |τ|/τ_max ≤ {:.2}",
        1e3 * at(&s, &["max_tracking_error_m"]),
        at(&s, &["peak_effort_ratio"])
    ))?;
    r.line(format!(
        "CSV time series and summaries in '{}' ({:.1} s)",
        out_dir.display(),
        t0.elapsed().as_secs_f64()
    ))?;
    write_file(&out_dir.join("report.txt"), &r.text)?;
    r.out.line(plots::render(out_dir))?;
    if let Some(file) = &args.rerun {
        let urdf = out_dir.join("spatial_9dof.urdf");
        write_file(&urdf, robots::SPATIAL_9DOF)?;
        r.out.line(crate::rerun::record(
            &urdf,
            "tool",
            "mini_joint1",
            out_dir,
            file,
        )?)?;
    }
    r.out.finish()
}
