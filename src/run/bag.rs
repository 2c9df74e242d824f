//! `run --bag`: both robots' joint states as a ROS 2 driver publishes them, for the whole run.

use rand::SeedableRng as _;
use rand_chacha::ChaCha8Rng;

use crate::sim::{Cell, Observer, Which};

/// The controllers' publishing rate (Hz): a UR's RTDE and a KUKA RSI cycle run at 250-500 Hz.
pub const JOINT_STATE_RATE_HZ: f64 = 250.0;

/// Samples each robot's `sensor_msgs/msg/JointState` at [`JOINT_STATE_RATE_HZ`]: the chain
/// joints as the encoders read them (the scene's encoder model, with noise of its own seed, so
/// that the run's readings are the same with or without a bag), B's fingers as their joints
/// stand.
pub struct JointStateLog {
    next_s: f64,
    rng: ChaCha8Rng,
    sensors: crate::scene::Sensors,
    /// (time ns, robot 0 or 1, names, positions), in time order.
    pub samples: Vec<(u64, usize, Vec<String>, Vec<f64>)>,
}

impl JointStateLog {
    /// A log for a run of these settings.
    pub fn new(settings: &super::RunSettings) -> JointStateLog {
        JointStateLog {
            next_s: 0.0,
            rng: ChaCha8Rng::seed_from_u64(settings.sim.seed ^ 0x0BA6_0F57_47E5),
            sensors: settings.sim.sensors.clone(),
            samples: Vec::new(),
        }
    }
}

impl Observer for JointStateLog {
    fn step(&mut self, cell: &Cell) {
        if cell.time_s() + 1e-12 < self.next_s {
            return;
        }
        self.next_s += 1.0 / JOINT_STATE_RATE_HZ;
        let t_ns = (cell.time_s() * 1e9).round() as u64;
        for (k, which, robot) in [(0, Which::A, cell.a()), (1, Which::B, cell.b())] {
            let mut names: Vec<String> = robot.nominal.chain.joints().iter().map(|j| j.name.clone()).collect();
            let mut q = cell.read_encoders(which, &self.sensors, &mut self.rng);
            for f in robot.fingers() {
                names.push(f.name.clone());
                q.push(robot.sim.coord(cell.physics(), &f.dof));
            }
            self.samples.push((t_ns, k, names, q));
        }
    }
}

/// Observers at once.
pub struct Tee<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Tee<'_> {
    fn step(&mut self, cell: &Cell) {
        for o in &mut self.0 {
            o.step(cell);
        }
    }
    fn event(&mut self, cell: &Cell, event: &crate::sim::Event) {
        for o in &mut self.0 {
            o.event(cell, event);
        }
    }
    fn wants_judgement(&self) -> bool {
        self.0.iter().any(|o| o.wants_judgement())
    }
}
