//! Driving resistance F_res(speed, curvature): a coast-down part A + B·v + C·v²
//! plus a cornering part, all scaled by the resistance ratio (1.0 = reference car).
//!
//! A and C are either measured (a coast-down fit: `a_n`, `c_n_per_mps2`) or derived
//! from physical parameters: A = Crr·m·g from a rolling coefficient, C = ½·ρ·Cd·A
//! from a drag area and the air's density. A derived term is re-derived when the
//! mass or the air changes ([`Resistance::resolved`]); the file form is in
//! [`super::vehicle_file`].
//!
//! The cornering part is the induced drag of the tyres' slip angle: a lateral force
//! F_y = m·v²·|κ| needs a slip angle α = F_y / C_α, which tilts the tyre force back by
//! F_y·α = F_y² / C_α. See assets/README.md for the values and where they come from.

use serde::{Deserialize, Serialize};

use super::error::{ModelError, require_non_negative, require_positive};
use crate::units::GRAVITY_MPS2;

/// Where the aerodynamic term comes from when it is not measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Drag {
    /// A drag area Cd·A, m².
    Area { drag_area_m2: f64 },
    /// A drag coefficient and a frontal area, m².
    CoefficientAndArea {
        drag_coefficient: f64,
        frontal_area_m2: f64,
    },
}

impl Drag {
    /// The drag area Cd·A, m².
    pub fn area_m2(&self) -> f64 {
        match *self {
            Drag::Area { drag_area_m2 } => drag_area_m2,
            Drag::CoefficientAndArea {
                drag_coefficient,
                frontal_area_m2,
            } => drag_coefficient * frontal_area_m2,
        }
    }
}

/// Resistance parameters (SI), resolved: the hot loops read `a_n`, `b_n_per_mps`
/// and `c_n_per_mps2` whatever their source.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    pub ratio: f64,
    /// When given, A is derived: A = Crr·m·g (dimensionless Crr).
    pub rolling_coefficient: Option<f64>,
    /// When given, C is derived: C = ½·ρ·Cd·A.
    pub drag: Option<Drag>,
    /// The air density C was derived with, kg/m³ (informative when C is measured).
    pub air_density_kg_per_m3: f64,
}

impl Resistance {
    /// A measured coast-down surface (A, B, C) with a cornering stiffness, ratio 1.
    pub fn coast_down(
        a_n: f64,
        b_n_per_mps: f64,
        c_n_per_mps2: f64,
        cornering_stiffness_n_per_rad: f64,
    ) -> Self {
        Self {
            a_n,
            b_n_per_mps,
            c_n_per_mps2,
            cornering_stiffness_n_per_rad,
            ratio: 1.0,
            rolling_coefficient: None,
            drag: None,
            air_density_kg_per_m3: super::weather::default_air_density_kg_per_m3(),
        }
    }

    /// The same resistance with its derived terms worked out for a mass and an air
    /// density: A = Crr·m·g, C = ½·ρ·Cd·A. Measured terms are kept as they are.
    pub fn resolved(mut self, mass_kg: f64, air_density_kg_per_m3: f64) -> Self {
        if let Some(crr) = self.rolling_coefficient {
            self.a_n = crr * mass_kg * GRAVITY_MPS2;
        }
        self.air_density_kg_per_m3 = air_density_kg_per_m3;
        if let Some(d) = self.drag {
            self.c_n_per_mps2 = 0.5 * air_density_kg_per_m3 * d.area_m2();
        }
        self
    }

    /// Whether A follows the mass (it is derived from a rolling coefficient).
    pub fn a_follows_mass(&self) -> bool {
        self.rolling_coefficient.is_some()
    }

    /// Checks every field's domain.
    pub fn validate(&self, source_name: &str) -> Result<(), ModelError> {
        if let Some(crr) = self.rolling_coefficient {
            require_non_negative(source_name, "resistance.rolling_coefficient", crr)?;
        }
        match self.drag {
            Some(Drag::Area { drag_area_m2 }) => {
                require_non_negative(source_name, "resistance.drag_area_m2", drag_area_m2)?;
            }
            Some(Drag::CoefficientAndArea {
                drag_coefficient,
                frontal_area_m2,
            }) => {
                require_non_negative(source_name, "resistance.drag_coefficient", drag_coefficient)?;
                require_non_negative(source_name, "resistance.frontal_area_m2", frontal_area_m2)?;
            }
            None => {}
        }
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
        Resistance::coast_down(5.0, 0.5, 0.02, 10_000.0)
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

    /// A negative coefficient or stiffness is refused by name.
    #[test]
    fn bad_fields_are_refused() {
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

    /// A = Crr·m·g follows the mass, C = ½·ρ·Cd·A the air; measured terms stay.
    #[test]
    fn derived_terms_follow_the_mass_and_the_air() {
        let derived = Resistance {
            rolling_coefficient: Some(0.002),
            drag: Some(Drag::CoefficientAndArea {
                drag_coefficient: 0.15,
                frontal_area_m2: 0.4,
            }),
            ..r()
        };
        let at = derived.resolved(95.0, 1.2);
        assert!((at.a_n - 0.002 * 95.0 * 9.81).abs() < 1e-12);
        assert!((at.c_n_per_mps2 - 0.5 * 1.2 * 0.06).abs() < 1e-12);
        let heavier = at.resolved(190.0, 1.1);
        assert!((heavier.a_n - 2.0 * at.a_n).abs() < 1e-12);
        assert!((heavier.c_n_per_mps2 - 0.5 * 1.1 * 0.06).abs() < 1e-12);
        let measured = r().resolved(300.0, 0.9);
        assert_eq!((measured.a_n, measured.c_n_per_mps2), (5.0, 0.02));
        assert!(derived.a_follows_mass() && !r().a_follows_mass());
    }

    #[test]
    fn bad_ratio_is_rejected() {
        assert!(r().with_ratio(-0.1).is_err());
        assert!(r().with_ratio(f64::NAN).is_err());
        assert!(r().with_ratio(0.0).is_ok());
    }
}
