//! Integrators: the braking run and the lap run, with their traces and summaries.

pub mod braking;
pub mod lap;
pub mod trace;

pub use braking::{
    BrakingSetup, BrakingSummary, integrate_braking, simulate_braking, simulate_braking_with,
};
pub use lap::{
    BrakeMode, Course, LapEnd, LapState, LapStepper, LapSummary, Strategy, simulate_lap,
};
pub use trace::TracePoint;
