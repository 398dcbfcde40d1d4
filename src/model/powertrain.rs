//! The dual-mode powertrain (motor / generator), seen from the wheel: loss maps
//! over wheel speed and torque, and the torque envelopes.
//!
//! Sign convention (written once, here): torque is positive when driving and
//! negative when braking; electric power is positive when drawn from the battery and
//! negative when delivered to it. For both modes P_el = M·ω + P_loss(ω, |M|).
//! The mode follows the sign of the torque reference; the reference is clamped to
//! the envelope at the current speed. Coasting (zero torque) draws nothing: the
//! controller idles with the bridge off (assets/powertrain/README.md).

use serde::Serialize;

use super::interp::{Curve, Grid};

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

impl OperatingPoint {
    /// The same point with the drive's efficiency scaled (η → `scale`·η): a motor
    /// point draws its electric power ÷ `scale`, the difference counted as loss.
    /// Other modes are unchanged.
    #[inline]
    pub fn with_drive_efficiency_scale(mut self, scale: f64) -> Self {
        if self.mode == Mode::Motor && scale != 1.0 {
            self.electric_power_w /= scale;
            self.loss_w = self.electric_power_w - self.mech_power_w;
        }
        self
    }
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
}

/// Torque limits against wheel speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// ω (rad/s) → maximum drive torque, Nm (≥ 0).
    pub drive_nm: Curve,
    /// ω (rad/s) → maximum braking torque magnitude, Nm (≥ 0).
    pub brake_nm: Curve,
}

/// Motor map, generator map and envelope together.
#[derive(Debug, Clone, PartialEq)]
pub struct Powertrain {
    pub motor: LossMap,
    pub generator: LossMap,
    pub envelope: Envelope,
}

impl Powertrain {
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
