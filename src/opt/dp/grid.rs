//! The speed grid of the DP: nodes j·dv, the same at every stage, stored flat stage
//! after stage, so that a value function or a time to go is one `Vec<f64>`.
//!
//! Two sentinel cells follow the nodes: [`Grid::done_cell`] (two zeros: the race is
//! over, nothing more to pay) and [`Grid::out_cell`] (two [`BIG`]s: the speed left
//! the grid). A transition always points at the lower node of a cell, so the
//! backward pass interpolates without a branch.

/// Stands for "no finite cost": above any real cost, yet finite, so that
/// interpolating towards it never gives NaN.
pub(super) const BIG: f64 = 1e30;

/// The nodes of every stage.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    /// Grid step, m/s.
    pub dv_mps: f64,
    /// Nodes per stage: 0, dv, …, ≥ the top speed.
    pub nodes: usize,
    pub stages: usize,
}

impl Grid {
    /// Nodes per stage up to `speed_max_mps` at step `dv_mps`.
    pub fn nodes(dv_mps: f64, speed_max_mps: f64) -> usize {
        (speed_max_mps / dv_mps).ceil() as usize + 1
    }

    pub fn new(dv_mps: f64, speed_max_mps: f64, stages: usize) -> Self {
        Self {
            dv_mps,
            nodes: Self::nodes(dv_mps, speed_max_mps),
            stages,
        }
    }

    /// All nodes of all stages.
    pub fn total(&self) -> usize {
        self.stages * self.nodes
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
        if x.is_nan() || x < 0.0 || k >= self.stages {
            return None;
        }
        let i = x.floor() as usize;
        let f = x - i as f64;
        if f <= 1e-12 {
            (i < self.nodes).then_some((k * self.nodes + i, 0.0))
        } else {
            (i + 1 < self.nodes).then_some((k * self.nodes + i, f))
        }
    }

    /// As [`Grid::cell`], or the [`Grid::out_cell`].
    pub fn cell_or_out(&self, k: usize, speed_mps: f64) -> (usize, f64) {
        self.cell(k, speed_mps).unwrap_or((self.out_cell(), 0.0))
    }

    /// `row` interpolated at `speed_mps` on stage `k`; [`BIG`] off the grid.
    pub fn value(&self, row: &[f64], k: usize, speed_mps: f64) -> f64 {
        match self.cell(k, speed_mps) {
            Some((i, f)) => lerp(row, i, f),
            None => BIG,
        }
    }

    /// `row` interpolated at `speed_mps` on stage `k`, clamped to the grid.
    pub fn clamped(&self, row: &[f64], k: usize, speed_mps: f64) -> f64 {
        if k >= self.stages {
            return 0.0;
        }
        let x = speed_mps / self.dv_mps;
        let j = (x.floor().max(0.0) as usize).min(self.nodes - 2);
        lerp(row, k * self.nodes + j, (x - j as f64).clamp(0.0, 1.0))
    }
}

/// Linear interpolation between `row[i]` and `row[i + 1]`.
#[inline]
pub(super) fn lerp(row: &[f64], i: usize, f: f64) -> f64 {
    row[i] + (row[i + 1] - row[i]) * f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_lookups() {
        let g = Grid::new(0.5, 1.0, 2);
        assert_eq!((g.nodes, g.total()), (3, 6));
        assert_eq!(g.cell(0, 0.25), Some((0, 0.5)));
        assert_eq!(g.cell(1, 1.0), Some((5, 0.0)));
        assert_eq!(g.cell(1, 1.1), None);
        assert_eq!(g.cell(0, -0.1), None);
        assert_eq!(g.cell_or_out(0, 2.0), (8, 0.0));
        let row = [1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 0.0, 0.0, BIG, BIG];
        assert_eq!(g.value(&row, 1, 0.75), 7.0);
        assert_eq!(g.value(&row, 1, 1.5), BIG);
        assert_eq!(g.clamped(&row, 1, 1.5), 8.0);
        assert_eq!(g.clamped(&row, 2, 1.5), 0.0);
    }
}
