//! `trials.jsonl`: one line per finished trial, appended and flushed (and synced) as each
//! finishes. A kill at any moment leaves at most one partial last line, which a resumed
//! run cuts off before appending; finished trials are never run twice.

use std::collections::{BTreeMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::output::{IoContext as _, OutputError, json_text};
use serde::{Deserialize, Serialize};

use super::Campaign;
use crate::calib::Method;

/// A clasp that failed in a trial, and why: stored as `"clasp: kind"` (a cell's as
/// `"pair clasp: kind"`), the form the records always had.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailedClasp {
    /// A cell's pair (`gripper/probe`), for a cell trial.
    pub pair: Option<String>,
    /// The clasp's id.
    pub clasp: String,
    /// Why it failed.
    pub kind: crate::sim::FailureKind,
}

impl FailedClasp {
    /// A failure of the testbed's.
    pub fn of(f: &crate::sim::ClaspFailure) -> FailedClasp {
        FailedClasp { pair: None, clasp: f.clasp.clone(), kind: f.kind }
    }
}

impl std::fmt::Display for FailedClasp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.pair {
            Some(p) => write!(f, "{p} {}: {}", self.clasp, self.kind),
            None => write!(f, "{}: {}", self.clasp, self.kind),
        }
    }
}

impl std::str::FromStr for FailedClasp {
    type Err = String;

    fn from_str(s: &str) -> Result<FailedClasp, String> {
        let (head, kind) = s.rsplit_once(": ").ok_or_else(|| format!("`{s}`: expected `clasp: kind`"))?;
        let kind = kind.parse()?;
        Ok(match head.split_once(' ') {
            Some((pair, clasp)) => FailedClasp { pair: Some(pair.into()), clasp: clasp.into(), kind },
            None => FailedClasp { pair: None, clasp: head.into(), kind },
        })
    }
}

impl serde::Serialize for FailedClasp {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for FailedClasp {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<FailedClasp, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Errors of one solver against the truth.
pub type SolverError = crate::calib::TransformError;

/// Mean, RMS and max of a per-clasp quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// Maximum.
    pub max: f64,
}

impl Stat {
    /// All zeros (trials recorded before the field existed).
    pub fn zero() -> Stat {
        Stat::of(&[])
    }

    /// Of a slice (zeros for an empty one).
    pub fn of(v: &[f64]) -> Stat {
        if v.is_empty() {
            return Stat { mean: 0.0, rms: 0.0, max: 0.0 };
        }
        let n = v.len() as f64;
        Stat {
            mean: v.iter().sum::<f64>() / n,
            rms: (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// One finished trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Swept values by key.
    pub grid_point: BTreeMap<String, f64>,
    /// Grid point index.
    pub grid_index: usize,
    /// Trial index.
    pub trial: usize,
    /// The trial's seed.
    pub seed: u64,
    /// Per solver errors (absent for a solver that refused the readings).
    pub solvers: BTreeMap<Method, SolverError>,
    /// True misalignment over the successful clasps (mm).
    pub misalignment_mm: Stat,
    /// Slip over the successful clasps (mm): how far the contacts slid during the float.
    pub slip_mm: Stat,
    /// Centring over the successful clasps (mm): the probe's motion in the clasp frame.
    #[serde(default = "Stat::zero")]
    pub centring_mm: Stat,
    /// Clasps attempted.
    pub clasps: usize,
    /// Clasps that failed, with the reason.
    pub failed_clasps: Vec<FailedClasp>,
    /// Why the whole trial produced no calibration, if it did not.
    pub error: Option<String>,
    /// Whether the verdict method's calibration met the scene's tolerance (false without one).
    #[serde(default)]
    pub within_tolerance: bool,
    /// The scene's tolerance (translation mm, rotation deg) the trial was judged by, so that
    /// each solver's share within it can be counted (absent in records from before).
    #[serde(default)]
    pub tolerance: Option<(f64, f64)>,
    /// Misalignment of each successful clasp (mm), in clasp order.
    #[serde(default)]
    pub misalignments_mm: Vec<f64>,
    /// The design model's predicted translation 1-sigma for the clasps made (root sum of
    /// squares, mm): `(the clasps' misalignment, with the prior's kinematic errors)`.
    #[serde(default)]
    pub predicted_translation_mm: Option<(f64, f64)>,
    /// The coordination error on the held-out points (rms, mm) of the verdict's model (the
    /// identified one when the scene identifies, else base only).
    #[serde(default)]
    pub coordination_mm: Option<f64>,
    /// The fingerprint of the campaign that ran it ([`Campaign::fingerprint`]).
    #[serde(default)]
    pub fingerprint: String,
    /// A cell campaign's trial: every base, loop and pair (absent in a two-robot campaign's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<super::cell::CellTrial>,
}

/// The campaign folder.
pub struct Store {
    path: PathBuf,
    file: File,
    done: HashSet<(usize, usize)>,
    /// Held (an exclusive lock) while the store is open: one writer per folder.
    _lock: File,
}

const MANIFEST: &str = "campaign.json";
const TRIALS: &str = "trials.jsonl";
const LOCK: &str = ".lock";

/// Reads a folder's `campaign.json`.
pub fn read_manifest(dir: &Path) -> Result<Campaign, OutputError> {
    let manifest = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&manifest).at(&manifest, "read")?;
    serde_json::from_str(&text).map_err(|e| OutputError::Content {
        path: manifest.clone(),
        line: None,
        message: format!("not a campaign manifest: {e}"),
    })
}

/// Refuses trials of another campaign than `c` (by their fingerprints), naming how many.
pub fn check_trials(path: &Path, trials: &[TrialResult], c: &Campaign) -> Result<(), OutputError> {
    let foreign: Vec<&TrialResult> = trials.iter().filter(|t| t.fingerprint != c.fingerprint).collect();
    if let Some(first) = foreign.first() {
        let fp = if first.fingerprint.is_empty() { "none".to_string() } else { first.fingerprint.clone() };
        return Err(OutputError::Content {
            path: path.to_path_buf(),
            line: None,
            message: format!(
                "{} of its {} trials are of another campaign (fingerprint {fp}, this campaign's {}): \
                 the scene, a file it names, the overrides, sweeps or trial count changed; use another --out",
                foreign.len(),
                trials.len(),
                c.fingerprint
            ),
        });
    }
    Ok(())
}

/// Reads the complete lines of a trials file; the byte length of the part that parses.
pub fn read_trials(path: &Path) -> Result<(Vec<TrialResult>, u64), OutputError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(e) => return Err(e).at(path, "read"),
    };
    let mut out = Vec::new();
    let mut good = 0u64;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break; // a partial last line from an interrupted write
        }
        match serde_json::from_str::<TrialResult>(line.trim_end()) {
            Ok(t) => out.push(t),
            Err(e) if i + 1 == text.split_inclusive('\n').count() => {
                let _ = e;
                break;
            }
            Err(e) => {
                return Err(OutputError::Content {
                    path: path.to_path_buf(),
                    line: Some(i + 1),
                    message: format!("not a trial record: {e}"),
                });
            }
        }
        good += line.len() as u64;
    }
    Ok((out, good))
}

impl Store {
    /// Opens (or creates) a campaign folder; refuses one that holds another campaign.
    pub fn open(dir: &Path, campaign: &Campaign) -> Result<Store, OutputError> {
        std::fs::create_dir_all(dir).at(dir, "create the folder")?;
        let lock_path = dir.join(LOCK);
        let lock =
            OpenOptions::new().create(true).truncate(false).write(true).open(&lock_path).at(&lock_path, "open")?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(OutputError::Content {
                    path: dir.to_path_buf(),
                    line: None,
                    message: "another handclasp process is writing this campaign folder (it holds its lock); \
                              wait for it, or use another --out"
                        .into(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(e).at(&lock_path, "lock"),
        }
        let manifest = dir.join(MANIFEST);
        let text = json_text(&manifest, campaign)?;
        let content = |message: String| OutputError::Content { path: manifest.clone(), line: None, message };
        let has_manifest = match std::fs::metadata(&manifest) {
            Ok(_) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(e).at(&manifest, "read"),
        };
        if has_manifest {
            let old = read_manifest(dir)?;
            let d = campaign.differences(&old);
            if !d.is_empty() {
                return Err(content(format!(
                    "this folder holds another campaign ({}); use another --out",
                    d.join("; ")
                )));
            }
        }
        // the trials too: a folder whose manifest is gone still says whose trials it holds
        let path = dir.join(TRIALS);
        let (existing, good) = read_trials(&path)?;
        check_trials(&path, &existing, campaign)?;
        if !has_manifest {
            crate::output::write_atomic(&manifest, text)?;
        }
        let file = OpenOptions::new().create(true).append(true).open(&path).at(&path, "open")?;
        // cut a partial last line off before appending
        file.set_len(good).at(&path, "truncate")?;
        let done = existing.iter().map(|t| (t.grid_index, t.trial)).collect();
        Ok(Store { path, file, done, _lock: lock })
    }

    /// Whether a trial is already recorded.
    pub fn is_done(&self, grid_index: usize, trial: usize) -> bool {
        self.done.contains(&(grid_index, trial))
    }

    /// Appends one trial as one line, in one write, and syncs it to disk.
    pub fn append(&mut self, t: &TrialResult) -> Result<(), OutputError> {
        if !self.done.insert((t.grid_index, t.trial)) {
            return Ok(());
        }
        let line = serde_json::to_string(t).map_err(|e| OutputError::Content {
            path: self.path.clone(),
            line: None,
            message: e.to_string(),
        })? + "\n";
        self.file.write_all(line.as_bytes()).at(&self.path, "append")?;
        self.file.flush().at(&self.path, "flush")?;
        self.file.sync_data().at(&self.path, "sync")
    }
}

#[cfg(test)]
mod failed_clasp_tests {
    use super::FailedClasp;
    use crate::sim::FailureKind;

    #[test]
    fn a_failed_clasp_is_stored_as_its_old_string_and_read_back() {
        for kind in FailureKind::ALL {
            for pair in [None, Some("kr6/ur5e".to_string())] {
                let f = FailedClasp { pair: pair.clone(), clasp: "c12".into(), kind };
                let stored = serde_json::to_string(&f).unwrap();
                let expected = match &pair {
                    Some(p) => format!("\"{p} c12: {kind}\""),
                    None => format!("\"c12: {kind}\""),
                };
                assert_eq!(stored, expected);
                assert_eq!(serde_json::from_str::<FailedClasp>(&stored).unwrap(), f);
            }
        }
        assert!(serde_json::from_str::<FailedClasp>("\"c1: melted\"").is_err());
        assert!(serde_json::from_str::<FailedClasp>("\"no kind\"").is_err());
    }
}
