//! `opspace simulate SCENARIO`: one testbed scenario in rapier — its summary printed,
//! its time series written as CSV with a `*_summary.json`, and PNG plots.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use opspace::sim::scenarios::{
    dextrous, dynamic_consistency, effective_mass, limits, mobile, priority, prismatic, standing,
};
use opspace::sim::Outcome;
use opspace::Model;
use serde::Serialize;
use serde_json::Value;

use crate::error::CliResult;
use crate::output::Out;
use crate::progress::Progress;
use crate::{plots, robots};

/// The scenarios.
#[derive(Clone, Copy, ValueEnum)]
pub enum Scenario {
    /// Null-space torques through Nᵀ vs I − JᵀJ⁺ᵀ.
    DynamicConsistency,
    /// A long path with and without the dextrous potential.
    Dextrous,
    /// Effective mass measured by pushing the end effector.
    EffectiveMass,
    /// The six-prismatic structure over macro masses.
    Prismatic,
    /// A task hierarchy against the same tasks at equal priority.
    Priority,
    /// A mobile manipulator's effective mass, without and with a geared macro.
    Mobile,
    /// An aggressive step: the law with clipped torques against the QP within the limits.
    Limits,
    /// Talos standing on both feet reaching 20 cm forward with a hand (whole-body control).
    StandingTalos,
    /// Solo-12 standing on four feet shifting its trunk 5 cm (whole-body control).
    StandingSolo,
    /// The mobile Panda reaching 20 cm forward on its actuated planar base.
    StandingMobile,
}

impl Scenario {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::DynamicConsistency => "dynamic-consistency",
            Scenario::Dextrous => "dextrous",
            Scenario::EffectiveMass => "effective-mass",
            Scenario::Prismatic => "prismatic",
            Scenario::Priority => "priority",
            Scenario::Mobile => "mobile",
            Scenario::Limits => "limits",
            Scenario::StandingTalos => "standing-talos",
            Scenario::StandingSolo => "standing-solo",
            Scenario::StandingMobile => "standing-mobile",
        }
    }

    /// `true` for the standing scenarios (floating robots under whole-body control).
    pub fn standing(self) -> bool {
        matches!(
            self,
            Scenario::StandingTalos | Scenario::StandingSolo | Scenario::StandingMobile
        )
    }

    /// The default first mini joint of the bundled robot the scenario runs on.
    fn default_split(self) -> &'static str {
        match self {
            Scenario::Prismatic => "mini_x_joint",
            Scenario::Mobile => "panda_joint1",
            _ => "mini_joint1",
        }
    }
}

/// Arguments of `simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Which scenario.
    pub scenario: Scenario,
    /// The robot's URDF or MJCF file (default: the bundled nine-DoF system; the six-prismatic one
    /// for `prismatic`, the mobile manipulator for `mobile`). Needs a frame `tool` and a
    /// joint `mini_joint1` (or pass --frame / --split).
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Operational frame.
    #[arg(long, default_value = "tool")]
    pub frame: String,
    /// First mini joint.
    #[arg(long)]
    pub split: Option<String>,
    /// Duration in seconds (dynamic-consistency, dextrous, priority, limits; at most
    /// 600 s).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Directory for the CSV files and summary.json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write a Rerun recording of the robot, its ellipsoids and the runs.
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    #[command(flatten)]
    pub model: robots::ModelOptions,
}

/// A scenario's outcome with its summary as JSON: what the CLI prints and writes.
pub struct Report {
    /// The runs and the name.
    pub outcome: Outcome<Value>,
}

impl Report {
    fn from<S: Serialize>(o: Outcome<S>) -> Self {
        let summary = o.summary_json();
        Self {
            outcome: Outcome {
                name: o.name,
                runs: o.runs,
                summary,
            },
        }
    }

    /// Writes the CSV files and the summary into `dir`.
    pub fn write(&self, dir: &Path) -> CliResult {
        self.outcome
            .write_files(dir)
            .map(|_| ())
            .map_err(crate::error::CliError::io(format!(
                "cannot write into '{}'",
                dir.display()
            )))
    }

    /// The summary flattened to `key = value` pairs (`x.measured_kg`,
    /// `factors.0.macro_mass_kg`, ...); `None` for an absent value (a run that did not
    /// diverge has no divergence time).
    /// The JSON numbers are kept as they are, so that counts stay integers.
    pub fn flat(&self) -> Vec<(String, Option<serde_json::Number>)> {
        fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, Option<serde_json::Number>)>) {
            let key = |k: &str| {
                if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                }
            };
            match v {
                Value::Object(m) => m.iter().for_each(|(k, v)| walk(&key(k), v, out)),
                Value::Array(a) => a
                    .iter()
                    .enumerate()
                    .for_each(|(i, v)| walk(&key(&i.to_string()), v, out)),
                Value::Number(x) => out.push((prefix.to_string(), Some(x.clone()))),
                Value::Null => out.push((prefix.to_string(), None)),
                _ => {}
            }
        }
        let mut out = Vec::new();
        walk("", &self.outcome.summary, &mut out);
        out
    }
}

/// Runs `which` on `model` with the scenario's default options, `frame`, `split` and
/// `duration` (where the scenario has one), drawing a progress bar.
pub fn run_scenario(
    which: Scenario,
    model: &Model,
    frame: &str,
    split: &str,
    duration: Option<f64>,
) -> CliResult<Report> {
    let mut bar = Progress::new(which.name());
    let mut progress = |f: f64| bar.update(f);
    let report = match which {
        Scenario::DynamicConsistency => {
            let options = dynamic_consistency::Options {
                frame: frame.into(),
                duration: duration.unwrap_or(2.0),
                ..Default::default()
            };
            Report::from(dynamic_consistency::run_with_progress(
                model,
                &options,
                &mut progress,
            )?)
        }
        Scenario::Dextrous => {
            let options = dextrous::Options {
                frame: frame.into(),
                first_mini_joint: split.into(),
                duration: duration.unwrap_or(3.0),
                ..Default::default()
            };
            Report::from(dextrous::run_with_progress(model, &options, &mut progress)?)
        }
        Scenario::EffectiveMass => {
            let options = effective_mass::Options {
                frame: frame.into(),
                first_mini_joint: split.into(),
                q: None,
            };
            Report::from(effective_mass::run(model, &options)?)
        }
        Scenario::Prismatic => {
            let options = prismatic::Options {
                frame: frame.into(),
                first_mini_joint: split.into(),
                ..Default::default()
            };
            Report::from(prismatic::run(model, &options)?)
        }
        Scenario::Mobile => {
            let options = mobile::Options {
                frame: frame.into(),
                first_mini_joint: split.into(),
                ..Default::default()
            };
            Report::from(mobile::run(model, &options)?)
        }
        Scenario::Priority => {
            let options = priority::Options {
                frame: frame.into(),
                duration: duration.unwrap_or(2.0),
                ..Default::default()
            };
            Report::from(priority::run_with_progress(model, &options, &mut progress)?)
        }
        Scenario::Limits => {
            // The macro/mini split is reported where the model has the joint; a split
            // other than the default that the model lacks is an error.
            if split != "mini_joint1" {
                model.idx_v(split)?;
            }
            let options = limits::Options {
                frame: frame.into(),
                first_mini_joint: model.idx_v(split).is_ok().then(|| split.to_string()),
                duration: duration.unwrap_or(2.0),
                ..Default::default()
            };
            Report::from(limits::run_with_progress(model, &options, &mut progress)?)
        }
        Scenario::StandingTalos | Scenario::StandingSolo | Scenario::StandingMobile => {
            let mut options = match which {
                Scenario::StandingTalos => standing::Options::talos(),
                Scenario::StandingSolo => standing::Options::solo(),
                _ => standing::Options::mobile_panda(),
            };
            if let Some(d) = duration {
                options.duration = d;
            }
            Report::from(standing::run_with_progress(model, &options, &mut progress)?)
        }
    };
    bar.finish();
    Ok(report)
}

/// Runs `simulate`.
pub fn run(args: Args) -> CliResult {
    let which = args.scenario;
    let model = match &args.robot {
        Some(p) => robots::load_with(p, &args.model)?,
        None if matches!(which, Scenario::Prismatic) => {
            robots::from_text_with(robots::CARTESIAN, &args.model)?
        }
        None if matches!(which, Scenario::Mobile | Scenario::StandingMobile) => {
            robots::from_text_with(robots::MOBILE_PANDA, &args.model)?
        }
        None if matches!(which, Scenario::StandingTalos) => robots::talos(&args.model)?,
        None if matches!(which, Scenario::StandingSolo) => {
            let mut options = args.model.clone();
            options.floating_base = true;
            robots::from_text_with(robots::SOLO12, &options)?
        }
        None => robots::from_text_with(robots::SPATIAL_9DOF, &args.model)?,
    };
    let split = args.split.as_deref().unwrap_or(if args.robot.is_none() {
        which.default_split()
    } else {
        "mini_joint1"
    });
    let t0 = Instant::now();
    let report = run_scenario(which, &model, &args.frame, split, args.duration)?;
    if std::io::stderr().is_terminal() {
        eprintln!(
            "{} (rapier, 1 kHz): {:.1} s",
            which.name(),
            t0.elapsed().as_secs_f64()
        );
    }
    let mut out = Out::stdout();
    for (k, v) in report.flat() {
        match v {
            // Counts as integers, measurements in scientific notation.
            Some(v) if v.is_u64() || v.is_i64() => out.line(format!("{k} = {v}"))?,
            Some(v) => out.line(format!("{k} = {:.6e}", v.as_f64().unwrap_or(f64::NAN)))?,
            None => out.line(format!("{k} = none"))?,
        }
    }
    if args.rerun.is_some() && which.standing() {
        return Err(crate::error::CliError::Usage(
            "--rerun records the fixed-base scenarios' robot and tool; the standing scenarios write their runs as CSV (--out)".into(),
        ));
    }
    if let Some(file) = &args.rerun {
        // The recording reads the runs from their CSV files and the robot from its file
        // (the bundled robots as URDF).
        let dir = args.out.clone().unwrap_or_else(|| {
            std::env::temp_dir().join(format!("opspace-rerun-{}", std::process::id()))
        });
        report.write(&dir)?;
        let robot = match &args.robot {
            Some(p) => p.clone(),
            None => {
                let p = dir.join("robot.urdf");
                let text = match which {
                    Scenario::Prismatic => robots::CARTESIAN,
                    Scenario::Mobile => robots::MOBILE_PANDA,
                    _ => robots::SPATIAL_9DOF,
                };
                crate::output::write_file(&p, text)?;
                p
            }
        };
        out.line(crate::rerun::record(
            &robot,
            &args.frame,
            split,
            &dir,
            file,
        )?)?;
    }
    if let Some(dir) = &args.out {
        report.write(dir)?;
        out.line(format!(
            "wrote {} run(s) to {}",
            report.outcome.runs.len(),
            dir.display()
        ))?;
        if !report.outcome.runs.is_empty() {
            out.line(plots::render(dir))?;
        }
    }
    out.finish()
}
