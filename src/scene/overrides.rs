//! `--set KEY=VALUE` and a campaign's sweeps: overrides merged into the scene file's TOML
//! before it is validated (the seed split off; every key must exist in the file).

use std::path::Path;

use super::SceneError;
use super::locate::{field_at, unclosed_array_start};

/// Why an override cannot be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    /// Not `KEY=VALUE`.
    #[error("`{0}`: expected KEY=VALUE")]
    Syntax(String),
    /// The value is no TOML value (with a hint for a bare string).
    #[error("`{value}` is not a TOML value: {reason}{hint}")]
    NotToml {
        /// The value as given.
        value: String,
        /// The TOML parser's reason.
        reason: String,
        /// How to quote a string, if the value looks like one.
        hint: String,
    },
    /// An empty key.
    #[error("empty key")]
    EmptyKey,
    /// A table on the key's path that the scene lacks.
    #[error("no table `{0}` in the scene")]
    NoTable(String),
    /// A key the scene lacks.
    #[error("no key `{0}` in the scene (only existing keys can be swept)")]
    NoKey(String),
    /// A value of another type than the scene's.
    #[error("`{value}` has another type than the scene's {found}")]
    Type {
        /// The value as given.
        value: String,
        /// The scene's value's TOML type.
        found: &'static str,
    },
    /// A fractional value for an integer key.
    #[error("`{value}` is not a whole number, and `{key}` is an integer")]
    NotWhole {
        /// The value as given.
        value: String,
        /// The key.
        key: String,
    },
}

/// One `KEY=VALUE` override (`--set`, a `[stress]` table's `set`): the dotted key and the
/// TOML value, both trimmed.
pub fn parse_override(kv: &str) -> Result<(String, String), OverrideError> {
    match kv.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(OverrideError::Syntax(kv.to_string())),
    }
}

/// A file's text with `overrides` (dotted key, TOML value text) applied: the seed among them
/// (any u64, a stress trial's hash among them, more than a TOML integer holds: it is set on
/// the parsed file, not through the text), the others, and the text they give (re-serialised,
/// keys sorted, comments gone; the file's own text when there are none). Errors are placed on
/// the lines of the text as written by `locate`.
pub(crate) fn merge_overrides(
    path: &Path,
    text: &str,
    overrides: &[(String, String)],
    locate: fn(&str, &str) -> usize,
) -> Result<Merged, SceneError> {
    let mut seed = None;
    let mut rest = Vec::with_capacity(overrides.len());
    for (key, value) in overrides {
        if key == "seed" {
            seed = Some(value.trim().parse::<u64>().map_err(|e| SceneError {
                path: path.into(),
                line: locate(text, "seed"),
                field: "seed".into(),
                message: format!("`{value}` is not a seed (an integer from 0 to 2^64 - 1): {e}"),
            })?);
        } else {
            rest.push((key.clone(), value.clone()));
        }
    }
    if rest.is_empty() {
        return Ok(Merged { seed, rest, text: text.to_string() });
    }
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let line = unclosed_array_start(text, line).unwrap_or(line);
        SceneError { path: path.into(), line, field: field_at(text, line), message: e.message().trim().to_string() }
    })?;
    for (key, value) in &rest {
        set_dotted(&mut doc, key, value).map_err(|message| SceneError {
            path: path.into(),
            line: locate(text, key),
            field: key.clone(),
            message: format!("{message} (in the override `{key}={value}`)"),
        })?;
    }
    let merged = toml::to_string(&doc).map_err(|e| SceneError {
        path: path.into(),
        line: 1,
        field: "(overrides)".into(),
        message: e.to_string(),
    })?;
    Ok(Merged { seed, rest, text: merged })
}

/// A file's text with its overrides applied ([`merge_overrides`]).
pub(crate) struct Merged {
    /// The seed given, if any.
    pub seed: Option<u64>,
    /// The other overrides, in order.
    pub rest: Vec<(String, String)>,
    /// The text they give.
    pub text: String,
}

/// Replaces the value at a dotted key (which must exist) by a TOML value given as text.
pub fn set_dotted(doc: &mut toml::Table, key: &str, value: &str) -> Result<(), OverrideError> {
    let not_toml = |reason: String| {
        let bare = !value.is_empty()
            && value.chars().next().is_some_and(|c| c.is_alphabetic())
            && !matches!(value, "true" | "false" | "inf" | "nan");
        let hint =
            if bare { format!(" (a string is quoted in TOML: --set '{key}=\"{value}\"')") } else { String::new() };
        OverrideError::NotToml { value: value.to_string(), reason, hint }
    };
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .map_err(|e| not_toml(e.message().trim().replace('\n', "; ")))?
        .remove("v")
        .ok_or_else(|| not_toml("no value".into()))?;
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or(OverrideError::EmptyKey)?;
    let mut table = doc;
    for p in parts {
        table = table.get_mut(p).and_then(|v| v.as_table_mut()).ok_or_else(|| OverrideError::NoTable(p.into()))?;
    }
    // a renamed key is set under whichever of its names the file uses
    let other = super::renamed::other_name(key).and_then(|k| k.rsplit('.').next());
    let name = match other {
        Some(o) if !table.contains_key(last) && table.contains_key(o) => o,
        _ => last,
    };
    let slot = table.get_mut(name).ok_or_else(|| OverrideError::NoKey(last.into()))?;
    if std::mem::discriminant(slot) != std::mem::discriminant(&parsed)
        && !(slot.is_float() && parsed.is_integer() || slot.is_integer() && parsed.is_float())
    {
        return Err(OverrideError::Type { value: value.to_string(), found: slot.type_str() });
    }
    *slot = match (&*slot, parsed) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        // a swept value arrives as a float: a whole one sets an integer key
        (toml::Value::Integer(_), toml::Value::Float(x)) => {
            if x.fract() == 0.0 && x.abs() < 9.0e15 {
                toml::Value::Integer(x as i64)
            } else {
                return Err(OverrideError::NotWhole { value: value.to_string(), key: key.to_string() });
            }
        }
        (_, v) => v,
    };
    Ok(())
}
