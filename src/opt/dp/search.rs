//! The search for the lap-time multiplier: the smallest λ whose policy's roll-out
//! meets the time limit. λ = 0 and the bracket's ends (10 J/s, then × 4) are tried
//! two at a time until one is fast enough; the bracket [lo, hi] (lo too slow, hi
//! fast enough) is then closed in on by trisection, two inner points at once, until
//! it is narrower than a relative tolerance. The roll-out's race time is a step
//! function of λ, and not even monotone, so a secant or Brent step buys nothing on
//! it; two points per round halve the rounds of a bisection on two cores. The
//! points do not depend on the thread count, nor does the answer.
//!
//! With a λ known to be near the answer (the resolution check's: the coarser
//! grid's; a re-plan's: the plan being followed), pairs around it come first
//! ([`Near`]); a re-plan takes the first fast-enough one as its guard.
//!
//! The multiplier's jump leaves time unused (the discrete problem has a duality
//! gap); more frugal rankings (the feasible policy tilted to smaller λ) guarded by
//! its time to go spend it. The guarded roll-outs are independent and run in
//! parallel, their results taken in a fixed order.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Ctx;
use super::grid::Grid;
use super::rollout::{Rolled, rollout, rollout_frugal};
use super::table::{Policy, Pool, Table};
use crate::opt::ga::Progress;
use crate::sim::rules::Shortfalls;

/// Multipliers (as shares of the feasible λ) whose frugal rankings are rolled out
/// under the time guard. Which one spends least varies from race to race (0.475
/// to 0.98 on the lap, the 3- and 7-lap races and their re-plans), and a roll-out
/// is cheap: a dense set.
const FRUGAL_SHARES: [f64; 16] = [
    0.0, 0.3, 0.45, 0.55, 0.625, 0.7, 0.75, 0.8, 0.85, 0.875, 0.9, 0.925, 0.95, 0.965, 0.98, 0.99,
];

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

/// Where a search starts when a λ near the answer is known.
#[derive(Debug, Clone, Copy)]
pub(super) enum Near {
    /// Another grid's answer (the resolution check's coarser grid, a tube's
    /// grid): the pair ±[`NEAR_STEP`] around it first, then pairs further out
    /// on the side the answer lies ([`Search::bracket_near`]); the search goes
    /// on as usual from the bracket they give (or from 0).
    OtherGrid(f64),
    /// The multiplier of the plan being re-planned. The frugal rankings under
    /// the guard ([`rollout_frugal`]) spend the time a too-fast guard leaves
    /// (the plans hardly move as the tolerance goes from 1 % to 8 %), so a
    /// re-plan needs no bracket: the smallest fast-enough of the pairs
    /// λ·{1, 1 + [`REPLAN_STEP`]}, then λ·(1 + step)^{2, 3}, … (up to
    /// [`REPLAN_ROUNDS`]) is the guard, its time to go kept from its own pass.
    Replan(f64),
}

/// Another grid's pairs ([`Near::OtherGrid`]): the relative step and the most
/// pairs (out to about ×1.5 either way; a finer grid's answer has been found up
/// to a tenth below the coarser one's: the Assen lap's tube, 53.3 → 47.7 J/s).
pub(super) const NEAR_STEP: f64 = 1.1;
pub(super) const NEAR_ROUNDS: usize = 3;

/// A re-plan's pairs of multipliers: relative step and most rounds (to about
/// ×2.5 the plan's; beyond, the search goes on from 0 as without a hint).
pub(super) const REPLAN_STEP: f64 = 0.06;
pub(super) const REPLAN_ROUNDS: usize = 8;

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
    /// The policy (with its time to go) of the fastest-enough λ found by a
    /// timed pair, for the guard.
    pub kept: Mutex<Option<Policy>>,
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
        // A re-plan's guard comes without a bracket.
        let hi = if lo.is_nan() {
            hi
        } else {
            self.close_in(lo, hi, &mut tally, &mut best)?
        };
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
        match self.hint {
            Some(Near::OtherGrid(h)) if h > 0.0 => {
                if let Some(found) = self.bracket_near(h, tally, best) {
                    return Some(found);
                }
            }
            Some(Near::Replan(h)) if h > 0.0 => {
                if let Some(c) = self.replan_guard(h, tally, best) {
                    return Some((f64::NAN, c.lambda, c));
                }
            }
            _ => {}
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

    /// Pairs about another grid's answer `h` ([`Near::OtherGrid`]): h ÷ and ×
    /// [`NEAR_STEP`], then, while all tried are fast enough (or all too slow),
    /// the next two steps down (or up), up to [`NEAR_ROUNDS`] pairs. Returns the
    /// bracket (the largest too slow below the smallest fast enough, and that
    /// candidate) once there is one.
    fn bracket_near(
        &self,
        h: f64,
        tally: &mut Tally,
        best: &mut Option<Candidate>,
    ) -> Option<(f64, f64, Candidate)> {
        let mut pair = [h / NEAR_STEP, h * NEAR_STEP];
        let (mut slow, mut fast): (Vec<f64>, Option<Candidate>) = (Vec::new(), None);
        for _ in 0..NEAR_ROUNDS {
            if self.cancelled() {
                return None;
            }
            for c in self.solve_pair(pair[0], pair[1]) {
                tally.tell(&c);
                if !self.fast_enough(&c) {
                    slow.push(c.lambda);
                    continue;
                }
                self.consider(&c, best);
                if fast.as_ref().is_none_or(|f| c.lambda < f.lambda) {
                    fast = Some(c);
                }
            }
            if let Some(hi) = &fast {
                let below = slow.iter().copied().filter(|&l| l < hi.lambda);
                if let Some(lo) = below.reduce(f64::max) {
                    return Some((lo, hi.lambda, hi.clone()));
                }
            }
            pair = match &fast {
                // All fast enough: further down.
                Some(hi) => [hi.lambda / NEAR_STEP.powi(2), hi.lambda / NEAR_STEP],
                // All too slow: further up.
                None => {
                    let lo = slow.iter().copied().fold(h, f64::max);
                    [lo * NEAR_STEP, lo * NEAR_STEP.powi(2)]
                }
            };
        }
        None
    }

    /// A re-plan's guard ([`Near::Replan`]): the smallest fast-enough multiplier
    /// of the first pair that has one, its policy kept for [`Search::guarded`];
    /// `None` when none is fast enough.
    fn replan_guard(
        &self,
        h: f64,
        tally: &mut Tally,
        best: &mut Option<Candidate>,
    ) -> Option<Candidate> {
        let step = 1.0 + REPLAN_STEP;
        for round in 0..REPLAN_ROUNDS as i32 {
            if self.cancelled() {
                return None;
            }
            let pair = [h * step.powi(2 * round), h * step.powi(2 * round + 1)];
            let mut found = None;
            for (c, policy) in self.solve_pair_timed(pair) {
                tally.tell(&c);
                if found.is_none() && self.fast_enough(&c) {
                    self.consider(&c, best);
                    self.keep(policy);
                    found = Some(c);
                } else {
                    policy.recycle(self.pool);
                }
            }
            if found.is_some() {
                return found;
            }
        }
        None
    }

    /// Two unguarded roll-outs at once, their policies passed with the time to go
    /// and handed back.
    fn solve_pair_timed(&self, [a, b]: [f64; 2]) -> [(Candidate, Policy); 2] {
        let one = |lambda: f64| {
            let policy = self.backward(lambda, true);
            let rolled = rollout(self.ctx, self.grid, &policy, None);
            (Candidate { lambda, rolled }, policy)
        };
        let (ca, cb) = rayon::join(|| one(a), || one(b));
        [ca, cb]
    }

    /// Keeps `policy` as the guard candidate, recycling the one before.
    fn keep(&self, policy: Policy) {
        if let Ok(mut kept) = self.kept.lock()
            && let Some(old) = kept.replace(policy)
        {
            old.recycle(self.pool);
        }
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

    /// The frugal rankings' roll-outs under the guard of the λ = `hi` policy
    /// (one backward pass, with the time to go).
    fn guarded(&self, hi: f64) -> Vec<Candidate> {
        let kept = self.kept.lock().ok().and_then(|mut k| k.take());
        let guard = match kept {
            Some(p) if p.lambda == hi => p,
            other => {
                if let Some(p) = other {
                    p.recycle(self.pool);
                }
                self.backward(hi, true)
            }
        };
        let found = FRUGAL_SHARES
            .par_iter()
            .map(|share| Candidate {
                lambda: hi,
                rolled: rollout_frugal(self.ctx, self.grid, &guard, share * hi),
            })
            .collect();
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
