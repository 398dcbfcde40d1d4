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
    mut trace: Option<&mut Vec<TracePoint>>,
) -> LapSummary {
    let stepper = LapStepper::new(scenario, course, brake);
    let mut st = LapState::at_rest();
    let last = z.len().saturating_sub(1);
    let action_at = |i: usize| z.get(course.segment[i].min(last)).copied();
    if trace.is_some() {
        let first = action_at(0).unwrap_or(Action::Coast);
        let op = stepper.forces(0.0, first, 0.0, 0.0, 0.0).op;
        push(&mut trace, &st, &op, stepper.inv_r);
    }
    let mut stops = Vec::new();
    for i in 0..course.s_m.len() {
        let action = action_at(i).unwrap_or(Action::Coast);
        let ended = stepper.advance(&mut st, i, action, &mut trace);
        stops.extend(st.last_stop.take());
        if ended {
            break;
        }
    }
    let mut summary = stepper.summary(&st);
    summary.stops = stops;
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
