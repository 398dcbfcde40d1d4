//! File formats and I/O: CSV tables and JSON input files, the vehicle TOML, the
//! powertrain maps, track files and track import, scenario files, the assets
//! embedded in the binary, telemetry sources (a growing file, MQTT), and the one
//! atomic write every output goes through.
//! The model types stay free of file formats; the readers here add their
//! `from_csv` / `from_toml` / `from_json` / `load` constructors.

pub mod atomic;
pub mod embedded;
pub mod import;
pub mod input;
pub mod json_files;
pub mod log_csv;
pub mod plot_png;
pub mod powertrain_csv;
pub mod scenario_file;
pub mod telemetry;
pub mod track_csv;
pub mod vehicle_toml;

pub use atomic::write_png;
pub use atomic::{WriteError, write_atomic};
pub use embedded::DEFAULT_TRACK;
pub use track_csv::TRACK_COLUMNS;
