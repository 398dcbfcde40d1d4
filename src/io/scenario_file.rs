//! Scenario files (TOML, schema version 1): a team's car, track, torque function,
//! strategy and limits in one file that every command reads with `--scenario`.
//!
//! ```toml
//! schema_version = 1
//! name = "SZEmission at Assen, 2 laps of testing"
//! vehicle = "szemission.toml"          # a vehicle file, relative to this file …
//! # [vehicle_inline] …                  # … or the vehicle's fields inline
//! powertrain_dir = "powertrain/"       # optional: motor_map.csv, generator_map.csv, envelope.csv
//!                                      # (measured maps win over the vehicle's [motor])
//! track = "assen_eco"                  # a built-in name or a track CSV (relative path)
//! braking_torque_nm = [-12.5, …]       # optional, 13 values
//! strategy = [1, 1, 1, 1, 0, …]        # optional, one per 10 m
//! [limits]                             # optional, each field optional
//! lap_time_max_s = 342.0
//! [race]                               # optional, each field optional
//! laps = 7                             # the end speed of a lap starts the next
//! stops_m = [1200.0]                   # mandatory stops in every lap, on the 10 m grid
//! stop_dwell_s = 0.0                   # standing time at each stop
//! time_max_s = 2394.0                  # default: laps × lap_time_max_s
//! [drivability]                        # optional, each field optional
//! time_margin_s = 3.0                  # plans finish this much under the limit
//! min_action_m = 30.0                  # every free drive or coast run at least this long
//! max_pulses_per_lap = 12              # default: no cap
//! [weather]                            # optional, each field optional
//! wind_speed_mps = 2.0                 # a steady wind (default calm)
//! wind_from_deg = 270.0                # where it blows from, clockwise from north
//! air_temperature_c = 20.0             # the air's density, for a drag area (default 20 °C
//! air_pressure_pa = 101325.0           #   and 101 325 Pa: 1.2041 kg/m³)
//! ```
//! Unknown fields and unknown schema versions are refused with the field's name.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::input::read_text;
use crate::model::powertrain::Powertrain;
use crate::model::race::Race;
use crate::model::scenario::PowertrainOrigin;
use crate::model::scenario::{BrakingTorque, Scenario};
use crate::model::vehicle_file::VehicleFile;
use crate::model::{Action, Drivability, Limits, ModelError, Track, Vehicle, Weather};

/// The schema version this build reads and writes.
pub const SCHEMA_VERSION: u32 = 1;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    lap_time_max_s: Option<f64>,
    distance_tolerance_m: Option<f64>,
    segment_m: Option<f64>,
    brake_zone_m: Option<f64>,
    start_drive_segments: Option<usize>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RaceFile {
    laps: Option<usize>,
    stops_m: Option<Vec<f64>>,
    stop_dwell_s: Option<f64>,
    time_max_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DrivabilityFile {
    time_margin_s: Option<f64>,
    min_action_m: Option<f64>,
    max_pulses_per_lap: Option<usize>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    schema_version: u32,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    vehicle: Option<PathBuf>,
    #[serde(default)]
    vehicle_inline: Option<VehicleFile>,
    #[serde(default)]
    powertrain_dir: Option<PathBuf>,
    #[serde(default)]
    track: Option<String>,
    #[serde(default)]
    braking_torque_nm: Option<Vec<f64>>,
    #[serde(default)]
    strategy: Option<Vec<i8>>,
    #[serde(default)]
    limits: Option<LimitsFile>,
    #[serde(default)]
    race: Option<RaceFile>,
    #[serde(default)]
    drivability: Option<DrivabilityFile>,
    #[serde(default)]
    weather: Option<Weather>,
    #[serde(default)]
    logger: Option<LoggerFile>,
}

/// How the team's logger writes its files.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LoggerFile {
    /// A column map for a logger without a header (see `ColumnMap`).
    columns: Option<String>,
}

/// A loaded scenario file: the scenario and the strategy it carries, if any.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub name: String,
    pub scenario: Scenario,
    pub strategy: Option<Vec<Action>>,
    /// Whether the file gives a braking-torque function (else the embedded one).
    pub torque_given: bool,
    /// The `[logger]` table's column map, for a logger that writes no header.
    pub log_columns: Option<crate::io::log_csv::ColumnMap>,
}

/// Reads a scenario file; relative paths inside it are relative to its folder.
pub fn load(path: &Path) -> Result<LoadedScenario, ModelError> {
    let text = read_text(path)?;
    let source = path.display().to_string();
    check_version(&source, &text)?;
    let f: ScenarioFile = toml::from_str(&text)
        .map_err(|e| ModelError::invalid(&source, "TOML", e.to_string().trim_end().to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut s = Scenario::default_embedded();
    apply_vehicle(&f, dir, &source, &mut s)?;
    if let Some(d) = &f.powertrain_dir {
        let d = dir.join(d);
        s.powertrain = Powertrain::from_dir(&d)?;
        s.powertrain_origin = PowertrainOrigin::Maps {
            dir: std::fs::canonicalize(&d).unwrap_or(d).display().to_string(),
        };
    }
    if let Some(t) = &f.track {
        s.track = match Track::builtin(t) {
            Some(r) => r?,
            // A name that is neither built in nor a file is the scenario's error.
            None => Track::load(&dir.join(t).display().to_string()).map_err(|e| match e {
                ModelError::UnknownTrack { .. } | ModelError::Io { .. } => {
                    ModelError::invalid(&source, "track", e.to_string())
                }
                other => other,
            })?,
        };
    }
    if let Some(t) = &f.braking_torque_nm {
        s.braking_torque = BrakingTorque::new(t)
            .map_err(|e| ModelError::invalid(&source, "braking_torque_nm", e.to_string()))?;
    }
    if let Some(l) = &f.limits {
        s.limits = l.resolve(&source)?;
    }
    apply_race_rules(&f, &source, &mut s)?;
    s.refresh_road_load();
    let strategy = match &f.strategy {
        Some(z) => Some(strategy_of(&source, z, &s)?),
        None => None,
    };
    let log_columns = match f.logger.as_ref().and_then(|l| l.columns.as_deref()) {
        Some(spec) => Some(
            crate::io::log_csv::ColumnMap::parse(spec).map_err(|e| match e {
                ModelError::Parameter { message, .. } => {
                    ModelError::invalid(&source, "logger.columns", message)
                }
                other => other,
            })?,
        ),
        None => None,
    };
    Ok(LoadedScenario {
        name: f.name.unwrap_or_else(|| source.clone()),
        scenario: s,
        strategy,
        torque_given: f.braking_torque_nm.is_some(),
        log_columns,
    })
}

/// The schema version first, so that a newer file gets the right message.
fn check_version(source: &str, text: &str) -> Result<(), ModelError> {
    #[derive(Deserialize)]
    struct Version {
        schema_version: Option<toml::Value>,
    }
    let v: Version = toml::from_str(text)
        .map_err(|e| ModelError::invalid(source, "TOML", e.to_string().trim_end().to_string()))?;
    match v.schema_version.as_ref().and_then(|x| x.as_integer()) {
        Some(n) if n == SCHEMA_VERSION as i64 => Ok(()),
        Some(n) => Err(ModelError::invalid(
            source,
            "schema_version",
            format!("this ecolap reads schema version {SCHEMA_VERSION}, the file has {n}"),
        )),
        None => Err(ModelError::invalid(
            source,
            "schema_version",
            format!("missing or not an integer (expected schema_version = {SCHEMA_VERSION})"),
        )),
    }
}

/// The vehicle: a file beside the scenario, an inline table, or the embedded car.
fn apply_vehicle(
    f: &ScenarioFile,
    dir: &Path,
    source: &str,
    s: &mut Scenario,
) -> Result<(), ModelError> {
    match (&f.vehicle, &f.vehicle_inline) {
        (Some(_), Some(_)) => Err(ModelError::invalid(
            source,
            "vehicle",
            "give either `vehicle` (a file) or `[vehicle_inline]`, not both",
        )),
        (Some(p), None) => {
            let p = dir.join(p);
            let name = p.display().to_string();
            let v = Vehicle::from_toml(&name, &read_text(&p)?)?;
            s.set_vehicle(v)
                .map_err(|e| ModelError::invalid(&name, "motor", e.to_string()))
        }
        (None, Some(v)) => {
            let name = format!("{source}: vehicle_inline");
            let v = v.resolve().map_err(|problems| ModelError::Fields {
                source_name: name.clone(),
                problems,
            })?;
            s.set_vehicle(v)
                .map_err(|e| ModelError::invalid(&name, "motor", e.to_string()))
        }
        (None, None) => Ok(()),
    }
}

impl LimitsFile {
    /// The limits with the defaults for what the file leaves out, each checked.
    fn resolve(&self, source: &str) -> Result<Limits, ModelError> {
        let d = Limits::default();
        let lim = Limits {
            lap_time_max_s: self.lap_time_max_s.unwrap_or(d.lap_time_max_s),
            distance_tolerance_m: self.distance_tolerance_m.unwrap_or(d.distance_tolerance_m),
            segment_m: self.segment_m.unwrap_or(d.segment_m),
            brake_zone_m: self.brake_zone_m.unwrap_or(d.brake_zone_m),
            start_drive_segments: self.start_drive_segments.unwrap_or(d.start_drive_segments),
        };
        for (field, v) in [
            ("limits.lap_time_max_s", lim.lap_time_max_s),
            ("limits.segment_m", lim.segment_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::invalid(
                    source,
                    field,
                    format!("expected a positive number, found {v}"),
                ));
            }
        }
        for (field, v) in [
            ("limits.distance_tolerance_m", lim.distance_tolerance_m),
            ("limits.brake_zone_m", lim.brake_zone_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::invalid(
                    source,
                    field,
                    format!("expected a number ≥ 0, found {v}"),
                ));
            }
        }
        Ok(lim)
    }
}

/// The race, the drivability rules and the weather, each checked.
fn apply_race_rules(f: &ScenarioFile, source: &str, s: &mut Scenario) -> Result<(), ModelError> {
    // A parameter error of a table names the table's field in the file.
    let in_table = |table: &'static str| {
        move |e: ModelError| match e {
            ModelError::Parameter { field, message } => {
                ModelError::invalid(source, format!("{table}.{field}"), message)
            }
            other => other,
        }
    };
    if let Some(r) = &f.race {
        let d = Race::default();
        s.race = Race {
            laps: r.laps.unwrap_or(d.laps),
            stops_m: r.stops_m.clone().unwrap_or(d.stops_m),
            stop_dwell_s: r.stop_dwell_s.unwrap_or(d.stop_dwell_s),
            time_max_s: r.time_max_s.or(d.time_max_s),
        };
        s.validate_race(source)?;
    }
    if let Some(d) = &f.drivability {
        let def = Drivability::default();
        s.drivability = Drivability {
            time_margin_s: d.time_margin_s.unwrap_or(def.time_margin_s),
            min_action_m: d.min_action_m.unwrap_or(def.min_action_m),
            max_pulses_per_lap: d.max_pulses_per_lap.or(def.max_pulses_per_lap),
        };
        s.drivability.validate().map_err(in_table("drivability"))?;
    }
    if let Some(w) = &f.weather {
        w.validate().map_err(in_table("weather"))?;
        s.weather = *w;
    }
    Ok(())
}

/// The file's strategy as actions, one per segment of the scenario's race.
fn strategy_of(source: &str, z: &[i8], s: &Scenario) -> Result<Vec<Action>, ModelError> {
    let actions = Action::list_from_values(z).map_err(|b| {
        ModelError::invalid(
            source,
            format!("strategy, element {}", b.index),
            b.to_string(),
        )
    })?;
    if z.len() != s.segment_count() {
        return Err(ModelError::invalid(
            source,
            "strategy",
            format!(
                "has {} values, {} lap(s) of the track need {} (one per {} m of every lap)",
                z.len(),
                s.race.laps,
                s.segment_count(),
                s.limits.segment_m
            ),
        ));
    }
    Ok(actions)
}

/// Writes a self-contained scenario (vehicle inline, built-in or given track name,
/// torque, strategy, limits, and the team's logger's column map if given)
/// atomically: a temporary file, then a rename.
pub fn save(
    path: &Path,
    name: &str,
    scenario: &Scenario,
    track: &str,
    strategy: Option<&[Action]>,
    logger: Option<&crate::io::log_csv::ColumnMap>,
) -> Result<(), ModelError> {
    let l = scenario.limits;
    let f = ScenarioFile {
        schema_version: SCHEMA_VERSION,
        name: Some(name.to_string()),
        vehicle: None,
        vehicle_inline: Some(VehicleFile::from(scenario.vehicle.clone())),
        powertrain_dir: match &scenario.powertrain_origin {
            PowertrainOrigin::Maps { dir } => Some(PathBuf::from(dir)),
            _ => None,
        },
        track: Some(track.to_string()),
        braking_torque_nm: Some(scenario.braking_torque.values_nm().to_vec()),
        strategy: strategy.map(|z| z.iter().map(|a| a.z()).collect()),
        limits: Some(LimitsFile {
            lap_time_max_s: Some(l.lap_time_max_s),
            distance_tolerance_m: Some(l.distance_tolerance_m),
            segment_m: Some(l.segment_m),
            brake_zone_m: Some(l.brake_zone_m),
            start_drive_segments: Some(l.start_drive_segments),
        }),
        race: Some(RaceFile {
            laps: Some(scenario.race.laps),
            stops_m: Some(scenario.race.stops_m.clone()),
            stop_dwell_s: Some(scenario.race.stop_dwell_s),
            time_max_s: scenario.race.time_max_s,
        }),
        drivability: Some(DrivabilityFile {
            time_margin_s: Some(scenario.drivability.time_margin_s),
            min_action_m: Some(scenario.drivability.min_action_m),
            max_pulses_per_lap: scenario.drivability.max_pulses_per_lap,
        }),
        weather: Some(scenario.weather),
        // The logger's format is the team's, not the scenario's physics: kept
        // as it was given.
        logger: logger.map(|m| LoggerFile {
            columns: Some(m.spec()),
        }),
    };
    let text = toml::to_string_pretty(&f)
        .map_err(|e| ModelError::invalid(&path.display().to_string(), "TOML", e.to_string()))?;
    super::atomic::write_atomic(path, text.as_bytes()).map_err(|e| ModelError::Io {
        path: e.path,
        source: e.source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file in a directory of its own, so that tests running in parallel never
    /// see each other's temporary files.
    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ecolap-scenario-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    #[test]
    fn save_and_load_round_trip() {
        let mut s = Scenario::default_embedded();
        s.vehicle.mass_kg = 180.0;
        s.limits.lap_time_max_s = 330.0;
        let z = vec![Action::Drive; s.segment_count()];
        let p = tmp("round.toml");
        let map = crate::io::log_csv::ColumnMap::parse("time=1,distance_m=3").unwrap();
        save(&p, "test", &s, "assen_eco", Some(&z), Some(&map)).unwrap();
        let l = load(&p).unwrap();
        assert_eq!(l.log_columns.as_ref(), Some(&map));
        assert_eq!(l.scenario.vehicle.mass_kg, 180.0);
        assert_eq!(l.scenario.limits.lap_time_max_s, 330.0);
        assert_eq!(l.strategy.as_deref(), Some(&z[..]));
        assert_eq!(
            l.scenario.braking_torque.values_nm(),
            s.braking_torque.values_nm()
        );
        let temporaries = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .contains(".tmp")
            })
            .count();
        assert_eq!(temporaries, 0, "no temporary file left");
    }

    #[test]
    fn versions_and_fields_are_checked() {
        let p = tmp("v2.toml");
        std::fs::write(&p, "schema_version = 2\n").unwrap();
        assert!(
            load(&p)
                .unwrap_err()
                .to_string()
                .contains("schema version 1, the file has 2")
        );
        std::fs::write(&p, "name = \"x\"\n").unwrap();
        assert!(load(&p).unwrap_err().to_string().contains("schema_version"));
        std::fs::write(&p, "schema_version = 1\nmass = 3\n").unwrap();
        assert!(
            load(&p)
                .unwrap_err()
                .to_string()
                .contains("unknown field `mass`")
        );
        std::fs::write(&p, "schema_version = 1\nstrategy = [1, 2]\n").unwrap();
        assert!(load(&p).unwrap_err().to_string().contains("element 1"));
        std::fs::write(&p, "schema_version = 1\ntrack = \"nowhere.csv\"\n").unwrap();
        assert!(load(&p).is_err());
    }

    #[test]
    fn race_table_round_trips_and_is_checked() {
        let mut s = Scenario::default_embedded();
        s.race = Race {
            laps: 3,
            stops_m: vec![800.0, 1600.0],
            stop_dwell_s: 4.0,
            time_max_s: Some(1000.0),
        };
        let p = tmp("race.toml");
        save(&p, "race", &s, "assen_eco", None, None).unwrap();
        let l = load(&p).unwrap();
        assert_eq!(l.scenario.race, s.race);
        assert_eq!(l.scenario.segment_count(), 3 * 232);
        assert_eq!(l.scenario.race_time_max_s(), 1000.0);

        let bad = |race: &str| {
            std::fs::write(&p, format!("schema_version = 1\n[race]\n{race}\n")).unwrap();
            load(&p).unwrap_err().to_string()
        };
        let e = bad("laps = 0");
        assert!(e.contains("race.laps") && e.contains("1 to 30"), "{e}");
        let e = bad("stops_m = [1205.0]");
        assert!(
            e.contains("race.stops_m[0]") && e.contains("1200 or 1210"),
            "{e}"
        );
        let e = bad("stops_m = [3000.0]");
        assert!(e.contains("inside the lap"), "{e}");
        let e = bad("stops_m = [1200.0, 1250.0]");
        assert!(
            e.contains("race.stops_m[1]") && e.contains("at least"),
            "{e}"
        );
        let e = bad("stops_m = [2250.0]");
        assert!(e.contains("before the lap line"), "{e}");
        let e = bad("stop_dwell_s = -1.0");
        assert!(e.contains("race.stop_dwell_s"), "{e}");
        let e = bad("time_max_s = 0.0");
        assert!(e.contains("race.time_max_s"), "{e}");
        let e = bad("pit_stops = 2");
        assert!(e.contains("unknown field `pit_stops`"), "{e}");
        // A strategy for one lap does not fit a race of two.
        std::fs::write(
            &p,
            format!(
                "schema_version = 1\nstrategy = [{}]\n[race]\nlaps = 2\n",
                vec!["1"; 232].join(", ")
            ),
        )
        .unwrap();
        let e = load(&p).unwrap_err().to_string();
        assert!(e.contains("2 lap(s)") && e.contains("464"), "{e}");
    }
}
