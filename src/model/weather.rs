//! The weather a run meets: a steady, uniform wind. Only its component along the
//! car's heading acts, on the aerodynamic term: the drag is C·v_air·|v_air| with
//! v_air = v + headwind (crosswind's effect on the drag and the tyres is not
//! modelled). The rolling and drivetrain terms (A, B·v) go with the ground speed.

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
        Ok(())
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
}
