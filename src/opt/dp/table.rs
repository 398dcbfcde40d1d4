//! The DP's transitions and its backward pass.
//!
//! A transition is one segment simulated with the lap integrator from one grid speed
//! with one allowed action; it does not depend on λ, so each level's table is built
//! once (stages in parallel, collected in order, so the table is the same with any
//! thread count). It is stored as a struct of arrays, each transition already
//! resolved to the cell of the next stage it lands in, so a backward pass is a
//! tight loop of loads and multiply-adds.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Ctx;
use super::grid::{BIG, Grid, Stored, lerp};
use super::runs::Runs;
use super::samples::{Interpolated, Samples};
use super::transition::{Next, judge};

/// A stage's cell that means "the race is over" or "off the grid", before the
/// table resolves it to the grid's sentinel ([`Grid::done_cell`], [`Grid::out_cell`]).
const DONE: u32 = u32::MAX;
const OUT: u32 = u32::MAX - 1;

/// The time to go of a node no policy can use, s (above any race time).
const BIG_TIME_S: f64 = 1e9;

/// The policy for one λ: one row per action state ([`Runs`]), each flat over the
/// grid's nodes and sentinel cells.
pub(super) struct Policy {
    pub lambda: f64,
    /// Length of a row.
    stride: usize,
    /// Least E + λ·T to go from each node.
    values: Vec<Stored>,
    /// The race time that policy still spends from each node, s (empty unless
    /// asked for).
    time_to_go: Vec<Stored>,
}

/// Buffers of finished policies, reused by the next backward passes: a race's
/// value function is tens of MB, and fresh pages cost more than the pass.
#[derive(Default)]
pub(super) struct Pool(Mutex<Vec<Vec<Stored>>>);

impl Pool {
    /// A buffer of `len` values (their contents are whatever a pass left).
    fn take(&self, len: usize) -> Vec<Stored> {
        let found = self.0.lock().ok().and_then(|mut p| p.pop());
        let mut v = found.unwrap_or_default();
        v.resize(len, 0.0);
        v
    }

    fn give(&self, v: Vec<Stored>) {
        if v.capacity() > 0
            && let Ok(mut p) = self.0.lock()
        {
            p.push(v);
        }
    }
}

impl Policy {
    /// Hands the policy's buffers back to `pool`.
    pub fn recycle(self, pool: &Pool) {
        pool.give(self.values);
        pool.give(self.time_to_go);
    }

    /// The values to go in action state `s`.
    pub fn values(&self, s: usize) -> &[Stored] {
        &self.values[s * self.stride..(s + 1) * self.stride]
    }

    /// The time to go in action state `s` (only for a policy built with time).
    pub fn time_to_go(&self, s: usize) -> &[Stored] {
        &self.time_to_go[s * self.stride..(s + 1) * self.stride]
    }
}

/// Every transition of one grid, struct of arrays: stage k's transitions start at
/// `first[k]`, node by node, `actions[k]` per node in the order of the rule's actions.
pub(super) struct Table {
    first: Vec<usize>,
    actions: Vec<usize>,
    /// Energy plus any penalty, J.
    cost_j: Vec<f64>,
    /// Time, s, and the fraction below, single precision: a third less to stream
    /// through per backward pass, errors far below the grid's.
    time_s: Vec<f32>,
    /// Lower node of the next stage's cell (or a sentinel cell), and the fraction.
    cell: Vec<u32>,
    frac: Vec<f32>,
    /// Segment runs integrated (the rest were interpolated).
    runs: usize,
    /// The first stage built (the plan's start); the backward pass stops there.
    start: usize,
}

/// One stage's transitions, before they are laid end to end.
#[derive(Default)]
struct Stage {
    cost_j: Vec<f64>,
    time_s: Vec<f32>,
    cell: Vec<u32>,
    frac: Vec<f32>,
    runs: usize,
}

impl Table {
    /// Every transition from every node of `grid`, interpolated from `samples`
    /// where they are smooth, integrated elsewhere; `None` when cancelled.
    pub fn build(ctx: &Ctx, grid: &Grid, samples: &Samples, cancel: &AtomicBool) -> Option<Self> {
        let n = ctx.n;
        // Each stage that is its own twin is run (its cells relative to the next
        // stage's first node); the others share its runs. A tube's stages share
        // where their windows do.
        let twin = |k: usize| {
            if grid.uniform() {
                ctx.twin[k]
            } else {
                grid.twin[k]
            }
        };
        let stages: Vec<Stage> = (0..n)
            .into_par_iter()
            .map(|k| {
                // Stages before the start are never reached.
                if k < ctx.start.stage || twin(k) != k || cancel.load(Ordering::Relaxed) {
                    return Stage::default();
                }
                stage(ctx, grid, samples, k)
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let total: usize = (ctx.start.stage..n)
            .map(|k| stages[twin(k)].cost_j.len())
            .sum();
        let mut t = Table {
            first: Vec::with_capacity(n),
            actions: (0..n).map(|k| ctx.rules[k].actions().len()).collect(),
            cost_j: Vec::with_capacity(total),
            time_s: Vec::with_capacity(total),
            cell: Vec::with_capacity(total),
            frac: Vec::with_capacity(total),
            runs: stages.iter().map(|s| s.runs).sum(),
            start: ctx.start.stage,
        };
        for k in 0..n {
            t.first.push(t.cost_j.len());
            if k < ctx.start.stage {
                continue;
            }
            let s = &stages[twin(k)];
            t.cost_j.extend_from_slice(&s.cost_j);
            t.time_s.extend_from_slice(&s.time_s);
            t.frac.extend_from_slice(&s.frac);
            // A relative cell: a node of the next stage, or a sentinel.
            let next_row = if k + 1 < n { grid.row(k + 1) } else { 0 };
            t.cell.extend(s.cell.iter().map(|&c| match c {
                DONE => grid.done_cell() as u32,
                OUT => grid.out_cell() as u32,
                node => (next_row + node as usize) as u32,
            }));
        }
        Some(t)
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.cost_j.len()
    }

    /// Segment runs integrated to build it.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// The most (action, next state) pairs of any stage.
    fn most_pairs(&self, runs: &Runs) -> usize {
        (0..self.first.len())
            .map(|k| runs.grouped(k).pairs.len())
            .max()
            .unwrap_or(0)
    }

    /// The backward pass for one λ: at every node of every stage of `grid` (the
    /// table's grid, or the same from a later first stage: a plan that starts
    /// later), in every action state of `runs`, the least E + λ·T to go and, with
    /// `with_time`, the time to go of the action that achieves it (only a guard
    /// needs it). The policy's rows are `grid`'s.
    pub fn backward(
        &self,
        grid: &Grid,
        runs: &Runs,
        lambda: f64,
        with_time: bool,
        pool: &Pool,
    ) -> Policy {
        assert!(grid.first >= self.start, "a pass before the table's start");
        // The table's cells count from its own first stage, the rows from the grid's.
        let base = (grid.first - self.start) * grid.nodes;
        let (stride, nodes) = (grid.total() + 4, grid.nodes);
        let (mut values, mut time_to_go) = policy_buffers(grid, runs, with_time, pool);
        let most_pairs = self.most_pairs(runs);
        // Per stage: E + λ·T to go (and time) of each (action, next state) pair and
        // one action's transitions, node by node; the least for a state and its time.
        let mut q = vec![0.0; most_pairs * nodes];
        let mut qt = vec![0.0; if with_time { most_pairs * nodes } else { 0 }];
        let (mut least, mut least_t) = (vec![0.0; nodes], vec![0.0; nodes]);
        let (mut here, mut took_s) = (vec![0.0; nodes], vec![0.0; nodes]);
        let (mut cell, mut frac) = (vec![0usize; nodes], vec![0.0; nodes]);
        for k in (grid.first..self.first.len()).rev() {
            let na = self.actions[k];
            let first = self.first[k];
            let moves = runs.grouped(k);
            // Each transition is read once and scored against every next state
            // its action leads to.
            for (i, targets) in moves.of_action.iter().enumerate() {
                for j in 0..nodes {
                    let y = first + j * na + i;
                    took_s[j] = f64::from(self.time_s[y]);
                    here[j] = self.cost_j[y] + lambda * took_s[j];
                    cell[j] = self.cell[y] as usize - base;
                    frac[j] = f64::from(self.frac[y]);
                }
                for &(p, ns) in targets {
                    let next = &values[ns * stride..(ns + 1) * stride];
                    let qp = &mut q[p * nodes..(p + 1) * nodes];
                    for (j, qj) in qp.iter_mut().enumerate() {
                        *qj = here[j] + lerp(next, cell[j], frac[j]);
                    }
                    if with_time {
                        let next = &time_to_go[ns * stride..(ns + 1) * stride];
                        let tp = &mut qt[p * nodes..(p + 1) * nodes];
                        for (j, tj) in tp.iter_mut().enumerate() {
                            *tj = took_s[j] + lerp(next, cell[j], frac[j]);
                        }
                    }
                }
            }
            for (s, pairs) in moves.of_state.iter().enumerate() {
                let out = s * stride + grid.row(k);
                let Some((&p0, rest)) = pairs.split_first() else {
                    // No action is allowed from this state here.
                    values[out..out + nodes].fill(BIG as Stored);
                    if with_time {
                        time_to_go[out..out + nodes].fill(BIG_TIME_S as Stored);
                    }
                    continue;
                };
                let row = |p: usize| p * nodes..(p + 1) * nodes;
                least.copy_from_slice(&q[row(p0)]);
                if with_time {
                    least_t.copy_from_slice(&qt[row(p0)]);
                }
                // The first of equal values is kept (the rule's action order).
                for &p in rest {
                    let qp = &q[row(p)];
                    if with_time {
                        let tp = &qt[row(p)];
                        for j in 0..nodes {
                            if qp[j] < least[j] {
                                (least[j], least_t[j]) = (qp[j], tp[j]);
                            }
                        }
                    } else {
                        for (v, &x) in least.iter_mut().zip(qp) {
                            if x < *v {
                                *v = x;
                            }
                        }
                    }
                }
                for (v, &l) in values[out..out + nodes].iter_mut().zip(&least) {
                    *v = l.min(BIG) as Stored;
                }
                if with_time {
                    for (t, &l) in time_to_go[out..out + nodes].iter_mut().zip(&least_t) {
                        *t = l as Stored;
                    }
                }
            }
        }
        Policy {
            lambda,
            stride,
            values,
            time_to_go,
        }
    }
}

/// A policy's value-function buffer (and with `with_time`, its time to go) from
/// `pool`, one row of `grid` per action state of `runs`: every node of every row
/// is written by the pass, so only the sentinels are set here.
fn policy_buffers(
    grid: &Grid,
    runs: &Runs,
    with_time: bool,
    pool: &Pool,
) -> (Vec<Stored>, Vec<Stored>) {
    let stride = grid.total() + 4;
    let sentinels = |v: &mut Vec<Stored>, done: f64, out: f64| {
        for s in 0..runs.states {
            let t = s * stride + grid.total();
            v[t..t + 2].fill(done as Stored);
            v[t + 2..t + 4].fill(out as Stored);
        }
    };
    let mut values = pool.take(runs.states * stride);
    sentinels(&mut values, 0.0, BIG);
    let mut time_to_go = Vec::new();
    if with_time {
        time_to_go = pool.take(runs.states * stride);
        sentinels(&mut time_to_go, 0.0, BIG_TIME_S);
    }
    (values, time_to_go)
}

/// The transitions of stage `k`.
fn stage(ctx: &Ctx, grid: &Grid, samples: &Samples, k: usize) -> Stage {
    let actions = ctx.rules[k].actions();
    let cap = grid.nodes * actions.len();
    let mut s = Stage {
        cost_j: Vec::with_capacity(cap),
        time_s: Vec::with_capacity(cap),
        cell: Vec::with_capacity(cap),
        frac: Vec::with_capacity(cap),
        runs: 0,
    };
    let s0_m = ctx.segment_start_m(k);
    let interpolate = samples.step_mps >= 2.0 * grid.dv_mps && samples.covers(k);
    for j in 0..grid.nodes {
        let v = grid.speed_mps(k, j);
        let weights = interpolate.then(|| samples.weights(v)).flatten();
        for (ai, &a) in actions.iter().enumerate() {
            let smooth = weights.and_then(|w| samples.interpolate(k, ai, w));
            let (energy_j, time_s, next) = match smooth {
                Some(Interpolated::Goes {
                    speed_mps,
                    cost_j,
                    time_s,
                }) => (cost_j, time_s, Next::Speed(speed_mps)),
                // The penalty is in the interpolated cost.
                Some(Interpolated::Fails { cost_j, time_s }) => (cost_j, time_s, Next::Done),
                None => {
                    let start = ctx.stepper.state_at(v, s0_m);
                    let mut st = start;
                    let ended = ctx.stepper.segment(&mut st, k, a);
                    s.runs += 1;
                    let next = judge(ctx.scenario, &start, &st, ended, k + 1 == ctx.n);
                    (st.energy_j(), st.t_s, next)
                }
            };
            // The cell relative to the next stage (shared by the stage's twins).
            let (cell, frac) = match next.speed_mps() {
                None => (DONE, 0.0),
                Some(v) => match grid.cell(k + 1, v) {
                    Some((c, f)) => ((c - grid.row(k + 1)) as u32, f),
                    None => (OUT, 0.0),
                },
            };
            s.cost_j.push(energy_j + next.penalty_j());
            s.time_s.push(time_s as f32);
            s.cell.push(cell);
            s.frac.push(frac as f32);
        }
    }
    s
}
