//! The robots' controllers: joint servos with gravity feed-forward, the soft float (joint
//! gains scaled, or a Cartesian spring at the clasp centre applied as joint couples), the
//! gripper's fingers, and the loads of a disturbance. Their state is the simulator's own; the
//! rest of the crate reads it and commands it through these methods.
//!
//! Controllers are joint-space PD motors (`MotorModel::ForceBased`, N m/rad) in encoder
//! coordinates: the controller commands `theta` and the motor drives the physical joint to
//! `theta - zero_offset`, bounded by the URDF effort. Gravity compensation, when on, is a
//! feed-forward torque applied as a shift of the motor target (`tau / k`), computed from the
//! nominal model's masses as a real controller would.

use nalgebra::Vector3;
use rapier3d::prelude::*;

use super::cell::{Cell, Which};
use super::convert::{pose_to_na, vec_to_glam};
use super::robot::{CartesianFloat, Finger, Robot};
use crate::scene::{GravityCompensation, Pushed, SoftFloat, SoftFloatJoints};

impl Robot {
    /// The joint command (encoder coordinates, rad).
    pub fn command(&self) -> &[f64] {
        &self.command
    }

    /// Commands the joints to `q` moving at `v` (encoder coordinates).
    pub fn command_joints(&mut self, q: Vec<f64>, v: Vec<f64>) {
        self.command = q;
        self.command_vel = v;
    }

    /// Commands the joints to `q`, the velocity command as it is (a bumpless switch).
    pub fn set_command(&mut self, q: &[f64]) {
        self.command.clear();
        self.command.extend_from_slice(q);
    }

    /// Ends a move: the joints hold their command, at rest.
    pub fn stop_joints(&mut self) {
        self.command_vel.iter_mut().for_each(|v| *v = 0.0);
    }

    /// The fingers (B's gripper), read only.
    pub fn fingers(&self) -> &[Finger] {
        &self.fingers
    }

    /// Sends every finger to `q` (m) at rest, ending a grip.
    pub fn fingers_to(&mut self, q: f64) {
        self.grip_force_n = None;
        for f in &mut self.fingers {
            f.target = q;
            f.target_vel = 0.0;
        }
    }

    /// Finger `i`'s position target (m) and velocity (m/s) while it closes.
    pub fn finger_target(&mut self, i: usize, q: f64, v: f64) {
        if let Some(f) = self.fingers.get_mut(i) {
            f.target = q;
            f.target_vel = v;
        }
    }

    /// From now the closed fingers squeeze with `force` (N) each and are held at their mean.
    pub fn grip(&mut self, force: f64) {
        self.grip_force_n = Some(force);
    }

    /// The grip force while closed (N).
    pub fn grip_force_n(&self) -> Option<f64> {
        self.grip_force_n
    }

    /// The joint torques the Cartesian float last applied (N m), chain order.
    pub fn float_torques(&self) -> &[f64] {
        &self.float_torques
    }
}

impl Finger {
    /// The position target last applied (m).
    pub fn applied_target(&self) -> f64 {
        self.applied_target
    }
}

impl Robot {
    /// The Cartesian float's joint torques at encoder-side joint values `q`:
    /// `tau = J^T (K_t (p_ref - p); K_r θ)`, with the stiffness diagonal in the TCP's frame and
    /// `θ` the rotation vector from the current to the reference orientation (base frame).
    pub(super) fn cartesian_torques(&self, f: &CartesianFloat, q: &[f64]) -> Vec<f64> {
        let chain = &self.nominal.chain;
        let x = chain.base_from_tip(q);
        let r = x.rotation;
        let stiff = |k: &Vector3<f64>, v: Vector3<f64>| r * k.component_mul(&(r.inverse() * v));
        let force = stiff(&f.translation_n_per_m, f.base_from_reference.translation.vector - x.translation.vector);
        let moment = stiff(&f.rotation_nm_per_rad, (f.base_from_reference.rotation * r.inverse()).scaled_axis());
        let wrench = nalgebra::Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        (chain.jacobian(q).transpose() * wrench).iter().copied().collect()
    }
}

impl Cell {
    /// Sets B's soft-float mode on or off. The Cartesian float holds B's TCP at the pose
    /// its command reaches through the nominal model.
    pub fn set_soft_float(&mut self, ctl: &crate::scene::Controller, on: bool) {
        let n = self.b.command.len();
        let first = match (ctl.soft_float, ctl.soft_float_joints) {
            (SoftFloat::Cartesian { .. }, _) => n,
            (SoftFloat::Joint, SoftFloatJoints::Wrist) => n.saturating_sub(3),
            (SoftFloat::Joint, SoftFloatJoints::All) => 0,
        };
        for (i, s) in self.b.gain_scale.iter_mut().enumerate() {
            *s = if on && i >= first { (ctl.soft_float_scale, ctl.soft_float_damping_scale) } else { (1.0, 1.0) };
        }
        self.b.cartesian = match ctl.soft_float {
            SoftFloat::Cartesian { translation_n_per_m, rotation_nm_per_rad } if on => Some(CartesianFloat {
                base_from_reference: self.b.nominal.chain.base_from_tip(&self.b.command),
                translation_n_per_m,
                rotation_nm_per_rad,
                damping: self.damping * ctl.soft_float_damping_scale,
            }),
            _ => None,
        };
        self.b.gravity_ff = match ctl.gravity_compensation {
            GravityCompensation::Always => true,
            GravityCompensation::SoftFloat => on,
            GravityCompensation::Never => false,
        };
    }

    /// The load acting now (body, world force N, torque N m), if any.
    pub fn load(&self) -> Option<(Pushed, Vector3<f64>, Vector3<f64>)> {
        self.load
    }

    /// Sets the load (world force in N at the tool centre, torque in N m) on B's gripper or
    /// A's probe from the next step on, replacing the last; `None` removes it.
    pub fn set_load(&mut self, load: Option<(Pushed, Vector3<f64>, Vector3<f64>)>) {
        self.load = load;
    }

    /// The external forces of the next step, all set anew (Rapier keeps user forces until
    /// they are reset): the load, and the joint torques of the Cartesian float (gravity
    /// compensation plus the spring), each as a couple on its joint's child and parent
    /// bodies, which is a generalised force on that joint alone.
    pub(super) fn apply_forces(&mut self) {
        for (which, robot) in [(Pushed::Probe, &self.a), (Pushed::Gripper, &self.b)] {
            let couples = robot.cartesian.as_ref().map(|_| &robot.float_torques);
            let active = couples.is_some() || self.load.is_some_and(|l| l.0 == which) || robot.grip_force_n.is_some();
            if !active && !robot.forced {
                continue;
            }
            for h in robot.sim.bodies.values() {
                if let Some(b) = self.world.bodies.get_mut(*h) {
                    b.reset_forces(false);
                    b.reset_torques(false);
                }
            }
            if let Some(tau) = couples {
                for ((child, parent, axis), t) in robot.joint_bodies.iter().zip(tau) {
                    let Some(rot) = self.world.bodies.get(*child).map(|b| pose_to_na(b.position()).rotation) else {
                        continue;
                    };
                    let torque = vec_to_glam(&(rot * axis * *t));
                    if let Some(b) = self.world.bodies.get_mut(*child) {
                        b.add_torque(torque, true);
                    }
                    if let Some(b) = self.world.bodies.get_mut(*parent) {
                        b.add_torque(-torque, true);
                    }
                }
            }
            if let Some(grip) = robot.grip_force_n {
                for f in &robot.fingers {
                    let (finger, palm, axis) = f.bodies;
                    let Some((rot, com)) =
                        self.world.bodies.get(finger).map(|b| (b.position().rotation, b.center_of_mass()))
                    else {
                        continue;
                    };
                    let force = rot * vec_to_glam(&(axis * grip.min(f.max_force)));
                    if let Some(b) = self.world.bodies.get_mut(finger) {
                        b.add_force_at_point(force, com, true);
                    }
                    if let Some(b) = self.world.bodies.get_mut(palm) {
                        b.add_force_at_point(-force, com, true);
                    }
                }
            }
            if let Some((_, force, torque)) = self.load.filter(|l| l.0 == which) {
                let (link, off) = &robot.tcp_body;
                let Some(&h) = robot.sim.bodies.get(link) else { continue };
                // the tool centre moves: the point of application is looked up every step
                // invariant: the TCP's body exists (`body_of` at construction)
                let tcp = robot.sim.link_pose(&self.world, link).expect("the TCP's body exists") * off;
                if let Some(b) = self.world.bodies.get_mut(h) {
                    b.add_force_at_point(vec_to_glam(&force), vec_to_glam(&tcp.translation.vector), true);
                    b.add_torque(vec_to_glam(&torque), true);
                }
            }
        }
        let forced = |w: Pushed, r: &Robot| {
            r.cartesian.is_some() || self.load.is_some_and(|l| l.0 == w) || r.grip_force_n.is_some()
        };
        self.a.forced = forced(Pushed::Probe, &self.a);
        self.b.forced = forced(Pushed::Gripper, &self.b);
    }

    /// Pushes the commands of both robots into the joint motors. Under the Cartesian float a
    /// joint's motor is a pure damper, and the float's torque plus gravity (at the joint values
    /// the encoders see now, clamped to the joint's effort) is an external couple.
    pub fn apply_motors(&mut self) {
        for which in [Which::A, Which::B] {
            let robot = self.robot(which);
            let g_base = robot.sim.world_from_base.rotation.inverse() * self.gravity;
            let q_now = robot.cartesian.as_ref().map(|_| robot.q_encoder(&self.world));
            let tau = if robot.gravity_ff {
                robot.gravity_torques(q_now.as_deref().unwrap_or(&robot.command), &g_base)
            } else {
                vec![0.0; robot.command.len()]
            };
            let float = match (&robot.cartesian, &q_now) {
                (Some(f), Some(q)) => Some((robot.cartesian_torques(f, q), f.damping)),
                _ => None,
            };
            let mut settings = Vec::new();
            for (i, d) in robot.sim.chain_dofs.iter().enumerate() {
                let effort = robot.nominal.chain.joints()[i].effort;
                let axis = d.joint_axis();
                match &float {
                    Some((_, c)) => {
                        // the torque itself is applied as a couple (`apply_forces`): a target
                        // velocity of tau / c would leave part of it to the solver's iterations
                        settings.push((*d, axis, 0.0, 0.0, 0.0, *c, effort));
                    }
                    None => {
                        let k = self.stiffness * robot.gain_scale[i].0;
                        let c = self.damping * robot.gain_scale[i].1;
                        let target = robot.command[i] - robot.zero_offsets[i] + tau[i] / k;
                        settings.push((*d, axis, target, robot.command_vel[i], k, c, effort));
                    }
                }
            }
            let finger_q: Vec<f64> = robot.fingers.iter().map(|f| robot.sim.coord(&self.world, &f.dof)).collect();
            let closed_at = robot.grip_force_n.map(|_| finger_q.iter().sum::<f64>() / finger_q.len().max(1) as f64);
            for f in &robot.fingers {
                settings.push((
                    f.dof,
                    f.dof.joint_axis(),
                    closed_at.unwrap_or(f.target),
                    if closed_at.is_some() { 0.0 } else { f.target_vel },
                    if closed_at.is_some() { f.sync.0 } else { f.stiffness },
                    if closed_at.is_some() { f.sync.1 } else { f.damping },
                    f.max_force,
                ));
            }
            let efforts: Vec<f64> = robot.nominal.chain.joints().iter().map(|j| j.effort).collect();
            let float_torques = float.map(|(t, _)| {
                t.iter()
                    .zip(&tau)
                    .zip(&efforts)
                    .map(|((a, b), e)| if *e > 0.0 { (a + b).clamp(-e, *e) } else { a + b })
                    .collect()
            });
            for (d, axis, target, vel, k, c, max) in settings {
                if let Some((mb, link)) = self.world.multibody_joints.get_mut(d.handle)
                    && let Some(l) = mb.link_mut(link)
                {
                    let data = &mut l.joint.data;
                    data.set_motor_model(axis, MotorModel::ForceBased);
                    data.set_motor(axis, target as Real, vel as Real, k as Real, c as Real);
                    data.set_motor_max_force(axis, if max > 0.0 { max as Real } else { Real::MAX });
                }
            }
            let robot = self.robot_mut(which);
            if let Some(t) = closed_at {
                robot.fingers.iter_mut().for_each(|f| f.applied_target = t);
            } else {
                robot.fingers.iter_mut().for_each(|f| f.applied_target = f.target);
            }
            robot.float_torques = float_torques.unwrap_or_else(|| vec![0.0; robot.command.len()]);
        }
    }
}
