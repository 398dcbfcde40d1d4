//! The vehicle file's form: every field optional, so that one reading names every
//! missing or invalid field at once ([`VehicleFile::resolve`]), and the road load
//! given either measured (A, C) or from physical parameters (Crr, Cd·A). The field
//! reference is docs/reference.md; `ecolap vehicle new` writes a commented template.

use serde::{Deserialize, Serialize};

use super::motor::{ConstantEfficiencySpec, DriveSpec, MotorSpec};
use super::resistance::{Drag, Resistance};
use super::vehicle::Vehicle;
use super::weather::default_air_density_kg_per_m3;

/// `[resistance]`: A from `a_n` or `rolling_coefficient`, C from `c_n_per_mps2`,
/// `drag_area_m2` or `drag_coefficient` × `frontal_area_m2`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResistanceFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub a_n: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling_coefficient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub b_n_per_mps: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_n_per_mps2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drag_area_m2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frontal_area_m2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cornering_stiffness_n_per_rad: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ratio: Option<f64>,
}

/// `[motor]`: a DC machine's datasheet ([`MotorSpec`]), each field optional here.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorFile {
    pub torque_constant_nm_per_a: Option<f64>,
    pub terminal_resistance_ohm: Option<f64>,
    pub no_load_current_a: Option<f64>,
    pub supply_voltage_v: Option<f64>,
    pub max_current_a: Option<f64>,
    pub controller_efficiency: Option<f64>,
}

/// `[powertrain]`: a constant efficiency ([`ConstantEfficiencySpec`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowertrainFile {
    pub constant_efficiency: Option<f64>,
    pub max_drive_torque_nm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_brake_torque_nm: Option<f64>,
    pub max_speed_kmh: Option<f64>,
}

/// The vehicle file (TOML).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_radius_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gear_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gear_efficiency: Option<f64>,
    /// The same as `[resistance] drag_coefficient` (kept for older files).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<f64>,
    /// The same as `[resistance] frontal_area_m2` (kept for older files).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frontal_area_m2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal_voltage_v: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brake_handover_speed_kmh: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hydraulic_decel_mps2: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drive_efficiency_scale: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resistance: Option<ResistanceFile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor: Option<MotorFile>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub powertrain: Option<PowertrainFile>,
}

pub use super::error::{FieldProblem, ProblemList};

/// A vehicle file that cannot be resolved: every problem found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", ProblemList(.0))]
pub struct VehicleFileError(pub Vec<FieldProblem>);

/// The values a field takes when the file leaves it out.
pub mod defaults {
    /// Informative without `[motor]`.
    pub const GEAR_RATIO: f64 = 1.0;
    /// A belt or chain drive (assumed).
    pub const GEAR_EFFICIENCY: f64 = 0.97;
    /// The paper's hand-over speed to the hydraulic brake, km/h.
    pub const BRAKE_HANDOVER_SPEED_KMH: f64 = 3.0;
    /// A gentle friction-brake deceleration, m/s².
    pub const HYDRAULIC_DECEL_MPS2: f64 = 1.0;
    /// The three tyres of a prototype (the SZEmission's assumed value), N/rad.
    pub const CORNERING_STIFFNESS_N_PER_RAD: f64 = 20_000.0;
    pub const NAME: &str = "unnamed vehicle";
}

/// Collects problems while a file is resolved.
#[derive(Default)]
struct Problems(Vec<FieldProblem>);

impl Problems {
    fn push(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.0.push(FieldProblem {
            field: field.into(),
            message: message.into(),
        });
    }

    /// A table's domain problems, leaving out the fields already named as
    /// missing (they stand as NaN).
    fn domains(&mut self, table: &str, problems: Vec<(&'static str, String)>) {
        for (field, message) in problems {
            if !message.contains("NaN") {
                self.push(format!("{table}.{field}"), message);
            }
        }
    }

    fn required(&mut self, field: &str, value: Option<f64>, what: &str) -> f64 {
        match value {
            Some(v) => v,
            None => {
                self.push(field, format!("missing: {what}"));
                f64::NAN
            }
        }
    }
}

impl VehicleFile {
    /// The vehicle this file describes, its derived terms worked out in the
    /// default air (20 °C, 101 325 Pa; a scenario's `[weather]` re-derives them),
    /// or every problem found.
    pub fn resolve(&self) -> Result<Vehicle, Vec<FieldProblem>> {
        let mut p = Problems::default();
        let mass_kg = p.required("mass_kg", self.mass_kg, "overall mass with driver, kg");
        let wheel_radius_m = p.required(
            "wheel_radius_m",
            self.wheel_radius_m,
            "dynamic wheel radius, m",
        );
        let drive = self.drive(&mut p);
        let gear_ratio = match (self.gear_ratio, &self.motor) {
            (Some(g), _) => g,
            (None, Some(_)) => p.required(
                "gear_ratio",
                None,
                "motor speed ÷ wheel speed, needed with [motor]",
            ),
            (None, None) => defaults::GEAR_RATIO,
        };
        let resistance = self.resistance(&mut p);
        let vehicle = Vehicle {
            name: self.name.clone().unwrap_or_else(|| defaults::NAME.into()),
            mass_kg,
            wheel_radius_m,
            gear_ratio,
            gear_efficiency: self.gear_efficiency.unwrap_or(defaults::GEAR_EFFICIENCY),
            nominal_voltage_v: self.nominal_voltage_v,
            brake_handover_speed_kmh: self
                .brake_handover_speed_kmh
                .unwrap_or(defaults::BRAKE_HANDOVER_SPEED_KMH),
            hydraulic_decel_mps2: self
                .hydraulic_decel_mps2
                .unwrap_or(defaults::HYDRAULIC_DECEL_MPS2),
            drive_efficiency_scale: self.drive_efficiency_scale.unwrap_or(1.0),
            resistance,
            drive,
        };
        if p.0.is_empty() {
            // Domains, one field at a time (the structure is complete here).
            if let Err(e) = vehicle.validate("") {
                let (field, message) = match e {
                    super::ModelError::Invalid { place, message, .. } => (place, message),
                    other => (String::from("vehicle"), other.to_string()),
                };
                p.push(field, message);
            }
        } else {
            for (field, value) in [("mass_kg", mass_kg), ("wheel_radius_m", wheel_radius_m)] {
                if value.is_finite() && value <= 0.0 {
                    p.push(field, format!("expected a positive number, found {value}"));
                }
            }
        }
        if let Some(Err(e)) = (p.0.is_empty())
            .then(|| vehicle.drive_powertrain())
            .flatten()
        {
            p.push("motor", e.to_string());
        }
        if p.0.is_empty() {
            Ok(vehicle.in_air(default_air_density_kg_per_m3()))
        } else {
            Err(p.0)
        }
    }

    fn drive(&self, p: &mut Problems) -> Option<DriveSpec> {
        match (&self.motor, &self.powertrain) {
            (Some(_), Some(_)) => {
                p.push(
                    "motor",
                    "give either [motor] (a datasheet) or [powertrain] (a constant efficiency), not both",
                );
                None
            }
            (Some(m), None) => {
                let spec = MotorSpec {
                    torque_constant_nm_per_a: p.required(
                        "motor.torque_constant_nm_per_a",
                        m.torque_constant_nm_per_a,
                        "Kt, Nm/A",
                    ),
                    terminal_resistance_ohm: p.required(
                        "motor.terminal_resistance_ohm",
                        m.terminal_resistance_ohm,
                        "terminal resistance, Ω",
                    ),
                    no_load_current_a: p.required(
                        "motor.no_load_current_a",
                        m.no_load_current_a,
                        "no-load current, A",
                    ),
                    supply_voltage_v: p.required(
                        "motor.supply_voltage_v",
                        m.supply_voltage_v,
                        "supply voltage, V",
                    ),
                    max_current_a: p.required(
                        "motor.max_current_a",
                        m.max_current_a,
                        "the controller's current limit, A",
                    ),
                    controller_efficiency: p.required(
                        "motor.controller_efficiency",
                        m.controller_efficiency,
                        "the controller's efficiency, 0–1",
                    ),
                };
                p.domains("motor", spec.problems());
                Some(DriveSpec::Motor(spec))
            }
            (None, Some(c)) => {
                let drive_nm = p.required(
                    "powertrain.max_drive_torque_nm",
                    c.max_drive_torque_nm,
                    "largest drive torque at the wheel, Nm",
                );
                let spec = ConstantEfficiencySpec {
                    constant_efficiency: p.required(
                        "powertrain.constant_efficiency",
                        c.constant_efficiency,
                        "battery-to-wheel efficiency, 0–1",
                    ),
                    max_drive_torque_nm: drive_nm,
                    max_brake_torque_nm: c.max_brake_torque_nm.unwrap_or(drive_nm),
                    max_speed_kmh: p.required(
                        "powertrain.max_speed_kmh",
                        c.max_speed_kmh,
                        "top speed, km/h",
                    ),
                };
                p.domains("powertrain", spec.problems());
                Some(DriveSpec::ConstantEfficiency(spec))
            }
            (None, None) => None,
        }
    }

    fn resistance(&self, p: &mut Problems) -> Resistance {
        let empty = ResistanceFile::default();
        let r = match &self.resistance {
            Some(r) => r,
            None => {
                p.push(
                    "resistance",
                    "missing: the [resistance] table (a_n or rolling_coefficient, and \
                     c_n_per_mps2, drag_area_m2 or drag_coefficient × frontal_area_m2)",
                );
                &empty
            }
        };
        let a_n = match (r.a_n, r.rolling_coefficient) {
            (Some(_), Some(_)) => {
                p.push(
                    "resistance.a_n",
                    "resistance.a_n and resistance.rolling_coefficient both give the rolling \
                     term A: keep one",
                );
                f64::NAN
            }
            (Some(a), None) => a,
            (None, Some(_)) => 0.0,
            (None, None) => {
                if self.resistance.is_some() {
                    p.push(
                        "resistance.a_n",
                        "missing: the rolling term, as a_n (N, from a coast-down) or \
                         rolling_coefficient (Crr, A = Crr·m·g)",
                    );
                }
                f64::NAN
            }
        };
        let (c_n, drag) = self.drag(r, p);
        Resistance {
            a_n,
            b_n_per_mps: r.b_n_per_mps.unwrap_or(0.0),
            c_n_per_mps2: c_n,
            cornering_stiffness_n_per_rad: r
                .cornering_stiffness_n_per_rad
                .unwrap_or(defaults::CORNERING_STIFFNESS_N_PER_RAD),
            ratio: r.ratio.unwrap_or(1.0),
            rolling_coefficient: r.rolling_coefficient,
            drag,
            air_density_kg_per_m3: default_air_density_kg_per_m3(),
        }
    }

    /// The aerodynamic term: measured C, or a drag area from one of its forms.
    fn drag(&self, r: &ResistanceFile, p: &mut Problems) -> (f64, Option<Drag>) {
        let cd = r.drag_coefficient.or(self.drag_coefficient);
        let area = r.frontal_area_m2.or(self.frontal_area_m2);
        let mut forms: Vec<(&str, Option<Drag>)> = Vec::new();
        if r.c_n_per_mps2.is_some() {
            forms.push(("resistance.c_n_per_mps2", None));
        }
        if let Some(a) = r.drag_area_m2 {
            forms.push((
                "resistance.drag_area_m2",
                Some(Drag::Area { drag_area_m2: a }),
            ));
        }
        match (cd, area) {
            (Some(c), Some(a)) => forms.push((
                "drag_coefficient × frontal_area_m2",
                Some(Drag::CoefficientAndArea {
                    drag_coefficient: c,
                    frontal_area_m2: a,
                }),
            )),
            (Some(_), None) => p.push(
                "resistance.frontal_area_m2",
                "missing: drag_coefficient is given, so the frontal area (m²) is needed too",
            ),
            (None, Some(_)) => p.push(
                "resistance.drag_coefficient",
                "missing: frontal_area_m2 is given, so the drag coefficient is needed too",
            ),
            (None, None) => {}
        }
        match forms.as_slice() {
            [] => {
                if self.resistance.is_some() {
                    p.push(
                        "resistance.c_n_per_mps2",
                        "missing: the aerodynamic term, as c_n_per_mps2 (N/(m/s)², from a \
                         coast-down), drag_area_m2 (Cd·A, m²) or drag_coefficient × \
                         frontal_area_m2",
                    );
                }
                (f64::NAN, None)
            }
            [(_, None)] => (r.c_n_per_mps2.unwrap_or(f64::NAN), None),
            [(_, Some(d))] => (0.0, Some(*d)),
            [(a, _), (b, _), ..] => {
                p.push(
                    "resistance.c_n_per_mps2",
                    format!("{a} and {b} both give the aerodynamic term C: keep one"),
                );
                (f64::NAN, None)
            }
        }
    }
}

/// A vehicle is read and written in its file form: every field checked, the
/// problems reported together.
impl serde::Serialize for Vehicle {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        VehicleFile::from(self.clone()).serialize(s)
    }
}

impl<'de> serde::Deserialize<'de> for Vehicle {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let file = VehicleFile::deserialize(d)?;
        Vehicle::try_from(file).map_err(serde::de::Error::custom)
    }
}

impl TryFrom<VehicleFile> for Vehicle {
    type Error = VehicleFileError;

    fn try_from(f: VehicleFile) -> Result<Self, VehicleFileError> {
        f.resolve().map_err(VehicleFileError)
    }
}

impl From<Vehicle> for VehicleFile {
    /// The file form, with each road-load term in the form it was given.
    fn from(v: Vehicle) -> Self {
        let r = v.resistance;
        let (drag_area_m2, drag_coefficient, frontal_area_m2) = match r.drag {
            Some(Drag::Area { drag_area_m2 }) => (Some(drag_area_m2), None, None),
            Some(Drag::CoefficientAndArea {
                drag_coefficient,
                frontal_area_m2,
            }) => (None, Some(drag_coefficient), Some(frontal_area_m2)),
            None => (None, None, None),
        };
        let (motor, powertrain) = match v.drive {
            Some(DriveSpec::Motor(m)) => (
                Some(MotorFile {
                    torque_constant_nm_per_a: Some(m.torque_constant_nm_per_a),
                    terminal_resistance_ohm: Some(m.terminal_resistance_ohm),
                    no_load_current_a: Some(m.no_load_current_a),
                    supply_voltage_v: Some(m.supply_voltage_v),
                    max_current_a: Some(m.max_current_a),
                    controller_efficiency: Some(m.controller_efficiency),
                }),
                None,
            ),
            Some(DriveSpec::ConstantEfficiency(c)) => (
                None,
                Some(PowertrainFile {
                    constant_efficiency: Some(c.constant_efficiency),
                    max_drive_torque_nm: Some(c.max_drive_torque_nm),
                    max_brake_torque_nm: Some(c.max_brake_torque_nm),
                    max_speed_kmh: Some(c.max_speed_kmh),
                }),
            ),
            None => (None, None),
        };
        VehicleFile {
            name: Some(v.name),
            mass_kg: Some(v.mass_kg),
            wheel_radius_m: Some(v.wheel_radius_m),
            gear_ratio: Some(v.gear_ratio),
            gear_efficiency: Some(v.gear_efficiency),
            drag_coefficient: None,
            frontal_area_m2: None,
            nominal_voltage_v: v.nominal_voltage_v,
            brake_handover_speed_kmh: Some(v.brake_handover_speed_kmh),
            hydraulic_decel_mps2: Some(v.hydraulic_decel_mps2),
            drive_efficiency_scale: Some(v.drive_efficiency_scale),
            resistance: Some(ResistanceFile {
                a_n: r.rolling_coefficient.is_none().then_some(r.a_n),
                rolling_coefficient: r.rolling_coefficient,
                b_n_per_mps: Some(r.b_n_per_mps),
                c_n_per_mps2: r.drag.is_none().then_some(r.c_n_per_mps2),
                drag_area_m2,
                drag_coefficient,
                frontal_area_m2,
                cornering_stiffness_n_per_rad: Some(r.cornering_stiffness_n_per_rad),
                ratio: Some(r.ratio),
            }),
            motor,
            powertrain,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vehicle, Vec<FieldProblem>> {
        toml::from_str::<VehicleFile>(text).unwrap().resolve()
    }

    /// A file with nothing in it names every required field at once.
    #[test]
    fn every_missing_field_is_named_at_once() {
        let e = read("name = \"x\"\n").unwrap_err();
        let fields: Vec<&str> = e.iter().map(|p| p.field.as_str()).collect();
        assert_eq!(fields, ["mass_kg", "wheel_radius_m", "resistance"], "{e:?}");
        let e = read("mass_kg = 95.0\nwheel_radius_m = 0.25\n[resistance]\n[motor]\nsupply_voltage_v = 36.0\n")
            .unwrap_err();
        let fields: Vec<&str> = e.iter().map(|p| p.field.as_str()).collect();
        for f in [
            "motor.torque_constant_nm_per_a",
            "motor.max_current_a",
            "gear_ratio",
            "resistance.a_n",
            "resistance.c_n_per_mps2",
        ] {
            assert!(fields.contains(&f), "{f} not in {fields:?}");
        }
        assert!(!fields.contains(&"motor.supply_voltage_v"));
    }

    /// Crr and Cd·A make A = Crr·m·g and C = ½·ρ·Cd·A with ρ = 1.2041 kg/m³.
    #[test]
    fn physical_parameters_make_the_road_load() {
        let v = read(
            "mass_kg = 95.0\nwheel_radius_m = 0.25\n[resistance]\nrolling_coefficient = 0.0025\ndrag_area_m2 = 0.05\n",
        )
        .unwrap();
        assert!((v.resistance.a_n - 0.0025 * 95.0 * 9.81).abs() < 1e-12);
        let rho = 101_325.0 / (287.05 * 293.15);
        assert!((v.resistance.c_n_per_mps2 - 0.5 * rho * 0.05).abs() < 1e-12);
        assert_eq!(v.resistance.b_n_per_mps, 0.0);
        let cd = read(
            "mass_kg = 95.0\nwheel_radius_m = 0.25\n[resistance]\na_n = 3.0\ndrag_coefficient = 0.125\nfrontal_area_m2 = 0.4\n",
        )
        .unwrap();
        assert!((cd.resistance.c_n_per_mps2 - v.resistance.c_n_per_mps2).abs() < 1e-12);
        assert_eq!(cd.resistance.a_n, 3.0);
    }

    /// Two forms of one term are refused, naming both.
    #[test]
    fn both_forms_of_one_term_are_refused_by_name() {
        let e = read(concat!(
            "mass_kg = 95.0\nwheel_radius_m = 0.25\n",
            "drag_coefficient = 0.1\nfrontal_area_m2 = 0.3\n",
            "[resistance]\na_n = 3.0\nrolling_coefficient = 0.002\nc_n_per_mps2 = 0.02\n",
        ))
        .unwrap_err();
        let all = e
            .iter()
            .map(|p| p.to_string())
            .collect::<Vec<_>>()
            .join("\n");
        assert!(
            all.contains("resistance.a_n and resistance.rolling_coefficient"),
            "{all}"
        );
        assert!(
            all.contains("resistance.c_n_per_mps2 and drag_coefficient × frontal_area_m2"),
            "{all}"
        );
    }

    /// What is written reads back as the same vehicle, each term in its own form.
    #[test]
    fn the_file_form_round_trips() {
        let text = concat!(
            "name = \"Mk2\"\nmass_kg = 95.0\nwheel_radius_m = 0.25\ngear_ratio = 5.0\n",
            "[resistance]\nrolling_coefficient = 0.0025\n",
            "drag_coefficient = 0.12\nfrontal_area_m2 = 0.35\n",
            "[motor]\ntorque_constant_nm_per_a = 0.07\nterminal_resistance_ohm = 0.15\n",
            "no_load_current_a = 0.4\nsupply_voltage_v = 48.0\n",
            "max_current_a = 30.0\ncontroller_efficiency = 0.96\n",
        );
        let v = read(text).unwrap();
        let back: Vehicle = toml::from_str(&toml::to_string(&v).unwrap()).unwrap();
        assert_eq!(back, v);
        let heavier = v.clone().with_mass(190.0).unwrap();
        assert!((heavier.resistance.a_n - 2.0 * v.resistance.a_n).abs() < 1e-12);
    }
}
