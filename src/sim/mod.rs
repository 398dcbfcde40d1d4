//! Integrators: the braking run and the lap (or race) run, with their traces,
//! summaries and lap splits.

pub mod braking;
pub mod lap;
pub mod splits;
pub mod trace;

pub use braking::{
    BrakingSetup, BrakingSummary, integrate_braking, simulate_braking, simulate_braking_with,
};
pub use lap::{
    BrakeMode, Course, LapEnd, LapState, LapStepper, LapSummary, Strategy, simulate_lap,
};
pub use splits::{LapSplit, lap_splits, lap_trace};
pub use trace::TracePoint;
