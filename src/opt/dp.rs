//! The dynamic-programming optimum of the lap strategy over the same control set as
//! the GA: stages are the 10 m strategy segments, the state is the speed at a
//! segment's start on a uniform grid, and the lap-time limit enters through a
//! Lagrange multiplier λ (minimise E + λ·T), found by bisection as the smallest λ
//! whose strategy meets the limit.
//!
//! Transitions are integrated with the lap simulator itself ([`LapStepper`]), one
//! segment at a time, from each grid speed; they do not depend on λ, so they are
//! computed once (in parallel, deterministically). The value function is linear
//! in speed between grid nodes. The strategy is then rolled out from rest on the
//! *true* state: at each segment every allowed action is simulated from the
//! current state and scored with the value function of the next stage, so the
//! reported lap is a real simulation, not a grid estimate. The grid's resolution
//! error is measured by halving the speed step.
//!
//! A race is solved whole: the stages run over every segment of every lap (the
//! speed carries across lap lines), and the limit is on the race time. A braking
//! zone is one stage of the roll-out: every coast/brake sequence through it is
//! simulated from the true state, so the stop at its line (a mandatory stop or the
//! finish) is exact. A broken stop rule mid-race is a penalty on top of the cost to
//! go, so that failing early never looks cheaper than finishing.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::Serialize;

use super::ga::Progress;
use crate::model::{Scenario, SegmentRule};
use crate::sim::rules::{self, Shortfalls};
use crate::sim::{Action, BrakeMode, Course, LapState, LapStepper, LapSummary, simulate_lap};

/// DP settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DpSettings {
    /// Speed grid step, m/s.
    pub speed_step_mps: f64,
    /// Top of the speed grid, m/s (above the car's top speed).
    pub speed_max_mps: f64,
    /// Bisection iterations on λ.
    pub bisection_iterations: usize,
}

impl Default for DpSettings {
    fn default() -> Self {
        Self {
            speed_step_mps: 0.01,
            speed_max_mps: 9.0,
            bisection_iterations: 30,
        }
    }
}

/// The DP's answer.
#[derive(Debug, Clone, Serialize)]
pub struct DpOutcome {
    pub z: Vec<Action>,
    pub summary: LapSummary,
    pub feasible: bool,
    /// The multiplier of the lap-time limit (the smallest λ whose policy meets it), J/s.
    pub lambda_j_per_s: f64,
    pub speed_nodes: usize,
    /// Segment simulations run (transitions plus roll-outs).
    pub evaluations: usize,
}

#[derive(Clone, Copy)]
enum Next {
    /// Continues at this speed into the next stage.
    Speed(f64),
    /// The lap ended here within the rules.
    Done,
    /// The lap ended here against the rules (stall, short stop, too fast at the line),
    /// with a penalty that grows with the violation (J-equivalent).
    Fail(f64),
    /// Continues at this speed after breaking a stop rule (stopped outside the
    /// stop box, or crossed the line), with a penalty on top of the cost to go.
    Penalized(f64, f64),
}

/// The DP's solution for one λ.
struct Policy {
    lambda: f64,
    /// values[k][j]: least E + λ·T to go from grid speed j at the start of segment k.
    values: Vec<Vec<f64>>,
    /// time_to_go[k][j]: the lap time that policy still spends, s.
    time_to_go: Vec<Vec<f64>>,
}

/// Linear interpolation of a row at speed v (index v/dv), clamped.
fn lerp_row(row: &[f64], x: f64) -> f64 {
    let i = (x.floor().max(0.0) as usize).min(row.len() - 2);
    let f = (x - i as f64).clamp(0.0, 1.0);
    row[i] + (row[i + 1] - row[i]) * f
}

#[derive(Clone, Copy)]
struct Transition {
    energy_j: f64,
    time_s: f64,
    next: Next,
}

/// Multipliers (as shares of the feasible λ) whose policies are rolled out under
/// the time guard.
const GUARDED_LAMBDA_SHARES: [f64; 8] = [0.0, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98];

/// Braking zones up to this many segments are enumerated whole in the roll-out
/// (2^7 = 128 sequences for the paper's 70 m zone).
const MAX_ZONE_ENUMERATION: usize = 10;

/// What any broken rule costs the DP on top of its penalty
/// ([`rules`](crate::sim::rules)), J-equivalent: above any lap energy difference,
/// yet finite, so the value function stays finite and interpolates across the
/// narrow bands of speeds that stop exactly in the 3 m window. Only strategies whose
/// re-run meets the rules are ever reported.
const FAIL_BASE_J: f64 = 2e4;

/// How a segment run from `before` to `after` ended, judged by the rules: `ended`
/// when the run came to rest inside it, `last_segment` when it is the race's last.
fn judge(
    scenario: &Scenario,
    before: &LapState,
    after: &LapState,
    ended: bool,
    last_segment: bool,
) -> Next {
    let stop_penalty_j = rules::stop_fault_penalty_j(before, after);
    if stop_penalty_j > 0.0 {
        return if ended || last_segment {
            Next::Fail(FAIL_BASE_J + stop_penalty_j)
        } else {
            Next::Penalized(after.speed_mps, FAIL_BASE_J + stop_penalty_j)
        };
    }
    if ended || last_segment {
        let penalty_j = rules::finish_penalty_j(scenario, after, ended);
        return if penalty_j > 0.0 {
            Next::Fail(FAIL_BASE_J + penalty_j)
        } else {
            Next::Done
        };
    }
    Next::Speed(after.speed_mps)
}

/// The DP optimum for the scenario's limits (the whole race: every lap, every stop).
pub fn optimize_strategy_dp(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
) -> DpOutcome {
    let never = AtomicBool::new(false);
    optimize_strategy_dp_observed(scenario, brake, settings, &never, |_| {})
        .expect("a run that is never cancelled finishes")
}

/// As [`optimize_strategy_dp`], telling `observe` of every multiplier tried (the
/// roll-out's number in `generation`, λ in `mean_cost`, its energy in `best_cost`,
/// the transitions computed in `evaluations`) and stopping with `None` once
/// `cancel` is set.
pub fn optimize_strategy_dp_observed(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
    cancel: &AtomicBool,
    mut observe: impl FnMut(&Progress),
) -> Option<DpOutcome> {
    let course = Course::new(scenario);
    let stepper = LapStepper::new(scenario, &course, brake);
    let n = scenario.segment_count();
    let dv = settings.speed_step_mps;
    let nodes = (settings.speed_max_mps / dv).ceil() as usize + 1;
    let seg_start = |k: usize| course.s_m[course.segment_first_step[k]];
    let rules = scenario.segment_rules();

    // Transitions from every grid speed of every stage (λ-independent).
    let table: Vec<Vec<Vec<Transition>>> = (0..n)
        .into_par_iter()
        .map(|k| {
            (0..nodes)
                .map(|j| {
                    rules[k]
                        .actions()
                        .iter()
                        .map(|&a| {
                            let start = stepper.state_at(j as f64 * dv, seg_start(k));
                            let mut st = start;
                            let ended = stepper.segment(&mut st, k, a);
                            Transition {
                                energy_j: st.energy_j(),
                                time_s: st.t_s,
                                next: judge(scenario, &start, &st, ended, k + 1 == n),
                            }
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    let mut evaluations = table.iter().flatten().map(|t| t.len()).sum::<usize>();
    let table_evaluations = evaluations;

    let interp = |row: &[f64], v: f64| -> f64 {
        let x = v / dv;
        let i = x.floor() as usize;
        if i + 1 >= row.len() {
            return f64::INFINITY;
        }
        let f = x - i as f64;
        if f <= 1e-12 {
            return row[i];
        }
        let (a, b) = (row[i], row[i + 1]);
        if a.is_finite() && b.is_finite() {
            a + (b - a) * f
        } else {
            f64::INFINITY
        }
    };
    let time_after = |ttg: &[Vec<f64>], k: usize, next: Next| match next {
        Next::Speed(v) | Next::Penalized(v, _) => lerp_row(&ttg[k + 1], v / dv),
        Next::Done | Next::Fail(_) => 0.0,
    };
    let continuation = |values: &[Vec<f64>], k: usize, next: Next| match next {
        Next::Speed(v) => interp(&values[k + 1], v),
        Next::Penalized(v, penalty) => interp(&values[k + 1], v) + penalty,
        Next::Done => 0.0,
        Next::Fail(penalty) => penalty,
    };

    // Backward pass for one λ: the value of E + λ·T to go, and the time to go of
    // the policy that achieves it, at every grid speed of every stage.
    let backward = |lambda: f64| -> Policy {
        let mut values = vec![vec![f64::INFINITY; nodes]; n + 1];
        let mut time_to_go = vec![vec![0.0; nodes]; n + 1];
        for k in (0..n).rev() {
            for j in 0..nodes {
                let (mut best_q, mut best_t) = (f64::INFINITY, 0.0);
                for t in &table[k][j] {
                    let q = t.energy_j + lambda * t.time_s + continuation(&values, k, t.next);
                    if q < best_q {
                        best_q = q;
                        best_t = t.time_s + time_after(&time_to_go, k, t.next);
                    }
                }
                values[k][j] = best_q;
                time_to_go[k][j] = best_t;
            }
        }
        Policy {
            lambda,
            values,
            time_to_go,
        }
    };

    // Roll-out from rest on the true state. Each stage ranks the allowed actions by
    // the main policy's E + λ·T; with a guard policy, it takes the best-ranked action
    // whose projected lap time (time so far + the guard policy's time to go) meets
    // the limit, so a slow, frugal policy can spend exactly the time there is.
    let t_max = scenario.race_time_max_s();
    let lines = scenario.rest_lines();
    let mut rollout = |main: &Policy, guard: Option<&Policy>| -> (Vec<Action>, LapSummary) {
        let mut st = LapState::at_rest();
        let mut z = Vec::with_capacity(n);
        let mut k = 0;
        while k < n {
            // A stage is one segment, or a whole braking zone: on entering one, every
            // coast/brake sequence through it is simulated from the true state, so
            // the stop at its line is exact rather than read off the speed grid.
            let zone_line = (rules[k] == SegmentRule::BrakeZone)
                .then(|| lines.iter().find(|l| l.segment >= k).copied())
                .flatten();
            let last = zone_line.map_or(k, |l| l.segment);
            let len = last + 1 - k;
            let sequences: Vec<Vec<Action>> = match zone_line {
                Some(_) if len <= MAX_ZONE_ENUMERATION => (0..1u32 << len)
                    .map(|mask| {
                        (0..len)
                            .map(|j| {
                                if (mask >> j) & 1 == 1 {
                                    Action::Brake
                                } else {
                                    Action::Coast
                                }
                            })
                            .collect()
                    })
                    .collect(),
                _ => rules[k].actions().iter().map(|&a| vec![a]).collect(),
            };
            let last = k + sequences[0].len() - 1;
            let mut options: Vec<(f64, f64, Vec<Action>, LapState, bool)> = sequences
                .into_iter()
                .map(|seq| {
                    let mut trial = st;
                    let (e0, t0) = (trial.energy_j(), trial.t_s);
                    let ended = (k..)
                        .zip(&seq)
                        .any(|(j, &a)| stepper.segment(&mut trial, j, a));
                    let next = judge(scenario, &st, &trial, ended, last + 1 == n);
                    let q = (trial.energy_j() - e0)
                        + main.lambda * (trial.t_s - t0)
                        + continuation(&main.values, last, next);
                    let projected =
                        guard.map_or(0.0, |g| trial.t_s + time_after(&g.time_to_go, last, next));
                    (q, projected, seq, trial, ended)
                })
                .collect();
            evaluations += options.iter().map(|o| o.2.len()).sum::<usize>();
            options.sort_by(|x, y| x.0.total_cmp(&y.0));
            let pick = match guard {
                None => 0,
                Some(_) => options
                    .iter()
                    .position(|o| o.1 <= t_max)
                    .unwrap_or_else(|| {
                        (0..options.len())
                            .min_by(|&i, &j| options[i].1.total_cmp(&options[j].1))
                            .unwrap_or(0)
                    }),
            };
            let (_, _, seq, next_state, ended) = options.swap_remove(pick);
            let a = seq[seq.len() - 1];
            z.extend(seq);
            st = next_state;
            if ended {
                // The car is at rest: the remaining decisions do nothing; keep the action.
                z.resize(n, a);
                break;
            }
            k = last + 1;
        }
        let summary = simulate_lap(scenario, &course, &z, brake, None);
        (z, summary)
    };
    let mut step = 0usize;
    let mut solve = |lambda: f64| {
        let (z, s) = rollout(&backward(lambda), None);
        step += 1;
        observe(&Progress {
            generation: step,
            best_cost: s.energy_j,
            mean_cost: lambda,
            evaluations: table_evaluations,
        });
        (z, s)
    };
    let cancelled = || cancel.load(Ordering::Relaxed);

    let feasible = |s: &LapSummary| Shortfalls::of(scenario, s).is_legal();
    type Best = Option<(f64, Vec<Action>, LapSummary)>;
    let mut best: Best = None;
    let consider = |lambda: f64, z: Vec<Action>, s: LapSummary, best: &mut Best| {
        if feasible(&s) && best.as_ref().is_none_or(|b| s.energy_j < b.2.energy_j) {
            *best = Some((lambda, z, s));
        }
    };
    let (z0, s0) = solve(0.0);
    let mut fallback = (0.0, z0.clone(), s0.clone());
    if s0.lap_time_s <= t_max {
        consider(0.0, z0, s0, &mut best);
    } else {
        // Bracket: raise λ until the lap meets the time limit.
        let (mut lo, mut hi) = (0.0, 10.0);
        let mut bracketed = false;
        while hi <= 1e6 {
            if cancelled() {
                return None;
            }
            let (z, s) = solve(hi);
            fallback = (hi, z.clone(), s.clone());
            if s.lap_time_s <= t_max {
                consider(hi, z, s, &mut best);
                bracketed = true;
                break;
            }
            lo = hi;
            hi *= 4.0;
        }
        if bracketed {
            for _ in 0..settings.bisection_iterations {
                if cancelled() {
                    return None;
                }
                let mid = 0.5 * (lo + hi);
                let (z, s) = solve(mid);
                if s.lap_time_s <= t_max {
                    consider(mid, z, s, &mut best);
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            // The multiplier's jump leaves time unused (the discrete problem has a
            // duality gap). Spend it: roll out more frugal policies (smaller λ),
            // guarded by the time to go of the feasible λ_hi policy.
            let hi_policy = backward(hi);
            for share in GUARDED_LAMBDA_SHARES {
                if cancelled() {
                    return None;
                }
                let main = backward(share * hi);
                let (z, s) = rollout(&main, Some(&hi_policy));
                consider(hi, z, s, &mut best);
            }
        }
    }
    let (lambda, z, summary) = best.clone().unwrap_or(fallback);
    Some(DpOutcome {
        feasible: best.is_some() && feasible(&summary),
        z,
        summary,
        lambda_j_per_s: lambda,
        speed_nodes: nodes,
        evaluations,
    })
}
