//! Integrators: the braking run and the lap (or race) run, with their traces,
//! summaries and lap splits, and the one definition of the rules a run must meet.
//!
//! - [`strategy`]: the strategy and its actions, and how the brake acts;
//! - [`course`]: the track cut into integration steps;
//! - [`stepper`]: the lap integrator, one step at a time;
//! - [`lap`]: a whole run from rest and its summary;
//! - [`rules`]: whether a run is legal, which rules it broke, and the penalty;
//! - [`drivable`]: whether a plan is drivable (time margin, minimum action, pulses);
//! - [`instructions`]: a lap plan grouped as a driver says it;
//! - [`robustness`]: a plan as a driver drives it (Monte Carlo of execution error
//!   and an uncertain car);
//! - [`splits`], [`trace`]: per-lap figures and the sampled trace.

pub mod braking;
pub mod course;
pub mod drivable;
pub mod instructions;
pub mod lap;
pub mod ledger;
pub mod robustness;
pub mod rules;
pub mod splits;
pub mod stepper;
pub mod strategy;
pub mod summary;
pub mod trace;

pub use braking::{
    BrakingQuadrature, BrakingSetup, BrakingSummary, integrate_braking, simulate_braking,
    simulate_braking_with,
};
pub use course::{Course, MAX_STEP_M};
pub use lap::{LapEnd, LapSummary, StopOutcome, StopRecord, simulate_lap};
pub use rules::{Shortfalls, Verdict, Violation, verdict};
pub use splits::{LapSplit, lap_splits, lap_trace};
pub use stepper::{LapState, LapStepper};
pub use strategy::{Action, BrakeMode, Strategy};
pub use trace::TracePoint;
