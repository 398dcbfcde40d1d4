//! Optimisation 1 (paper Eq. 12–17): the regenerative braking-torque function.
//! 13 torques at 0, 2.5, …, 30 km/h, each in [−M_brake,max, 0], maximising the
//! electric energy recovered on the braking run from 30 to 3 km/h; several GA
//! attempts with different seeds, the best kept.
//!
//! The attempts are independent (each its own seed), so they run in parallel; the
//! observer still hears them in order, each attempt's generations after the one
//! before (held back while an earlier attempt still runs), so it sees what a run
//! of one attempt after another would show. An attempt sends its generations in
//! batches (every `PROGRESS_BATCH`), so the observing thread wakes a few times per
//! attempt rather than once per generation. The result does not depend on the
//! thread count.

use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use serde::Serialize;

use super::exact::{ExactBraking, exact_braking};
use super::ga::{self, GaResult, GaSettings, Gene, Problem, Progress};
use crate::model::scenario::{BRAKE_NODES, BrakingTorque};
use crate::model::{Powertrain, Vehicle};
use crate::sim::{BrakingQuadrature, BrakingSetup, BrakingSummary, simulate_braking_with};

/// Cost of a torque function that never brings the car to the end speed.
pub const NEVER_STOPS_COST: f64 = 1e9;

/// The braking problem for one vehicle and powertrain.
pub struct BrakingProblem<'a> {
    pub vehicle: &'a Vehicle,
    pub powertrain: &'a Powertrain,
    pub setup: BrakingSetup,
    genes: Vec<Gene>,
    /// The run's quadrature, its torque-independent part computed once.
    quadrature: BrakingQuadrature<'a>,
}

impl<'a> BrakingProblem<'a> {
    /// Bounds: [−M_brake,min, 0] with M_brake,min the envelope's largest braking torque.
    pub fn new(vehicle: &'a Vehicle, powertrain: &'a Powertrain, setup: BrakingSetup) -> Self {
        let max_nm = powertrain
            .envelope
            .brake_nm
            .ys()
            .iter()
            .copied()
            .fold(0.0, f64::max);
        Self {
            vehicle,
            powertrain,
            setup,
            genes: vec![
                Gene::Real {
                    lo: -max_nm,
                    hi: 0.0
                };
                BRAKE_NODES
            ],
            quadrature: BrakingQuadrature::new(vehicle, powertrain, setup),
        }
    }

    /// The braking run for a genome.
    pub fn summary(&self, genome: &[f64]) -> Option<BrakingSummary> {
        let torque = BrakingTorque::new(genome).ok()?;
        Some(simulate_braking_with(
            self.vehicle,
            self.powertrain,
            &torque,
            self.setup,
        ))
    }
}

impl Problem for BrakingProblem<'_> {
    fn genes(&self) -> &[Gene] {
        &self.genes
    }

    /// Eq. (12): minus the recovered energy, J.
    fn cost(&self, genome: &[f64]) -> f64 {
        let Ok(nodes) = <&[f64; BRAKE_NODES]>::try_from(genome) else {
            return NEVER_STOPS_COST;
        };
        if nodes.iter().any(|t| !t.is_finite() || *t > 0.0) {
            return NEVER_STOPS_COST;
        }
        let s = self.quadrature.run(nodes);
        if s.stops {
            -s.recovered_energy_j
        } else {
            NEVER_STOPS_COST
        }
    }
}

/// One GA attempt's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Attempt {
    pub seed: u64,
    pub recovered_energy_j: f64,
    pub generations: usize,
    pub evaluations: usize,
    /// Of `evaluations`, the braking runs made (the rest repeated a genome
    /// already costed and took its cost).
    pub cost_runs: usize,
    #[serde(skip)]
    pub result: GaResult,
}

/// The result of a multi-attempt braking optimisation.
#[derive(Debug, Clone, Serialize)]
pub struct BrakingOptimum {
    pub torque_nm: Vec<f64>,
    pub summary: BrakingSummary,
    pub attempts: Vec<Attempt>,
    /// Population variance of the recovered energy over the attempts, J².
    pub variance_j2: f64,
    /// Generations and evaluations of the best attempt.
    pub generations: usize,
    pub evaluations: usize,
    pub exact: ExactBraking,
    pub cancelled: bool,
}

/// Runs `attempts` GA attempts with seeds seed, seed+1, …; `observe` gets
/// (attempt index, progress) after every generation.
pub fn optimize_braking(
    vehicle: &Vehicle,
    powertrain: &Powertrain,
    setup: BrakingSetup,
    settings: &GaSettings,
    attempts: usize,
    cancel: Option<&AtomicBool>,
    mut observe: impl FnMut(usize, &Progress),
) -> BrakingOptimum {
    let problem = BrakingProblem::new(vehicle, powertrain, setup);
    let (runs, exact) = run_attempts(&problem, settings, attempts.max(1), cancel, &mut observe);
    let cancelled = runs
        .iter()
        .any(|a| a.result.termination == ga::Termination::Cancelled);
    let best = runs
        .iter()
        .max_by(|a, b| a.recovered_energy_j.total_cmp(&b.recovered_energy_j))
        .expect("at least one attempt");
    let mut torque_nm = best.result.best.clone();
    // Nodes entirely below the end speed never act; show them equal to the first
    // node that does, rather than as whatever the GA left there.
    let step_mps = crate::units::kmh_to_mps(crate::model::scenario::BRAKE_NODE_STEP_KMH);
    let first_active = ((setup.end_speed_mps / step_mps).floor() as usize).min(BRAKE_NODES - 1);
    for i in 0..first_active {
        torque_nm[i] = torque_nm[first_active];
    }
    let summary = problem
        .summary(&torque_nm)
        .expect("GA genomes stay within the bounds");
    let mean = runs.iter().map(|a| a.recovered_energy_j).sum::<f64>() / runs.len() as f64;
    let variance_j2 = runs
        .iter()
        .map(|a| (a.recovered_energy_j - mean).powi(2))
        .sum::<f64>()
        / runs.len() as f64;
    BrakingOptimum {
        generations: best.generations,
        evaluations: best.evaluations,
        torque_nm,
        summary,
        variance_j2,
        exact,
        attempts: runs,
        cancelled,
    }
}

/// How long an attempt holds its progress reports before sending them together:
/// one wake-up of the observing thread per batch rather than per generation.
const PROGRESS_BATCH: Duration = Duration::from_millis(20);

/// What an attempt tells the observing thread: generations in order, a batch at
/// a time.
enum Message {
    Progress(usize, Vec<Progress>),
    Done(usize),
}

/// Runs the attempts in parallel (seeds seed, seed+1, …), telling `observe` of
/// their generations in attempt order; the exact optimum beside them (it needs
/// none of them, and alone it was a tenth of the command).
fn run_attempts(
    problem: &BrakingProblem,
    settings: &GaSettings,
    attempts: usize,
    cancel: Option<&AtomicBool>,
    observe: &mut impl FnMut(usize, &Progress),
) -> (Vec<Attempt>, ExactBraking) {
    let (tx, rx) = mpsc::channel();
    std::thread::scope(|scope| {
        let exact = || exact_braking(problem.vehicle, problem.powertrain, problem.setup);
        let worker = scope.spawn(move || {
            rayon::join(
                move || attempts_in_parallel(problem, settings, attempts, cancel, tx),
                exact,
            )
        });
        let mut held: Vec<Vec<Progress>> = vec![Vec::new(); attempts];
        let mut done = vec![false; attempts];
        let mut current = 0;
        for m in rx {
            match m {
                Message::Progress(k, batch) if k == current => {
                    batch.iter().for_each(|p| observe(k, p));
                }
                Message::Progress(k, batch) => held[k].extend(batch),
                Message::Done(k) => {
                    done[k] = true;
                    while current < attempts && done[current] {
                        current += 1;
                        if current < attempts {
                            for p in held[current].drain(..) {
                                observe(current, &p);
                            }
                        }
                    }
                }
            }
        }
        worker
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// The attempts of [`run_attempts`], in parallel, each telling `tx` of its
/// generations.
fn attempts_in_parallel(
    problem: &BrakingProblem,
    settings: &GaSettings,
    attempts: usize,
    cancel: Option<&AtomicBool>,
    tx: mpsc::Sender<Message>,
) -> Vec<Attempt> {
    (0..attempts)
        .into_par_iter()
        .map_with(tx, |tx, k| {
            let s = GaSettings {
                seed: settings.seed.wrapping_add(k as u64),
                ..settings.clone()
            };
            // The receiver outlives the senders: a send cannot fail.
            let mut batch = Vec::new();
            let mut sent: Option<Instant> = None;
            let r = ga::run(problem, &s, &[], cancel, |p| {
                batch.push(p.clone());
                if sent.is_none_or(|t| t.elapsed() >= PROGRESS_BATCH) {
                    let _ = tx.send(Message::Progress(k, std::mem::take(&mut batch)));
                    sent = Some(Instant::now());
                }
            });
            if !batch.is_empty() {
                let _ = tx.send(Message::Progress(k, batch));
            }
            let _ = tx.send(Message::Done(k));
            Attempt {
                seed: s.seed,
                recovered_energy_j: -r.best_cost,
                generations: r.generations,
                evaluations: r.evaluations,
                cost_runs: r.cost_runs,
                result: r,
            }
        })
        .collect::<Vec<_>>()
}
