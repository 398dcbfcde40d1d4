//! The strategy GA over speed bands (`--ga bands`, the default): the same problem
//! as [`super::strategy`] (paper Eq. 18–25, the rules and the drivability
//! choices), with another genome. Instead of one action per 10 m, a genome holds
//! a speed offset per lap and a pulse-and-glide band (bottom and width) per
//! section (`SECTION_M` long), shared by the laps of a race. It is decoded into
//! actions by [`super::heuristic::banded_pulse_and_glide`], which drives up to the band's top,
//! coasts down to its bottom, keeps the minimum action and brakes in each braking
//! zone from the segment that stops the car at the line for the least energy.
//! After the GA, a memetic step ([`ActionSearch::polish`]) searches the actions of
//! the best few plans of its last elite.
//!
//! Why: with the paper's genome the time limit binds, and moving energy from one
//! end of the lap to the other takes many coordinated flips, each of which alone
//! breaks the limit (the plain GA keeps its seed's ending, 2 % above the DP). A
//! band genome moves a whole section's pulses with one gene, and the offset moves
//! every section at once, so a lap that coasts longer at the end and pulses a
//! little higher elsewhere is one or two mutations away.
//!
//! The decoded actions are what is judged and reported: the same run, the same
//! penalty ([`crate::sim::rules::cost_j`] against the plan's time limit) and the
//! same repair as the plain GA where the pulse cap needs it.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::ga::{self, GaSettings, Gene, Problem, Progress};
use super::heuristic::{banded_pulse_and_glide_run, best_band_kmh};
use super::plan::{PlanJudge, StrategyOutcome};
use super::polish::ActionSearch;
use crate::model::Scenario;
use crate::sim::{Action, BrakeMode, Course, LapSummary};
use crate::units::kmh_to_mps;

/// The length of one band's section, m.
pub const SECTION_M: f64 = 100.0;

/// The bounds of a band's bottom speed, km/h.
const LOW_KMH: (f64, f64) = (8.0, 34.0);
/// The bounds of a band's width (top − bottom), km/h.
const WIDTH_KMH: (f64, f64) = (0.0, 10.0);
/// The bounds of the offset added to every band, km/h.
const OFFSET_KMH: (f64, f64) = (-4.0, 4.0);

/// Share of the first generation made by perturbing the seed band (the rest is
/// the seed itself and random genomes).
const PERTURBED_SHARE: f64 = 0.5;
/// Standard deviation of those perturbations, km/h.
const PERTURB_SD_KMH: f64 = 3.0;

/// The strategy problem with a band genome: one offset per lap, then the bottom
/// and the width of each band, km/h. Every lap shares the bands of its sections
/// (the laps of a race are the same road), except that a race of several laps
/// gives its opening `OPENING_M` (from rest) and its last `FINAL_M` (the final
/// glide) bands of their own.
pub struct BandProblem<'a> {
    judge: PlanJudge<'a>,
    genes: Vec<Gene>,
    /// For each strategy segment: its lap (offset gene) and its band.
    lap_of: Vec<usize>,
    band_of: Vec<usize>,
    laps: usize,
    /// The cost of every plan run so far, where the decode's own run does not
    /// stand for it (the repair moved an action, or the decode gave up early):
    /// the genomes of a converging population decode to plans already run
    /// (about three in four over the paper's budget on the lap), and a run is
    /// deterministic, so its cost is looked up rather than run again (the
    /// result is the same to the bit).
    costs: Mutex<HashMap<Vec<Action>, f64>>,
}

/// The most plans whose costs a band problem keeps ([`BandProblem`]'s look-up):
/// a 7-lap race's plan is about 2.4 kB, so at most about 50 MB.
const MAX_KEPT_PLANS: usize = 20_000;

/// How much of a race's start (from rest) and end (the final glide) have bands
/// of their own, m.
const OPENING_M: f64 = 300.0;
const FINAL_M: f64 = 500.0;

impl<'a> BandProblem<'a> {
    /// The problem with sections of `SECTION_M` (rounded to whole strategy
    /// segments).
    pub fn new(scenario: &'a Scenario, course: &'a Course, brake: BrakeMode) -> Self {
        let n = scenario.segment_count();
        let seg_m = scenario.limits.segment_m;
        let per = ((SECTION_M / seg_m).round() as usize).max(1);
        let per_lap = scenario.segments_per_lap().max(1);
        let laps = n.div_ceil(per_lap).max(1);
        let lap_bands = per_lap.div_ceil(per);
        let (opening, last) = if laps > 1 {
            (
                ((OPENING_M / seg_m).round() as usize).div_ceil(per),
                ((FINAL_M / seg_m).round() as usize).div_ceil(per),
            )
        } else {
            (0, 0)
        };
        let final_first = n.saturating_sub(last * per);
        let band_of: Vec<usize> = (0..n)
            .map(|k| {
                if k < opening * per {
                    lap_bands + k / per
                } else if last > 0 && k >= final_first {
                    lap_bands + opening + (k - final_first) / per
                } else {
                    (k % per_lap) / per
                }
            })
            .collect();
        let lap_of = (0..n).map(|k| (k / per_lap).min(laps - 1)).collect();
        let bands = lap_bands + opening + last;
        let mut genes = vec![
            Gene::Real {
                lo: OFFSET_KMH.0,
                hi: OFFSET_KMH.1,
            };
            laps
        ];
        for _ in 0..bands {
            genes.push(Gene::Real {
                lo: LOW_KMH.0,
                hi: LOW_KMH.1,
            });
            genes.push(Gene::Real {
                lo: WIDTH_KMH.0,
                hi: WIDTH_KMH.1,
            });
        }
        Self {
            judge: PlanJudge::new(scenario, course, brake),
            genes,
            lap_of,
            band_of,
            laps,
            costs: Mutex::default(),
        }
    }

    /// The genome of one band for the whole race (offsets 0).
    pub fn uniform(&self, low_kmh: f64, high_kmh: f64) -> Vec<f64> {
        let bands = (self.genes.len() - self.laps) / 2;
        let mut g = vec![0.0; self.laps];
        for _ in 0..bands {
            g.push(low_kmh);
            g.push((high_kmh - low_kmh).max(0.0));
        }
        g
    }

    /// The actions a genome decodes to (repaired where the drivability needs it).
    pub fn actions(&self, genome: &[f64]) -> Vec<Action> {
        self.decoded(genome).0
    }

    /// [`BandProblem::actions`], and the summary of their run where the decode
    /// ran them to the end and the repair left them as they were.
    fn decoded(&self, genome: &[f64]) -> (Vec<Action>, Option<LapSummary>) {
        let band = |k: usize| {
            let offset = genome.get(self.lap_of[k]).copied().unwrap_or(0.0);
            let j = self.laps + 2 * self.band_of[k];
            let low = genome.get(j).copied().unwrap_or(LOW_KMH.0) + offset;
            let width = genome.get(j + 1).copied().unwrap_or(0.0);
            (kmh_to_mps(low), kmh_to_mps(low + width))
        };
        let j = &self.judge;
        let (strategy, run) = banded_pulse_and_glide_run(j.scenario, j.course, band, j.brake);
        let mut z = strategy.into_actions();
        if run.is_none() || !j.repairs() {
            return (z, run);
        }
        let decoded = z.clone();
        j.repair(&mut z);
        let run = run.filter(|_| z == decoded);
        (z, run)
    }
}

impl Problem for BandProblem<'_> {
    fn genes(&self) -> &[Gene] {
        &self.genes
    }
    fn cost(&self, genome: &[f64]) -> f64 {
        let (z, run) = self.decoded(genome);
        // The decode's own run is the plan's (the same steps from rest).
        if let Some(run) = run {
            return self.judge.cost_of(&run);
        }
        let known = self.costs.lock().ok().and_then(|c| c.get(&z).copied());
        if let Some(cost) = known {
            return cost;
        }
        let cost = self.judge.cost_of(&self.judge.run(&z));
        if let Ok(mut c) = self.costs.lock()
            && c.len() < MAX_KEPT_PLANS
        {
            c.insert(z, cost);
        }
        cost
    }
}

/// GA settings for the band genome: the strategy's population and generations,
/// no stall stop; a mutation child moves each gene with probability 0.16 (about 8
/// genes of a lap's 49) by a Gaussian step of 0.2 of its range at first, shrinking
/// to nothing by the last generation. (Chosen over 5 seeds each of the lap and
/// the 7-lap race against rates of 0.04–0.25, scales of 0.05–0.3, perturbations of
/// 1.5–4 km/h and sections of 50–200 m: see the README's GA figures.)
pub fn band_settings(population: usize, generations: usize, seed: u64) -> GaSettings {
    let mut s = GaSettings::new(population, seed);
    s.max_generations = generations;
    s.stall_generations = 0;
    s.mutation_rate = 0.16;
    s.mutation_scale = 0.2;
    s
}

/// The most lap runs the memetic step after the GA may spend (about a tenth of
/// the paper's budget of 580 × 100).
pub const POLISH_EVALUATIONS: usize = 12000;

/// How many distinct plans of the GA's last elite the memetic step starts from.
const POLISH_STARTS: usize = 4;

/// Runs the band GA on the strategy problem, seeded with the best single band and
/// perturbations of it, then the memetic step ([`ActionSearch::polish`]) on its best.
pub fn optimize_strategy_bands(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &GaSettings,
    cancel: Option<&AtomicBool>,
    mut observe: impl FnMut(&Progress),
) -> StrategyOutcome {
    let course = Course::new(scenario);
    let problem = BandProblem::new(scenario, &course, brake);
    let planning = scenario.planning();
    let (low, high) = best_band_kmh(&planning, &course, brake).unwrap_or((20.0, 25.0));
    let seed = problem.uniform(low, high);
    let mut seeds = vec![seed.clone()];
    // Perturbations of the seed, from their own stream of the run's seed.
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0x6261_6e64);
    let noise = Normal::new(0.0, PERTURB_SD_KMH).expect("a positive standard deviation");
    let perturbed = (PERTURBED_SHARE * settings.population as f64) as usize;
    for _ in 0..perturbed {
        seeds.push(
            seed.iter()
                .zip(problem.genes())
                .map(|(x, g)| match g {
                    Gene::Real { lo, hi } => (x + noise.sample(&mut rng)).clamp(*lo, *hi),
                    Gene::Discrete(_) => *x,
                })
                .collect(),
        );
    }
    let mut last: Option<Progress> = None;
    let r = ga::run(&problem, settings, &seeds, cancel, |p| {
        last = Some(p.clone());
        observe(p)
    });
    // The memetic step: a local search of the best plan's actions.
    let search = ActionSearch::new(scenario, &course, brake);
    // From the best few distinct plans of the last elite, each its own share of
    // the budget; the cheapest result wins (the first of equals).
    let mut starts: Vec<Vec<Action>> = Vec::new();
    for genome in &r.elite {
        let z = problem.actions(genome);
        if !starts.contains(&z) {
            starts.push(z);
        }
        if starts.len() == POLISH_STARTS {
            break;
        }
    }
    let share = POLISH_EVALUATIONS / starts.len().max(1);
    let mut polish_evaluations = 0;
    let mut best: Option<(Vec<Action>, f64)> = None;
    for start in starts {
        let (z, cost, spent) = search.polish(start, share, cancel);
        polish_evaluations += spent;
        if best.as_ref().is_none_or(|b| cost < b.1) {
            best = Some((z, cost));
        }
    }
    let (z, cost) = best.unwrap_or_else(|| (problem.actions(&r.best), r.best_cost));
    // The observer and the history see the memetic step's result as the last
    // word of the last generation.
    let mut history = r.history;
    history.push(cost);
    if let Some(p) = last {
        observe(&Progress {
            best_cost: cost,
            evaluations: r.evaluations + polish_evaluations,
            ..p
        });
    }
    StrategyOutcome::of_ga_plan(
        scenario,
        &course,
        brake,
        z,
        r.generations,
        r.evaluations + polish_evaluations,
        history,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simulate_lap;

    /// Self-consistency: where the decode's own run stands for the plan's, it
    /// is the plan's run from rest (every field but the list of stops, so the
    /// same cost to the bit), over 60 random genomes each of the lap, a 3-lap
    /// race with a stop per lap, and the lap without drivability (no repair);
    /// and it stands for most of them.
    #[test]
    fn the_decode_s_own_run_is_the_plan_s_run() {
        let lap = Scenario::default_embedded();
        let mut race = lap.clone();
        race.race.laps = 3;
        race.race.stops_m = vec![1200.0];
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for s in [lap.clone(), race, lap.unconstrained()] {
            let course = Course::new(&s);
            let p = BandProblem::new(&s, &course, BrakeMode::Regenerative);
            let mut stood = 0;
            for _ in 0..60 {
                let genome: Vec<f64> = p
                    .genes()
                    .iter()
                    .map(|g| match g {
                        Gene::Real { lo, hi } => rand::Rng::random_range(&mut rng, *lo..*hi),
                        Gene::Discrete(_) => 0.0,
                    })
                    .collect();
                let (z, run) = p.decoded(&genome);
                let Some(run) = run else { continue };
                stood += 1;
                let again = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
                assert_eq!(
                    LapSummary {
                        stops: again.stops.clone(),
                        ..run.clone()
                    },
                    again
                );
                assert_eq!(p.judge.cost_of(&run), p.judge.cost_of(&again));
            }
            assert!(stood >= 30, "the decode's run stood for {stood} of 60");
        }
    }

    /// Independent answer: in a 3-lap race the laps share their sections' bands
    /// (segment k of lap 2 uses the band of segment k of lap 1), the first 300 m
    /// and the last 500 m have bands of their own, and each lap has its offset.
    #[test]
    fn a_race_shares_its_laps_bands_but_not_its_opening_and_final_glide() {
        let mut s = Scenario::default_embedded();
        s.race.laps = 3;
        let course = Course::new(&s);
        let p = BandProblem::new(&s, &course, BrakeMode::Regenerative);
        let per_lap = s.segments_per_lap();
        let n = 3 * per_lap;
        assert_eq!(p.band_of.len(), n);
        // 24 shared bands, then 3 for the opening and 5 for the final glide.
        assert_eq!(p.band_of[0], 24);
        assert_eq!(p.band_of[29], 26);
        assert_eq!(p.band_of[30], 3);
        assert_eq!(p.band_of[n - 50], 27);
        assert_eq!(p.band_of[n - 1], 31);
        for k in 30..per_lap {
            assert_eq!(p.band_of[k], k / 10);
            assert_eq!(p.band_of[per_lap + k], p.band_of[k]);
        }
        assert_eq!(p.lap_of[per_lap - 1], 0);
        assert_eq!(p.lap_of[per_lap], 1);
        assert_eq!(p.lap_of[n - 1], 2);
        // Lap 2's offset changes lap 2's plan and leaves lap 1's alone (the
        // decode runs forward, and no braking zone lies at a lap line).
        let base = p.uniform(20.0, 25.0);
        let mut offset = base.clone();
        offset[1] = 2.0;
        let (a, b) = (p.actions(&base), p.actions(&offset));
        assert_eq!(a[..per_lap], b[..per_lap]);
        assert_ne!(a[per_lap..2 * per_lap], b[per_lap..2 * per_lap]);
    }
}
