//! `opspace`: the command line of the opspace library.
//!
//! Exit codes: 0 success; 1 a model, URDF or analysis error (one line on stderr naming
//! the element); 2 a usage error (from the argument parser).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use nalgebra::{Matrix3, Vector3};
use opspace_core::control::{MacroMini, MacroMiniAnalysis, Split};
use opspace_core::{Model, ModelBuilder};
use opspace_sim::scenarios;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};

const SPATIAL_9DOF: &str = include_str!("../../../robots/spatial_9dof.urdf");
const CARTESIAN: &str = include_str!("../../../robots/cartesian_macro_mini.urdf");

#[derive(Parser)]
#[command(
    name = "opspace",
    version,
    about = "Rigid-body dynamics, operational-space inertia and the macro/mini analysis of Khatib's reduced effective inertia paper"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The kinematic tree of a URDF: joints, limits, frames, masses and every problem found.
    Inspect {
        /// The URDF file.
        urdf: PathBuf,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// The macro/mini analysis (paper §3) at one or many configurations.
    Inertia {
        /// The URDF file.
        urdf: PathBuf,
        /// The operational point's frame (a link name).
        #[arg(long)]
        frame: String,
        /// The first joint of the mini-manipulator.
        #[arg(long)]
        split: String,
        /// Position task (m = 3) instead of position and orientation (m = 6).
        #[arg(long)]
        position_only: bool,
        /// A configuration, comma-separated in joint order (default: mid-range).
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
        /// Analyze this many random configurations within the limits and summarize.
        #[arg(long)]
        samples: Option<usize>,
        /// Seed of the random configurations.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Run a testbed scenario in rapier: write its time series as CSV, print its summary.
    Simulate {
        /// Which scenario.
        scenario: ScenarioName,
        /// The robot's URDF (default: the bundled nine-DoF system; the six-prismatic one
        /// for `prismatic`). Needs a frame `tool` and a joint `mini_joint1` (or pass
        /// --frame / --split).
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Operational frame.
        #[arg(long, default_value = "tool")]
        frame: String,
        /// First mini joint.
        #[arg(long)]
        split: Option<String>,
        /// Duration in seconds.
        #[arg(long)]
        duration: Option<f64>,
        /// Directory for the CSV files and summary.json.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The paper's claims on the bundled robots, each with the number that shows it.
    Demo {
        /// Directory for the CSV files and the report.
        #[arg(long, default_value = "demo-output")]
        out: PathBuf,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum ScenarioName {
    /// Null-space torques through Nᵀ vs I − JᵀJ⁺ᵀ.
    DynamicConsistency,
    /// A long path with and without the dextrous potential.
    Dextrous,
    /// Effective mass measured by pushing the end effector.
    EffectiveMass,
    /// The six-prismatic structure over macro masses.
    Prismatic,
}

type Res<T> = Result<T, String>;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect { urdf, json } => inspect(&urdf, json),
        Command::Inertia {
            urdf,
            frame,
            split,
            position_only,
            q,
            samples,
            seed,
            json,
        } => inertia(
            &urdf,
            &frame,
            &split,
            position_only,
            q.as_deref(),
            samples,
            seed,
            json,
        ),
        Command::Simulate {
            scenario,
            robot,
            frame,
            split,
            duration,
            out,
        } => simulate(
            scenario,
            robot.as_deref(),
            &frame,
            split.as_deref(),
            duration,
            out.as_deref(),
        ),
        Command::Demo { out } => demo(&out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("opspace: error: {e}");
            ExitCode::from(1)
        }
    }
}

fn load(path: &Path) -> Res<Model> {
    Model::from_urdf_file(path).map_err(|e| e.to_string())
}

fn print_json(v: &Value) -> Res<()> {
    println!(
        "{}",
        serde_json::to_string_pretty(v).map_err(|e| e.to_string())?
    );
    Ok(())
}

fn fmt_limit(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "∞".into()
    }
}

fn inspect(path: &Path, as_json: bool) -> Res<()> {
    let model = load(path)?;
    let joints: Vec<Value> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(k, j)| {
            json!({
                "index": k, "name": j.name, "type": j.kind.as_str(),
                "parent_link": j.parent_link, "child_link": j.child_link,
                "parent_joint": model.parent(k).map(|p| model.joints()[p].name.clone()),
                "axis": [j.axis.x, j.axis.y, j.axis.z],
                "lower": j.limits.lower.is_finite().then_some(j.limits.lower),
                "upper": j.limits.upper.is_finite().then_some(j.limits.upper),
                "velocity": j.limits.velocity.is_finite().then_some(j.limits.velocity),
                "effort": j.limits.effort.is_finite().then_some(j.limits.effort),
                "mimic": j.mimic.as_ref().map(|m| m.joint.clone()),
            })
        })
        .collect();
    let frames: Vec<Value> = model
        .frames()
        .iter()
        .map(|f| json!({"name": f.name, "joint": f.body.map(|b| model.joints()[b].name.clone())}))
        .collect();
    if as_json {
        let v = json!({
            "name": model.name(), "root": model.root_link(), "dof": model.dof(),
            "moving_mass": model.moving_mass(), "base_mass": model.base_mass(),
            "joints": joints, "frames": frames, "warnings": model.warnings(),
        });
        print_json(&v)?;
        return Ok(());
    }
    println!(
        "robot '{}': {} DoF, root (fixed base) '{}'",
        model.name(),
        model.dof(),
        model.root_link()
    );
    println!(
        "mass: {:.4} kg moving, {:.4} kg on the base",
        model.moving_mass(),
        model.base_mass()
    );
    println!("joints (coordinate order):");
    for (k, j) in model.joints().iter().enumerate() {
        let depth = model.support(k).len() - 1;
        println!(
            "  {k:3} {}{} [{}] {} → {}  axis ({:.3}, {:.3}, {:.3})  limits [{}, {}]  v ≤ {}  effort ≤ {}{}",
            "  ".repeat(depth), j.name, j.kind.as_str(), j.parent_link, j.child_link,
            j.axis.x, j.axis.y, j.axis.z, fmt_limit(j.limits.lower), fmt_limit(j.limits.upper),
            fmt_limit(j.limits.velocity), fmt_limit(j.limits.effort),
            j.mimic.as_ref().map(|m| format!("  (mimics {})", m.joint)).unwrap_or_default()
        );
    }
    println!("frames ({}):", model.frames().len());
    for f in model.frames() {
        let on = f
            .body
            .map(|b| format!("moves with '{}'", model.joints()[b].name))
            .unwrap_or_else(|| "on the base".into());
        println!("  {} ({on})", f.name);
    }
    if model.warnings().is_empty() {
        println!("problems: none");
    } else {
        println!("problems ({}):", model.warnings().len());
        for w in model.warnings() {
            println!("  warning: {w}");
        }
    }
    Ok(())
}

fn parse_q(text: &str, n: usize) -> Res<Vec<f64>> {
    let q: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let q = q.map_err(|e| format!("--q: {e}"))?;
    if q.len() != n {
        return Err(format!(
            "--q has {} values, the robot has {n} joints",
            q.len()
        ));
    }
    Ok(q)
}

fn random_q(model: &Model, rng: &mut SmallRng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            if j.limits.is_bounded() {
                rng.random_range(j.limits.lower..=j.limits.upper)
            } else {
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
            }
        })
        .collect()
}

fn analysis_json(a: &MacroMiniAnalysis) -> Value {
    let mat = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    json!({
        "lambda_o": mat(&a.lambda_o), "lambda_m": mat(&a.lambda_m),
        "eig_o": a.eig_o, "eig_m": a.eig_m, "ratios": a.ratios, "lower_bounds": a.lower_bounds,
        "lambda_bar_c_norm": a.lambda_bar_c_norm, "eq5_residual": a.eq5_residual,
        "a22_residual": a.a22_residual, "eq1_residual": a.eq1_residual,
    })
}

fn masses_json(mm: &MacroMini, a: &MacroMiniAnalysis) -> Res<Value> {
    let mut out = serde_json::Map::new();
    let mut dirs: Vec<(String, Vector3<f64>)> = vec![
        ("x".into(), Vector3::x()),
        ("y".into(), Vector3::y()),
        ("z".into(), Vector3::z()),
    ];
    // Principal directions of the whole system's translational block.
    let block = Matrix3::from_fn(|i, j| a.lambda_o[(i, j)]);
    let eig = nalgebra::SymmetricEigen::new(block);
    for k in 0..3 {
        dirs.push((
            format!("principal_{k}"),
            eig.eigenvectors.column(k).into_owned(),
        ));
    }
    for (name, u) in dirs {
        let [wm, wp, mm_, mp] = mm.effective_masses(&u).map_err(|e| e.to_string())?;
        out.insert(name, json!({"direction": [u.x, u.y, u.z], "whole_moving": wm, "whole_pushed": wp, "mini_moving": mm_, "mini_pushed": mp}));
    }
    Ok(Value::Object(out))
}

#[allow(clippy::too_many_arguments)]
fn inertia(
    path: &Path,
    frame: &str,
    split: &str,
    position_only: bool,
    q: Option<&str>,
    samples: Option<usize>,
    seed: u64,
    as_json: bool,
) -> Res<()> {
    let model = load(path)?;
    let point = model.op_point(frame, [0.0; 3]).map_err(|e| e.to_string())?;
    let mut mm = MacroMini::new(
        &model,
        point,
        Split::Joint(split.to_string()),
        position_only,
    )
    .map_err(|e| e.to_string())?;
    let (n_macro, n_mini) = (mm.n_macro(), mm.n_mini());
    if let Some(count) = samples {
        if count == 0 {
            return Err("--samples must be at least 1".into());
        }
        let mut rng = SmallRng::seed_from_u64(seed);
        let m = mm.dim();
        let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); m];
        let mut tight = vec![0usize; m];
        let mut singular = 0;
        for _ in 0..count {
            let q = random_q(&model, &mut rng);
            match mm.analyze(&q) {
                Ok(a) => {
                    for k in 0..m {
                        ratios[k].push(a.ratios[k]);
                        if a.ratios[k] <= 1.01 * a.lower_bounds[k] {
                            tight[k] += 1;
                        }
                    }
                }
                Err(_) => singular += 1,
            }
        }
        let analyzed = count - singular;
        let stats: Vec<Value> = ratios
            .iter_mut()
            .enumerate()
            .map(|(k, r)| {
                r.sort_by(|a, b| a.total_cmp(b));
                let med = if r.is_empty() { f64::NAN } else { r[r.len() / 2] };
                json!({"k": k + 1, "min": r.first(), "median": med, "max": r.last(), "share_bound_tight": tight[k] as f64 / analyzed.max(1) as f64})
            })
            .collect();
        let v = json!({"robot": model.name(), "frame": frame, "split": split, "n_macro": n_macro, "n_mini": n_mini, "m": m, "samples": count, "singular_samples": singular, "seed": seed, "ratio_stats": stats});
        if as_json {
            print_json(&v)?;
        } else {
            println!("macro/mini '{}' at '{frame}', split at '{split}': n_M = {n_macro}, n_m = {n_mini}, m = {m}; {count} samples (seed {seed}), {singular} singular", model.name());
            println!("  λ_k(Λ_O)/λ_k(Λ_m(O))   min      median   max      share within 1 % of Theorem 1's bound");
            for s in &stats {
                println!(
                    "  k = {}                  {:.4}   {:.4}   {:.4}   {:.1} %",
                    s["k"],
                    s["min"].as_f64().unwrap_or(f64::NAN),
                    s["median"].as_f64().unwrap_or(f64::NAN),
                    s["max"].as_f64().unwrap_or(f64::NAN),
                    100.0 * s["share_bound_tight"].as_f64().unwrap_or(0.0)
                );
            }
        }
        return Ok(());
    }
    let q = match q {
        Some(text) => parse_q(text, model.dof())?,
        None => model.neutral(),
    };
    let a = mm.analyze(&q).map_err(|e| e.to_string())?.clone();
    let masses = masses_json(&mm, &a)?;
    if as_json {
        let v = json!({"robot": model.name(), "frame": frame, "split": split, "n_macro": n_macro, "n_mini": n_mini, "q": q, "analysis": analysis_json(&a), "effective_masses": masses});
        print_json(&v)?;
        return Ok(());
    }
    println!(
        "macro/mini '{}' at '{frame}', split at '{split}': n_M = {n_macro}, n_m = {n_mini}",
        model.name()
    );
    println!("q = {q:.4?}");
    println!("Λ_O ={:.5}", a.lambda_o);
    println!("Λ_m(O) (mini base axes) ={:.5}", a.lambda_m);
    println!("  k   λ_k(Λ_O)     λ_k(Λ_m(O))   ratio    Theorem 1 lower bound");
    for k in 0..a.ratios.len() {
        println!(
            "  {}   {:<12.6} {:<13.6} {:<8.5} {:.5}",
            k + 1,
            a.eig_o[k],
            a.eig_m[k],
            a.ratios[k],
            a.lower_bounds[k]
        );
    }
    println!(
        "‖Λ̄_C‖ = {:.4e}; Eq. 5 residual {:.1e}; A₂₂ − A_m {:.1e}; Eq. 1 residual {:.1e}",
        a.lambda_bar_c_norm, a.eq5_residual, a.a22_residual, a.eq1_residual
    );
    println!("effective mass at '{frame}' (kg): whole pushed/moving, mini alone pushed/moving");
    if let Value::Object(m) = masses {
        for (name, e) in m {
            println!(
                "  {name:12} {:9.5} / {:9.5}    {:9.5} / {:9.5}",
                e["whole_pushed"].as_f64().unwrap_or(0.0),
                e["whole_moving"].as_f64().unwrap_or(0.0),
                e["mini_pushed"].as_f64().unwrap_or(0.0),
                e["mini_moving"].as_f64().unwrap_or(0.0)
            );
        }
    }
    Ok(())
}

fn write_result(r: &scenarios::ScenarioResult, out: &Path) -> Res<()> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create '{}': {e}", out.display()))?;
    for (label, s) in &r.runs {
        let p = out.join(format!("{}_{label}.csv", r.name));
        s.write_csv(&p)
            .map_err(|e| format!("cannot write '{}': {e}", p.display()))?;
    }
    let summary: serde_json::Map<String, Value> = r
        .summary
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    let p = out.join(format!("{}_summary.json", r.name));
    std::fs::write(
        &p,
        serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("cannot write '{}': {e}", p.display()))?;
    Ok(())
}

fn run_scenario(
    which: ScenarioName,
    urdf_text: &str,
    frame: &str,
    split: &str,
    duration: Option<f64>,
) -> Res<scenarios::ScenarioResult> {
    let model = ModelBuilder::from_urdf_str(urdf_text)
        .and_then(|b| b.build())
        .map_err(|e| e.to_string())?;
    let r = match which {
        ScenarioName::DynamicConsistency => {
            scenarios::dynamic_consistency(&model, frame, duration.unwrap_or(2.0), 2.0, 1e-3)
        }
        ScenarioName::Dextrous => scenarios::dextrous_coordination(
            &model,
            frame,
            split,
            Vector3::new(0.5, 0.3, -0.2),
            duration.unwrap_or(3.0),
            100.0,
        ),
        ScenarioName::EffectiveMass => {
            scenarios::effective_mass(&model, frame, split, &model.neutral())
        }
        ScenarioName::Prismatic => {
            scenarios::prismatic_sweep(urdf_text, frame, split, &[0.01, 1.0, 100.0])
        }
    };
    r.map_err(|e| e.to_string())
}

fn simulate(
    which: ScenarioName,
    robot: Option<&Path>,
    frame: &str,
    split: Option<&str>,
    duration: Option<f64>,
    out: Option<&Path>,
) -> Res<()> {
    let text = match robot {
        Some(p) => {
            std::fs::read_to_string(p).map_err(|e| format!("cannot read '{}': {e}", p.display()))?
        }
        None if matches!(which, ScenarioName::Prismatic) => CARTESIAN.to_string(),
        None => SPATIAL_9DOF.to_string(),
    };
    let split = split.unwrap_or(
        if matches!(which, ScenarioName::Prismatic) && robot.is_none() {
            "mini_x_joint"
        } else {
            "mini_joint1"
        },
    );
    let t0 = Instant::now();
    eprintln!("running {} (rapier, 1 kHz) ...", scenario_name(which));
    let r = run_scenario(which, &text, frame, split, duration)?;
    eprintln!("done in {:.1} s", t0.elapsed().as_secs_f64());
    for (k, v) in &r.summary {
        println!("{k} = {v:.6e}");
    }
    if let Some(out) = out {
        write_result(&r, out)?;
        println!("wrote {} run(s) to {}", r.runs.len(), out.display());
        if !r.runs.is_empty() {
            plots(out);
        }
    }
    Ok(())
}

/// Renders PNG plots of every CSV in `out` with matplotlib when a Python with it is
/// available (`OPSPACE_PYTHON`, then `.venv/bin/python`, then `python3`); says so if not.
fn plots(out: &Path) {
    const SCRIPT: &str = r#"
import glob, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out = sys.argv[1]
for path in sorted(glob.glob(os.path.join(out, "*.csv"))):
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    col = {name: i for i, name in enumerate(head)}
    fig, axes = plt.subplots(2, 1, sharex=True)
    axes[0].plot(data[:, 0], 1e3 * data[:, col["task_error"]])
    axes[0].set_ylabel("position error (mm)")
    axes[1].plot(data[:, 0], data[:, col["mid_range"]])
    axes[1].axhline(1.0, color="k", lw=0.5)
    axes[1].set_ylabel("mini distance to mid-range")
    axes[1].set_xlabel("t (s)")
    fig.suptitle(os.path.basename(path)[:-4])
    fig.savefig(path[:-4] + ".png", dpi=90)
    plt.close(fig)
"#;
    let candidates: Vec<String> = std::env::var("OPSPACE_PYTHON")
        .into_iter()
        .chain([".venv/bin/python".to_string(), "python3".to_string()])
        .collect();
    for py in candidates {
        let ok = std::process::Command::new(&py)
            .args(["-c", SCRIPT, &out.display().to_string()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if ok {
            println!("PNG plots written next to the CSV files (with {py})");
            return;
        }
    }
    println!("PNG plots skipped: no Python with numpy and matplotlib found (pip install 'opspace[plot]', or set OPSPACE_PYTHON)");
}

fn scenario_name(s: ScenarioName) -> &'static str {
    match s {
        ScenarioName::DynamicConsistency => "dynamic-consistency",
        ScenarioName::Dextrous => "dextrous",
        ScenarioName::EffectiveMass => "effective-mass",
        ScenarioName::Prismatic => "prismatic",
    }
}

/// Runs a scenario for the demo on the bundled robot `urdf`, writes its files, and
/// returns a look-up of its summary (NaN for a missing key).
fn demo_scenario(
    which: ScenarioName,
    urdf: &str,
    split: &str,
    out: &Path,
) -> Res<impl Fn(&str) -> f64> {
    let r = run_scenario(which, urdf, "tool", split, None)?;
    write_result(&r, out)?;
    Ok(move |k: &str| r.get(k).unwrap_or(f64::NAN))
}

fn demo(out: &Path) -> Res<()> {
    let t0 = Instant::now();
    let mut report = String::new();
    let mut line = |s: String| {
        println!("{s}");
        report.push_str(&s);
        report.push('\n');
    };
    let nine = ModelBuilder::from_urdf_str(SPATIAL_9DOF)
        .and_then(|b| b.build())
        .map_err(|e| e.to_string())?;
    let cart = ModelBuilder::from_urdf_str(CARTESIAN)
        .and_then(|b| b.build())
        .map_err(|e| e.to_string())?;
    line(
        "opspace demo — Khatib, Reduced Effective Inertia in Macro-/Mini-Manipulator Systems"
            .to_string(),
    );
    line(format!(
        "robots: '{}' ({} DoF, macro {:.0} kg + mini {:.1} kg), '{}' ({} DoF)",
        nine.name(),
        nine.dof(),
        nine.moving_mass()
            - nine
                .subtree_model(3)
                .map_err(|e| e.to_string())?
                .moving_mass(),
        nine.subtree_model(3)
            .map_err(|e| e.to_string())?
            .moving_mass(),
        cart.name(),
        cart.dof()
    ));
    // Theorem 1 over samples.
    let tool = nine.op_point("tool", [0.0; 3]).map_err(|e| e.to_string())?;
    let mut mm = MacroMini::new(&nine, tool, Split::Joint("mini_joint1".into()), false)
        .map_err(|e| e.to_string())?;
    let mut rng = SmallRng::seed_from_u64(1);
    let (mut lo, mut hi, mut worst_bound_gap, mut eq5) =
        (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    let mut n_ok = 0;
    for _ in 0..200 {
        let q = random_q(&nine, &mut rng);
        if let Ok(a) = mm.analyze(&q) {
            n_ok += 1;
            for k in 0..6 {
                lo = lo.min(a.ratios[k]);
                hi = hi.max(a.ratios[k]);
                worst_bound_gap = worst_bound_gap.min(a.ratios[k] - a.lower_bounds[k]);
            }
            eq5 = eq5.max(a.eq5_residual);
        }
    }
    line(format!("[Theorem 1] λ_k(Λ_O)/λ_k(Λ_m(O)) over {n_ok} random configurations of the 9-DoF system: {lo:.4} … {hi:.6} (≤ 1: the whole is no heavier than the mini); every ratio above its lower bound (smallest margin {worst_bound_gap:.2e}); Eq. 5 residual ≤ {eq5:.1e}"));
    // Corollary 2.
    let ctool = cart.op_point("tool", [0.0; 3]).map_err(|e| e.to_string())?;
    let mut cm = MacroMini::new(&cart, ctool, Split::Joint("mini_x_joint".into()), true)
        .map_err(|e| e.to_string())?;
    let a = cm.analyze(&cart.neutral()).map_err(|e| e.to_string())?;
    let diff = (&a.lambda_o - &a.lambda_m).amax() / a.lambda_m.amax();
    line(format!(
        "[Corollary 2] six-prismatic structure: |Λ_O − Λ_m(O)| / |Λ_m(O)| = {diff:.1e} (identical)"
    ));
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create '{}': {e}", out.display()))?;
    // The four scenarios.
    let g = demo_scenario(
        ScenarioName::EffectiveMass,
        SPATIAL_9DOF,
        "mini_joint1",
        out,
    )?;
    line(format!("[Reduced effective inertia, rapier] pushing the tool along x: measured {:.4} kg = 1/(uᵀΛ_O⁻¹u) {:.4} kg; mini alone {:.4} kg; the macro carrying the mini locked rigid {:.2} kg", g("x.measured_kg"), g("x.predicted_whole_kg"), g("x.mini_alone_kg"), g("x.macro_with_rigid_mini_kg")));
    let g = demo_scenario(ScenarioName::Prismatic, CARTESIAN, "mini_x_joint", out)?;
    line(format!("[Prismatic, rapier] measured effective mass along x with the macro at {:.1} kg, {:.0} kg, {:.0} kg: {:.4}, {:.4}, {:.4} kg; the mini's: {:.4} kg", g("factor_0.01.macro_mass_kg"), g("factor_1.macro_mass_kg"), g("factor_100.macro_mass_kg"), g("factor_0.01.x.measured_kg"), g("factor_1.x.measured_kg"), g("factor_100.x.measured_kg"), g("factor_1.x.mini_alone_kg")));
    let g = demo_scenario(
        ScenarioName::DynamicConsistency,
        SPATIAL_9DOF,
        "mini_joint1",
        out,
    )?;
    line(format!("[Dynamic consistency, rapier] tool path change under large null-space torques: {:.2} mm through Nᵀ, {:.0} mm through I − JᵀJ⁺ᵀ", 1e3 * g("deviation_consistent_m"), 1e3 * g("deviation_pseudoinverse_m")));
    let g = demo_scenario(ScenarioName::Dextrous, SPATIAL_9DOF, "mini_joint1", out)?;
    line(format!("[Dextrous coordination, rapier] 0.62 m path: without V_dextrous the mini sits at a limit {:.0} % of the time and the tool strays {:.0} mm; with it {:.0} % and {:.0} mm", 100.0 * g("without_dextrous.time_share_at_a_limit"), 1e3 * g("without_dextrous.max_tracking_error_m"), 100.0 * g("with_dextrous.time_share_at_a_limit"), 1e3 * g("with_dextrous.max_tracking_error_m")));
    line(format!(
        "CSV time series and summaries in '{}' ({:.1} s)",
        out.display(),
        t0.elapsed().as_secs_f64()
    ));
    std::fs::write(out.join("report.txt"), &report).map_err(|e| e.to_string())?;
    plots(out);
    Ok(())
}
