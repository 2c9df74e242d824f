//! The robots' controllers: joint servos with gravity feed-forward, the soft float, and the
//! gripper's fingers. Their state is the simulator's own; the rest of the crate reads it and
//! commands it through these methods.

use super::cell::{Finger, Robot};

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
