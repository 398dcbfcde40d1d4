//! Powertrains from a datasheet rather than a dynamometer: a brushed or brushless
//! DC machine described by its constants (the `[motor]` table of a vehicle file), or
//! a constant efficiency (`[powertrain]`). Each makes the wheel-side loss maps and
//! torque envelope that the rest of ecolap reads, so every optimiser, plot and the
//! efficiency-map tab work on it unchanged.
//!
//! The DC machine (docs/reference.md has the equations with their sources):
//! at motor speed ω_m = G·ω (G the gear ratio, ω the wheel speed), back-EMF
//! constant Ke = Kt, winding current I, terminal resistance R, no-load current I₀:
//! - motoring a wheel torque M: shaft torque T = M / (G·η_g), I = T/Kt + I₀,
//!   terminal power Kt·ω_m·I + I²·R, battery power that ÷ η_c;
//! - generating (braking) M: shaft torque T = M·η_g / G, I = T/Kt − I₀, terminal
//!   power Kt·ω_m·I − I²·R returned, battery gets that × η_c (or pays ÷ η_c when the
//!   machine's losses exceed the braking power);
//! - envelope: drive current limited by `max_current_a` and by the voltage,
//!   I ≤ (V − Kt·ω_m)/R, torque Kt·(I − I₀) at the shaft; braking by the current
//!   limit alone (the controller boosts the generated voltage).
//!
//! The no-load current stands for the machine's friction and iron losses: they
//! cost Kt·I₀·ω_m whenever the machine drives or brakes (the loss law of a maxon
//! or Faulhaber datasheet). Coasting draws nothing, as with measured maps.

use serde::{Deserialize, Serialize};

use super::error::ModelError;
use super::interp::{Axis, Curve, Grid};
use super::powertrain::{Envelope, LossMap, Powertrain};
use crate::units::kmh_to_mps;

/// A DC machine's datasheet constants (motor side) and its controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Torque constant Kt, Nm/A (= the back-EMF constant Ke in V·s/rad).
    pub torque_constant_nm_per_a: f64,
    /// Terminal (phase-to-phase) resistance R, Ω.
    pub terminal_resistance_ohm: f64,
    /// No-load current I₀, A (friction and iron losses).
    pub no_load_current_a: f64,
    /// Supply voltage V at the motor terminals, V.
    pub supply_voltage_v: f64,
    /// The controller's current limit, A.
    pub max_current_a: f64,
    /// The controller's efficiency on the electric side, 0–1.
    pub controller_efficiency: f64,
}

/// A powertrain known only by a constant efficiency and its limits (wheel side).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantEfficiencySpec {
    /// Battery-to-wheel efficiency when driving, and wheel-to-battery when braking, 0–1.
    pub constant_efficiency: f64,
    /// Largest drive torque at the wheel, Nm.
    pub max_drive_torque_nm: f64,
    /// Largest regenerative braking torque at the wheel, Nm (magnitude).
    pub max_brake_torque_nm: f64,
    /// Speed at which the drive torque has fallen to zero, km/h.
    pub max_speed_kmh: f64,
}

/// Where a vehicle's powertrain comes from when it is not measured maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveSpec {
    Motor(MotorSpec),
    ConstantEfficiency(ConstantEfficiencySpec),
}

/// The drive train between the machine and the wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gearing {
    /// Motor speed ÷ wheel speed.
    pub ratio: f64,
    /// Mechanical efficiency of the gear or belt, 0–1.
    pub efficiency: f64,
    /// Dynamic wheel radius, m.
    pub wheel_radius_m: f64,
}

/// Nodes of each map axis: 0.28 km/h and 0.6 Nm cells for a typical prototype,
/// fine enough that the bilinear map is within 0.1 % of the law (tested).
const MAP_NODES: usize = 121;

impl MotorSpec {
    /// Checks every constant's domain; each problem is (field, message).
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let mut positive = |field: &'static str, v: f64| {
            if !(v.is_finite() && v > 0.0) {
                out.push((field, format!("expected a positive number, found {v}")));
            }
        };
        positive("torque_constant_nm_per_a", self.torque_constant_nm_per_a);
        positive("supply_voltage_v", self.supply_voltage_v);
        positive("max_current_a", self.max_current_a);
        for (field, v) in [
            ("terminal_resistance_ohm", self.terminal_resistance_ohm),
            ("no_load_current_a", self.no_load_current_a),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                out.push((field, format!("expected a number ≥ 0, found {v}")));
            }
        }
        let e = self.controller_efficiency;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            out.push((
                "controller_efficiency",
                format!("expected a fraction in (0, 1], found {e}"),
            ));
        }
        if self.no_load_current_a >= self.max_current_a {
            out.push((
                "no_load_current_a",
                format!(
                    "the no-load current ({} A) must be below the current limit ({} A)",
                    self.no_load_current_a, self.max_current_a
                ),
            ));
        }
        out
    }

    /// Motor speed with no load at the supply voltage, rad/s.
    pub fn no_load_speed_radps(&self) -> f64 {
        self.supply_voltage_v / self.torque_constant_nm_per_a
    }

    /// The motor speed up to which the full current is available, rad/s: where the
    /// voltage limit (V − Kt·ω)/R meets the current limit.
    pub fn corner_speed_radps(&self) -> f64 {
        ((self.supply_voltage_v - self.max_current_a * self.terminal_resistance_ohm)
            / self.torque_constant_nm_per_a)
            .max(0.0)
    }

    /// Largest current the supply drives at motor speed `motor_radps`, A.
    fn drive_current_limit_a(&self, motor_radps: f64) -> f64 {
        let back_emf_v = self.torque_constant_nm_per_a * motor_radps;
        if self.terminal_resistance_ohm > 0.0 {
            ((self.supply_voltage_v - back_emf_v) / self.terminal_resistance_ohm)
                .clamp(0.0, self.max_current_a)
        } else if back_emf_v < self.supply_voltage_v {
            self.max_current_a
        } else {
            0.0
        }
    }

    /// Largest drive torque at the wheel at wheel speed `wheel_radps`, Nm.
    pub fn max_drive_torque_nm(&self, g: &Gearing, wheel_radps: f64) -> f64 {
        let current_a = self.drive_current_limit_a(g.ratio * wheel_radps);
        (self.torque_constant_nm_per_a * (current_a - self.no_load_current_a)).max(0.0)
            * g.ratio
            * g.efficiency
    }

    /// Largest regenerative braking torque at the wheel, Nm (magnitude).
    pub fn max_brake_torque_nm(&self, g: &Gearing) -> f64 {
        self.torque_constant_nm_per_a * (self.max_current_a + self.no_load_current_a) * g.ratio
            / g.efficiency
    }

    /// Battery power when driving the wheel with torque `torque_nm` ≥ 0 at
    /// `wheel_radps`, W (drawn).
    pub fn drive_power_w(&self, g: &Gearing, wheel_radps: f64, torque_nm: f64) -> f64 {
        let motor_radps = g.ratio * wheel_radps;
        let shaft_nm = torque_nm / (g.ratio * g.efficiency);
        let current_a = shaft_nm / self.torque_constant_nm_per_a + self.no_load_current_a;
        let terminal_w = self.torque_constant_nm_per_a * motor_radps * current_a
            + current_a * current_a * self.terminal_resistance_ohm;
        terminal_w / self.controller_efficiency
    }

    /// Battery power when braking the wheel with torque magnitude `torque_nm` ≥ 0 at
    /// `wheel_radps`, W (negative when energy is recovered).
    pub fn brake_power_w(&self, g: &Gearing, wheel_radps: f64, torque_nm: f64) -> f64 {
        let motor_radps = g.ratio * wheel_radps;
        let shaft_nm = torque_nm * g.efficiency / g.ratio;
        let current_a = shaft_nm / self.torque_constant_nm_per_a - self.no_load_current_a;
        let generated_w = self.torque_constant_nm_per_a * motor_radps * current_a
            - current_a * current_a * self.terminal_resistance_ohm;
        if generated_w >= 0.0 {
            -generated_w * self.controller_efficiency
        } else {
            -generated_w / self.controller_efficiency
        }
    }

    /// The wheel-side maps and envelope of this machine behind `g`.
    pub fn powertrain(&self, g: &Gearing) -> Result<Powertrain, ModelError> {
        let top_wheel_radps = 1.1 * self.no_load_speed_radps() / g.ratio;
        let top_torque_nm = self
            .max_drive_torque_nm(g, 0.0)
            .max(self.max_brake_torque_nm(g));
        let corner = self.corner_speed_radps() / g.ratio;
        let no_load = self.no_load_speed_radps() / g.ratio;
        let mut speeds: Vec<f64> = uniform(top_wheel_radps, MAP_NODES);
        speeds.extend([corner, no_load]);
        speeds.sort_by(f64::total_cmp);
        speeds.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let drive: Vec<f64> = speeds
            .iter()
            .map(|&w| self.max_drive_torque_nm(g, w))
            .collect();
        let brake = vec![self.max_brake_torque_nm(g); speeds.len()];
        let envelope = Envelope {
            drive_nm: curve(speeds.clone(), drive)?,
            brake_nm: curve(speeds, brake)?,
        };
        maps(
            top_wheel_radps,
            top_torque_nm,
            envelope,
            |w, m| self.drive_power_w(g, w, m) - m * w,
            |w, m| self.brake_power_w(g, w, m) + m * w,
        )
    }
}

impl ConstantEfficiencySpec {
    /// Checks every field's domain; each problem is (field, message).
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let e = self.constant_efficiency;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            out.push((
                "constant_efficiency",
                format!("expected a fraction in (0, 1], found {e}"),
            ));
        }
        for (field, v) in [
            ("max_drive_torque_nm", self.max_drive_torque_nm),
            ("max_speed_kmh", self.max_speed_kmh),
        ] {
            if !(v.is_finite() && v > 0.0) {
                out.push((field, format!("expected a positive number, found {v}")));
            }
        }
        let b = self.max_brake_torque_nm;
        if !(b.is_finite() && b >= 0.0) {
            out.push((
                "max_brake_torque_nm",
                format!("expected a number ≥ 0, found {b}"),
            ));
        }
        out
    }

    /// The wheel-side maps and envelope: losses M·ω·(1/η − 1) driving and
    /// M·ω·(1 − η) braking; the drive torque falls linearly to zero over the last
    /// 5 % below the top speed.
    pub fn powertrain(&self, wheel_radius_m: f64) -> Result<Powertrain, ModelError> {
        let eta = self.constant_efficiency;
        let top_radps = kmh_to_mps(self.max_speed_kmh) / wheel_radius_m;
        let fade_radps = 0.95 * top_radps;
        let speeds = vec![0.0, fade_radps, top_radps, 1.1 * top_radps];
        let drive = vec![self.max_drive_torque_nm, self.max_drive_torque_nm, 0.0, 0.0];
        let envelope = Envelope {
            drive_nm: curve(speeds.clone(), drive)?,
            brake_nm: curve(speeds, vec![self.max_brake_torque_nm; 4])?,
        };
        maps(
            1.1 * top_radps,
            self.max_drive_torque_nm
                .max(self.max_brake_torque_nm)
                .max(1.0),
            envelope,
            |w, m| m * w * (1.0 / eta - 1.0),
            |w, m| m * w * (1.0 - eta),
        )
    }
}

impl DriveSpec {
    /// The wheel-side powertrain this specification makes.
    pub fn powertrain(&self, g: &Gearing) -> Result<Powertrain, ModelError> {
        match self {
            DriveSpec::Motor(m) => m.powertrain(g),
            DriveSpec::ConstantEfficiency(c) => c.powertrain(g.wheel_radius_m),
        }
    }

    /// A one-line description for summaries.
    pub fn describe(&self) -> String {
        match self {
            DriveSpec::Motor(m) => format!(
                "DC motor from its datasheet (Kt {} Nm/A, R {} Ω, I₀ {} A, {} V, {} A, controller {:.0} %)",
                m.torque_constant_nm_per_a,
                m.terminal_resistance_ohm,
                m.no_load_current_a,
                m.supply_voltage_v,
                m.max_current_a,
                100.0 * m.controller_efficiency
            ),
            DriveSpec::ConstantEfficiency(c) => format!(
                "constant efficiency {:.0} % (an estimate), {} Nm drive, {} Nm regen, {} km/h top",
                100.0 * c.constant_efficiency,
                c.max_drive_torque_nm,
                c.max_brake_torque_nm,
                c.max_speed_kmh
            ),
        }
    }
}

fn uniform(top: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| top * i as f64 / (n - 1) as f64).collect()
}

fn curve(xs: Vec<f64>, ys: Vec<f64>) -> Result<Curve, ModelError> {
    Curve::new(xs, ys).ok_or_else(|| {
        ModelError::parameter(
            "powertrain",
            "the datasheet gives no speed range (check the supply voltage and the gear ratio)",
        )
    })
}

/// Loss maps sampled from two laws over a uniform grid up to the given speed and
/// torque (wheel side).
fn maps(
    top_radps: f64,
    top_torque_nm: f64,
    envelope: Envelope,
    motor_loss_w: impl Fn(f64, f64) -> f64,
    generator_loss_w: impl Fn(f64, f64) -> f64,
) -> Result<Powertrain, ModelError> {
    let bad = || {
        ModelError::parameter(
            "powertrain",
            format!(
                "the datasheet gives no usable map (top speed {top_radps} rad/s, top torque {top_torque_nm} Nm)"
            ),
        )
    };
    let speeds = uniform(top_radps, MAP_NODES);
    let torques = uniform(top_torque_nm, MAP_NODES);
    let grid = |law: &dyn Fn(f64, f64) -> f64| -> Result<Grid, ModelError> {
        let mut values = Vec::with_capacity(MAP_NODES * MAP_NODES);
        for &w in &speeds {
            for &m in &torques {
                values.push(law(w, m));
            }
        }
        let (x, y) = (
            Axis::new(speeds.clone()).ok_or_else(bad)?,
            Axis::new(torques.clone()).ok_or_else(bad)?,
        );
        Grid::new(x, y, values).ok_or_else(bad)
    };
    Ok(Powertrain {
        motor: LossMap::from_grid(grid(&motor_loss_w)?),
        generator: LossMap::from_grid(grid(&generator_loss_w)?),
        envelope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mode;

    fn gear() -> Gearing {
        Gearing {
            ratio: 4.0,
            efficiency: 0.95,
            wheel_radius_m: 0.25,
        }
    }

    fn motor() -> MotorSpec {
        MotorSpec {
            torque_constant_nm_per_a: 0.08,
            terminal_resistance_ohm: 0.2,
            no_load_current_a: 0.5,
            supply_voltage_v: 48.0,
            max_current_a: 40.0,
            controller_efficiency: 0.97,
        }
    }

    /// The map's loss at a grid node is the law's, and between nodes within 0.1 %
    /// of the battery power.
    #[test]
    fn the_maps_follow_the_law() {
        let (m, g) = (motor(), gear());
        let pt = m.powertrain(&g).unwrap();
        for (w, t) in [(10.0, 3.0), (55.3, 7.7), (90.0, 12.1)] {
            let p = pt.point(Mode::Motor, w, t).electric_power_w;
            let exact = m.drive_power_w(&g, w, t);
            assert!(
                (p - exact).abs() <= 1e-3 * exact.abs() + 1e-6,
                "{p} vs {exact}"
            );
            let p = pt.point(Mode::Generator, w, -t).electric_power_w;
            let exact = m.brake_power_w(&g, w, t);
            assert!(
                (p - exact).abs() <= 1e-3 * exact.abs() + 1e-6,
                "{p} vs {exact}"
            );
        }
    }

    /// A lossless machine (R = 0, I₀ = 0, η = 1) turns every joule of traction work
    /// into a joule from the battery, both ways.
    #[test]
    fn a_lossless_machine_has_no_losses() {
        let m = MotorSpec {
            terminal_resistance_ohm: 0.0,
            no_load_current_a: 0.0,
            controller_efficiency: 1.0,
            ..motor()
        };
        let g = Gearing {
            efficiency: 1.0,
            ..gear()
        };
        for (w, t) in [(5.0, 2.0), (40.0, 9.0), (100.0, 1.0)] {
            assert!((m.drive_power_w(&g, w, t) - t * w).abs() < 1e-9);
            assert!((m.brake_power_w(&g, w, t) + t * w).abs() < 1e-9);
        }
        let pt = m.powertrain(&g).unwrap();
        let op = pt.operate(40.0, 9.0);
        assert!(op.loss_w.abs() < 1e-9, "{}", op.loss_w);
    }

    /// Full torque Kt·(I_max − I₀)·G·η_g up to the corner speed (V − I_max·R)/Kt,
    /// then the voltage limit, and nothing at the no-load speed V/Kt.
    #[test]
    fn the_envelope_has_its_corner_where_the_voltage_meets_the_current_limit() {
        let (m, g) = (motor(), gear());
        let full = 0.08 * (40.0 - 0.5) * 4.0 * 0.95;
        let corner_motor = (48.0 - 40.0 * 0.2) / 0.08; // 500 rad/s
        assert!((m.corner_speed_radps() - corner_motor).abs() < 1e-9);
        let corner = corner_motor / 4.0;
        assert!((m.max_drive_torque_nm(&g, 0.0) - full).abs() < 1e-9);
        assert!((m.max_drive_torque_nm(&g, corner) - full).abs() < 1e-9);
        assert!(m.max_drive_torque_nm(&g, corner * 1.05) < full);
        assert_eq!(m.max_drive_torque_nm(&g, 48.0 / 0.08 / 4.0), 0.0);
        let pt = m.powertrain(&g).unwrap();
        assert!((pt.max_drive_torque_nm(corner) - full).abs() < 1e-9);
        assert!(pt.max_drive_torque_nm(corner * 1.1) < full);
        let brake = 0.08 * 40.5 * 4.0 / 0.95;
        assert!((pt.max_brake_torque_nm(corner) - brake).abs() < 1e-9);
    }

    /// Copper loss is I²·R: at a fixed operating point the battery power is linear
    /// in R (R = 0, 0.1, 0.2 Ω give equal steps).
    #[test]
    fn copper_loss_is_linear_in_the_resistance() {
        let g = gear();
        let at = |r: f64| {
            let m = MotorSpec {
                terminal_resistance_ohm: r,
                ..motor()
            };
            (
                m.drive_power_w(&g, 30.0, 8.0),
                m.brake_power_w(&g, 30.0, 8.0),
            )
        };
        let (d0, b0) = at(0.0);
        let (d1, b1) = at(0.1);
        let (d2, b2) = at(0.2);
        assert!(((d2 - d1) - (d1 - d0)).abs() < 1e-9);
        assert!(((b2 - b1) - (b1 - b0)).abs() < 1e-9);
        let current = 8.0 / (4.0 * 0.95) / 0.08 + 0.5;
        assert!(((d1 - d0) - current * current * 0.1 / 0.97).abs() < 1e-9);
    }

    #[test]
    fn a_constant_efficiency_costs_what_it_says() {
        let c = ConstantEfficiencySpec {
            constant_efficiency: 0.8,
            max_drive_torque_nm: 30.0,
            max_brake_torque_nm: 20.0,
            max_speed_kmh: 36.0,
        };
        let pt = c.powertrain(0.25).unwrap();
        let op = pt.operate(20.0, 10.0);
        assert!((op.electric_power_w - 200.0 / 0.8).abs() < 1e-9);
        let op = pt.operate(20.0, -10.0);
        assert!((op.electric_power_w + 200.0 * 0.8).abs() < 1e-9);
        assert_eq!(pt.max_drive_torque_nm(10.0 / 0.25), 0.0);
        assert_eq!(pt.max_brake_torque_nm(10.0), 20.0);
        assert!(c.problems().is_empty());
        let bad = ConstantEfficiencySpec {
            constant_efficiency: 1.2,
            ..c
        };
        assert_eq!(bad.problems()[0].0, "constant_efficiency");
    }
}
