//! The dual-mode powertrain (motor / generator), seen from the wheel: loss maps
//! over wheel speed and torque, and the torque envelopes.
//!
//! Sign convention (written once, here): torque is positive when driving and
//! negative when braking; electric power is positive when drawn from the battery and
//! negative when delivered to it. For both modes P_el = M·ω + P_loss(ω, |M|).
//! The mode follows the sign of the torque reference; the reference is clamped to
//! the envelope at the current speed. Coasting (zero torque) draws nothing: the
//! controller idles with the bridge off (assets/powertrain/README.md).

use std::path::Path;

use serde::Serialize;

use super::error::ModelError;
use super::input::{Table, read_text};
use super::interp::{Axis, Curve, Grid};
use crate::units::{radps_to_rpm, rpm_to_radps};

/// Which way energy flows through the powertrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Positive torque, energy drawn from the battery.
    Motor,
    /// Zero torque.
    Coast,
    /// Negative torque, energy returned to the battery.
    Generator,
}

/// The powertrain's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    pub mode: Mode,
    /// Applied wheel torque after clamping, Nm (signed).
    pub torque_nm: f64,
    /// Mechanical power at the wheel M·ω, W (signed).
    pub mech_power_w: f64,
    /// Power lost in controller, motor and belt, W (≥ 0).
    pub loss_w: f64,
    /// Battery power, W: positive drawn, negative recovered.
    pub electric_power_w: f64,
}

/// A power-loss map over wheel speed (rad/s) and torque magnitude (Nm).
#[derive(Debug, Clone, PartialEq)]
pub struct LossMap {
    grid: Grid,
}

impl LossMap {
    /// Wraps a grid whose x axis is wheel speed in rad/s and y axis |torque| in Nm.
    pub fn from_grid(grid: Grid) -> Self {
        Self { grid }
    }

    /// Loss in W at `speed_radps` and `torque_abs_nm` (bilinear, clamped to the grid).
    #[inline]
    pub fn loss_w(&self, speed_radps: f64, torque_abs_nm: f64) -> f64 {
        self.grid.eval(speed_radps, torque_abs_nm)
    }

    /// The underlying grid (speed in rad/s × |torque| in Nm → W).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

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
                            "efficiency {eff} disagrees with power_loss_w {loss_w} at this speed and torque (implies {implied:.4}); leave it empty where undefined"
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

/// Torque limits against wheel speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// ω (rad/s) → maximum drive torque, Nm (≥ 0).
    pub drive_nm: Curve,
    /// ω (rad/s) → maximum braking torque magnitude, Nm (≥ 0).
    pub brake_nm: Curve,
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

/// Motor map, generator map and envelope together.
#[derive(Debug, Clone, PartialEq)]
pub struct Powertrain {
    pub motor: LossMap,
    pub generator: LossMap,
    pub envelope: Envelope,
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

    /// Maximum drive torque at `speed_radps`, Nm.
    #[inline]
    pub fn max_drive_torque_nm(&self, speed_radps: f64) -> f64 {
        self.envelope.drive_nm.eval(speed_radps)
    }

    /// Maximum braking torque magnitude at `speed_radps`, Nm (≥ 0).
    #[inline]
    pub fn max_brake_torque_nm(&self, speed_radps: f64) -> f64 {
        self.envelope.brake_nm.eval(speed_radps)
    }

    /// Clamps a torque reference to the envelope and evaluates the operating point.
    #[inline]
    pub fn operate(&self, speed_radps: f64, torque_ref_nm: f64) -> OperatingPoint {
        if torque_ref_nm > 0.0 {
            let torque_nm = torque_ref_nm.min(self.max_drive_torque_nm(speed_radps));
            self.point(Mode::Motor, speed_radps, torque_nm)
        } else if torque_ref_nm < 0.0 {
            let torque_nm = torque_ref_nm.max(-self.max_brake_torque_nm(speed_radps));
            self.point(Mode::Generator, speed_radps, torque_nm)
        } else {
            self.point(Mode::Coast, speed_radps, 0.0)
        }
    }

    /// The operating point for an already clamped torque.
    #[inline]
    pub fn point(&self, mode: Mode, speed_radps: f64, torque_nm: f64) -> OperatingPoint {
        let mech_power_w = torque_nm * speed_radps;
        let loss_w = match mode {
            Mode::Coast => 0.0,
            Mode::Motor => self.motor.loss_w(speed_radps, torque_nm),
            Mode::Generator => self.generator.loss_w(speed_radps, -torque_nm),
        };
        OperatingPoint {
            mode,
            torque_nm,
            mech_power_w,
            loss_w,
            electric_power_w: mech_power_w + loss_w,
        }
    }
}
