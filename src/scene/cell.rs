//! A cell of two or more robots, as `calibrate --cell` reads it: `[robots.<name>]` tables with
//! any names, in file order, and the clasp graph `[[clasps.pairs]]` (gripper robot, probe
//! robot, and for synthetic clasps a count and a box in the probe robot's base). A scene file
//! serves: other tables are ignored here, and so are the robots' truth keys unless the
//! synthetic clasps use them.
//!
//! A robot whose tool carries a probe and a gripper (a dual tool) names both TCP links,
//! `probe_tip` and `gripper_tip`: it can grip one robot and offer its probe to another.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Vector3};
use serde::Deserialize;

use super::file::PoseFile;
use super::{SceneError, locate, pose};

mod pair;
use crate::kinematics::{ChainSpec, RobotModel};
pub use pair::pair_scene;

/// One robot of a cell file (a superset of a scene's robot table).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CellRobotFile {
    arm: String,
    tool: String,
    #[serde(default)]
    base_link: Option<String>,
    #[serde(default)]
    flange_link: Option<String>,
    #[serde(default)]
    tool_mount: Option<PoseFile>,
    /// The probe's TCP link (needed when the tool has two leaves).
    #[serde(default)]
    probe_tip: Option<String>,
    /// The gripper's TCP link (needed when the tool has two leaves).
    #[serde(default)]
    gripper_tip: Option<String>,
    // Truth keys: the synthetic clasps use them, a calibration never does.
    #[serde(default)]
    world_from_base: Option<PoseFile>,
    #[serde(default)]
    home_rad: Option<Vec<f64>>,
    #[serde(default)]
    zero_offsets_deg: Option<Vec<f64>>,
    #[serde(default)]
    link_length_errors_mm: Option<Vec<f64>>,
    /// The testbed's (each pair's scene takes it from the file's text and checks it there).
    #[serde(default, rename = "collision")]
    _collision: Option<crate::geometry::Collision>,
    /// The true probe TCP minus the nominal one, in the probe TCP's frame (mm): a wrongly
    /// taught TCP.
    #[serde(default)]
    probe_tcp_error_mm: Option<[f64; 3]>,
}

/// The robot tables in file order.
#[derive(Debug, Clone)]
struct OrderedRobots(Vec<(String, CellRobotFile)>);

impl<'de> Deserialize<'de> for OrderedRobots {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = OrderedRobots;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table of robots, `[robots.<name>]`")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<OrderedRobots, A::Error> {
                let mut out = vec![];
                while let Some((k, v)) = m.next_entry::<String, CellRobotFile>()? {
                    out.push((k, v));
                }
                Ok(OrderedRobots(out))
            }
        }
        d.deserialize_map(V)
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PairFile {
    gripper: String,
    probe: String,
    #[serde(default)]
    count: Option<usize>,
    #[serde(default)]
    box_min_m: Option<[f64; 3]>,
    #[serde(default)]
    box_max_m: Option<[f64; 3]>,
    /// The testbed's plan for this pair (as `clasps.plan`), over the cell's.
    #[serde(default)]
    plan: Option<toml::Value>,
    /// Candidates of a designed plan for this pair (as `clasps.plan_candidates`), over the cell's.
    #[serde(default)]
    plan_candidates: Option<toml::Value>,
}

#[derive(Debug, Clone, Deserialize)]
struct CellClaspsFile {
    pairs: Vec<PairFile>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CellTable {
    #[serde(default)]
    reference: Option<String>,
}

/// The kinematic prior of a scene's `[calibration]` table (its other keys are the testbed's).
#[derive(Debug, Clone, Deserialize)]
struct CellPriorFile {
    /// The kinematic parameters identified across the pairs (`joint-offsets`, `link-lengths`).
    #[serde(default)]
    identify: Option<Vec<String>>,
    #[serde(default)]
    joint_offset_sigma_deg: Option<f64>,
    #[serde(default)]
    link_length_sigma_mm: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
struct CellFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    seed: Option<u64>,
    robots: OrderedRobots,
    clasps: CellClaspsFile,
    #[serde(default)]
    cell: CellTable,
    #[serde(default)]
    calibration: Option<CellPriorFile>,
}

/// A robot's truth, for synthetic clasps.
#[derive(Debug, Clone, PartialEq)]
pub struct CellRobotTruth {
    /// Its base in the world.
    pub world_from_base: Isometry3<f64>,
    /// Where IK starts (rad).
    pub home: Vec<f64>,
    /// True minus nominal joint zeros (rad).
    pub zero_offsets_rad: Vec<f64>,
    /// Joint origin lengthenings (m).
    pub link_length_errors_m: Vec<f64>,
}

/// One robot of a cell.
#[derive(Debug, Clone)]
pub struct CellRobot {
    /// Its name (the table's key).
    pub name: String,
    /// The model with the probe's TCP, when the robot holds a probe in some pair.
    pub probe: Option<RobotModel>,
    /// The model with the gripper's TCP, when it grips in some pair.
    pub gripper: Option<RobotModel>,
    /// The actuated joint names of its chain (the readings' columns `<name>.<joint>`).
    pub joints: Vec<String>,
    /// Its truth, when the file states `world_from_base` and `home_rad`.
    pub truth: Option<CellRobotTruth>,
    /// The probe's true TCP minus its nominal one, in the TCP frame (m).
    pub probe_tcp_error_m: Vector3<f64>,
}

/// One pair of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPair {
    /// The gripper robot (index into [`Cell::robots`]).
    pub gripper: usize,
    /// The probe robot.
    pub probe: usize,
    /// Synthetic clasps: how many, in which box of the probe robot's base (m).
    pub count: Option<usize>,
    /// The box's corners.
    pub clasp_box: Option<(Point3<f64>, Point3<f64>)>,
}

/// A cell: its robots, the reference, the clasp graph.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The file.
    pub path: PathBuf,
    /// Its `name` (else the file's stem): the output folder's and a campaign's.
    pub name: String,
    /// Its `seed` (0 when it states none).
    pub file_seed: u64,
    /// Its text with the overrides applied (each pair's testbed scene is made from it).
    pub text: String,
    /// The text as written (the line numbers of every error).
    pub source: String,
    /// The seed given instead of the file's (`--seed`, a campaign trial's): pair `k` runs at
    /// this seed plus `k`, as it runs at the file's seed plus `k`.
    pub seed: Option<u64>,
    /// Robots in file order.
    pub robots: Vec<CellRobot>,
    /// The reference robot (`[cell] reference`, else the first).
    pub reference: usize,
    /// The pairs.
    pub pairs: Vec<CellPair>,
    /// The parameters `[calibration] identify` names, identified across the pairs.
    pub identify: crate::calib::ParamSet,
    /// The kinematic prior `[calibration]` states: 1-sigma of every joint's zero offset (rad)
    /// and of every joint origin's length (m), when either is given.
    pub prior: Option<(f64, f64)>,
    /// What the reader noticed and accepted (a key under its former name), for the CLI to say.
    pub notes: Vec<String>,
}

impl Cell {
    /// The seed pair `k` runs at minus `k`: the override's, else the file's.
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(self.file_seed)
    }

    /// Every file the cell names, by its field (`robots.<name>.arm`, `.tool`): a campaign's
    /// inputs.
    pub fn files(&self) -> Vec<(String, PathBuf)> {
        let mut out = vec![];
        for r in &self.robots {
            if let Some(m) = r.probe.as_ref().or(r.gripper.as_ref()) {
                out.push((format!("robots.{}.arm", r.name), m.arm_path.clone()));
                if let Some(t) = &m.tool_path {
                    out.push((format!("robots.{}.tool", r.name), t.clone()));
                }
            }
        }
        out
    }

    /// The index of the robot named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.robots.iter().position(|r| r.name == name)
    }

    /// `gripper/probe`, the readings' `pair` value of pair `k`.
    pub fn pair_name(&self, k: usize) -> String {
        format!("{}/{}", self.robots[self.pairs[k].gripper].name, self.robots[self.pairs[k].probe].name)
    }
}

/// Loads a cell file; errors name file, line and field.
pub fn load_cell(path: &Path) -> Result<Cell, SceneError> {
    load_cell_with(path, &[])
}

/// Loads a cell file with overrides (dotted key, TOML value text) as `--set` gives them, and
/// `seed` among them as `--seed` does; errors name the line of the file as written.
pub fn load_cell_with(path: &Path, overrides: &[(String, String)]) -> Result<Cell, SceneError> {
    let source = std::fs::read_to_string(path).map_err(|e| SceneError {
        path: path.into(),
        line: 0,
        field: "(file)".into(),
        message: e.to_string(),
    })?;
    load_cell_from(path, source, overrides)
}

/// [`load_cell_with`] of a cell file's text already read (a campaign's, read once).
pub fn load_cell_from(path: &Path, source: String, overrides: &[(String, String)]) -> Result<Cell, SceneError> {
    let super::Merged { seed, rest, text } = super::merge_overrides(path, &source, overrides, locate_cell)?;
    let err = |field: &str, message: String| SceneError {
        path: path.into(),
        line: locate_cell(&source, field),
        field: field.into(),
        message: super::with_override_note(&rest, field, message),
    };
    let file: CellFile = toml::from_str(&text).map_err(|e| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let line = if rest.is_empty() { line } else { 1 };
        SceneError { path: path.into(), line, field: "(cell)".into(), message: e.message().trim().to_string() }
    })?;
    // the overrides' text is re-serialised with its tables' keys sorted: the robots keep the
    // order the file gives them
    let mut file = file;
    if !rest.is_empty() {
        #[derive(Deserialize)]
        struct Order {
            robots: OrderedRobots,
        }
        if let Ok(order) = toml::from_str::<Order>(&source) {
            let rank = |n: &str| order.robots.0.iter().position(|(m, _)| m == n).unwrap_or(usize::MAX);
            file.robots.0.sort_by_key(|(n, _)| rank(n));
        }
    }
    let names: Vec<String> = file.robots.0.iter().map(|(n, _)| n.clone()).collect();
    if names.len() < 2 {
        return Err(err("robots", format!("{} robot(s): a cell has at least two", names.len())));
    }
    for n in &names {
        if n.contains('/') || n.contains(',') || n.contains('.') {
            return Err(err(
                &format!("robots.{n}"),
                format!(
                    "robot name `{n}` contains `/`, `,` or `.` (the readings name pairs `gripper/probe` and joints `robot.joint`)"
                ),
            ));
        }
    }
    let index = |field: &str, name: &str| -> Result<usize, SceneError> {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| err(field, format!("no robot `{name}` in the cell (robots: {})", names.join(", "))))
    };
    let mut pairs = vec![];
    for (i, p) in file.clasps.pairs.iter().enumerate() {
        let f = |k: &str| format!("clasps.pairs[{i}].{k}");
        let (gripper, probe) = (index(&f("gripper"), &p.gripper)?, index(&f("probe"), &p.probe)?);
        if gripper == probe {
            return Err(err(&f("probe"), format!("robot `{}` cannot clasp with itself", p.probe)));
        }
        if let Some(c) = p.count {
            if c < 4 {
                return Err(err(&f("count"), format!("{c} clasps: a pair needs at least 4")));
            }
            if c > super::MAX_CLASPS {
                return Err(err(&f("count"), format!("{c} clasps: at most {}", super::MAX_CLASPS)));
            }
        }
        let clasp_box = match (p.box_min_m, p.box_max_m) {
            (Some(lo), Some(hi)) => {
                if lo.iter().chain(&hi).any(|v| !v.is_finite()) || (0..3).any(|k| lo[k] >= hi[k]) {
                    return Err(err(&f("box_max_m"), format!("{hi:?} must exceed box_min_m {lo:?} on every axis")));
                }
                Some((Point3::from(lo), Point3::from(hi)))
            }
            (None, None) => None,
            _ => return Err(err(&f("box_min_m"), "box_min_m and box_max_m go together".into())),
        };
        if p.plan.as_ref().is_some_and(|v| !v.is_str()) {
            return Err(err(&f("plan"), "a plan name, as `clasps.plan`: \"random\", \"d-optimal\", ...".into()));
        }
        if p.plan_candidates.as_ref().is_some_and(|v| !v.is_integer()) {
            return Err(err(&f("plan_candidates"), "a whole number of candidates".into()));
        }
        pairs.push(CellPair { gripper, probe, count: p.count, clasp_box });
    }
    if pairs.is_empty() {
        return Err(err("clasps.pairs", "no pairs: a cell needs at least one `[[clasps.pairs]]`".into()));
    }
    let reference = match &file.cell.reference {
        Some(r) => index("cell.reference", r)?,
        None => 0,
    };
    // Connected: every robot reached from the reference through the pairs.
    let mut reached = vec![false; names.len()];
    reached[reference] = true;
    loop {
        let before = reached.iter().filter(|r| **r).count();
        for p in &pairs {
            if reached[p.gripper] || reached[p.probe] {
                reached[p.gripper] = true;
                reached[p.probe] = true;
            }
        }
        if reached.iter().filter(|r| **r).count() == before {
            break;
        }
    }
    let unreached: Vec<&str> = (0..names.len()).filter(|&r| !reached[r]).map(|r| names[r].as_str()).collect();
    if !unreached.is_empty() {
        return Err(err(
            "clasps.pairs",
            format!(
                "the clasp graph is not connected: {} not joined to `{}` by any chain of pairs",
                unreached.join(", "),
                names[reference]
            ),
        ));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut robots = vec![];
    for (r, (name, rf)) in file.robots.0.iter().enumerate() {
        let f = |k: &str| format!("robots.{name}.{k}");
        let file_at = |k: &str, rel: &str| -> Result<PathBuf, SceneError> {
            let p = base.join(rel);
            if p.is_file() { Ok(p) } else { Err(err(&f(k), format!("file `{}` not found", p.display()))) }
        };
        let (arm, tool) = (file_at("arm", &rf.arm)?, file_at("tool", &rf.tool)?);
        let probes = pairs.iter().any(|p| p.probe == r);
        let grips = pairs.iter().any(|p| p.gripper == r);
        let load = |tip: &Option<String>, key: &str| -> Result<RobotModel, SceneError> {
            let spec = ChainSpec {
                base: rf.base_link.clone(),
                tip: tip.clone(),
                flange: rf.flange_link.clone(),
                tool_mount: rf.tool_mount.as_ref().map(pose),
            };
            RobotModel::load(&arm, Some(&tool), &spec).map_err(|e| {
                let hint = if matches!(e, crate::kinematics::KinematicsError::AmbiguousTip { .. }) {
                    format!(" (a dual tool names its TCPs: `probe_tip` and `gripper_tip` under [robots.{name}])")
                } else {
                    String::new()
                };
                err(&f(key), format!("{e}{hint}"))
            })
        };
        let probe = if probes { Some(load(&rf.probe_tip, "probe_tip")?) } else { None };
        let gripper = if grips { Some(load(&rf.gripper_tip, "gripper_tip")?) } else { None };
        let Some(any) = probe.as_ref().or(gripper.as_ref()) else {
            return Err(err(&f("arm"), format!("robot `{name}` takes part in no pair")));
        };
        let joints: Vec<String> = any.chain.joints().iter().map(|j| j.name.clone()).collect();
        let n = joints.len();
        let truth = match (&rf.world_from_base, &rf.home_rad) {
            (Some(w), Some(h)) => {
                if h.len() != n {
                    return Err(err(&f("home_rad"), format!("{} values, but the chain has {n} joints", h.len())));
                }
                let per_joint = |k: &str, v: &Option<Vec<f64>>, scale: f64| -> Result<Vec<f64>, SceneError> {
                    match v {
                        None => Ok(vec![0.0; n]),
                        Some(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => {
                            Ok(v.iter().map(|x| x * scale).collect())
                        }
                        Some(v) => {
                            Err(err(&f(k), format!("{} values: the chain has {n} joints (finite values)", v.len())))
                        }
                    }
                };
                Some(CellRobotTruth {
                    world_from_base: pose(w),
                    home: h.clone(),
                    zero_offsets_rad: per_joint("zero_offsets_deg", &rf.zero_offsets_deg, 1f64.to_radians())?,
                    link_length_errors_m: per_joint("link_length_errors_mm", &rf.link_length_errors_mm, 1e-3)?,
                })
            }
            _ => None,
        };
        let e = rf.probe_tcp_error_mm.unwrap_or([0.0; 3]);
        if e.iter().any(|v| !v.is_finite()) {
            return Err(err(&f("probe_tcp_error_mm"), format!("{e:?} is not finite")));
        }
        robots.push(CellRobot {
            name: name.clone(),
            probe,
            gripper,
            joints,
            truth,
            probe_tcp_error_m: Vector3::from(e) * 1e-3,
        });
    }
    let prior = match &file.calibration {
        Some(CellPriorFile { joint_offset_sigma_deg: None, link_length_sigma_mm: None, .. }) | None => None,
        Some(c) => {
            let check = |k: &str, v: Option<f64>| -> Result<f64, SceneError> {
                match v {
                    None => Ok(0.0),
                    Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
                    Some(v) => Err(err(&format!("calibration.{k}"), format!("must be a finite number >= 0, got {v}"))),
                }
            };
            Some((
                check("joint_offset_sigma_deg", c.joint_offset_sigma_deg)?.to_radians(),
                check("link_length_sigma_mm", c.link_length_sigma_mm)? * 1e-3,
            ))
        }
    };
    let identify: crate::calib::ParamSet = match file.calibration.as_ref().and_then(|c| c.identify.as_ref()) {
        None => Default::default(),
        Some(words) => {
            crate::calib::ParamSet::from_words(words).map_err(|e| err("calibration.identify", e.to_string()))?
        }
    };
    if identify.compliance {
        return Err(err(
            "calibration.identify",
            "joint-compliance is not identified across a cell's pairs (joint-offsets and link-lengths are)".into(),
        ));
    }
    let name = file
        .name
        .clone()
        .unwrap_or_else(|| path.file_stem().map_or("cell".into(), |s| s.to_string_lossy().into_owned()));
    let notes = super::locate::former_names_used(&source);
    Ok(Cell {
        notes,
        path: path.into(),
        name,
        file_seed: file.seed.unwrap_or(0),
        text,
        source,
        seed,
        robots,
        reference,
        pairs,
        identify,
        prior,
    })
}

/// The line of a cell field: `clasps.pairs[i].key` in the i-th `[[clasps.pairs]]` table (its
/// header when the key is absent), `clasps.pairs` at the first; others as [`locate`].
pub fn locate_cell(text: &str, field: &str) -> usize {
    let Some(rest) = field.strip_prefix("clasps.pairs") else { return locate(text, field) };
    let (index, key) = match rest.strip_prefix('[').and_then(|r| r.split_once(']')) {
        Some((i, k)) => (i.parse::<usize>().unwrap_or(0), k.trim_start_matches('.')),
        None => (0, ""),
    };
    let mut seen = 0;
    let mut header = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            if header.is_some() {
                break;
            }
            if t.trim_matches(|c| c == '[' || c == ']').trim() == "clasps.pairs" {
                if seen == index {
                    header = Some(i + 1);
                    if key.is_empty() {
                        break;
                    }
                }
                seen += 1;
            }
            continue;
        }
        if header.is_some()
            && !key.is_empty()
            && (t.starts_with(&format!("{key} =")) || t.starts_with(&format!("{key}=")))
        {
            return i + 1;
        }
    }
    header.unwrap_or(1)
}

/// Whether a scene file's text describes a cell (it has `[[clasps.pairs]]`).
pub fn is_cell(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .ok()
        .and_then(|t| t.get("clasps").and_then(|c| c.get("pairs")).map(|p| p.is_array()))
        .unwrap_or(false)
}
