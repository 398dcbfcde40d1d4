//! The memetic step of the band GA ([`super::bands`]): a steepest-descent local
//! search over a plan's actions. The moves of a round: every switch between runs
//! shifted by one segment either way (a drive-off may grow into the free segments
//! after it); every free run slid by one segment, every pulse removed, every long
//! run split by the other action; every coast/brake/coast pattern of each braking
//! zone; and pairs of the biggest energy savers with the cheapest time buyers
//! among them, the trade a binding time limit asks for and no single move can
//! make. The drivability repair follows every move. A round evaluates them all in
//! parallel, collected in order (the result does not depend on the thread count),
//! and takes the best if it lowers the penalised cost
//! ([`crate::sim::rules::cost_j`] against the plan's time limit).

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::plan::PlanJudge;
use crate::model::{Scenario, SegmentRule};
use crate::sim::{Action, BrakeMode, Course, drivable};

/// How many energy-saving and how many time-buying single moves are paired.
const PAIRED: usize = 60;

/// One segment's change: segment `k` takes the action `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shift {
    k: usize,
    to: Action,
}

/// A move's outcome: its cost, and its energy and time against the plan's.
#[derive(Debug, Clone, Copy)]
struct Tried {
    cost: f64,
    de_j: f64,
    dt_s: f64,
}

/// The local search on one scenario, judged as the GAs judge ([`PlanJudge`]).
pub struct ActionSearch<'a> {
    judge: PlanJudge<'a>,
}

impl<'a> ActionSearch<'a> {
    pub fn new(scenario: &'a Scenario, course: &'a Course, brake: BrakeMode) -> Self {
        Self {
            judge: PlanJudge::new(scenario, course, brake),
        }
    }

    /// Local search from `z` for at most `max_evaluations` lap runs; returns the
    /// plan, its cost and the evaluations spent.
    pub fn polish(
        &self,
        mut z: Vec<Action>,
        max_evaluations: usize,
        cancel: Option<&AtomicBool>,
    ) -> (Vec<Action>, f64, usize) {
        let judge = &self.judge;
        let rules = judge.rules();
        let min = judge
            .scenario
            .drivability
            .min_run_segments(judge.scenario.limits.segment_m)
            .max(1);
        let run = |z: &[Action]| judge.run(z);
        let apply = |z: &[Action], moves: &[&Move]| {
            let mut y = z.to_vec();
            for s in moves.iter().flat_map(|m| m.iter()) {
                y[s.k] = s.to;
            }
            judge.repair(&mut y);
            y
        };
        let base = run(&z);
        let mut cost = judge.cost_of(&base);
        let (mut energy_j, mut time_s) = (base.energy_j, base.lap_time_s);
        let mut evaluations = 1;
        loop {
            if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                break;
            }
            let moves = all_moves(rules, &z, min);
            if moves.is_empty() || evaluations + moves.len() > max_evaluations {
                break;
            }
            let tried: Vec<Tried> = moves
                .par_iter()
                .map(|m| {
                    let r = run(&apply(&z, &[m]));
                    Tried::against(
                        judge.cost_of(&r),
                        (r.energy_j, r.lap_time_s),
                        (energy_j, time_s),
                    )
                })
                .collect();
            evaluations += moves.len();
            // Room is kept for the run of the plan a round moves to.
            let room = max_evaluations.saturating_sub(evaluations + 1);
            let pairs = pairs(&tried, &moves, room);
            let paired: Vec<f64> = pairs
                .par_iter()
                .map(|&(a, b)| judge.cost_of(&run(&apply(&z, &[&moves[a], &moves[b]]))))
                .collect();
            evaluations += pairs.len();
            // The best single move or pair, the first of equals.
            let single = (0..moves.len())
                .min_by(|&a, &b| tried[a].cost.total_cmp(&tried[b].cost).then(a.cmp(&b)))
                .map(|i| (tried[i].cost, vec![&moves[i]]));
            let pair = (0..pairs.len())
                .min_by(|&a, &b| paired[a].total_cmp(&paired[b]).then(a.cmp(&b)))
                .map(|i| (paired[i], vec![&moves[pairs[i].0], &moves[pairs[i].1]]));
            let best = match (single, pair) {
                (Some(s), Some(p)) => Some(if p.0 < s.0 { p } else { s }),
                (s, p) => s.or(p),
            };
            match best {
                Some((c, chosen)) if c < cost - 1e-9 => {
                    z = apply(&z, &chosen);
                    let r = run(&z);
                    evaluations += 1;
                    (cost, energy_j, time_s) = (c, r.energy_j, r.lap_time_s);
                }
                _ => break,
            }
        }
        (z, cost, evaluations)
    }
}

impl Tried {
    /// A move's outcome from its cost and its run's (energy, time) against the
    /// plan's.
    fn against(cost: f64, (energy_j, time_s): (f64, f64), (plan_j, plan_s): (f64, f64)) -> Self {
        Self {
            cost,
            de_j: energy_j - plan_j,
            dt_s: time_s - plan_s,
        }
    }
}

/// A move: segments and the actions they take.
type Move = Vec<Shift>;

/// The pairs of a round, at most `limit`, in the order they are tried: the
/// [`PAIRED`] biggest energy savers (most energy saved first), each with the
/// [`PAIRED`] cheapest time buyers (fewest joules per second bought first), where
/// the two moves are [`apart`].
fn pairs(tried: &[Tried], moves: &[Move], limit: usize) -> Vec<(usize, usize)> {
    let mut savers: Vec<usize> = (0..moves.len()).filter(|&i| tried[i].de_j < 0.0).collect();
    savers.sort_by(|&a, &b| tried[a].de_j.total_cmp(&tried[b].de_j).then(a.cmp(&b)));
    savers.truncate(PAIRED);
    let price = |i: usize| tried[i].de_j / -tried[i].dt_s;
    let mut buyers: Vec<usize> = (0..moves.len()).filter(|&i| tried[i].dt_s < 0.0).collect();
    buyers.sort_by(|&a, &b| price(a).total_cmp(&price(b)).then(a.cmp(&b)));
    buyers.truncate(PAIRED);
    savers
        .iter()
        .flat_map(|&a| buyers.iter().map(move |&b| (a, b)))
        .filter(|&(a, b)| apart(&moves[a], &moves[b]))
        .take(limit)
        .collect()
}

/// Whether two moves touch segments at least two apart (so that together they
/// are the two moves, not one other).
fn apart(a: &Move, b: &Move) -> bool {
    a.iter().all(|x| b.iter().all(|y| x.k.abs_diff(y.k) > 1))
}

/// Every move of a round: the switch shifts, the run moves and the zone moves.
fn all_moves(rules: &[SegmentRule], z: &[Action], min: usize) -> Vec<Move> {
    let mut out: Vec<Move> = switch_shifts(rules, z)
        .into_iter()
        .map(|s| vec![s])
        .collect();
    out.extend(run_moves(rules, z, min));
    out.extend(zone_moves(rules, z));
    out
}

/// Every switch between two runs shifted by one segment either way, where the
/// segment that changes is free.
fn switch_shifts(rules: &[SegmentRule], z: &[Action]) -> Vec<Shift> {
    // A free segment may take the action of its neighbour if the rules allow it
    // there (a drive-off run may grow into the free segments after it).
    let may = |k: usize, to: Action| {
        rules.get(k) == Some(&SegmentRule::Free) && SegmentRule::Free.allows(to)
    };
    let mut out = Vec::new();
    for k in 1..z.len() {
        if z[k] != z[k - 1] {
            // The run before grows by one, or the run after does.
            if may(k, z[k - 1]) {
                out.push(Shift { k, to: z[k - 1] });
            }
            if may(k - 1, z[k]) {
                out.push(Shift { k: k - 1, to: z[k] });
            }
        }
    }
    out
}

/// Every way to brake in each braking zone: coast, brake, then coast, for every
/// start and end of the braking (the zone's segments only).
fn zone_moves(rules: &[SegmentRule], z: &[Action]) -> Vec<Move> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < rules.len() {
        if rules[k] != SegmentRule::BrakeZone {
            k += 1;
            continue;
        }
        let first = k;
        while k < rules.len() && rules[k] == SegmentRule::BrakeZone {
            k += 1;
        }
        // (Braking from..to; the empty braking, coasting the whole zone, once.)
        let spans = (first..k)
            .flat_map(|from| (from + 1..=k).map(move |to| (from, to)))
            .chain([(k, k)]);
        for (from, to) in spans {
            let m: Vec<Shift> = (first..k)
                .map(|j| Shift {
                    k: j,
                    to: if (from..to).contains(&j) {
                        Action::Brake
                    } else {
                        Action::Coast
                    },
                })
                .collect();
            if m.iter().any(|s| z[s.k] != s.to) {
                out.push(m);
            }
        }
    }
    out
}

/// The moves that change a run as a whole: every free run slid one segment
/// either way (both its switches at once, its length kept), every pulse removed,
/// and every long run split by the other action.
fn run_moves(rules: &[SegmentRule], z: &[Action], min: usize) -> Vec<Move> {
    let free = |k: usize| rules.get(k) == Some(&SegmentRule::Free);
    let mut out = Vec::new();
    for r in drivable::runs(rules, z) {
        let (a, b) = (r.first_segment, r.last_segment);
        if !r.free || a == 0 || b + 1 >= z.len() || !free(a - 1) || !free(b + 1) {
            continue;
        }
        let other = z[a - 1];
        out.push(vec![
            Shift {
                k: a - 1,
                to: r.action,
            },
            Shift { k: b, to: other },
        ]);
        out.push(vec![
            Shift { k: a, to: other },
            Shift {
                k: b + 1,
                to: r.action,
            },
        ]);
        // A pulse coasted away; a long drive split by a coast, a long coast by a
        // pulse, of the minimum action, at each place it fits.
        if r.action == Action::Drive {
            out.push(
                (a..=b)
                    .map(|k| Shift {
                        k,
                        to: Action::Coast,
                    })
                    .collect(),
            );
        }
        if r.segments() >= 3 * min {
            let to = if r.action == Action::Drive {
                Action::Coast
            } else {
                Action::Drive
            };
            for first in a + min..=b + 1 - 2 * min {
                out.push((first..first + min).map(|k| Shift { k, to }).collect());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(k: usize) -> Move {
        vec![Shift {
            k,
            to: Action::Coast,
        }]
    }

    fn outcome(de_j: f64, dt_s: f64) -> Tried {
        Tried::against(0.0, (100.0 + de_j, 50.0 + dt_s), (100.0, 50.0))
    }

    /// Independent answer, by hand: on 15 free segments driven D×5 C×5 D×5 with
    /// a minimum run of one segment, only the middle coast has free segments on
    /// both sides: it slides either way and is split by a pulse at each of its
    /// three inner places; the runs at the start and the end stay. Next to a
    /// braking zone it stays too.
    #[test]
    fn only_a_run_between_free_segments_slides_or_splits() {
        let (d, c) = (
            |k| Shift {
                k,
                to: Action::Drive,
            },
            |k| Shift {
                k,
                to: Action::Coast,
            },
        );
        let z: Vec<Action> = [Action::Drive; 5]
            .into_iter()
            .chain([Action::Coast; 5])
            .chain([Action::Drive; 5])
            .collect();
        let mut rules = vec![SegmentRule::Free; 15];
        let want: Vec<Move> = vec![
            vec![c(4), d(9)],
            vec![d(5), c(10)],
            vec![d(6)],
            vec![d(7)],
            vec![d(8)],
        ];
        assert_eq!(run_moves(&rules, &z, 1), want);
        rules[10..].fill(SegmentRule::BrakeZone);
        assert!(run_moves(&rules, &z, 1).is_empty());
        // After a drive-off of 5 segments it stays as well.
        rules[10..].fill(SegmentRule::Free);
        rules[..5].fill(SegmentRule::Drive);
        assert!(run_moves(&rules, &z, 1).is_empty());
    }

    #[test]
    fn a_moves_outcome_is_counted_against_the_plan() {
        let t = Tried::against(7.0, (100.0, 50.0), (90.0, 60.0));
        assert_eq!((t.cost, t.de_j, t.dt_s), (7.0, 10.0, -10.0));
    }

    /// Independent answer, by hand: savers by energy saved, buyers by joules per
    /// second bought (1.5 J/s before 4 J/s), a saver next to its buyer left out.
    #[test]
    fn the_biggest_savers_are_paired_with_the_cheapest_time_buyers() {
        // (A move that saves nothing, or buys no time, is neither.)
        let moves = [at(10), at(20), at(11), at(40), at(60), at(80), at(100)];
        let tried = [
            outcome(-5.0, 2.0),
            outcome(-20.0, 4.0),
            outcome(3.0, -2.0),
            outcome(4.0, -1.0),
            outcome(1.0, 1.0),
            outcome(0.0, 3.0),
            outcome(2.0, 0.0),
        ];
        assert_eq!(pairs(&tried, &moves, 10), [(1, 2), (1, 3), (0, 3)]);
        assert_eq!(pairs(&tried, &moves, 2), [(1, 2), (1, 3)]);
        assert!(pairs(&tried, &moves, 0).is_empty());
        // Only the PAIRED biggest savers are paired.
        let moves: Vec<Move> = (0..PAIRED + 10)
            .map(|i| at(3 * i))
            .chain([at(1000)])
            .collect();
        let mut tried: Vec<Tried> = (0..PAIRED + 10)
            .map(|i| outcome(-1.0 - i as f64, 1.0))
            .collect();
        tried.push(outcome(1.0, -1.0));
        let found = pairs(&tried, &moves, usize::MAX);
        assert_eq!(found.len(), PAIRED);
        assert_eq!(found[0], (PAIRED + 9, PAIRED + 10));
        assert!(found.iter().all(|&(a, _)| a >= 10));
    }
}
