//! The integration tests: one binary, one module per stage.

mod architecture;
mod calib_bad_input;
mod calib_cell;
mod calib_forms;
mod calib_identify;
mod calib_noise_free;
mod calib_outliers;
mod calib_statistics;
#[cfg(feature = "sim")]
mod cells;
mod cli_calibrate;
mod cli_readings;
mod common;
mod kinematics_bad_urdf;
mod kinematics_models;
#[cfg(feature = "sim")]
mod nothing_silent;
mod plan;
#[cfg(feature = "sim")]
mod real_arms;
#[cfg(feature = "record")]
mod recording;
mod scene_files;
mod scene_reference;
#[cfg(feature = "sim")]
mod sim_encoders;
#[cfg(feature = "sim")]
mod sim_fk_agrees;
#[cfg(feature = "sim")]
mod streams;
#[cfg(feature = "sim")]
mod stress;
#[cfg(feature = "sim")]
mod testbed;
