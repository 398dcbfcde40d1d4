//! The vehicle: mass, wheel, gearing, resistance, the hand-over to the hydraulic
//! brake and, optionally, a powertrain from a datasheet. Each field carries its unit
//! in its name. Its file form (every field optional, problems reported together),
//! and its serde through that form, live in the vehicle file module.

use super::error::{ModelError, require_non_negative, require_positive};
use super::motor::{DriveSpec, Gearing};
use super::powertrain::Powertrain;
use super::resistance::Resistance;
use crate::units::kmh_to_mps;

/// A vehicle as described by `assets/vehicles/*.toml` (resolved: derived road-load
/// terms worked out for its mass).
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Display name.
    pub name: String,
    /// Overall mass with driver, kg.
    pub mass_kg: f64,
    /// Dynamic wheel radius, m.
    pub wheel_radius_m: f64,
    /// Motor-to-wheel gear ratio (motor speed ÷ wheel speed); used by `[motor]`,
    /// informative with measured maps (they are at the wheel).
    pub gear_ratio: f64,
    /// Mechanical efficiency of the gear or belt, 0–1; used by `[motor]`.
    pub gear_efficiency: f64,
    /// Battery nominal voltage, V, informative.
    pub nominal_voltage_v: Option<f64>,
    /// Speed below which the hydraulic brake takes over from the regenerative one, km/h.
    pub brake_handover_speed_kmh: f64,
    /// Constant deceleration of the hydraulic (friction) brake, m/s².
    pub hydraulic_decel_mps2: f64,
    /// Scale of the drive's efficiency against the motor map (η → scale·η, so the
    /// battery gives the map's electric power ÷ scale when driving); 1.0 is the
    /// map as it is. Fitted to a logged lap by `ecolap fit lap`.
    pub drive_efficiency_scale: f64,
    /// Driving resistance.
    pub resistance: Resistance,
    /// A powertrain from a datasheet (`[motor]`) or an estimate (`[powertrain]`);
    /// `None`: the scenario's maps (measured, or the embedded surrogate).
    pub drive: Option<DriveSpec>,
}

/// The largest drive-efficiency scale accepted: the embedded motor map's best
/// efficiency is 0.92, and 1/0.92 = 1.087 would take it to 1.
pub const MAX_DRIVE_EFFICIENCY_SCALE: f64 = 1.08;

impl Vehicle {
    /// Checks every field's domain.
    pub fn validate(&self, source_name: &str) -> Result<(), ModelError> {
        require_positive(source_name, "mass_kg", self.mass_kg)?;
        require_positive(source_name, "wheel_radius_m", self.wheel_radius_m)?;
        require_positive(source_name, "gear_ratio", self.gear_ratio)?;
        let e = self.gear_efficiency;
        if !(e.is_finite() && e > 0.0 && e <= 1.0) {
            return Err(ModelError::invalid(
                source_name,
                "gear_efficiency",
                format!("expected a fraction in (0, 1], found {e}"),
            ));
        }
        if let Some(v) = self.nominal_voltage_v {
            require_non_negative(source_name, "nominal_voltage_v", v)?;
        }
        require_positive(
            source_name,
            "brake_handover_speed_kmh",
            self.brake_handover_speed_kmh,
        )?;
        require_positive(
            source_name,
            "hydraulic_decel_mps2",
            self.hydraulic_decel_mps2,
        )?;
        let k = self.drive_efficiency_scale;
        if !(k.is_finite() && k > 0.0 && k <= MAX_DRIVE_EFFICIENCY_SCALE) {
            return Err(ModelError::invalid(
                source_name,
                "drive_efficiency_scale",
                format!("expected a number in (0, {MAX_DRIVE_EFFICIENCY_SCALE}], found {k}"),
            ));
        }
        self.resistance.validate(source_name)
    }

    /// The same vehicle with another mass (validated); a rolling resistance given
    /// as a coefficient follows it (A = Crr·m·g).
    pub fn with_mass(mut self, mass_kg: f64) -> Result<Self, ModelError> {
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(ModelError::parameter(
                "mass",
                format!("expected a positive mass in kg, found {mass_kg}"),
            ));
        }
        self.mass_kg = mass_kg;
        self.resistance = self
            .resistance
            .resolved(mass_kg, self.resistance.air_density_kg_per_m3);
        Ok(self)
    }

    /// The same vehicle with its aerodynamic term for air of this density (when it
    /// is given as a drag area) and its rolling term for its mass.
    pub fn in_air(mut self, air_density_kg_per_m3: f64) -> Self {
        self.resistance = self
            .resistance
            .resolved(self.mass_kg, air_density_kg_per_m3);
        self
    }

    /// The gear between the machine and the wheel.
    pub fn gearing(&self) -> Gearing {
        Gearing {
            ratio: self.gear_ratio,
            efficiency: self.gear_efficiency,
            wheel_radius_m: self.wheel_radius_m,
        }
    }

    /// The powertrain of the vehicle's own drive specification, if it has one.
    pub fn drive_powertrain(&self) -> Option<Result<Powertrain, ModelError>> {
        self.drive.as_ref().map(|d| d.powertrain(&self.gearing()))
    }

    /// Speed below which the hydraulic brake takes over, m/s.
    pub fn brake_handover_speed_mps(&self) -> f64 {
        kmh_to_mps(self.brake_handover_speed_kmh)
    }

    /// Wheel angular speed for a road speed, rad/s.
    #[inline]
    pub fn wheel_speed_radps(&self, speed_mps: f64) -> f64 {
        speed_mps / self.wheel_radius_m
    }
}
