//! The solver seam (after argmin's problem / solver / executor / observer split):
//! a strategy problem is a scenario and a brake mode; a [`StrategySolver`] solves
//! it into one [`StrategyOutcome`] type; the [`Control`] it is handed carries the
//! observer and the cancel flag, the same for every solver. The CLI, the app's
//! worker, the benches and the tests all reach the GA, the DP and the
//! pulse-and-glide heuristic through it.

use std::sync::atomic::{AtomicBool, Ordering};

use super::dp::{DpSettings, optimize_strategy_dp_observed};
use super::ga::{GaSettings, Progress};
use super::heuristic::{best_pulse_and_glide, speed_bands_kmh};
use super::strategy::{GaGenome, StrategyOutcome};
use crate::model::Scenario;
use crate::sim::rules::verdict;
use crate::sim::{BrakeMode, Course, simulate_lap};

/// What a running solver is told and asked: report progress, stop when cancelled.
pub struct Control<'a> {
    cancel: Option<&'a AtomicBool>,
    observe: &'a mut (dyn FnMut(&Progress) + Send),
}

impl<'a> Control<'a> {
    /// A control with an observer and, optionally, a cancel flag.
    pub fn new(
        cancel: Option<&'a AtomicBool>,
        observe: &'a mut (dyn FnMut(&Progress) + Send),
    ) -> Self {
        Self { cancel, observe }
    }

    /// Whether the run should stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Tells the observer.
    pub fn observe(&mut self, p: &Progress) {
        (self.observe)(p)
    }

    /// The cancel flag, if any.
    pub fn cancel_flag(&self) -> Option<&'a AtomicBool> {
        self.cancel
    }
}

/// A strategy solver.
pub trait StrategySolver {
    /// The method's name, as the CLI and the JSON call it (`ga`, `dp`, `pulse-and-glide`).
    fn name(&self) -> &'static str;

    /// The best strategy it finds for the scenario's race; `None` when cancelled.
    fn solve(
        &self,
        scenario: &Scenario,
        brake: BrakeMode,
        control: &mut Control<'_>,
    ) -> Option<StrategyOutcome>;
}

/// The genetic algorithm (paper Eq. 18–25) on one of its genomes, seeded with
/// the best pulse and glide.
pub struct GaSolver {
    pub genome: GaGenome,
    pub settings: GaSettings,
}

impl GaSolver {
    /// The GA with `genome`'s settings for the scenario.
    pub fn new(
        genome: GaGenome,
        scenario: &Scenario,
        population: usize,
        generations: usize,
        seed: u64,
    ) -> Self {
        Self {
            genome,
            settings: genome.settings(scenario, population, generations, seed),
        }
    }
}

impl StrategySolver for GaSolver {
    fn name(&self) -> &'static str {
        "ga"
    }

    fn solve(
        &self,
        scenario: &Scenario,
        brake: BrakeMode,
        control: &mut Control<'_>,
    ) -> Option<StrategyOutcome> {
        let cancel = control.cancel_flag();
        let o = self
            .genome
            .optimize(scenario, brake, &self.settings, cancel, |p| {
                control.observe(p)
            });
        (!control.cancelled()).then_some(o)
    }
}

/// The dynamic-programming reference over the speed grid.
pub struct DpSolver(pub DpSettings);

impl StrategySolver for DpSolver {
    fn name(&self) -> &'static str {
        "dp"
    }

    fn solve(
        &self,
        scenario: &Scenario,
        brake: BrakeMode,
        control: &mut Control<'_>,
    ) -> Option<StrategyOutcome> {
        let never = AtomicBool::new(false);
        let cancel = control.cancel_flag().unwrap_or(&never);
        let o = optimize_strategy_dp_observed(scenario, brake, &self.0, cancel, |p| {
            control.observe(p)
        })?;
        Some(StrategyOutcome {
            z: o.z,
            summary: o.summary,
            feasible: o.feasible,
            generations: 0,
            evaluations: o.evaluations,
            history: Vec::new(),
            lambda_j_per_s: Some(o.lambda_j_per_s),
            resolution_j: o.resolution_j,
            unconstrained: o.unconstrained,
            refined_j: o.refined_j,
        })
    }
}

/// The best pulse-and-glide strategy over a grid of speed bands.
pub struct PulseAndGlideSolver;

impl StrategySolver for PulseAndGlideSolver {
    fn name(&self) -> &'static str {
        "pulse-and-glide"
    }

    fn solve(
        &self,
        scenario: &Scenario,
        brake: BrakeMode,
        control: &mut Control<'_>,
    ) -> Option<StrategyOutcome> {
        if control.cancelled() {
            return None;
        }
        let course = Course::new(scenario);
        let z = best_pulse_and_glide(scenario, &course, brake).into_actions();
        let summary = simulate_lap(scenario, &course, &z, brake, None);
        // One run per speed band, and the run of the winner.
        let evaluations = speed_bands_kmh().len() + 1;
        control.observe(&Progress {
            generation: 1,
            best_cost: summary.energy_j,
            mean_cost: summary.energy_j,
            evaluations,
        });
        Some(StrategyOutcome {
            feasible: verdict(scenario, &z, &summary).is_legal(),
            z,
            summary,
            generations: 1,
            evaluations,
            history: Vec::new(),
            lambda_j_per_s: None,
            resolution_j: None,
            unconstrained: None,
            refined_j: None,
        })
    }
}
