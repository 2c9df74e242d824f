//! Files read by people and by the program: CSV tables with errors that name file, line and column.

mod cell_readings;
mod csv;
mod points;
mod readings;

pub use cell_readings::{CellReading, parse_cell_readings, write_cell_readings};
pub use csv::{CsvRow, CsvTable, DataError, parse_csv, read_csv};
pub use points::{ClaspPair, POINTS_HEADER, parse_points, read_points, write_points};
pub use readings::{ClaspReading, JointReadings, parse_readings, read_readings, write_readings};
