//! The joint-readings CSV: `clasp`, then one column per actuated joint of robot A named
//! `a.<urdf joint name>` and of robot B named `b.<urdf joint name>` (rad or m), in any order,
//! one row per clasp.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use super::{CsvTable, DataError, parse_csv};

/// One clasp's joint readings, in each chain's joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaspReading {
    /// Clasp id.
    pub id: String,
    /// Line in the file (0 if not from a file).
    pub line: usize,
    /// Robot A's joints.
    pub q_a: Vec<f64>,
    /// Robot B's joints.
    pub q_b: Vec<f64>,
}

/// Readings of both robots at every clasp.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReadings {
    /// The clasps in file order.
    pub clasps: Vec<ClaspReading>,
}

/// Parses readings text; columns are matched to `joints_a` / `joints_b` by name.
pub fn parse_readings(
    text: &str,
    path: &Path,
    joints_a: &[String],
    joints_b: &[String],
) -> Result<JointReadings, DataError> {
    let t = parse_csv(text, path)?;
    from_table(&t, joints_a, joints_b)
}

/// Reads a readings CSV file.
pub fn read_readings(path: &Path, joints_a: &[String], joints_b: &[String]) -> Result<JointReadings, DataError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| DataError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    parse_readings(&text, path, joints_a, joints_b)
}

fn from_table(t: &CsvTable, joints_a: &[String], joints_b: &[String]) -> Result<JointReadings, DataError> {
    let header_err = |message: String| DataError::Header { path: t.path.clone(), line: t.header_line, message };
    if t.header.first().map(String::as_str) != Some("clasp") {
        return Err(header_err(format!("the first column must be `clasp`, got `{}`", t.header[0])));
    }
    let mut col_of: HashMap<&str, usize> = HashMap::new();
    for (i, h) in t.header.iter().enumerate().skip(1) {
        if col_of.insert(h.as_str(), i).is_some() {
            return Err(header_err(format!("column `{h}` appears twice")));
        }
    }
    let want: Vec<String> =
        joints_a.iter().map(|j| format!("a.{j}")).chain(joints_b.iter().map(|j| format!("b.{j}"))).collect();
    for w in &want {
        if !col_of.contains_key(w.as_str()) {
            return Err(header_err(format!("missing column `{w}` (a joint of robot {})", &w[..1].to_uppercase())));
        }
    }
    for h in t.header.iter().skip(1) {
        if !want.contains(h) {
            let hint = if h.starts_with("a.") || h.starts_with("b.") {
                "not an actuated joint of that robot's chain"
            } else {
                "joint columns are named `a.<joint>` or `b.<joint>`"
            };
            return Err(header_err(format!("unexpected column `{h}`: {hint}")));
        }
    }
    let mut seen = std::collections::HashSet::new();
    let mut clasps = Vec::new();
    for row in &t.rows {
        let id = t.clasp_id(row, &mut seen)?;
        let read = |names: &[String], prefix: &str| -> Result<Vec<f64>, DataError> {
            names.iter().map(|j| t.number(row, col_of[format!("{prefix}.{j}").as_str()])).collect()
        };
        clasps.push(ClaspReading { id, line: row.line, q_a: read(joints_a, "a")?, q_b: read(joints_b, "b")? });
    }
    if clasps.is_empty() {
        return Err(DataError::Row {
            path: t.path.clone(),
            line: t.header_line,
            message: "no clasp rows after the header".into(),
        });
    }
    Ok(JointReadings { clasps })
}

/// Writes readings (shortest round-trip float formatting: reading back is exact).
pub fn write_readings(r: &JointReadings, joints_a: &[String], joints_b: &[String]) -> String {
    let mut s = String::from("clasp");
    for j in joints_a {
        let _ = write!(s, ",a.{j}");
    }
    for j in joints_b {
        let _ = write!(s, ",b.{j}");
    }
    s.push('\n');
    for c in &r.clasps {
        s.push_str(&c.id);
        for v in c.q_a.iter().chain(&c.q_b) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}
