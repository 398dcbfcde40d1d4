//! Fitting the model to measurements (nalgebra least squares).
//!
//! Coast-down: on a coasting run the resistance balances the deceleration and the
//! grade, F_res = −m·dv/dt − m·g·dh/ds. The acceleration is the slope of a local
//! linear regression of speed over a centred window (`window_s`, default 2 s), which
//! keeps speed noise from being amplified the way plain differences would. Then
//! F = A + B·v + C·v² is fitted by linear least squares, with standard errors from
//! the residual variance and (XᵀX)⁻¹, and R².

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::error::ModelError;
use super::input::Table;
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
    let xtx = x.transpose() * &x;
    let inv = xtx.clone().try_inverse().ok_or_else(|| {
        ModelError::parameter(
            "log",
            "the speeds do not span enough of a range to separate A, B and C",
        )
    })?;
    let beta = &inv * x.transpose() * &y;
    let fitted = &x * &beta;
    let resid = &y - &fitted;
    let rss = resid.norm_squared();
    let mean = y.mean();
    let tss: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    let dof = (rows.len() - 3) as f64;
    let sigma2 = rss / dof;
    let se = |k: usize| (sigma2 * inv[(k, k)]).max(0.0).sqrt();
    Ok(CoastdownFit {
        a_n: beta[0],
        b_n_per_mps: beta[1],
        c_n_per_mps2: beta[2],
        a_stderr_n: se(0),
        b_stderr_n_per_mps: se(1),
        c_stderr_n_per_mps2: se(2),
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

/// One test-bench point: wheel speed, signed torque, and the battery-side power or
/// the efficiency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchPoint {
    pub speed_rpm: f64,
    pub torque_nm: f64,
    pub loss_w: f64,
}

/// Reads `speed_rpm, torque_nm` and `electric_power_w` (positive drawn) or
/// `efficiency` (0, 1]. Positive torque is motor mode, negative generator mode.
pub fn read_bench(source_name: &str, text: &str) -> Result<Vec<BenchPoint>, ModelError> {
    let table = Table::parse(source_name, text)?;
    let expected = "speed_rpm, torque_nm, electric_power_w or efficiency";
    let (cs, ct) = (
        table.column("speed_rpm", expected)?,
        table.column("torque_nm", expected)?,
    );
    let cp = table.optional_column("electric_power_w");
    let ce = table.optional_column("efficiency");
    let mut out = Vec::new();
    for row in table.rows() {
        let rpm = row.number(cs, "speed_rpm")?;
        let m = row.number(ct, "torque_nm")?;
        if rpm < 0.0 {
            return Err(ModelError::invalid(
                source_name,
                row.place("speed_rpm"),
                format!("expected a speed ≥ 0, found {rpm}"),
            ));
        }
        let mech = m * rpm * std::f64::consts::PI / 30.0;
        let loss = match (cp, ce) {
            (Some(c), _) => row.number(c, "electric_power_w")? - mech,
            (None, Some(c)) => {
                let eta = row.number(c, "efficiency")?;
                if !(eta > 0.0 && eta <= 1.0) {
                    return Err(ModelError::invalid(
                        source_name,
                        row.place("efficiency"),
                        format!("expected an efficiency in (0, 1], found {eta}"),
                    ));
                }
                if m >= 0.0 {
                    mech * (1.0 / eta - 1.0)
                } else {
                    -mech * (1.0 - eta)
                }
            }
            (None, None) => {
                return Err(ModelError::invalid(
                    source_name,
                    "header",
                    format!(
                        "missing column 'electric_power_w' or 'efficiency' (expected {expected})"
                    ),
                ));
            }
        };
        out.push(BenchPoint {
            speed_rpm: rpm,
            torque_nm: m,
            loss_w: loss,
        });
    }
    Ok(out)
}

/// A fitted loss map for one mode.
#[derive(Debug, Clone, Serialize)]
pub struct LossFit {
    pub points: usize,
    /// Root-mean-square residual of the fit, W.
    pub rms_error_w: f64,
    pub max_error_w: f64,
    /// Grid cells (between neighbouring nodes) with no measured point in them.
    pub empty_cells: usize,
    pub cells: usize,
    /// (speed_rpm, |torque| Nm, loss W) on the grid.
    #[serde(skip)]
    pub grid: Vec<(f64, f64, f64)>,
}

/// The loss model's basis in (ω, M): 1, M, M², ω, ω², M·ω, M²·ω, M·ω².
fn basis(omega: f64, m: f64) -> [f64; 8] {
    [
        1.0,
        m,
        m * m,
        omega,
        omega * omega,
        m * omega,
        m * m * omega,
        m * omega * omega,
    ]
}

/// Fits the loss of one mode (points with `torque ≥ 0` for the motor, `< 0` for the
/// generator) by least squares on a smooth basis and evaluates it on the grid
/// `speeds_rpm` × `torques_nm` (magnitudes), clamped at ≥ 0 W.
pub fn fit_loss_map(
    points: &[BenchPoint],
    generator: bool,
    speeds_rpm: &[f64],
    torques_nm: &[f64],
) -> Result<LossFit, ModelError> {
    let pts: Vec<&BenchPoint> = points
        .iter()
        .filter(|p| {
            if generator {
                p.torque_nm < 0.0
            } else {
                p.torque_nm >= 0.0
            }
        })
        .collect();
    let mode = if generator { "generator" } else { "motor" };
    if pts.len() < 12 {
        return Err(ModelError::parameter(
            "bench data",
            format!(
                "expected at least 12 {mode}-mode points, found {}",
                pts.len()
            ),
        ));
    }
    let omega = |rpm: f64| rpm * std::f64::consts::PI / 30.0;
    let x = DMatrix::from_fn(pts.len(), 8, |r, c| {
        basis(omega(pts[r].speed_rpm), pts[r].torque_nm.abs())[c]
    });
    let y = DVector::from_iterator(pts.len(), pts.iter().map(|p| p.loss_w));
    let svd = x.clone().svd(true, true);
    let beta = svd
        .solve(&y, 1e-10)
        .map_err(|e| ModelError::parameter("bench data", format!("{mode}-mode fit failed: {e}")))?;
    let resid = &y - &x * &beta;
    let rms = (resid.norm_squared() / pts.len() as f64).sqrt();
    let max = resid.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    let mut grid = Vec::with_capacity(speeds_rpm.len() * torques_nm.len());
    for &s in speeds_rpm {
        for &m in torques_nm {
            let b = basis(omega(s), m);
            let v: f64 = b.iter().zip(beta.iter()).map(|(a, c)| a * c).sum();
            grid.push((s, m, v.max(0.0)));
        }
    }
    let mut empty = 0;
    for w in speeds_rpm.windows(2) {
        for t in torques_nm.windows(2) {
            let any = pts.iter().any(|p| {
                p.speed_rpm >= w[0]
                    && p.speed_rpm <= w[1]
                    && p.torque_nm.abs() >= t[0]
                    && p.torque_nm.abs() <= t[1]
            });
            if !any {
                empty += 1;
            }
        }
    }
    Ok(LossFit {
        points: pts.len(),
        rms_error_w: rms,
        max_error_w: max,
        empty_cells: empty,
        cells: (speeds_rpm.len() - 1) * (torques_nm.len() - 1),
        grid,
    })
}

/// A fitted map as the powertrain CSV format.
pub fn loss_map_csv(fit: &LossFit, generator: bool, source: &str) -> String {
    let mut out = format!(
        "# ecolap powertrain map ({}) fitted by `ecolap fit powertrain` from {source}\n# rms error {:.2} W over {} points; {} of {} cells had no data\nspeed_rpm,torque_nm,power_loss_w,efficiency\n",
        if generator { "generator" } else { "motor" },
        fit.rms_error_w,
        fit.points,
        fit.empty_cells,
        fit.cells
    );
    for &(s, m, loss) in &fit.grid {
        let mech = m * s * std::f64::consts::PI / 30.0;
        let eff = if generator {
            (mech - loss) / mech
        } else {
            mech / (mech + loss)
        };
        let eff = if mech > 0.0 && eff > 0.0 && eff <= 1.0 {
            format!("{eff:.5}")
        } else {
            String::new()
        };
        let torque = if generator && m > 0.0 { -m } else { m };
        out.push_str(&format!("{s:.1},{torque:.2},{loss:.4},{eff}\n"));
    }
    out
}

#[cfg(test)]
mod bench_tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn law(omega: f64, m: f64) -> f64 {
        10.0 + 0.32 * m + 0.092 * m * m + 0.008 * omega * omega
    }

    #[test]
    fn scattered_bench_points_give_the_true_map_back() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut pts = Vec::new();
        for _ in 0..400 {
            let rpm: f64 = rng.random_range(20.0..320.0);
            let m: f64 =
                rng.random_range(1.0..45.0) * if rng.random::<bool>() { 1.0 } else { -1.0 };
            let omega = rpm * std::f64::consts::PI / 30.0;
            let loss = law(omega, m.abs()) + rng.random_range(-1.0..1.0);
            pts.push(BenchPoint {
                speed_rpm: rpm,
                torque_nm: m,
                loss_w: loss,
            });
        }
        let speeds: Vec<f64> = (0..=33).map(|i| i as f64 * 10.0).collect();
        let torques: Vec<f64> = (0..=18).map(|i| i as f64 * 2.5).collect();
        for generator in [false, true] {
            let fit = fit_loss_map(&pts, generator, &speeds, &torques).unwrap();
            assert!(fit.rms_error_w < 1.0, "{fit:?}");
            for &(s, m, loss) in &fit.grid {
                if (20.0..=320.0).contains(&s) && m >= 2.5 {
                    let truth = law(s * std::f64::consts::PI / 30.0, m);
                    assert!(
                        (loss - truth).abs() < 1.5,
                        "{s} rpm {m} Nm: {loss} vs {truth}"
                    );
                }
            }
            // Below 20 rpm and at 0–1 Nm nothing was measured.
            assert!(fit.empty_cells >= 18 + 32, "{}", fit.empty_cells);
        }
    }

    #[test]
    fn bench_files_are_validated() {
        assert!(
            read_bench("b.csv", "speed_rpm,torque_nm\n10,2\n")
                .unwrap_err()
                .to_string()
                .contains("electric_power_w")
        );
        assert!(
            read_bench("b.csv", "speed_rpm,torque_nm,efficiency\n10,2,1.4\n")
                .unwrap_err()
                .to_string()
                .contains("(0, 1]")
        );
        let p = read_bench(
            "b.csv",
            "speed_rpm,torque_nm,electric_power_w\n300,10,350\n",
        )
        .unwrap();
        let mech = 10.0 * 300.0 * std::f64::consts::PI / 30.0;
        assert!((p[0].loss_w - (350.0 - mech)).abs() < 1e-9);
        let few = vec![
            BenchPoint {
                speed_rpm: 100.0,
                torque_nm: 5.0,
                loss_w: 20.0
            };
            5
        ];
        assert!(fit_loss_map(&few, false, &[0.0, 100.0], &[0.0, 5.0]).is_err());
    }
}
