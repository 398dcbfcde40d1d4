//! Smoothing a measured path (a GPS track walk or a logged lap) before its length
//! is taken: metre-level jitter, summed point to point, makes a lap several per
//! cent too long. Each coordinate is smoothed by a Whittaker–Henderson smoother
//! (penalised least squares with a second-difference penalty, the discrete
//! smoothing spline): minimise Σ (x − z)² + λ Σ (Δ²z)². The amount λ is chosen from
//! the data by generalised cross-validation (GCV), and the noise left in the
//! residuals is reported in metres.
//!
//! The system (I + λ DᵀD) z = x is pentadiagonal, solved by a banded Cholesky
//! factorisation in O(n). A closed path is smoothed as periodic: it is wrapped
//! around itself by enough points that its ends do not feel the cut. The trace of
//! the smoother (its degrees of freedom) is taken as that of the periodic
//! smoother, Σ 1 / (1 + λ (2 − 2 cos 2πk/n)²): close for a closed path and for an
//! open one of more than a few dozen points. The smoother works per sample (it
//! assumes roughly even spacing), and GCV and the noise figure assume independent
//! errors: GPS errors correlated over seconds are under-smoothed and their noise
//! under-reported.

/// A smoothed path and how much it was smoothed.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothed {
    pub points: Vec<(f64, f64)>,
    /// The smoothing parameter chosen (GCV), in sample units.
    pub lambda: f64,
    /// The noise the residuals estimate, m (per coordinate, one standard deviation).
    pub noise_m: f64,
    /// The smoother's degrees of freedom (≤ the number of points).
    pub dof: f64,
}

/// The length of a polyline, m; `closed`: with the segment from the last point
/// back to the first.
pub fn path_length(xy: &[(f64, f64)], closed: bool) -> f64 {
    let open: f64 = xy
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    let close = match (closed, xy.first(), xy.last()) {
        (true, Some(a), Some(b)) => (a.0 - b.0).hypot(a.1 - b.1),
        _ => 0.0,
    };
    open + close
}

/// log10 λ searched over this range.
const LOG_LAMBDA_RANGE: (f64, f64) = (-2.0, 8.0);

/// Smooths `xy` (in order along the path; `closed`: the last point joins the
/// first, and is not repeated) with λ chosen by GCV. Fewer than 5 points are
/// returned as they are.
pub fn smooth_path(xy: &[(f64, f64)], closed: bool) -> Smoothed {
    let n = xy.len();
    if n < 5 {
        return Smoothed {
            points: xy.to_vec(),
            lambda: 0.0,
            noise_m: 0.0,
            dof: n as f64,
        };
    }
    let xs: Vec<f64> = xy.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = xy.iter().map(|p| p.1).collect();
    let fit = |log_lambda: f64| {
        let lambda = 10f64.powf(log_lambda);
        let zx = whittaker(&xs, lambda, closed);
        let zy = whittaker(&ys, lambda, closed);
        let rss: f64 = xs
            .iter()
            .zip(&zx)
            .chain(ys.iter().zip(&zy))
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        let dof = periodic_trace(n, lambda);
        let gcv = rss / (2 * n) as f64 / (1.0 - dof / n as f64).powi(2).max(1e-12);
        (gcv, zx, zy, rss, dof, lambda)
    };
    // Golden-section search on log λ (GCV is unimodal enough in practice); a
    // coarse scan first guards against a local dip.
    let (mut lo, mut hi) = LOG_LAMBDA_RANGE;
    let coarse: Vec<(f64, f64)> = (0..=20)
        .map(|i| {
            let l = lo + (hi - lo) * i as f64 / 20.0;
            (l, fit(l).0)
        })
        .collect();
    let best = coarse
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map_or(0, |(i, _)| i);
    let step = (hi - lo) / 20.0;
    (lo, hi) = (
        coarse[best].0 - step,
        (coarse[best].0 + step).min(LOG_LAMBDA_RANGE.1),
    );
    lo = lo.max(LOG_LAMBDA_RANGE.0);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fa, mut fb) = (fit(a).0, fit(b).0);
    for _ in 0..30 {
        if fa < fb {
            (hi, b, fb) = (b, a, fa);
            a = hi - g * (hi - lo);
            fa = fit(a).0;
        } else {
            (lo, a, fa) = (a, b, fb);
            b = lo + g * (hi - lo);
            fb = fit(b).0;
        }
    }
    let (_, zx, zy, rss, dof, lambda) = fit(0.5 * (lo + hi));
    Smoothed {
        points: zx.into_iter().zip(zy).collect(),
        lambda,
        noise_m: (rss / (2.0 * (n as f64 - dof).max(1.0))).sqrt(),
        dof,
    }
}

/// Σ_k 1 / (1 + λ (2 − 2 cos 2πk/n)²): the trace of the periodic smoother.
fn periodic_trace(n: usize, lambda: f64) -> f64 {
    (0..n)
        .map(|k| {
            let w = 2.0 - 2.0 * (std::f64::consts::TAU * k as f64 / n as f64).cos();
            1.0 / (1.0 + lambda * w * w)
        })
        .sum()
}

/// The Whittaker smoother of order 2 of `x` with parameter `lambda`.
fn whittaker(x: &[f64], lambda: f64, closed: bool) -> Vec<f64> {
    if !closed {
        return solve_open(x, lambda);
    }
    // Wrap: the smoother's reach is a few times λ^¼ samples.
    let n = x.len();
    let pad = ((8.0 * lambda.powf(0.25)).ceil() as usize + 8).min(4 * n);
    let wrapped: Vec<f64> = (0..n + 2 * pad)
        .map(|i| x[(i + n * (pad / n + 1) - pad) % n])
        .collect();
    let z = solve_open(&wrapped, lambda);
    z[pad..pad + n].to_vec()
}

/// Solves (I + λ DᵀD) z = x for the open second-difference D by a banded
/// Cholesky factorisation (bandwidth 2).
fn solve_open(x: &[f64], lambda: f64) -> Vec<f64> {
    let n = x.len();
    // (The diagonals below hold from 4 points on.)
    if n < 4 || lambda <= 0.0 {
        return x.to_vec();
    }
    // The three diagonals of DᵀD (main, first, second), scaled by λ, plus I.
    let main = |i: usize| {
        let d = if i == 0 || i == n - 1 {
            1.0
        } else if i == 1 || i == n - 2 {
            5.0
        } else {
            6.0
        };
        1.0 + lambda * d
    };
    let first = |i: usize| {
        // Entry (i, i + 1).
        let d = if i == 0 || i == n - 2 { -2.0 } else { -4.0 };
        lambda * d
    };
    let second = lambda; // entry (i, i + 2)
    // Cholesky: A = L Lᵀ, L lower triangular with bandwidth 2.
    let mut l0 = vec![0.0; n]; // L[i][i]
    let mut l1 = vec![0.0; n]; // L[i][i-1]
    let mut l2 = vec![0.0; n]; // L[i][i-2]
    for i in 0..n {
        if i >= 2 {
            l2[i] = second / l0[i - 2];
        }
        if i >= 1 {
            let a = first(i - 1);
            let sub = if i >= 2 { l2[i] * l1[i - 1] } else { 0.0 };
            l1[i] = (a - sub) / l0[i - 1];
        }
        let d = main(i) - l1[i] * l1[i] - l2[i] * l2[i];
        l0[i] = d.max(1e-300).sqrt();
    }
    // Forward: L y = x.
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut s = x[i];
        if i >= 1 {
            s -= l1[i] * y[i - 1];
        }
        if i >= 2 {
            s -= l2[i] * y[i - 2];
        }
        y[i] = s / l0[i];
    }
    // Backward: Lᵀ z = y.
    let mut z = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = y[i];
        if i + 1 < n {
            s -= l1[i + 1] * z[i + 1];
        }
        if i + 2 < n {
            s -= l2[i + 2] * z[i + 2];
        }
        z[i] = s / l0[i];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// The banded solve against the dense definition on a small case.
    #[test]
    fn the_banded_solve_solves_the_system() {
        let x: Vec<f64> = (0..9).map(|i| ((i * 7) % 5) as f64).collect();
        let lambda = 3.0;
        let z = solve_open(&x, lambda);
        // r = z + λ DᵀD z − x must vanish.
        let n = x.len();
        let d2: Vec<f64> = (0..n - 2)
            .map(|i| z[i] - 2.0 * z[i + 1] + z[i + 2])
            .collect();
        for i in 0..n {
            let mut dtd = 0.0;
            for (j, v) in d2.iter().enumerate() {
                let coeff = match i as isize - j as isize {
                    0 | 2 => 1.0,
                    1 => -2.0,
                    _ => 0.0,
                };
                dtd += coeff * v;
            }
            assert!((z[i] + lambda * dtd - x[i]).abs() < 1e-9, "row {i}");
        }
    }

    #[test]
    fn a_noisy_circle_keeps_its_length_and_its_noise_is_estimated() {
        let r = 300.0;
        let n = 400; // about 4.7 m apart
        for sigma in [0.5, 1.0, 2.0] {
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            let noise = Normal::new(0.0, sigma).unwrap();
            let pts: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    (
                        r * a.cos() + noise.sample(&mut rng),
                        r * a.sin() + noise.sample(&mut rng),
                    )
                })
                .collect();
            let length = |p: &[(f64, f64)]| path_length(p, true);
            // The polygon's own length, noise-free: what smoothing should give.
            let truth = n as f64 * 2.0 * r * (std::f64::consts::PI / n as f64).sin();
            let raw = length(&pts);
            let s = smooth_path(&pts, true);
            let err = (length(&s.points) - truth).abs() / truth;
            assert!(
                err < 0.005,
                "σ {sigma}: {:.3} % off (raw {:.2} %)",
                100.0 * err,
                100.0 * (raw - truth) / truth
            );
            assert!(
                (0.6 * sigma..1.5 * sigma).contains(&s.noise_m),
                "σ {sigma}: estimated {}",
                s.noise_m
            );
        }
    }

    /// The Assen lap, sampled every 5 m with 1 and 2 m of noise: within 0.5 %.
    #[test]
    fn the_assen_lap_keeps_its_length_through_gps_noise() {
        let t = crate::model::Track::default_track();
        let base: Vec<(f64, f64)> = t.points[..t.points.len() - 1]
            .iter()
            .step_by(5)
            .map(|p| (p.x_m, p.y_m))
            .collect();
        let length = |p: &[(f64, f64)]| path_length(p, true);
        for sigma in [1.0, 2.0] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let noise = Normal::new(0.0, sigma).unwrap();
            let pts: Vec<(f64, f64)> = base
                .iter()
                .map(|p| (p.0 + noise.sample(&mut rng), p.1 + noise.sample(&mut rng)))
                .collect();
            let s = smooth_path(&pts, true);
            let err = (length(&s.points) - t.length_m()) / t.length_m();
            assert!(err.abs() < 0.005, "σ {sigma}: {:+.3} %", 100.0 * err);
            assert!(
                (length(&pts) - t.length_m()) / t.length_m() > 0.04,
                "raw is too long"
            );
        }
    }
}
