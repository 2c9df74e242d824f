//! `handclasp calibrate`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Args, ValueEnum};

use crate::calib::{
    CAUCHY_DEFAULT, CalibError, CalibOptions, ClaspPair, HUBER_DEFAULT, IdentifyOptions, JointClasp, KinematicPrior,
    Loss, Method, ParamSet, RefineOptions, calibrate, identify,
};
use crate::data::{JointReadings, read_readings};
use crate::kinematics::{
    ChainSpec, GravityModel, JointCorrections, JointKind, RobotModel, clasp_holding_torques, corrected_urdf,
    pairs_from_readings,
};
use crate::report::{calibration_json, identification_text, identified_json, text_report};

/// Robust loss of the `refined` method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LossArg {
    /// Huber (default), threshold 2.80 robust sigmas.
    Huber,
    /// Cauchy, scale 4.03 robust sigmas: gross outliers lose nearly all weight.
    Cauchy,
    /// Plain least squares.
    Squared,
}

/// Units of the joint readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum UnitsArg {
    /// Radians for revolute joints, metres for prismatic ones (the default; URDF units).
    Rad,
    /// Degrees for revolute joints, millimetres for prismatic ones (as a pendant shows them).
    Deg,
}

/// Calibrate base_a_from_base_b from clasp point pairs or from both robots' joint readings.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp calibrate --points tests/data/example_points.csv --method refined --json out/result.json
  handclasp calibrate --robot-a robots/ur5e.urdf --tool-a robots/probe.urdf \\
      --robot-b robots/kr6r900sixx.urdf --tool-b robots/gripper.urdf \\
      --readings tests/data/example_readings.csv
  handclasp calibrate --scene scenes/identify.toml --readings out/identify/readings.csv \\
      --identify joint-offsets,link-lengths --write-urdf-a out/ur5e_identified.urdf")]
#[command(group(clap::ArgGroup::new("input").required(true).args(["points", "readings"])))]
pub struct CalibrateArgs {
    /// Point-pair CSV with header `clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m` (optional `,weight`):
    /// each row is one clasp point in base A and in base B, metres.
    #[arg(long, value_name = "FILE.csv")]
    pub points: Option<PathBuf>,
    /// Joint-readings CSV: `clasp`, then `a.<joint>` and `b.<joint>` columns (rad or m) for
    /// every actuated joint of each chain; needs the robots (--robot-a/--robot-b).
    #[arg(long, value_name = "FILE.csv")]
    pub readings: Option<PathBuf>,
    /// A cell of two or more robots (`[robots.<name>]`, `[[clasps.pairs]]`; a scene file
    /// serves): every base at once from --readings with a `pair` column, with loop and edge checks.
    #[arg(long, value_name = "CELL.toml", conflicts_with_all = ["scene", "robot_a", "robot_b", "tool_a", "tool_b", "points"])]
    pub cell: Option<PathBuf>,
    /// Take robots A and B (arm and tool URDFs) from this scene file instead of --robot-a/--robot-b.
    #[arg(long, value_name = "SCENE.toml", conflicts_with_all = ["robot_a", "robot_b", "tool_a", "tool_b"])]
    pub scene: Option<PathBuf>,
    /// Robot A's arm URDF (with --readings).
    #[arg(long, value_name = "URDF")]
    pub robot_a: Option<PathBuf>,
    /// Tool URDF attached at robot A's flange (its TCP becomes the default tip).
    #[arg(long, value_name = "URDF")]
    pub tool_a: Option<PathBuf>,
    /// Robot A's base link (default: the URDF root; for a UR arm `base` matches the pendant).
    #[arg(long, value_name = "LINK")]
    pub base_a: Option<String>,
    /// Robot A's tip link (default: the tool's TCP, else the arm's one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub tip_a: Option<String>,
    /// Robot A's link the tool is mounted on (default: `tool0`, else the one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub flange_a: Option<String>,
    /// Robot B's arm URDF (with --readings).
    #[arg(long, value_name = "URDF")]
    pub robot_b: Option<PathBuf>,
    /// Tool URDF attached at robot B's flange.
    #[arg(long, value_name = "URDF")]
    pub tool_b: Option<PathBuf>,
    /// Robot B's base link (default: the URDF root).
    #[arg(long, value_name = "LINK")]
    pub base_b: Option<String>,
    /// Robot B's tip link (default: the tool's TCP, else the arm's one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub tip_b: Option<String>,
    /// Robot B's link the tool is mounted on (default: `tool0`, else the one moving leaf).
    #[arg(long, value_name = "LINK")]
    pub flange_b: Option<String>,
    /// Units of the joint readings: rad (rad and m, the default) or deg (deg and mm, as a pendant shows them).
    #[arg(long, value_enum, default_value_t = UnitsArg::Rad)]
    pub units: UnitsArg,
    /// The plausibility bound on the rms residual of the clasps the fit keeps (mm): a fit beyond
    /// it is refused (exit 2) with a diagnosis, since no clasp of two robots leaves such residuals.
    #[arg(long, value_name = "MM", default_value_t = crate::calib::MAX_RMS_RESIDUAL_M * 1e3)]
    pub max_rms_mm: f64,
    /// Solver: gan-dai (the paper), horn, svd, or refined (robust Levenberg–Marquardt, default).
    #[arg(long, default_value = "refined", value_parser = parse_method)]
    pub method: Method,
    /// Per-axis noise of each measured point (mm), in A and B alike; estimated from the residuals if omitted.
    #[arg(long, value_name = "S")]
    pub sigma_mm: Option<f64>,
    /// Robust loss of the refined method.
    #[arg(long, value_enum, default_value_t = LossArg::Huber)]
    pub loss: LossArg,
    /// Identify kinematic parameters beside the base transform from the joint readings (needs
    /// --readings; method refined): `joint-offsets`, `joint-offsets,link-lengths`, or `none`
    /// (base only, the default). Parameters the clasps cannot determine are held and listed.
    #[arg(long, value_name = "SET", value_parser = parse_params)]
    pub identify: Option<ParamSet>,
    /// Kinematic prior for an honest uncertainty: 1-sigma of every joint's zero offset (deg),
    /// for what is not identified (needs --readings).
    #[arg(long, value_name = "DEG")]
    pub offset_sigma_deg: Option<f64>,
    /// Kinematic prior: 1-sigma of every joint origin's length (mm), for what is not identified.
    #[arg(long, value_name = "MM")]
    pub link_sigma_mm: Option<f64>,
    /// Kinematic prior: 1-sigma of every joint's compliance (urad per N m, about zero).
    #[arg(long, value_name = "URAD_PER_NM")]
    pub compliance_sigma_urad_per_nm: Option<f64>,
    /// A known gearbox stiffness of every joint of both robots (N m/rad, a datasheet figure):
    /// its wind-up under the holding torques is taken out of the readings.
    #[arg(long, value_name = "NM_PER_RAD")]
    pub joint_stiffness_nm_per_rad: Option<f64>,
    /// Gravity in base A (m/s^2) for joint compliance: the holding torques come from the URDF
    /// masses (robot B's gravity is this turned into base B by the base estimate).
    #[arg(long, value_name = "X,Y,Z", default_value = "0,0,-9.81", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub gravity_a: Vec3Arg,
    /// Write robot A's arm URDF with the identified corrections in its joint origins (needs --identify).
    #[arg(long, value_name = "URDF", requires = "identify")]
    pub write_urdf_a: Option<PathBuf>,
    /// Write robot B's arm URDF with the identified corrections in its joint origins (needs --identify).
    #[arg(long, value_name = "URDF", requires = "identify")]
    pub write_urdf_b: Option<PathBuf>,
    /// Write the result as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Also write the result in a form ROS cells load: `ros2-launch FILE.launch.py` (a static
    /// transform publisher), `urdf-joint FILE.urdf` (a fixed joint between the base links) or
    /// `yaml FILE.yaml` (xyz, quaternion, rpy and 1-sigma); repeatable. Each names its frames:
    /// the pose of --frame-b in --frame-a.
    #[arg(long, num_args = 2, value_names = ["FORM", "FILE"], action = clap::ArgAction::Append)]
    pub emit: Vec<String>,
    /// Robot A's base frame in the emitted forms (the parent).
    #[arg(long, value_name = "FRAME", default_value = "base_a")]
    pub frame_a: String,
    /// Robot B's base frame in the emitted forms (the child).
    #[arg(long, value_name = "FRAME", default_value = "base_b")]
    pub frame_b: String,
}

/// Writes the `--emit` forms of a calibration.
fn emit(args: &CalibrateArgs, cal: &crate::calib::Calibration) -> anyhow::Result<()> {
    use crate::report::ros;
    let frames = ros::Frames { parent: args.frame_a.clone(), child: args.frame_b.clone() };
    for pair in args.emit.chunks(2) {
        let [form, file] = pair else { anyhow::bail!("--emit takes FORM FILE") };
        let x = &cal.base_a_from_base_b;
        let text = match form.as_str() {
            "ros2-launch" => ros::ros2_launch(x, &frames),
            "urdf-joint" => ros::urdf_joint(x, &frames),
            "yaml" => {
                ros::yaml(x, &frames, cal.uncertainty.translation_mm_1sigma(), cal.uncertainty.rotation_deg_1sigma())
            }
            other => anyhow::bail!("--emit {other}: the forms are ros2-launch, urdf-joint and yaml"),
        };
        let path = PathBuf::from(file);
        crate::output::write_atomic(&path, text)?;
        outln!("wrote {} ({form}: the pose of {} in {})", path.display(), frames.child, frames.parent);
    }
    Ok(())
}

fn parse_params(s: &str) -> Result<ParamSet, crate::calib::UnknownParamSet> {
    s.parse()
}

/// Three comma-separated numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vec3Arg(pub [f64; 3]);

fn parse_vec3(s: &str) -> Result<Vec3Arg, String> {
    let v: Vec<f64> =
        s.split(',').map(|x| x.trim().parse::<f64>().map_err(|e| format!("`{x}`: {e}"))).collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3Arg([*x, *y, *z])),
        _ => Err(format!("expected three finite numbers X,Y,Z, got `{s}`")),
    }
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

impl CalibrateArgs {
    /// The kinematic prior these flags state (either sigma may be left out: 0).
    pub fn prior(&self) -> anyhow::Result<Option<KinematicPrior>> {
        if self.offset_sigma_deg.is_none()
            && self.link_sigma_mm.is_none()
            && self.compliance_sigma_urad_per_nm.is_none()
        {
            return Ok(None);
        }
        for (flag, v) in [
            ("--offset-sigma-deg", self.offset_sigma_deg),
            ("--link-sigma-mm", self.link_sigma_mm),
            ("--compliance-sigma-urad-per-nm", self.compliance_sigma_urad_per_nm),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v >= 0.0)
            {
                anyhow::bail!("{flag} must be a finite number >= 0, got {v}");
            }
        }
        Ok(Some(KinematicPrior {
            zero_offset_sigma_rad: self.offset_sigma_deg.unwrap_or(0.0).to_radians(),
            link_length_sigma_m: self.link_sigma_mm.unwrap_or(0.0) * 1e-3,
            compliance_sigma_rad_per_nm: self.compliance_sigma_urad_per_nm.map(|k| k * 1e-6),
        }))
    }

    /// The calibration options these flags ask for.
    pub fn options(&self) -> anyhow::Result<CalibOptions> {
        let sigma_point_m = match self.sigma_mm {
            Some(s) if !(s.is_finite() && s > 0.0) => {
                anyhow::bail!("--sigma-mm must be a positive number of millimetres, got {s}")
            }
            Some(s) => Some(s * 1e-3),
            None => None,
        };
        let loss = match self.loss {
            LossArg::Huber => Loss::Huber(HUBER_DEFAULT),
            LossArg::Cauchy => Loss::Cauchy(CAUCHY_DEFAULT),
            LossArg::Squared => Loss::Squared,
        };
        if !(self.max_rms_mm.is_finite() && self.max_rms_mm > 0.0) {
            anyhow::bail!("--max-rms-mm must be a positive number of millimetres, got {}", self.max_rms_mm);
        }
        Ok(CalibOptions {
            method: self.method,
            sigma_point_m,
            refine: RefineOptions { loss, ..Default::default() },
            max_rms_residual_m: self.max_rms_mm * 1e-3,
        })
    }
}

/// Loads robot A and B from their flags (or from the scene's robots).
pub(crate) fn load_pair(args: &CalibrateArgs) -> anyhow::Result<(RobotModel, RobotModel)> {
    let (a, b) = load_both(args)?;
    for n in a.notes.iter().chain(&b.notes) {
        eprintln!("note: {n}");
    }
    Ok((a, b))
}

fn load_both(args: &CalibrateArgs) -> anyhow::Result<(RobotModel, RobotModel)> {
    // a scene's robots with its links and mount; the flags name links over them
    if let Some(path) = &args.scene {
        let scene = super::load_scene(path, &[])?;
        let load =
            |r: &crate::scene::RobotSpec, base: &Option<String>, tip: &Option<String>, flange: &Option<String>| {
                let spec = ChainSpec {
                    base: base.clone().or_else(|| r.chain.base.clone()),
                    tip: tip.clone().or_else(|| r.chain.tip.clone()),
                    flange: flange.clone().or_else(|| r.chain.flange.clone()),
                    tool_mount: r.chain.tool_mount,
                };
                RobotModel::load(&r.arm, Some(&r.tool), &spec)
            };
        return Ok((
            load(&scene.a, &args.base_a, &args.tip_a, &args.flange_a).context("robot A")?,
            load(&scene.b, &args.base_b, &args.tip_b, &args.flange_b).context("robot B")?,
        ));
    }
    let load = |arm: &Option<PathBuf>,
                tool: &Option<PathBuf>,
                base: &Option<String>,
                tip: &Option<String>,
                flange: &Option<String>,
                k: usize| {
        let who = ["a", "b"][k];
        let arm = arm.clone().with_context(|| format!("--readings needs --robot-{who} (or --scene)"))?;
        let spec = ChainSpec { base: base.clone(), tip: tip.clone(), flange: flange.clone(), tool_mount: None };
        RobotModel::load(&arm, tool.as_deref(), &spec).with_context(|| format!("robot {}", who.to_uppercase()))
    };
    Ok((
        load(&args.robot_a, &args.tool_a, &args.base_a, &args.tip_a, &args.flange_a, 0)?,
        load(&args.robot_b, &args.tool_b, &args.base_b, &args.tip_b, &args.flange_b, 1)?,
    ))
}

/// Converts readings of `model`'s joints from `units` to radians and metres.
pub(crate) fn to_si(q: &mut [f64], model: &RobotModel, units: UnitsArg) {
    if units == UnitsArg::Deg {
        for (v, j) in q.iter_mut().zip(model.chain.joints()) {
            *v = if j.kind == JointKind::Prismatic { *v * 1e-3 } else { v.to_radians() };
        }
    }
}

/// Reads the readings file for both robots, in radians and metres.
fn load_readings(
    path: &std::path::Path,
    a: &RobotModel,
    b: &RobotModel,
    units: UnitsArg,
) -> anyhow::Result<JointReadings> {
    let names = |m: &RobotModel| m.chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let mut readings = read_readings(path, &names(a), &names(b))?;
    for c in &mut readings.clasps {
        to_si(&mut c.q_a, a, units);
        to_si(&mut c.q_b, b, units);
    }
    Ok(readings)
}

/// Clasp pairs from the flags: the point file, or the readings through both robots' FK.
pub(crate) fn input_pairs(args: &CalibrateArgs) -> anyhow::Result<Vec<ClaspPair>> {
    if let Some(points) = &args.points {
        return Ok(crate::data::read_points(points)?);
    }
    let readings_path = args.readings.as_ref().context("give --points or --readings")?;
    let (a, b) = load_pair(args)?;
    let readings = load_readings(readings_path, &a, &b, args.units)?;
    Ok(pairs_from_readings(&a, &b, &readings)?)
}

/// Why a fit left implausible residuals: the readings tried as the usual mistakes make them
/// (the other unit, each robot's joints in reverse order), each fitted by SVD.
fn diagnosis(args: &CalibrateArgs, options: &CalibOptions) -> String {
    let fallback = if args.points.is_some() {
        "diagnosis: check that the points are in metres, each in its own robot's base frame, and that \
         each row's two points are of one clasp"
            .to_string()
    } else {
        "diagnosis: neither the other unit nor a reversed joint order explains it: check each robot's URDF, \
         tool, base and tip links against its controller (`handclasp fk` at one clasp's joints against the \
         pendant), and that each row's readings are of one clasp"
            .to_string()
    };
    let (Some(path), Ok((a, b))) = (&args.readings, load_pair(args)) else { return fallback };
    let Ok(raw) = load_readings(path, &a, &b, UnitsArg::Rad) else { return fallback };
    let fit = |r: &JointReadings| -> Option<f64> {
        let pairs = pairs_from_readings(&a, &b, r).ok()?;
        let o = CalibOptions { method: Method::Svd, ..*options };
        calibrate(&pairs, &o).ok().map(|c| c.rms_residual_m() * 1e3)
    };
    let (other, flag) = match args.units {
        UnitsArg::Rad => (UnitsArg::Deg, "--units deg"),
        UnitsArg::Deg => (UnitsArg::Rad, "--units rad"),
    };
    let mut as_other = raw.clone();
    for c in &mut as_other.clasps {
        to_si(&mut c.q_a, &a, other);
        to_si(&mut c.q_b, &b, other);
    }
    if let Some(rms) = fit(&as_other) {
        return format!(
            "diagnosis: the readings are in {}: read so, they fit with an rms residual of {rms:.3} mm; give {flag}",
            if other == UnitsArg::Deg { "degrees" } else { "radians" }
        );
    }
    let mut given = raw;
    for c in &mut given.clasps {
        to_si(&mut c.q_a, &a, args.units);
        to_si(&mut c.q_b, &b, args.units);
    }
    for (who, model) in [("A", &a), ("B", &b)] {
        let mut reversed = given.clone();
        for c in &mut reversed.clasps {
            if who == "A" { c.q_a.reverse() } else { c.q_b.reverse() }
        }
        if let Some(rms) = fit(&reversed) {
            return format!(
                "diagnosis: robot {who}'s joint columns look reversed: with its joints in the opposite order ({}) \
                 the readings fit with an rms residual of {rms:.3} mm; check the CSV's column names",
                model.chain.joints().iter().rev().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
            );
        }
    }
    fallback
}

/// The error of a refused calibration, with a diagnosis where the residuals are implausible.
fn refused(e: CalibError, source: &str, args: &CalibrateArgs, options: &CalibOptions) -> anyhow::Error {
    if matches!(e, CalibError::Implausible { .. }) {
        let d = diagnosis(args, options);
        return anyhow::anyhow!("{source}: calibration refused: {e}\n{d}");
    }
    anyhow::Error::new(e).context(format!("{source}: calibration refused"))
}

/// Writes `model`'s arm URDF with `corrections` in its joint origins.
fn write_corrected(path: &std::path::Path, model: &RobotModel, corrections: &JointCorrections) -> anyhow::Result<()> {
    let arm = crate::kinematics::read_urdf(&model.arm_path)?;
    let robot = corrected_urdf(&arm, &model.chain, corrections);
    let text = urdf_rs::write_to_string(&robot).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    crate::output::write_atomic(path, text)?;
    outln!("wrote {} (the arm of {} with the identified joint origins)", path.display(), model.arm_path.display());
    Ok(())
}

/// `calibrate --readings` with the refined method: identification (base only unless --identify).
fn run_identification(args: &CalibrateArgs, readings_path: &std::path::Path) -> anyhow::Result<ExitCode> {
    let (a, b) = load_pair(args)?;
    let readings = load_readings(readings_path, &a, &b, args.units)?;
    let mut clasps: Vec<JointClasp> = readings
        .clasps
        .iter()
        .map(|c| JointClasp { id: c.id.clone(), q_a: c.q_a.clone(), q_b: c.q_b.clone(), torques: None })
        .collect();
    let params = args.identify.unwrap_or_default();
    if let Some(k) = args.joint_stiffness_nm_per_rad
        && !(k.is_finite() && k > 0.0)
    {
        anyhow::bail!("--joint-stiffness-nm-per-rad must be a positive number, got {k}");
    }
    if params.compliance || args.joint_stiffness_nm_per_rad.is_some() || args.compliance_sigma_urad_per_nm.is_some() {
        // the holding torques from the URDF masses, robot B's gravity through a first estimate
        let pairs = pairs_from_readings(&a, &b, &readings)?;
        // a start only: the identification below applies the plausibility bound
        let start = CalibOptions { max_rms_residual_m: f64::INFINITY, ..CalibOptions::with_method(Method::Svd) };
        let first =
            calibrate(&pairs, &start).with_context(|| format!("{}: calibration refused", readings_path.display()))?;
        let q: Vec<(&[f64], &[f64])> = clasps.iter().map(|c| (c.q_a.as_slice(), c.q_b.as_slice())).collect();
        let g = nalgebra::Vector3::from(args.gravity_a.0);
        let tau = clasp_holding_torques(
            &GravityModel::new(&a),
            &GravityModel::new(&b),
            &q,
            &g,
            &first.base_a_from_base_b.rotation,
        );
        for (c, t) in clasps.iter_mut().zip(tau) {
            c.torques = Some(t);
        }
    }
    let base = args.options()?;
    let options = IdentifyOptions {
        params,
        sigma_point_m: base.sigma_point_m,
        prior: args.prior()?,
        known_compliance_rad_per_nm: args.joint_stiffness_nm_per_rad.map(|k| 1.0 / k),
        refine: base.refine,
        max_rms_residual_m: base.max_rms_residual_m,
    };
    let id = identify(&clasps, &a.chain, &b.chain, &options)
        .map_err(|e| refused(e, &readings_path.display().to_string(), args, &base))?;
    out!("{}", text_report(&id.calibration));
    out!("{}", identification_text(&id, &a.chain, &b.chain));
    if let Some(path) = &args.write_urdf_a {
        write_corrected(path, &a, &id.corrections_a)?;
    }
    if let Some(path) = &args.write_urdf_b {
        write_corrected(path, &b, &id.corrections_b)?;
    }
    emit(args, &id.calibration)?;
    if let Some(path) = &args.json {
        let mut doc = serde_json::to_value(calibration_json(&id.calibration))?;
        if let serde_json::Value::Object(o) = &mut doc {
            o.insert("identified".into(), serde_json::to_value(identified_json(&id, &a.chain, &b.chain))?);
        }
        crate::report::write_json(path, &doc)?;
        outln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn run(args: &CalibrateArgs) -> anyhow::Result<ExitCode> {
    let kinematic = args.identify.is_some()
        || args.joint_stiffness_nm_per_rad.is_some()
        || args.offset_sigma_deg.is_some()
        || args.link_sigma_mm.is_some()
        || args.compliance_sigma_urad_per_nm.is_some();
    if let Some(readings) = &args.readings
        && args.method == Method::Refined
    {
        return run_identification(args, readings);
    }
    if kinematic {
        anyhow::bail!(
            "--identify, --offset-sigma-deg and --link-sigma-mm need joint readings (--readings) and the refined method"
        );
    }
    let options = args.options()?;
    let pairs = input_pairs(args)?;
    let source = args.points.as_ref().or(args.readings.as_ref()).map(|p| p.display().to_string()).unwrap_or_default();
    let cal = calibrate(&pairs, &options).map_err(|e| refused(e, &source, args, &options))?;
    out!("{}", text_report(&cal));
    emit(args, &cal)?;
    if let Some(path) = &args.json {
        crate::report::write_json(path, &calibration_json(&cal))?;
        outln!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
