//! A campaign: sweeps over scene keys, trials per grid point, shards, and per-trial seeds.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// The most values one swept key may take.
pub const MAX_SWEEP_POINTS: usize = 1000;
/// The most trials a campaign may hold (grid points times trials per point): a trial is a
/// whole scene run (about a second), so a million is weeks of one machine.
pub const MAX_TRIALS: usize = 1_000_000;

/// One swept key: `KEY=START:STOP:COUNT`, evenly spaced and inclusive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Dotted scene key.
    pub key: String,
    /// The values.
    pub values: Vec<f64>,
}

/// Why a sweep's text is no sweep (`text` as given).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// Not `KEY=START:STOP:COUNT` or `KEY=VALUE`.
    #[error("`{0}`: expected KEY=START:STOP:COUNT")]
    Syntax(String),
    /// No key before `=`.
    #[error("`{0}`: empty key")]
    EmptyKey(String),
    /// A value that is no finite number.
    #[error("`{text}`: `{value}` is not a number")]
    NotANumber {
        /// The sweep as given.
        text: String,
        /// The value.
        value: String,
    },
    /// A count that is no whole number.
    #[error("`{text}`: COUNT `{count}` is not a whole number")]
    Count {
        /// The sweep as given.
        text: String,
        /// The count.
        count: String,
    },
    /// A count of 0.
    #[error("`{0}`: COUNT must be at least 1")]
    Zero(String),
    /// More values than one key may take.
    #[error("`{text}`: COUNT {count} is more than {MAX_SWEEP_POINTS} values of one key")]
    TooMany {
        /// The sweep as given.
        text: String,
        /// The count.
        count: usize,
    },
}

impl Sweep {
    /// Parses `KEY=START:STOP:COUNT` (or `KEY=VALUE` for a single value).
    pub fn parse(text: &str) -> Result<Sweep, SweepError> {
        let (key, range) = text.split_once('=').ok_or_else(|| SweepError::Syntax(text.into()))?;
        let key = key.trim().to_string();
        if key.is_empty() {
            return Err(SweepError::EmptyKey(text.into()));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let num = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| SweepError::NotANumber { text: text.into(), value: s.into() })
        };
        let values = match parts.as_slice() {
            [v] => vec![num(v)?],
            [a, b, n] => {
                let (a, b) = (num(a)?, num(b)?);
                let count: usize =
                    n.parse().map_err(|_| SweepError::Count { text: text.into(), count: n.to_string() })?;
                match count {
                    0 => return Err(SweepError::Zero(text.into())),
                    count if count > MAX_SWEEP_POINTS => return Err(SweepError::TooMany { text: text.into(), count }),
                    1 => vec![a],
                    _ => (0..count).map(|i| a + (b - a) * i as f64 / (count - 1) as f64).collect(),
                }
            }
            _ => return Err(SweepError::Syntax(text.into())),
        };
        Ok(Sweep { key, values })
    }
}

/// What a campaign is: stored beside its trials so a resumed run can check it is the same.
///
/// Its identity is its [`fingerprint`](Campaign::fingerprint): a hash of the program version,
/// the scene file's contents and those of every file it names, the overrides, the sweeps and
/// the trial count. The scene's path is not part of it: the same scene named another way is
/// the same campaign. Every trial record carries the fingerprint too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Campaign {
    /// Scene file (as given; not part of the identity).
    pub scene: PathBuf,
    /// Scene name and seed (part of every trial's seed).
    pub scene_name: String,
    /// The scene's seed.
    pub scene_seed: u64,
    /// Fixed overrides (`--set`), applied before the sweeps.
    pub fixed: Vec<(String, String)>,
    /// Sweeps; several form a grid.
    pub sweeps: Vec<Sweep>,
    /// Trials per grid point.
    pub trials: usize,
    /// The program version that defined it.
    #[serde(default)]
    pub version: String,
    /// A hash of each input file (the scene itself as `scene`, then each file it names by its
    /// scene field), hex.
    #[serde(default)]
    pub inputs: std::collections::BTreeMap<String, String>,
    /// The hash of the whole definition, hex (empty in a manifest from before fingerprints).
    #[serde(default)]
    pub fingerprint: String,
    /// The files behind `inputs` (this run's paths; not stored, not part of the identity).
    #[serde(skip)]
    pub input_files: Vec<(String, PathBuf)>,
    /// Whether the scene is a cell of robots (its trials run every pair; the scene's
    /// contents are in the identity already).
    #[serde(default)]
    pub cell: bool,
    /// The scene file's text as read when the campaign was defined (the bytes of its `scene`
    /// digest): every trial applies its overrides to this, not to the file as it is later
    /// (`None` where it was not read, or is no UTF-8: the trials then read the file and say
    /// why it cannot be).
    #[serde(skip)]
    pub scene_text: Option<String>,
    /// That text parsed, for a two-robot scene: each trial sets its overrides on this document
    /// ([`crate::scene::SceneDocument`]).
    #[serde(skip)]
    pub scene_doc: Option<crate::scene::SceneDocument>,
}

/// The hash of one file's bytes, hex.
pub fn file_digest(path: &std::path::Path) -> std::io::Result<String> {
    Ok(format!("{:016x}", fnv1a(&std::fs::read(path)?, 0xcbf2_9ce4_8422_2325)))
}

/// One trial to run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// Index of the grid point.
    pub grid_index: usize,
    /// Values of the swept keys.
    pub grid_point: Vec<(String, f64)>,
    /// Trial index within the grid point.
    pub trial: usize,
    /// Seed of this trial.
    pub seed: u64,
}

/// FNV-1a, 64 bit: a stable hash (the seeds must not change between builds or platforms).
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Campaign {
    /// A campaign of `scene` (read from `scene_path`) with its inputs' digests and fingerprint.
    /// `files` are the files the scene names, by their scene field (`robots.a.arm`, ...).
    pub fn define(
        scene_path: &std::path::Path,
        scene_name: String,
        scene_seed: u64,
        files: &[(String, PathBuf)],
        fixed: Vec<(String, String)>,
        sweeps: Vec<Sweep>,
        trials: usize,
    ) -> std::io::Result<Campaign> {
        let mut inputs = std::collections::BTreeMap::new();
        let mut input_files = vec![("scene".to_string(), scene_path.to_path_buf())];
        input_files.extend(files.iter().cloned());
        for (field, path) in &input_files {
            inputs.insert(field.clone(), file_digest(path)?);
        }
        // the scene's text, read once; a change since its digest was taken fails the campaign
        // at its end as any input's does
        let scene_text = std::fs::read(scene_path).ok().and_then(|b| String::from_utf8(b).ok());
        let mut c = Campaign {
            scene: scene_path.to_path_buf(),
            scene_name,
            scene_seed,
            fixed,
            sweeps,
            trials,
            version: env!("CARGO_PKG_VERSION").to_string(),
            inputs,
            fingerprint: String::new(),
            input_files,
            cell: false,
            scene_doc: scene_text.clone().and_then(|t| crate::scene::SceneDocument::parse(scene_path, t)),
            scene_text,
        };
        c.fingerprint = c.compute_fingerprint();
        Ok(c)
    }

    /// The scene with `overrides`, from the text read when the campaign was defined (set on
    /// its parsed document where it parsed).
    pub fn load_scene(&self, overrides: &[(String, String)]) -> Result<crate::scene::Scene, crate::scene::SceneError> {
        match (&self.scene_doc, &self.scene_text) {
            (Some(doc), _) => doc.scene(overrides),
            (None, Some(text)) => crate::scene::load_scene_from(&self.scene, text.clone(), overrides),
            (None, None) => crate::scene::load_scene(&self.scene, overrides),
        }
    }

    /// The cell with `overrides`, likewise.
    pub fn load_cell(
        &self,
        overrides: &[(String, String)],
    ) -> Result<crate::scene::cell::Cell, crate::scene::SceneError> {
        match &self.scene_text {
            Some(text) => crate::scene::cell::load_cell_from(&self.scene, text.clone(), overrides),
            None => crate::scene::cell::load_cell_with(&self.scene, overrides),
        }
    }

    /// The hash of everything but the scene's path and the fingerprint itself.
    pub fn compute_fingerprint(&self) -> String {
        let mut h = fnv1a(self.version.as_bytes(), 0xcbf2_9ce4_8422_2325);
        for (k, v) in &self.inputs {
            h = fnv1a(&[0], fnv1a(k.as_bytes(), h));
            h = fnv1a(&[0], fnv1a(v.as_bytes(), h));
        }
        h = fnv1a(self.scene_name.as_bytes(), fnv1a(&[1], h));
        h = fnv1a(&self.scene_seed.to_le_bytes(), h);
        for (k, v) in &self.fixed {
            h = fnv1a(&[2], fnv1a(k.as_bytes(), h));
            h = fnv1a(&[0], fnv1a(v.as_bytes(), h));
        }
        for s in &self.sweeps {
            h = fnv1a(&[3], fnv1a(s.key.as_bytes(), h));
            for v in &s.values {
                h = fnv1a(&v.to_bits().to_le_bytes(), h);
            }
        }
        h = fnv1a(&(self.trials as u64).to_le_bytes(), fnv1a(&[4], h));
        format!("{h:016x}")
    }

    /// What differs between this campaign and `other` (a folder's), in words: each item as
    /// "the folder's, this one's" (empty when they are one campaign).
    pub fn differences(&self, other: &Campaign) -> Vec<String> {
        let mut d = Vec::new();
        if self.fingerprint.is_empty() || other.fingerprint.is_empty() {
            d.push("one of them was written before campaigns had fingerprints".to_string());
        }
        if self.version != other.version {
            d.push(format!("program version: the folder's {}, this run's {}", other.version, self.version));
        }
        let keys: std::collections::BTreeSet<&String> = self.inputs.keys().chain(other.inputs.keys()).collect();
        for k in keys {
            if self.inputs.get(k) != other.inputs.get(k) {
                d.push(if k == "scene" {
                    "the scene file's contents".to_string()
                } else {
                    format!("the contents of the file named by `{k}`")
                });
            }
        }
        if self.scene_name != other.scene_name || self.scene_seed != other.scene_seed {
            d.push("the scene's name or seed".into());
        }
        if self.fixed != other.fixed {
            d.push(format!(
                "the overrides (--set, [stress] set): the folder's {:?}, this run's {:?}",
                other.fixed, self.fixed
            ));
        }
        if self.sweeps != other.sweeps {
            let show = |s: &[Sweep]| s.iter().map(|w| format!("{} x{}", w.key, w.values.len())).collect::<Vec<_>>();
            d.push(format!("the sweeps: the folder's {:?}, this run's {:?}", show(&other.sweeps), show(&self.sweeps)));
        }
        if self.trials != other.trials {
            d.push(format!("trials per grid point: the folder's {}, this run's {}", other.trials, self.trials));
        }
        if d.is_empty() && self.fingerprint != other.fingerprint {
            d.push(format!("fingerprint: the folder's {}, this run's {}", other.fingerprint, self.fingerprint));
        }
        d
    }

    /// Number of trials in the whole campaign (every shard).
    pub fn total_trials(&self) -> usize {
        self.grid_len() * self.trials
    }

    /// Number of grid points.
    pub fn grid_len(&self) -> usize {
        self.sweeps.iter().map(|s| s.values.len()).product::<usize>().max(1)
    }

    /// The swept values of grid point `g` (the last sweep varies fastest).
    pub fn grid_point(&self, mut g: usize) -> Vec<(String, f64)> {
        let mut out = vec![(String::new(), 0.0); self.sweeps.len()];
        for (i, s) in self.sweeps.iter().enumerate().rev() {
            let n = s.values.len();
            out[i] = (s.key.clone(), s.values[g % n]);
            g /= n;
        }
        out
    }

    /// The seed of a trial: a hash of (scene, grid point, trial index), so results depend on
    /// neither `--jobs` nor the order trials run in. It is below 2^63, so it fits a TOML
    /// integer and `handclasp run --seed` replays the trial.
    pub fn seed(&self, grid_point: &[(String, f64)], trial: usize) -> u64 {
        let mut h = fnv1a(self.scene_name.as_bytes(), 0xcbf2_9ce4_8422_2325);
        h = fnv1a(&self.scene_seed.to_le_bytes(), h);
        for (k, v) in grid_point {
            h = fnv1a(k.as_bytes(), h);
            h = fnv1a(&v.to_bits().to_le_bytes(), h);
        }
        fnv1a(&(trial as u64).to_le_bytes(), h) >> 1
    }

    /// Every trial, or the `k`-th of `m` disjoint shards (1-based `k`).
    pub fn trials(&self, shard: Option<(usize, usize)>) -> Vec<TrialSpec> {
        let mut out = Vec::new();
        for g in 0..self.grid_len() {
            let point = self.grid_point(g);
            for t in 0..self.trials {
                let global = g * self.trials + t;
                if let Some((k, m)) = shard
                    && global % m != k - 1
                {
                    continue;
                }
                out.push(TrialSpec { grid_index: g, seed: self.seed(&point, t), grid_point: point.clone(), trial: t });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_parse_and_grid_enumerates() {
        let s = Sweep::parse("physics.finger_friction=0.1:0.4:4").unwrap();
        assert_eq!(s.values.len(), 4);
        assert!((s.values[3] - 0.4).abs() < 1e-15 && (s.values[1] - 0.2).abs() < 1e-15);
        assert!(Sweep::parse("x=1:2").is_err());
        assert!(Sweep::parse("x=1:2:0").is_err());
        assert!(Sweep::parse("x=a:2:3").is_err());
        let c = Campaign {
            scene: "s.toml".into(),
            scene_name: "s".into(),
            scene_seed: 1,
            fixed: vec![],
            sweeps: vec![s, Sweep::parse("controller.grip_force_n=4:8:2").unwrap()],
            trials: 3,
            version: String::new(),
            inputs: Default::default(),
            fingerprint: String::new(),
            input_files: Vec::new(),
            cell: false,
            scene_text: None,
            scene_doc: None,
        };
        assert_eq!(c.grid_len(), 8);
        assert_eq!(c.grid_point(1)[1].1, 8.0);
        assert_eq!(c.trials(None).len(), 24);
        let shards: usize = (1..=5).map(|k| c.trials(Some((k, 5))).len()).sum();
        assert_eq!(shards, 24);
        let seeds: std::collections::HashSet<u64> = c.trials(None).iter().map(|t| t.seed).collect();
        assert_eq!(seeds.len(), 24);
    }
}
