//! A cell's joint-readings CSV: `clasp`, `pair` (`<gripper>/<probe>`, robot names), then one
//! column per actuated joint of every robot, `<robot>.<urdf joint name>` (rad or m), in any
//! order. A row fills the joints of its pair's two robots; the other robots' columns may be
//! empty.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use super::{DataError, parse_csv};

/// One clasp of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellReading {
    /// Clasp id.
    pub id: String,
    /// Line in the file (0 if not from a file).
    pub line: usize,
    /// Index of its pair in the pairs given.
    pub pair: usize,
    /// The gripper robot's joints, chain order.
    pub q_gripper: Vec<f64>,
    /// The probe robot's joints.
    pub q_probe: Vec<f64>,
}

/// Parses a cell's readings. `robots` gives each robot's name and joint names, `pairs` each
/// pair's (gripper, probe) robot indices.
pub fn parse_cell_readings(
    text: &str,
    path: &Path,
    robots: &[(String, Vec<String>)],
    pairs: &[(usize, usize)],
) -> Result<Vec<CellReading>, DataError> {
    let t = parse_csv(text, path)?;
    let header_err = |message: String| DataError::Header { path: t.path.clone(), line: t.header_line, message };
    if t.header.first().map(String::as_str) != Some("clasp") || t.header.get(1).map(String::as_str) != Some("pair") {
        return Err(header_err("a cell's readings start with the columns `clasp,pair`".into()));
    }
    let mut col_of: HashMap<&str, usize> = HashMap::new();
    for (i, h) in t.header.iter().enumerate().skip(2) {
        if col_of.insert(h.as_str(), i).is_some() {
            return Err(header_err(format!("column `{h}` appears twice")));
        }
    }
    let column = |r: usize, j: &str| format!("{}.{j}", robots[r].0);
    for h in t.header.iter().skip(2) {
        let known = robots.iter().enumerate().any(|(r, (_, js))| js.iter().any(|j| column(r, j) == *h));
        if !known {
            return Err(header_err(format!(
                "unexpected column `{h}`: joint columns are `<robot>.<joint>` for the cell's robots ({})",
                robots.iter().map(|r| r.0.as_str()).collect::<Vec<_>>().join(", ")
            )));
        }
    }
    let names: Vec<String> = pairs.iter().map(|&(g, p)| format!("{}/{}", robots[g].0, robots[p].0)).collect();
    let mut seen = std::collections::HashSet::new();
    let mut out = vec![];
    for row in &t.rows {
        let id = t.clasp_id(row, &mut seen)?;
        let pair_text = &row.fields[1];
        let Some(pair) = names.iter().position(|n| n == pair_text) else {
            return Err(t.field_error(
                row,
                1,
                format!("`{pair_text}` is not a pair of the cell (gripper/probe: {})", names.join(", ")),
            ));
        };
        let read = |r: usize| -> Result<Vec<f64>, DataError> {
            robots[r]
                .1
                .iter()
                .map(|j| {
                    let name = column(r, j);
                    let Some(&c) = col_of.get(name.as_str()) else {
                        return Err(header_err(format!(
                            "missing column `{name}` (a joint of robot `{}`)",
                            robots[r].0
                        )));
                    };
                    t.number(row, c)
                })
                .collect()
        };
        let (g, p) = pairs[pair];
        out.push(CellReading { id, line: row.line, pair, q_gripper: read(g)?, q_probe: read(p)? });
    }
    if out.is_empty() {
        return Err(DataError::Row {
            path: t.path.clone(),
            line: t.header_line,
            message: "no clasp rows after the header".into(),
        });
    }
    Ok(out)
}

/// Writes a cell's readings (shortest round-trip floats; other robots' columns empty).
pub fn write_cell_readings(
    readings: &[CellReading],
    robots: &[(String, Vec<String>)],
    pairs: &[(usize, usize)],
) -> String {
    let mut s = String::from("clasp,pair");
    for (name, joints) in robots {
        for j in joints {
            let _ = write!(s, ",{name}.{j}");
        }
    }
    s.push('\n');
    for c in readings {
        let (g, p) = pairs[c.pair];
        let _ = write!(s, "{},{}/{}", c.id, robots[g].0, robots[p].0);
        for (r, (_, joints)) in robots.iter().enumerate() {
            for k in 0..joints.len() {
                let v = if r == g {
                    Some(c.q_gripper[k])
                } else if r == p {
                    Some(c.q_probe[k])
                } else {
                    None
                };
                match v {
                    Some(v) => {
                        let _ = write!(s, ",{v}");
                    }
                    None => s.push(','),
                }
            }
        }
        s.push('\n');
    }
    s
}
