//! The roll-out: the strategy a policy gives, simulated from rest on the *true*
//! state. At each stage every allowed action is simulated from the current state
//! and scored with the value function of the next stage, so the reported race is a
//! real simulation, not a grid estimate.
//!
//! A braking zone is one stage: on entering it, every coast/brake sequence through
//! it is simulated from the true state (a depth-first walk that shares prefixes:
//! 254 segment runs for the 7-segment zone instead of 128 × 7), so the stop at its
//! line is exact rather than read off the speed grid.
//!
//! With a guard policy, a stage takes the best-ranked action whose projected race
//! time (time so far + the guard's time to go) meets the limit, so a frugal
//! ranking can spend exactly the time there is. The frugal rankings are the
//! guard's own policy tilted to a smaller multiplier ([`rollout_frugal`]).

use super::Ctx;
use super::grid::{Grid, Stored};
use super::table::Policy;
use super::transition::{Next, judge};
use crate::model::SegmentRule;
use crate::sim::lap::simulate_from;
use crate::sim::{Action, LapState, LapSummary, simulate_lap};

/// Braking zones up to this many segments are enumerated whole in the roll-out
/// (2^7 = 128 sequences for the paper's 70 m zone).
const MAX_ZONE_ENUMERATION: usize = 10;

/// A rolled-out strategy and its re-run.
#[derive(Clone)]
pub(super) struct Rolled {
    pub z: Vec<Action>,
    pub summary: LapSummary,
    /// Segment simulations run.
    pub evaluations: usize,
}

/// One way through a stage: its actions as bits (bit j set: brake in its j-th
/// segment; for a one-segment stage, the index of the action), where it leaves the
/// car, and its scores.
struct Choice {
    code: u32,
    state: LapState,
    /// The action state after it ([`super::runs::Runs`]).
    runs_state: usize,
    ended: bool,
    q: f64,
    projected_s: f64,
}

/// Rolls out `main` (guarded by `guard`, if any) from the context's start (rest,
/// or a mid-race state; the actions before its stage are coasts that are not run).
pub(super) fn rollout(ctx: &Ctx, grid: &Grid, main: &Policy, guard: Option<&Policy>) -> Rolled {
    roll(ctx, grid, main, guard, None)
}

/// Rolls out the frugal ranking at multiplier `lambda` (below the guard's own)
/// under the guard: an action scores its energy, `lambda` times its time, and the
/// guard's value to go made cheaper by `(λ_guard − lambda)` times the guard's
/// time to go. That is the value to go at `lambda` of the guard's own policy (the
/// first-order change of the value function in λ), so the ranking is the guard's
/// policy tilted towards slower, thriftier actions, and costs no backward pass.
pub(super) fn rollout_frugal(ctx: &Ctx, grid: &Grid, guard: &Policy, lambda: f64) -> Rolled {
    roll(ctx, grid, guard, Some(guard), Some(lambda))
}

/// The roll-out: ranked by `main` (tilted to `frugal`'s multiplier, if given),
/// guarded by `guard`.
fn roll(
    ctx: &Ctx,
    grid: &Grid,
    main: &Policy,
    guard: Option<&Policy>,
    frugal: Option<f64>,
) -> Rolled {
    let n = ctx.n;
    let mut st = ctx.start.state;
    let mut k = ctx.start.stage;
    let mut z = Vec::with_capacity(n);
    z.resize(k, Action::Coast);
    let mut evaluations = 0;
    let mut runs_state = ctx.runs.start();
    let mut choices = Vec::new();
    // The stops the chosen runs record, as the plan's own run collects them.
    let mut stops = Vec::new();
    while k < n {
        let zone_last = (ctx.rules[k] == SegmentRule::BrakeZone)
            .then(|| ctx.lines.iter().find(|l| l.segment >= k).map(|l| l.segment))
            .flatten()
            .filter(|&last| last + 1 - k <= MAX_ZONE_ENUMERATION);
        let last = zone_last.unwrap_or(k);
        choices.clear();
        match zone_last {
            Some(_) => evaluations += enumerate_zone(ctx, &st, k, last + 1 - k, &mut choices),
            None => {
                // Only the actions the drivability choices allow are run (all,
                // where none is: see `keep_drivable`).
                let actions = ctx.rules[k].actions();
                let allowed = |i: usize| ctx.runs.next(k, runs_state, i, actions.len()).is_some();
                let any = (0..actions.len()).any(allowed);
                for (code, &a) in actions.iter().enumerate() {
                    if any && !allowed(code) {
                        continue;
                    }
                    let mut trial = st;
                    let ended = ctx.stepper.segment(&mut trial, k, a);
                    choices.push(choice(code as u32, trial, ended));
                }
                evaluations += choices.len();
            }
        }
        keep_drivable(ctx, k, zone_last, runs_state, &mut choices);
        let score = |c: &mut Choice| {
            let next = judge(ctx.scenario, &st, &c.state, c.ended, last + 1 == n);
            let s = c.runs_state;
            let (energy_j, time_s) = (c.state.energy_j() - st.energy_j(), c.state.t_s - st.t_s);
            let value = continuation(grid, main.values(s), last, next);
            c.q = match frugal {
                None => energy_j + main.lambda * time_s + value,
                Some(l) => {
                    let later_s = time_after(grid, main.time_to_go(s), last, next);
                    energy_j + l * time_s + value - (main.lambda - l) * later_s
                }
            };
            c.projected_s = guard.map_or(0.0, |g| {
                c.state.t_s + time_after(grid, g.time_to_go(s), last, next)
            });
        };
        choices.iter_mut().for_each(score);
        // Ties keep the enumeration order.
        choices.sort_by(|x, y| x.q.total_cmp(&y.q).then(x.code.cmp(&y.code)));
        let pick = if guard.is_some() {
            within_time(&choices, ctx.t_max_s)
        } else {
            0
        };
        let c = &choices[pick];
        let a = if zone_last.is_some() {
            for j in 0..=last - k {
                z.push(zone_action(c.code, j));
            }
            zone_action(c.code, last - k)
        } else {
            let a = ctx.rules[k].actions()[c.code as usize];
            z.push(a);
            a
        };
        st = c.state;
        stops.extend(st.last_stop.take());
        runs_state = c.runs_state;
        if c.ended {
            // The car is at rest: the remaining decisions do nothing; keep the action.
            z.resize(n, a);
            break;
        }
        k = last + 1;
    }
    // The chosen runs, one after another from the start, are the plan's own run
    // (the same steps from the same states), so the summary is theirs.
    let mut summary = ctx.stepper.summary(&st);
    summary.stops = stops;
    debug_assert_eq!(summary, rerun(ctx, &z), "the roll-out is its plan's run");
    Rolled {
        z,
        summary,
        evaluations,
    }
}

/// Plan `z` run again from the context's start (what a roll-out's summary must be).
fn rerun(ctx: &Ctx, z: &[Action]) -> LapSummary {
    if ctx.start.stage == 0 && ctx.start.state == LapState::at_rest() {
        simulate_lap(ctx.scenario, ctx.course, z, ctx.brake, None)
    } else {
        simulate_from(
            ctx.scenario,
            ctx.course,
            z,
            ctx.brake,
            ctx.start.state,
            ctx.start.stage,
            None,
        )
    }
}

/// Under a guard: the best-ranked of the (ranked) choices whose projected finish
/// meets the limit, or else the one projected to finish soonest.
fn within_time(choices: &[Choice], t_max_s: f64) -> usize {
    choices
        .iter()
        .position(|c| c.projected_s <= t_max_s)
        .unwrap_or_else(|| {
            (0..choices.len())
                .min_by(|&i, &j| choices[i].projected_s.total_cmp(&choices[j].projected_s))
                .unwrap_or(0)
        })
}

fn choice(code: u32, state: LapState, ended: bool) -> Choice {
    Choice {
        code,
        state,
        runs_state: 0,
        ended,
        q: 0.0,
        projected_s: 0.0,
    }
}

/// The action of zone sequence `code` in its `j`-th segment.
fn zone_action(code: u32, j: usize) -> Action {
    if (code >> j) & 1 == 1 {
        Action::Brake
    } else {
        Action::Coast
    }
}

/// Every coast/brake sequence through the `len` segments of the zone that starts at
/// stage `k`, from `st`; returns the segment simulations run. Sequences that differ
/// only after the car came to rest share its state.
fn enumerate_zone(ctx: &Ctx, st: &LapState, k: usize, len: usize, out: &mut Vec<Choice>) -> usize {
    fn walk(
        ctx: &Ctx,
        st: LapState,
        k: usize,
        depth: usize,
        len: usize,
        code: u32,
        out: &mut Vec<Choice>,
    ) -> usize {
        if depth == len {
            out.push(choice(code, st, false));
            return 0;
        }
        let mut runs = 0;
        for bit in [0u32, 1] {
            let mut trial = st;
            let ended = ctx
                .stepper
                .segment(&mut trial, k + depth, zone_action(bit, 0));
            runs += 1;
            let code = code | bit << depth;
            if ended {
                let free = len - depth - 1;
                for rest in 0..1u32 << free {
                    out.push(choice(code | rest << (depth + 1), trial, true));
                }
            } else {
                runs += walk(ctx, trial, k, depth + 1, len, code, out);
            }
        }
        runs
    }
    walk(ctx, *st, k, 0, len, 0, out)
}

/// Sets each choice's action state after the stage from `from` (the state before
/// it, at stage `k`; `zone_last`: the zone's last stage when it is a whole braking
/// zone) and drops the choices the drivability choices do not allow.
/// Should none be allowed (a state the policy never leads to), all are kept, from
/// the free state: the plan is then reported as not drivable, never lost.
fn keep_drivable(
    ctx: &Ctx,
    k: usize,
    zone_last: Option<usize>,
    from: usize,
    choices: &mut Vec<Choice>,
) {
    let runs = &ctx.runs;
    let after = |code: u32, from: usize| -> Option<usize> {
        let Some(last) = zone_last else {
            let na = ctx.rules[k].actions().len();
            return runs.next(k, from, code as usize, na);
        };
        let mut s = from;
        for j in 0..=last - k {
            let actions = ctx.rules[k + j].actions();
            let a = zone_action(code, j);
            let i = actions.iter().position(|&x| x == a)?;
            s = runs.next(k + j, s, i, actions.len())?;
        }
        Some(s)
    };
    for c in choices.iter_mut() {
        c.runs_state = after(c.code, from).map_or(usize::MAX, |s| s);
    }
    if choices.iter().all(|c| c.runs_state == usize::MAX) {
        let free = runs.start();
        for c in choices.iter_mut() {
            c.runs_state = after(c.code, free).unwrap_or(free);
        }
        return;
    }
    choices.retain(|c| c.runs_state != usize::MAX);
}

/// The value to go (`values`: the policy's row of the next action state) after a
/// stage that ended at stage `last`.
fn continuation(grid: &Grid, values: &[Stored], last: usize, next: Next) -> f64 {
    match next {
        Next::Speed(v) => grid.value(values, last + 1, v),
        Next::Penalized {
            speed_mps: v,
            penalty_j,
        } => grid.value(values, last + 1, v) + penalty_j,
        Next::Done => 0.0,
        Next::Fail(penalty) => penalty,
    }
}

/// The time a policy still spends (`time_to_go`: its row of the next action state)
/// after a stage that ended at stage `last`, s.
fn time_after(grid: &Grid, time_to_go: &[Stored], last: usize, next: Next) -> f64 {
    next.speed_mps()
        .map_or(0.0, |v| grid.clamped(time_to_go, last + 1, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;
    use crate::sim::{BrakeMode, Course, LapStepper};

    /// Independent answer, by brute force: each of the zone's 2^len sequences run
    /// on its own, segment by segment until the car is at rest. The shared-prefix
    /// walk must end every sequence where its own run ends, and count one segment
    /// run per distinct prefix those runs went through (2^(len+1) − 2 when none
    /// comes to rest early).
    #[test]
    fn the_zone_walk_runs_each_shared_prefix_once() {
        let scenario = Scenario::default_embedded();
        let course = Course::new(&scenario);
        let rules = scenario.segment_rules();
        let ctx = Ctx {
            scenario: &scenario,
            course: &course,
            stepper: LapStepper::new(&scenario, &course, BrakeMode::Regenerative),
            brake: BrakeMode::Regenerative,
            runs: super::super::runs::Runs::new(&scenario, &rules, 1),
            lines: scenario.rest_lines(),
            n: scenario.segment_count(),
            t_max_s: scenario.plan_time_max_s(),
            rules,
            start: super::super::Start {
                stage: 0,
                state: LapState::at_rest(),
            },
            twin: (0..scenario.segment_count()).collect(),
        };
        let k = ctx
            .rules
            .iter()
            .position(|r| *r == SegmentRule::BrakeZone)
            .unwrap();
        let len = ctx.rules[k..]
            .iter()
            .take_while(|r| **r == SegmentRule::BrakeZone)
            .count();
        assert!(len >= 3, "a zone of {len} segments");
        let mut early_ends = 0;
        for speed_mps in [2.0, 5.0, 9.0, 14.0] {
            let before = early_ends;
            let st = LapState::moving(speed_mps, ctx.segment_start_m(k));
            let mut out = Vec::new();
            let runs = enumerate_zone(&ctx, &st, k, len, &mut out);
            assert_eq!(out.len(), 1 << len);
            let mut prefixes = std::collections::BTreeSet::new();
            for code in 0..1u32 << len {
                let mut alone = st;
                let mut ended = false;
                for j in 0..len {
                    prefixes.insert((j, code & ((1 << (j + 1)) - 1)));
                    ended = ctx.stepper.segment(&mut alone, k + j, zone_action(code, j));
                    if ended {
                        early_ends += usize::from(j + 1 < len);
                        break;
                    }
                }
                let c = out.iter().find(|c| c.code == code).unwrap();
                assert_eq!(
                    (c.state, c.ended),
                    (alone, ended),
                    "sequence {code:b} from {speed_mps} m/s"
                );
            }
            assert_eq!(runs, prefixes.len(), "from {speed_mps} m/s");
            if early_ends == before {
                assert_eq!(runs, (1 << (len + 1)) - 2, "from {speed_mps} m/s");
            }
        }
        assert!(
            early_ends > 0,
            "no sequence came to rest early: the sharing went untested"
        );
    }
}
