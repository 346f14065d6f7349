//! `opspace inspect ROBOT.urdf [--json]`: the kinematic tree, the joints with their
//! limits, the frames, the masses and every problem found while loading.

use std::path::PathBuf;

use opspace::Model;
use serde_json::{json, Value};

use crate::error::CliResult;
use crate::output::Out;
use crate::robots;

/// Arguments of `inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub model: robots::ModelOptions,
}

fn fmt_limit(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "∞".into()
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn as_json(model: &Model) -> Value {
    let armature: Vec<f64> = model.armature().collect();
    let joints: Vec<Value> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let k = j.idx_v;
            let arm = &armature[k..k + j.nv];
            json!({
                "index": i, "name": j.name, "type": j.kind.as_str(),
                "idx_q": j.idx_q, "nq": j.nq, "idx_v": j.idx_v, "nv": j.nv,
                "velocity_names": model.velocity_names().skip(k).take(j.nv).collect::<Vec<_>>(),
                "parent_link": j.parent_link, "child_link": j.child_link,
                "parent_joint": model.parent(k).map(|p| model.velocity_joint(p).name.clone()),
                "axis": [j.axis.x, j.axis.y, j.axis.z],
                "lower": finite(j.limits.lower), "upper": finite(j.limits.upper),
                "velocity": finite(j.limits.velocity), "effort": finite(j.limits.effort),
                "mimic": j.mimic.as_ref().map(|m| m.joint.clone()),
                "armature": if j.nv == 1 { json!(arm[0]) } else { json!(arm) },
            })
        })
        .collect();
    let frames: Vec<Value> = model
        .frames()
        .iter()
        .map(|f| json!({"name": f.name, "joint": f.body.map(|b| model.velocity_joint(b).name.clone())}))
        .collect();
    json!({
        "name": model.name(), "root": model.root_link(), "dof": model.dof(),
        "nq": model.nq(), "nv": model.nv(),
        "moving_mass": model.moving_mass(), "base_mass": model.base_mass(),
        "joints": joints, "frames": frames, "warnings": model.warnings(),
        "structural_singularity": opspace::cholesky::structural_singularity(model),
        "payloads": model.payload_names(),
    })
}

/// Runs `inspect`.
pub fn run(args: Args) -> CliResult {
    let model = robots::load_with(&args.urdf, &args.model)?;
    let mut out = Out::stdout();
    if args.json {
        out.json(&as_json(&model))?;
        return out.finish();
    }
    out.line(format!(
        "robot '{}': {} DoF (nq = {}, nv = {}), root '{}'",
        model.name(),
        model.dof(),
        model.nq(),
        model.nv(),
        model.root_link()
    ))?;
    out.line(format!(
        "mass: {:.4} kg moving, {:.4} kg on the base",
        model.moving_mass(),
        model.base_mass()
    ))?;
    out.line("joints (tree order; q and v are the indices in q and v):")?;
    let armature: Vec<f64> = model.armature().collect();
    for j in model.joints() {
        let k = j.idx_v;
        // Indented by depth, up to 32 levels (a 50,000-link chain stays readable and small).
        let depth = model.depth(k).min(32);
        let coords = |i: usize, n: usize| {
            if n == 1 {
                format!("{i}")
            } else {
                format!("{i}..{}", i + n)
            }
        };
        let arm = &armature[k..k + j.nv];
        out.line(format!(
            "  q {:>7} v {:>7} {}{} [{}] {} → {}  axis ({:.3}, {:.3}, {:.3})  limits [{}, {}]  v ≤ {}  effort ≤ {}{}{}",
            coords(j.idx_q, j.nq), coords(j.idx_v, j.nv),
            "  ".repeat(depth), j.name, j.kind.as_str(), j.parent_link, j.child_link,
            j.axis.x, j.axis.y, j.axis.z, fmt_limit(j.limits.lower), fmt_limit(j.limits.upper),
            fmt_limit(j.limits.velocity), fmt_limit(j.limits.effort),
            if arm.iter().any(|&a| a > 0.0) { format!("  armature {arm:?}") } else { String::new() },
            j.mimic.as_ref().map(|m| format!("  (mimics {})", m.joint)).unwrap_or_default()
        ))?;
    }
    let payloads = model.payload_names();
    if !payloads.is_empty() {
        out.line(format!("payloads: {}", payloads.join(", ")))?;
    }
    out.line(format!("frames ({}):", model.frames().len()))?;
    for f in model.frames() {
        let on = f
            .body
            .map(|b| format!("moves with '{}'", model.velocity_joint(b).name))
            .unwrap_or_else(|| "on the base".into());
        out.line(format!("  {} ({on})", f.name))?;
    }
    let singular = opspace::cholesky::structural_singularity(&model);
    let count = model.warnings().len() + usize::from(singular.is_some());
    if count == 0 {
        out.line("problems: none")?;
    } else {
        out.line(format!("problems ({count}):"))?;
        if let Some(s) = &singular {
            out.line(format!("  error: {s}"))?;
        }
        for w in model.warnings() {
            out.line(format!("  warning: {w}"))?;
        }
    }
    out.finish()
}
