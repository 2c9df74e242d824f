//! Clasps found in joint streams: each robot's joint positions over time, from a ROS 2 bag's
//! `sensor_msgs/msg/JointState` topics (MCAP, CDR) or a timestamped CSV log, turned into the
//! readings `calibrate` takes: one row per clasp, the mean over the window in which both
//! robots stood still (and, where asked, the gripper was closed).
//!
//! The criterion: a robot stands still over a window when every one of its chain joints
//! ranges over at most `still_rad` (revolute, rad) or `still_m` (prismatic, m) within any
//! `dwell_s` of it; a clasp is a maximal window of at least `dwell_s` in which both robots
//! stand still and the gripper condition holds at every sample.

pub mod cdr;
mod files;
mod find;

pub use files::{bag_files, read_bag, read_log, write_bag};
pub use find::{Found, NOISE_RANGE_K, StillCriterion, find_clasps, readings_of};

use std::path::PathBuf;

/// Why no readings came out of the streams.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum StreamError {
    /// The file could not be read or is not what it claims to be.
    #[error("{}: {message}", path.display())]
    File {
        /// The bag or log.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A named topic is not in the bag (or holds another message type).
    #[error("{}: topic `{topic}` {message}", path.display())]
    Topic {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong (with the topics found).
        message: String,
    },
    /// A joint of a robot's chain is in none of its stream's messages.
    #[error("robot {robot}: joint `{joint}` is not in its stream (the stream names {found}){hint}")]
    JointMissing {
        /// `a` or `b`.
        robot: String,
        /// The chain joint.
        joint: String,
        /// The joint names the stream carries.
        found: String,
        /// How to map it.
        hint: String,
    },
    /// A stream's time goes backwards.
    #[error("{source_name}: time goes backwards at sample {index} ({t_s} s after {previous_s} s)")]
    TimeBackwards {
        /// The topic or the log file.
        source_name: String,
        /// 0-based sample.
        index: usize,
        /// Its time (s).
        t_s: f64,
        /// The time before it (s).
        previous_s: f64,
    },
    /// Fewer clasps than a calibration needs.
    #[error("{found} clasps found, at least {needed} needed ({why})")]
    TooFew {
        /// Found.
        found: usize,
        /// Needed.
        needed: usize,
        /// The criterion, and what the streams held.
        why: String,
    },
    /// A bad flag value.
    #[error("{0}")]
    Flag(String),
}

/// One robot's stream: all joint names it carries and, per sample, the time and the value of
/// each (NaN where a message did not carry it).
#[derive(Debug, Clone, Default)]
pub struct Stream {
    /// Where it came from (topic or file), for messages.
    pub source: String,
    /// Joint names as carried (after `--map`).
    pub names: Vec<String>,
    /// Samples: time (s) and values in `names` order.
    pub samples: Vec<(f64, Vec<f64>)>,
}

impl Stream {
    /// The columns of `names`, adding the names not carried so far (NaN in earlier samples).
    fn columns_of(&mut self, names: &[String]) -> Vec<usize> {
        names
            .iter()
            .map(|n| match self.names.iter().position(|x| x == n) {
                Some(k) => k,
                None => {
                    self.names.push(n.clone());
                    for (_, s) in &mut self.samples {
                        s.push(f64::NAN);
                    }
                    self.names.len() - 1
                }
            })
            .collect()
    }

    /// One sample: `values[i]` in column `cols[i]` (from [`Stream::columns_of`]).
    fn push_columns(&mut self, t: f64, cols: &[usize], values: &[f64]) -> Result<(), StreamError> {
        if let Some((prev, _)) = self.samples.last()
            && t < *prev
        {
            return Err(StreamError::TimeBackwards {
                source_name: self.source.clone(),
                index: self.samples.len(),
                t_s: t,
                previous_s: *prev,
            });
        }
        let mut row = vec![f64::NAN; self.names.len()];
        for (&k, v) in cols.iter().zip(values) {
            row[k] = *v;
        }
        self.samples.push((t, row));
        Ok(())
    }

    fn push(&mut self, t: f64, names: &[String], values: &[f64]) -> Result<(), StreamError> {
        let cols = self.columns_of(names);
        self.push_columns(t, &cols, values)
    }
}

/// A gripper condition: `ROBOT.JOINT<VALUE` or `ROBOT.JOINT>VALUE` (the joint's units).
#[derive(Debug, Clone, PartialEq)]
pub struct GripperCondition {
    /// `a` or `b`.
    pub robot: String,
    /// The joint (as the stream names it, after `--map`).
    pub joint: String,
    /// True for `>`.
    pub above: bool,
    /// The threshold.
    pub value: f64,
}

impl std::str::FromStr for GripperCondition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (lhs, above, rhs) = if let Some((l, r)) = s.split_once('<') {
            (l, false, r)
        } else if let Some((l, r)) = s.split_once('>') {
            (l, true, r)
        } else {
            return Err(format!("`{s}`: expected ROBOT.JOINT<VALUE or ROBOT.JOINT>VALUE"));
        };
        let (robot, joint) =
            lhs.trim().split_once('.').ok_or_else(|| format!("`{s}`: the joint is named ROBOT.JOINT (a.x or b.x)"))?;
        if robot != "a" && robot != "b" {
            return Err(format!("`{s}`: the robot is `a` or `b`, got `{robot}`"));
        }
        let value: f64 = rhs
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| format!("`{s}`: `{rhs}` is not a number"))?;
        Ok(GripperCondition { robot: robot.into(), joint: joint.trim().into(), above, value })
    }
}

/// How clasps are found.
#[derive(Debug, Clone)]
pub struct FindSettings {
    /// The shortest still window that counts as a clasp (s).
    pub dwell_s: f64,
    /// The most a revolute joint may range over a dwell while still (rad).
    pub still_rad: f64,
    /// The most a prismatic joint may range over a dwell while still (m).
    pub still_m: f64,
    /// The gripper's closed condition, if any.
    pub gripper: Option<GripperCondition>,
    /// Fewest clasps accepted.
    pub min_clasps: usize,
}

impl Default for FindSettings {
    fn default() -> Self {
        FindSettings { dwell_s: 0.2, still_rad: 2e-4, still_m: 2e-4, gripper: None, min_clasps: 4 }
    }
}

/// One clasp found: its window and the readings averaged over it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FoundClasp {
    /// Clasp id (1, 2, ...).
    pub clasp: String,
    /// Window start and end (s).
    pub t_start_s: f64,
    /// Window end (s).
    pub t_end_s: f64,
    /// Samples of A and of B averaged.
    pub samples: (usize, usize),
    /// The largest range of one chain joint over the window, A's and B's (rad or m).
    pub spread: (f64, f64),
    /// A's readings (chain order).
    pub q_a: Vec<f64>,
    /// B's readings (chain order).
    pub q_b: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::files::*;
    use super::find::*;
    use super::*;
    use rand::SeedableRng as _;
    use rand_distr::Distribution as _;

    fn stream(rate_hz: f64, q: impl Fn(f64) -> f64, sd: f64, seed: u64) -> Stream {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let noise = rand_distr::Normal::new(0.0, sd).unwrap();
        let mut s = Stream { source: "test".into(), names: vec!["j".into()], samples: Vec::new() };
        for i in 0..(20.0 * rate_hz) as usize {
            let t = i as f64 / rate_hz;
            s.samples.push((t, vec![q(t) + noise.sample(&mut rng)]));
        }
        s
    }

    /// Moves 1.5 s of every 2 s (a cosine ramp of 0.3 rad), still 0.5 s.
    fn moves(t: f64) -> f64 {
        let (k, p) = ((t / 2.0).floor(), t % 2.0);
        let s = if p < 1.5 { 0.5 - 0.5 * (std::f64::consts::PI * p / 1.5).cos() } else { 1.0 };
        0.3 * (k + s)
    }

    #[test]
    fn a_split_bag_reads_in_its_split_order() {
        let dir = std::env::temp_dir().join(format!("handclasp-split-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for k in [10, 2, 0, 1] {
            std::fs::write(dir.join(format!("cell_{k}.mcap")), b"").unwrap();
        }
        std::fs::write(dir.join("metadata.yaml"), b"").unwrap();
        let files = bag_files(&dir).unwrap();
        let names: Vec<_> = files.iter().map(|p| p.file_name().unwrap().to_str().unwrap().to_string()).collect();
        assert_eq!(names, ["cell_0.mcap", "cell_1.mcap", "cell_2.mcap", "cell_10.mcap"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_noise_is_judged_where_the_joint_stands_not_where_it_moves() {
        // white noise on a joint that moves three quarters of the time: the estimate within
        // 25 % of the truth (the 10th percentile of block sds of 50 steps runs about 10 %
        // low), at 500 and at 50 Hz, over 5 seeds each
        for (rate, sd) in [(500.0, 1e-4), (500.0, 1e-5), (50.0, 1e-4)] {
            for seed in 0..5 {
                let s = stream(rate, moves, sd, seed);
                let est = noise_sd(&s, 0, (rate * 0.1) as usize);
                assert!((est / sd - 1.0).abs() < 0.25, "{rate} Hz, sd {sd}: estimated {est}");
            }
        }
        // no noise at all: 0 (the moving blocks' steps vary with the ramp, the still ones not)
        let s = stream(500.0, moves, 0.0, 0);
        assert_eq!(noise_sd(&s, 0, 50), 0.0);
    }

    #[test]
    fn a_noisy_still_joint_stands_still_as_its_noise_allows() {
        // sd 1e-4 rad: ranges over 0.5 s at 500 Hz of about 6e-4, three times the 2e-4 the
        // default tolerance allows; raised to 10 sd, each of the 10 still spans is one window
        for seed in 0..5 {
            let s = stream(500.0, moves, 1e-4, seed);
            let sd = noise_sd(&s, 0, 50);
            assert!(still_windows(&s, &[0], &[2e-4], 0.2).len() < 10);
            let w = still_windows(&s, &[0], &[NOISE_RANGE_K * sd], 0.2);
            assert_eq!(w.len(), 10, "seed {seed}: {w:?}");
            // each within its still span (1.5 to 2.0 s of every 2 s), give or take the
            // ramp's last and first 0.1 s, where it moves less than the tolerance
            for (t0, t1) in w {
                let p0 = t0 % 2.0;
                assert!(p0 > 1.35 && (t1 - t0) > 0.4 && (t1 - t0) < 0.8, "{t0} {t1}");
            }
        }
    }
}
