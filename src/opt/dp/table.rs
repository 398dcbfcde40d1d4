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
use super::runs::{Moves, Runs};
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
        // stage's first node); the others share its runs.
        let stages: Vec<Stage> = (0..n)
            .into_par_iter()
            .map(|k| {
                // Stages before the start are never reached.
                if k < ctx.start.stage || ctx.twin[k] != k || cancel.load(Ordering::Relaxed) {
                    return Stage::default();
                }
                stage(ctx, grid, samples, k)
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let total: usize = (ctx.start.stage..n)
            .map(|k| stages[ctx.twin[k]].cost_j.len())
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
            let s = &stages[ctx.twin[k]];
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
        assert!(
            grid.first >= self.start,
            "a pass from before the table's start"
        );
        // The table's cells count from its own first stage; the policy's rows
        // from the grid's.
        let base = (grid.first - self.start) * grid.nodes;
        let stride = grid.total() + 4;
        let nodes = grid.nodes;
        // Every node of every row is written below; only the sentinels need values.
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
        let most_pairs = (0..self.first.len())
            .map(|k| runs.grouped(k).pairs.len())
            .max()
            .unwrap_or(0);
        let mut sc = Scratch::new(nodes, most_pairs, with_time);
        let at = Rows { stride, base };
        for k in (grid.first..self.first.len()).rev() {
            let moves = runs.grouped(k);
            let ttg = with_time.then_some(&time_to_go[..]);
            self.score_stage(k, moves, lambda, at, &values, ttg, &mut sc);
            let ttg = with_time.then_some(&mut time_to_go[..]);
            sc.settle_stage(moves, at, grid.row(k), &mut values, ttg);
        }
        Policy {
            lambda,
            stride,
            values,
            time_to_go,
        }
    }

    /// Stage `k`'s E + λ·T to go of each (action, next state) pair, node by node,
    /// into `sc.q` (and with `time_to_go`, the time to go along it into `sc.qt`):
    /// each transition is read once and scored against every next state its
    /// action leads to.
    #[allow(clippy::too_many_arguments)]
    fn score_stage(
        &self,
        k: usize,
        moves: &Moves,
        lambda: f64,
        at: Rows,
        values: &[Stored],
        time_to_go: Option<&[Stored]>,
        sc: &mut Scratch,
    ) {
        let (na, first, nodes) = (self.actions[k], self.first[k], sc.nodes);
        for (i, targets) in moves.of_action.iter().enumerate() {
            for j in 0..nodes {
                let y = first + j * na + i;
                sc.took_s[j] = f64::from(self.time_s[y]);
                sc.here[j] = self.cost_j[y] + lambda * sc.took_s[j];
                sc.cell[j] = self.cell[y] as usize - at.base;
                sc.frac[j] = f64::from(self.frac[y]);
            }
            for &(p, ns) in targets {
                let next = &values[ns * at.stride..(ns + 1) * at.stride];
                let qp = &mut sc.q[p * nodes..(p + 1) * nodes];
                for (j, qj) in qp.iter_mut().enumerate() {
                    *qj = sc.here[j] + lerp(next, sc.cell[j], sc.frac[j]);
                }
                if let Some(t) = time_to_go {
                    let next = &t[ns * at.stride..(ns + 1) * at.stride];
                    let tp = &mut sc.qt[p * nodes..(p + 1) * nodes];
                    for (j, tj) in tp.iter_mut().enumerate() {
                        *tj = sc.took_s[j] + lerp(next, sc.cell[j], sc.frac[j]);
                    }
                }
            }
        }
    }
}

/// How a pass addresses its rows: the length of one action state's rows, and
/// the table's cells' offset from the grid's first row.
#[derive(Clone, Copy)]
struct Rows {
    stride: usize,
    base: usize,
}

/// A backward pass's per-stage buffers: E + λ·T to go of each (action, next
/// state) pair node by node (and the time to go along it), one action's
/// transitions laid out node by node, and the least for one state and its time.
struct Scratch {
    nodes: usize,
    q: Vec<f64>,
    qt: Vec<f64>,
    least: Vec<f64>,
    least_t: Vec<f64>,
    here: Vec<f64>,
    took_s: Vec<f64>,
    cell: Vec<usize>,
    frac: Vec<f64>,
}

impl Scratch {
    fn new(nodes: usize, most_pairs: usize, with_time: bool) -> Self {
        let v = || vec![0.0; nodes];
        Self {
            nodes,
            q: vec![0.0; most_pairs * nodes],
            qt: vec![0.0; if with_time { most_pairs * nodes } else { 0 }],
            least: v(),
            least_t: v(),
            here: v(),
            took_s: v(),
            cell: vec![0; nodes],
            frac: v(),
        }
    }

    /// Each state's value to go at the stage whose rows start at `row` (and with
    /// `time_to_go`, the time of the pair that achieves it): the least of its
    /// pairs' scores, the first of equal ones kept (the rule's action order).
    fn settle_stage(
        &mut self,
        moves: &Moves,
        at: Rows,
        row: usize,
        values: &mut [Stored],
        mut time_to_go: Option<&mut [Stored]>,
    ) {
        let nodes = self.nodes;
        let span = |p: usize| p * nodes..(p + 1) * nodes;
        for (s, pairs) in moves.of_state.iter().enumerate() {
            let out = s * at.stride + row;
            let Some((&p0, rest)) = pairs.split_first() else {
                // No action is allowed from this state here.
                values[out..out + nodes].fill(BIG as Stored);
                if let Some(t) = time_to_go.as_deref_mut() {
                    t[out..out + nodes].fill(BIG_TIME_S as Stored);
                }
                continue;
            };
            let timed = time_to_go.is_some();
            self.least.copy_from_slice(&self.q[span(p0)]);
            if timed {
                self.least_t.copy_from_slice(&self.qt[span(p0)]);
            }
            for &p in rest {
                let qp = &self.q[span(p)];
                if timed {
                    let tp = &self.qt[span(p)];
                    for j in 0..nodes {
                        if qp[j] < self.least[j] {
                            (self.least[j], self.least_t[j]) = (qp[j], tp[j]);
                        }
                    }
                } else {
                    for (v, &x) in self.least.iter_mut().zip(qp) {
                        if x < *v {
                            *v = x;
                        }
                    }
                }
            }
            for (v, &l) in values[out..out + nodes].iter_mut().zip(&self.least) {
                *v = l.min(BIG) as Stored;
            }
            if let Some(t) = time_to_go.as_deref_mut() {
                for (t, &l) in t[out..out + nodes].iter_mut().zip(&self.least_t) {
                    *t = l as Stored;
                }
            }
        }
    }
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
        let v = grid.speed_mps(j);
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
