//! A plan for the expected energy: a steepest-descent local search from a plan
//! over its switches between free runs (each moved one segment either way, the
//! minimum action kept), costed by the mean energy of one fixed set of Monte Carlo
//! runs ([`Trials`]: common random numbers, so two plans differ by their driving,
//! not by their luck), keeping the share of runs on time at least the start's and
//! the plan itself legal as planned.

use crate::model::{Scenario, SegmentRule};
use crate::sim::robustness::{Robustness, RobustnessError, Trials};
use crate::sim::rules::verdict;
use crate::sim::{Action, BrakeMode, Course, drivable, simulate_lap};

/// The search's answer.
#[derive(Debug, Clone)]
pub struct ExpectedPlan {
    pub z: Vec<Action>,
    /// The plan driven on the search's runs.
    pub driven: Robustness,
    /// Rounds that moved the plan, and plans driven.
    pub rounds: usize,
    pub evaluations: usize,
}

/// The search from `z` for at most `max_rounds` moves.
pub fn expected_energy_plan(
    scenario: &Scenario,
    brake: BrakeMode,
    trials: &Trials,
    z: &[Action],
    max_rounds: usize,
) -> Result<ExpectedPlan, RobustnessError> {
    let rules = scenario.segment_rules();
    let course = Course::new(scenario);
    let min_run = scenario
        .drivability
        .min_run_segments(scenario.limits.segment_m);
    let legal = |z: &[Action]| {
        let run = simulate_lap(scenario, &course, z, brake, None);
        verdict(scenario, z, &run).is_legal()
    };
    let mut z = z.to_vec();
    let mut driven = trials.drive(&z)?;
    let floor = driven.p_on_time;
    let (mut rounds, mut evaluations) = (0, 1);
    while rounds < max_rounds {
        let mut best: Option<(Vec<Action>, Robustness)> = None;
        for y in switch_moves(&rules, &z, min_run) {
            evaluations += 1;
            let r = trials.drive(&y)?;
            let better = r.energy_j.mean
                < best
                    .as_ref()
                    .map_or(driven.energy_j.mean, |b| b.1.energy_j.mean)
                    - 1e-9;
            if better && r.p_on_time >= floor && legal(&y) {
                best = Some((y, r));
            }
        }
        match best {
            Some((y, r)) => {
                z = y;
                driven = r;
                rounds += 1;
            }
            None => break,
        }
    }
    Ok(ExpectedPlan {
        z,
        driven,
        rounds,
        evaluations,
    })
}

/// Every plan with one switch between free runs moved one segment either way,
/// where no free run drops below `min_run` segments.
fn switch_moves(rules: &[SegmentRule], z: &[Action], min_run: usize) -> Vec<Vec<Action>> {
    let free = |k: usize| rules.get(k) == Some(&SegmentRule::Free);
    let keeps_min = |y: &[Action]| {
        drivable::runs(rules, y)
            .iter()
            .all(|r| !r.free || r.segments() >= min_run)
    };
    let mut out = Vec::new();
    for k in 1..z.len() {
        if z[k] == z[k - 1] || !free(k) || !free(k - 1) {
            continue;
        }
        for (at, to) in [(k, z[k - 1]), (k - 1, z[k])] {
            let mut y = z.to_vec();
            y[at] = to;
            if keeps_min(&y) {
                out.push(y);
            }
        }
    }
    out
}
