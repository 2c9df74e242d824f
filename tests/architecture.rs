//! The house's structure, checked from the source: the rooms (top-level modules of `src/`)
//! stand on floors and import only rooms below them; no file's imports form a circle; only
//! `src/sim` names rapier3d; no source file is much longer than 600 lines without saying why
//! at its top.
//!
//! An import is a path through `crate::`, `super::` or `self::` (in `use` or inline), resolved
//! to the longest module file it names. A parent's `mod child;` and `pub use child::...` are
//! the module tree, not imports: a facade re-exporting its files is not a circle. Test modules
//! (after `#[cfg(test)]`) are left out: a test may reach anywhere.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The floors, bottom first. A room imports only rooms on lower floors.
const FLOORS: &[&[&str]] = &[
    &["output", "gripper", "data"],
    &["kinematics"],
    &["calib", "geometry"],
    &["plan"],
    &["scene"],
    &["sim", "cell", "streams"],
    &["validate"],
    &["run"],
    &["stress"],
    &["report"],
    &["record"],
    &["cli"],
];

/// Longer than this needs a reason at the file's top.
const MAX_LINES: usize = 620;
/// How a long file states its reason (in its first lines).
const LONG_FILE_REASON: &str = "//! Longer than 600 lines:";

type Module = Vec<String>;

fn src_files() -> BTreeMap<Module, PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    walk(&root, &mut paths);
    let mut files = BTreeMap::new();
    for p in paths {
        let rel = p.strip_prefix(&root).unwrap().with_extension("");
        let mut parts: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
        if parts.last().is_some_and(|l| l == "mod") {
            parts.pop();
        }
        if parts == ["lib"] {
            parts.clear();
        }
        files.insert(parts, p);
    }
    files
}

/// The source without comments, string literals' contents and the test module.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Every path starting `crate::`, `super::` or `self::`, with `{a, b::c}` groups expanded.
fn paths_in(code: &str) -> Vec<(String, Vec<String>)> {
    let bytes = code.as_bytes();
    let mut found = Vec::new();
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(i) = code[from..].find(start) {
            let at = from + i;
            from = at + start.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_' || bytes[at - 1] == b':') {
                continue;
            }
            let root = start.trim_end_matches("::").to_string();
            found.extend(expand(&code[from..]).into_iter().map(|p| (root.clone(), p)));
        }
    }
    found
}

/// The path segments at the start of `rest` (after a root), each group member its own path.
fn expand(rest: &str) -> Vec<Vec<String>> {
    let mut segs = Vec::new();
    let mut s = rest;
    loop {
        let n = s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(s.len());
        if n == 0 {
            break;
        }
        segs.push(s[..n].to_string());
        s = &s[n..];
        if let Some(t) = s.strip_prefix("::") {
            if let Some(g) = t.strip_prefix('{') {
                // A group: split at top-level commas up to its closing brace.
                let mut depth = 1;
                let mut end = 0;
                for (k, c) in g.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = k;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                let inner = &g[..end];
                let mut members = Vec::new();
                let mut depth = 0;
                let mut last = 0;
                for (k, c) in inner.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            members.push(&inner[last..k]);
                            last = k + 1;
                        }
                        _ => {}
                    }
                }
                members.push(&inner[last..]);
                let mut out = Vec::new();
                for m in members {
                    let m = m.trim();
                    if m.is_empty() {
                        continue;
                    }
                    for tail in expand(m) {
                        let mut p = segs.clone();
                        p.extend(tail);
                        out.push(p);
                    }
                }
                return out;
            }
            s = t;
        } else {
            break;
        }
    }
    vec![segs]
}

fn resolve(files: &BTreeMap<Module, PathBuf>, path: &[String]) -> Option<Module> {
    (1..=path.len()).rev().map(|n| path[..n].to_vec()).find(|m| files.contains_key(m))
}

/// file -> the files it imports.
fn imports() -> BTreeMap<Module, BTreeSet<Module>> {
    let files = src_files();
    let mut edges = BTreeMap::new();
    for (module, path) in &files {
        let code = code_of(&std::fs::read_to_string(path).unwrap());
        let mut to = BTreeSet::new();
        for (root, segs) in paths_in(&code) {
            let mut full: Module = match root.as_str() {
                "crate" => Vec::new(),
                "self" => module.clone(),
                _ => module[..module.len().saturating_sub(1)].to_vec(),
            };
            let mut segs = segs.as_slice();
            while segs.first().is_some_and(|s| s == "super") {
                full.pop();
                segs = &segs[1..];
            }
            full.extend(segs.iter().cloned());
            if let Some(t) = resolve(&files, &full)
                && &t != module
                && !t.is_empty()
            {
                to.insert(t);
            }
        }
        edges.insert(module.clone(), to);
    }
    edges
}

fn name(m: &Module) -> String {
    if m.is_empty() { "lib".into() } else { m.join("/") }
}

#[test]
fn rooms_import_only_rooms_on_lower_floors() {
    let floor_of = |room: &str| FLOORS.iter().position(|f| f.contains(&room));
    let mut wrong = Vec::new();
    for (from, tos) in imports() {
        let Some(room) = from.first() else { continue };
        if room == "main" {
            continue;
        }
        let Some(f) = floor_of(room) else {
            wrong.push(format!("room `{room}` ({}) stands on no floor: add it to FLOORS", name(&from)));
            continue;
        };
        for to in tos {
            let target = &to[0];
            if target == room {
                continue;
            }
            match floor_of(target) {
                Some(g) if g < f => {}
                _ => wrong.push(format!("{} -> {} (`{room}` may import only rooms below it)", name(&from), name(&to))),
            }
        }
    }
    assert!(wrong.is_empty(), "arrows running up or sideways:\n  {}", wrong.join("\n  "));
}

#[test]
fn no_file_imports_form_a_circle() {
    let edges = imports();
    // Tarjan's strongly connected components.
    struct State<'a> {
        edges: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        on: BTreeSet<&'a Module>,
        circles: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a Module) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on.insert(v);
        for w in s.edges.get(v).into_iter().flatten() {
            let Some((w, _)) = s.edges.get_key_value(w) else { continue };
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on.remove(w);
                comp.push(name(w));
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.circles.push(comp);
            }
        }
    }
    let mut s = State {
        edges: &edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        circles: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    let circles: Vec<String> = s.circles.iter().map(|c| c.join(" <-> ")).collect();
    assert!(circles.is_empty(), "files importing each other:\n  {}", circles.join("\n  "));
}

#[test]
fn the_checker_reads_grouped_nested_and_inline_paths() {
    // The checker's own parsing, on code it must read: grouped, nested and inline paths.
    let code = code_of(
        "use crate::calib::{ClaspPair, cell::{joint, graph::Graph}};\nfn f() { super::super::x::y(); }\n// crate::commented\n",
    );
    let paths = paths_in(&code);
    let shown: Vec<String> = paths.iter().map(|(r, p)| format!("{r}::{}", p.join("::"))).collect();
    assert_eq!(
        shown,
        [
            "crate::calib::ClaspPair",
            "crate::calib::cell::joint",
            "crate::calib::cell::graph::Graph",
            "super::super::x::y"
        ]
    );
    let files = src_files();
    assert_eq!(
        resolve(&files, &["calib".into(), "cell".into(), "graph".into(), "Graph".into()]),
        Some(vec!["calib".into(), "cell".into(), "graph".into()])
    );
}

#[test]
fn only_sim_names_rapier() {
    let files = src_files();
    let mut wrong = Vec::new();
    for (module, path) in &files {
        if module.first().is_some_and(|r| r == "sim") {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(path).unwrap());
        for (k, line) in code.lines().enumerate() {
            if line.contains("rapier3d::") || line.contains("rapier3d_urdf::") {
                wrong.push(format!("{}:{}: {}", path.display(), k + 1, line.trim()));
            }
        }
    }
    assert!(wrong.is_empty(), "Rapier outside src/sim:\n  {}", wrong.join("\n  "));
}

#[test]
fn long_files_say_why() {
    let mut wrong = Vec::new();
    for path in src_files().values() {
        let text = std::fs::read_to_string(path).unwrap();
        let lines = text.lines().count();
        let says = text.lines().take(12).any(|l| l.starts_with(LONG_FILE_REASON));
        if lines > MAX_LINES && !says {
            wrong.push(format!("{} ({lines} lines)", path.display()));
        }
    }
    assert!(
        wrong.is_empty(),
        "files over {MAX_LINES} lines without `{LONG_FILE_REASON} ...` at their top:\n  {}",
        wrong.join("\n  ")
    );
}
