//! The app's editable settings (persisted between runs) and the results derived
//! from them (recomputed on every edit: a lap and a braking run take ~40 µs).

use serde::{Deserialize, Serialize};

use super::SessionError;
use crate::model::Scenario;
use crate::model::scenario::BrakingTorque;
use crate::model::{Action, Drivability, Race, Weather};
use crate::opt::heuristic::best_pulse_and_glide;
use crate::sim::drivable;
use crate::sim::{
    BrakeMode, BrakingSetup, BrakingSummary, Course, LapSummary, TracePoint, Verdict,
    simulate_braking, simulate_lap, verdict,
};

/// Which tab the central area shows beside the 3D view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tab {
    Braking,
    Efficiency,
    Strategy,
    Optimizer,
    Sensitivity,
    TradeOff,
    Race,
}

impl Tab {
    pub const ALL: [Tab; 7] = [
        Tab::Braking,
        Tab::Efficiency,
        Tab::Strategy,
        Tab::Optimizer,
        Tab::Sensitivity,
        Tab::TradeOff,
        Tab::Race,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Tab::Braking => "Braking torque",
            Tab::Efficiency => "Efficiency map",
            Tab::Strategy => "Strategy",
            Tab::Optimizer => "Optimizer",
            Tab::Sensitivity => "Sensitivity",
            Tab::TradeOff => "Trade-off",
            Tab::Race => "Race day",
        }
    }
}

/// The car's physical parameters as the Car section edits them. Each road-load
/// term is edited in the form the vehicle gives it (Crr or A, Cd·A or C); the
/// motor's resistance and the gear ratio rebuild a datasheet powertrain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CarSettings {
    pub a_n: f64,
    pub rolling_coefficient: f64,
    pub b_n_per_mps: f64,
    pub c_n_per_mps2: f64,
    pub drag_area_m2: f64,
    pub wheel_radius_m: f64,
    pub gear_ratio: f64,
    pub motor_resistance_ohm: f64,
}

impl Default for CarSettings {
    fn default() -> Self {
        Self::of(&Scenario::default_embedded().vehicle)
    }
}

impl CarSettings {
    /// The parameters of `v` (a form it does not use shows its equivalent).
    pub fn of(v: &crate::model::Vehicle) -> Self {
        let r = &v.resistance;
        let mg = v.mass_kg * crate::units::GRAVITY_MPS2;
        Self {
            a_n: r.a_n,
            rolling_coefficient: r.rolling_coefficient.unwrap_or(r.a_n / mg),
            b_n_per_mps: r.b_n_per_mps,
            c_n_per_mps2: r.c_n_per_mps2,
            drag_area_m2: r
                .drag
                .map_or(2.0 * r.c_n_per_mps2 / r.air_density_kg_per_m3, |d| {
                    d.area_m2()
                }),
            wheel_radius_m: v.wheel_radius_m,
            gear_ratio: v.gear_ratio,
            motor_resistance_ohm: match v.drive {
                Some(crate::model::motor::DriveSpec::Motor(m)) => m.terminal_resistance_ohm,
                _ => 0.0,
            },
        }
    }

    /// Applies the parameters to `s`'s vehicle, each road-load term in its own
    /// form, and rebuilds a datasheet powertrain whose motor or gear changed.
    fn apply(&self, s: &mut Scenario) {
        use crate::model::motor::DriveSpec;
        use crate::model::resistance::Drag;
        let v = &mut s.vehicle;
        let r = &mut v.resistance;
        if r.rolling_coefficient.is_some() {
            r.rolling_coefficient = Some(self.rolling_coefficient.max(0.0));
        } else {
            r.a_n = self.a_n.max(0.0);
        }
        r.b_n_per_mps = self.b_n_per_mps.max(0.0);
        if r.drag.is_some() {
            r.drag = Some(Drag::Area {
                drag_area_m2: self.drag_area_m2.max(0.0),
            });
        } else {
            r.c_n_per_mps2 = self.c_n_per_mps2.max(0.0);
        }
        if self.wheel_radius_m > 0.0 {
            v.wheel_radius_m = self.wheel_radius_m;
        }
        let before = (v.gear_ratio, v.drive);
        if self.gear_ratio > 0.0 {
            v.gear_ratio = self.gear_ratio;
        }
        if let Some(DriveSpec::Motor(m)) = &mut v.drive {
            m.terminal_resistance_ohm = self.motor_resistance_ohm.max(0.0);
        }
        if v.drive.is_some()
            && (v.gear_ratio, v.drive) != before
            && let Some(Ok(pt)) = v.drive_powertrain()
        {
            s.powertrain = pt;
        }
    }
}

/// What the user edits; saved with eframe's storage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub mass_kg: f64,
    pub resistance_ratio: f64,
    /// The car's physical parameters (the Car section).
    pub car: CarSettings,
    pub lap_time_limit_s: f64,
    pub regen: bool,
    pub track: String,
    pub torque_nm: Vec<f64>,
    pub strategy: Vec<Action>,
    pub tab: Tab,
    pub exaggeration: f32,
    pub color_by_speed: bool,
    pub follow_car: bool,
    pub yaw_deg: f32,
    pub pitch_deg: f32,
    pub distance_m: f32,
    /// Orbit pan of the look-at point, m east and north.
    pub pan_east_m: f32,
    pub pan_north_m: f32,
    pub playback_speed: f32,
    /// Scenario file for Save/Open.
    pub scenario_path: String,
    /// The scenario file last opened (its car, powertrain and track come back at
    /// the next start); empty: the embedded default.
    pub base_scenario: String,
    /// Track file for Open track (GPX or CSV).
    pub track_path: String,
    /// Energies shown in Wh rather than J.
    pub energy_in_wh: bool,
    /// The folder exports go to.
    pub export_folder: String,
    /// What the Trade-off tab sweeps.
    pub trade_off_param: crate::opt::whatif::Param,
    /// Logger CSV for Open log.
    pub log_path: String,
    /// Race: laps, mandatory stop lines (m, comma-separated as typed), dwell time.
    pub laps: usize,
    pub stops_text: String,
    pub stop_dwell_s: f64,
    /// Whether every edit of the scenario brings its DP optimum (on by default).
    pub follow_optimum: bool,
    /// Drivability of the plans the optimisers make ([`Drivability`]): margin under
    /// the time limit (s), minimum action (m), drive pulses per lap (None: no cap).
    pub time_margin_s: f64,
    pub min_action_m: f64,
    pub max_pulses_per_lap: Option<usize>,
    /// The wind ([`Weather`]): speed, m/s, and where it blows from, degrees
    /// clockwise from north.
    pub wind_mps: f64,
    pub wind_from_deg: f64,
}

impl Default for Settings {
    fn default() -> Self {
        let s = Scenario::default_embedded();
        let strategy =
            best_pulse_and_glide(&s, &Course::new(&s), BrakeMode::Regenerative).into_actions();
        Self {
            mass_kg: s.vehicle.mass_kg,
            resistance_ratio: s.vehicle.resistance.ratio,
            car: CarSettings::of(&s.vehicle),
            lap_time_limit_s: s.limits.lap_time_max_s,
            regen: true,
            track: s.track.name.clone(),
            torque_nm: s.braking_torque.values_nm().to_vec(),
            strategy,
            tab: Tab::Braking,
            exaggeration: 20.0,
            color_by_speed: false,
            follow_car: false,
            yaw_deg: -120.0,
            pitch_deg: 34.0,
            distance_m: 1150.0,
            pan_east_m: 0.0,
            pan_north_m: 0.0,
            playback_speed: 10.0,
            scenario_path: "ecolap-scenario.toml".into(),
            base_scenario: String::new(),
            track_path: "my-track.gpx".into(),
            energy_in_wh: false,
            export_folder: "ecolap-export".into(),
            trade_off_param: crate::opt::whatif::Param::LapTimeS,
            log_path: "ecolap-log.csv".into(),
            laps: 1,
            stops_text: String::new(),
            stop_dwell_s: 0.0,
            follow_optimum: true,
            time_margin_s: s.drivability.time_margin_s,
            min_action_m: s.drivability.min_action_m,
            max_pulses_per_lap: s.drivability.max_pulses_per_lap,
            wind_mps: s.weather.wind_speed_mps,
            wind_from_deg: s.weather.wind_from_deg,
        }
    }
}

/// The scenario and runs for the current settings.
pub struct Results {
    pub scenario: Scenario,
    pub course: Course,
    pub braking: BrakingSummary,
    pub braking_trace: Vec<TracePoint>,
    pub lap: LapSummary,
    pub lap_trace: Vec<TracePoint>,
    /// The rules the strategy and its run broke ([`crate::sim::rules::verdict`]).
    pub verdict: Verdict,
    /// How drivable the strategy is ([`crate::sim::drivable::check`]).
    pub drivability: drivable::Report,
    /// Wall time of the last re-simulation (lap + braking), s.
    pub resim_s: f64,
}

impl Settings {
    /// The scenario these settings describe (invalid edits are clamped by the widgets).
    pub fn scenario(&self, base: &Scenario) -> Scenario {
        let mut s = base.clone();
        s.vehicle.mass_kg = self.mass_kg.max(1.0);
        s.vehicle.resistance.ratio = self.resistance_ratio.max(0.0);
        self.car.apply(&mut s);
        s.limits.lap_time_max_s = self.lap_time_limit_s.max(1.0);
        if let Ok(t) = BrakingTorque::new(&self.torque_nm) {
            s.braking_torque = t;
        }
        let d = self.drivability();
        if d.validate().is_ok() {
            s.drivability = d;
        }
        let w = self.weather(base.weather);
        if w.validate().is_ok() {
            s.weather = w;
        }
        // A rolling coefficient follows the mass, a drag area the air.
        s.refresh_road_load();
        s
    }

    /// An energy as the settings show it: "35423 J" or "9.840 Wh".
    pub fn energy(&self, energy_j: f64) -> String {
        if self.energy_in_wh {
            format!("{:.3} Wh", energy_j / 3600.0)
        } else {
            format!("{energy_j:.0} J")
        }
    }

    /// The wind these settings describe, in `base`'s air (temperature, pressure).
    pub fn weather(&self, base: Weather) -> Weather {
        Weather {
            wind_speed_mps: self.wind_mps,
            wind_from_deg: self.wind_from_deg,
            ..base
        }
    }

    /// The drivability the fields describe.
    pub fn drivability(&self) -> Drivability {
        Drivability {
            time_margin_s: self.time_margin_s,
            min_action_m: self.min_action_m,
            max_pulses_per_lap: self.max_pulses_per_lap,
        }
    }

    /// Takes the drivability fields from `d`.
    pub fn set_drivability(&mut self, d: Drivability) {
        self.time_margin_s = d.time_margin_s;
        self.min_action_m = d.min_action_m;
        self.max_pulses_per_lap = d.max_pulses_per_lap;
    }

    /// The race the race fields describe, checked against the track and limits.
    pub fn race(&self, base: &Scenario) -> Result<Race, SessionError> {
        let mut stops_m = Vec::new();
        for (i, t) in self
            .stops_text
            .split([',', ' ', ';'])
            .filter(|t| !t.trim().is_empty())
            .enumerate()
        {
            stops_m.push(
                t.trim()
                    .parse::<f64>()
                    .map_err(|_| SessionError::StopNotANumber {
                        index: i + 1,
                        text: t.trim().to_string(),
                    })?,
            );
        }
        let race = Race {
            laps: self.laps,
            stops_m,
            stop_dwell_s: self.stop_dwell_s,
            // A race-time limit comes only from a scenario file; it holds while the
            // laps stay as they were, then the limit is laps × the lap-time limit.
            time_max_s: base.race.time_max_s.filter(|_| self.laps == base.race.laps),
        };
        race.validate(base.track.length_m(), base.track.closed, &base.limits)?;
        Ok(race)
    }

    pub fn brake_mode(&self) -> BrakeMode {
        BrakeMode::with_regen(self.regen)
    }
}

impl Results {
    /// Runs the braking manoeuvre and the lap for the settings.
    pub fn compute(settings: &Settings, base: &Scenario, course: Option<Course>) -> Self {
        let t0 = std::time::Instant::now();
        let scenario = settings.scenario(base);
        let course = course.unwrap_or_else(|| Course::new(&scenario));
        let mut braking_trace = Vec::new();
        let braking = simulate_braking(
            &scenario,
            BrakingSetup::paper(&scenario),
            Some(&mut braking_trace),
        );
        let mut lap_trace = Vec::new();
        let lap = simulate_lap(
            &scenario,
            &course,
            &settings.strategy,
            settings.brake_mode(),
            Some(&mut lap_trace),
        );
        let verdict = verdict(&scenario, &settings.strategy, &lap);
        let drivability = drivable::check(&scenario, &settings.strategy, &lap);
        Self {
            scenario,
            course,
            braking,
            braking_trace,
            lap,
            lap_trace,
            verdict,
            drivability,
            resim_s: t0.elapsed().as_secs_f64(),
        }
    }
}
