//! A small, strict CSV reader: one header line, comma-separated fields, optional double
//! quotes, blank lines and lines starting with `#` skipped. Every error names the file, the
//! 1-based line and the column.

use std::path::{Path, PathBuf};

/// A problem with an input file.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file has no header line.
    #[error("{path}: empty file (expected a header line)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The header is not the one expected.
    #[error("{path}:{line}: bad header: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// Line of the header.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A field is malformed.
    #[error("{path}:{line}: column `{column}`: {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A row as a whole is malformed.
    #[error("{path}:{line}: {message}")]
    Row {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// One data row with its line number.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvRow {
    /// 1-based line in the file.
    pub line: usize,
    /// The fields, trimmed.
    pub fields: Vec<String>,
}

/// A parsed table.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    /// Where it came from (for messages).
    pub path: PathBuf,
    /// Line of the header.
    pub header_line: usize,
    /// Header names, trimmed.
    pub header: Vec<String>,
    /// Data rows, each with as many fields as the header.
    pub rows: Vec<CsvRow>,
}

impl CsvTable {
    /// An error at a field of a row.
    pub fn field_error(&self, row: &CsvRow, col: usize, message: impl Into<String>) -> DataError {
        DataError::Field {
            path: self.path.clone(),
            line: row.line,
            column: self.header.get(col).cloned().unwrap_or_else(|| format!("#{}", col + 1)),
            message: message.into(),
        }
    }

    /// The clasp id in column 0 of `row`: not empty and not seen before (recorded in `seen`).
    pub fn clasp_id(&self, row: &CsvRow, seen: &mut std::collections::HashSet<String>) -> Result<String, DataError> {
        let id = row.fields[0].clone();
        if id.is_empty() {
            return Err(self.field_error(row, 0, "empty clasp id"));
        }
        if !seen.insert(id.clone()) {
            return Err(self.field_error(row, 0, format!("clasp `{id}` appears twice")));
        }
        Ok(id)
    }

    /// Parses field `col` of `row` as a finite number.
    pub fn number(&self, row: &CsvRow, col: usize) -> Result<f64, DataError> {
        let text = &row.fields[col];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(self.field_error(row, col, format!("`{text}` is not finite ({v})"))),
            Err(_) if text.is_empty() => Err(self.field_error(row, col, "empty field (expected a number)")),
            Err(_) => Err(self.field_error(row, col, format!("`{text}` is not a number"))),
        }
    }
}

fn split_line(text: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut cur = String::new();
    let mut chars = text.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => cur.push(c),
            (false, '"') if cur.trim().is_empty() && !was_quoted => {
                cur.clear();
                quoted = true;
                was_quoted = true;
            }
            (false, '"') => return Err("stray quote inside a field".into()),
            (false, ',') => {
                fields.push(std::mem::take(&mut cur).trim().to_string());
                was_quoted = false;
            }
            (false, c) => {
                if was_quoted && !c.is_whitespace() {
                    return Err("text after a closing quote".into());
                }
                cur.push(c)
            }
        }
    }
    if quoted {
        return Err("unterminated quote".into());
    }
    fields.push(cur.trim().to_string());
    Ok(fields)
}

/// Parses CSV text; `path` only labels messages.
///
/// The text must end with a newline: a file cut short by a write that did not finish (a full
/// disk, a killed writer) ends inside its last line, often inside a number that would still
/// parse, so a missing final newline is refused, naming the line.
pub fn parse_csv(text: &str, path: &Path) -> Result<CsvTable, DataError> {
    if !text.is_empty() && !text.ends_with('\n') {
        let last = text.lines().count();
        return Err(DataError::Row {
            path: path.to_path_buf(),
            line: last,
            message: "the file does not end with a newline: it may have been cut short (a write that did not \
                      finish); a complete file ends its last line with a newline"
                .into(),
        });
    }
    let mut header: Option<(usize, Vec<String>)> = None;
    let mut rows = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let trimmed = raw.trim_start_matches('\u{feff}').trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let fields =
            split_line(trimmed).map_err(|message| DataError::Row { path: path.to_path_buf(), line, message })?;
        match &header {
            None => header = Some((line, fields)),
            Some((_, h)) => {
                if fields.len() != h.len() {
                    return Err(DataError::Row {
                        path: path.to_path_buf(),
                        line,
                        message: format!("{} fields, but the header has {}", fields.len(), h.len()),
                    });
                }
                rows.push(CsvRow { line, fields });
            }
        }
    }
    let Some((header_line, header)) = header else {
        return Err(DataError::Empty { path: path.to_path_buf() });
    };
    Ok(CsvTable { path: path.to_path_buf(), header_line, header, rows })
}

/// Reads and parses a CSV file.
pub fn read_csv(path: &Path) -> Result<CsvTable, DataError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| DataError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    parse_csv(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_comments_and_blank_lines() {
        let t = parse_csv("# made by hand\nclasp,x\n\n\"a, b\",1.5\n  c , 2\n", Path::new("t.csv")).unwrap();
        assert_eq!(t.header, ["clasp", "x"]);
        assert_eq!(t.rows[0].fields, ["a, b", "1.5"]);
        assert_eq!((t.rows[1].line, t.rows[1].fields[0].as_str()), (5, "c"));
    }

    #[test]
    fn ragged_row_names_its_line() {
        let e = parse_csv("a,b\n1,2\n3\n", Path::new("r.csv")).unwrap_err();
        assert_eq!(e.to_string(), "r.csv:3: 1 fields, but the header has 2");
    }

    #[test]
    fn a_file_cut_inside_its_last_line_is_refused() {
        // as a full disk leaves it: the last row ends inside a number that still parses
        let e = parse_csv("a,b\n1,2\n3,0.12", Path::new("cut.csv")).unwrap_err().to_string();
        assert!(e.starts_with("cut.csv:3: the file does not end with a newline"), "{e}");
        assert!(parse_csv("a,b\n1,2\n3,0.12\n", Path::new("whole.csv")).is_ok());
    }

    #[test]
    fn numbers_refuse_nan_and_text() {
        let t = parse_csv("a,b\nnan,x\n", Path::new("n.csv")).unwrap();
        let e = t.number(&t.rows[0], 0).unwrap_err().to_string();
        assert_eq!(e, "n.csv:2: column `a`: `nan` is not finite (NaN)");
        let e = t.number(&t.rows[0], 1).unwrap_err().to_string();
        assert_eq!(e, "n.csv:2: column `b`: `x` is not a number");
    }
}
