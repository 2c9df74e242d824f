//! `docs/scene.md`, the scene file's reference, is generated from the scene file's structs
//! (`src/scene/file.rs`: every key, its type, whether it may be left out, and its doc comment),
//! so it cannot drift from what the reader accepts: this test fails when the two differ, and
//! `HANDCLASP_WRITE_DOCS=1 cargo test --release scene_reference` writes it. Every key of every
//! shipped two-robot scene must be in it.

use std::collections::BTreeMap;
use std::path::Path;

/// One field of a file struct.
struct Field {
    name: String,
    ty: String,
    optional: bool,
    doc: String,
}

/// Every `pub struct` of `file.rs`: its doc and fields.
fn structs(src: &str) -> BTreeMap<String, (String, Vec<Field>)> {
    let mut out = BTreeMap::new();
    let lines: Vec<&str> = src.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let Some(rest) = lines[i].strip_prefix("pub struct ") else {
            i += 1;
            continue;
        };
        let name = rest.trim_end_matches(" {").trim().to_string();
        let mut j = i;
        let mut doc = Vec::new();
        while j > 0 && (lines[j - 1].starts_with("///") || lines[j - 1].starts_with("#[")) {
            j -= 1;
            if let Some(d) = lines[j].strip_prefix("///") {
                doc.insert(0, d.trim());
            }
        }
        let mut fields = Vec::new();
        let (mut fdoc, mut default) = (Vec::new(), false);
        i += 1;
        while i < lines.len() && lines[i] != "}" {
            let l = lines[i].trim();
            if let Some(d) = l.strip_prefix("///") {
                fdoc.push(d.trim());
            } else if l.starts_with("#[serde(default") {
                default = true;
            } else if let Some(f) = l.strip_prefix("pub ") {
                let (n, t) = f.split_once(':').expect("a field");
                let ty = t.trim().trim_end_matches(',').to_string();
                let optional = default || ty.starts_with("Option<");
                fields.push(Field { name: n.trim().into(), ty, optional, doc: fdoc.join(" ") });
                (fdoc, default) = (Vec::new(), false);
            }
            i += 1;
        }
        out.insert(name, (doc.join(" "), fields));
    }
    out
}

/// A field's type as the file spells it, and the struct it opens, if any.
fn shown_type(ty: &str, known: &BTreeMap<String, (String, Vec<Field>)>) -> (String, Option<String>) {
    let unwrap = |t: &str, open: &str| t.strip_prefix(open).and_then(|t| t.strip_suffix('>')).map(str::to_string);
    let inner = unwrap(ty, "Option<").unwrap_or(ty.to_string());
    let inner = unwrap(&inner, "std::collections::BTreeMap<String, ").unwrap_or(inner);
    let inner = inner.rsplit("::").next().unwrap_or(&inner).to_string();
    let inner = inner.as_str();
    if known.contains_key(inner) {
        return (String::new(), Some(inner.to_string()));
    }
    let t = match inner {
        "f64" => "number",
        "u64" | "usize" => "integer",
        "bool" => "boolean",
        "String" => "string",
        "[f64; 3]" => "[x, y, z]",
        "Vec<String>" => "array of strings",
        "Vec<f64>" => "array of numbers",
        "Vec<[f64; 3]>" => "array of [x, y, z]",
        // the file's named choices (`"urdf"`, `"coulomb"`, `"d-optimal"`, ...): the doc lists them
        other if other.starts_with(|c: char| c.is_ascii_uppercase()) => "string (a name)",
        other => other,
    };
    (t.to_string(), None)
}

fn render(
    out: &mut String,
    table: &str,
    name: &str,
    known: &BTreeMap<String, (String, Vec<Field>)>,
    keys: &mut Vec<String>,
) {
    let (doc, fields) = &known[name];
    out.push_str(&format!("\n## `{}`\n\n{doc}\n\n", if table.is_empty() { "(top level)" } else { table }));
    let mut tables = Vec::new();
    let rows: Vec<&Field> = fields
        .iter()
        .filter(|f| {
            let (_, opens) = shown_type(&f.ty, known);
            if opens.is_some() {
                tables.push(*f);
            }
            opens.is_none()
        })
        .collect();
    if !rows.is_empty() {
        out.push_str("| key | type | | what |\n|---|---|---|---|\n");
        for f in rows {
            let (t, _) = shown_type(&f.ty, known);
            let key = if table.is_empty() { f.name.clone() } else { format!("{table}.{}", f.name) };
            keys.push(key);
            let need = if f.optional { "optional" } else { "required" };
            out.push_str(&format!("| `{}` | {t} | {need} | {} |\n", f.name, f.doc.replace('|', "\\|")));
        }
    }
    for f in tables {
        let (_, Some(opens)) = shown_type(&f.ty, known) else { continue };
        let sub = if f.ty.contains("BTreeMap") { format!("{}.<name>", f.name) } else { f.name.clone() };
        let sub = if table.is_empty() { sub } else { format!("{table}.{sub}") };
        let need = if f.optional { " (optional)" } else { "" };
        out.push_str(&format!("\n`[{sub}]`{need}: {}\n", f.doc));
        render(out, &sub, &opens, known, keys);
    }
}

fn reference() -> (String, Vec<String>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(root.join("src/scene/file.rs")).unwrap();
    let known = structs(&src);
    let mut out = String::from(
        "# Scene file reference\n\nGenerated from `src/scene/file.rs` by `HANDCLASP_WRITE_DOCS=1 cargo test --release \
         scene_reference` (a test fails when it differs). Units are in the key names; a cell file (robots by name, \
         `[[clasps.pairs]]`) is described in [cells.md](cells.md).\n",
    );
    let mut keys = Vec::new();
    render(&mut out, "", "SceneFile", &known, &mut keys);
    out.push_str(
        "\n## Renamed keys\n\nKeys renamed to carry their units. A file with a former name still loads, with a note \
         saying the new one; `--set` and sweeps take either name.\n\n| former | now |\n|---|---|\n",
    );
    for (former, current) in handclasp::scene::RENAMED_KEYS {
        out.push_str(&format!("| `{former}` | `{current}` |\n"));
    }
    (out, keys)
}

/// Every `#[serde(alias = "...")]` of `file.rs` is a renamed key the reader knows, and back.
#[test]
fn every_alias_of_the_file_structs_is_a_renamed_key() {
    let src = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scene/file.rs")).unwrap();
    let lines: Vec<&str> = src.lines().map(str::trim).collect();
    let mut aliases = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if let Some(a) = l.strip_prefix("#[serde(alias = \"").and_then(|a| a.strip_suffix("\")]")) {
            let field = lines[i + 1..].iter().find_map(|l| l.strip_prefix("pub ")).expect("a field after the alias");
            aliases.push((a.to_string(), field.split(':').next().unwrap().to_string()));
        }
    }
    let mut known: Vec<(String, String)> = handclasp::scene::RENAMED_KEYS
        .iter()
        .map(|(f, c)| (f.rsplit('.').next().unwrap().to_string(), c.rsplit('.').next().unwrap().to_string()))
        .collect();
    aliases.sort();
    known.sort();
    assert_eq!(aliases, known);
}

#[test]
fn scene_reference_is_generated_from_the_scene_structs() {
    let (text, _) = reference();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scene.md");
    if std::env::var_os("HANDCLASP_WRITE_DOCS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        on_disk == text,
        "docs/scene.md differs from src/scene/file.rs: run `HANDCLASP_WRITE_DOCS=1 cargo test --release scene_reference`"
    );
}

#[test]
fn every_key_of_the_shipped_scenes_is_in_the_reference() {
    let (_, keys) = reference();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(sub) => leaves(&key, sub, out),
                _ => out.push(key),
            }
        }
    }
    let mut missing = Vec::new();
    for e in std::fs::read_dir(root.join("scenes")).unwrap() {
        let path = e.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        if handclasp::scene::cell::is_cell(&text) {
            continue;
        }
        let mut found = Vec::new();
        leaves("", &toml::from_str(&text).unwrap(), &mut found);
        for k in found {
            // a bystander's keys are a robot's
            let general = match k.strip_prefix("bystanders.") {
                Some(rest) => format!("bystanders.<name>.{}", rest.split_once('.').map_or(rest, |(_, k)| k)),
                None => k.clone(),
            };
            if !keys.contains(&general) {
                missing.push(format!("{}: {k}", path.display()));
            }
        }
    }
    assert!(keys.len() > 80, "{} keys: the reader of file.rs found too few", keys.len());
    assert!(missing.is_empty(), "keys not in the reference:\n  {}", missing.join("\n  "));
}
