//! A serial chain from a URDF tree, its forward kinematics and geometric Jacobian (f64).
//!
//! URDF conventions, followed exactly: a joint's `<origin xyz rpy>` places the child frame
//! in the parent frame at zero joint value, with `R = Rz(yaw) Ry(pitch) Rx(roll)`; the joint
//! then moves the child about (revolute, continuous) or along (prismatic) its `<axis>`
//! (normalised here), expressed in the child frame. So
//! `parent_from_child(q) = origin * motion(axis, q)`.
//!
//! The base need not be the root: a base reached from the tip's branch through fixed joints
//! only (such as the UR `base` frame beside `base_link`) is allowed.

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{JointType, Robot};

use super::KinematicsError;

/// How an actuated joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

/// An actuated joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// URDF joint name.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// Unit axis in the child frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s) as the URDF states it (0 if absent).
    pub velocity: f64,
    /// Effort limit (N m or N) as the URDF states it (0 if absent).
    pub effort: f64,
}

#[derive(Debug, Clone)]
struct Segment {
    origin: Isometry3<f64>,
    /// Index into `joints` for a movable joint.
    joint: Option<usize>,
}

/// A serial chain between two links of a URDF tree.
#[derive(Debug, Clone)]
pub struct Chain {
    robot: String,
    base: String,
    tip: String,
    /// `base_from_branch`: from the base to the first link of the tip's branch (fixed joints only).
    base_from_branch: Isometry3<f64>,
    segments: Vec<Segment>,
    joints: Vec<ChainJoint>,
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `parent_from_child` at zero joint value for a URDF joint origin.
pub fn origin_isometry(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// Checks that the links and joints form a tree (names unique, every joint's links defined,
/// one parent per link, no loop) and returns the parent joint index of each link.
pub(crate) fn tree_parents(robot: &Robot) -> Result<HashMap<&str, usize>, KinematicsError> {
    let name = || robot.name.clone();
    let mut links = HashSet::new();
    for l in &robot.links {
        if !links.insert(l.name.as_str()) {
            return Err(KinematicsError::Duplicate { robot: name(), what: "link", name: l.name.clone() });
        }
    }
    let mut joint_names = HashSet::new();
    let mut parent_of: HashMap<&str, usize> = HashMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        if !joint_names.insert(j.name.as_str()) {
            return Err(KinematicsError::Duplicate { robot: name(), what: "joint", name: j.name.clone() });
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(KinematicsError::MissingLink {
                    robot: name(),
                    joint: j.name.clone(),
                    role,
                    link: link.clone(),
                });
            }
        }
        if let Some(&first) = parent_of.get(j.child.link.as_str()) {
            return Err(KinematicsError::TwoParents {
                robot: name(),
                link: j.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_of.insert(j.child.link.as_str(), i);
    }
    for l in &robot.links {
        let mut seen = HashSet::new();
        let mut cur = l.name.as_str();
        while let Some(&j) = parent_of.get(cur) {
            if !seen.insert(cur) {
                return Err(KinematicsError::Loop { robot: name(), link: cur.to_string() });
            }
            cur = robot.joints[j].parent.link.as_str();
        }
    }
    Ok(parent_of)
}

/// Joint indices from the root down to `link`.
fn path_from_root(robot: &Robot, parents: &HashMap<&str, usize>, link: &str) -> Vec<usize> {
    let mut path = Vec::new();
    let mut cur = link;
    while let Some(&j) = parents.get(cur) {
        path.push(j);
        cur = robot.joints[j].parent.link.as_str();
    }
    path.reverse();
    path
}

fn known_links(robot: &Robot) -> String {
    robot.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ")
}

impl Chain {
    /// The chain from link `base` to link `tip` of a parsed URDF.
    pub fn new(robot: &Robot, base: &str, tip: &str) -> Result<Chain, KinematicsError> {
        let parents = tree_parents(robot)?;
        for l in [base, tip] {
            if !robot.links.iter().any(|k| k.name == l) {
                return Err(KinematicsError::UnknownLink {
                    robot: robot.name.clone(),
                    link: l.to_string(),
                    known: known_links(robot),
                });
            }
        }
        let to_tip = path_from_root(robot, &parents, tip);
        let to_base = path_from_root(robot, &parents, base);
        let common = to_tip.iter().zip(&to_base).take_while(|(a, b)| a == b).count();
        let no_path = |why: String| KinematicsError::NoPath {
            robot: robot.name.clone(),
            base: base.to_string(),
            tip: tip.to_string(),
            why,
        };
        if common == to_tip.len() && to_base.len() > common {
            return Err(no_path("the tip is an ancestor of the base".into()));
        }
        // The base side (from the common ancestor down to the base) must be rigid.
        let mut branch_from_base = Isometry3::identity();
        for &j in &to_base[common..] {
            let joint = &robot.joints[j];
            if joint.joint_type != JointType::Fixed {
                return Err(no_path(format!(
                    "joint `{}` between the base and the tip's branch moves; choose a base on the tip's branch",
                    joint.name
                )));
            }
            branch_from_base *= checked_origin(robot, joint)?;
        }
        let mut segments = Vec::new();
        let mut joints = Vec::new();
        for &j in &to_tip[common..] {
            let joint = &robot.joints[j];
            let origin = checked_origin(robot, joint)?;
            let kind = match joint.joint_type {
                JointType::Fixed => None,
                JointType::Revolute => Some(JointKind::Revolute),
                JointType::Continuous => Some(JointKind::Continuous),
                JointType::Prismatic => Some(JointKind::Prismatic),
                ref other => {
                    return Err(KinematicsError::UnsupportedJoint {
                        robot: robot.name.clone(),
                        joint: joint.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let index = match kind {
                None => None,
                Some(kind) => {
                    let axis = joint.axis.xyz.0;
                    let bad = |message: String| KinematicsError::BadJoint {
                        robot: robot.name.clone(),
                        joint: joint.name.clone(),
                        message,
                    };
                    let v = Vector3::new(axis[0], axis[1], axis[2]);
                    if !finite3(&axis) || v.norm() < 1e-12 {
                        return Err(bad(format!("axis {axis:?} is not a usable direction")));
                    }
                    let (lower, upper) = if kind == JointKind::Continuous {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (joint.limit.lower, joint.limit.upper)
                    };
                    if lower.is_nan() || upper.is_nan() || lower > upper {
                        return Err(bad(format!("limits [{lower}, {upper}] are not an interval")));
                    }
                    if lower == upper {
                        return Err(bad(format!(
                            "limits [{lower}, {upper}] leave the joint no range: a {} joint needs \
                             `<limit lower=... upper=...>` (a missing `<limit>` reads as [0, 0]); an unlimited \
                             rotation is type=\"continuous\"",
                            if kind == JointKind::Prismatic { "prismatic" } else { "revolute" }
                        )));
                    }
                    joints.push(ChainJoint {
                        name: joint.name.clone(),
                        kind,
                        axis: Unit::new_normalize(v),
                        lower,
                        upper,
                        velocity: joint.limit.velocity,
                        effort: joint.limit.effort,
                    });
                    Some(joints.len() - 1)
                }
            };
            segments.push(Segment { origin, joint: index });
        }
        Ok(Chain {
            robot: robot.name.clone(),
            base: base.to_string(),
            tip: tip.to_string(),
            base_from_branch: branch_from_base.inverse(),
            segments,
            joints,
        })
    }

    /// The actuated joints, base to tip.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Base link name.
    pub fn base(&self) -> &str {
        &self.base
    }

    /// Tip link name.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    fn describe(&self) -> String {
        format!("{} {} -> {}", self.robot, self.base, self.tip)
    }

    /// Refuses a joint vector of the wrong length or with NaN/inf, naming the joint.
    pub fn check_q(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::BadJointValues {
                chain: self.describe(),
                message: format!("expected {} joint values, got {}", self.dof(), q.len()),
            });
        }
        if let Some((i, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(KinematicsError::BadJointValues {
                chain: self.describe(),
                message: format!("joint `{}` value {v} is not finite", self.joints[i].name),
            });
        }
        Ok(())
    }

    fn motion(&self, index: usize, q: f64) -> Isometry3<f64> {
        let j = &self.joints[index];
        match j.kind {
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(j.axis.into_inner() * q), UnitQuaternion::identity())
            }
            _ => Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&j.axis, q)),
        }
    }

    /// `base_from_tip(q)`. Panics only if `q` has the wrong length: call [`Chain::check_q`] on user input.
    pub fn base_from_tip(&self, q: &[f64]) -> Isometry3<f64> {
        assert_eq!(q.len(), self.dof(), "joint vector length (invariant: checked by the caller)");
        let mut t = self.base_from_branch;
        for s in &self.segments {
            t *= s.origin;
            if let Some(i) = s.joint {
                t *= self.motion(i, q[i]);
            }
        }
        t
    }

    /// Geometric Jacobian at `q` in the base frame: column i is the tip's
    /// `(linear velocity; angular velocity)` per unit velocity of joint i.
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        self.jacobian_with_tip(q, &self.base_from_tip(q))
    }

    /// [`Chain::jacobian`] where the tip's pose at `q` is already known (`tip` must be
    /// `base_from_tip(q)`): the same matrix without a second forward kinematics.
    pub fn jacobian_with_tip(&self, q: &[f64], tip: &Isometry3<f64>) -> Matrix6xX<f64> {
        let p_tip = tip.translation.vector;
        let mut jac = Matrix6xX::zeros(self.dof());
        let mut t = self.base_from_branch;
        for s in &self.segments {
            t *= s.origin;
            if let Some(i) = s.joint {
                let z = t.rotation * self.joints[i].axis.into_inner();
                let col = match self.joints[i].kind {
                    JointKind::Prismatic => [z, Vector3::zeros()],
                    _ => [z.cross(&(p_tip - t.translation.vector)), z],
                };
                jac.fixed_view_mut::<3, 1>(0, i).copy_from(&col[0]);
                jac.fixed_view_mut::<3, 1>(3, i).copy_from(&col[1]);
                t *= self.motion(i, q[i]);
            }
        }
        jac
    }

    /// For each actuated joint at `q`: its unit axis and a point on it, in the base frame.
    pub fn joint_frames(&self, q: &[f64]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let mut t = self.base_from_branch;
        let mut out = Vec::with_capacity(self.dof());
        for s in &self.segments {
            t *= s.origin;
            if let Some(i) = s.joint {
                out.push((t.rotation * self.joints[i].axis.into_inner(), t.translation.vector));
                t *= self.motion(i, q[i]);
            }
        }
        out
    }

    /// Whether `q` is within every joint's limits (with `margin`, rad or m, inside).
    pub fn within_limits(&self, q: &[f64], margin: f64) -> bool {
        self.joints.iter().zip(q).all(|(j, v)| *v >= j.lower + margin && *v <= j.upper - margin)
    }
}

fn checked_origin(robot: &Robot, joint: &urdf_rs::Joint) -> Result<Isometry3<f64>, KinematicsError> {
    let (xyz, rpy) = (joint.origin.xyz.0, joint.origin.rpy.0);
    if !finite3(&xyz) || !finite3(&rpy) {
        return Err(KinematicsError::BadJoint {
            robot: robot.name.clone(),
            joint: joint.name.clone(),
            message: format!("origin xyz {xyz:?} rpy {rpy:?} is not finite"),
        });
    }
    Ok(origin_isometry(xyz, rpy))
}

/// Corrections of one chain's kinematic parameters, indexed like its actuated joints: what
/// identification estimates, and what a corrected model carries.
///
/// Conventions (the testbed's, and a controller's): the encoder reads the true joint value
/// plus `zero_offsets[i]`, so the true pose at readings `q` is the nominal chain's at
/// `q - zero_offsets`; `link_lengths_m[i]` lengthens joint i's origin translation along itself;
/// and a joint carrying torque `tau_i` winds its gearbox up by `compliance[i] * tau_i`, so its
/// link sits that much short of the encoder value (the chain itself, [`Chain::corrected`],
/// cannot carry this: it depends on the load).
#[derive(Debug, Clone, PartialEq)]
pub struct JointCorrections {
    /// Encoder reading minus true joint value (rad, or m for a prismatic joint).
    pub zero_offsets: Vec<f64>,
    /// Lengthening of each joint origin along its own direction (m).
    pub link_lengths_m: Vec<f64>,
    /// Joint compliance: encoder minus link value per unit of holding torque (rad per N m).
    pub compliance_rad_per_nm: Vec<f64>,
}

impl JointCorrections {
    /// No correction for a chain of `dof` joints.
    pub fn zero(dof: usize) -> JointCorrections {
        JointCorrections {
            zero_offsets: vec![0.0; dof],
            link_lengths_m: vec![0.0; dof],
            compliance_rad_per_nm: vec![0.0; dof],
        }
    }

    /// The link-side joint values at encoder readings `q` under holding torques `tau` (empty:
    /// no load known), before the zero offsets (which [`Chain::corrected`] carries).
    pub fn unwound(&self, q: &[f64], tau: &[f64]) -> Vec<f64> {
        if tau.is_empty() {
            return q.to_vec();
        }
        q.iter().zip(tau).zip(&self.compliance_rad_per_nm).map(|((q, t), c)| q - c * t).collect()
    }
}

/// A joint origin shorter than this has no direction to lengthen (m).
pub const NO_LINK_LENGTH_M: f64 = 1e-9;

impl Chain {
    fn joint_segment(&self, i: usize) -> &Segment {
        self.segments.iter().find(|s| s.joint == Some(i)).expect("every actuated joint has its segment")
    }

    /// The unit direction of joint i's origin translation (in its parent frame), `None` when
    /// the origin has no length (then a link-length correction means nothing).
    pub fn link_direction(&self, i: usize) -> Option<Vector3<f64>> {
        let v = self.joint_segment(i).origin.translation.vector;
        let n = v.norm();
        (n > NO_LINK_LENGTH_M).then(|| v / n)
    }

    /// The chain whose forward kinematics at encoder readings `q` is the true robot's:
    /// joint i's origin lengthened by `link_lengths_m[i]` along itself, then turned (or
    /// shifted) by `-zero_offsets[i]` about (along) its axis. These are the joint origins a
    /// corrected URDF carries ([`corrected_urdf`]). Panics if `c` has the wrong length.
    pub fn corrected(&self, c: &JointCorrections) -> Chain {
        assert!(c.zero_offsets.len() == self.dof() && c.link_lengths_m.len() == self.dof(), "corrections length");
        let mut out = self.clone();
        for s in &mut out.segments {
            if let Some(i) = s.joint {
                let v = s.origin.translation.vector;
                let n = v.norm();
                if n > NO_LINK_LENGTH_M {
                    s.origin.translation.vector = v * ((n + c.link_lengths_m[i]) / n);
                }
                s.origin *= self.motion(i, -c.zero_offsets[i]);
            }
        }
        out
    }

    /// The tip position at `q` and its derivatives (base frame, m per rad or m per m) with
    /// respect to a further zero offset of each joint (`-J_linear` column) and a further
    /// lengthening of each joint origin (the origin's direction in the base frame; zero for an
    /// origin without length).
    pub fn tip_parameter_derivatives(&self, q: &[f64]) -> (Vector3<f64>, Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        assert_eq!(q.len(), self.dof(), "joint vector length (invariant: checked by the caller)");
        let p_tip = self.base_from_tip(q).translation.vector;
        let mut d_offset = vec![Vector3::zeros(); self.dof()];
        let mut d_length = vec![Vector3::zeros(); self.dof()];
        let mut t = self.base_from_branch;
        for s in &self.segments {
            if let Some(i) = s.joint {
                let v = s.origin.translation.vector;
                let n = v.norm();
                if n > NO_LINK_LENGTH_M {
                    d_length[i] = t.rotation * (v / n);
                }
            }
            t *= s.origin;
            if let Some(i) = s.joint {
                let z = t.rotation * self.joints[i].axis.into_inner();
                d_offset[i] = match self.joints[i].kind {
                    JointKind::Prismatic => -z,
                    _ => -z.cross(&(p_tip - t.translation.vector)),
                };
                t *= self.motion(i, q[i]);
            }
        }
        (p_tip, d_offset, d_length)
    }
}

/// `robot` (the arm's URDF description) with the chain's joint origins corrected as
/// [`Chain::corrected`] does, so that its forward kinematics at the controller's readings is
/// the identified robot's. Joints of `robot` not in the chain are left alone.
pub fn corrected_urdf(robot: &Robot, chain: &Chain, c: &JointCorrections) -> Robot {
    let mut out = robot.clone();
    for (i, cj) in chain.joints().iter().enumerate() {
        let Some(j) = out.joints.iter_mut().find(|j| j.name == cj.name) else { continue };
        let origin = origin_isometry(j.origin.xyz.0, j.origin.rpy.0);
        let v = origin.translation.vector;
        let n = v.norm();
        let mut corrected = origin;
        if n > NO_LINK_LENGTH_M {
            corrected.translation.vector = v * ((n + c.link_lengths_m[i]) / n);
        }
        corrected *= chain.motion(i, -c.zero_offsets[i]);
        let (r, p, y) = corrected.rotation.euler_angles();
        let t = corrected.translation.vector;
        j.origin.xyz.0 = [t.x, t.y, t.z];
        j.origin.rpy.0 = [r, p, y];
    }
    out
}
