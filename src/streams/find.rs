//! The clasps in the streams: each robot's still windows (every chain joint within its
//! tolerance, or 10 x its noise estimated from the stream), intersected with the other's and
//! with the gripper condition, each clasp the mean over its window.

use super::{FindSettings, FoundClasp, GripperCondition, Stream, StreamError};
use crate::data::{ClaspReading, JointReadings};
use crate::kinematics::{JointKind, RobotModel};

/// The chain's joints' columns in a stream: by exact name, else by a common prefix stripped
/// (said in the returned note).
pub(super) fn columns(
    robot: &str,
    model: &RobotModel,
    s: &Stream,
) -> Result<(Vec<usize>, Option<String>), StreamError> {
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
pub(super) fn noise_sd(s: &Stream, col: usize, block: usize) -> f64 {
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
pub(super) fn pooled_sd(s: &Stream, cols: &[usize], windows: &[(f64, f64)]) -> Vec<Option<f64>> {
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
pub(super) fn still_windows(s: &Stream, cols: &[usize], tol: &[f64], dwell: f64) -> Vec<(f64, f64)> {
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
pub(super) fn condition_windows(s: &Stream, col: usize, cond: &GripperCondition) -> Vec<(f64, f64)> {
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

pub(super) fn intersect(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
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
