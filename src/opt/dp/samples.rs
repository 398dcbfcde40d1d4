//! Transitions sampled on a coarse speed grid, for interpolation onto the fine one.
//!
//! Away from braking zones a segment run is a smooth function of its start speed
//! (where it ends, what it spends, how long it takes), so the fine grid's
//! transitions are read off a cubic through four exact runs on a grid
//! [`SAMPLE_STEP_MPS`] apart instead of being integrated one by one: the table
//! costs about a tenth of the segment runs. Four stalls are interpolated alike
//! (what the run spent, the penalty of where it stalled). Wherever the run is not
//! smooth (a braking zone, the race's last segment, four samples that do not all
//! end the same way), the transition is integrated exactly. The
//! roll-out always runs on the true state, so the reported race stays exact.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Ctx;
use super::transition::{Next, judge};
use crate::model::SegmentRule;

/// Spacing of the exact samples, m/s.
pub(super) const SAMPLE_STEP_MPS: f64 = 0.1;

/// How a sampled run ended.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ending {
    /// Went on into the next segment, breaking no rule.
    Goes,
    /// Ended the race against the rules (a stall).
    Fails,
    /// Anything else (a stop, a broken stop rule): never interpolated.
    Other,
}

/// One sampled transition.
#[derive(Clone, Copy)]
struct Sample {
    speed_mps: f64,
    /// Energy plus any penalty, J.
    cost_j: f64,
    time_s: f64,
    ending: Ending,
}

/// An interpolated transition.
pub(super) enum Interpolated {
    /// Goes on at a speed, having spent an energy and a time.
    Goes {
        speed_mps: f64,
        cost_j: f64,
        time_s: f64,
    },
    /// Fails, costing energy plus penalty after a time.
    Fails { cost_j: f64, time_s: f64 },
}

/// The samples of every stage: `None` where a stage is always integrated exactly.
pub(super) struct Samples {
    pub step_mps: f64,
    /// Sample speeds per stage: 0, step, …
    count: usize,
    /// Per stage, per sample speed, per action (the rule's order).
    stages: Vec<Option<Vec<Sample>>>,
    actions: Vec<usize>,
    /// The stage whose samples each stage shares ([`super::Ctx::twin`]).
    twin: Vec<usize>,
}

impl Samples {
    /// Samples every smooth stage up to `speed_max_mps` (and two samples beyond);
    /// `None` when cancelled.
    pub fn new(ctx: &Ctx, speed_max_mps: f64, cancel: &AtomicBool) -> Option<Self> {
        let step = SAMPLE_STEP_MPS;
        let count = (speed_max_mps / step).ceil() as usize + 3;
        let stages = (0..ctx.n)
            .into_par_iter()
            .map(|k| {
                let exact = ctx.rules[k] == SegmentRule::BrakeZone || k + 1 == ctx.n;
                // Stages before the start are never reached; a twin's are its twin's.
                let shared = ctx.twin[k] != k;
                if exact || shared || k < ctx.start.stage || cancel.load(Ordering::Relaxed) {
                    return None;
                }
                Some(sample_stage(ctx, k, step, count))
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        Some(Self {
            step_mps: step,
            count,
            stages,
            actions: ctx.rules.iter().map(|r| r.actions().len()).collect(),
            twin: ctx.twin.clone(),
        })
    }

    /// Segment runs it took.
    pub fn runs(&self) -> usize {
        self.stages.iter().flatten().map(Vec::len).sum()
    }

    /// Where `speed_mps` sits among the samples: the first of the four samples
    /// around it (the first four at the bottom of the grid) and their cubic
    /// Lagrange weights; `None` beyond the top.
    #[inline]
    pub fn weights(&self, speed_mps: f64) -> Option<(usize, [f64; 4])> {
        let x = speed_mps / self.step_mps;
        if x.is_nan() || x < 0.0 {
            return None;
        }
        // x ≥ 0: truncation is the floor (and no call to libm's).
        let b = (x as usize).max(1) - 1;
        if b + 4 > self.count {
            return None;
        }
        let u = x - b as f64;
        Some((
            b,
            [
                -(u - 1.0) * (u - 2.0) * (u - 3.0) / 6.0,
                u * (u - 2.0) * (u - 3.0) / 2.0,
                -u * (u - 1.0) * (u - 3.0) / 2.0,
                u * (u - 1.0) * (u - 2.0) / 6.0,
            ],
        ))
    }

    /// The transition of stage `k`, action number `a`, interpolated with the
    /// [`Samples::weights`] of its start speed; `None` where the stage is not
    /// sampled or the four samples do not all go on, or all fail.
    #[inline]
    pub fn interpolate(
        &self,
        k: usize,
        a: usize,
        (b, w): (usize, [f64; 4]),
    ) -> Option<Interpolated> {
        let s = self.stages[self.twin[k]].as_ref()?;
        let na = self.actions[k];
        let p: [&Sample; 4] = std::array::from_fn(|m| &s[(b + m) * na + a]);
        let ending = p[0].ending;
        if ending == Ending::Other || p.iter().any(|q| q.ending != ending) {
            return None;
        }
        // Σ wᵢ·xᵢ in sample order (a plain array, so the sums inline).
        let dot = |x: [f64; 4]| w.iter().zip(x).map(|(w, x)| w * x).sum::<f64>();
        let cost_j = dot(p.map(|q| q.cost_j));
        let time_s = dot(p.map(|q| q.time_s));
        Some(match ending {
            Ending::Goes => Interpolated::Goes {
                speed_mps: dot(p.map(|q| q.speed_mps)),
                cost_j,
                time_s,
            },
            _ => Interpolated::Fails { cost_j, time_s },
        })
    }

    /// Whether stage `k` is sampled.
    pub fn covers(&self, k: usize) -> bool {
        self.stages[self.twin[k]].is_some()
    }
}

/// Exact runs of every action of stage `k` from `count` speeds `step` apart.
fn sample_stage(ctx: &Ctx, k: usize, step: f64, count: usize) -> Vec<Sample> {
    let actions = ctx.rules[k].actions();
    let s0_m = ctx.segment_start_m(k);
    let mut out = Vec::with_capacity(count * actions.len());
    for i in 0..count {
        let start = ctx.stepper.state_at(i as f64 * step, s0_m);
        for &a in actions {
            let mut st = start;
            let ended = ctx.stepper.segment(&mut st, k, a);
            let next = judge(ctx.scenario, &start, &st, ended, false);
            out.push(Sample {
                speed_mps: st.speed_mps,
                cost_j: st.energy_j() + next.penalty_j(),
                time_s: st.t_s,
                ending: match next {
                    Next::Speed(_) => Ending::Goes,
                    Next::Fail(_) => Ending::Fails,
                    Next::Done | Next::Penalized { .. } => Ending::Other,
                },
            });
        }
    }
    out
}
