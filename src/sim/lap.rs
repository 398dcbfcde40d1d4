//! The lap (or race) run: [`simulate_lap`] integrates a strategy from rest over
//! every step of the course with the [`LapStepper`] and sums it up in a
//! [`LapSummary`]. Whether the run is legal is for [`super::rules`] to say.
//!
//! A race ([`crate::model::race`]) is the same run over every lap in turn, the lap
//! course repeated: the speed at a lap line carries on.

use super::course::Course;
use super::stepper::{LapState, LapStepper, push};
use super::strategy::{Action, BrakeMode};
pub use super::summary::{LapEnd, LapSummary, StopOutcome, StopRecord, energy_balance_tolerance_j};
use super::trace::TracePoint;
use crate::model::Scenario;

/// Simulates the race (one lap unless the scenario's race says more) from rest with
/// strategy `z`, one action per race segment (values beyond its end repeat the last).
pub fn simulate_lap(
    scenario: &Scenario,
    course: &Course,
    z: &[Action],
    brake: BrakeMode,
    trace: Option<&mut Vec<TracePoint>>,
) -> LapSummary {
    let summary = simulate_from(scenario, course, z, brake, LapState::at_rest(), 0, trace);
    debug_assert!(
        summary
            .energy_balance_residual_j(scenario.vehicle.mass_kg)
            .abs()
            <= energy_balance_tolerance_j(summary.traction_work_j),
        "the lap's energy balance does not close: {} J",
        summary.energy_balance_residual_j(scenario.vehicle.mass_kg)
    );
    summary
}

/// Simulates the rest of a race from `start` (a state at the start of race segment
/// `first_segment`, e.g. [`LapStepper::state_at`] with the race clock set) with
/// strategy `z` (indexed by race segment; the entries before `first_segment` are
/// not used). The summary's time is the race clock at the end; its energies are
/// those spent from `start` on (as is the trace's energy, if one is kept).
pub fn simulate_from(
    scenario: &Scenario,
    course: &Course,
    z: &[Action],
    brake: BrakeMode,
    start: LapState,
    first_segment: usize,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> LapSummary {
    let stepper = LapStepper::new(scenario, course, brake);
    let mut st = start;
    let last = z.len().saturating_sub(1);
    let action_at = |i: usize| z.get(course.segment[i].min(last)).copied();
    let first_step =
        course.segment_first_step[first_segment.min(course.segment_first_step.len() - 1)];
    if trace.is_some() {
        let first = action_at(first_step.min(course.s_m.len() - 1)).unwrap_or(Action::Coast);
        let op = stepper.forces(st.speed_mps, first, 0.0, 0.0, 0.0).op;
        push(&mut trace, &st, &op, stepper.inv_r);
    }
    let mut stops = Vec::new();
    for i in first_step..course.s_m.len() {
        let action = action_at(i).unwrap_or(Action::Coast);
        let ended = stepper.advance(&mut st, i, action, &mut trace);
        stops.extend(st.last_stop.take());
        if ended {
            break;
        }
    }
    let mut summary = stepper.summary(&st);
    summary.stops = stops;
    summary
}
