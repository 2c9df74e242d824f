//! `handclasp fk`: forward kinematics of one robot, to check a URDF against the pendant.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;
use serde::Serialize;

use crate::kinematics::{ChainSpec, JointKind, RobotModel};
use crate::report::{TransformJson, format_transform};

/// Forward kinematics: print base_from_tip for joint values.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp fk --urdf robots/ur5e.urdf --base base --deg --q 0,-90,90,-90,-90,0
  handclasp fk --urdf robots/kr6r900sixx.urdf --tool robots/gripper.urdf --q 0,-1.57,1.57,0,0,0 --json out/fk.json")]
pub struct FkArgs {
    /// Arm URDF.
    #[arg(long, value_name = "URDF")]
    pub urdf: PathBuf,
    /// Tool URDF attached at the flange (its TCP becomes the default tip).
    #[arg(long, value_name = "URDF")]
    pub tool: Option<PathBuf>,
    /// Base link (default: the URDF root; for a UR arm `base` is the controller's base frame).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
    /// Tip link (default: the tool's TCP, else the arm's one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// The arm's link the tool is mounted on (default: `tool0`, else the arm's one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub flange: Option<String>,
    /// Joint values, comma-separated, in chain order (rad and m; see --deg).
    #[arg(long, value_name = "q1,q2,...", allow_hyphen_values = true)]
    pub q: String,
    /// Read revolute joint values in degrees (prismatic stay in metres).
    #[arg(long)]
    pub deg: bool,
    /// Write the result as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

#[derive(Serialize)]
struct FkJson {
    base_from_tip: TransformJson,
    joints: Vec<String>,
    q: Vec<f64>,
    base: String,
    tip: String,
}

pub(crate) fn run(args: &FkArgs) -> anyhow::Result<ExitCode> {
    let spec =
        ChainSpec { base: args.base.clone(), tip: args.tip.clone(), flange: args.flange.clone(), tool_mount: None };
    let model = RobotModel::load(&args.urdf, args.tool.as_deref(), &spec)?;
    for n in &model.notes {
        eprintln!("note: {n}");
    }
    let chain = &model.chain;
    let mut q = Vec::new();
    for (i, text) in args.q.split(',').enumerate() {
        let v: f64 =
            text.trim().parse().with_context(|| format!("--q: value {} `{}` is not a number", i + 1, text.trim()))?;
        q.push(v);
    }
    if q.len() != chain.dof() {
        let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
        anyhow::bail!(
            "--q: {} values given, the chain {} -> {} has {} joints: {}",
            q.len(),
            chain.base(),
            chain.tip(),
            chain.dof(),
            names.join(", ")
        );
    }
    if args.deg {
        for (v, j) in q.iter_mut().zip(chain.joints()) {
            if j.kind != JointKind::Prismatic {
                *v = v.to_radians();
            }
        }
    }
    chain.check_q(&q)?;
    let x = chain.base_from_tip(&q);
    outln!("{} -> {} ({} joints)", chain.base(), chain.tip(), chain.dof());
    for (j, v) in chain.joints().iter().zip(&q) {
        let inside = if *v < j.lower || *v > j.upper { "  OUTSIDE LIMITS" } else { "" };
        outln!("  {:<22} {:>12.6}{inside}", j.name, v);
    }
    outln!("base_from_tip:");
    out!("{}", format_transform(&x, chain.base(), chain.tip(), "  "));
    if let Some(path) = &args.json {
        let doc = FkJson {
            base_from_tip: TransformJson::from(&x),
            joints: chain.joints().iter().map(|j| j.name.clone()).collect(),
            q,
            base: chain.base().to_string(),
            tip: chain.tip().to_string(),
        };
        crate::report::write_json(path, &doc)?;
        outln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
