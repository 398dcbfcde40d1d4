//! Interpolation on sorted axes: piecewise-linear curves and bilinear grids.
//! Queries outside an axis are clamped to its end nodes (constant extrapolation),
//! so a lookup never produces a value the data does not support.

/// A strictly increasing axis of nodes with an O(1) lookup when it is uniform.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    nodes: Vec<f64>,
    /// 1 / spacing when the nodes are uniformly spaced (within 1e-9 relative).
    inv_step: Option<f64>,
}

impl Axis {
    /// Builds an axis; `None` unless there are ≥ 2 finite, strictly increasing nodes.
    pub fn new(nodes: Vec<f64>) -> Option<Self> {
        if nodes.len() < 2 || nodes.iter().any(|x| !x.is_finite()) {
            return None;
        }
        if nodes.windows(2).any(|w| w[1] <= w[0]) {
            return None;
        }
        let span = nodes[nodes.len() - 1] - nodes[0];
        let step = span / (nodes.len() - 1) as f64;
        let uniform = nodes
            .iter()
            .enumerate()
            .all(|(i, x)| (x - (nodes[0] + step * i as f64)).abs() <= 1e-9 * span.max(1.0));
        Some(Self {
            inv_step: uniform.then_some(1.0 / step),
            nodes,
        })
    }

    /// The nodes.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// First node.
    pub fn min(&self) -> f64 {
        self.nodes[0]
    }

    /// Last node.
    pub fn max(&self) -> f64 {
        self.nodes[self.nodes.len() - 1]
    }

    /// Cell index `i` and fraction `f` in [0, 1] with x ≈ nodes[i]·(1−f) + nodes[i+1]·f,
    /// clamped to the axis.
    ///
    /// The clamps and the uniform axis's O(1) lookup are inlined into the caller
    /// (the lap integrator makes several per step); a non-uniform axis's binary
    /// search is not.
    #[inline(always)]
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.nodes.len();
        let x0 = self.nodes[0];
        if x <= x0 || x.is_nan() {
            return (0, 0.0);
        }
        if x >= self.nodes[n - 1] {
            return (n - 2, 1.0);
        }
        if let Some(inv) = self.inv_step {
            let t = (x - x0) * inv;
            let i = (t as usize).min(n - 2);
            return (i, (t - i as f64).clamp(0.0, 1.0));
        }
        self.search(x)
    }

    /// [`Axis::locate`] inside a non-uniform axis (x strictly between its ends).
    #[inline(never)]
    fn search(&self, x: f64) -> (usize, f64) {
        let n = self.nodes.len();
        let i = self
            .nodes
            .partition_point(|&node| node <= x)
            .saturating_sub(1)
            .min(n - 2);
        let (a, b) = (self.nodes[i], self.nodes[i + 1]);
        (i, ((x - a) / (b - a)).clamp(0.0, 1.0))
    }
}

/// A piecewise-linear function y(x).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    axis: Axis,
    values: Vec<f64>,
}

impl Curve {
    /// `None` unless `xs` is a valid [`Axis`] and `ys` has the same length and is finite.
    pub fn new(xs: Vec<f64>, ys: Vec<f64>) -> Option<Self> {
        if xs.len() != ys.len() || ys.iter().any(|y| !y.is_finite()) {
            return None;
        }
        Some(Self {
            axis: Axis::new(xs)?,
            values: ys,
        })
    }

    /// The x nodes.
    pub fn xs(&self) -> &[f64] {
        self.axis.nodes()
    }

    /// The y values at the nodes.
    pub fn ys(&self) -> &[f64] {
        &self.values
    }

    /// Linear interpolation, clamped at the ends.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, f) = self.axis.locate(x);
        self.values[i] + (self.values[i + 1] - self.values[i]) * f
    }
}

/// A bilinear function z(x, y) on a rectangular grid, values stored row-major in x.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    x: Axis,
    y: Axis,
    /// values[ix * ny + iy]
    values: Vec<f64>,
}

impl Grid {
    /// `None` unless both axes are valid and there are nx·ny finite values.
    pub fn new(x: Axis, y: Axis, values: Vec<f64>) -> Option<Self> {
        if values.len() != x.nodes().len() * y.nodes().len()
            || values.iter().any(|v| !v.is_finite())
        {
            return None;
        }
        Some(Self { x, y, values })
    }

    /// The x axis.
    pub fn x_axis(&self) -> &Axis {
        &self.x
    }

    /// The y axis.
    pub fn y_axis(&self) -> &Axis {
        &self.y
    }

    /// The value stored at node (ix, iy).
    pub fn node(&self, ix: usize, iy: usize) -> f64 {
        self.values[ix * self.y.nodes().len() + iy]
    }

    /// Bilinear interpolation, clamped to the grid.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.eval_located(self.x.locate(x), y)
    }

    /// As [`Grid::eval`] with x already located on the x axis (`x_axis().locate(x)`),
    /// for loops that query many y at a few fixed x: the same result.
    #[inline]
    pub fn eval_located(&self, (ix, fx): (usize, f64), y: f64) -> f64 {
        let (iy, fy) = self.y.locate(y);
        let ny = self.y.nodes().len();
        let v00 = self.values[ix * ny + iy];
        let v01 = self.values[ix * ny + iy + 1];
        let v10 = self.values[(ix + 1) * ny + iy];
        let v11 = self.values[(ix + 1) * ny + iy + 1];
        let a = v00 + (v01 - v00) * fy;
        let b = v10 + (v11 - v10) * fy;
        a + (b - a) * fx
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        let x = Axis::new(vec![0.0, 1.0, 3.0]).unwrap();
        let y = Axis::new(vec![0.0, 2.0]).unwrap();
        Grid::new(x, y, vec![1.0, 2.0, 3.0, 5.0, 4.0, 9.0]).unwrap()
    }

    #[test]
    fn axis_rejects_bad_nodes() {
        assert!(Axis::new(vec![0.0]).is_none());
        assert!(Axis::new(vec![0.0, 0.0]).is_none());
        assert!(Axis::new(vec![0.0, f64::NAN]).is_none());
        assert!(Axis::new(vec![1.0, 0.5]).is_none());
    }

    #[test]
    fn uniform_and_irregular_axes_locate_alike() {
        let uniform = Axis::new((0..11).map(|i| i as f64 * 0.5).collect()).unwrap();
        let mut nodes: Vec<f64> = (0..11).map(|i| i as f64 * 0.5).collect();
        nodes[10] += 1e-3; // breaks uniformity, forcing the binary search
        let irregular = Axis::new(nodes).unwrap();
        for k in 0..100 {
            let x = k as f64 * 0.049;
            let (i, f) = uniform.locate(x);
            let (j, g) = irregular.locate(x);
            assert_eq!(i, j, "x = {x}");
            assert!((f - g).abs() < 1e-2, "x = {x}");
        }
    }

    #[test]
    fn curve_exact_at_nodes_and_monotone_between() {
        let c = Curve::new(vec![0.0, 1.0, 2.0, 4.0], vec![0.0, -3.0, -3.5, -10.0]).unwrap();
        for (x, y) in c.xs().iter().zip(c.ys()) {
            assert_eq!(c.eval(*x), *y);
        }
        let mut prev = c.eval(0.0);
        for k in 1..=400 {
            let v = c.eval(k as f64 * 0.01);
            assert!(
                v <= prev + 1e-12,
                "monotone decreasing data must interpolate monotone"
            );
            prev = v;
        }
        assert_eq!(c.eval(-5.0), 0.0);
        assert_eq!(c.eval(50.0), -10.0);
    }

    #[test]
    fn grid_exact_at_nodes_and_bounded_between() {
        let g = grid();
        for ix in 0..3 {
            for iy in 0..2 {
                let x = g.x_axis().nodes()[ix];
                let y = g.y_axis().nodes()[iy];
                assert_eq!(g.eval(x, y), g.node(ix, iy));
            }
        }
        // Between nodes the value stays within the cell's corner values and is
        // monotone along each axis where the data is.
        let mut prev = g.eval(0.0, 1.0);
        for k in 1..=300 {
            let v = g.eval(k as f64 * 0.01, 1.0);
            assert!(v >= prev - 1e-12);
            prev = v;
        }
        assert!((g.eval(0.5, 1.0) - (1.5 + 4.0) / 2.0).abs() < 1e-12);
    }
}
