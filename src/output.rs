//! Errors of the files a run, a campaign or a recording writes and reads back: each names the
//! file and what failed.

use std::path::{Path, PathBuf};

/// A file that could not be written, read or understood.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The file system refused.
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was tried ("write", "create", ...).
        action: &'static str,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file holds something else than expected.
    #[error("{}{}: {message}", path.display(), line.map_or(String::new(), |l| format!(":{l}")))]
    Content {
        /// The file.
        path: PathBuf,
        /// Its 1-based line, where one is to blame.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A set of files could not be written whole; the folder keeps its earlier set.
    #[error("{}: {names} not written, the folder's earlier files are left as they were: {source}", dir.display())]
    SetNotWritten {
        /// The folder.
        dir: PathBuf,
        /// The files of the set.
        names: String,
        /// Why.
        #[source]
        source: Box<OutputError>,
    },
    /// A plot could not be drawn.
    #[error("{}: cannot draw: {message}", path.display())]
    Plot {
        /// The image.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A recording could not be opened or written.
    #[error("recording{}: {message}", path.as_ref().map_or(String::new(), |p| format!(" {}", p.display())))]
    Recording {
        /// The `.rrd` file (none for a viewer).
        path: Option<PathBuf>,
        /// Why.
        message: String,
    },
}

/// `io::Result` to [`OutputError::Io`] naming the path.
pub trait IoContext<T> {
    /// Names the path and the action of a failed file operation.
    fn at(self, path: &Path, action: &'static str) -> Result<T, OutputError>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn at(self, path: &Path, action: &'static str) -> Result<T, OutputError> {
        self.map_err(|source| OutputError::Io { path: path.to_path_buf(), action, source })
    }
}

/// A document as pretty JSON for `path`.
pub fn json_text<T: serde::Serialize>(path: &Path, doc: &T) -> Result<String, OutputError> {
    serde_json::to_string_pretty(doc).map(|t| t + "\n").map_err(|e| OutputError::Content {
        path: path.to_path_buf(),
        line: None,
        message: e.to_string(),
    })
}

/// A temporary name beside `path` (same folder, so a rename replaces atomically), keeping its
/// extension for writers that choose the format by it (`.png`, `.rrd`).
pub fn temporary_beside(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".tmp-{}-{name}", std::process::id()))
}

/// Renames a finished temporary file (from [`temporary_beside`]) over `path`; on failure the
/// temporary file is removed and `path` keeps what it held.
pub fn commit(tmp: &Path, path: &Path) -> Result<(), OutputError> {
    if let Err(source) = std::fs::rename(tmp, path) {
        let _ = std::fs::remove_file(tmp);
        return Err(OutputError::Io { path: path.to_path_buf(), action: "replace", source });
    }
    sync_folder(path.parent().unwrap_or(Path::new(".")));
    Ok(())
}

/// Writes `bytes` to a temporary file beside `path` and syncs it; the caller renames it.
fn write_temporary(path: &Path, bytes: &[u8]) -> Result<PathBuf, OutputError> {
    use std::io::Write as _;
    let tmp = temporary_beside(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(OutputError::Io { path: path.to_path_buf(), action: "write", source });
    }
    Ok(tmp)
}

/// Syncs a folder, so that renames inside it survive a crash (best effort: not every file
/// system lets a folder be opened).
fn sync_folder(dir: &Path) {
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Writes a file whole or not at all: into a temporary file in the same folder, synced, then
/// renamed over `path`. On any failure `path` keeps what it held before (or stays absent).
pub fn write_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), OutputError> {
    let tmp = write_temporary(path, bytes.as_ref())?;
    commit(&tmp, path)
}

/// Writes a set of files into `dir` as a set: every file is written and synced under a
/// temporary name first, and only when all are whole are they renamed into place. A failure
/// while writing leaves the folder's earlier set untouched, and the error says so.
///
/// The renames themselves are not one atomic step, but a rename within a folder fails only
/// where the target cannot be replaced (a folder in its place, no permission), which is
/// checked before the first.
pub fn write_set(dir: &Path, files: &[(&str, &[u8])]) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).at(dir, "create the folder")?;
    let names: Vec<&str> = files.iter().map(|f| f.0).collect();
    let not_written = |e: OutputError| OutputError::SetNotWritten {
        dir: dir.to_path_buf(),
        names: names.join(", "),
        source: Box::new(e),
    };
    for (name, _) in files {
        let path = dir.join(name);
        if let Ok(m) = std::fs::symlink_metadata(&path)
            && (m.is_dir() || m.permissions().readonly())
        {
            let source = std::io::Error::other(if m.is_dir() { "a folder is in its place" } else { "it is read-only" });
            return Err(not_written(OutputError::Io { path, action: "replace", source }));
        }
    }
    let mut written: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(name);
        match write_temporary(&path, bytes) {
            Ok(tmp) => written.push((tmp, path)),
            Err(e) => {
                for (tmp, _) in &written {
                    let _ = std::fs::remove_file(tmp);
                }
                return Err(not_written(e));
            }
        }
    }
    for (tmp, path) in &written {
        if let Err(source) = std::fs::rename(tmp, path) {
            for (t, _) in &written {
                let _ = std::fs::remove_file(t);
            }
            return Err(OutputError::Io { path: path.clone(), action: "replace", source });
        }
    }
    sync_folder(dir);
    Ok(())
}
