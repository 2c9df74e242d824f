//! Where a dotted field stands in a scene file (its 1-based line), and the note an error
//! carries when an override set the value it is about.

/// `message`, saying which override set `field`'s value where one did (the last one wins):
/// an error then points at the file's line, whose value is not the one in effect.
pub(crate) fn with_override_note(overrides: &[(String, String)], field: &str, message: String) -> String {
    let base = |f: &str| super::renamed::current_name(f.split('[').next().unwrap_or(f)).to_string();
    match overrides.iter().rev().find(|(k, _)| base(k) == base(field)) {
        Some((k, v)) => format!("{message} (the value set by the override `{k}={v}`, not the file's)"),
        None => message,
    }
}

/// The 1-based line of a dotted field (`physics.dt_s`, `robots.a.arm`, `clasps.targets_m[2]`):
/// the line of `key =` inside its `[table]` (a renamed key under either name), else the table
/// header, else 1.
pub fn locate(text: &str, field: &str) -> usize {
    let (path, index) = match field.split_once('[') {
        Some((p, rest)) => (p, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (field, None),
    };
    match find_key(text, path, index) {
        Ok(line) => line,
        Err(table_line) => super::renamed::other_name(path)
            .and_then(|other| find_key(text, other, index).ok())
            .or(table_line)
            .unwrap_or(1),
    }
}

/// The line of a dotted key's `key =`, or else the line of its table's header, if any.
fn find_key(text: &str, path: &str, index: Option<usize>) -> Result<usize, Option<usize>> {
    let (table, key) = path.rsplit_once('.').unwrap_or(("", path));
    let mut in_table = table.is_empty();
    let mut table_line = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            let name = t.trim_matches(|c| c == '[' || c == ']').trim();
            in_table = name == table;
            if in_table {
                table_line = Some(i + 1);
            }
            continue;
        }
        if in_table && (t.starts_with(&format!("{key} =")) || t.starts_with(&format!("{key}="))) {
            if let Some(k) = index {
                // the k-th `[` ... `]` element after the key, counting lines
                let mut count = 0;
                for (j, l) in text.lines().enumerate().skip(i) {
                    let body = if j == i { l.split_once('=').map_or("", |x| x.1) } else { l };
                    let opens = body.matches('[').count();
                    let inner = if j == i { opens.saturating_sub(1) } else { opens };
                    if count + inner > k {
                        return Ok(j + 1);
                    }
                    count += inner;
                    if body.contains("]]") || (j > i && body.trim() == "]") {
                        break;
                    }
                }
            }
            return Ok(i + 1);
        }
    }
    Err(table_line)
}

/// One note for each former name the file's text uses (a `key =` line in its table, found as
/// every error's line is: no second parse of the file).
pub(crate) fn former_names_used(text: &str) -> Vec<String> {
    super::renamed::RENAMED_KEYS
        .iter()
        .filter(|(old, _)| find_key(text, old, None).is_ok())
        .map(|(old, new)| format!("`{old}` is now `{new}` (read under its former name; rename it in the file)"))
        .collect()
}

/// Where an array still open at `line` began: TOML notices a missing `]` only at a later
/// line, so a parse error there belongs to the array's key. Brackets inside strings and
/// comments, and table headers, are not counted.
pub(super) fn unclosed_array_start(text: &str, line: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut start = None;
    for (i, l) in text.lines().enumerate().take(line) {
        let t = l.trim_start();
        if depth == 0 && t.starts_with('[') {
            continue; // a table header
        }
        let mut in_string = None;
        for c in l.chars() {
            match (in_string, c) {
                (None, '#') => break,
                (None, '"' | '\'') => in_string = Some(c),
                (Some(q), c) if c == q => in_string = None,
                (None, '[') => {
                    if depth == 0 {
                        start = Some(i + 1);
                    }
                    depth += 1;
                }
                (None, ']') => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
    }
    if depth > 0 && start.is_some_and(|s| s < line) { start } else { None }
}

/// The dotted name of the key written on `line` (`physics.dt_s`), or its table.
pub(super) fn field_at(text: &str, line: usize) -> String {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
        if i + 1 == line {
            let key = t.split_once('=').map(|(k, _)| k.trim().to_string());
            return match (key, table.is_empty()) {
                (Some(k), true) => k,
                (Some(k), false) => format!("{table}.{k}"),
                (None, false) => table,
                (None, true) => "(scene)".into(),
            };
        }
    }
    "(scene)".into()
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_former_name_is_noticed_where_it_is_written() {
        let text =
            "[motion]\nsettle_threshold = 1e-5\n[sensors]\nx = 1\n[controller]\narm_stiffness_nm_per_rad = 1.0\n";
        let notes = super::former_names_used(text);
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains("`motion.settle_threshold_m`"));
    }
}
