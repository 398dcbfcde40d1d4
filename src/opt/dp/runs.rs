//! The DP's action state: what the driver is doing and for how long, so that the
//! minimum action and the pulse cap ([`crate::model::drivability`]) are kept exactly,
//! not by a penalty.
//!
//! A state is the current action a ∈ {drive, coast, brake}, the length r of its run
//! in segments (capped at the minimum L: r = L means "long enough to switch"), and,
//! with a pulse cap, the pulses c begun so far in this lap. A free segment may
//! continue the run (r + 1) or, once r = L, switch (r = 1; a switch to drive is a
//! pulse: c + 1, at most the cap). A zone segment (drive-off, braking zone) takes
//! its rule's actions, except that a free run still short of L may only continue
//! into it; after a zone segment the run counts as long enough (its action is the
//! zone's). The pulse count restarts at each lap's first segment. Without any
//! constraint there is one state and the DP is the paper's.

use crate::model::{Action, Scenario, SegmentRule};

/// No move: the action is not allowed from this state.
pub(super) const NO_MOVE: u32 = u32::MAX;

/// Action codes.
const DRIVE: usize = 0;
const COAST: usize = 1;
const BRAKE: usize = 2;

fn code(a: Action) -> usize {
    match a {
        Action::Drive => DRIVE,
        Action::Coast => COAST,
        Action::Brake => BRAKE,
    }
}

/// The state space and, per stage, the next state of every (state, action).
pub(in crate::opt) struct Runs {
    /// Minimum run, segments.
    min: usize,
    /// Pulse cap (0 when none: then c is always 0).
    cap: Option<usize>,
    /// States: (cap + 1) × (2·L + 1), or 1 without any constraint.
    pub states: usize,
    /// Whether the constraints had to be relaxed to fit the memory budget.
    pub relaxed: bool,
    /// Per stage: index into `moves`.
    kind: Vec<usize>,
    /// Per stage kind: the next state of (state, the stage rule's action index),
    /// state-major.
    moves: Vec<Vec<u32>>,
    /// Per stage kind: the same moves grouped for the backward pass.
    grouped: Vec<Moves>,
}

/// A stage's moves for the backward pass: the distinct (action, next state) pairs,
/// whose values to go are computed once each, and for every state the pairs it may
/// take, in the rule's action order (so ties go to the first action, as without
/// states).
pub(in crate::opt) struct Moves {
    /// (the rule's action index, next state).
    pub pairs: Vec<(usize, usize)>,
    /// Per state: indices into `pairs`.
    pub of_state: Vec<Vec<usize>>,
    /// Per rule action: its pairs, as (index into `pairs`, next state), so that a
    /// transition is read once for all the next states it leads to.
    pub of_action: Vec<Vec<(usize, usize)>>,
}

impl Moves {
    fn group(moves: &[u32], states: usize, actions: usize) -> Self {
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let of_state = (0..states)
            .map(|s| {
                (0..actions)
                    .filter(|&i| moves[s * actions + i] != NO_MOVE)
                    .map(|i| {
                        let pair = (i, moves[s * actions + i] as usize);
                        match pairs.iter().position(|p| *p == pair) {
                            Some(p) => p,
                            None => {
                                pairs.push(pair);
                                pairs.len() - 1
                            }
                        }
                    })
                    .collect()
            })
            .collect();
        let of_action = (0..actions)
            .map(|i| {
                (pairs.iter().enumerate())
                    .filter(|(_, pair)| pair.0 == i)
                    .map(|(p, &(_, ns))| (p, ns))
                    .collect()
            })
            .collect();
        Self {
            pairs,
            of_state,
            of_action,
        }
    }
}

/// What a stage is, for the moves: its rule and whether it begins a lap.
#[derive(Clone, Copy, PartialEq, Eq)]
struct StageKind {
    rule: SegmentRule,
    lap_start: bool,
}

impl Runs {
    /// The state space of `scenario`'s drivability over its stages, with at most
    /// `max_states` states (the DP's memory grows with them). A pulse cap above
    /// what a lap can hold is no constraint and is dropped; if the states still
    /// do not fit, the cap is dropped, then the minimum run shortened until they
    /// do (`relaxed` says so: the plan is then checked, not guaranteed).
    pub fn new(scenario: &Scenario, rules: &[SegmentRule], max_states: usize) -> Self {
        let d = scenario.drivability;
        let mut min = d.min_run_segments(scenario.limits.segment_m);
        // Each pulse is a free run of at least `min` with a segment after it.
        let most_pulses = scenario.segments_per_lap() / (min + 1) + 2;
        let mut cap = d.max_pulses_per_lap.filter(|&p| p < most_pulses);
        let mut relaxed = false;
        let count = |min: usize, cap: Option<usize>| (cap.unwrap_or(0) + 1) * (2 * min + 1);
        if count(min, cap) > max_states && cap.is_some() {
            cap = None;
            relaxed = true;
        }
        while count(min, cap) > max_states && min > 1 {
            min -= 1;
            relaxed = true;
        }
        let constrained = min > 1 || cap.is_some();
        let per = 2 * min + 1;
        let states = if constrained {
            (cap.unwrap_or(0) + 1) * per
        } else {
            1
        };
        let mut runs = Runs {
            min,
            cap,
            states,
            relaxed,
            kind: Vec::with_capacity(rules.len()),
            moves: Vec::new(),
            grouped: Vec::new(),
        };
        let per_lap = scenario.segments_per_lap();
        let mut kinds: Vec<StageKind> = Vec::new();
        for (k, &rule) in rules.iter().enumerate() {
            let sk = StageKind {
                rule,
                lap_start: k > 0 && k % per_lap == 0,
            };
            let i = match kinds.iter().position(|x| *x == sk) {
                Some(i) => i,
                None => {
                    kinds.push(sk);
                    let m = runs.moves_of(sk, constrained);
                    runs.grouped
                        .push(Moves::group(&m, runs.states, sk.rule.actions().len()));
                    runs.moves.push(m);
                    kinds.len() - 1
                }
            };
            runs.kind.push(i);
        }
        runs
    }

    /// The state before the race: free to take any action.
    pub fn start(&self) -> usize {
        if self.states == 1 {
            0
        } else {
            self.encode(0, BRAKE, self.min)
        }
    }

    /// Next states at stage `k`: entry `s · actions + i` for state `s` and the
    /// rule's action `i` ([`NO_MOVE`] when not allowed).
    pub fn moves(&self, k: usize) -> &[u32] {
        &self.moves[self.kind[k]]
    }

    /// The moves of stage `k`, grouped for the backward pass.
    pub fn grouped(&self, k: usize) -> &Moves {
        &self.grouped[self.kind[k]]
    }

    /// The state after taking the rule's action `i` at stage `k` from `s`.
    pub fn next(&self, k: usize, s: usize, i: usize, actions: usize) -> Option<usize> {
        let m = self.moves(k)[s * actions + i];
        (m != NO_MOVE).then_some(m as usize)
    }

    fn encode(&self, c: usize, a: usize, r: usize) -> usize {
        let per = 2 * self.min + 1;
        let within = match a {
            DRIVE => r - 1,
            COAST => self.min + r - 1,
            _ => 2 * self.min,
        };
        c * per + within
    }

    fn decode(&self, s: usize) -> (usize, usize, usize) {
        let per = 2 * self.min + 1;
        let (c, w) = (s / per, s % per);
        if w < self.min {
            (c, DRIVE, w + 1)
        } else if w < 2 * self.min {
            (c, COAST, w - self.min + 1)
        } else {
            (c, BRAKE, self.min)
        }
    }

    fn moves_of(&self, sk: StageKind, constrained: bool) -> Vec<u32> {
        let actions = sk.rule.actions();
        if !constrained {
            return vec![0; actions.len()];
        }
        let mut out = Vec::with_capacity(self.states * actions.len());
        for s in 0..self.states {
            let (c, a, r) = self.decode(s);
            let c = if sk.lap_start { 0 } else { c };
            for &act in actions {
                let b = code(act);
                let next = if sk.rule != SegmentRule::Free {
                    (r == self.min || b == a).then(|| self.encode(c, b, self.min))
                } else if b == a {
                    Some(self.encode(c, a, (r + 1).min(self.min)))
                } else if r < self.min {
                    None
                } else {
                    match self.cap {
                        None => Some(self.encode(0, b, 1)),
                        Some(p) => {
                            let c = c + usize::from(b == DRIVE);
                            (c <= p).then(|| self.encode(c, b, 1))
                        }
                    }
                };
                out.push(next.map_or(NO_MOVE, |s| s as u32));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Drivability;

    #[test]
    fn a_short_run_may_only_continue() {
        let mut s = Scenario::default_embedded();
        s.drivability = Drivability {
            min_action_m: 30.0,
            max_pulses_per_lap: Some(1),
            ..Drivability::NONE
        };
        let rules = s.segment_rules();
        let runs = Runs::new(&s, &rules, usize::MAX);
        assert_eq!(runs.states, 2 * 7);
        let free = rules.iter().position(|r| *r == SegmentRule::Free).unwrap();
        // Free actions are [coast, drive].
        let st = runs.start();
        let coast = runs.next(free, st, 0, 2).unwrap();
        // A coast of one segment may not switch to drive yet.
        let c1 = runs.next(free + 1, coast, 0, 2).unwrap();
        assert_eq!(runs.next(free + 1, coast, 1, 2), None);
        let c3 = runs.next(free + 2, c1, 0, 2).unwrap();
        let pulse = runs.next(free + 3, c3, 1, 2).unwrap();
        // The cap of one pulse: after coasting long enough, no second pulse.
        let mut st = pulse;
        for k in 0..3 {
            st = runs.next(free + 4 + k, st, 1, 2).unwrap();
        }
        let mut st = runs.next(free + 7, st, 0, 2).unwrap();
        for k in 0..3 {
            st = runs.next(free + 8 + k, st, 0, 2).unwrap();
        }
        assert_eq!(runs.next(free + 11, st, 1, 2), None);
        assert!(runs.next(free + 11, st, 0, 2).is_some());
    }

    #[test]
    fn a_vacuous_cap_is_dropped_and_a_tight_budget_relaxes() {
        let mut s = Scenario::default_embedded();
        s.drivability = Drivability {
            min_action_m: 30.0,
            max_pulses_per_lap: Some(100),
            ..Drivability::NONE
        };
        let rules = s.segment_rules();
        let runs = Runs::new(&s, &rules, usize::MAX);
        assert_eq!(
            (runs.states, runs.relaxed),
            (7, false),
            "100 pulses do not fit a lap"
        );
        s.drivability.max_pulses_per_lap = Some(6);
        let runs = Runs::new(&s, &rules, 20);
        assert_eq!((runs.states, runs.relaxed), (7, true), "the cap goes first");
        let runs = Runs::new(&s, &rules, 5);
        assert_eq!(
            (runs.states, runs.relaxed),
            (5, true),
            "then the minimum run"
        );
    }

    #[test]
    fn no_constraint_is_one_state() {
        let mut s = Scenario::default_embedded();
        s.drivability = Drivability::NONE;
        let runs = Runs::new(&s, &s.segment_rules(), usize::MAX);
        assert_eq!(runs.states, 1);
        assert_eq!(runs.next(10, 0, 1, 2), Some(0));
    }
}
