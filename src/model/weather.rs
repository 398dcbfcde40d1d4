//! The weather a run meets: a steady, uniform wind. Only its component along the
//! car's heading acts, on the aerodynamic term: the drag is C·v_air·|v_air| with
//! v_air = v + headwind (crosswind's effect on the drag and the tyres is not
//! modelled). The rolling and drivetrain terms (A, B·v) go with the ground speed.
//! The air's temperature and pressure give its density (dry air, ideal gas), which
//! sets the aerodynamic term when a vehicle gives its drag area rather than C.

use serde::{Deserialize, Serialize};

use super::error::ModelError;

/// A steady wind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weather {
    /// Wind speed, m/s (≥ 0).
    #[serde(default)]
    pub wind_speed_mps: f64,
    /// Where the wind blows from, degrees clockwise from north (meteorological:
    /// 270 is a westerly, blowing towards the east) [default: 270, Assen's
    /// dominant wind].
    #[serde(default = "westerly")]
    pub wind_from_deg: f64,
    /// Air temperature, °C [default: 20].
    #[serde(default = "standard_temperature")]
    pub air_temperature_c: f64,
    /// Air pressure, Pa [default: 101 325].
    #[serde(default = "standard_pressure")]
    pub air_pressure_pa: f64,
}

/// Specific gas constant of dry air, J/(kg·K).
pub const DRY_AIR_GAS_CONSTANT: f64 = 287.05;
/// The temperature a weather takes when none is given, °C.
pub const DEFAULT_AIR_TEMPERATURE_C: f64 = 20.0;
/// The pressure a weather takes when none is given (standard sea level), Pa.
pub const DEFAULT_AIR_PRESSURE_PA: f64 = 101_325.0;

fn standard_temperature() -> f64 {
    DEFAULT_AIR_TEMPERATURE_C
}

fn standard_pressure() -> f64 {
    DEFAULT_AIR_PRESSURE_PA
}

/// Density of dry air, kg/m³: ρ = p / (R_d · T).
pub fn air_density_kg_per_m3(temperature_c: f64, pressure_pa: f64) -> f64 {
    pressure_pa / (DRY_AIR_GAS_CONSTANT * (temperature_c + 273.15))
}

/// The density of the default air (20 °C, 101 325 Pa), kg/m³ (1.2041).
pub fn default_air_density_kg_per_m3() -> f64 {
    air_density_kg_per_m3(DEFAULT_AIR_TEMPERATURE_C, DEFAULT_AIR_PRESSURE_PA)
}

/// The direction a wind takes when none is given, degrees from north.
pub const DEFAULT_WIND_FROM_DEG: f64 = 270.0;

fn westerly() -> f64 {
    DEFAULT_WIND_FROM_DEG
}

impl Default for Weather {
    /// Calm air (a westerly of no strength).
    fn default() -> Self {
        Self {
            wind_speed_mps: 0.0,
            wind_from_deg: DEFAULT_WIND_FROM_DEG,
            air_temperature_c: DEFAULT_AIR_TEMPERATURE_C,
            air_pressure_pa: DEFAULT_AIR_PRESSURE_PA,
        }
    }
}

/// The strongest wind accepted, m/s (a gale; the model is for light winds).
pub const MAX_WIND_MPS: f64 = 20.0;

impl Weather {
    /// Checks the fields' domains.
    pub fn validate(&self) -> Result<(), ModelError> {
        let w = self.wind_speed_mps;
        if !(w.is_finite() && (0.0..=MAX_WIND_MPS).contains(&w)) {
            return Err(ModelError::parameter(
                "wind_speed_mps",
                format!("expected a wind speed in [0, {MAX_WIND_MPS}] m/s, found {w}"),
            ));
        }
        if !self.wind_from_deg.is_finite() {
            return Err(ModelError::parameter(
                "wind_from_deg",
                format!(
                    "expected a direction in degrees, found {}",
                    self.wind_from_deg
                ),
            ));
        }
        let t = self.air_temperature_c;
        if !(t.is_finite() && (-40.0..=60.0).contains(&t)) {
            return Err(ModelError::parameter(
                "air_temperature_c",
                format!("expected an air temperature in [-40, 60] °C, found {t}"),
            ));
        }
        let p = self.air_pressure_pa;
        if !(p.is_finite() && (50_000.0..=110_000.0).contains(&p)) {
            return Err(ModelError::parameter(
                "air_pressure_pa",
                format!("expected an air pressure in [50 000, 110 000] Pa, found {p}"),
            ));
        }
        Ok(())
    }

    /// The air's density, kg/m³ (dry air at this temperature and pressure).
    pub fn air_density_kg_per_m3(&self) -> f64 {
        air_density_kg_per_m3(self.air_temperature_c, self.air_pressure_pa)
    }

    /// The wind's component against a car heading `heading_rad` (counter-clockwise
    /// from east), m/s: positive a headwind, negative a tailwind.
    #[inline]
    pub fn headwind_mps(&self, heading_rad: f64) -> f64 {
        if self.wind_speed_mps == 0.0 {
            return 0.0;
        }
        // The wind blows towards −(sin θ, cos θ) (east, north) for θ from north.
        let theta = self.wind_from_deg.to_radians();
        self.wind_speed_mps * (theta.sin() * heading_rad.cos() + theta.cos() * heading_rad.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_westerly_is_a_headwind_going_west_and_a_crosswind_going_north() {
        let w = Weather {
            wind_speed_mps: 4.0,
            wind_from_deg: 270.0,
            ..Weather::default()
        };
        let west = std::f64::consts::PI;
        assert!((w.headwind_mps(west) - 4.0).abs() < 1e-12);
        assert!(
            (w.headwind_mps(0.0) + 4.0).abs() < 1e-12,
            "a tailwind going east"
        );
        assert!(w.headwind_mps(std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(Weather::default().headwind_mps(1.0), 0.0);
        assert!(
            Weather {
                wind_speed_mps: -1.0,
                ..w
            }
            .validate()
            .is_err()
        );
        assert!(
            Weather {
                wind_from_deg: f64::NAN,
                ..w
            }
            .validate()
            .is_err()
        );
    }
}

#[cfg(test)]
mod default_tests {
    use super::*;

    /// A `[weather]` table with only a speed is a westerly, as the default is.
    #[test]
    fn a_wind_without_a_direction_is_a_westerly() {
        let w: Weather = toml::from_str("wind_speed_mps = 3.0").unwrap();
        assert_eq!(w.wind_from_deg, 270.0);
        assert_eq!(Weather::default().wind_from_deg, 270.0);
    }

    /// Dry air at 20 °C and 101 325 Pa is 1.2041 kg/m³; at 35 °C and 95 kPa
    /// (a hot day on a high circuit) it is p / (287.05 · 308.15) = 1.0740.
    #[test]
    fn the_default_air_is_standard_and_density_follows_the_gas_law() {
        let w = Weather::default();
        assert!((w.air_density_kg_per_m3() - 1.2041).abs() < 5e-5);
        let hot: Weather =
            toml::from_str("air_temperature_c = 35.0\nair_pressure_pa = 95000.0").unwrap();
        assert!((hot.air_density_kg_per_m3() - 95_000.0 / (287.05 * 308.15)).abs() < 1e-12);
        assert!((hot.air_density_kg_per_m3() - 1.0740).abs() < 5e-5);
        for bad in ["air_temperature_c = 99.0", "air_pressure_pa = 0.0"] {
            let w: Weather = toml::from_str(bad).unwrap();
            assert!(w.validate().is_err(), "{bad}");
        }
    }
}
