//! System identification: the model's parameters fitted to measurements (nalgebra
//! least squares): the road-load curve from coast-down runs and the powertrain's
//! loss maps from scattered test-bench points; and logged runs cut into laps, the
//! measurements the model is held against (GPS positions matched onto the track), and
//! the road load and drive efficiency recalibrated from them.

pub mod coastdown;
pub mod compare;
pub mod gps_match;
pub mod lap_fit;
pub mod log_laps;
pub mod loss_map;

pub use coastdown::{CoastSample, CoastdownFit, fit_coastdown, read_coastdown};
pub use loss_map::{BenchPoint, LossFit, fit_loss_map, loss_map_csv, read_bench};

use nalgebra::{DMatrix, DVector};

/// Ordinary least squares of `y` on the columns of `x` through the normal
/// equations: (coefficients, standard errors from the residual variance and
/// (XᵀX)⁻¹, residuals), or `None` when XᵀX is singular.
pub(crate) fn least_squares(
    x: &DMatrix<f64>,
    y: &DVector<f64>,
) -> Option<(DVector<f64>, Vec<f64>, DVector<f64>)> {
    let xtx = x.transpose() * x;
    let inv = xtx.try_inverse()?;
    let beta = &inv * x.transpose() * y;
    let r = y - x * &beta;
    let dof = (x.nrows() as f64 - x.ncols() as f64).max(1.0);
    let sigma2 = r.norm_squared() / dof;
    let se = (0..x.ncols())
        .map(|i| (sigma2 * inv[(i, i)]).max(0.0).sqrt())
        .collect();
    Some((beta, se, r))
}
