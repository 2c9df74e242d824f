//! The point-pair CSV: `clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m[,weight]`.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Point3;

use super::{CsvTable, DataError, parse_csv};

/// One clasp: the same physical point seen in base A and in base B (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct ClaspPair {
    /// The clasp's id as the user named it (CSV `clasp` column).
    pub id: String,
    /// The clasp point in base A.
    pub p_in_a: Point3<f64>,
    /// The clasp point in base B.
    pub p_in_b: Point3<f64>,
    /// Relative weight (inverse relative variance); 1 for all clasps unless the user says otherwise.
    pub weight: f64,
}

impl ClaspPair {
    /// A pair with weight 1.
    pub fn new(id: impl Into<String>, p_in_a: Point3<f64>, p_in_b: Point3<f64>) -> Self {
        ClaspPair { id: id.into(), p_in_a, p_in_b, weight: 1.0 }
    }
}

/// The required header (an optional `weight` column may follow).
pub const POINTS_HEADER: [&str; 7] = ["clasp", "a_x_m", "a_y_m", "a_z_m", "b_x_m", "b_y_m", "b_z_m"];

/// Parses point-pair CSV text; `path` labels messages.
pub fn parse_points(text: &str, path: &Path) -> Result<Vec<ClaspPair>, DataError> {
    let table = parse_csv(text, path)?;
    pairs_from_table(&table)
}

/// Reads a point-pair CSV file.
pub fn read_points(path: &Path) -> Result<Vec<ClaspPair>, DataError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| DataError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    parse_points(&text, path)
}

fn pairs_from_table(t: &CsvTable) -> Result<Vec<ClaspPair>, DataError> {
    let has_weight = t.header.len() == 8 && t.header[7] == "weight";
    if t.header[..t.header.len().min(7)] != POINTS_HEADER[..] || !(t.header.len() == 7 || has_weight) {
        return Err(DataError::Header {
            path: t.path.clone(),
            line: t.header_line,
            message: format!(
                "expected `{}` (optionally `,weight`), got `{}`",
                POINTS_HEADER.join(","),
                t.header.join(",")
            ),
        });
    }
    let mut seen = HashSet::new();
    let mut pairs = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let id = t.clasp_id(row, &mut seen)?;
        let v: Vec<f64> = (1..7).map(|c| t.number(row, c)).collect::<Result<_, _>>()?;
        let weight = if has_weight { t.number(row, 7)? } else { 1.0 };
        if weight < 0.0 {
            return Err(t.field_error(row, 7, format!("weight {weight} is negative")));
        }
        pairs.push(ClaspPair {
            id,
            p_in_a: Point3::new(v[0], v[1], v[2]),
            p_in_b: Point3::new(v[3], v[4], v[5]),
            weight,
        });
    }
    if pairs.is_empty() {
        return Err(DataError::Row {
            path: t.path.clone(),
            line: t.header_line,
            message: "no clasp rows after the header".into(),
        });
    }
    Ok(pairs)
}

/// Writes pairs in the same format (with the weight column only if some weight differs from 1).
/// Values are printed with Rust's shortest round-trip formatting, so reading back is exact.
pub fn write_points(pairs: &[ClaspPair]) -> String {
    let weighted = pairs.iter().any(|p| p.weight != 1.0);
    let mut s = POINTS_HEADER.join(",");
    if weighted {
        s.push_str(",weight");
    }
    s.push('\n');
    for p in pairs {
        let (a, b) = (p.p_in_a, p.p_in_b);
        let _ = write!(s, "{},{},{},{},{},{},{}", p.id, a.x, a.y, a.z, b.x, b.y, b.z);
        if weighted {
            let _ = write!(s, ",{}", p.weight);
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let pairs = vec![
            ClaspPair::new("1", Point3::new(0.1, 1.0 / 3.0, -2.5e-7), Point3::new(9.0, 8.0, 7.0)),
            ClaspPair { weight: 0.5, ..ClaspPair::new("x", Point3::origin(), Point3::new(1e300, 0.0, -0.0)) },
        ];
        let back = parse_points(&write_points(&pairs), Path::new("mem")).unwrap();
        assert_eq!(back, pairs);
    }

    #[test]
    fn errors_name_line_and_column() {
        let head = "clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m\n";
        let e = parse_points(&format!("{head}1,0,0,0,0,0,0\n1,0,0,0,0,0,0\n"), Path::new("p.csv")).unwrap_err();
        assert_eq!(e.to_string(), "p.csv:3: column `clasp`: clasp `1` appears twice");
        let e = parse_points(&format!("{head}1,0,0,0,0,oops,0\n"), Path::new("p.csv")).unwrap_err();
        assert_eq!(e.to_string(), "p.csv:2: column `b_y_m`: `oops` is not a number");
        let e = parse_points("clasp,x,y\n", Path::new("p.csv")).unwrap_err();
        assert!(e.to_string().starts_with("p.csv:1: bad header: expected `clasp,a_x_m"), "{e}");
    }
}
