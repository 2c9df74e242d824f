//! Typed errors of the kinematics stage: each names the file, link or joint at fault.

use std::path::PathBuf;

/// An error building or evaluating a kinematic chain.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The URDF is not valid XML or not a valid URDF document.
    #[error("{path}: invalid URDF: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A joint's type is not a URDF joint type.
    #[error(
        "{path}:{line}: joint `{joint}` has unknown type `{kind}` (expected revolute, continuous, prismatic, fixed, floating or planar)"
    )]
    UnknownJointType {
        /// The file.
        path: PathBuf,
        /// 1-based line of the joint element.
        line: usize,
        /// Joint name.
        joint: String,
        /// The type found.
        kind: String,
    },
    /// A joint type that a serial chain cannot carry (floating, planar, spherical).
    #[error("{robot}: joint `{joint}` is {kind}: only revolute, continuous, prismatic and fixed joints form a chain")]
    UnsupportedJoint {
        /// Robot name.
        robot: String,
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint names a link that does not exist.
    #[error("{robot}: joint `{joint}` names {role} link `{link}`, which is not defined")]
    MissingLink {
        /// Robot name.
        robot: String,
        /// Joint name.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("{robot}: {what} `{name}` is defined twice")]
    Duplicate {
        /// Robot name.
        robot: String,
        /// `link` or `joint`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints: the links do not form a tree.
    #[error("{robot}: link `{link}` is the child of two joints, `{first}` and `{second}`")]
    TwoParents {
        /// Robot name.
        robot: String,
        /// The link.
        link: String,
        /// First joint.
        first: String,
        /// Second joint.
        second: String,
    },
    /// Following parents from a link comes back to it.
    #[error("{robot}: the joints form a loop through link `{link}`")]
    Loop {
        /// Robot name.
        robot: String,
        /// A link on the loop.
        link: String,
    },
    /// The base or tip link asked for does not exist.
    #[error("{robot}: no link named `{link}` (links: {known})")]
    UnknownLink {
        /// Robot name.
        robot: String,
        /// The name asked for.
        link: String,
        /// The links there are.
        known: String,
    },
    /// Base and tip are not connected the way a chain needs.
    #[error("{robot}: no chain from `{base}` to `{tip}`: {why}")]
    NoPath {
        /// Robot name.
        robot: String,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
        /// Why.
        why: String,
    },
    /// The flange the tool goes on cannot be chosen without help.
    #[error(
        "{}: cannot choose the link the tool is mounted on: the arm `{robot}` has no `tool0` and not exactly one moving leaf; name it with the scene's `flange_link` or --flange-a / --flange-b (candidates: {candidates})",
        arm.display()
    )]
    AmbiguousFlange {
        /// Robot name.
        robot: String,
        /// The arm's URDF.
        arm: std::path::PathBuf,
        /// Candidate links.
        candidates: String,
    },
    /// The tip cannot be chosen without help.
    #[error("{robot}: cannot choose the tip link: {why}; name it with --tip (candidates: {candidates})")]
    AmbiguousTip {
        /// Robot name.
        robot: String,
        /// Why.
        why: String,
        /// Candidate links.
        candidates: String,
    },
    /// A movable joint has a zero or non-finite axis, or a non-finite origin or limit.
    #[error("{robot}: joint `{joint}`: {message}")]
    BadJoint {
        /// Robot name.
        robot: String,
        /// Joint name.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// Attaching a tool would duplicate a name.
    #[error("tool {tool}: its {what} `{name}` is also in the arm {arm}")]
    NameClash {
        /// Tool file.
        tool: PathBuf,
        /// Arm file.
        arm: PathBuf,
        /// `link` or `joint`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A joint vector of the wrong length or with a non-finite value.
    #[error("chain `{chain}`: {message}")]
    BadJointValues {
        /// Chain description.
        chain: String,
        /// What is wrong.
        message: String,
    },
}
