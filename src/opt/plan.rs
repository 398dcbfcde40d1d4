//! What every strategy search shares: how a plan is judged ([`PlanJudge`]: its
//! run, its penalised cost against the plan's time limit, the drivability
//! repair) and what a search returns ([`StrategyOutcome`]). The plain GA, the band
//! GA, its memetic step and the DP all use these; none of them owns them.

use serde::Serialize;

use crate::model::{Scenario, SegmentRule};
use crate::sim::drivable;
use crate::sim::rules::cost_j;
use crate::sim::{Action, BrakeMode, Course, LapSummary, simulate_lap};

/// How every strategy search judges a plan, in one place (the plain GA, the band
/// GA and the memetic step share it): the run of a plan, its penalised cost
/// against the plan's time limit ([`Scenario::planning`], so a search keeps the
/// drivability margin), and the drivability repair where the choices constrain
/// the actions.
pub struct PlanJudge<'a> {
    pub scenario: &'a Scenario,
    pub course: &'a Course,
    pub brake: BrakeMode,
    planning: Scenario,
    rules: Vec<SegmentRule>,
    /// Whether the drivability choices constrain the actions (else no repair).
    repairs: bool,
}

impl<'a> PlanJudge<'a> {
    pub fn new(scenario: &'a Scenario, course: &'a Course, brake: BrakeMode) -> Self {
        Self {
            scenario,
            course,
            brake,
            planning: scenario.planning(),
            rules: scenario.segment_rules(),
            repairs: scenario
                .drivability
                .constrains_actions(scenario.limits.segment_m),
        }
    }

    /// The scenario's segment rules.
    pub fn rules(&self) -> &[SegmentRule] {
        &self.rules
    }

    /// Whether the drivability choices constrain the actions.
    pub fn repairs(&self) -> bool {
        self.repairs
    }

    /// The run of a plan.
    pub fn run(&self, z: &[Action]) -> LapSummary {
        simulate_lap(self.scenario, self.course, z, self.brake, None)
    }

    /// The penalised cost of a run (against the plan's time limit).
    pub fn cost_of(&self, run: &LapSummary) -> f64 {
        cost_j(&self.planning, run)
    }

    /// The drivability repair ([`drivable::repair`]) where the choices ask for it.
    pub fn repair(&self, z: &mut [Action]) {
        if self.repairs {
            drivable::repair(self.scenario, &self.rules, z);
        }
    }
}

/// An optimised strategy and how it was found.
#[derive(Debug, Clone, Serialize)]
pub struct StrategyOutcome {
    pub z: Vec<Action>,
    pub summary: LapSummary,
    pub feasible: bool,
    pub generations: usize,
    pub evaluations: usize,
    /// The GA's best cost after each generation (the band GA adds one entry: after
    /// its memetic step); empty for the other solvers.
    pub history: Vec<f64>,
    /// The DP's multiplier of the time limit, J/s (None for the other solvers).
    pub lambda_j_per_s: Option<f64>,
    /// The DP's resolution check: how far the energy moves on a halved speed grid, J
    /// (when asked for; None for the other solvers).
    pub resolution_j: Option<f64>,
    /// The DP's optimum without the drivability constraints, from the same
    /// transitions (energy J, time s; when asked for: None for the other solvers).
    pub unconstrained: Option<(f64, f64)>,
    /// The energy the DP's refinement on a finer tube saved, J (where it ran;
    /// None for the other solvers).
    pub refined_j: Option<f64>,
}
