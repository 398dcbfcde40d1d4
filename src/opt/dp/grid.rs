//! The speed grid of the DP: nodes j·dv, the same at every stage, stored flat stage
//! after stage, so that a value function or a time to go is one `Vec<Stored>`.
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
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    /// Grid step, m/s.
    pub dv_mps: f64,
    /// Nodes per stage: 0, dv, …, ≥ the top speed.
    pub nodes: usize,
    /// Stages `first..stages` are on the grid (a plan from mid-race needs none
    /// before its start).
    pub first: usize,
    pub stages: usize,
}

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
        }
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

    /// Speed of node `j`, m/s.
    pub fn speed_mps(&self, j: usize) -> f64 {
        j as f64 * self.dv_mps
    }

    /// The cell that holds `speed_mps` at stage `k`: the flat index of its lower node
    /// and the fraction towards the upper one; `None` off the grid. A speed on a
    /// node (to 1e-12) needs only that node.
    pub fn cell(&self, k: usize, speed_mps: f64) -> Option<(usize, f64)> {
        let x = speed_mps / self.dv_mps;
        if x.is_nan() || x < 0.0 || k >= self.stages || k < self.first {
            return None;
        }
        let i = x.floor() as usize;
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
        let x = speed_mps / self.dv_mps;
        let j = (x.floor().max(0.0) as usize).min(self.nodes - 2);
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
}
