//! The price of drivability: what a drivable plan spends above the optimum of the
//! same scenario with no drivability constraint (the paper's problem), solved by
//! the DP. Shown by `optimize strategy`, the app and the README's table.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::dp::{DpSettings, optimize_strategy_dp_observed};
use crate::model::Scenario;
use crate::sim::BrakeMode;

/// A plan's energy against the unconstrained optimum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Price {
    /// The unconstrained DP optimum, J, and its race time, s.
    pub unconstrained_j: f64,
    pub unconstrained_time_s: f64,
    /// The plan's energy above it, J and %.
    pub extra_j: f64,
    pub extra_percent: f64,
}

impl Price {
    /// `energy_j` against an unconstrained optimum.
    pub fn of(energy_j: f64, unconstrained_j: f64, unconstrained_time_s: f64) -> Self {
        let extra_j = energy_j - unconstrained_j;
        Self {
            unconstrained_j,
            unconstrained_time_s,
            extra_j,
            extra_percent: 100.0 * extra_j / unconstrained_j.abs().max(1e-9),
        }
    }
}

/// The unconstrained DP optimum of `scenario` (energy J, time s), for pricing a
/// plan; `None` when the scenario asks for no drivability at all (the plan is then
/// its own reference), when the optimum is infeasible, or when cancelled.
pub fn unconstrained_optimum(
    scenario: &Scenario,
    brake: BrakeMode,
    cancel: &AtomicBool,
) -> Option<(f64, f64)> {
    if !scenario.drivability.constrains(scenario.limits.segment_m) {
        return None;
    }
    let o = optimize_strategy_dp_observed(
        &scenario.unconstrained(),
        brake,
        &DpSettings::default(),
        cancel,
        |_| {},
    )?;
    o.feasible
        .then_some((o.summary.energy_j, o.summary.lap_time_s))
}
