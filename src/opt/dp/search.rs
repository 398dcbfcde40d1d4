//! The search for the lap-time multiplier: the smallest λ whose policy's roll-out
//! meets the time limit. λ = 0 and the bracket's ends (10 J/s, then × 4) are tried
//! two at a time until one is fast enough; the bracket [lo, hi] (lo too slow, hi
//! fast enough) is then closed in on by trisection, two inner points at once, until
//! it is narrower than a relative tolerance. The roll-out's race time is a step
//! function of λ, and not even monotone, so a secant or Brent step buys nothing on
//! it; two points per round halve the rounds of a bisection on two cores. The
//! points do not depend on the thread count, nor does the answer.
//!
//! With a λ known to be near the answer (a re-plan's: the plan being followed;
//! the resolution check's: the coarser grid's), pairs around it come first
//! ([`Near`]): a race that goes about as planned is bracketed by the first pair.
//!
//! The multiplier's jump leaves time unused (the discrete problem has a duality
//! gap); more frugal policies (smaller λ) guarded by the time to go of the feasible
//! one spend it. The guarded roll-outs are independent and run in parallel, their
//! results taken in a fixed order.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Ctx;
use super::grid::Grid;
use super::rollout::{Rolled, rollout};
use super::table::{Policy, Pool, Table};
use crate::opt::ga::Progress;
use crate::sim::rules::Shortfalls;

/// Multipliers (as shares of the feasible λ) whose policies are rolled out under
/// the time guard.
const GUARDED_LAMBDA_SHARES: [f64; 8] = [0.0, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98];

/// The bracket's first upper end, J/s, its growth factor, and the largest λ tried.
const LAMBDA_FIRST: f64 = 10.0;
const LAMBDA_GROWTH: f64 = 4.0;
const LAMBDA_MAX: f64 = 1e6;

/// A rolled-out strategy and the λ it came from.
#[derive(Clone)]
pub(super) struct Candidate {
    pub lambda: f64,
    pub rolled: Rolled,
}

/// What the search found.
pub(super) struct Found {
    /// The least-energy legal candidate.
    pub best: Option<Candidate>,
    /// The last candidate tried on the way up, for when none is legal.
    pub fallback: Candidate,
    /// Segment simulations of the roll-outs.
    pub evaluations: usize,
}

/// Counts the roll-outs and tells the observer of each.
struct Tally<'o> {
    step: &'o mut usize,
    evaluations: usize,
    observe: &'o mut dyn FnMut(&Progress),
    transitions: usize,
}

impl Tally<'_> {
    fn tell(&mut self, c: &Candidate) {
        self.evaluations += c.rolled.evaluations;
        *self.step += 1;
        (self.observe)(&Progress {
            generation: *self.step,
            best_cost: c.rolled.summary.energy_j,
            mean_cost: c.lambda,
            evaluations: self.transitions,
        });
    }
}

/// Where a search starts when a λ near the answer is known: the pair
/// `λ / (1 + w)`, `λ·(1 + w)` first; then, for `rounds − 1` more pairs, on the
/// side the answer lies, each `w` three times the last, until a slow and a fast
/// one bracket it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Near {
    pub lambda: f64,
    pub width: f64,
    pub rounds: usize,
}

impl Near {
    /// Another grid's answer (the resolution check): one pair, ±10 %.
    pub fn other_grid(lambda: f64) -> Self {
        Self {
            lambda,
            width: 0.1,
            rounds: 1,
        }
    }

    /// The multiplier of the plan being re-planned: the race went about as
    /// planned, so the answer is close and a pair as wide as the tolerance may
    /// bracket it at once; widening up to ×2.5 and ÷2.5 in five pairs.
    pub fn replan(lambda: f64, tolerance: f64) -> Self {
        Self {
            lambda,
            width: 0.5 * tolerance,
            rounds: 5,
        }
    }
}

/// One search over one table.
pub(super) struct Search<'a> {
    pub ctx: &'a Ctx<'a>,
    pub table: &'a Table,
    pub grid: &'a Grid,
    /// Relative width of the final bracket.
    pub tolerance: f64,
    /// A λ expected near the answer and how to look around it ([`Near`]); if
    /// that does not bracket the answer, the search goes on from 0 as without it.
    pub hint: Option<Near>,
    pub max_iterations: usize,
    pub cancel: &'a AtomicBool,
    /// Buffers for the backward passes.
    pub pool: &'a Pool,
}

impl Search<'_> {
    fn legal(&self, c: &Candidate) -> bool {
        Shortfalls::of(self.ctx.scenario, &c.rolled.summary).is_legal()
    }

    fn fast_enough(&self, c: &Candidate) -> bool {
        c.rolled.summary.lap_time_s <= self.ctx.t_max_s
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Keeps `c` in `best` if it meets the plan's time limit (the race's less the
    /// drivability margin) and the rules, and spends less.
    fn consider(&self, c: &Candidate, best: &mut Option<Candidate>) {
        let better = best
            .as_ref()
            .is_none_or(|b| c.rolled.summary.energy_j < b.rolled.summary.energy_j);
        if better && self.fast_enough(c) && self.legal(c) {
            *best = Some(c.clone());
        }
    }

    /// The unguarded roll-out of the λ policy.
    fn solve(&self, lambda: f64) -> Candidate {
        let policy = self.backward(lambda, false);
        let rolled = rollout(self.ctx, self.grid, &policy, None);
        policy.recycle(self.pool);
        Candidate { lambda, rolled }
    }

    fn backward(&self, lambda: f64, with_time: bool) -> Policy {
        (self.table).backward(self.grid, &self.ctx.runs, lambda, with_time, self.pool)
    }

    /// Two unguarded roll-outs at once.
    fn solve_pair(&self, a: f64, b: f64) -> [Candidate; 2] {
        let (ca, cb) = rayon::join(|| self.solve(a), || self.solve(b));
        [ca, cb]
    }

    /// Runs the search; `observe` hears of every unguarded roll-out (its number in
    /// `generation`, λ in `mean_cost`, its energy in `best_cost`). `None` when
    /// cancelled.
    pub fn run(&self, step: &mut usize, observe: &mut dyn FnMut(&Progress)) -> Option<Found> {
        let mut tally = Tally {
            step,
            evaluations: 0,
            observe,
            transitions: self.table.len(),
        };
        let mut best = None;
        let (lo, hi, fallback) = self.bracket(&mut tally, &mut best)?;
        if hi.is_nan() || hi == 0.0 {
            return Some(Found {
                best,
                fallback,
                evaluations: tally.evaluations,
            });
        }
        let hi = self.close_in(lo, hi, &mut tally, &mut best)?;
        for c in &self.guarded(hi) {
            tally.evaluations += c.rolled.evaluations;
            self.consider(c, &mut best);
        }
        Some(Found {
            best,
            fallback,
            evaluations: tally.evaluations,
        })
    }

    /// λ = 0 and the bracket's ends (around the hint first, if any), two at a time:
    /// the first fast enough ends it. Returns (lo, hi, the last candidate tried
    /// in order), hi NaN when nothing up to [`LAMBDA_MAX`] is fast enough.
    fn bracket(
        &self,
        tally: &mut Tally,
        best: &mut Option<Candidate>,
    ) -> Option<(f64, f64, Candidate)> {
        if let Some(near) = self.hint.filter(|h| h.lambda > 0.0)
            && let Some(found) = self.bracket_near(near, tally, best)
        {
            return Some(found);
        }
        let (mut lo, mut hi) = (f64::NAN, f64::NAN);
        let mut pair = [0.0, LAMBDA_FIRST];
        loop {
            if self.cancelled() {
                return None;
            }
            let [a, b] = self.solve_pair(pair[0], pair[1]);
            tally.tell(&a);
            tally.tell(&b);
            let mut last = None;
            for c in [a, b] {
                if self.fast_enough(&c) {
                    self.consider(&c, best);
                    hi = c.lambda;
                    return Some((lo, hi, c));
                }
                lo = c.lambda;
                last = Some(c);
            }
            pair = [
                pair[1] * LAMBDA_GROWTH,
                pair[1] * LAMBDA_GROWTH * LAMBDA_GROWTH,
            ];
            match last {
                Some(c) if pair[0] > LAMBDA_MAX => return Some((lo, hi, c)),
                _ => {}
            }
        }
    }

    /// The pairs around a λ near the answer ([`Near`]): (lo, hi, the hi
    /// candidate) once a slow and a fast one bracket it; `None` when they do not
    /// (or the times are not monotone there).
    fn bracket_near(
        &self,
        near: Near,
        tally: &mut Tally,
        best: &mut Option<Candidate>,
    ) -> Option<(f64, f64, Candidate)> {
        let (mut lo, mut hi): (Option<f64>, Option<Candidate>) = (None, None);
        let mut w = near.width;
        let mut pair = [near.lambda / (1.0 + w), near.lambda * (1.0 + w)];
        for _ in 0..near.rounds {
            if self.cancelled() {
                return None;
            }
            for c in self.solve_pair(pair[0], pair[1]) {
                tally.tell(&c);
                if self.fast_enough(&c) {
                    self.consider(&c, best);
                    if hi.as_ref().is_none_or(|h| c.lambda < h.lambda) {
                        hi = Some(c);
                    }
                } else if lo.is_none_or(|l| c.lambda > l) {
                    lo = Some(c.lambda);
                }
            }
            w *= 3.0;
            match (lo, &hi) {
                (Some(l), Some(h)) => return (l < h.lambda).then(|| (l, h.lambda, h.clone())),
                (Some(l), None) => pair = [l * (1.0 + w), l * (1.0 + w).powi(2)],
                (None, Some(h)) => pair = [h.lambda / (1.0 + w).powi(2), h.lambda / (1.0 + w)],
                (None, None) => return None,
            }
        }
        None
    }

    /// Trisection of [lo, hi]: two inner points at once, the smallest fast enough
    /// the new hi, until the bracket is narrow; returns hi.
    fn close_in(
        &self,
        mut lo: f64,
        mut hi: f64,
        tally: &mut Tally,
        best: &mut Option<Candidate>,
    ) -> Option<f64> {
        for _ in 0..self.max_iterations {
            if hi - lo <= self.tolerance * hi {
                break;
            }
            if self.cancelled() {
                return None;
            }
            let (a, b) = thirds(lo, hi);
            let [ca, cb] = self.solve_pair(a, b);
            tally.tell(&ca);
            tally.tell(&cb);
            let (fa, fb) = (self.fast_enough(&ca), self.fast_enough(&cb));
            for (c, fast) in [(&ca, fa), (&cb, fb)] {
                if fast {
                    self.consider(c, best);
                }
            }
            (lo, hi) = narrowed((lo, hi), (a, b), (fa, fb));
        }
        (!self.cancelled()).then_some(hi)
    }

    /// The frugal policies' roll-outs under the guard of the λ = `hi` policy.
    /// The guard's pass (with the time to go: about two plain ones) runs beside
    /// the first two frugal policies' passes.
    fn guarded(&self, hi: f64) -> Vec<Candidate> {
        let (first, rest) = GUARDED_LAMBDA_SHARES.split_at(2);
        let (guard, early) = rayon::join(
            || self.backward(hi, true),
            || {
                first
                    .iter()
                    .map(|share| self.backward(share * hi, false))
                    .collect::<Vec<_>>()
            },
        );
        let roll = |main: Policy| {
            let rolled = rollout(self.ctx, self.grid, &main, Some(&guard));
            main.recycle(self.pool);
            Candidate { lambda: hi, rolled }
        };
        let mut found: Vec<Candidate> = early.into_par_iter().map(roll).collect();
        found.par_extend(
            rest.par_iter()
                .map(|share| roll(self.backward(share * hi, false))),
        );
        guard.recycle(self.pool);
        found
    }
}

/// The two inner points of a trisection of [lo, hi], at a third and two thirds.
fn thirds(lo: f64, hi: f64) -> (f64, f64) {
    let w = (hi - lo) / 3.0;
    (lo + w, lo + 2.0 * w)
}

/// The bracket [lo, hi] narrowed by its inner points `a` < `b` and whether each
/// was fast enough: the fast-enough multipliers are those above a threshold, so
/// the threshold lies below the first fast point and above the last slow one.
fn narrowed((lo, hi): (f64, f64), (a, b): (f64, f64), fast: (bool, bool)) -> (f64, f64) {
    match fast {
        (true, _) => (lo, a),
        (false, true) => (a, b),
        (false, false) => (b, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent answer: the trisection of [1, 4] probes 2 and 3, and keeps the
    /// third that holds the threshold between slow and fast enough.
    #[test]
    fn the_trisection_keeps_the_third_that_holds_the_threshold() {
        assert_eq!(thirds(1.0, 4.0), (2.0, 3.0));
        let (lo, hi) = (1.0, 4.0);
        let (a, b) = thirds(lo, hi);
        assert_eq!(narrowed((lo, hi), (a, b), (true, true)), (1.0, 2.0));
        assert_eq!(narrowed((lo, hi), (a, b), (false, true)), (2.0, 3.0));
        assert_eq!(narrowed((lo, hi), (a, b), (false, false)), (3.0, 4.0));
        // Bisected like this, a threshold at 2.7 is closed in on within a 1e-6 bracket.
        let (mut lo, mut hi) = (0.0, 10.0);
        for _ in 0..40 {
            let (a, b) = thirds(lo, hi);
            (lo, hi) = narrowed((lo, hi), (a, b), (a >= 2.7, b >= 2.7));
        }
        assert!(lo <= 2.7 && 2.7 <= hi && hi - lo < 1e-6, "[{lo}, {hi}]");
    }
}
