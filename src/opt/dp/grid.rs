//! The speed grid of the DP: nodes j·dv, the same at every stage, stored flat stage
//! after stage, so that a value function or a time to go is one `Vec<Stored>`.
//!
//! A tube ([`Grid::tube`]) is a finer grid about a plan: the same number of nodes
//! at every stage, each stage's window (o_k + j)·dv starting where the plan's speed
//! there, less a half-width, lies on the fine lattice. A speed outside a stage's
//! window is off the grid there.
//!
//! Two sentinel cells follow the nodes: [`Grid::done_cell`] (two zeros: the race is
//! over, nothing more to pay) and [`Grid::out_cell`] (two [`BIG`]s: the speed left
//! the grid). A transition always points at the lower node of a cell, so the
//! backward pass interpolates without a branch.

/// Stands for "no finite cost": above any real cost, yet finite, so that
/// interpolating towards it never gives NaN.
pub(super) const BIG: f64 = 1e30;

/// The precision value functions and times to go are stored in between the
/// stages of a backward pass (each computed in f64).
pub(super) type Stored = f32;

/// The nodes of every stage.
#[derive(Debug, Clone)]
pub(super) struct Grid {
    /// Grid step, m/s.
    pub dv_mps: f64,
    /// Nodes per stage: 0, dv, …, ≥ the top speed.
    pub nodes: usize,
    /// Stages `first..stages` are on the grid (a plan from mid-race needs none
    /// before its start).
    pub first: usize,
    pub stages: usize,
    /// A tube's windows: each stage's first node, in steps from 0 (empty: every
    /// window starts at 0).
    pub offset: Vec<usize>,
    /// A tube's stages that share another's window and transitions: the stage
    /// each one's are (itself where none; empty for a uniform grid, whose
    /// stages share as their context's twins do).
    pub twin: Vec<usize>,
}

/// How far a tube's window reaches beyond twice its half-width, m/s: room for
/// the speeds of twin stages (the same segment of every lap) to share one.
pub const TUBE_SLACK_MPS: f64 = 0.3;

impl Grid {
    /// Nodes per stage up to `speed_max_mps` at step `dv_mps`.
    pub fn nodes(dv_mps: f64, speed_max_mps: f64) -> usize {
        (speed_max_mps / dv_mps).ceil() as usize + 1
    }

    /// The nodes of stages `first..stages`.
    pub fn new(dv_mps: f64, speed_max_mps: f64, first: usize, stages: usize) -> Self {
        Self {
            dv_mps,
            nodes: Self::nodes(dv_mps, speed_max_mps),
            first,
            stages,
            offset: Vec::new(),
            twin: Vec::new(),
        }
    }

    /// A tube of step `dv_mps` about `speeds_mps` (the plan's speed at the start
    /// of each stage, `stages` of them): at stage k the speeds from the plan's
    /// less `half_width_mps` to as much above (and [`TUBE_SLACK_MPS`] more where
    /// any stage has a twin), never below 0. Stages that are twins (`twin`: the
    /// laps of a race repeat) share one window, from the least of their speeds,
    /// where their speeds all fit in it and their next stages' windows are the
    /// same: their transitions are then the same ([`Grid::twin`]).
    pub fn tube(
        dv_mps: f64,
        speeds_mps: &[f64],
        half_width_mps: f64,
        first: usize,
        twin: &[usize],
    ) -> Self {
        let stages = speeds_mps.len();
        // (No room needed where no stage has a twin: a single lap.)
        let twins = (first..stages).any(|k| twin[k] != k);
        let slack_mps = if twins { TUBE_SLACK_MPS } else { 0.0 };
        let nodes = ((2.0 * half_width_mps + slack_mps) / dv_mps).ceil() as usize + 2;
        let step = |v: f64| ((v - half_width_mps) / dv_mps).floor().max(0.0) as usize;
        // Each twin class's speeds (from the first stage on).
        let (mut least, mut most) = (speeds_mps.to_vec(), speeds_mps.to_vec());
        for k in first..stages {
            let t = twin[k];
            least[t] = least[t].min(speeds_mps[k]);
            most[t] = most[t].max(speeds_mps[k]);
        }
        let fits = |t: usize| most[t] - least[t] <= slack_mps;
        let offset: Vec<usize> = (0..stages)
            .map(|k| {
                let t = twin[k];
                step(if fits(t) { least[t] } else { speeds_mps[k] })
            })
            .collect();
        let shared = |k: usize| {
            let t = twin[k];
            t != k
                && fits(t)
                && (k + 1 == stages || offset[k + 1] == offset[(t + 1).min(stages - 1)])
        };
        let twin = (0..stages)
            .map(|k| if shared(k) { twin[k] } else { k })
            .collect();
        Self {
            dv_mps,
            nodes,
            first,
            stages,
            offset,
            twin,
        }
    }

    /// Whether every stage has the same window (so stages can share transitions).
    pub fn uniform(&self) -> bool {
        self.offset.is_empty()
    }

    /// Stage `k`'s first node, in steps from 0.
    fn offset(&self, k: usize) -> f64 {
        self.offset.get(k).map_or(0.0, |&o| o as f64)
    }

    /// All nodes of all stages on the grid.
    pub fn total(&self) -> usize {
        (self.stages - self.first) * self.nodes
    }

    /// The flat index of stage `k`'s first node.
    pub fn row(&self, k: usize) -> usize {
        (k - self.first) * self.nodes
    }

    /// The cell worth nothing: the race is over.
    pub fn done_cell(&self) -> usize {
        self.total()
    }

    /// The cell worth [`BIG`]: off the grid.
    pub fn out_cell(&self) -> usize {
        self.total() + 2
    }

    /// Speed of stage `k`'s node `j`, m/s.
    pub fn speed_mps(&self, k: usize, j: usize) -> f64 {
        (self.offset(k) + j as f64) * self.dv_mps
    }

    /// The cell that holds `speed_mps` at stage `k`: the flat index of its lower node
    /// and the fraction towards the upper one; `None` off the grid. A speed on a
    /// node (to 1e-12) needs only that node.
    pub fn cell(&self, k: usize, speed_mps: f64) -> Option<(usize, f64)> {
        if k >= self.stages || k < self.first {
            return None;
        }
        let x = speed_mps / self.dv_mps - self.offset(k);
        if x.is_nan() || x < 0.0 {
            return None;
        }
        // x ≥ 0: truncation is the floor (and no call to libm's).
        let i = x as usize;
        let f = x - i as f64;
        if f <= 1e-12 {
            (i < self.nodes).then_some((self.row(k) + i, 0.0))
        } else {
            (i + 1 < self.nodes).then_some((self.row(k) + i, f))
        }
    }

    /// As [`Grid::cell`], or the [`Grid::out_cell`].
    #[cfg(test)]
    pub fn cell_or_out(&self, k: usize, speed_mps: f64) -> (usize, f64) {
        self.cell(k, speed_mps).unwrap_or((self.out_cell(), 0.0))
    }

    /// `row` interpolated at `speed_mps` on stage `k`; [`BIG`] off the grid.
    pub fn value(&self, row: &[Stored], k: usize, speed_mps: f64) -> f64 {
        match self.cell(k, speed_mps) {
            Some((i, f)) => lerp(row, i, f),
            None => BIG,
        }
    }

    /// `row` interpolated at `speed_mps` on stage `k`, clamped to the grid.
    pub fn clamped(&self, row: &[Stored], k: usize, speed_mps: f64) -> f64 {
        if k >= self.stages {
            return 0.0;
        }
        let x = speed_mps / self.dv_mps - self.offset(k);
        // Truncation saturates below 0 (and NaN) to 0: the clamped floor.
        let j = (x as usize).min(self.nodes - 2);
        lerp(row, self.row(k) + j, (x - j as f64).clamp(0.0, 1.0))
    }
}

/// Linear interpolation between `row[i]` and `row[i + 1]`.
#[inline]
pub(super) fn lerp(row: &[Stored], i: usize, f: f64) -> f64 {
    let (a, b) = (f64::from(row[i]), f64::from(row[i + 1]));
    a + (b - a) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_lookups() {
        let g = Grid::new(0.5, 1.0, 0, 2);
        assert_eq!((g.nodes, g.total()), (3, 6));
        assert_eq!(g.cell(0, 0.25), Some((0, 0.5)));
        assert_eq!(g.cell(1, 1.0), Some((5, 0.0)));
        assert_eq!(g.cell(1, 1.1), None);
        assert_eq!(g.cell(0, -0.1), None);
        assert_eq!(g.cell_or_out(0, 2.0), (8, 0.0));
        let big = BIG as Stored;
        let row: [Stored; 10] = [1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 0.0, 0.0, big, big];
        assert_eq!(g.value(&row, 1, 0.75), 7.0);
        assert_eq!(g.value(&row, 1, 1.5), BIG);
        assert_eq!(g.clamped(&row, 1, 1.5), 8.0);
        assert_eq!(g.clamped(&row, 2, 1.5), 0.0);
        // From stage 1 on, stage 1 is the first row.
        let late = Grid::new(0.5, 1.0, 1, 2);
        assert_eq!((late.total(), late.done_cell()), (3, 3));
        assert_eq!(late.cell(1, 0.75), Some((1, 0.5)));
        assert_eq!(late.cell(0, 0.75), None);
    }

    /// Independent answer, by hand (steps exact in binary): a tube of step
    /// 0.125 and half-width 0.25 about speeds 0, 1 and 2, no twins: 6 nodes per
    /// stage, windows from 0, 0.75 and 1.75.
    #[test]
    fn a_tube_holds_each_stage_s_window() {
        let g = Grid::tube(0.125, &[0.0, 1.0, 2.0], 0.25, 0, &[0, 1, 2]);
        assert_eq!((g.nodes, g.total()), (6, 18));
        assert_eq!(
            (g.offset.clone(), g.twin.clone()),
            (vec![0, 6, 14], vec![0, 1, 2])
        );
        assert!(!g.uniform());
        assert_eq!(g.speed_mps(1, 0), 0.75);
        assert_eq!(g.speed_mps(2, 5), 2.375);
        assert_eq!(g.cell(1, 0.8125), Some((6, 0.5)));
        assert_eq!(g.cell(1, 0.7), None);
        assert_eq!(g.cell(1, 1.5), None);
        assert_eq!(g.cell(2, 1.9375), Some((13, 0.5)));
    }

    /// Independent answer, by hand: two laps of two stages and a last stage
    /// (twins 0, 1, 0, 1, 4; 9 nodes: 0.5 m/s and the slack's 0.3). Stage 2
    /// (0.25 beside its twin's 0) fits the window from 0, but stage 3 (2 beside
    /// 1: beyond the slack) has its own, so stage 2, whose next window differs
    /// from its twin's, runs its own transitions too. With stage 3 at 1.25 both
    /// pairs fit: stage 2 shares stage 0's; stage 3 not, as its next stage, the
    /// last, stands alone.
    #[test]
    fn twin_stages_share_a_tube_s_window_where_their_speeds_fit() {
        let twins = [0, 1, 0, 1, 4];
        let g = Grid::tube(0.125, &[0.0, 1.0, 0.25, 2.0, 0.5], 0.25, 0, &twins);
        assert_eq!((g.nodes, g.offset.clone()), (9, vec![0, 6, 0, 14, 2]));
        assert_eq!(g.twin, [0, 1, 2, 3, 4]);
        let g = Grid::tube(0.125, &[0.0, 1.0, 0.25, 1.25, 0.5], 0.25, 0, &twins);
        assert_eq!(g.offset, [0, 6, 0, 6, 2]);
        assert_eq!(g.twin, [0, 1, 0, 3, 4]);
    }
}
