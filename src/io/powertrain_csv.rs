//! Powertrain map files: loss maps (`speed_rpm, torque_nm, power_loss_w[, efficiency]`)
//! and the torque envelope (`speed_rpm, max_drive_torque_nm, max_brake_torque_nm`),
//! and a folder holding the three.

use std::path::Path;

use super::input::{Table, read_text};
use crate::model::ModelError;
use crate::model::interp::{Axis, Curve, Grid};
use crate::model::powertrain::{Envelope, LossMap, Mode, Powertrain};
use crate::units::{radps_to_rpm, rpm_to_radps};

impl LossMap {
    /// Reads a map CSV (speed_rpm, torque_nm, power_loss_w[, efficiency]).
    /// `mode` says which sign the torques must have and how efficiency is defined.
    pub fn from_csv(name: &str, text: &str, mode: Mode) -> Result<Self, ModelError> {
        let table = Table::parse(name, text)?;
        let expected = "speed_rpm, torque_nm, power_loss_w[, efficiency]";
        let (c_speed, c_torque, c_loss) = (
            table.column("speed_rpm", expected)?,
            table.column("torque_nm", expected)?,
            table.column("power_loss_w", expected)?,
        );
        let c_eff = table.optional_column("efficiency");
        let mut rows: Vec<(f64, f64, f64)> = Vec::new();
        for row in table.rows() {
            let get = |col: usize, what: &str| row.number(col, what);
            let speed_rpm = get(c_speed, "speed_rpm")?;
            let torque_nm = get(c_torque, "torque_nm")?;
            let loss_w = get(c_loss, "power_loss_w")?;
            let place = |col: &str| row.place(col);
            if speed_rpm < 0.0 {
                return Err(ModelError::invalid(
                    name,
                    place("speed_rpm"),
                    format!("expected a speed ≥ 0, found {speed_rpm}"),
                ));
            }
            match mode {
                Mode::Generator if torque_nm > 0.0 => {
                    return Err(ModelError::invalid(
                        name,
                        place("torque_nm"),
                        format!("generator-mode torque must be ≤ 0 (braking), found {torque_nm}"),
                    ));
                }
                Mode::Motor if torque_nm < 0.0 => {
                    return Err(ModelError::invalid(
                        name,
                        place("torque_nm"),
                        format!("motor-mode torque must be ≥ 0 (driving), found {torque_nm}"),
                    ));
                }
                _ => {}
            }
            if loss_w < 0.0 {
                return Err(ModelError::invalid(
                    name,
                    place("power_loss_w"),
                    format!("expected a loss ≥ 0 W, found {loss_w}"),
                ));
            }
            if let Some(c) = c_eff.filter(|&c| !row.raw(c).is_empty()) {
                let eff = get(c, "efficiency")?;
                if !(eff > 0.0 && eff <= 1.0) {
                    return Err(ModelError::invalid(
                        name,
                        place("efficiency"),
                        format!("expected an efficiency in (0, 1], found {eff}"),
                    ));
                }
                let mech_w = rpm_to_radps(speed_rpm) * torque_nm.abs();
                let implied = match mode {
                    Mode::Generator => (mech_w - loss_w) / mech_w,
                    _ => mech_w / (mech_w + loss_w),
                };
                if !implied.is_finite() || (implied - eff).abs() > 0.02 {
                    return Err(ModelError::invalid(
                        name,
                        place("efficiency"),
                        format!(
                            "efficiency {eff} disagrees with power_loss_w {loss_w} at this speed \
                                and torque (implies {implied:.4}); leave it empty where undefined"
                        ),
                    ));
                }
            }
            rows.push((speed_rpm, torque_nm.abs(), loss_w));
        }
        grid_from_rows(name, &rows).map(Self::from_grid)
    }
}

/// Assembles scattered (speed_rpm, |torque|, value) rows into a complete grid.
fn grid_from_rows(name: &str, rows: &[(f64, f64, f64)]) -> Result<Grid, ModelError> {
    let mut speeds: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let mut torques: Vec<f64> = rows.iter().map(|r| r.1).collect();
    for v in [&mut speeds, &mut torques] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    if speeds.len() < 2 || torques.len() < 2 {
        return Err(ModelError::invalid(
            name,
            "grid",
            format!(
                "expected at least 2 speeds and 2 torques, found {} and {}",
                speeds.len(),
                torques.len()
            ),
        ));
    }
    let (ns, nt) = (speeds.len(), torques.len());
    if rows.len() != ns * nt {
        return Err(ModelError::invalid(
            name,
            "grid",
            format!(
                "expected a complete grid of {ns} speeds × {nt} torques = {} rows, found {} rows",
                ns * nt,
                rows.len()
            ),
        ));
    }
    let mut values = vec![f64::NAN; ns * nt];
    for (speed, torque, value) in rows {
        let i = speeds.partition_point(|s| s < speed);
        let j = torques.partition_point(|t| t < torque);
        let slot = &mut values[i * nt + j];
        if !slot.is_nan() {
            return Err(ModelError::invalid(
                name,
                "grid",
                format!("speed {speed} rpm and torque {torque} Nm appear twice"),
            ));
        }
        *slot = *value;
    }
    let speed_axis =
        Axis::new(speeds.iter().map(|&s| rpm_to_radps(s)).collect()).ok_or_else(|| {
            ModelError::invalid(name, "speed_rpm", "speeds must be distinct and finite")
        })?;
    let torque_axis = Axis::new(torques).ok_or_else(|| {
        ModelError::invalid(name, "torque_nm", "torques must be distinct and finite")
    })?;
    Grid::new(speed_axis, torque_axis, values)
        .ok_or_else(|| ModelError::invalid(name, "grid", "incomplete grid"))
}

impl Envelope {
    /// Reads speed_rpm, max_drive_torque_nm, max_brake_torque_nm (≤ 0).
    pub fn from_csv(name: &str, text: &str) -> Result<Self, ModelError> {
        let table = Table::parse(name, text)?;
        let wanted = ["speed_rpm", "max_drive_torque_nm", "max_brake_torque_nm"];
        let mut cols = [0usize; 3];
        for (k, w) in wanted.iter().enumerate() {
            cols[k] = table.column(w, &wanted.join(", "))?;
        }
        let (mut speeds, mut drive, mut brake) = (Vec::new(), Vec::new(), Vec::new());
        for row in table.rows() {
            let mut v = [0.0; 3];
            for k in 0..3 {
                v[k] = row.number(cols[k], wanted[k])?;
            }
            if let Some(&last) = speeds.last()
                && v[0] <= radps_to_rpm(last)
            {
                return Err(ModelError::invalid(
                    name,
                    row.place("speed_rpm"),
                    format!(
                        "speeds must increase, found {} after {:.3}",
                        v[0],
                        radps_to_rpm(last)
                    ),
                ));
            }
            if v[1] < 0.0 {
                return Err(ModelError::invalid(
                    name,
                    row.place("max_drive_torque_nm"),
                    format!("expected ≥ 0, found {}", v[1]),
                ));
            }
            if v[2] > 0.0 {
                return Err(ModelError::invalid(
                    name,
                    row.place("max_brake_torque_nm"),
                    format!("braking torque must be ≤ 0, found {}", v[2]),
                ));
            }
            speeds.push(rpm_to_radps(v[0]));
            drive.push(v[1]);
            brake.push(-v[2]);
        }
        let too_few = || {
            ModelError::invalid(
                name,
                "rows",
                "expected at least 2 rows with increasing speed",
            )
        };
        Ok(Self {
            drive_nm: Curve::new(speeds.clone(), drive).ok_or_else(too_few)?,
            brake_nm: Curve::new(speeds, brake).ok_or_else(too_few)?,
        })
    }
}

impl Powertrain {
    /// Reads `motor_map.csv`, `generator_map.csv` and `envelope.csv` from a folder.
    pub fn from_dir(dir: &Path) -> Result<Self, ModelError> {
        let read = |file: &str| {
            let path = dir.join(file);
            read_text(&path).map(|t| (path.display().to_string(), t))
        };
        let (mn, mt) = read("motor_map.csv")?;
        let (gn, gt) = read("generator_map.csv")?;
        let (en, et) = read("envelope.csv")?;
        Ok(Self {
            motor: LossMap::from_csv(&mn, &mt, Mode::Motor)?,
            generator: LossMap::from_csv(&gn, &gt, Mode::Generator)?,
            envelope: Envelope::from_csv(&en, &et)?,
        })
    }
}
