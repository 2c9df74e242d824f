//! Loading a robot: an arm URDF, optionally a tool URDF attached at the arm's flange, and the
//! chain from the base to the TCP.
//!
//! The tool is its own URDF file: its root link is fixed to the arm's flange link (`tool0`
//! when the arm has one) by a joint named `<flange>-<tool root>`, so the same combined
//! `urdf_rs::Robot` serves the kinematics and the simulator. The default tip is the tool's
//! TCP: its one leaf reached from its root through fixed joints only (a gripper's fingers
//! hang on prismatic joints, so they are not candidates). Without a tool it is the arm's one
//! leaf reached through at least one movable joint. Meshes are never loaded: a URDF whose
//! geometry names absent mesh files works for kinematics.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use urdf_rs::{JointType, Robot};

use super::chain::tree_parents;
use super::{Chain, KinematicsError};

/// A loaded robot: the combined description and the chain to its TCP.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Arm file.
    pub arm_path: PathBuf,
    /// Tool file, if any.
    pub tool_path: Option<PathBuf>,
    /// The arm with the tool attached.
    pub robot: Robot,
    /// The flange link the tool hangs on (if a tool is attached).
    pub flange: Option<String>,
    /// Chain from the base link to the tip (TCP).
    pub chain: Chain,
    /// Mass of the tool's links (kg), 0 without a tool.
    pub tool_mass_kg: f64,
    /// What was left out of the description as published, and why (a stray link that
    /// touches no chain, as an unexpanded xacro macro leaves).
    pub notes: Vec<String>,
}

/// Which frames to use.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainSpec {
    /// Base link (default: the arm's root).
    pub base: Option<String>,
    /// Tip link (default: the tool's TCP, else the arm's movable leaf).
    pub tip: Option<String>,
    /// The arm's link the tool is mounted on (default: `tool0` where the arm has one, else its
    /// one moving leaf).
    pub flange: Option<String>,
    /// The tool's root in the flange frame (default: identity).
    pub tool_mount: Option<nalgebra::Isometry3<f64>>,
}

const JOINT_TYPES: [&str; 7] = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"];

/// Scans raw URDF text for `<joint ... type="...">` with a type that is no URDF joint type,
/// so the error can name the joint and the line (the XML parser's message would not).
fn scan_joint_types(text: &str, path: &Path) -> Result<(), KinematicsError> {
    let mut offset = 0;
    while let Some(found) = text[offset..].find("<joint") {
        let start = offset + found;
        let end = text[start..].find('>').map_or(text.len(), |e| start + e);
        let tag = &text[start..end];
        offset = end.max(start + 6);
        // `<joint_properties>` and such are other elements.
        if !tag[6..].starts_with(char::is_whitespace) {
            continue;
        }
        let attr = |key: &str| -> Option<String> {
            let pat = format!("{key}=");
            let mut from = 0;
            while let Some(i) = tag[from..].find(&pat) {
                let at = from + i;
                let before_ok = at == 0 || tag[..at].ends_with(char::is_whitespace);
                let rest = &tag[at + pat.len()..];
                if before_ok && let Some(q) = rest.chars().next().filter(|c| *c == '"' || *c == '\'') {
                    return rest[1..].find(q).map(|e| rest[1..1 + e].to_string());
                }
                from = at + pat.len();
            }
            None
        };
        if let Some(kind) = attr("type")
            && !JOINT_TYPES.contains(&kind.as_str())
        {
            return Err(KinematicsError::UnknownJointType {
                path: path.to_path_buf(),
                line: text[..start].matches('\n').count() + 1,
                joint: attr("name").unwrap_or_else(|| "?".into()),
                kind,
            });
        }
    }
    Ok(())
}

/// Parses a URDF file (meshes are not opened).
pub fn read_urdf(path: &Path) -> Result<Robot, KinematicsError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| KinematicsError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    parse_urdf(&text, path)
}

/// Whether URDF text is an unexpanded xacro file: a `<xacro:...>` element, a `$(...)`
/// substitution, or a `${...}` one other than in a link's name, outside comments.
fn is_xacro(text: &str) -> bool {
    let mut rest = text;
    let mut outside = String::with_capacity(text.len());
    while let Some(start) = rest.find("<!--") {
        outside.push_str(&rest[..start]);
        rest = rest[start..].find("-->").map_or("", |end| &rest[start + end + 3..]);
    }
    outside.push_str(rest);
    if outside.contains("<xacro:") || outside.contains("$(") {
        return true;
    }
    // `${...}` anywhere but in a `<link name="...">` (a leftover a macro left unexpanded, which
    // the loader drops where it touches nothing)
    outside.match_indices("${").any(|(at, _)| {
        // the tag up to the `${`: inside a link's name when the last `name="` is still open
        let tag = outside[..at].rfind('<').map_or("", |start| &outside[start..at]);
        let in_link_name =
            tag.starts_with("<link") && tag.rsplit_once("name=\"").is_some_and(|(_, value)| !value.contains('"'));
        !in_link_name
    })
}

/// Parses URDF text; `path` labels messages.
pub fn parse_urdf(text: &str, path: &Path) -> Result<Robot, KinematicsError> {
    // a xacro file, whatever its name: its elements, `${...}` and `$(...)` outside comments
    // are not URDF (an expanded file keeps the namespace declaration, which is harmless)
    if is_xacro(text) {
        return Err(KinematicsError::Parse {
            path: path.to_path_buf(),
            message: format!(
                "this is a xacro file, not URDF: expand it first (`xacro {0} > robot.urdf`, or in ROS 2 \
                 `ros2 run xacro xacro {0} -o robot.urdf`, with the arguments your launch file gives)",
                path.display()
            ),
        });
    }
    scan_joint_types(text, path)?;
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| KinematicsError::Parse { path: path.to_path_buf(), message: e.to_string() })?;
    if robot.links.is_empty() {
        return Err(KinematicsError::Parse { path: path.to_path_buf(), message: "no <link> elements".into() });
    }
    tree_parents(&robot)?;
    Ok(robot)
}

/// The root links (no parent joint).
fn roots(robot: &Robot) -> Vec<String> {
    let children: HashSet<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    robot.links.iter().filter(|l| !children.contains(l.name.as_str())).map(|l| l.name.clone()).collect()
}

/// The leaves below link `from` (through fixed joints only when `fixed_only`), each with whether
/// a movable joint was crossed on the way.
fn leaves(robot: &Robot, from: &str, fixed_only: bool) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let mut stack = vec![(from.to_string(), false)];
    while let Some((link, moved)) = stack.pop() {
        let below: Vec<_> = robot.joints.iter().filter(|j| j.parent.link == link).collect();
        if below.is_empty() {
            out.push((link.clone(), moved));
        }
        for j in below {
            let movable = j.joint_type != JointType::Fixed;
            if fixed_only && movable {
                continue;
            }
            stack.push((j.child.link.clone(), moved || movable));
        }
    }
    out.sort();
    out
}

fn single_root(robot: &Robot, path: &Path) -> Result<String, KinematicsError> {
    let r = roots(robot);
    match r.as_slice() {
        [one] => Ok(one.clone()),
        _ => Err(KinematicsError::Parse {
            path: path.to_path_buf(),
            message: format!("expected one root link, found {}: {}", r.len(), r.join(", ")),
        }),
    }
}

/// A description as published may carry strays beside the arm: a link under no joint that
/// no joint names either (an orphan an unexpanded xacro macro leaves, `${prefix}link_eef`).
/// Where the arm has several roots and all but one are such lone links, they are dropped and
/// named in the returned notes; anything else is left for [`single_root`] to refuse.
fn without_strays(mut arm: Robot, path: &Path) -> (Robot, Vec<String>) {
    let r = roots(&arm);
    if r.len() < 2 {
        return (arm, Vec::new());
    }
    let lone = |l: &str| !arm.joints.iter().any(|j| j.parent.link == l || j.child.link == l);
    let strays: Vec<String> = r.iter().filter(|l| lone(l)).cloned().collect();
    if strays.len() != r.len() - 1 {
        return (arm, Vec::new());
    }
    arm.links.retain(|l| !strays.contains(&l.name));
    let notes = strays
        .iter()
        .map(|l| {
            format!("{}: link `{l}` is joined to nothing (a leftover of the description): left out", path.display())
        })
        .collect();
    (arm, notes)
}

/// Attaches `tool` to `arm` at `flange` (default `tool0`, else the arm's movable leaf), its
/// root at `mount` in the flange frame (default: on the flange).
pub fn attach_tool(
    arm: &Robot,
    arm_path: &Path,
    tool: &Robot,
    tool_path: &Path,
    flange: Option<&str>,
    mount: Option<&nalgebra::Isometry3<f64>>,
) -> Result<(Robot, String, String), KinematicsError> {
    let tool_root = single_root(tool, tool_path)?;
    let mount_pose = mount;
    let flange = match flange {
        Some(f) => f.to_string(),
        None if arm.links.iter().any(|l| l.name == "tool0") => "tool0".to_string(),
        None => {
            let root = single_root(arm, arm_path)?;
            let moving: Vec<String> =
                leaves(arm, &root, false).into_iter().filter(|(_, m)| *m).map(|(l, _)| l).collect();
            match moving.as_slice() {
                [one] => one.clone(),
                _ => {
                    return Err(KinematicsError::AmbiguousFlange {
                        robot: arm.name.clone(),
                        arm: arm_path.into(),
                        candidates: moving.join(", "),
                    });
                }
            }
        }
    };
    if !arm.links.iter().any(|l| l.name == flange) {
        return Err(KinematicsError::UnknownLink {
            robot: arm.name.clone(),
            link: flange,
            known: arm.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", "),
        });
    }
    let mut robot = arm.clone();
    for l in &tool.links {
        if arm.links.iter().any(|a| a.name == l.name) {
            return Err(KinematicsError::NameClash {
                tool: tool_path.into(),
                arm: arm_path.into(),
                what: "link",
                name: l.name.clone(),
            });
        }
        robot.links.push(l.clone());
    }
    let mount = format!("{flange}-{tool_root}");
    for j in &tool.joints {
        if arm.joints.iter().any(|a| a.name == j.name) || j.name == mount {
            return Err(KinematicsError::NameClash {
                tool: tool_path.into(),
                arm: arm_path.into(),
                what: "joint",
                name: j.name.clone(),
            });
        }
        robot.joints.push(j.clone());
    }
    let origin = match mount_pose {
        None => urdf_rs::Pose::default(),
        Some(x) => {
            let t = x.translation.vector;
            let (r, p, y) = x.rotation.euler_angles();
            urdf_rs::Pose { xyz: urdf_rs::Vec3([t.x, t.y, t.z]), rpy: urdf_rs::Vec3([r, p, y]) }
        }
    };
    robot.joints.push(urdf_rs::Joint {
        name: mount,
        joint_type: JointType::Fixed,
        origin,
        parent: urdf_rs::LinkName { link: flange.clone() },
        child: urdf_rs::LinkName { link: tool_root.clone() },
        axis: urdf_rs::Axis::default(),
        limit: urdf_rs::JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    });
    robot.name = format!("{}+{}", arm.name, tool.name);
    Ok((robot, flange, tool_root))
}

impl RobotModel {
    /// Loads an arm, optionally with a tool, and builds the chain.
    pub fn load(arm_path: &Path, tool_path: Option<&Path>, spec: &ChainSpec) -> Result<RobotModel, KinematicsError> {
        let arm = read_urdf(arm_path)?;
        let tool = tool_path.map(read_urdf).transpose()?;
        Self::from_parts(arm, arm_path, tool.map(|t| (t, tool_path.unwrap_or(Path::new("")))), spec)
    }

    /// Builds from parsed descriptions (paths only label messages).
    pub fn from_parts(
        arm: Robot,
        arm_path: &Path,
        tool: Option<(Robot, &Path)>,
        spec: &ChainSpec,
    ) -> Result<RobotModel, KinematicsError> {
        let (arm, mut notes) = without_strays(arm, arm_path);
        let arm_root = single_root(&arm, arm_path)?;
        let (robot, flange, tool_root, tool_mass_kg) = match &tool {
            Some((t, p)) => {
                let (robot, flange, tool_root) =
                    attach_tool(&arm, arm_path, t, p, spec.flange.as_deref(), spec.tool_mount.as_ref())?;
                if spec.flange.is_none() && flange != "tool0" {
                    notes.push(format!(
                        "{}: the tool is mounted on `{flange}`, the arm's one moving leaf (it has no `tool0`; \
                         name another with `flange_link` or --flange)",
                        arm_path.display()
                    ));
                }
                let mass = t.links.iter().map(|l| l.inertial.mass.value).sum();
                (robot, Some(flange), Some(tool_root), mass)
            }
            None => (arm.clone(), None, None, 0.0),
        };
        let base = spec.base.clone().unwrap_or_else(|| arm_root.clone());
        let tip = match &spec.tip {
            Some(t) => t.clone(),
            None => {
                let (from, fixed_only) = match &tool_root {
                    Some(r) => (r.as_str(), true),
                    None => (arm_root.as_str(), false),
                };
                let cands: Vec<String> = leaves(&robot, from, fixed_only)
                    .into_iter()
                    .filter(|(_, moved)| fixed_only || *moved)
                    .map(|(l, _)| l)
                    .collect();
                match cands.as_slice() {
                    [one] => one.clone(),
                    _ => {
                        return Err(KinematicsError::AmbiguousTip {
                            robot: robot.name.clone(),
                            why: format!("{} candidate TCP links", cands.len()),
                            candidates: cands.join(", "),
                        });
                    }
                }
            }
        };
        let chain = Chain::new(&robot, &base, &tip)?;
        Ok(RobotModel {
            arm_path: arm_path.to_path_buf(),
            tool_path: tool.map(|(_, p)| p.to_path_buf()),
            robot,
            flange,
            chain,
            tool_mass_kg,
            notes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_joint_type_names_joint_and_line() {
        let text = "<robot name=\"r\">\n<link name=\"a\"/>\n<link name=\"b\"/>\n<joint name=\"j1\" type=\"screw\">\n<parent link=\"a\"/><child link=\"b\"/></joint>\n</robot>\n";
        let e = parse_urdf(text, Path::new("x.urdf")).unwrap_err().to_string();
        assert_eq!(
            e,
            "x.urdf:4: joint `j1` has unknown type `screw` (expected revolute, continuous, prismatic, fixed, floating or planar)"
        );
    }
}
