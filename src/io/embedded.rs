//! Everything the binary carries inside it: the default vehicle, the surrogate
//! powertrain maps, the default braking-torque function and the built-in tracks, so
//! ecolap runs with no files around it. The test suite checks that each parses.

use crate::model::powertrain::{Envelope, LossMap, Mode, Powertrain};
use crate::model::race::Race;
use crate::model::scenario::{BrakingTorque, Scenario};
use crate::model::{Drivability, Limits, ModelError, Track, Vehicle};

const VEHICLE_TOML: &str = include_str!("../../assets/vehicles/szemission.toml");
const MOTOR_CSV: &str = include_str!("../../assets/powertrain/motor_map.csv");
const GENERATOR_CSV: &str = include_str!("../../assets/powertrain/generator_map.csv");
const ENVELOPE_CSV: &str = include_str!("../../assets/powertrain/envelope.csv");
const BRAKING_TORQUE_JSON: &str = include_str!("../../assets/powertrain/braking_torque.json");

/// Built-in tracks: (name, file text).
const BUILTIN: [(&str, &str); 2] = [
    ("assen_eco", include_str!("../../tracks/assen_eco.csv")),
    ("assen_gp", include_str!("../../tracks/assen_gp.csv")),
];

/// The default track: the reconstructed Eco-Marathon lap at Assen.
pub const DEFAULT_TRACK: &str = "assen_eco";

impl Track {
    /// Names of the built-in tracks.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in track by name (`None` if unknown).
    pub fn builtin(name: &str) -> Option<Result<Self, ModelError>> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Self::from_csv(&format!("built-in track '{n}'"), text))
    }

    /// The default track.
    pub fn default_track() -> Self {
        match Self::builtin(DEFAULT_TRACK) {
            Some(Ok(t)) => t,
            // The embedded file is checked by the test suite; reaching this is a build defect.
            _ => panic!("embedded default track is invalid"),
        }
    }
}

impl Scenario {
    /// The embedded default: SZEmission on the Assen Eco-Marathon lap.
    pub fn default_embedded() -> Self {
        match Self::try_default() {
            Ok(s) => s,
            // The embedded assets are checked by the test suite; failing here is a build defect.
            Err(e) => panic!("embedded default scenario is invalid: {e}"),
        }
    }

    fn try_default() -> Result<Self, ModelError> {
        Ok(Self {
            vehicle: Vehicle::from_toml("assets/vehicles/szemission.toml", VEHICLE_TOML)?,
            powertrain: default_powertrain()?,
            track: Track::default_track(),
            braking_torque: BrakingTorque::from_json(
                "assets/powertrain/braking_torque.json",
                BRAKING_TORQUE_JSON,
            )?,
            limits: Limits::default(),
            race: Race::default(),
            drivability: Drivability::default(),
            weather: crate::model::Weather::default(),
            powertrain_origin: crate::model::scenario::PowertrainOrigin::Surrogate,
        })
    }
}

/// The embedded surrogate powertrain.
pub fn default_powertrain() -> Result<Powertrain, ModelError> {
    Ok(Powertrain {
        motor: LossMap::from_csv("assets/powertrain/motor_map.csv", MOTOR_CSV, Mode::Motor)?,
        generator: LossMap::from_csv(
            "assets/powertrain/generator_map.csv",
            GENERATOR_CSV,
            Mode::Generator,
        )?,
        envelope: Envelope::from_csv("assets/powertrain/envelope.csv", ENVELOPE_CSV)?,
    })
}
