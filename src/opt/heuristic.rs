//! A simple pulse-and-glide strategy: drive up to an upper speed, coast down to a
//! lower one, and brake in each braking zone so the car stops at the line (the
//! finish and every mandatory stop of the race). The
//! default strategy when none is given, and a seed for the optimisers.

use rayon::prelude::*;

use crate::model::{RestLine, Scenario, SegmentRule};
use crate::sim::rules::{self, cost_j};
use crate::sim::{
    Action, BrakeMode, Course, LapState, LapStepper, LapSummary, Strategy, simulate_lap,
};
use crate::units::kmh_to_mps;

/// Builds a pulse-and-glide strategy between `low_kmh` and `high_kmh` for the
/// whole race: drive where the rules say drive, pulse and glide where the car may
/// choose, and in each braking zone coast, then brake from the segment that brings
/// the car to rest at the line for the least energy.
pub fn pulse_and_glide(
    scenario: &Scenario,
    course: &Course,
    low_kmh: f64,
    high_kmh: f64,
    brake: BrakeMode,
) -> Strategy {
    let band_mps = (kmh_to_mps(low_kmh), kmh_to_mps(high_kmh));
    banded_pulse_and_glide(scenario, course, |_| band_mps, brake)
}

/// [`pulse_and_glide`] with a band of its own for every strategy segment:
/// `band_mps(k)` is the (low, high) speed, m/s, that segment `k` pulses and glides
/// between. The strategy GA over speed bands ([`super::bands`]) decodes its
/// genomes with it.
pub fn banded_pulse_and_glide(
    scenario: &Scenario,
    course: &Course,
    band_mps: impl Fn(usize) -> (f64, f64),
    brake: BrakeMode,
) -> Strategy {
    banded_pulse_and_glide_run(scenario, course, band_mps, brake).0
}

/// [`banded_pulse_and_glide`] and the run it made on the way: the summary of
/// the strategy's whole run (what [`crate::sim::simulate_lap`] of it gives, less
/// its list of stops) when the heuristic ran it to its end, `None` when it gave
/// up before (a zone without a stop line, or no way into one).
pub fn banded_pulse_and_glide_run(
    scenario: &Scenario,
    course: &Course,
    band_mps: impl Fn(usize) -> (f64, f64),
    brake: BrakeMode,
) -> (Strategy, Option<LapSummary>) {
    let rules = scenario.segment_rules();
    let lines = scenario.rest_lines();
    let stepper = LapStepper::new(scenario, course, brake);
    let n = rules.len();
    let mut z = vec![Action::Drive; n];
    let mut st = LapState::at_rest();
    // The state at the start of each segment so far (for backing off before a zone).
    let mut states: Vec<LapState> = Vec::with_capacity(n);
    let mut driving = true;
    // The drivability's minimum run: a free run shorter than it is not switched
    // out of ([`crate::model::drivability`]); `run` counts the current run's
    // segments, `run_free` whether all of them are free.
    let min = scenario
        .drivability
        .min_run_segments(scenario.limits.segment_m);
    let (mut run, mut run_free) = (0usize, false);
    // Whether the run got to its end (the last segment, or where it ended).
    let mut whole = true;
    let mut k = 0;
    while k < n {
        states.push(st);
        match rules[k] {
            SegmentRule::Drive | SegmentRule::Free => {
                let a = if rules[k] == SegmentRule::Drive {
                    driving = true;
                    Action::Drive
                } else {
                    let v = st.speed_mps;
                    let (lo, hi) = band_mps(k);
                    let want = if driving { v < hi } else { v < lo };
                    // Nor is a run begun that the next zone would cut short.
                    let free_left = rules[k..]
                        .iter()
                        .take(min)
                        .take_while(|r| **r == SegmentRule::Free)
                        .count();
                    let held = (run_free && run < min) || free_left < min;
                    if want != driving && !held {
                        driving = want;
                    }
                    if driving {
                        Action::Drive
                    } else {
                        Action::Coast
                    }
                };
                if k > 0 && z[k - 1] == a {
                    run += 1;
                    run_free &= rules[k] == SegmentRule::Free;
                } else {
                    (run, run_free) = (1, rules[k] == SegmentRule::Free);
                }
                z[k] = a;
                if stepper.segment(&mut st, k, a) {
                    z[k..].fill(a);
                    break;
                }
                k += 1;
            }
            SegmentRule::BrakeZone => {
                let Some(line) = lines.iter().find(|l| l.segment >= k).copied() else {
                    whole = false;
                    break;
                };
                let chosen = zone_entry(scenario, &stepper, &rules, &z, &states, k, line, min);
                let Some((from, zone, ended)) = chosen else {
                    whole = false;
                    break;
                };
                z[from..k].fill(Action::Coast);
                z[k..=line.segment].copy_from_slice(&zone.0);
                // (Zone segments are never a back-off start; keep the indices aligned.)
                states.resize(line.segment + 1, st);
                st = zone.1;
                if ended {
                    break;
                }
                k = line.segment + 1;
            }
        }
    }
    match Strategy::new(z) {
        Ok(strategy) => (strategy, whole.then(|| stepper.summary(&st))),
        Err(_) => (Strategy::uniform(Action::Drive, n), None),
    }
}

/// Where the plan enters the braking zone at segment `k` before `line`: the
/// first of 0, 1, … free segments back from the zone (never a coast shorter than
/// the minimum run `min`, and never leaving a drive shorter than it) from which
/// coasting in and the best brake start stop the car by the rules; else the
/// latest one tried. The segment it coasts from, the zone's actions and state,
/// and whether the run ended there.
#[allow(clippy::too_many_arguments)]
fn zone_entry(
    scenario: &Scenario,
    stepper: &LapStepper,
    rules: &[SegmentRule],
    z: &[Action],
    states: &[LapState],
    k: usize,
    line: RestLine,
    min: usize,
) -> Option<(usize, (Vec<Action>, LapState), bool)> {
    // Too fast to stop at the line from here? Coast earlier: back off the
    // free segments before the zone one by one until the stop works.
    let mut chosen = None;
    for back in 0..=MAX_BACK_OFF_SEGMENTS.min(k) {
        let mut from = k - back;
        if back > 0 && rules[from] != SegmentRule::Free {
            break;
        }
        // A coast shorter than the minimum before a zone that may
        // brake at once would be a run too short to drive.
        if (1..min).contains(&back) {
            continue;
        }
        // Coasting from here must not leave a drive run shorter than the
        // minimum before it: coast that run too.
        let mut start = from;
        while start > 0 && z[start - 1] == Action::Drive && rules[start - 1] == SegmentRule::Free {
            start -= 1;
        }
        let whole = start == 0 || rules[start - 1] == SegmentRule::Free;
        if start < from && from - start < min && whole {
            from = start;
        }
        let mut trial = states[from];
        if (from..k).any(|j| stepper.segment(&mut trial, j, Action::Coast)) {
            break;
        }
        let (zone, ended, valid) = best_brake_start(scenario, stepper, &trial, k, line);
        if valid || chosen.is_none() {
            chosen = Some((from, zone, ended));
        }
        if valid {
            break;
        }
    }
    chosen
}

/// How many free segments before a braking zone the heuristic may turn to coasting
/// so that the car can stop at the line.
const MAX_BACK_OFF_SEGMENTS: usize = 30;

/// What a braking zone that ends the run at a mandatory stop adds to its score, J.
const NOT_GOING_ON_J: f64 = 1e7;

/// In the braking zone from segment `first` to `line`: coast, then brake from
/// segment b on, for the b that comes to rest at the line with the least energy (or,
/// if none does, the nearest miss). Returns the zone's actions, the state after it,
/// whether the run ended there (the finish), and whether the car came to rest in
/// the stop box.
fn best_brake_start(
    scenario: &Scenario,
    stepper: &LapStepper,
    start: &LapState,
    first: usize,
    line: RestLine,
) -> ((Vec<Action>, LapState), bool, bool) {
    let mut best: Option<(f64, usize, LapState, bool)> = None;
    // The coast before the brake start is the same run for every later start:
    // carried on one segment per start rather than run again.
    let (mut coasted, mut coast_ended) = (*start, false);
    for b in first..=line.segment + 1 {
        if b > first && !coast_ended {
            coast_ended = stepper.segment(&mut coasted, b - 1, Action::Coast);
        }
        let (mut st, mut ended) = (coasted, coast_ended);
        if !ended {
            ended = (b..=line.segment).any(|j| stepper.segment(&mut st, j, Action::Brake));
        }
        // The rules' penalty of the stop (or the finish); a run that ended at a
        // mandatory stop ranks below every stop that goes on.
        let error_j = if line.finish {
            rules::finish_penalty_j(scenario, &st, ended)
        } else {
            rules::stop_fault_penalty_j(start, &st) + if ended { NOT_GOING_ON_J } else { 0.0 }
        };
        let energy = st.energy_j() - start.energy_j();
        let score = if error_j > 1e-8 {
            1e13 + error_j
        } else {
            energy
        };
        if best.as_ref().is_none_or(|x| score < x.0) {
            best = Some((score, b, st, ended));
        }
    }
    let (score, b, st, ended) = best.expect("the zone has at least one candidate");
    let zone = (first..=line.segment)
        .map(|j| if j < b { Action::Coast } else { Action::Brake })
        .collect();
    ((zone, st), ended, score < 1e13)
}

/// The grid of speed bands the heuristic tries, (low, high) km/h: one lap run each.
pub fn speed_bands_kmh() -> Vec<(f64, f64)> {
    (16..=26)
        .flat_map(|low| ((low + 1)..=30).map(move |high| (f64::from(low), f64::from(high))))
        .collect()
}

/// Every band of the grid with its pulse-and-glide strategy and that strategy's
/// penalised cost, in the grid's order. Bands run in parallel; the result does
/// not depend on the thread count.
fn scored_bands(
    scenario: &Scenario,
    course: &Course,
    brake: BrakeMode,
) -> Vec<(f64, (f64, f64), Strategy)> {
    speed_bands_kmh()
        .par_iter()
        .map(|&(low, high)| {
            let s = pulse_and_glide(scenario, course, low, high, brake);
            let run = simulate_lap(scenario, course, s.actions(), brake, None);
            (cost_j(scenario, &run), (low, high), s)
        })
        .collect()
}

/// Pulse-and-glide strategies over a grid of speed bands (1 km/h steps, 16–30
/// km/h), best first: feasible ones by energy, then the others by how far they
/// are from the rules; without duplicates.
pub fn pulse_and_glide_candidates(
    scenario: &Scenario,
    course: &Course,
    brake: BrakeMode,
) -> Vec<(f64, Strategy)> {
    let mut out: Vec<(f64, Strategy)> = scored_bands(scenario, course, brake)
        .into_iter()
        .map(|(cost, _, s)| (cost, s))
        .collect();
    // Stable: equal scores keep the band order.
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.dedup_by(|a, b| a.1 == b.1);
    out
}

/// The band (low, high), km/h, of the cheapest feasible pulse-and-glide strategy
/// over the grid of speed bands (the first of equals); None if no band is feasible.
pub fn best_band_kmh(scenario: &Scenario, course: &Course, brake: BrakeMode) -> Option<(f64, f64)> {
    scored_bands(scenario, course, brake)
        .into_iter()
        .filter(|(cost, ..)| *cost < rules::INFEASIBLE_COST_J)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, band, _)| band)
}

/// The best pulse-and-glide strategy over the grid of speed bands: the feasible one
/// with the lowest energy, or the least short of the rules if none is.
pub fn best_pulse_and_glide(scenario: &Scenario, course: &Course, brake: BrakeMode) -> Strategy {
    pulse_and_glide_candidates(scenario, course, brake)
        .into_iter()
        .next()
        .map(|(_, s)| s)
        .unwrap_or_else(|| Strategy::uniform(Action::Drive, scenario.segment_count()))
}
