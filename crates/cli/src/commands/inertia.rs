//! `opspace inertia ROBOT --frame F --split J` (a URDF or MJCF file): the macro/mini analysis of paper §3
//! at one configuration (Λ_O, Λ_m(O), Theorem 1's ratios and bounds, effective masses),
//! or its Theorem-1 statistics over `--samples` random configurations.

use std::path::PathBuf;

use opspace::control::{MacroMini, MacroMiniAnalysis, Split, StackedMacroMini, Task};
use opspace::nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use opspace::rand::{rngs::SmallRng, SeedableRng};
use opspace::{Data, Model};
use serde_json::{json, Value};

use crate::error::{CliError, CliResult};
use crate::output::Out;
use crate::robots;

/// The largest `--samples` accepted (a bound on the run time: about a minute here).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Arguments of `inertia`.
#[derive(clap::Args)]
pub struct Args {
    /// The robot's URDF or MJCF (MuJoCo XML) file.
    #[arg(value_name = "ROBOT")]
    pub urdf: PathBuf,
    /// The operational point's frame (a link name); several, comma-separated, for the
    /// stacked analysis of all of them at once (e.g. both hands: m = 12).
    #[arg(long)]
    pub frame: String,
    /// The first joint of the mini-manipulator.
    #[arg(long)]
    pub split: String,
    /// Position task (m = 3) instead of position and orientation (m = 6).
    #[arg(long)]
    pub position_only: bool,
    /// A configuration, comma-separated in joint order (default: mid-range).
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Analyze this many random configurations within the limits and summarize.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the random configurations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub model: robots::ModelOptions,
}

fn parse_q(text: &str, n: usize) -> CliResult<Vec<f64>> {
    let q: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let q = q.map_err(|e| CliError::Usage(format!("--q: {e}")))?;
    if q.len() != n {
        return Err(CliError::Usage(format!(
            "--q has {} values, the robot's configuration has {n} (nq: a (cos, sin) pair per continuous joint, 7 per floating, 4 per planar or spherical; see `opspace inspect`)",
            q.len()
        )));
    }
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(CliError::Usage(format!(
            "--q: value {} is not finite",
            i + 1
        )));
    }
    Ok(q)
}

/// `--samples` within `1..=MAX_SAMPLES`.
fn check_samples(count: usize) -> CliResult {
    if count == 0 || count > MAX_SAMPLES {
        return Err(CliError::Usage(format!(
            "--samples must be between 1 and {MAX_SAMPLES}, got {count}"
        )));
    }
    Ok(())
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

fn analysis_json(a: &MacroMiniAnalysis) -> Value {
    json!({
        "lambda_o": rows(&a.lambda_o), "lambda_m": rows(&a.lambda_m),
        "eig_o": a.eig_o, "eig_m": a.eig_m, "ratios": a.ratios, "lower_bounds": a.lower_bounds,
        "lambda_bar_c_norm": a.lambda_bar_c_norm, "eq5_residual": a.eq5_residual,
        "a22_residual": a.a22_residual, "eq1_residual": a.eq1_residual,
    })
}

/// Effective masses along the base axes and the principal directions of `Λ_O`'s
/// translational block, for the whole and the mini alone.
fn effective_masses(mm: &MacroMini, a: &MacroMiniAnalysis) -> CliResult<Vec<(String, Value)>> {
    let mut dirs: Vec<(String, Vector3<f64>)> = vec![
        ("x".into(), Vector3::x()),
        ("y".into(), Vector3::y()),
        ("z".into(), Vector3::z()),
    ];
    let block = Matrix3::from_fn(|i, j| a.lambda_o[(i, j)]);
    let eig = SymmetricEigen::new(block);
    for k in 0..3 {
        dirs.push((
            format!("principal_{k}"),
            eig.eigenvectors.column(k).into_owned(),
        ));
    }
    dirs.into_iter()
        .map(|(name, u)| {
            let [wm, wp, mm_, mp] = mm.effective_masses(&u)?;
            Ok((
                name,
                json!({"direction": [u.x, u.y, u.z], "whole_moving": wm, "whole_pushed": wp, "mini_moving": mm_, "mini_pushed": mp}),
            ))
        })
        .collect()
}

/// Runs `inertia`.
pub fn run(args: Args) -> CliResult {
    let model = robots::load_with(&args.urdf, &args.model)?;
    if args.frame.contains(',') {
        return stacked(&args, &model);
    }
    let point = model.op_point(&args.frame, [0.0; 3])?;
    let task = if args.position_only {
        Task::position(point)
    } else {
        Task::pose(point)
    };
    let mut mm = MacroMini::new(&model, task, Split::Joint(args.split.clone()))?;
    let mut data = Data::new(&model);
    let mut out = Out::stdout();
    match args.samples {
        Some(count) => sampled(&args, &model, &mut data, &mut mm, count, &mut out)?,
        None => single(&args, &model, &mut data, &mut mm, &mut out)?,
    }
    out.finish()
}

fn sampled(
    args: &Args,
    model: &Model,
    data: &mut Data,
    mm: &mut MacroMini,
    count: usize,
    out: &mut Out,
) -> CliResult {
    check_samples(count)?;
    let mut rng = SmallRng::seed_from_u64(args.seed);
    let stats = mm.sample_theorem1(model, data, count, &mut rng)?;
    let (n_macro, n_mini, m) = (mm.n_macro(), mm.n_mini(), mm.dim());
    if args.json {
        return out.json(&json!({
            "robot": model.name(), "frame": args.frame, "split": args.split,
            "n_macro": n_macro, "n_mini": n_mini, "m": m, "samples": count,
            "singular_samples": stats.singular, "seed": args.seed,
            "ratio_stats": stats.ratio_stats, "min_margin": stats.min_margin,
            "max_eq5_residual": stats.max_eq5_residual,
        }));
    }
    out.line(format!(
        "macro/mini '{}' at '{}', split at '{}': n_M = {n_macro}, n_m = {n_mini}, m = {m}; {count} samples (seed {}), {} singular",
        model.name(), args.frame, args.split, args.seed, stats.singular
    ))?;
    out.line(
        "  λ_k(Λ_O)/λ_k(Λ_m(O))   min      median   max      share within 1 % of Theorem 1's bound",
    )?;
    let f = |x: Option<f64>| x.unwrap_or(f64::NAN);
    for s in &stats.ratio_stats {
        out.line(format!(
            "  k = {}                  {:.4}   {:.4}   {:.4}   {:.1} %",
            s.k,
            f(s.min),
            f(s.median),
            f(s.max),
            100.0 * s.share_bound_tight
        ))?;
    }
    Ok(())
}

fn single(
    args: &Args,
    model: &Model,
    data: &mut Data,
    mm: &mut MacroMini,
    out: &mut Out,
) -> CliResult {
    let q = match &args.q {
        Some(text) => parse_q(text, model.nq())?,
        None => model.mid_range(),
    };
    let a = mm.analyze(model, data, &q)?.clone();
    let masses = effective_masses(mm, &a)?;
    let (n_macro, n_mini) = (mm.n_macro(), mm.n_mini());
    if args.json {
        let masses: serde_json::Map<String, Value> = masses.into_iter().collect();
        return out.json(&json!({
            "robot": model.name(), "frame": args.frame, "split": args.split,
            "n_macro": n_macro, "n_mini": n_mini, "q": q,
            "analysis": analysis_json(&a), "effective_masses": masses,
        }));
    }
    out.line(format!(
        "macro/mini '{}' at '{}', split at '{}': n_M = {n_macro}, n_m = {n_mini}",
        model.name(),
        args.frame,
        args.split
    ))?;
    out.line(format!("q = {q:.4?}"))?;
    out.line(format!("Λ_O ={:.5}", a.lambda_o))?;
    out.line(format!("Λ_m(O) (mini base axes) ={:.5}", a.lambda_m))?;
    out.line("  k   λ_k(Λ_O)     λ_k(Λ_m(O))   ratio    Theorem 1 lower bound")?;
    for k in 0..a.ratios.len() {
        out.line(format!(
            "  {}   {:<12.6} {:<13.6} {:<8.5} {:.5}",
            k + 1,
            a.eig_o[k],
            a.eig_m[k],
            a.ratios[k],
            a.lower_bounds[k]
        ))?;
    }
    out.line(format!(
        "‖Λ̄_C‖ = {:.4e}; Eq. 5 residual {:.1e}; A₂₂ − A_m {:.1e}; Eq. 1 residual {:.1e}",
        a.lambda_bar_c_norm, a.eq5_residual, a.a22_residual, a.eq1_residual
    ))?;
    out.line(format!(
        "effective mass at '{}' (kg): whole moving/pushed, mini alone moving/pushed",
        args.frame
    ))?;
    for (name, e) in masses {
        let g = |k: &str| e[k].as_f64().unwrap_or(f64::NAN);
        out.line(format!(
            "  {name:12} {:9.5} / {:9.5}    {:9.5} / {:9.5}",
            g("whole_moving"),
            g("whole_pushed"),
            g("mini_moving"),
            g("mini_pushed")
        ))?;
    }
    Ok(())
}

/// The stacked analysis of several frames (`--frame a,b,…`): Eq. 5 and Theorem 1 for the
/// stacked task, at one configuration or over `--samples`.
fn stacked(args: &Args, model: &Model) -> CliResult {
    let frames: Vec<&str> = args.frame.split(',').map(str::trim).collect();
    if frames.iter().any(|f| f.is_empty()) {
        return Err(CliError::Usage(format!(
            "--frame '{}': an empty frame name",
            args.frame
        )));
    }
    let tasks = frames
        .iter()
        .map(|f| {
            let p = model.op_point(f, [0.0; 3])?;
            Ok(if args.position_only {
                Task::position(p)
            } else {
                Task::pose(p)
            })
        })
        .collect::<CliResult<Vec<Task>>>()?;
    let mut mm = StackedMacroMini::new(model, &tasks, Split::Joint(args.split.clone()))?;
    let mut data = Data::new(model);
    let mut out = Out::stdout();
    let (n_macro, n_mini, m) = (mm.n_macro(), mm.n_mini(), mm.dim());
    let head = format!(
        "stacked macro/mini '{}' at {} frames {:?}, split at '{}': n_M = {n_macro}, n_m = {n_mini}, m = {m}",
        model.name(),
        frames.len(),
        frames,
        args.split
    );
    if let Some(count) = args.samples {
        check_samples(count)?;
        let mut rng = SmallRng::seed_from_u64(args.seed);
        let (mut lo, mut hi) = (vec![f64::INFINITY; m], vec![f64::NEG_INFINITY; m]);
        let (mut margin, mut eq5, mut singular) = (f64::INFINITY, 0.0f64, 0usize);
        for _ in 0..count {
            let q = model.random_configuration(&mut rng);
            match mm.analyze(model, &mut data, &q) {
                Ok(a) => {
                    for k in 0..m {
                        lo[k] = lo[k].min(a.ratios[k]);
                        hi[k] = hi[k].max(a.ratios[k]);
                        margin = margin.min(a.ratios[k] - a.lower_bounds[k]);
                    }
                    eq5 = eq5.max(a.eq5_residual);
                }
                Err(opspace::Error::Singular { .. }) => singular += 1,
                Err(e) => return Err(e.into()),
            }
        }
        if args.json {
            return out.json(&json!({
                "robot": model.name(), "frames": frames, "split": args.split,
                "n_macro": n_macro, "n_mini": n_mini, "m": m, "samples": count,
                "singular_samples": singular, "seed": args.seed,
                "min_ratio": lo, "max_ratio": hi, "min_margin": margin, "max_eq5_residual": eq5,
            }));
        }
        out.line(format!(
            "{head}; {count} samples (seed {}), {singular} singular",
            args.seed
        ))?;
        out.line("  k    min ratio   max ratio")?;
        for k in 0..m {
            out.line(format!("  {:<4} {:.5}     {:.5}", k + 1, lo[k], hi[k]))?;
        }
        out.line(format!(
            "smallest margin above Theorem 1's bound {margin:.3e}; Eq. 5 residual ≤ {eq5:.1e}"
        ))?;
        return out.finish();
    }
    let q = match &args.q {
        Some(text) => parse_q(text, model.nq())?,
        None => model.mid_range(),
    };
    let a = mm.analyze(model, &mut data, &q)?;
    if args.json {
        return out.json(&json!({
            "robot": model.name(), "frames": frames, "split": args.split,
            "n_macro": n_macro, "n_mini": n_mini, "m": m, "q": q,
            "lambda_o": rows(&a.lambda_o), "lambda_m": rows(&a.lambda_m),
            "eig_o": a.eig_o, "eig_m": a.eig_m, "ratios": a.ratios,
            "lower_bounds": a.lower_bounds, "lambda_bar_c_norm": a.lambda_bar_c_norm,
            "eq5_residual": a.eq5_residual, "a22_residual": a.a22_residual,
        }));
    }
    out.line(head)?;
    out.line(format!("q = {q:.4?}"))?;
    out.line("  k    λ_k(Λ_O)     λ_k(Λ_m)      ratio    Theorem 1 lower bound")?;
    for k in 0..m {
        out.line(format!(
            "  {:<4} {:<12.6} {:<13.6} {:<8.5} {:.5}",
            k + 1,
            a.eig_o[k],
            a.eig_m[k],
            a.ratios[k],
            a.lower_bounds[k]
        ))?;
    }
    out.line(format!(
        "‖Λ̄_C‖ = {:.4e}; Eq. 5 residual {:.1e}; A₂₂ − A_m {:.1e}",
        a.lambda_bar_c_norm, a.eq5_residual, a.a22_residual
    ))?;
    out.finish()
}
