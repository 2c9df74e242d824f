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

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::data::{ClaspReading, JointReadings};
use crate::kinematics::{JointKind, RobotModel};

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

/// The chain's joints' columns in a stream: by exact name, else by a common prefix stripped
/// (said in the returned note).
fn columns(robot: &str, model: &RobotModel, s: &Stream) -> Result<(Vec<usize>, Option<String>), StreamError> {
    let joints: Vec<&str> = model.chain.joints().iter().map(|j| j.name.as_str()).collect();
    if let Some(cols) = joints.iter().map(|j| s.names.iter().position(|n| n == j)).collect::<Option<Vec<_>>>() {
        return Ok((cols, None));
    }
    // a driver's prefix: every chain joint found as PREFIX + name, with one PREFIX for all
    let prefix = s.names.iter().find_map(|n| n.strip_suffix(joints[0]).map(str::to_string));
    if let Some(p) = prefix
        && let Some(cols) =
            joints.iter().map(|j| s.names.iter().position(|n| *n == format!("{p}{j}"))).collect::<Option<Vec<_>>>()
    {
        return Ok((cols, Some(format!("robot {robot}: the stream's joint names carry the prefix `{p}`, stripped"))));
    }
    let missing = joints.iter().find(|j| !s.names.iter().any(|n| n == *j)).copied().unwrap_or(joints[0]);
    Err(StreamError::JointMissing {
        robot: robot.into(),
        joint: missing.into(),
        found: if s.names.is_empty() { "nothing".into() } else { s.names.join(", ") },
        hint: format!("; name it with --map {robot}.STREAM_NAME={missing}"),
    })
}

/// How many estimated noise standard deviations a still joint may range over: the range of
/// white noise of sd `s` exceeds `10 s` only where one sample strays 5 sd from the mean, about
/// 6e-7 of samples (under 1e-3 over a 1 s window at 500 Hz).
pub const NOISE_RANGE_K: f64 = 10.0;

/// One joint's stillness criterion: its noise as estimated from the stream and the range
/// allowed over a still window (the larger of the given tolerance and [`NOISE_RANGE_K`] x the
/// noise).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StillCriterion {
    /// The chain joint.
    pub joint: String,
    /// The noise sd estimated from the quietest stretches of the stream (rad or m).
    pub noise_sd: f64,
    /// The range allowed over a still window (rad or m).
    pub tolerance: f64,
}

/// The clasps found in two streams, with how stillness was judged.
#[derive(Debug, Clone)]
pub struct Found {
    /// The clasps, in time order.
    pub clasps: Vec<FoundClasp>,
    /// What was assumed on the way (prefixes stripped, tolerances raised for noise).
    pub notes: Vec<String>,
    /// Each robot's chain joints' stillness criteria, A's and B's.
    pub still: (Vec<StillCriterion>, Vec<StillCriterion>),
}

/// A column's noise sd, a first estimate: over blocks of `block` samples, the sd of the sample-to-sample steps
/// about their block mean (a constant velocity drops out), / sqrt 2; the 10th percentile over
/// the blocks, so that the still stretches (at least the clasps, and whatever the robots stand)
/// judge it and the moving ones, whose steps vary, do not. 0 for a quantised still joint.
fn noise_sd(s: &Stream, col: usize, block: usize) -> f64 {
    let block = block.max(8);
    let mut sds: Vec<f64> = s
        .samples
        .chunks_exact(block)
        .filter_map(|b| {
            let steps: Vec<f64> = b.windows(2).map(|w| w[1].1[col] - w[0].1[col]).collect();
            if !steps.iter().all(|d| d.is_finite()) {
                return None;
            }
            let m = steps.iter().sum::<f64>() / steps.len() as f64;
            let var = steps.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (steps.len() - 1) as f64;
            Some((var / 2.0).sqrt())
        })
        .collect();
    if sds.is_empty() {
        return 0.0;
    }
    sds.sort_by(f64::total_cmp);
    sds[(sds.len() - 1) / 10]
}

/// Each column's noise sd pooled over still windows: the samples' spread about each window's
/// mean, with one degree of freedom per window spent on the mean. `None` where the windows
/// hold too few samples (fewer than 10 degrees of freedom).
fn pooled_sd(s: &Stream, cols: &[usize], windows: &[(f64, f64)]) -> Vec<Option<f64>> {
    let mut sum = vec![0.0; cols.len()];
    let mut dof = 0usize;
    for &(t0, t1) in windows {
        let (i0, i1) = (s.samples.partition_point(|(t, _)| *t < t0), s.samples.partition_point(|(t, _)| *t <= t1));
        let rows = &s.samples[i0..i1];
        if rows.len() < 2 {
            continue;
        }
        dof += rows.len() - 1;
        for (k, &c) in cols.iter().enumerate() {
            let m = rows.iter().map(|r| r.1[c]).sum::<f64>() / rows.len() as f64;
            sum[k] += rows.iter().map(|r| (r.1[c] - m).powi(2)).sum::<f64>();
        }
    }
    sum.iter().map(|v| (dof >= 10).then(|| (v / dof as f64).sqrt())).collect()
}

/// The windows (start, end) in which every point lies in some `dwell`-long run of samples
/// over which each chosen column ranges within its tolerance.
fn still_windows(s: &Stream, cols: &[usize], tol: &[f64], dwell: f64) -> Vec<(f64, f64)> {
    use std::collections::VecDeque;
    let n = s.samples.len();
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut maxq: Vec<VecDeque<usize>> = vec![VecDeque::new(); cols.len()];
    let mut minq: Vec<VecDeque<usize>> = vec![VecDeque::new(); cols.len()];
    let mut start = 0;
    let v = |i: usize, c: usize| s.samples[i].1[c];
    for i in 0..n {
        for (k, &c) in cols.iter().enumerate() {
            while maxq[k].back().is_some_and(|&j| v(j, c) <= v(i, c)) {
                maxq[k].pop_back();
            }
            maxq[k].push_back(i);
            while minq[k].back().is_some_and(|&j| v(j, c) >= v(i, c)) {
                minq[k].pop_back();
            }
            minq[k].push_back(i);
        }
        // shrink the window from the left until every column is within its tolerance
        loop {
            let bad = cols.iter().enumerate().any(|(k, &c)| {
                let (hi, lo) = (v(maxq[k][0], c), v(minq[k][0], c));
                (hi - lo).is_nan() || hi - lo > tol[k]
            });
            if !bad || start == i {
                break;
            }
            start += 1;
            for k in 0..cols.len() {
                while maxq[k].front().is_some_and(|&j| j < start) {
                    maxq[k].pop_front();
                }
                while minq[k].front().is_some_and(|&j| j < start) {
                    minq[k].pop_front();
                }
            }
        }
        let (t0, t1) = (s.samples[start].0, s.samples[i].0);
        let finite = cols.iter().all(|&c| v(i, c).is_finite());
        if finite && t1 - t0 >= dwell {
            match out.last_mut() {
                Some(last) if t0 <= last.1 => last.1 = t1,
                _ => out.push((t0, t1)),
            }
        }
    }
    out
}

/// The windows in which a condition holds at every sample (between the first and the last
/// sample that meet it, broken where one does not).
fn condition_windows(s: &Stream, col: usize, cond: &GripperCondition) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for (t, row) in &s.samples {
        let x = row[col];
        let ok = if cond.above { x > cond.value } else { x < cond.value };
        match (&mut open, ok) {
            (Some(w), true) => w.1 = *t,
            (None, true) => open = Some((*t, *t)),
            (Some(_), false) => out.extend(open.take()),
            (None, false) => {}
        }
    }
    out.extend(open);
    out
}

fn intersect(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (lo, hi) = (a[i].0.max(b[j].0), a[i].1.min(b[j].1));
        if lo <= hi {
            out.push((lo, hi));
        }
        if a[i].1 < b[j].1 { i += 1 } else { j += 1 }
    }
    out
}

/// Finds the clasps in two robots' streams, through their models' chains. A joint's still
/// tolerance is the given one, raised to [`NOISE_RANGE_K`] x its noise where the stream is
/// noisier than that allows (said in the notes).
pub fn find_clasps(
    models: (&RobotModel, &RobotModel),
    streams: (&Stream, &Stream),
    settings: &FindSettings,
) -> Result<Found, StreamError> {
    if !(settings.dwell_s.is_finite() && settings.dwell_s > 0.0) {
        return Err(StreamError::Flag(format!(
            "--dwell-s must be a positive number of seconds, got {}",
            settings.dwell_s
        )));
    }
    for (flag, v) in [("--still-rad", settings.still_rad), ("--still-m", settings.still_m)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(StreamError::Flag(format!("{flag} must be a positive number, got {v}")));
        }
    }
    let mut notes = Vec::new();
    let mut per_robot = Vec::new();
    let mut still = Vec::new();
    for (robot, model, s) in [("a", models.0, streams.0), ("b", models.1, streams.1)] {
        if s.samples.is_empty() {
            return Err(StreamError::TooFew {
                found: 0,
                needed: settings.min_clasps,
                why: format!("{} holds no sample", s.source),
            });
        }
        let (cols, note) = columns(robot, model, s)?;
        notes.extend(note);
        // samples in half a dwell: a clasp holds at least one whole block
        let span = s.samples.last().map_or(0.0, |l| l.0) - s.samples[0].0;
        let rate = if span > 0.0 { (s.samples.len() - 1) as f64 / span } else { 0.0 };
        let block = (rate * settings.dwell_s / 2.0) as usize;
        let given: Vec<f64> = model
            .chain
            .joints()
            .iter()
            .map(|j| if j.kind == JointKind::Prismatic { settings.still_m } else { settings.still_rad })
            .collect();
        // the noise in two passes: first from the quietest blocks (biased low where a block
        // holds few samples, as at 30 Hz), then pooled over the still windows that criterion
        // finds (unbiased, with many degrees of freedom)
        let first: Vec<f64> = cols.iter().map(|&c| noise_sd(s, c, block)).collect();
        let tol: Vec<f64> = given.iter().zip(&first).map(|(g, sd)| g.max(NOISE_RANGE_K * sd)).collect();
        let pooled = pooled_sd(s, &cols, &still_windows(s, &cols, &tol, settings.dwell_s));
        let criteria: Vec<StillCriterion> = model
            .chain
            .joints()
            .iter()
            .zip(given.iter().zip(first.iter().zip(&pooled)))
            .map(|(j, (g, (first, pooled)))| {
                let noise_sd = pooled.unwrap_or(*first);
                StillCriterion { joint: j.name.clone(), noise_sd, tolerance: g.max(NOISE_RANGE_K * noise_sd) }
            })
            .collect();
        let given = |c: &StillCriterion| c.tolerance > NOISE_RANGE_K * c.noise_sd;
        if let Some(worst) = criteria.iter().filter(|c| !given(c)).max_by(|x, y| x.noise_sd.total_cmp(&y.noise_sd)) {
            notes.push(format!(
                "robot {robot}: the stream is noisy ({} at {:.2e} sd): a still joint may range over {NOISE_RANGE_K} \
                 x its noise, here up to {:.2e}, more than the given tolerance",
                worst.joint, worst.noise_sd, worst.tolerance
            ));
        }
        let tol: Vec<f64> = criteria.iter().map(|c| c.tolerance).collect();
        let windows = still_windows(s, &cols, &tol, settings.dwell_s);
        per_robot.push((cols, windows));
        still.push(criteria);
    }
    let mut windows = intersect(&per_robot[0].1, &per_robot[1].1);
    let mut gripper_note = String::new();
    if let Some(g) = &settings.gripper {
        let s = if g.robot == "a" { streams.0 } else { streams.1 };
        let col = s.names.iter().position(|n| *n == g.joint).ok_or_else(|| StreamError::JointMissing {
            robot: g.robot.clone(),
            joint: g.joint.clone(),
            found: s.names.join(", "),
            hint: " (the --gripper joint)".into(),
        })?;
        windows = intersect(&windows, &condition_windows(s, col, g));
        gripper_note = format!(", {}.{} {} {}", g.robot, g.joint, if g.above { ">" } else { "<" }, g.value);
    }
    windows.retain(|(t0, t1)| t1 - t0 >= settings.dwell_s);
    let mean_over = |s: &Stream, cols: &[usize], (t0, t1): (f64, f64)| -> (Vec<f64>, usize, f64) {
        // the samples are in time order
        let (i0, i1) = (s.samples.partition_point(|(t, _)| *t < t0), s.samples.partition_point(|(t, _)| *t <= t1));
        let rows: Vec<&Vec<f64>> = s.samples[i0..i1].iter().map(|(_, r)| r).collect();
        let n = rows.len().max(1) as f64;
        let mean: Vec<f64> = cols.iter().map(|&c| rows.iter().map(|r| r[c]).sum::<f64>() / n).collect();
        let spread = cols
            .iter()
            .map(|&c| {
                let (lo, hi) =
                    rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| (lo.min(r[c]), hi.max(r[c])));
                hi - lo
            })
            .fold(0.0, f64::max);
        (mean, rows.len(), spread)
    };
    let clasps: Vec<FoundClasp> = windows
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let (q_a, na, sa) = mean_over(streams.0, &per_robot[0].0, *w);
            let (q_b, nb, sb) = mean_over(streams.1, &per_robot[1].0, *w);
            FoundClasp {
                clasp: (k + 1).to_string(),
                t_start_s: w.0,
                t_end_s: w.1,
                samples: (na, nb),
                spread: (sa, sb),
                q_a,
                q_b,
            }
        })
        .filter(|c| c.samples.0 > 0 && c.samples.1 > 0 && c.q_a.iter().chain(&c.q_b).all(|v| v.is_finite()))
        .collect();
    if clasps.len() < settings.min_clasps {
        return Err(StreamError::TooFew {
            found: clasps.len(),
            needed: settings.min_clasps,
            why: format!(
                "both robots still for {} s within {} rad / {} m{gripper_note}; {} still windows of A, {} of B",
                settings.dwell_s,
                settings.still_rad,
                settings.still_m,
                per_robot[0].1.len(),
                per_robot[1].1.len()
            ),
        });
    }
    let b = still.pop().unwrap_or_default();
    let a = still.pop().unwrap_or_default();
    Ok(Found { clasps, notes, still: (a, b) })
}

/// The readings of the clasps found, for `write_readings`.
pub fn readings_of(clasps: &[FoundClasp]) -> JointReadings {
    JointReadings {
        clasps: clasps
            .iter()
            .map(|c| ClaspReading { id: c.clasp.clone(), line: 0, q_a: c.q_a.clone(), q_b: c.q_b.clone() })
            .collect(),
    }
}

/// Renames joints of a stream: `(robot, from, to)` entries for this robot.
fn map_names(names: &[String], map: &BTreeMap<String, String>) -> Vec<String> {
    names.iter().map(|n| map.get(n).cloned().unwrap_or_else(|| n.clone())).collect()
}

/// The MCAP files of a bag: the file itself, or in a bag folder as `ros2 bag record` writes
/// it (`metadata.yaml` beside `NAME_0.mcap`, `NAME_1.mcap`, ... when split), in their
/// split order. Other storage is named: rosbag2's SQLite (`.db3`) and ROS 1 bags.
pub fn bag_files(path: &Path) -> Result<Vec<PathBuf>, StreamError> {
    let file = |p: &Path, message: String| StreamError::File { path: p.to_path_buf(), message };
    let sqlite = "rosbag2's SQLite storage (.db3), not MCAP: record with `ros2 bag record -s mcap`, or convert \
                  with `ros2 bag convert`";
    if path.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| file(path, format!("cannot read the folder: {e}")))?;
        let mut mcap = Vec::new();
        let mut db3 = false;
        for e in entries {
            let p = e.map_err(|e| file(path, format!("cannot read the folder: {e}")))?.path();
            match p.extension().and_then(|x| x.to_str()) {
                Some("mcap") => mcap.push(p),
                Some("db3") => db3 = true,
                _ => {}
            }
        }
        if mcap.is_empty() {
            return Err(file(
                path,
                if db3 { format!("the bag folder holds {sqlite}") } else { "the folder holds no .mcap file".into() },
            ));
        }
        // split files end in _<index>: order by it, not by the name's text (_10 after _9)
        let index = |p: &PathBuf| {
            let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            stem.rsplit_once('_').and_then(|(_, k)| k.parse::<u64>().ok())
        };
        mcap.sort_by(|x, y| index(x).cmp(&index(y)).then_with(|| x.cmp(y)));
        return Ok(mcap);
    }
    let mut head = [0u8; 16];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .map_err(|e| file(path, format!("cannot read: {e}")))?;
    if head[..n].starts_with(b"SQLite format 3") {
        return Err(file(path, format!("this is {sqlite}")));
    }
    if head[..n].starts_with(b"#ROSBAG V") {
        return Err(file(
            path,
            "this is a ROS 1 bag: convert it to a ROS 2 MCAP bag (for example with the `rosbags-convert` tool)".into(),
        ));
    }
    Ok(vec![path.to_path_buf()])
}

/// Reads both robots' `sensor_msgs/msg/JointState` topics from an MCAP bag (`topics`: A's,
/// B's), a file or a bag folder ([`bag_files`]). Message times are the header stamps; `maps`
/// rename joints per robot.
pub fn read_bag(
    path: &Path,
    topics: (&str, &str),
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
) -> Result<(Stream, Stream), StreamError> {
    let files = bag_files(path)?;
    let mut out = (
        Stream { source: format!("{}:{}", path.display(), topics.0), ..Default::default() },
        Stream { source: format!("{}:{}", path.display(), topics.1), ..Default::default() },
    );
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for f in &files {
        read_mcap(f, topics, maps, &mut out, &mut seen)?;
    }
    for t in [topics.0, topics.1] {
        if !seen.contains_key(t) {
            let found: Vec<String> = seen.iter().map(|(t, s)| format!("{t} ({s})")).collect();
            return Err(StreamError::Topic {
                path: path.to_path_buf(),
                topic: t.into(),
                message: format!(
                    "is not in the bag (it holds {})",
                    if found.is_empty() { "no messages".into() } else { found.join(", ") }
                ),
            });
        }
    }
    Ok(out)
}

/// One MCAP file's messages of the two topics, appended to `out`; `seen` gathers topic ->
/// schema name.
fn read_mcap(
    path: &Path,
    topics: (&str, &str),
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
    out: &mut (Stream, Stream),
    seen: &mut BTreeMap<String, String>,
) -> Result<(), StreamError> {
    let file = |message: String| StreamError::File { path: path.to_path_buf(), message };
    let bytes = std::fs::read(path).map_err(|e| file(format!("cannot read: {e}")))?;
    // a recording that did not finish (a killed `ros2 bag record`, a full disk) has no closing
    // magic: its messages so far are not the whole bag
    if bytes.len() >= 8 && !bytes.ends_with(b"\x89MCAP0\r\n") {
        return Err(file(
            "the bag is cut short (it does not end with MCAP's closing magic): a recording that did not \
             finish; `mcap recover` (the MCAP CLI) rebuilds its readable part"
                .into(),
        ));
    }
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| file(format!("not an MCAP file: {e}")))?;
    // the channels checked, so that a message costs no more than its decoding
    let mut checked: std::collections::BTreeSet<u16> = std::collections::BTreeSet::new();
    // per topic: the last message's names, their columns in the stream, its positions
    #[derive(Default)]
    struct Buffers {
        names: Vec<String>,
        columns: Vec<usize>,
        positions: Vec<f64>,
    }
    let mut bufs = (Buffers::default(), Buffers::default());
    for m in stream {
        let m = m.map_err(|e| file(format!("a corrupt record: {e}")))?;
        let topic = m.channel.topic.as_str();
        let which = if topic == topics.0 {
            0
        } else if topic == topics.1 {
            1
        } else {
            if !seen.contains_key(topic) {
                seen.insert(topic.to_string(), m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone()));
            }
            continue;
        };
        if checked.insert(m.channel.id) {
            let schema = m.channel.schema.as_ref().map_or(String::new(), |s| s.name.clone());
            seen.insert(topic.to_string(), schema.clone());
            if schema != "sensor_msgs/msg/JointState" || m.channel.message_encoding != "cdr" {
                return Err(StreamError::Topic {
                    path: path.to_path_buf(),
                    topic: topic.into(),
                    message: format!(
                        "holds `{schema}` in `{}`, not sensor_msgs/msg/JointState in CDR",
                        m.channel.message_encoding
                    ),
                });
            }
        }
        let (s, map, buf) =
            if which == 0 { (&mut out.0, maps.0, &mut bufs.0) } else { (&mut out.1, maps.1, &mut bufs.1) };
        let (stamp_s, changed) = cdr::decode_joint_state_into(&m.data, &mut buf.names, &mut buf.positions)
            .map_err(|e| file(format!("topic `{topic}`, message {}: {e}", m.sequence)))?;
        if changed || buf.columns.len() != buf.names.len() {
            buf.columns = s.columns_of(&map_names(&buf.names, map));
        }
        s.push_columns(stamp_s, &buf.columns, &buf.positions)?;
    }
    Ok(())
}

/// Reads a timestamped CSV log: a time column (s) and `a.<joint>` / `b.<joint>` columns (after
/// `maps`); a row gives a robot a sample where its columns are filled (all empty: no sample of
/// that robot at that time, as in a merged export of two controllers); `deg` reads revolute columns in degrees (and
/// prismatic in mm) as the models' joints say.
pub fn read_log(
    path: &Path,
    time_column: &str,
    maps: (&BTreeMap<String, String>, &BTreeMap<String, String>),
    units_deg: Option<(&RobotModel, &RobotModel)>,
) -> Result<(Stream, Stream), StreamError> {
    let t = crate::data::read_csv(path)
        .map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
    let tcol = t.header.iter().position(|h| h == time_column).ok_or_else(|| StreamError::File {
        path: path.to_path_buf(),
        message: format!("no time column `{time_column}` (the header has {})", t.header.join(", ")),
    })?;
    let mut cols: [Vec<(usize, String)>; 2] = [Vec::new(), Vec::new()];
    for (i, h) in t.header.iter().enumerate() {
        for (k, prefix) in ["a.", "b."].iter().enumerate() {
            if let Some(name) = h.strip_prefix(prefix) {
                let m = if k == 0 { maps.0 } else { maps.1 };
                cols[k].push((i, m.get(name).cloned().unwrap_or_else(|| name.to_string())));
            }
        }
    }
    let scale = |k: usize, name: &str| -> f64 {
        let Some(models) = units_deg else { return 1.0 };
        let m = if k == 0 { models.0 } else { models.1 };
        match m.chain.joints().iter().find(|j| j.name == name) {
            Some(j) if j.kind == JointKind::Prismatic => 1e-3,
            Some(_) => 1f64.to_radians(),
            None => 1.0,
        }
    };
    let mut out = (
        Stream { source: path.display().to_string(), ..Default::default() },
        Stream { source: path.display().to_string(), ..Default::default() },
    );
    for row in &t.rows {
        let time =
            t.number(row, tcol).map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
        for (k, cols_k) in cols.iter().enumerate() {
            // a merged export of two controllers: a row carries one robot's sample, the other's
            // columns empty
            let empty = cols_k.iter().filter(|(c, _)| row.fields[*c].is_empty()).count();
            if empty == cols_k.len() {
                continue;
            }
            let names: Vec<String> = cols_k.iter().map(|(_, n)| n.clone()).collect();
            let values = cols_k
                .iter()
                .map(|(c, n)| t.number(row, *c).map(|v| v * scale(k, n)))
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|e| StreamError::File { path: path.to_path_buf(), message: e.to_string() })?;
            let s = if k == 0 { &mut out.0 } else { &mut out.1 };
            s.push(time, &names, &values).map_err(|e| match e {
                StreamError::TimeBackwards { t_s, previous_s, .. } => StreamError::File {
                    path: PathBuf::from(format!("{}:{}", path.display(), row.line)),
                    message: format!("time goes backwards ({t_s} s after {previous_s} s)"),
                },
                e => e,
            })?;
        }
    }
    Ok(out)
}

/// Writes both robots' joint states as a ROS 2 bag (MCAP, `sensor_msgs/msg/JointState` in
/// CDR): `samples` are (time ns, robot 0 or 1, names, positions), in time order; and
/// `static_frames` (parent, child, `parent_from_child`) once on `/tf_static` at time 0.
pub fn write_bag(
    path: &Path,
    topics: (&str, &str),
    samples: &[(u64, usize, Vec<String>, Vec<f64>)],
    static_frames: &[(String, String, nalgebra::Isometry3<f64>)],
) -> Result<(), crate::output::OutputError> {
    let fail = |m: String| crate::output::OutputError::Content { path: path.to_path_buf(), line: None, message: m };
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::Writer::new(&mut buf).map_err(|e| fail(e.to_string()))?;
        let schema = w
            .add_schema("sensor_msgs/msg/JointState", "ros2msg", cdr::JOINT_STATE_SCHEMA.as_bytes())
            .map_err(|e| fail(e.to_string()))?;
        let mut ids = Vec::new();
        for t in [topics.0, topics.1] {
            ids.push(w.add_channel(schema, t, "cdr", &BTreeMap::new()).map_err(|e| fail(e.to_string()))?);
        }
        if !static_frames.is_empty() {
            let tf = w
                .add_schema("tf2_msgs/msg/TFMessage", "ros2msg", cdr::TF_MESSAGE_SCHEMA.as_bytes())
                .map_err(|e| fail(e.to_string()))?;
            // latched, as a static transform publisher offers it
            let qos = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n  avoid_ros_namespace_conventions: false\n";
            let meta = BTreeMap::from([("offered_qos_profiles".to_string(), qos.to_string())]);
            let channel = w.add_channel(tf, "/tf_static", "cdr", &meta).map_err(|e| fail(e.to_string()))?;
            let transforms: Vec<(String, String, [f64; 3], [f64; 4])> = static_frames
                .iter()
                .map(|(p, c, x)| {
                    let q = crate::calib::forms::quaternion_wxyz(x);
                    (p.clone(), c.clone(), crate::calib::forms::translation_m(x), [q[1], q[2], q[3], q[0]])
                })
                .collect();
            let header =
                mcap::records::MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
            w.write_to_known_channel(&header, &cdr::encode_tf_message(0, &transforms))
                .map_err(|e| fail(e.to_string()))?;
        }
        for (seq, (t_ns, robot, names, q)) in samples.iter().enumerate() {
            let data = cdr::encode_joint_state(*t_ns, "", names, q);
            let header = mcap::records::MessageHeader {
                channel_id: ids[*robot],
                sequence: seq as u32,
                log_time: *t_ns,
                publish_time: *t_ns,
            };
            w.write_to_known_channel(&header, &data).map_err(|e| fail(e.to_string()))?;
        }
        w.finish().map_err(|e| fail(e.to_string()))?;
    }
    crate::output::write_atomic(path, buf.into_inner())
}

#[cfg(test)]
mod tests {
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
