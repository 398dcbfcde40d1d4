//! Scenario files (TOML, schema version 1): a team's car, track, torque function,
//! strategy and limits in one file that every command reads with `--scenario`.
//!
//! ```toml
//! schema_version = 1
//! name = "SZEmission at Assen, 2 laps of testing"
//! vehicle = "szemission.toml"          # a vehicle file, relative to this file …
//! # [vehicle_inline] …                  # … or the vehicle's fields inline
//! powertrain_dir = "powertrain/"       # optional: motor_map.csv, generator_map.csv, envelope.csv
//! track = "assen_eco"                  # a built-in name or a track CSV (relative path)
//! braking_torque_nm = [-12.5, …]       # optional, 13 values
//! strategy = [1, 1, 1, 1, 0, …]        # optional, one per 10 m
//! [limits]                             # optional, each field optional
//! lap_time_max_s = 342.0
//! ```
//! Unknown fields and unknown schema versions are refused with the field's name.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::ModelError;
use super::input::read_text;
use super::powertrain::Powertrain;
use super::scenario::{BrakingTorque, Limits, Scenario};
use super::track::Track;
use super::vehicle::Vehicle;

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
struct ScenarioFile {
    schema_version: u32,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    vehicle: Option<PathBuf>,
    #[serde(default)]
    vehicle_inline: Option<Vehicle>,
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
}

/// A loaded scenario file: the scenario and the strategy it carries, if any.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub name: String,
    pub scenario: Scenario,
    pub strategy: Option<Vec<i8>>,
}

/// Reads a scenario file; relative paths inside it are relative to its folder.
pub fn load(path: &Path) -> Result<LoadedScenario, ModelError> {
    let text = read_text(path)?;
    let source = path.display().to_string();
    // The version first, so that a newer file gets the right message.
    #[derive(Deserialize)]
    struct Version {
        schema_version: Option<toml::Value>,
    }
    let v: Version = toml::from_str(&text)
        .map_err(|e| ModelError::invalid(&source, "TOML", e.to_string().trim_end().to_string()))?;
    match v.schema_version.as_ref().and_then(|x| x.as_integer()) {
        Some(n) if n == SCHEMA_VERSION as i64 => {}
        Some(n) => {
            return Err(ModelError::invalid(
                &source,
                "schema_version",
                format!("this ecolap reads schema version {SCHEMA_VERSION}, the file has {n}"),
            ));
        }
        None => {
            return Err(ModelError::invalid(
                &source,
                "schema_version",
                format!("missing or not an integer (expected schema_version = {SCHEMA_VERSION})"),
            ));
        }
    }
    let f: ScenarioFile = toml::from_str(&text)
        .map_err(|e| ModelError::invalid(&source, "TOML", e.to_string().trim_end().to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut s = Scenario::default_embedded();
    match (&f.vehicle, &f.vehicle_inline) {
        (Some(_), Some(_)) => {
            return Err(ModelError::invalid(
                &source,
                "vehicle",
                "give either `vehicle` (a file) or `[vehicle_inline]`, not both",
            ));
        }
        (Some(p), None) => {
            let p = dir.join(p);
            s.vehicle = Vehicle::from_toml(&p.display().to_string(), &read_text(&p)?)?;
        }
        (None, Some(v)) => {
            v.validate(&format!("{source}: vehicle_inline"))?;
            s.vehicle = v.clone();
        }
        (None, None) => {}
    }
    if let Some(d) = &f.powertrain_dir {
        s.powertrain = Powertrain::from_dir(&dir.join(d))?;
    }
    if let Some(t) = &f.track {
        s.track = match Track::builtin(t) {
            Some(r) => r?,
            None => Track::load(&dir.join(t).display().to_string())?,
        };
    }
    if let Some(t) = &f.braking_torque_nm {
        s.braking_torque = BrakingTorque::new(t)
            .map_err(|e| ModelError::invalid(&source, "braking_torque_nm", e.to_string()))?;
    }
    if let Some(l) = &f.limits {
        let d = Limits::default();
        let lim = Limits {
            lap_time_max_s: l.lap_time_max_s.unwrap_or(d.lap_time_max_s),
            distance_tolerance_m: l.distance_tolerance_m.unwrap_or(d.distance_tolerance_m),
            segment_m: l.segment_m.unwrap_or(d.segment_m),
            brake_zone_m: l.brake_zone_m.unwrap_or(d.brake_zone_m),
            start_drive_segments: l.start_drive_segments.unwrap_or(d.start_drive_segments),
        };
        for (field, v) in [
            ("limits.lap_time_max_s", lim.lap_time_max_s),
            ("limits.segment_m", lim.segment_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::invalid(
                    &source,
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
                    &source,
                    field,
                    format!("expected a number ≥ 0, found {v}"),
                ));
            }
        }
        s.limits = lim;
    }
    if let Some(z) = &f.strategy {
        if let Some((i, v)) = z.iter().enumerate().find(|(_, v)| !(-1..=1).contains(*v)) {
            return Err(ModelError::invalid(
                &source,
                format!("strategy, element {i}"),
                format!("expected -1, 0 or 1, found {v}"),
            ));
        }
        if z.len() != s.segment_count() {
            return Err(ModelError::invalid(
                &source,
                "strategy",
                format!(
                    "has {} values, the track needs {}",
                    z.len(),
                    s.segment_count()
                ),
            ));
        }
    }
    Ok(LoadedScenario {
        name: f.name.unwrap_or_else(|| source.clone()),
        scenario: s,
        strategy: f.strategy,
    })
}

/// Writes a self-contained scenario (vehicle inline, built-in or given track name,
/// torque, strategy, limits) atomically: a temporary file, then a rename.
pub fn save(
    path: &Path,
    name: &str,
    scenario: &Scenario,
    track: &str,
    strategy: Option<&[i8]>,
) -> Result<(), ModelError> {
    let l = scenario.limits;
    let f = ScenarioFile {
        schema_version: SCHEMA_VERSION,
        name: Some(name.to_string()),
        vehicle: None,
        vehicle_inline: Some(scenario.vehicle.clone()),
        powertrain_dir: None,
        track: Some(track.to_string()),
        braking_torque_nm: Some(scenario.braking_torque.values_nm().to_vec()),
        strategy: strategy.map(<[i8]>::to_vec),
        limits: Some(LimitsFile {
            lap_time_max_s: Some(l.lap_time_max_s),
            distance_tolerance_m: Some(l.distance_tolerance_m),
            segment_m: Some(l.segment_m),
            brake_zone_m: Some(l.brake_zone_m),
            start_drive_segments: Some(l.start_drive_segments),
        }),
    };
    let text = toml::to_string_pretty(&f)
        .map_err(|e| ModelError::invalid(&path.display().to_string(), "TOML", e.to_string()))?;
    let tmp = path.with_extension("toml.tmp");
    let io = |source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ecolap-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    #[test]
    fn save_and_load_round_trip() {
        let mut s = Scenario::default_embedded();
        s.vehicle.mass_kg = 180.0;
        s.limits.lap_time_max_s = 330.0;
        let z: Vec<i8> = vec![1; s.segment_count()];
        let p = tmp("round.toml");
        save(&p, "test", &s, "assen_eco", Some(&z)).unwrap();
        let l = load(&p).unwrap();
        assert_eq!(l.scenario.vehicle.mass_kg, 180.0);
        assert_eq!(l.scenario.limits.lap_time_max_s, 330.0);
        assert_eq!(l.strategy.as_deref(), Some(&z[..]));
        assert_eq!(
            l.scenario.braking_torque.values_nm(),
            s.braking_torque.values_nm()
        );
        assert!(!p.with_extension("toml.tmp").exists());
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
}
