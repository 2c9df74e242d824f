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
