//! The vehicle file (TOML): mass, wheel, the paper's Table 1, resistance and the
//! hand-over to the hydraulic brake. Each field carries its unit in its name.

use serde::{Deserialize, Serialize};

use super::error::{ModelError, require_finite, require_non_negative, require_positive};
use super::resistance::Resistance;
use crate::units::kmh_to_mps;

/// A vehicle as described by `assets/vehicles/*.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Display name.
    pub name: String,
    /// Overall mass with driver, kg.
    pub mass_kg: f64,
    /// Dynamic wheel radius, m.
    pub wheel_radius_m: f64,
    /// Motor-to-wheel gear ratio (belt), informative: the maps are at the wheel.
    pub gear_ratio: f64,
    /// Aerodynamic drag coefficient, informative: the resistance uses c_n_per_mps2.
    pub drag_coefficient: f64,
    /// Frontal area, m², informative.
    pub frontal_area_m2: f64,
    /// Battery nominal voltage, V, informative.
    pub nominal_voltage_v: f64,
    /// Speed below which the hydraulic brake takes over from the regenerative one, km/h.
    pub brake_handover_speed_kmh: f64,
    /// Constant deceleration of the hydraulic (friction) brake, m/s².
    pub hydraulic_decel_mps2: f64,
    /// Scale of the drive's efficiency against the motor map (η → scale·η, so the
    /// battery gives the map's electric power ÷ scale when driving); 1.0 is the
    /// map as it is. Fitted to a logged lap by `ecolap fit lap`.
    #[serde(default = "one")]
    pub drive_efficiency_scale: f64,
    /// Driving resistance.
    pub resistance: Resistance,
}

/// The largest drive-efficiency scale accepted: the embedded motor map's best
/// efficiency is 0.92, and 1/0.92 = 1.087 would take it to 1.
pub const MAX_DRIVE_EFFICIENCY_SCALE: f64 = 1.08;

fn one() -> f64 {
    1.0
}

impl Vehicle {
    /// Checks every field's domain.
    pub fn validate(&self, source_name: &str) -> Result<(), ModelError> {
        require_positive(source_name, "mass_kg", self.mass_kg)?;
        require_positive(source_name, "wheel_radius_m", self.wheel_radius_m)?;
        require_positive(source_name, "gear_ratio", self.gear_ratio)?;
        require_non_negative(source_name, "drag_coefficient", self.drag_coefficient)?;
        require_non_negative(source_name, "frontal_area_m2", self.frontal_area_m2)?;
        require_finite(source_name, "nominal_voltage_v", self.nominal_voltage_v)?;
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

    /// The same vehicle with another mass (validated).
    pub fn with_mass(mut self, mass_kg: f64) -> Result<Self, ModelError> {
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(ModelError::parameter(
                "mass",
                format!("expected a positive mass in kg, found {mass_kg}"),
            ));
        }
        self.mass_kg = mass_kg;
        Ok(self)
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
