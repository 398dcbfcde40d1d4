//! The road-load curve fitted to coast-down runs (nalgebra least squares).
//!
//! On a coasting run the resistance balances the deceleration and the
//! grade, F_res = −m·dv/dt − m·g·dh/ds. The acceleration is the slope of a local
//! linear regression of speed over a centred window (`window_s`, default 2 s), which
//! keeps speed noise from being amplified the way plain differences would. Then
//! F = A + B·v + C·v² is fitted by linear least squares, with standard errors from
//! the residual variance and (XᵀX)⁻¹, and R².

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::io::input::Table;
use crate::model::ModelError;
use crate::units::{GRAVITY_MPS2, kmh_to_mps};

/// One sample of a coast-down log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoastSample {
    pub t_s: f64,
    pub speed_mps: f64,
    /// Distance, m (needed with elevation).
    pub s_m: Option<f64>,
    pub elevation_m: Option<f64>,
}

/// Reads a log with `time_s` and `speed_mps` (or `speed_kmh`), optionally
/// `distance_m` and `elevation_m`.
pub fn read_coastdown(source_name: &str, text: &str) -> Result<Vec<CoastSample>, ModelError> {
    let table = Table::parse(source_name, text)?;
    let expected = "time_s, speed_mps or speed_kmh[, distance_m, elevation_m]";
    let c_t = table.column("time_s", expected)?;
    let (c_v, kmh) = match (
        table.optional_column("speed_mps"),
        table.optional_column("speed_kmh"),
    ) {
        (Some(c), _) => (c, false),
        (None, Some(c)) => (c, true),
        _ => {
            return Err(ModelError::invalid(
                source_name,
                "header",
                format!("missing column 'speed_mps' or 'speed_kmh' (expected {expected})"),
            ));
        }
    };
    let c_s = table.optional_column("distance_m");
    let c_h = table.optional_column("elevation_m");
    if c_h.is_some() && c_s.is_none() {
        return Err(ModelError::invalid(
            source_name,
            "header",
            "column 'elevation_m' needs 'distance_m' for the grade",
        ));
    }
    let mut out: Vec<CoastSample> = Vec::new();
    for row in table.rows() {
        let t = row.number(c_t, "time_s")?;
        let v = row.number(c_v, if kmh { "speed_kmh" } else { "speed_mps" })?;
        let v = if kmh { kmh_to_mps(v) } else { v };
        if v < 0.0 {
            return Err(ModelError::invalid(
                source_name,
                row.place("speed"),
                format!("expected a speed ≥ 0, found {v}"),
            ));
        }
        if let Some(prev) = out.last()
            && t <= prev.t_s
        {
            return Err(ModelError::invalid(
                source_name,
                row.place("time_s"),
                format!("time must increase, found {t} after {}", prev.t_s),
            ));
        }
        let s_m = c_s.map(|c| row.number(c, "distance_m")).transpose()?;
        let elevation_m = c_h.map(|c| row.number(c, "elevation_m")).transpose()?;
        out.push(CoastSample {
            t_s: t,
            speed_mps: v,
            s_m,
            elevation_m,
        });
    }
    Ok(out)
}

/// The fitted coefficients with their standard errors.
#[derive(Debug, Clone, Serialize)]
pub struct CoastdownFit {
    pub a_n: f64,
    pub b_n_per_mps: f64,
    pub c_n_per_mps2: f64,
    pub a_stderr_n: f64,
    pub b_stderr_n_per_mps: f64,
    pub c_stderr_n_per_mps2: f64,
    pub r_squared: f64,
    pub points: usize,
    pub mass_kg: f64,
    pub window_s: f64,
    /// (t, v, measured force, fitted force, residual) per used sample.
    #[serde(skip)]
    pub residuals: Vec<[f64; 5]>,
}

/// Fits A + B·v + C·v² to a coast-down log.
pub fn fit_coastdown(
    samples: &[CoastSample],
    mass_kg: f64,
    window_s: f64,
) -> Result<CoastdownFit, ModelError> {
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(ModelError::parameter(
            "mass",
            format!("expected a positive mass in kg, found {mass_kg}"),
        ));
    }
    if !(window_s.is_finite() && window_s > 0.0) {
        return Err(ModelError::parameter(
            "window",
            format!("expected a positive window in s, found {window_s}"),
        ));
    }
    let half = 0.5 * window_s;
    let n = samples.len();
    let mut rows: Vec<(f64, f64, f64)> = Vec::new(); // (t, v, force)
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let t = samples[i].t_s;
        while samples[lo].t_s < t - half {
            lo += 1;
        }
        while hi + 1 < n && samples[hi + 1].t_s <= t + half {
            hi += 1;
        }
        // Only full windows: the ends would bias the slope.
        if samples[i].t_s - samples[0].t_s < half
            || samples[n - 1].t_s - samples[i].t_s < half
            || hi - lo < 4
        {
            continue;
        }
        let w = &samples[lo..=hi];
        let slope = |f: &dyn Fn(&CoastSample) -> f64, x: &dyn Fn(&CoastSample) -> f64| {
            let k = w.len() as f64;
            let (mx, my) = (
                w.iter().map(x).sum::<f64>() / k,
                w.iter().map(f).sum::<f64>() / k,
            );
            let sxy: f64 = w.iter().map(|p| (x(p) - mx) * (f(p) - my)).sum();
            let sxx: f64 = w.iter().map(|p| (x(p) - mx).powi(2)).sum();
            if sxx > 0.0 { sxy / sxx } else { 0.0 }
        };
        let accel = slope(&|p| p.speed_mps, &|p| p.t_s);
        let grade = match (samples[i].s_m, samples[i].elevation_m) {
            (Some(_), Some(_)) => {
                slope(&|p| p.elevation_m.unwrap_or(0.0), &|p| p.s_m.unwrap_or(0.0))
            }
            _ => 0.0,
        };
        let v = w.iter().map(|p| p.speed_mps).sum::<f64>() / w.len() as f64;
        rows.push((t, v, -mass_kg * accel - mass_kg * GRAVITY_MPS2 * grade));
    }
    if rows.len() < 10 {
        return Err(ModelError::parameter(
            "log",
            format!(
                "expected at least 10 samples with a full {window_s} s window around them, found {}",
                rows.len()
            ),
        ));
    }
    let x = DMatrix::from_fn(rows.len(), 3, |r, c| rows[r].1.powi(c as i32));
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.2));
    let (beta, se, resid) = super::least_squares(&x, &y).ok_or_else(|| {
        ModelError::parameter(
            "log",
            "the speeds do not span enough of a range to separate A, B and C",
        )
    })?;
    let fitted = &y - &resid;
    let rss = resid.norm_squared();
    let mean = y.mean();
    let tss: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    Ok(CoastdownFit {
        a_n: beta[0],
        b_n_per_mps: beta[1],
        c_n_per_mps2: beta[2],
        a_stderr_n: se[0],
        b_stderr_n_per_mps: se[1],
        c_stderr_n_per_mps2: se[2],
        r_squared: if tss > 0.0 { 1.0 - rss / tss } else { 0.0 },
        points: rows.len(),
        mass_kg,
        window_s,
        residuals: rows
            .iter()
            .enumerate()
            .map(|(k, r)| [r.0, r.1, r.2, fitted[k], resid[k]])
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A coast-down from 30 km/h with known coefficients, sampled at 10 Hz.
    fn synthetic(a: f64, b: f64, c: f64, mass: f64, noise_mps: f64, seed: u64) -> Vec<CoastSample> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let normal = Normal::new(0.0, noise_mps).unwrap();
        let (mut t, mut v, mut s) = (0.0, 30.0 / 3.6, 0.0);
        let dt = 0.001;
        let mut out = Vec::new();
        let mut next = 0.0;
        while v > 1.0 {
            if t >= next - 1e-9 {
                out.push(CoastSample {
                    t_s: t,
                    speed_mps: v + normal.sample(&mut rng),
                    s_m: Some(s),
                    elevation_m: Some(0.0),
                });
                next += 0.1;
            }
            let f = a + b * v + c * v * v;
            v -= f / mass * dt;
            s += v * dt;
            t += dt;
        }
        out
    }

    #[test]
    fn recovers_known_coefficients_without_noise() {
        let fit = fit_coastdown(&synthetic(6.0, 0.8, 0.02, 164.5, 0.0, 1), 164.5, 2.0).unwrap();
        assert!((fit.a_n - 6.0).abs() < 0.05, "{fit:?}");
        assert!((fit.b_n_per_mps - 0.8).abs() < 0.03);
        assert!((fit.c_n_per_mps2 - 0.02).abs() < 0.003);
        assert!(fit.r_squared > 0.999);
    }

    #[test]
    fn noisy_log_gives_estimates_within_their_standard_errors() {
        let fit = fit_coastdown(&synthetic(6.0, 0.8, 0.02, 164.5, 0.02, 7), 164.5, 2.0).unwrap();
        // Within 4 standard errors (the window overlaps, so the errors are optimistic).
        assert!(
            (fit.a_n - 6.0).abs() < 4.0 * fit.a_stderr_n + 0.3,
            "{fit:?}"
        );
        assert!(
            (fit.b_n_per_mps - 0.8).abs() < 4.0 * fit.b_stderr_n_per_mps + 0.1,
            "{fit:?}"
        );
        // The total force at 20 km/h is what a strategist needs: within 5 %.
        let f = |a: f64, b: f64, c: f64| a + b * 5.56 + c * 5.56 * 5.56;
        let truth = f(6.0, 0.8, 0.02);
        assert!(
            (f(fit.a_n, fit.b_n_per_mps, fit.c_n_per_mps2) - truth).abs() < 0.05 * truth,
            "{fit:?}"
        );
    }

    #[test]
    fn bad_logs_are_refused() {
        assert!(
            read_coastdown("log.csv", "time_s,speed_mps\n0,8\n0,7\n")
                .unwrap_err()
                .to_string()
                .contains("time must increase")
        );
        assert!(
            read_coastdown("log.csv", "time_s,v\n0,8\n")
                .unwrap_err()
                .to_string()
                .contains("speed_mps")
        );
        assert!(
            read_coastdown("log.csv", "time_s,speed_kmh\n0,NaN\n")
                .unwrap_err()
                .to_string()
                .contains("line 2")
        );
        let few: Vec<CoastSample> = (0..5)
            .map(|i| CoastSample {
                t_s: i as f64,
                speed_mps: 8.0 - i as f64 * 0.1,
                s_m: None,
                elevation_m: None,
            })
            .collect();
        assert!(fit_coastdown(&few, 164.5, 2.0).is_err());
        assert!(fit_coastdown(&few, -1.0, 2.0).is_err());
    }
}
