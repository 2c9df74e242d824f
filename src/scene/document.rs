//! A scene file parsed once (a campaign's): each trial's scene is this document with the
//! trial's overrides set on it (each value type-checked against the file's, as `--set` is),
//! then read into the file's typed structs and validated by the one path every scene takes.
//! The overrides meet the parsed document, not text: no trial re-reads, re-serialises or
//! re-parses the file. (They are set before the validation, not on the validated settings,
//! because some settings are derived from others: `finger_sync_stiffness_n_per_m` defaults
//! to a multiple of `finger_stiffness_n_per_m`, and a sweep of the one must move the other.)

use std::path::{Path, PathBuf};

use super::file::SceneFile;
use super::{Scene, SceneError, load_scene_from, validate, with_override_note};

/// A scene file's text and its parsed document.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDocument {
    path: PathBuf,
    text: String,
    doc: toml::Table,
}

impl SceneDocument {
    /// The file's text parsed (`None` where it is no TOML table or is a cell file: such a
    /// text goes the way of [`load_scene_from`], which names what is wrong).
    pub fn parse(path: &Path, text: String) -> Option<SceneDocument> {
        if super::cell::is_cell(&text) {
            return None;
        }
        let doc = toml::from_str(&text).ok()?;
        Some(SceneDocument { path: path.to_path_buf(), text, doc })
    }

    /// The scene with `overrides` ([`load_scene_from`] of the same text gives the same scene).
    /// An override the document refuses, or a value its struct does not read, is given to
    /// [`load_scene_from`], whose error names the file's line.
    pub fn scene(&self, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
        let by_text = || load_scene_from(&self.path, self.text.clone(), overrides);
        let mut doc = self.doc.clone();
        let mut seed = None;
        let mut rest = Vec::with_capacity(overrides.len());
        for (key, value) in overrides {
            if key == "seed" {
                match value.trim().parse::<u64>() {
                    Ok(s) => seed = Some(s),
                    Err(_) => return by_text(),
                }
            } else if super::set_dotted(&mut doc, key, value).is_ok() {
                rest.push((key.clone(), value.clone()));
            } else {
                return by_text();
            }
        }
        let Ok(mut file) = toml::Value::Table(doc).try_into::<SceneFile>() else { return by_text() };
        if let Some(s) = seed {
            file.seed = s;
        }
        match validate(file, &self.text, &self.path) {
            Ok(mut scene) => {
                scene.overrides = rest;
                Ok(scene)
            }
            // validated against the text as written: the line is the file's already
            Err(mut e) => {
                if e.field != "(scene)" {
                    e.message = with_override_note(&rest, &e.field, e.message);
                }
                Err(e)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(kv: &[(&str, &str)]) -> Vec<(String, String)> {
        kv.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
    }

    #[test]
    fn the_document_gives_the_scene_the_text_gives() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let d = SceneDocument::parse(&path, text.clone()).unwrap();
        for o in [
            set(&[]),
            set(&[("seed", "18446744073709551615")]),
            set(&[("physics.finger_friction", "0.8"), ("controller.grip_force_n", "12")]),
            // a renamed key by its former name, an integer key swept as a float
            set(&[("controller.arm_stiffness", "150000.0"), ("clasps.count", "6.0"), ("seed", "3")]),
            // a key whose default is derived from the swept one
            set(&[("controller.finger_stiffness_n_per_m", "9000.0")]),
        ] {
            let (a, b) = (d.scene(&o).unwrap(), load_scene_from(&path, text.clone(), &o).unwrap());
            assert_eq!(a, b, "{o:?}");
        }
        // where the file leaves the synchronisation out, its default follows the swept stiffness
        let unstated: String = text
            .lines()
            .filter(|l| !l.starts_with("finger_sync_stiffness_n_per_m"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_ne!(unstated, text);
        let o = set(&[("controller.finger_stiffness_n_per_m", "9000.0")]);
        let sync = SceneDocument::parse(&path, unstated.clone()).unwrap().scene(&o).unwrap();
        assert_eq!(sync.controller.finger_sync_stiffness_n_per_m, 5.0 * 9000.0);
        assert_eq!(sync, load_scene_from(&path, unstated, &o).unwrap());
        // refusals: the same error as through the text, on the file's line
        for o in [
            set(&[("physics.finger_friction", "-0.5")]),
            set(&[("physics.finger_friction", "\"high\"")]),
            set(&[("clasps.plan", "\"best\"")]),
            set(&[("physics.no_such_key", "1.0")]),
            set(&[("seed", "-1")]),
            set(&[("clasps.count", "6.5")]),
        ] {
            let (a, b) = (d.scene(&o).unwrap_err(), load_scene_from(&path, text.clone(), &o).unwrap_err());
            assert_eq!(a.to_string(), b.to_string(), "{o:?}");
        }
    }
}
