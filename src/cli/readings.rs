//! `handclasp readings`: the clasps in two robots' joint streams, as the readings CSV.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use crate::kinematics::{ChainSpec, RobotModel};
use crate::streams::{FindSettings, GripperCondition, find_clasps, read_bag, read_log, readings_of};

/// Find the clasps in joint streams: windows in which both robots stand still (every chain
/// joint within --still-rad / --still-m over any --dwell-s of the window) and, with --gripper,
/// the gripper is closed; each clasp's reading is the mean over its window.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp readings --bag cell.mcap --topic a=/robot_a/joint_states --topic b=/robot_b/joint_states \\
      --scene scenes/default.toml --gripper 'b.finger_1_joint>0.02' --out readings.csv --json found.json
  handclasp readings --log pendant.csv --time-column t --units deg --scene scenes/default.toml --out readings.csv")]
#[command(group(clap::ArgGroup::new("source").required(true).args(["bag", "log"])))]
pub struct ReadingsArgs {
    /// A ROS 2 bag with each robot's sensor_msgs/msg/JointState topic: an MCAP file, or the
    /// folder `ros2 bag record -s mcap` writes.
    #[arg(long, value_name = "BAG.mcap")]
    pub bag: Option<PathBuf>,
    /// A robot's topic in the bag: `a=/TOPIC` and `b=/TOPIC` (both needed with --bag).
    #[arg(long, value_name = "ROBOT=TOPIC")]
    pub topic: Vec<String>,
    /// A timestamped CSV log: a time column and `a.<joint>` / `b.<joint>` columns.
    #[arg(long, value_name = "LOG.csv", requires = "time_column")]
    pub log: Option<PathBuf>,
    /// The log's time column (seconds).
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Units of the log's joint values: rad (rad and m) or deg (deg and mm).
    #[arg(long, value_enum, default_value_t = super::calibrate::UnitsArg::Rad)]
    pub units: super::calibrate::UnitsArg,
    /// The robots (arm and tool URDFs) from this scene file.
    #[arg(long, value_name = "SCENE.toml", conflicts_with_all = ["robot_a", "robot_b"])]
    pub scene: Option<PathBuf>,
    /// Robot A's arm URDF.
    #[arg(long, value_name = "URDF")]
    pub robot_a: Option<PathBuf>,
    /// Robot A's tool URDF.
    #[arg(long, value_name = "URDF")]
    pub tool_a: Option<PathBuf>,
    /// Robot B's arm URDF.
    #[arg(long, value_name = "URDF")]
    pub robot_b: Option<PathBuf>,
    /// Robot B's tool URDF.
    #[arg(long, value_name = "URDF")]
    pub tool_b: Option<PathBuf>,
    /// The gripper's closed condition, `b.JOINT<VALUE` or `b.JOINT>VALUE` (the joint's units).
    #[arg(long, value_name = "ROBOT.JOINT<VALUE")]
    pub gripper: Option<String>,
    /// The shortest window in which both robots stand still that counts as a clasp (s).
    #[arg(long, value_name = "S", default_value_t = FindSettings::default().dwell_s)]
    pub dwell_s: f64,
    /// The most a revolute joint may range over a dwell while still (rad).
    #[arg(long, value_name = "RAD", default_value_t = FindSettings::default().still_rad)]
    pub still_rad: f64,
    /// The most a prismatic joint may range over a dwell while still (m).
    #[arg(long, value_name = "M", default_value_t = FindSettings::default().still_m)]
    pub still_m: f64,
    /// Rename a stream's joint to the URDF's: `a.FROM=TO` (repeatable).
    #[arg(long, value_name = "ROBOT.FROM=TO")]
    pub map: Vec<String>,
    /// The readings CSV to write (the format `calibrate --readings` takes).
    #[arg(long, value_name = "READINGS.csv")]
    pub out: PathBuf,
    /// Each clasp's window (times, samples, spread) as JSON.
    #[arg(long, value_name = "REPORT.json")]
    pub json: Option<PathBuf>,
}

fn models(args: &ReadingsArgs) -> anyhow::Result<(RobotModel, RobotModel)> {
    if let Some(p) = &args.scene {
        let s = super::load_scene(p, &[])?;
        return Ok((s.a.model().context("robot A")?, s.b.model().context("robot B")?));
    }
    let a = args.robot_a.clone().context("give --scene or --robot-a and --robot-b")?;
    let b = args.robot_b.clone().context("give --scene or --robot-a and --robot-b")?;
    let load = |arm: &PathBuf, tool: &Option<PathBuf>, who: &str| {
        RobotModel::load(arm, tool.as_deref(), &ChainSpec::default()).with_context(|| format!("robot {who}"))
    };
    Ok((load(&a, &args.tool_a, "A")?, load(&b, &args.tool_b, "B")?))
}

pub(crate) fn run(args: &ReadingsArgs) -> anyhow::Result<ExitCode> {
    let (a, b) = models(args)?;
    let mut maps: [BTreeMap<String, String>; 2] = Default::default();
    for m in &args.map {
        let bad = || anyhow::anyhow!("--map {m}: expected ROBOT.FROM=TO (a.FROM=TO or b.FROM=TO)");
        let (lhs, to) = m.split_once('=').ok_or_else(bad)?;
        let (robot, from) = lhs.split_once('.').ok_or_else(bad)?;
        let k = match robot {
            "a" => 0,
            "b" => 1,
            _ => return Err(bad()),
        };
        maps[k].insert(from.trim().to_string(), to.trim().to_string());
    }
    let (sa, sb) = if let Some(bag) = &args.bag {
        let mut topics: [Option<String>; 2] = [None, None];
        for t in &args.topic {
            let (robot, topic) =
                t.split_once('=').with_context(|| format!("--topic {t}: expected ROBOT=TOPIC (a=/x or b=/y)"))?;
            let k = match robot.trim() {
                "a" => 0,
                "b" => 1,
                r => anyhow::bail!("--topic {t}: the robot is `a` or `b`, got `{r}`"),
            };
            topics[k] = Some(topic.trim().to_string());
        }
        let [Some(ta), Some(tb)] = &topics else { anyhow::bail!("--bag needs --topic a=/TOPIC and --topic b=/TOPIC") };
        read_bag(bag, (ta, tb), (&maps[0], &maps[1]))?
    } else {
        let log = args.log.as_ref().context("give --bag or --log")?;
        let time = args.time_column.as_deref().context("--log needs --time-column")?;
        let deg = (args.units == super::calibrate::UnitsArg::Deg).then_some((&a, &b));
        read_log(log, time, (&maps[0], &maps[1]), deg)?
    };
    let settings = FindSettings {
        dwell_s: args.dwell_s,
        still_rad: args.still_rad,
        still_m: args.still_m,
        gripper: args
            .gripper
            .as_deref()
            .map(str::parse::<GripperCondition>)
            .transpose()
            .map_err(|e| anyhow::anyhow!("--gripper {e}"))?,
        ..Default::default()
    };
    let found = find_clasps((&a, &b), (&sa, &sb), &settings)?;
    let (clasps, notes) = (&found.clasps, &found.notes);
    for n in notes {
        eprintln!("note: {n}");
    }
    let names = |m: &RobotModel| m.chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let text = crate::data::write_readings(&readings_of(clasps), &names(&a), &names(&b));
    crate::output::write_atomic(&args.out, text)?;
    out!(
        "{:<6} {:>12} {:>12} {:>8} {:>8} {:>13} {:>13}\n",
        "clasp",
        "start s",
        "end s",
        "A n",
        "B n",
        "A spread",
        "B spread"
    );
    for c in clasps {
        out!(
            "{:<6} {:>12.3} {:>12.3} {:>8} {:>8} {:>13.2e} {:>13.2e}\n",
            c.clasp,
            c.t_start_s,
            c.t_end_s,
            c.samples.0,
            c.samples.1,
            c.spread.0,
            c.spread.1
        );
    }
    outln!("{} clasps; wrote {}", clasps.len(), args.out.display());
    if let Some(j) = &args.json {
        let doc = serde_json::json!({ "clasps": clasps, "notes": notes, "dwell_s": settings.dwell_s,
            "still_rad": settings.still_rad, "still_m": settings.still_m,
            "still": { "a": found.still.0, "b": found.still.1 } });
        crate::report::write_json(j, &doc)?;
        outln!("wrote {}", j.display());
    }
    Ok(ExitCode::SUCCESS)
}
