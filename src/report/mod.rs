//! What a person or a program reads of a calibration: the terminal report and the JSON file.

mod cell;
mod identify;
mod json;
pub mod ros;
mod text;

pub use cell::{CellJson, LoopJson, cell_identification_json, cell_identification_text, cell_json, cell_text};
pub use identify::{IdentifiedJson, identification_text, identified_json};
pub use json::{CalibrationJson, TransformJson, calibration_json};
pub use text::{format_transform, text_report};

/// Writes any serialisable document as pretty JSON, creating the parent folder.
pub fn write_json<T: serde::Serialize>(path: &std::path::Path, doc: &T) -> Result<(), crate::output::OutputError> {
    use crate::output::IoContext as _;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).at(dir, "create the folder")?;
    }
    let text = crate::output::json_text(path, doc)?;
    crate::output::write_atomic(path, text)
}
