//! Physics data and laws: vehicle, powertrain maps, resistance, tracks and the
//! scenario that bundles them. No GPU or UI code here.

pub mod error;
pub mod fit;
pub mod geometry;
pub mod import;
pub mod input;
pub mod interp;
pub mod powertrain;
pub mod race;
pub mod resistance;
pub mod scenario;
pub mod scenario_file;
pub mod track;
pub mod vehicle;

pub use error::ModelError;
pub use powertrain::{Mode, OperatingPoint, Powertrain};
pub use race::{Race, RestLine, SegmentRule};
pub use resistance::Resistance;
pub use scenario::Scenario;
pub use track::Track;
pub use vehicle::Vehicle;
