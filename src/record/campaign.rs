//! A stress campaign's recording: its trials' errors as time series.

use rerun::RecordingStream;

use super::{STRESS, Sink, commit, discard, open};
use crate::output::OutputError;

/// Records a stress campaign as Rerun time series: per trial (timeline `trial`, the trials in
/// grid order) each solver's translation and rotation error, the mean misalignment and the
/// failed clasps; and per swept key (a timeline named after the key, counting its values in
/// ascending order) the key's value and each solver's median and 5–95% band of the
/// translation error, as the PNG plots show them.
pub fn record_campaign(sink: &Sink, trials: &[crate::stress::TrialResult]) -> Result<(), OutputError> {
    let rec = open(sink)?;
    let logged = log_campaign(&rec, trials).and_then(|()| Ok(rec.flush_blocking()?));
    drop(rec);
    if let Err(e) = logged {
        discard(sink);
        return Err(OutputError::Recording {
            path: match sink {
                Sink::File(p) => Some(p.clone()),
                Sink::Spawn => None,
            },
            message: e.to_string(),
        });
    }
    commit(sink)
}

fn log_campaign(
    rec: &RecordingStream,
    trials: &[crate::stress::TrialResult],
) -> Result<(), Box<dyn std::error::Error>> {
    use crate::stress::{bands, key_values};
    let mut sorted: Vec<&crate::stress::TrialResult> = trials.iter().collect();
    sorted.sort_by_key(|t| (t.grid_index, t.trial));
    for (i, t) in sorted.iter().enumerate() {
        rec.set_time_sequence("trial", i as i64);
        for (solver, e) in &t.solvers {
            rec.log(format!("{STRESS}/trials/translation_mm/{solver}"), &rerun::Scalars::single(e.translation_mm))?;
            rec.log(format!("{STRESS}/trials/rotation_deg/{solver}"), &rerun::Scalars::single(e.rotation_deg))?;
        }
        rec.log(format!("{STRESS}/trials/misalignment_mm"), &rerun::Scalars::single(t.misalignment_mm.mean))?;
        rec.log(format!("{STRESS}/trials/failed_clasps"), &rerun::Scalars::single(t.failed_clasps.len() as f64))?;
        for (key, v) in &t.grid_point {
            rec.log(format!("{STRESS}/trials/{key}"), &rerun::Scalars::single(*v))?;
        }
    }
    rec.disable_timeline("trial");
    let keys: Vec<String> = sorted.first().map(|t| t.grid_point.keys().cloned().collect()).unwrap_or_default();
    for key in &keys {
        let timeline = rerun::TimelineName::try_new(key).map_err(|e| format!("timeline {key}: {e}"))?;
        let values = key_values(trials, key);
        for (i, v) in values.iter().enumerate() {
            rec.set_time_sequence(timeline, i as i64);
            rec.log(format!("{STRESS}/by_key/{key}/value"), &rerun::Scalars::single(*v))?;
        }
        for solver in crate::stress::SOLVERS {
            for (x, p5, p50, p95) in bands(trials, key, solver) {
                let Some(i) = values.iter().position(|v| *v == x) else { continue };
                rec.set_time_sequence(timeline, i as i64);
                let base = format!("{STRESS}/by_key/{key}/translation_mm/{solver}");
                rec.log(format!("{base}/median"), &rerun::Scalars::single(p50))?;
                rec.log(format!("{base}/p05"), &rerun::Scalars::single(p5))?;
                rec.log(format!("{base}/p95"), &rerun::Scalars::single(p95))?;
            }
        }
        rec.disable_timeline(timeline);
    }
    rec.flush_blocking()?;
    Ok(())
}
