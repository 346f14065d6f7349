//! `opspace inspect ROBOT [--json]` (a URDF or MJCF file): the kinematic tree, the joints with their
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
    /// The robot's URDF or MJCF (MuJoCo XML) file.
    #[arg(value_name = "ROBOT")]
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
    } else if x < 0.0 {
        "−∞".into()
    } else {
        "∞".into()
    }
}

/// For each velocity coordinate, the number of joints (not axis bodies) from the base
/// to its joint, inclusive: one pass, parents first.
fn joint_counts(model: &Model) -> Vec<usize> {
    let mut c = vec![0usize; model.nv()];
    for k in 0..model.nv() {
        let first = usize::from(model.velocity_joint(k).idx_v == k);
        c[k] = model.parent(k).map_or(0, |p| c[p]) + first;
    }
    c
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn as_json(model: &Model) -> Value {
    let armature: Vec<f64> = model.armature().collect();
    let vnames: Vec<&str> = model.velocity_names().collect();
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
                "velocity_names": &vnames[k..k + j.nv],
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
    out.line(
        "joints (tree order; q a..b and v a..b: the joint's coordinates are q[a], …, q[b−1] and v[a], …, v[b−1]):",
    )?;
    let armature: Vec<f64> = model.armature().collect();
    let counts = joint_counts(&model);
    let vnames: Vec<&str> = model.velocity_names().collect();
    let cnames = model.configuration_names();
    for j in model.joints() {
        let k = j.idx_v;
        // Indented by depth, up to 32 levels (a 50,000-link chain stays readable and small).
        let depth = (counts[k] - 1).min(32);
        let coords = |i: usize, n: usize| {
            if n == 1 {
                format!("{i}")
            } else {
                format!("{i}..{}", i + n)
            }
        };
        let arm = &armature[k..k + j.nv];
        let axis = match j.kind {
            opspace::JointKind::Floating | opspace::JointKind::Spherical => String::new(),
            opspace::JointKind::Planar => format!(
                "  plane normal ({:.3}, {:.3}, {:.3})",
                j.axis.x, j.axis.y, j.axis.z
            ),
            _ => format!("  axis ({:.3}, {:.3}, {:.3})", j.axis.x, j.axis.y, j.axis.z),
        };
        let names = &vnames[k..k + j.nv];
        let coords_named = if j.nv > 1 || j.nq > 1 {
            let q_names: Vec<&str> = cnames[j.idx_q..j.idx_q + j.nq]
                .iter()
                .map(|n| n.rsplit('.').next().unwrap_or_default())
                .collect();
            format!(
                "  q = ({}), v = ({})",
                q_names.join(", "),
                names
                    .iter()
                    .map(|n| n.rsplit('.').next().unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        };
        out.line(format!(
            "  q {:>7} v {:>7} {}{} [{}] {} → {}{axis}{coords_named}  limits [{}, {}]  v ≤ {}  effort ≤ {}{}{}",
            coords(j.idx_q, j.nq), coords(j.idx_v, j.nv),
            "  ".repeat(depth), j.name, j.kind.as_str(), j.parent_link, j.child_link,
            fmt_limit(j.limits.lower), fmt_limit(j.limits.upper),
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
