//! The DP's transitions and its backward pass.
//!
//! A transition is one segment simulated with the lap integrator from one grid speed
//! with one allowed action; it does not depend on λ, so each level's table is built
//! once (stages in parallel, collected in order, so the table is the same with any
//! thread count). A stage's transitions are a struct of arrays, action by action,
//! each already resolved to the cell it lands in, counted from the next stage's
//! first node; the laps of a race share one such block per segment (a 7-lap race's
//! table is a seventh of its stages'), and the pass adds the next stage's row. A
//! backward pass is then a tight loop of loads and multiply-adds, built
//! for AVX2 where the CPU has it (the same sums, so the same bits).

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Ctx;
use super::grid::{BIG, Grid, Stored};
use super::runs::{Moves, Runs};
use super::samples::{Interpolated, Samples};
use super::transition::{Next, judge};

/// A stage's cell that means "the race is over" or "off the grid", before the
/// pass resolves it to the grid's sentinel ([`Grid::done_cell`],
/// [`Grid::out_cell`]). A node's cell plus the next stage's row is below 2³¹, so
/// `OUT` plus any row is above the last cell and the pass's clamp resolves it.
const DONE: u32 = u32::MAX;
const OUT: u32 = 1 << 31;

/// Nodes a backward pass takes at a time (their working rows, a few pairs of
/// 8-byte values each, fit in a first-level cache).
const BLOCK: usize = 128;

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

/// Every transition of one grid: one block per stage that is its own twin (the
/// laps of a race repeat, so their stages share one block), each a struct of
/// arrays, action by action (in the order of the rule's actions), each action's
/// transitions node by node, so that a backward pass streams through them.
pub(super) struct Table {
    /// Per stage, its block in `blocks` (`None` before the table's start).
    block: Vec<Option<usize>>,
    blocks: Vec<Stage>,
    /// Segment runs integrated (the rest were interpolated).
    runs: usize,
    /// The first stage built (the plan's start); the backward pass stops there.
    start: usize,
}

/// One stage's transitions, action by action, node by node.
#[derive(Default)]
struct Stage {
    /// Energy plus any penalty, J.
    cost_j: Vec<f64>,
    /// Time, s, and the fraction below, single precision: a third less to stream
    /// through per backward pass, errors far below the grid's.
    time_s: Vec<f32>,
    /// Lower node of the cell the run lands in, counted from the next stage's
    /// first node (the same for every twin), or [`DONE`] or [`OUT`]; and the
    /// fraction along it.
    cell: Vec<u32>,
    frac: Vec<f32>,
    runs: usize,
}

impl Table {
    /// Every transition from every node of `grid`, interpolated from `samples`
    /// where they are smooth, integrated elsewhere; `None` when cancelled.
    pub fn build(ctx: &Ctx, grid: &Grid, samples: &Samples, cancel: &AtomicBool) -> Option<Self> {
        let n = ctx.n;
        // Each stage that is its own twin is run; the others share its block.
        // A tube's stages share where their windows do.
        let twin = |k: usize| {
            if grid.uniform() {
                ctx.twin[k]
            } else {
                grid.twin[k]
            }
        };
        let own: Vec<usize> = (ctx.start.stage..n).filter(|&k| twin(k) == k).collect();
        let blocks: Vec<Stage> = own
            .par_iter()
            .map(|&k| {
                if cancel.load(Ordering::Relaxed) {
                    return Stage::default();
                }
                stage(ctx, grid, samples, k)
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        let mut block = vec![None; n];
        for (b, &k) in own.iter().enumerate() {
            block[k] = Some(b);
        }
        for k in ctx.start.stage..n {
            block[k] = block[twin(k)];
        }
        Some(Table {
            block,
            runs: blocks.iter().map(|s| s.runs).sum(),
            blocks,
            start: ctx.start.stage,
        })
    }

    /// Number of transitions: of every stage from the start, those shared
    /// counted per stage.
    pub fn len(&self) -> usize {
        let stage = |&b: &usize| self.blocks[b].cost_j.len();
        self.block.iter().flatten().map(stage).sum()
    }

    /// Segment runs integrated to build it.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// The most (action, next state) pairs of any stage.
    fn most_pairs(&self, runs: &Runs) -> usize {
        (0..self.block.len())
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
        let (values, time_to_go) = policy_buffers(grid, runs, with_time, pool);
        let mut pass = Pass {
            table: self,
            grid,
            runs,
            lambda,
            stride: policy_stride(grid),
            values,
            time_to_go,
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above (std caches the
            // check). The code is the same, only its vectors are wider; no sum
            // is reordered, so the policy is the same to the bit.
            unsafe { pass.run_avx2() };
            return pass.policy();
        }
        pass.run::<false>();
        pass.policy()
    }
}

/// One backward pass in the making: the table, the grid and action states it is
/// over, its multiplier, and the policy's buffers it fills.
struct Pass<'a> {
    table: &'a Table,
    grid: &'a Grid,
    runs: &'a Runs,
    lambda: f64,
    /// Length of a policy row: the grid's nodes and four sentinel cells.
    stride: usize,
    values: Vec<Stored>,
    /// Empty unless the pass is with time.
    time_to_go: Vec<Stored>,
}

impl Pass<'_> {
    fn policy(self) -> Policy {
        Policy {
            lambda: self.lambda,
            stride: self.stride,
            values: self.values,
            time_to_go: self.time_to_go,
        }
    }

    /// [`Pass::run`] compiled for AVX2 (the lerps and conversions four or eight
    /// wide instead of two), chosen at run time where the CPU has it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&mut self) {
        self.run::<true>();
    }

    /// Fills the policy, stage by stage from the last; with `WIDE` (only from
    /// [`Pass::run_avx2`]), with AVX2 lerps.
    #[inline(always)]
    fn run<const WIDE: bool>(&mut self) {
        let (t, grid) = (self.table, self.grid);
        debug_assert_eq!(
            grid.out_cell(),
            self.stride - 2,
            "the last cell is the out sentinel"
        );
        let with_time = !self.time_to_go.is_empty();
        let mut rows = Rows::new(t.most_pairs(self.runs), with_time);
        for k in (grid.first..t.block.len()).rev() {
            let Some(b) = t.block[k] else {
                continue;
            };
            let at = At {
                k,
                stage: &t.blocks[b],
                moves: self.runs.grouped(k),
                // The cells count from the next stage's first node.
                next_row: if k + 1 < t.block.len() {
                    grid.row(k + 1) as u32
                } else {
                    0
                },
            };
            // The stage's nodes a block at a time, so that a block's rows stay
            // in the first-level cache from its transitions to its values.
            for j0 in (0..grid.nodes).step_by(BLOCK) {
                let nodes = j0..(j0 + BLOCK).min(grid.nodes);
                self.score::<WIDE>(&at, nodes.clone(), &mut rows);
                self.choose(&at, nodes, &mut rows);
            }
        }
    }

    /// E + λ·T to go (and the time to go) of each (action, next state) pair of
    /// stage `at` from each of its `nodes`, into `rows`: each transition is read
    /// once and scored against every next state its action leads to.
    #[inline(always)]
    fn score<const WIDE: bool>(&self, at: &At, nodes: Range<usize>, rows: &mut Rows) {
        let (stride, w) = (self.stride, nodes.len());
        let (done, last_cell) = (self.grid.done_cell() as u32, (stride - 2) as u32);
        let with_time = !self.time_to_go.is_empty();
        for (i, targets) in at.moves.of_action.iter().enumerate() {
            let y = i * self.grid.nodes + nodes.start..i * self.grid.nodes + nodes.end;
            let s = at.stage;
            let (cost_j, time_s) = (&s.cost_j[y.clone()], &s.time_s[y.clone()]);
            let (cells, fracs) = (&s.cell[y.clone()], &s.frac[y]);
            for j in 0..w {
                rows.took_s[j] = f64::from(time_s[j]);
                rows.here[j] = cost_j[j] + self.lambda * rows.took_s[j];
                // Each cell has its next node in a row: ≤ the last cell.
                rows.cell[j] = resolved(cells[j], at.next_row, done, last_cell);
                rows.frac[j] = f64::from(fracs[j]);
            }
            let (cell, frac) = (&rows.cell[..w], &rows.frac[..w]);
            for &(p, ns) in targets {
                let next = &self.values[ns * stride..(ns + 1) * stride];
                let qp = &mut rows.q[p * BLOCK..p * BLOCK + w];
                // SAFETY: every cell is at most the last cell, stride − 2, and
                // the row is `stride` long.
                unsafe { add_lerp::<WIDE>(qp, &rows.here[..w], next, cell, frac) };
                if with_time {
                    let next = &self.time_to_go[ns * stride..(ns + 1) * stride];
                    let tp = &mut rows.qt[p * BLOCK..p * BLOCK + w];
                    // SAFETY: as above.
                    unsafe { add_lerp::<WIDE>(tp, &rows.took_s[..w], next, cell, frac) };
                }
            }
        }
    }

    /// At stage `at`'s `nodes`, in every action state, the least of the pairs the
    /// state may take (the first of equal values: the rule's action order), from
    /// `rows`, into the policy (and its time to go).
    #[inline(always)]
    fn choose(&mut self, at: &At, nodes: Range<usize>, rows: &mut Rows) {
        let with_time = !self.time_to_go.is_empty();
        let w = nodes.len();
        let row = |p: usize| p * BLOCK..p * BLOCK + w;
        for (st, pairs) in at.moves.of_state.iter().enumerate() {
            let out = st * self.stride + self.grid.row(at.k) + nodes.start;
            let values = &mut self.values[out..out + w];
            let Some((&p0, rest)) = pairs.split_first() else {
                // No action is allowed from this state here.
                values.fill(BIG as Stored);
                if with_time {
                    self.time_to_go[out..out + w].fill(BIG_TIME_S as Stored);
                }
                continue;
            };
            let q = &rows.q;
            match (rest, with_time) {
                // One action (a run the driver must go on with), or two:
                // straight from the pairs' rows.
                ([], false) => {
                    for (v, &x) in values.iter_mut().zip(&q[row(p0)]) {
                        *v = x.min(BIG) as Stored;
                    }
                }
                (&[p1], false) => {
                    let (q0, q1) = (&q[row(p0)], &q[row(p1)]);
                    for ((v, &x0), &x1) in values.iter_mut().zip(q0).zip(q1) {
                        *v = (if x1 < x0 { x1 } else { x0 }).min(BIG) as Stored;
                    }
                }
                _ => {
                    let (least, least_t) = (&mut rows.least[..w], &mut rows.least_t[..w]);
                    least.copy_from_slice(&q[row(p0)]);
                    if with_time {
                        least_t.copy_from_slice(&rows.qt[row(p0)]);
                    }
                    for &p in rest {
                        let qp = &q[row(p)];
                        if with_time {
                            let tp = &rows.qt[row(p)];
                            for j in 0..w {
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
                    for (v, &l) in values.iter_mut().zip(&*least) {
                        *v = l.min(BIG) as Stored;
                    }
                    if with_time {
                        let times = &mut self.time_to_go[out..out + w];
                        for (t, &l) in times.iter_mut().zip(&*least_t) {
                            *t = l as Stored;
                        }
                    }
                }
            }
        }
    }
}

/// A stage of a backward pass: its number, its block of transitions, its moves
/// between action states, and where its next stage's row starts.
struct At<'a> {
    k: usize,
    stage: &'a Stage,
    moves: &'a Moves,
    next_row: u32,
}

/// A pass's working rows for one block of a stage's nodes: E + λ·T to go (and
/// the time to go) of each (action, next state) pair, [`BLOCK`] values each; one
/// action's transitions (their E + λ·T, time, resolved cell and fraction); the
/// least over a state's pairs.
struct Rows {
    q: Vec<f64>,
    qt: Vec<f64>,
    here: [f64; BLOCK],
    took_s: [f64; BLOCK],
    cell: [u32; BLOCK],
    frac: [f64; BLOCK],
    least: [f64; BLOCK],
    least_t: [f64; BLOCK],
}

impl Rows {
    fn new(pairs: usize, with_time: bool) -> Self {
        Self {
            q: vec![0.0; pairs * BLOCK],
            qt: vec![0.0; if with_time { pairs * BLOCK } else { 0 }],
            here: [0.0; BLOCK],
            took_s: [0.0; BLOCK],
            cell: [0; BLOCK],
            frac: [0.0; BLOCK],
            least: [0.0; BLOCK],
            least_t: [0.0; BLOCK],
        }
    }
}

/// A stage's cell `c` as a cell of the policy's rows: a node of the next stage
/// (whose first node is `next_row`), the done sentinel `done`, or, off the grid,
/// `last_cell` (the out sentinel, where every cell is also clamped to).
#[inline(always)]
fn resolved(c: u32, next_row: u32, done: u32, last_cell: u32) -> u32 {
    // DONE wraps, and is replaced; OUT lands above the last cell.
    let landed = c.wrapping_add(next_row).min(last_cell);
    if c == DONE { done } else { landed }
}

/// `out[j] = add[j] + lerp(row, cell[j], frac[j])` for every node `j`. With
/// `WIDE` (only inside [`Pass::run_avx2`]), four nodes at a time in AVX2; the
/// same sums either way, so the same bits.
///
/// # Safety
/// Every cell has its next node in `row`: `cell[j] + 1 < row.len()`
/// ([`Pass::score`] clamps every cell so); with `WIDE`, the CPU has AVX2.
#[inline(always)]
unsafe fn add_lerp<const WIDE: bool>(
    out: &mut [f64],
    add: &[f64],
    row: &[Stored],
    cell: &[u32],
    frac: &[f64],
) {
    let n = out.len().min(add.len()).min(cell.len()).min(frac.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: WIDE only where the CPU has AVX2, and the cells' bound, are
        // the caller's.
        done = unsafe { add_lerp_avx2(&mut out[..n], &add[..n], row, &cell[..n], &frac[..n]) };
    }
    for j in done..n {
        let i = cell[j] as usize;
        debug_assert!(i + 1 < row.len());
        // SAFETY: i + 1 < row.len(), as the caller guarantees.
        let (a, b) = unsafe { (*row.get_unchecked(i), *row.get_unchecked(i + 1)) };
        let (a, b) = (f64::from(a), f64::from(b));
        out[j] = add[j] + (a + (b - a) * frac[j]);
    }
}

/// [`add_lerp`]'s nodes four at a time, up to the last whole four; returns how
/// many it did. Each cell's two values come in one 64-bit load, four loads to a
/// vector (on this machine's AMD cores a gather cost more than the four loads).
///
/// # Safety
/// The CPU has AVX2; the slices have one length; every `cell[j] + 1 < row.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_lerp_avx2(
    out: &mut [f64],
    add: &[f64],
    row: &[Stored],
    cell: &[u32],
    frac: &[f64],
) -> usize {
    use std::arch::x86_64::*;
    let whole = out.len() / 4 * 4;
    let base = row.as_ptr();
    // Lanes 0, 2, 4, 6 (each cell's value) low, 1, 3, 5, 7 (its next) high.
    let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    for j in (0..whole).step_by(4) {
        // SAFETY: j + 4 ≤ the slices' length; each loaded cell and its next
        // node lie in `row` (the caller's bound).
        unsafe {
            let pair = |k: usize| {
                let at = base.add(*cell.get_unchecked(j + k) as usize);
                at.cast::<i64>().read_unaligned()
            };
            let pairs = _mm256_setr_epi64x(pair(0), pair(1), pair(2), pair(3));
            let sorted = _mm256_permutevar8x32_ps(_mm256_castsi256_ps(pairs), split);
            let a = _mm256_cvtps_pd(_mm256_castps256_ps128(sorted));
            let b = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(sorted));
            let f = _mm256_loadu_pd(frac.as_ptr().add(j));
            let lerp = _mm256_add_pd(a, _mm256_mul_pd(_mm256_sub_pd(b, a), f));
            let sum = _mm256_add_pd(_mm256_loadu_pd(add.as_ptr().add(j)), lerp);
            _mm256_storeu_pd(out.as_mut_ptr().add(j), sum);
        }
    }
    whole
}

/// The length of a policy's row on `grid`: its nodes and four sentinel cells
/// (the done pair, then the out pair).
fn policy_stride(grid: &Grid) -> usize {
    grid.total() + 4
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
    let stride = policy_stride(grid);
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
        cost_j: vec![0.0; cap],
        time_s: vec![0.0; cap],
        cell: vec![0; cap],
        frac: vec![0.0; cap],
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
            // Action by action, node by node.
            let y = ai * grid.nodes + j;
            s.cost_j[y] = energy_j + next.penalty_j();
            s.time_s[y] = time_s as f32;
            s.cell[y] = cell;
            s.frac[y] = frac as f32;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::opt::dp::grid::lerp;

    /// Independent answer: a node's cell is the next stage's row plus the node;
    /// the race's end is the done sentinel; off the grid is the out sentinel, the
    /// row's last cell.
    #[test]
    fn a_stage_cell_resolves_to_the_next_row_or_a_sentinel() {
        let (next_row, done, last_cell) = (900, 9_000, 9_002);
        assert_eq!(resolved(0, next_row, done, last_cell), 900);
        assert_eq!(resolved(17, next_row, done, last_cell), 917);
        assert_eq!(resolved(DONE, next_row, done, last_cell), done);
        assert_eq!(resolved(OUT, next_row, done, last_cell), last_cell);
        // The last stage's cells count from row 0.
        assert_eq!(resolved(5, 0, done, last_cell), 5);
    }

    /// The AVX2 lerp gives the scalar loop's bits, on every length (the tail
    /// past the last four included) and on cells at the row's end.
    #[test]
    fn the_wide_lerp_matches_the_scalar_one_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let row: Vec<Stored> = (0..1_000).map(|_| rng.random_range(-1e4..1e6)).collect();
        for n in [0, 1, 3, 4, 5, 8, 901] {
            let mut cell: Vec<u32> = (0..n).map(|_| rng.random_range(0..999)).collect();
            if n > 0 {
                cell[n - 1] = 998;
            }
            let frac: Vec<f64> = (0..n).map(|_| f64::from(rng.random::<f32>())).collect();
            let add: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1e3)).collect();
            let mut narrow = vec![0.0; n];
            // SAFETY: every cell is below 999, the row is 1 000 long.
            unsafe { add_lerp::<false>(&mut narrow, &add, &row, &cell, &frac) };
            for j in 0..n {
                let expected = add[j] + lerp(&row, cell[j] as usize, frac[j]);
                assert_eq!(narrow[j].to_bits(), expected.to_bits(), "node {j} of {n}");
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let mut wide = vec![0.0; n];
                // SAFETY: as above, and the CPU has AVX2 (checked).
                unsafe { add_lerp::<true>(&mut wide, &add, &row, &cell, &frac) };
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&wide), bits(&narrow), "{n} nodes");
            }
        }
    }
}
