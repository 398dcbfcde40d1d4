//! Driving resistance F_res(speed, curvature): a coast-down part A + B·v + C·v²
//! plus a cornering part, all scaled by the resistance ratio (1.0 = reference car).
//!
//! The cornering part is the induced drag of the tyres' slip angle: a lateral force
//! F_y = m·v²·|κ| needs a slip angle α = F_y / C_α, which tilts the tyre force back by
//! F_y·α = F_y² / C_α. See assets/README.md for the values and where they come from.

use serde::{Deserialize, Serialize};

use super::error::{ModelError, require_non_negative, require_positive};

/// Resistance parameters (SI), as stored in the vehicle file's `[resistance]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resistance {
    /// Constant part (rolling resistance, bearing and belt drag), N.
    pub a_n: f64,
    /// Part proportional to speed (drivetrain viscous drag), N per m/s.
    pub b_n_per_mps: f64,
    /// Part proportional to speed squared (aerodynamic drag), N per (m/s)².
    pub c_n_per_mps2: f64,
    /// Total cornering stiffness of the tyres, N/rad.
    pub cornering_stiffness_n_per_rad: f64,
    /// Scale of the whole force; 1.0 is the reference vehicle.
    #[serde(default = "one")]
    pub ratio: f64,
}

fn one() -> f64 {
    1.0
}

impl Resistance {
    /// Checks every field's domain.
    pub fn validate(&self, source_name: &str) -> Result<(), ModelError> {
        require_non_negative(source_name, "resistance.a_n", self.a_n)?;
        require_non_negative(source_name, "resistance.b_n_per_mps", self.b_n_per_mps)?;
        require_non_negative(source_name, "resistance.c_n_per_mps2", self.c_n_per_mps2)?;
        require_positive(
            source_name,
            "resistance.cornering_stiffness_n_per_rad",
            self.cornering_stiffness_n_per_rad,
        )?;
        check_ratio(self.ratio)
            .map_err(|e| ModelError::invalid(source_name, "resistance.ratio", e.to_string()))
    }

    /// The same resistance with another ratio (validated).
    pub fn with_ratio(mut self, ratio: f64) -> Result<Self, ModelError> {
        check_ratio(ratio)?;
        self.ratio = ratio;
        Ok(self)
    }

    /// Coast-down part at `speed_mps` on a straight, N (ratio applied).
    #[inline]
    pub fn straight_force_n(&self, speed_mps: f64) -> f64 {
        self.ratio * (self.a_n + speed_mps * (self.b_n_per_mps + self.c_n_per_mps2 * speed_mps))
    }

    /// Full resistance at `speed_mps` on a path of curvature `curvature_1pm`, N.
    #[inline]
    pub fn force_n(&self, speed_mps: f64, curvature_1pm: f64, mass_kg: f64) -> f64 {
        let v2 = speed_mps * speed_mps;
        self.straight_force_n(speed_mps) + self.cornering_coeff(curvature_1pm, mass_kg) * v2 * v2
    }

    /// The cornering part is this coefficient times v⁴ (N·s⁴/m⁴): ratio·(m·κ)²/C_α.
    /// Hot loops compute it once per track step, off the speed's dependency chain.
    #[inline]
    pub fn cornering_coeff(&self, curvature_1pm: f64, mass_kg: f64) -> f64 {
        let mk = mass_kg * curvature_1pm;
        self.ratio * mk * mk / self.cornering_stiffness_n_per_rad
    }
}

fn check_ratio(ratio: f64) -> Result<(), ModelError> {
    if ratio.is_finite() && ratio >= 0.0 {
        Ok(())
    } else {
        Err(ModelError::parameter(
            "resistance ratio",
            format!("expected a finite number ≥ 0 (1.0 = reference vehicle), found {ratio}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r() -> Resistance {
        Resistance {
            a_n: 5.0,
            b_n_per_mps: 0.5,
            c_n_per_mps2: 0.02,
            cornering_stiffness_n_per_rad: 10_000.0,
            ratio: 1.0,
        }
    }

    #[test]
    fn straight_and_cornering_parts() {
        let r = r();
        assert!((r.force_n(10.0, 0.0, 100.0) - (5.0 + 5.0 + 2.0)).abs() < 1e-12);
        // lateral 100·100·0.01 = 100 N → 100²/1e4 = 1 N extra, sign of κ irrelevant
        assert!((r.force_n(10.0, -0.01, 100.0) - 13.0).abs() < 1e-12);
        let half = r.with_ratio(0.5).unwrap();
        assert!((half.force_n(10.0, 0.01, 100.0) - 6.5).abs() < 1e-12);
    }

    /// A file that leaves out the ratio gets 1.0 (the reference car); a negative
    /// coefficient or stiffness is refused by name.
    #[test]
    fn the_ratio_defaults_to_one_and_bad_fields_are_refused() {
        let toml = "a_n = 5.0\nb_n_per_mps = 0.5\nc_n_per_mps2 = 0.02\ncornering_stiffness_n_per_rad = 1e4\n";
        let read: Resistance = toml::from_str(toml).unwrap();
        assert_eq!(read.ratio, 1.0);
        assert!(r().validate("car.toml").is_ok());
        for bad in [
            Resistance { a_n: -1.0, ..r() },
            Resistance {
                c_n_per_mps2: f64::NAN,
                ..r()
            },
            Resistance {
                cornering_stiffness_n_per_rad: 0.0,
                ..r()
            },
            Resistance { ratio: -2.0, ..r() },
        ] {
            let e = bad.validate("car.toml").unwrap_err().to_string();
            assert!(e.contains("car.toml") && e.contains("resistance."), "{e}");
        }
    }

    #[test]
    fn bad_ratio_is_rejected() {
        assert!(r().with_ratio(-0.1).is_err());
        assert!(r().with_ratio(f64::NAN).is_err());
        assert!(r().with_ratio(0.0).is_ok());
    }
}
