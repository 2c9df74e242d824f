//! What a person or a program reads: the terminal reports, the JSON and CSV files of a
//! calibration, a run (`run`, `run_cell`) and a validation (`validate`).

mod cell;
mod identify;
mod json;
mod plan;
mod plan_cell;
pub mod ros;
#[cfg(feature = "sim")]
mod run;
#[cfg(feature = "sim")]
mod run_cell;
#[cfg(feature = "sim")]
pub mod stress;
mod text;
#[cfg(feature = "sim")]
mod validate;

pub use cell::{CellJson, LoopJson, cell_identification_json, cell_identification_text, cell_json, cell_text};
pub use identify::{IdentifiedJson, identification_text, identified_json};
pub use json::{CalibrationJson, TransformJson, calibration_json};
pub use plan::{ClaspJson, PlanJson, PlanReport, UntilJson, plan_csv, plan_json, plan_text, sigma_line};
pub use plan_cell::{PairPlanReport, cell_plan_header, cell_plan_json, pair_plan_json, pair_plan_text};
#[cfg(feature = "sim")]
pub use run::{run_json, run_report, truth_csv, write_outputs};
#[cfg(feature = "sim")]
pub use run_cell::{cell_run_json, cell_run_report, cell_truth_csv, write_cell_outputs};
pub use text::{format_transform, text_report};
#[cfg(feature = "sim")]
pub use validate::{validate_json, validate_table};

/// Writes any serialisable document as pretty JSON, creating the parent folder.
pub fn write_json<T: serde::Serialize>(path: &std::path::Path, doc: &T) -> Result<(), crate::output::OutputError> {
    use crate::output::IoContext as _;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).at(dir, "create the folder")?;
    }
    let text = crate::output::json_text(path, doc)?;
    crate::output::write_atomic(path, text)
}
