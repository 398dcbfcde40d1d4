//! Optimisation 2 (paper Eq. 18–25): the lap driving strategy. One decision per
//! 10 m, z ∈ {−1, 0, 1}; z_1..4 = 1; braking only in the last 70 m (z ∈ {−1, 0}
//! there), elsewhere z ∈ {0, 1}; start at rest; the rules of [`crate::sim::rules`]. A multi-lap race with mandatory stops is
//! the same problem over every segment of the race, with the rules of
//! [`crate::model::race`] (braking zone and drive-off at each stop).
//!
//! Constraint handling: the segment rules are the genes' bounds, so every genome
//! keeps them; the drivability choices' minimum action and pulse cap are kept by a
//! repair after every operator ([`crate::sim::drivable::repair`]) and a mutation
//! that moves whole runs, and the time margin by judging runs against the plan's
//! limit ([`Scenario::planning`]). The rest is the rules' one penalty
//! ([`crate::sim::rules::cost_j`]): a legal strategy costs its net energy (J), an
//! illegal one [`crate::sim::rules::INFEASIBLE_COST_J`] plus its penalty, so that
//! every illegal strategy ranks below every legal one and nearer-legal ones rank
//! higher. The answer is only ever reported as feasible when its own re-run meets
//! the rules.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::ga::{self, GaSettings, Gene, Problem, Progress};
use super::heuristic::best_pulse_and_glide;
pub use super::plan::{PlanJudge, StrategyOutcome};
use crate::model::{Scenario, SegmentRule};
use crate::sim::drivable;
use crate::sim::rules::Shortfalls;
use crate::sim::{Action, BrakeMode, Course, LapSummary, simulate_lap};

/// The strategy problem on one scenario, with the paper's genome.
pub struct StrategyProblem<'a> {
    judge: PlanJudge<'a>,
    genes: Vec<Gene>,
    /// The minimum run, segments.
    min_run: usize,
}

impl<'a> StrategyProblem<'a> {
    /// The paper's bounds (Eq. 25) for the scenario's track and limits.
    pub fn new(scenario: &'a Scenario, course: &'a Course, brake: BrakeMode) -> Self {
        let judge = PlanJudge::new(scenario, course, brake);
        let genes = judge
            .rules()
            .iter()
            .map(|r| Gene::Discrete(r.actions().iter().map(|a| f64::from(a.z())).collect()))
            .collect();
        Self {
            judge,
            genes,
            min_run: scenario
                .drivability
                .min_run_segments(scenario.limits.segment_m),
        }
    }

    /// The lap run of a genome.
    pub fn run(&self, genome: &[f64]) -> LapSummary {
        self.judge.run(&actions(genome))
    }

    /// The penalised cost of a lap run (against the plan's time limit).
    pub fn cost_of(&self, run: &LapSummary) -> f64 {
        self.judge.cost_of(run)
    }
}

impl Problem for StrategyProblem<'_> {
    fn genes(&self) -> &[Gene] {
        &self.genes
    }
    fn cost(&self, genome: &[f64]) -> f64 {
        self.cost_of(&self.run(genome))
    }
    /// The drivability repair ([`drivable::repair`]): short runs merged into their
    /// neighbours, surplus pulses coasted.
    fn repair(&self, genome: &mut [f64]) {
        if !self.judge.repairs() {
            return;
        }
        let mut z = actions(genome);
        self.judge.repair(&mut z);
        for (g, a) in genome.iter_mut().zip(&z) {
            *g = f64::from(a.z());
        }
    }
    /// With drivability, a mutation moves whole runs instead of flipping single
    /// segments (which the repair would merge straight back): it shifts a switch
    /// by up to the minimum run (60 %), inserts a run of one to two minimum runs
    /// (20 %) or removes a free run (20 %), once or twice, then repairs.
    fn mutate(&self, parent: &[f64], child: &mut [f64], rng: &mut ChaCha8Rng) -> bool {
        if !self.judge.repairs() {
            return false;
        }
        let mut z = actions(parent);
        let rules = self.judge.rules();
        let free = |k: usize| rules.get(k) == Some(&SegmentRule::Free);
        let other = |a: Action| {
            if a == Action::Drive {
                Action::Coast
            } else {
                Action::Drive
            }
        };
        let min = self.min_run.max(1);
        for _ in 0..rng.random_range(1..=2) {
            let all = drivable::runs(rules, &z);
            let u: f64 = rng.random();
            if u < 0.6 && all.len() > 1 {
                let i = rng.random_range(1..all.len());
                let b = all[i].first_segment;
                let d = rng.random_range(1..=min);
                let (range, a) = if rng.random::<bool>() {
                    // The run before grows into this one.
                    (b..(b + d).min(z.len()), all[i - 1].action)
                } else {
                    (b.saturating_sub(d)..b, all[i].action)
                };
                if SegmentRule::Free.allows(a) {
                    for k in range.filter(|&k| free(k)) {
                        z[k] = a;
                    }
                }
            } else if u < 0.8 {
                let k = rng.random_range(0..z.len());
                if free(k) {
                    let a = other(z[k]);
                    let len = rng.random_range(min..=2 * min);
                    for j in (k..(k + len).min(z.len())).filter(|&j| free(j)) {
                        z[j] = a;
                    }
                }
            } else {
                let frees: Vec<&drivable::Run> = all.iter().filter(|r| r.free).collect();
                if !frees.is_empty() {
                    let r = frees[rng.random_range(0..frees.len())];
                    z[r.first_segment..=r.last_segment].fill(other(r.action));
                }
            }
        }
        self.judge.repair(&mut z);
        for (g, a) in child.iter_mut().zip(&z) {
            *g = f64::from(a.z());
        }
        true
    }
}

/// Which genome the strategy GA works on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GaGenome {
    /// A speed band per 100 m section and an offset per lap, with a local search
    /// of the actions at the end ([`super::bands`]): the default.
    #[default]
    Bands,
    /// The paper's genome: one action per 10 m segment ([`optimize_strategy_ga`]).
    Plain,
}

impl GaGenome {
    /// Its name, as the CLI's `--ga` and the JSON call it.
    pub fn name(self) -> &'static str {
        match self {
            GaGenome::Bands => "bands",
            GaGenome::Plain => "plain",
        }
    }

    /// The GA settings for this genome on `scenario`'s race.
    pub fn settings(
        self,
        scenario: &Scenario,
        population: usize,
        generations: usize,
        seed: u64,
    ) -> GaSettings {
        match self {
            GaGenome::Bands => super::bands::band_settings(population, generations, seed),
            GaGenome::Plain => {
                strategy_settings(population, generations, seed, scenario.segment_count())
            }
        }
    }

    /// Runs the GA with this genome.
    pub fn optimize(
        self,
        scenario: &Scenario,
        brake: BrakeMode,
        settings: &GaSettings,
        cancel: Option<&AtomicBool>,
        observe: impl FnMut(&Progress),
    ) -> StrategyOutcome {
        match self {
            GaGenome::Bands => {
                super::bands::optimize_strategy_bands(scenario, brake, settings, cancel, observe)
            }
            GaGenome::Plain => optimize_strategy_ga(scenario, brake, settings, cancel, observe),
        }
    }
}

impl StrategyOutcome {
    /// The outcome of a GA's plan `z`: the plan's own re-run, judged by the rules
    /// (not by the penalty the search ranked it by).
    pub fn of_ga_plan(
        scenario: &Scenario,
        course: &Course,
        brake: BrakeMode,
        z: Vec<Action>,
        generations: usize,
        evaluations: usize,
        history: Vec<f64>,
    ) -> Self {
        let summary = simulate_lap(scenario, course, &z, brake, None);
        Self {
            feasible: Shortfalls::of(scenario, &summary).is_legal(),
            z,
            summary,
            generations,
            evaluations,
            history,
            lambda_j_per_s: None,
            resolution_j: None,
            unconstrained: None,
            refined_j: None,
        }
    }
}

/// GA settings for the strategy: population 580, 100 generations, no stall stop
/// (the paper runs at least 100 generations), about two flips per mutation child.
pub fn strategy_settings(
    population: usize,
    generations: usize,
    seed: u64,
    genes: usize,
) -> GaSettings {
    let mut s = GaSettings::new(population, seed);
    s.max_generations = generations;
    s.stall_generations = 0;
    s.discrete_mutation_rate = 2.0 / genes.max(1) as f64;
    s
}

/// Runs the paper's GA (`--ga plain`) on the strategy problem, seeded with the
/// best pulse-and-glide strategy.
pub fn optimize_strategy_ga(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &GaSettings,
    cancel: Option<&AtomicBool>,
    observe: impl FnMut(&Progress),
) -> StrategyOutcome {
    let course = Course::new(scenario);
    let problem = StrategyProblem::new(scenario, &course, brake);
    // Seeds that meet the plan's time limit (the margin), so they rank as legal:
    // the best pulse and glide that keeps the minimum action and, with
    // drivability, the paper's pulse and glide as the repair makes it drivable.
    let planning = scenario.planning();
    let genome = |z: &[Action]| z.iter().map(|a| f64::from(a.z())).collect::<Vec<f64>>();
    let mut seeds = vec![genome(
        best_pulse_and_glide(&planning, &course, brake).actions(),
    )];
    if problem.judge.repairs() {
        let mut z = best_pulse_and_glide(&planning.unconstrained(), &course, brake).into_actions();
        problem.judge.repair(&mut z);
        seeds.push(genome(&z));
    }
    let r = ga::run(&problem, settings, &seeds, cancel, observe);
    let z = actions(&r.best);
    StrategyOutcome::of_ga_plan(
        scenario,
        &course,
        brake,
        z,
        r.generations,
        r.evaluations,
        r.history,
    )
}

/// The actions of a genome (its genes hold −1, 0 or 1 by their bounds).
fn actions(genome: &[f64]) -> Vec<Action> {
    genome
        .iter()
        .map(|&x| Action::from_value(x).unwrap_or(Action::Coast))
        .collect()
}
