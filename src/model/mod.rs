//! Physics data and laws: vehicle, powertrain maps, resistance, track geometry, the
//! lap limits and race rules, and the scenario that bundles them. No file formats
//! (those are in [`crate::io`]) and no GPU or UI code here.

pub mod action;
pub mod drivability;
pub mod error;
pub mod geo;
pub mod geometry;
pub mod interp;
pub mod landmarks;
pub mod limits;
pub mod map_view;
pub mod motor;
pub mod path_smoothing;
pub mod powertrain;
pub mod race;
pub mod resistance;
pub mod scenario;
pub mod track;
pub mod vehicle;
pub mod vehicle_file;
pub mod weather;

pub use action::Action;
pub use drivability::Drivability;
pub use error::ModelError;
pub use limits::Limits;
pub use map_view::Machine;
pub use powertrain::{Mode, OperatingPoint, Powertrain};
pub use race::{Race, RestLine, SegmentRule};
pub use resistance::Resistance;
pub use scenario::Scenario;
pub use track::Track;
pub use vehicle::Vehicle;
pub use weather::Weather;
