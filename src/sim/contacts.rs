//! The cell's contacts: which bodies touch (fingers on the probe, arm on arm, a bystander),
//! the grip's contact frames and forces, all read from Rapier's narrow phase at the current
//! poses.

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;

use super::cell::Cell;
use super::convert::pose_to_na;
use super::robot::Robot;

/// A finger-probe contact pair: both colliders' raw handle parts (index, generation).
pub type ContactKey = (u32, u32, u32, u32);

/// One finger-probe contact: the poses of its two bodies and its point and normal (world).
#[derive(Debug, Clone, Copy)]
pub struct ContactFrame {
    /// The first collider's body.
    pub body1: Isometry3<f64>,
    /// The second collider's body.
    pub body2: Isometry3<f64>,
    /// The deepest contact point.
    pub point: nalgebra::Point3<f64>,
    /// The contact normal.
    pub normal: Vector3<f64>,
}

impl Cell {
    /// Whether any finger touches the probe now.
    pub fn fingers_touch_probe(&self) -> bool {
        self.contact_between(&self.finger_colliders, &self.probe_colliders)
    }

    /// Whether any collider of `first` has an active contact with any of `second`.
    pub fn contact_between(&self, first: &[ColliderHandle], second: &[ColliderHandle]) -> bool {
        self.world.narrow_phase.contact_pairs().any(|p| {
            touching(&self.world.colliders, p)
                && ((first.contains(&p.collider1) && second.contains(&p.collider2))
                    || (first.contains(&p.collider2) && second.contains(&p.collider1)))
        })
    }

    /// Contacts between A and B other than finger-probe ones, or of A or B with a bystander
    /// (a collision).
    pub fn arm_collision(&self) -> bool {
        self.bystander_collision().is_some()
            || self.world.narrow_phase.contact_pairs().any(|p| {
                let ab = (self.colliders_a.contains(&p.collider1) && self.colliders_b.contains(&p.collider2))
                    || (self.colliders_a.contains(&p.collider2) && self.colliders_b.contains(&p.collider1));
                let grip = (self.finger_colliders.contains(&p.collider1)
                    || self.finger_colliders.contains(&p.collider2))
                    && (self.probe_colliders.contains(&p.collider1) || self.probe_colliders.contains(&p.collider2));
                ab && !grip && touching(&self.world.colliders, p)
            })
    }

    /// The links of A and B that touch now other than at the grip (`None` when none do), for
    /// a collision's message.
    pub fn touching_links(&self) -> Option<(String, String)> {
        let link_of = |robot: &Robot, h: ColliderHandle| -> Option<String> {
            let body = self.world.colliders.get(h)?.parent()?;
            robot.sim.bodies.iter().find(|(_, b)| **b == body).map(|(n, _)| n.clone())
        };
        self.world.narrow_phase.contact_pairs().find_map(|p| {
            if !touching(&self.world.colliders, p) {
                return None;
            }
            let grip = (self.finger_colliders.contains(&p.collider1) || self.finger_colliders.contains(&p.collider2))
                && (self.probe_colliders.contains(&p.collider1) || self.probe_colliders.contains(&p.collider2));
            if grip {
                return None;
            }
            let (a, b) = if self.colliders_a.contains(&p.collider1) && self.colliders_b.contains(&p.collider2) {
                (p.collider1, p.collider2)
            } else if self.colliders_a.contains(&p.collider2) && self.colliders_b.contains(&p.collider1) {
                (p.collider2, p.collider1)
            } else {
                return None;
            };
            Some((link_of(&self.a, a)?, link_of(&self.b, b)?))
        })
    }

    /// The bystander that A or B touches now, if any.
    pub fn bystander_collision(&self) -> Option<&str> {
        if self.bystanders.is_empty() {
            return None;
        }
        self.world.narrow_phase.contact_pairs().find_map(|p| {
            let ours = |h: &ColliderHandle| self.colliders_a.contains(h) || self.colliders_b.contains(h);
            let (other, mine) = (p.collider1, p.collider2);
            let hit =
                |by: &ColliderHandle| self.bystanders.iter().find(|(_, cs)| cs.contains(by)).map(|(n, _)| n.as_str());
            let name = if ours(&mine) {
                hit(&other)
            } else if ours(&other) {
                hit(&mine)
            } else {
                None
            }?;
            touching(&self.world.colliders, p).then_some(name)
        })
    }

    /// The finger-probe contact pairs that touch now, each with its deepest contact now.
    pub(super) fn touching_grip_pairs(&self) -> impl Iterator<Item = (&ContactPair, &ContactManifold, &Contact)> {
        self.world.narrow_phase.contact_pairs().filter_map(|p| {
            let f1 = self.finger_colliders.contains(&p.collider1) && self.probe_colliders.contains(&p.collider2);
            let f2 = self.finger_colliders.contains(&p.collider2) && self.probe_colliders.contains(&p.collider1);
            if !(f1 || f2) {
                return None;
            }
            deepest_now(&self.world.colliders, p).filter(|(_, _, d)| *d <= TOUCH_M).map(|(m, c, _)| (p, m, c))
        })
    }

    /// Each touching finger-probe contact now, keyed by the collider pair (raw handle parts,
    /// for a deterministic order): the poses of the two colliders' bodies and the deepest
    /// contact point and normal (world).
    pub fn grip_contact_frames(&self) -> Vec<(ContactKey, ContactFrame)> {
        let mut out = Vec::new();
        for (p, m, contact) in self.touching_grip_pairs() {
            let (Some(c1), Some(c2)) = (self.world.colliders.get(p.collider1), self.world.colliders.get(p.collider2))
            else {
                continue;
            };
            let (Some(b1), Some(b2)) = (
                c1.parent().and_then(|h| self.world.bodies.get(h)),
                c2.parent().and_then(|h| self.world.bodies.get(h)),
            ) else {
                continue;
            };
            let at = pose_to_na(c1.position()) * nalgebra::Point3::from(super::convert::vec_to_na(contact.local_p1));
            let (a1, g1) = p.collider1.into_raw_parts();
            let (a2, g2) = p.collider2.into_raw_parts();
            out.push((
                (a1, g1, a2, g2),
                ContactFrame {
                    body1: pose_to_na(b1.position()),
                    body2: pose_to_na(b2.position()),
                    point: at,
                    normal: super::convert::vec_to_na(m.data.normal),
                },
            ));
        }
        out.sort_by_key(|a| a.0);
        out
    }

    /// Contact points and impulses between fingers and probe (world, m; N s).
    pub fn grip_contacts(&self) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let mut out = Vec::new();
        for (p, _, contact) in self.touching_grip_pairs() {
            if let Some(c) = self.world.colliders.get(p.collider1) {
                let pose = pose_to_na(c.position());
                let imp = super::convert::vec_to_na(p.total_impulse());
                let local = super::convert::vec_to_na(contact.local_p1);
                out.push(((pose * nalgebra::Point3::from(local)).coords, imp));
            }
        }
        out
    }
}

/// Separation (m) under which two colliders count as touching. Rapier's solver contacts
/// include speculative ones centimetres apart, so "has an active contact" is no touch test.
pub const TOUCH_M: f64 = 2e-4;

pub(super) fn touching(colliders: &ColliderSet, p: &ContactPair) -> bool {
    deepest_now(colliders, p).is_some_and(|(_, _, d)| d <= TOUCH_M)
}

/// A contact's separation now (m, negative when the shapes overlap): its two points carried
/// by the colliders' poses now, along the manifold's normal. Equal to the narrow phase's
/// `dist` when the pair was updated this step; a recycled pair's `dist` is as old as its
/// last full update.
pub(crate) fn contact_dist_now(
    colliders: &ColliderSet,
    p: &ContactPair,
    m: &ContactManifold,
    c: &Contact,
) -> Option<f64> {
    let (c1, c2) = (colliders.get(p.collider1)?, colliders.get(p.collider2)?);
    let sub = m.subshape_poses.as_deref();
    let pose1 = pose_to_na(c1.position()) * sub.and_then(|s| s.pos1).map_or(Isometry3::identity(), |q| pose_to_na(&q));
    let pose2 = pose_to_na(c2.position()) * sub.and_then(|s| s.pos2).map_or(Isometry3::identity(), |q| pose_to_na(&q));
    let p1 = pose1 * nalgebra::Point3::from(super::convert::vec_to_na(c.local_p1));
    let p2 = pose2 * nalgebra::Point3::from(super::convert::vec_to_na(c.local_p2));
    let n1 = pose1.rotation * super::convert::vec_to_na(m.local_n1);
    Some((p2 - p1).dot(&n1))
}

/// The pair's deepest contact now: its manifold, the contact and its separation now (m).
pub(super) fn deepest_now<'a>(
    colliders: &ColliderSet,
    p: &'a ContactPair,
) -> Option<(&'a ContactManifold, &'a Contact, f64)> {
    let mut best: Option<(&ContactManifold, &Contact, f64)> = None;
    for m in p.manifolds() {
        for c in &m.points {
            if let Some(d) = contact_dist_now(colliders, p, m, c)
                && best.is_none_or(|b| d < b.2)
            {
                best = Some((m, c, d));
            }
        }
    }
    best
}
