//! System identification: the model's parameters fitted to measurements (nalgebra
//! least squares): the road-load curve from coast-down runs and the powertrain's
//! loss maps from scattered test-bench points; and logged runs cut into laps, the
//! measurements the model is held against (GPS positions matched onto the track), and
//! the road load and drive efficiency recalibrated from them.

pub mod coastdown;
pub mod compare;
pub mod gps_match;
pub mod lap_fit;
pub mod log_laps;
pub mod loss_map;

pub use coastdown::{CoastSample, CoastdownFit, fit_coastdown, read_coastdown};
pub use loss_map::{BenchPoint, LossFit, fit_loss_map, loss_map_csv, read_bench};
