//! Loss maps fitted to scattered test-bench points: the loss of each mode is fitted
//! by linear least squares (nalgebra) on a smooth basis in wheel speed and torque,
//! then evaluated on a grid and written as a map file; the fit's error and the grid
//! cells no measured point falls in are reported.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::io::input::Table;
use crate::model::ModelError;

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
        "# ecolap powertrain map ({}) fitted by `ecolap fit powertrain` from \
            {source}\n# rms error {:.2} W over {} points; {} of {} cells had no \
            data\nspeed_rpm,torque_nm,power_loss_w,efficiency\n",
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
