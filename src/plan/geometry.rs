//! The cell's collision geometry on the nominal models: every link's URDF `<collision>`
//! shapes as parry3d shapes, placed by forward kinematics, and the clearance between the two
//! robots (arms, tools and probe) at a pair of joint configurations.
//!
//! Parry3d works in `f32` (glam); poses are rounded once per query, well below the clearance.
//! The finger–probe pairs are the clasp itself and are not counted.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Rotation, Vector};
use parry3d::shape::SharedShape;

use super::PlanError;
use crate::geometry::{Collision, PackagePaths, collision_shapes};
use crate::kinematics::{Chain, JointKind, RobotModel};

/// One collision shape of a link.
struct Shape {
    /// Link from shape (the URDF origin, with a cylinder turned Z-up).
    link_from_shape: Isometry3<f64>,
    shape: SharedShape,
    /// A sphere around the shape, in the link frame: (centre, radius), for a quick reject.
    centre: Point3<f64>,
    radius: f64,
}

/// A link with collision shapes and the chain from the robot's base to it.
struct Link {
    name: String,
    /// True for the tool's links (probe or gripper), false for the arm's.
    tool: bool,
    /// True for a finger (a link behind one of the tool's prismatic joints).
    finger: bool,
    /// The chain from the base to the link; `None` for a link above the base (a UR's
    /// `base_link` under its `base`), fixed at `fixed` in the base frame.
    chain: Option<Chain>,
    fixed: Isometry3<f64>,
    /// For each joint of `chain`: its index in the robot's main chain, or `None` (a finger).
    arm_index: Vec<Option<usize>>,
    shapes: Vec<Shape>,
}

/// One robot's collision geometry.
pub struct RobotGeometry {
    label: String,
    links: Vec<Link>,
    dof: usize,
}

fn glam_pose(x: &Isometry3<f64>) -> Pose {
    let t = x.translation.vector;
    let q = x.rotation;
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

impl RobotGeometry {
    /// The collision shapes of `model` (arm and tool) in its base frame, as the testbed
    /// simulates them ([`crate::geometry::collision_shapes`]: primitives, and a mesh's convex
    /// hull).
    pub fn new(
        label: &str,
        model: &RobotModel,
        packages: &PackagePaths,
        collision: Collision,
    ) -> Result<RobotGeometry, PlanError> {
        let all = collision_shapes(model, packages, collision)
            .map_err(|source| PlanError::Shapes { robot: label.into(), source })?;
        let mut links: Vec<Link> = Vec::new();
        for s in all {
            if links.last().is_none_or(|l| l.name != s.link) {
                let bad = |message: String| PlanError::Geometry { robot: label.into(), link: s.link.clone(), message };
                let (chain, fixed) = match Chain::new(&model.robot, model.chain.base(), &s.link) {
                    Ok(c) => (Some(c), Isometry3::identity()),
                    // above the base, through fixed joints only
                    Err(e) => match Chain::new(&model.robot, &s.link, model.chain.base()) {
                        Ok(up) if up.dof() == 0 => (None, up.base_from_tip(&[]).inverse()),
                        _ => return Err(bad(e.to_string())),
                    },
                };
                let joints = chain.as_ref().map_or(&[][..], |c| c.joints());
                let arm_index: Vec<Option<usize>> =
                    joints.iter().map(|j| model.chain.joints().iter().position(|a| a.name == j.name)).collect();
                let finger = joints.iter().zip(&arm_index).any(|(j, i)| i.is_none() && j.kind == JointKind::Prismatic);
                links.push(Link {
                    name: s.link.clone(),
                    tool: s.tool,
                    finger,
                    chain,
                    fixed,
                    arm_index,
                    shapes: Vec::new(),
                });
            }
            let link = links.last_mut().expect("pushed above");
            link.shapes.push(Shape {
                link_from_shape: s.link_from_shape,
                shape: s.shape,
                centre: s.bound.0,
                radius: s.bound.1,
            });
        }
        Ok(RobotGeometry { label: label.into(), links, dof: model.chain.dof() })
    }

    /// Every collision shape's pose in the base frame at arm joints `q` with the fingers at
    /// `finger` (m), with the shape: a robot standing still as its shapes (a cell's bystander).
    pub fn shapes_at(&self, q: &[f64], finger: f64) -> Vec<(Isometry3<f64>, SharedShape)> {
        self.links
            .iter()
            .zip(self.poses(q, finger))
            .flat_map(|(l, x)| l.shapes.iter().map(move |s| (x * s.link_from_shape, s.shape.clone())))
            .collect()
    }

    /// Every link with a collision shape, by name, with its pose in the base frame at arm
    /// joints `q` and fingers at `finger` (m): a still robot's links, as a recording draws them.
    pub fn link_poses(&self, q: &[f64], finger: f64) -> Vec<(String, Isometry3<f64>)> {
        self.links.iter().zip(self.poses(q, finger)).map(|(l, x)| (l.name.clone(), x)).collect()
    }

    /// Every link's pose in the base frame at arm joints `q` (main-chain order) with the
    /// tool's prismatic joints (fingers) at `finger` (m).
    fn poses(&self, q: &[f64], finger: f64) -> Vec<Isometry3<f64>> {
        debug_assert_eq!(q.len(), self.dof);
        self.links
            .iter()
            .map(|l| {
                let sub: Vec<f64> = l.arm_index.iter().map(|i| i.map_or(finger, |i| q[i])).collect();
                l.chain.as_ref().map_or(l.fixed, |c| c.base_from_tip(&sub))
            })
            .collect()
    }
}

/// The nearest pair of links of A and B at one moment.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Distance between the nearest shapes of a pair with an arm link in it (m), at most the
    /// horizon asked for.
    pub distance_m: f64,
    /// The link of A.
    pub link_a: String,
    /// The link of B.
    pub link_b: String,
    /// Distance between the two tools (B's palm and A's probe, fingers excepted): they meet by
    /// design at the clasp, so they are held only to not touching ([`TOOL_CONTACT_M`]).
    pub tools_m: f64,
}

impl Clearance {
    /// Whether this keeps `clearance` between the arms (and never touches) and the tools apart.
    pub fn keeps(&self, clearance: f64) -> bool {
        self.distance_m >= clearance && self.distance_m > 0.0 && self.tools_m > TOOL_CONTACT_M
    }

    fn nearer(&mut self, other: Clearance) {
        if other.distance_m < self.distance_m {
            self.distance_m = other.distance_m;
            self.link_a = other.link_a;
            self.link_b = other.link_b;
        }
        self.tools_m = self.tools_m.min(other.tools_m);
    }
}

/// The least distance between the tools counted as apart (m).
pub const TOOL_CONTACT_M: f64 = 0.001;

/// Both robots' geometry, B placed through an estimate of `base_a_from_base_b`.
pub struct CellGeometry {
    a: RobotGeometry,
    b: RobotGeometry,
    a_from_b: Isometry3<f64>,
    finger_open_m: f64,
}

impl CellGeometry {
    /// The cell with B's base at `base_a_from_base_b` and B's fingers at `finger_open_m`.
    pub fn new(
        a: RobotGeometry,
        b: RobotGeometry,
        base_a_from_base_b: Isometry3<f64>,
        finger_open_m: f64,
    ) -> CellGeometry {
        CellGeometry { a, b, a_from_b: base_a_from_base_b, finger_open_m }
    }

    /// The smallest distance between any link of A and any link of B (finger–tool pairs of
    /// the clasp excepted) at `q_a`, `q_b`, looking no further than `horizon_m`: pairs whose
    /// bounding spheres are further apart are skipped, and the results are at most `horizon_m`.
    pub fn clearance(&self, q_a: &[f64], q_b: &[f64], horizon_m: f64) -> Clearance {
        let pa = self.a.poses(q_a, 0.0);
        let pb: Vec<Isometry3<f64>> = self.b.poses(q_b, self.finger_open_m).iter().map(|p| self.a_from_b * p).collect();
        let mut best =
            Clearance { distance_m: horizon_m, link_a: String::new(), link_b: String::new(), tools_m: horizon_m };
        for (la, xa) in self.a.links.iter().zip(&pa) {
            for (lb, xb) in self.b.links.iter().zip(&pb) {
                // the clasp: B's fingers on A's tool, A's fingers (if any) on B's tool
                if (lb.finger && la.tool) || (la.finger && lb.tool) {
                    continue;
                }
                let tools = la.tool && lb.tool;
                for sa in &la.shapes {
                    let ca = xa * sa.centre;
                    for sb in &lb.shapes {
                        let cb = xb * sb.centre;
                        let limit = if tools { best.tools_m } else { best.distance_m };
                        let gap = (ca - cb).norm() - sa.radius - sb.radius;
                        if gap >= limit {
                            continue;
                        }
                        let d = parry3d::query::distance(
                            &glam_pose(&(xa * sa.link_from_shape)),
                            sa.shape.as_ref(),
                            &glam_pose(&(xb * sb.link_from_shape)),
                            sb.shape.as_ref(),
                        )
                        .map(|d| d.distance as f64)
                        // every pair of these convex primitives is supported; a failure counts as a touch
                        .unwrap_or(0.0);
                        if tools {
                            best.tools_m = best.tools_m.min(d);
                        } else if d < best.distance_m {
                            best.distance_m = d;
                            best.link_a.clone_from(&la.name);
                            best.link_b.clone_from(&lb.name);
                        }
                    }
                }
            }
        }
        best
    }

    /// The least of [`Self::clearance`] over configurations.
    pub fn least<'q>(&self, configs: impl IntoIterator<Item = (&'q [f64], &'q [f64])>, horizon_m: f64) -> Clearance {
        let mut best =
            Clearance { distance_m: horizon_m, link_a: String::new(), link_b: String::new(), tools_m: horizon_m };
        for (qa, qb) in configs {
            let c = self.clearance(qa, qb, best.distance_m.max(best.tools_m));
            best.nearer(c);
        }
        best
    }

    /// Robot labels, for messages.
    pub fn labels(&self) -> (&str, &str) {
        (&self.a.label, &self.b.label)
    }
}

/// How far (m) the seated stroke a scene states may stand from the geometry's before it is
/// refused: the seat check's own tolerance (the controller reads 0.25 mm short as unseated).
pub const SEATED_STROKE_TOLERANCE_M: f64 = 0.25e-3;

/// The finger stroke at which `gripper`'s fingers (its tool's prismatic joints) stop on the
/// probe `probe` carries, its TCP (the ball's centre) at the gripper's TCP and facing it as the
/// planner aims every clasp (z opposite: the gripper's frame is the probe's turned half a turn
/// about x): the mean over the fingers of the smallest stroke at which each finger's collision
/// shapes touch any of the probe tool's shapes (the ball, and its stem where a deep seat would
/// reach it), found by bisection on parry3d distances. This is where a seated clasp's fingers
/// stand (the controller's seat check compares the fingers' mean stroke with it).
///
/// Errors name the robot: a probe without a sphere collision at its TCP, a gripper without
/// fingers, a finger that closes to its limit without touching the ball (the ball is too small
/// for the grooves) or touches it already fully open (too large).
pub fn seated_stroke_m(probe: &RobotModel, gripper: &RobotModel, packages: &PackagePaths) -> Result<f64, PlanError> {
    // the tools' shapes only: the arms' play no part in the seat
    let geometry = |label: &str, m: &RobotModel| RobotGeometry::new(label, m, packages, Collision::None);
    let (pa, gb) = (geometry("A", probe)?, geometry("B", gripper)?);
    let bad = |robot: &str, link: &str, message: String| PlanError::Geometry {
        robot: robot.into(),
        link: link.into(),
        message,
    };
    // the ball: a sphere of a tool link of A centred (within 1 mm) at A's TCP; and every shape
    // of A's tool in the clasp frame (B's TCP, the probe's frame turned about x)
    let qa = vec![0.0; pa.dof];
    let tcp_a = probe.chain.base_from_tip(&qa);
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let clasp_from_a = (tcp_a * Isometry3::from_parts(nalgebra::Translation3::identity(), flip)).inverse();
    let mut ball = None;
    // every shape of the probe, flagged where it is the ball
    let mut probe_shapes: Vec<(Pose, &SharedShape, bool)> = Vec::new();
    for (l, x) in pa.links.iter().zip(pa.poses(&qa, 0.0)) {
        if !l.tool {
            continue;
        }
        for s in &l.shapes {
            let mut is_ball = false;
            if let Some(b) = s.shape.as_ball() {
                let centre = x * s.link_from_shape * Point3::origin();
                if (centre - Point3::from(tcp_a.translation.vector)).norm() < 1e-3 {
                    ball = Some(b.radius as f64);
                    is_ball = true;
                }
            }
            probe_shapes.push((glam_pose(&(clasp_from_a * x * s.link_from_shape)), &s.shape, is_ball));
        }
    }
    let radius = ball.ok_or_else(|| {
        bad(
            "A",
            probe.chain.tip(),
            "the probe has no sphere collision centred at its TCP: the clasp seats a ball".into(),
        )
    })?;
    let qb = vec![0.0; gb.dof];
    let tcp_b = gripper.chain.base_from_tip(&qb);
    let clasp_from_base_b = tcp_b.inverse();
    let mut strokes = Vec::new();
    for (k, l) in gb.links.iter().enumerate() {
        if !l.finger {
            continue;
        }
        let joint =
            l.chain.iter().flat_map(|c| c.joints()).zip(&l.arm_index).find(|(_, i)| i.is_none()).map(|(j, _)| j);
        let Some(joint) = joint else { continue };
        let (lower, upper) = (joint.lower, joint.upper);
        // the gap to the ball alone (`ball_only`) or to any shape of the probe
        let gap_to = |s: f64, ball_only: bool| -> f64 {
            let x = clasp_from_base_b * gb.poses(&qb, s)[k];
            let mut least = f64::INFINITY;
            for sh in &l.shapes {
                let finger_pose = glam_pose(&(x * sh.link_from_shape));
                for (pose, shape, is_ball) in &probe_shapes {
                    if ball_only && !is_ball {
                        continue;
                    }
                    let d = parry3d::query::distance(&finger_pose, sh.shape.as_ref(), pose, shape.as_ref())
                        .map_or(0.0, |d| d.distance as f64);
                    least = least.min(d);
                }
            }
            least
        };
        let gap = |s: f64| gap_to(s, true);
        if gap(lower) <= 0.0 {
            return Err(bad(
                "B",
                &l.name,
                format!(
                    "the finger touches the probe's {:.1} mm ball already at its open limit ({lower} m): \
                     the ball is too large for the gripper",
                    radius * 2e3
                ),
            ));
        }
        if gap(upper) > 0.0 {
            return Err(bad(
                "B",
                &l.name,
                format!(
                    "the finger closes to its limit ({upper} m) without touching the probe's {:.1} mm ball: \
                     the ball is too small for the gripper, which cannot seat it",
                    radius * 2e3
                ),
            ));
        }
        let touch = |ball_only: bool| {
            let (mut lo, mut hi) = (lower, upper);
            while hi - lo > 1e-8 {
                let mid = 0.5 * (lo + hi);
                if gap_to(mid, ball_only) > 0.0 { lo = mid } else { hi = mid }
            }
            0.5 * (lo + hi)
        };
        let on_ball = touch(true);
        // the finger must reach the ball before anything else of the probe stops it
        let first = touch(false);
        if first < on_ball - 1e-6 {
            return Err(bad(
                "B",
                &l.name,
                format!(
                    "the finger meets the probe's other shapes (its stem) at a stroke of {:.2} mm, before its groove \
                     touches the {:.1} mm ball (at {:.2} mm): this gripper cannot seat this probe",
                    first * 1e3,
                    radius * 2e3,
                    on_ball * 1e3
                ),
            ));
        }
        strokes.push(on_ball);
    }
    if strokes.is_empty() {
        return Err(bad(
            "B",
            gripper.chain.tip(),
            "the gripper has no finger (a prismatic joint of its tool) with a collision shape".into(),
        ));
    }
    Ok(strokes.iter().sum::<f64>() / strokes.len() as f64)
}
