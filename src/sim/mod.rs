//! Integrators: the braking run and the lap run, with their traces and summaries.

pub mod braking;
pub mod lap;
pub mod trace;

pub use braking::{BrakingSetup, BrakingSummary, simulate_braking};
pub use lap::{BrakeMode, Course, LapEnd, LapSummary, Strategy, simulate_lap};
pub use trace::TracePoint;
