//! The app's session with no UI in it: the settings the user edits, the scenario
//! they describe, the runs derived from them, the optimiser job on the worker
//! thread and the messages for the user. Every action of the app (set the track,
//! apply the race, re-simulate, open or save a scenario, start a job and apply its
//! outcome) is a method here, so tests drive the session directly, and the egui
//! shell in `app` only draws it and forwards clicks.

pub mod baseline;
pub mod error;
pub mod figures;
pub mod history;
pub mod jobs;
pub mod live;
pub mod logged;
pub mod race;
pub mod robustness;
pub mod state;
pub mod worker;

use std::path::Path;
use std::sync::Arc;

use crate::model::{Action, Scenario, Track};
use crate::opt::heuristic::best_pulse_and_glide;
use crate::opt::price::Price;
use crate::opt::sensitivity::Case;
use crate::sim::Course;
use baseline::{Baseline, Difference, Figures};
pub use error::SessionError;
use error::builtin_list;
use live::{BrakingOptimum, Live};
use state::{Results, Settings};
use worker::{Job, JobKind};

/// How many messages the log keeps.
pub const MESSAGE_LOG_LEN: usize = 200;

/// The session: settings, scenario, results, the running job and the last message.
pub struct Session {
    pub settings: Settings,
    /// The scenario the settings edit (track, race and powertrain come from here).
    base: Scenario,
    pub results: Results,
    pub job: Option<Job>,
    /// What the last action did, for the status line.
    pub message: String,
    /// Every message so far, newest first (at most [`MESSAGE_LOG_LEN`]).
    pub messages: std::collections::VecDeque<String>,
    pub sensitivity: Vec<Case>,
    /// Playback position along the race, m.
    pub playback_s_m: f64,
    /// Set when the results changed, so a view can re-colour its lap; taken by it.
    pub trace_changed: bool,
    /// The optimum that follows the edits ([`live`]).
    live: Live,
    /// The braking optimum of the vehicle on screen, once computed.
    pub braking_optimum: Option<BrakingOptimum>,
    /// The pinned baseline, if any.
    pub baseline: Option<Baseline>,
    /// The last legal result shown, kept while an edit's optimum is on its way.
    last_legal: Option<figures::PanelFigures>,
    /// Undo and redo of scenario edits.
    history: history::History,
    /// True while undo or redo applies settings (they are not a new edit).
    restoring: bool,
    /// An opened log, drawn over the plan ([`logged`]).
    pub logged: Option<logged::LoggedRun>,
    /// Called when a worker has a message (the app asks for a repaint).
    wake: Arc<dyn Fn() + Send + Sync>,
    /// The settings as the session last saw them: what differs is a user's edit.
    seen: Settings,
    /// Whether the sensitivity sweep was started once (it runs on first sight).
    sensitivity_started: bool,
    /// The kind of the last job started and the scenario revision it solves.
    job_kind: Option<JobKind>,
    job_rev: u64,
    /// Whether the last strategy job found a legal strategy.
    pub last_feasible: Option<bool>,
    /// The last DP optimum's energy and the revision it is for.
    dp_energy: Option<(u64, f64)>,
    /// The price of drivability of the last optimum, the revision and the
    /// strategy it is for.
    price: Option<(u64, Vec<Action>, Price)>,
    /// The last GA strategy against the DP of the same scenario.
    ga_gap: Option<jobs::GaGap>,
    /// What the last applied result replaced.
    undo: Option<jobs::Undo>,
    /// When the last job started.
    job_started: std::time::Instant,
    /// The scenario the sensitivity cases are for.
    sensitivity_for: Option<Scenario>,
    /// The last trade-off curve and the scenario it is for.
    trade_off: Option<(Scenario, worker::TradeOff)>,
    /// The scenario the running (or last) job solves.
    job_scenario: Option<Scenario>,
    /// The last regen on/off comparison and the revision it is for.
    regen: Option<(u64, crate::opt::regen::RegenComparison)>,
    /// The plan on screen as a driver drives it ([`robustness`]).
    pub robustness: robustness::RobustnessView,
    /// The race followed from telemetry ([`race`]).
    pub race: race::RaceView,
}

impl Session {
    /// A session on the embedded default scenario with the given settings; saved
    /// settings that no longer fit (track, race, strategy length) are repaired.
    pub fn new(mut settings: Settings) -> Self {
        let mut base = Scenario::default_embedded();
        if settings.torque_nm.len() != base.braking_torque.values_nm().len() {
            settings = Settings::default();
        }
        // The car, powertrain and track of the scenario last opened come back
        // with the settings (which keep the edits made since).
        let mut reopened = None;
        if !settings.base_scenario.is_empty() {
            match crate::io::scenario_file::load(Path::new(&settings.base_scenario)) {
                Ok(mut l) => {
                    crate::opt::exact::own_torque_unless_given(&mut l.scenario, l.torque_given);
                    base = l.scenario;
                    reopened = Some(format!("Reopened {}.", settings.base_scenario));
                }
                Err(e) => {
                    reopened = Some(format!(
                        "The last scenario could not be reopened, so the default car is back: {e}"
                    ));
                    settings.base_scenario.clear();
                }
            }
        }
        match Track::builtin(&settings.track) {
            Some(Ok(t)) => base.track = t,
            _ => settings.track = base.track.name.clone(),
        }
        match settings.race(&base) {
            Ok(race) => base.race = race,
            Err(_) => {
                settings.laps = 1;
                settings.stops_text.clear();
                settings.stop_dwell_s = 0.0;
            }
        }
        if settings.strategy.len() != base.segment_count() {
            settings.strategy = pulse_and_glide(&base, &settings);
        }
        let results = Results::compute(&settings, &base, None);
        let live = Live::new(settings.follow_optimum);
        Self {
            seen: settings.clone(),
            settings,
            base,
            results,
            job: None,
            message: reopened.unwrap_or_default(),
            messages: Default::default(),
            sensitivity: Vec::new(),
            playback_s_m: 300.0,
            trace_changed: true,
            live,
            braking_optimum: None,
            baseline: None,
            last_legal: None,
            history: Default::default(),
            restoring: false,
            logged: None,
            wake: Arc::new(|| {}),
            sensitivity_started: false,
            job_kind: None,
            job_rev: 0,
            last_feasible: None,
            dp_energy: None,
            price: None,
            ga_gap: None,
            undo: None,
            job_started: std::time::Instant::now(),
            sensitivity_for: None,
            trade_off: None,
            job_scenario: None,
            regen: None,
            robustness: Default::default(),
            race: Default::default(),
        }
    }

    /// Logs the status message if it is new (the app calls this every frame).
    /// Follows the plan on screen with the robustness section's figures
    /// ([`robustness::RobustnessView::tick`]); how soon to look again.
    /// Starts following a race from telemetry, for the race on screen; the
    /// outcome is said in the message.
    pub fn follow_race(&mut self, source: race::RaceSource) {
        let wake = self.wake.clone();
        let regen = self.settings.regen;
        self.message = match self.race.start(source, &self.results.scenario, regen, wake) {
            Ok(()) => format!(
                "Following {} for the race on screen ({} lap(s))",
                self.race.following.clone().unwrap_or_default(),
                self.results.scenario.race.laps
            ),
            Err(e) => format!("Cannot follow the race: {e}"),
        };
        self.log_message();
    }

    /// Collects the followed race's news; the car on the 3D view goes where the
    /// telemetry puts it. How soon to look again, while it runs.
    pub fn race_tick(&mut self) -> Option<std::time::Duration> {
        let wait = self.race.tick();
        if let Some(p) = &self.race.position
            && self.race.following.is_some()
        {
            self.playback_s_m = p.race_m.clamp(0.0, self.results.scenario.race_length_m());
        }
        wait
    }

    pub fn robustness_tick(&mut self, now: std::time::Instant) -> Option<std::time::Duration> {
        let wake = self.wake.clone();
        self.robustness.tick(
            &self.results.scenario,
            &self.settings.strategy,
            self.settings.regen,
            now,
            &wake,
        )
    }

    pub fn log_message(&mut self) {
        if !self.message.is_empty() && self.messages.front() != Some(&self.message) {
            self.messages.push_front(self.message.clone());
            self.messages.truncate(MESSAGE_LOG_LEN);
        }
    }

    /// The Sensitivity tab was shown: the sweep runs the first time, unless another
    /// job is running.
    pub fn sensitivity_shown(&mut self) {
        let idle = self.job.as_ref().is_none_or(|j| j.finished);
        if !self.sensitivity_started && self.sensitivity.is_empty() && idle {
            self.sensitivity_started = true;
            self.start_job(JobKind::Sensitivity);
        }
    }

    /// What to call when a worker has a message for the session (e.g. a repaint).
    pub fn set_waker(&mut self, wake: Arc<dyn Fn() + Send + Sync>) {
        self.wake = wake;
    }

    /// After the user edited `settings` directly (as the panels do): applies what
    /// changed since the session last saw them, whatever set it. A new track or race
    /// is set up; a new scenario is re-simulated and, with "follow the optimum" on,
    /// optimised (debounced); view settings change nothing. The session's own
    /// actions are never taken for edits.
    pub fn settings_edited(&mut self) {
        // What is on screen before this edit (its steps may re-run the lap twice).
        self.keep_if_legal();
        let before = self.seen.clone();
        let s = &self.settings;
        if (s.laps, &s.stops_text, s.stop_dwell_s)
            != (before.laps, &before.stops_text, before.stop_dwell_s)
        {
            // A refused race is said in the message; the fields show the race that holds.
            let _ = self.apply_race();
        }
        if self.settings.track != before.track {
            let name = self.settings.track.clone();
            if let Err(e) = self.set_track(&name) {
                self.settings.track = before.track.clone();
                self.message = e.to_string();
            }
        }
        self.edited_from(&before);
        if !self.restoring && !before.same_scenario(&self.settings) {
            self.history.record(before, std::time::Instant::now());
        }
    }

    /// Applies the change of the scenario's settings from `before` (see
    /// [`Session::settings_edited`]); the session then has seen them.
    pub(super) fn edited_from(&mut self, before: &Settings) {
        let s = &self.settings;
        let vehicle = s.mass_kg != before.mass_kg
            || s.resistance_ratio != before.resistance_ratio
            || s.car != before.car;
        let scenario = vehicle
            || s.lap_time_limit_s != before.lap_time_limit_s
            || s.regen != before.regen
            || s.torque_nm != before.torque_nm
            || s.drivability() != before.drivability()
            || s.weather(self.base.weather) != before.weather(self.base.weather);
        if scenario || s.strategy != before.strategy {
            self.resimulate();
        }
        if scenario {
            self.scenario_changed(vehicle);
        }
        self.saw();
    }

    /// The settings as they are now are the session's own, not an edit.
    pub(super) fn saw(&mut self) {
        self.seen = self.settings.clone();
    }

    /// Keeps the scenario on screen and its result as the baseline.
    pub fn pin_baseline(&mut self) {
        let s = &self.settings;
        let label = format!(
            "{:.1} kg · resistance {:.2} · lap ≤ {:.0} s · regen {} · {} lap(s){}",
            s.mass_kg,
            s.resistance_ratio,
            s.lap_time_limit_s,
            if s.regen { "on" } else { "off" },
            s.laps,
            if s.stops_text.trim().is_empty() {
                String::new()
            } else {
                format!(" · stops {}", s.stops_text.trim())
            }
        );
        self.baseline = Some(Baseline {
            label,
            scenario: self.results.scenario.clone(),
            strategy: self.settings.strategy.clone(),
            lap: self.results.lap.clone(),
            lap_trace: self.results.lap_trace.clone(),
            optimal: matches!(self.live_state(), live::LiveState::Optimal { .. }),
        });
        self.message = "Pinned as the baseline.".into();
    }

    /// Where the baseline's car is at race time `t_s`, m (the playback clock; by
    /// default the time the car on screen reaches the playback position); None
    /// without a baseline on this track.
    pub fn ghost_s_m(&self, t_s: Option<f64>) -> Option<f64> {
        let b = self.baseline.as_ref()?;
        if b.scenario.track.name != self.results.scenario.track.name {
            return None;
        }
        let t_s = match t_s.filter(|t| t.is_finite()) {
            Some(t) => t,
            None => {
                let trace = &self.results.lap_trace;
                let i = trace.partition_point(|p| p.s_m < self.playback_s_m);
                trace.get(i.min(trace.len().checked_sub(1)?))?.t_s
            }
        };
        let j = b.lap_trace.partition_point(|p| p.t_s < t_s);
        b.lap_trace
            .get(j.min(b.lap_trace.len().checked_sub(1)?))
            .map(|p| p.s_m)
    }

    /// The regen on/off comparison, if it is for the scenario on screen.
    pub fn regen_comparison(&self) -> Option<&crate::opt::regen::RegenComparison> {
        self.regen
            .as_ref()
            .filter(|(rev, _)| *rev == self.live.rev)
            .map(|(_, c)| c)
    }

    /// The result on screen against the baseline, if one is pinned.
    pub fn difference(&self) -> Option<Difference> {
        let b = self.baseline.as_ref()?;
        let now = Figures::of(&self.results.scenario, &self.results.lap);
        Some(Difference::between(&now, &b.figures()))
    }

    /// The scenario the session edits (before the settings are applied to it).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// Switches to another built-in track: a new default strategy for its length;
    /// stops that do not fit it are dropped (and said so).
    pub fn set_track(&mut self, name: &str) -> Result<(), SessionError> {
        self.keep_if_legal();
        let track = match Track::builtin(name) {
            Some(Ok(t)) => t,
            Some(Err(e)) => return Err(e.into()),
            None => {
                return Err(SessionError::UnknownTrack {
                    name: name.to_string(),
                    builtins: builtin_list(),
                });
            }
        };
        self.base.track = track;
        self.settings.track = name.to_string();
        let dropped = self.settings.race(&self.base).err();
        if dropped.is_some() {
            self.settings.stops_text.clear();
            self.base.race.stops_m.clear();
        }
        self.default_strategy();
        self.scenario_changed(false);
        self.message = format!(
            "Track {name}: a pulse-and-glide strategy for its {:.0} m; run the optimizer for a better one.{}",
            self.base.track.length_m(),
            dropped.map_or(String::new(), |e| format!(" Stops dropped ({e})."))
        );
        self.saw();
        Ok(())
    }

    /// Applies the race fields of the settings (laps, stops, dwell): a new default
    /// strategy for a new race; an invalid race is refused, the fields show the race
    /// that holds, and the message says why.
    pub fn apply_race(&mut self) -> Result<(), SessionError> {
        let race = match self.settings.race(&self.base) {
            Ok(race) => race,
            Err(e) => {
                self.message = format!("Race not changed: {e}");
                let r = &self.base.race;
                self.settings.laps = r.laps;
                self.settings.stops_text = stops_text(&r.stops_m);
                self.settings.stop_dwell_s = r.stop_dwell_s;
                self.saw();
                return Err(e);
            }
        };
        if race == self.base.race {
            self.saw();
            return Ok(());
        }
        let same_grid = race.laps == self.base.race.laps && race.stops_m == self.base.race.stops_m;
        self.base.race = race;
        self.scenario_changed(false);
        if same_grid {
            // Only the dwell time changed: the strategy still fits.
            self.resimulate();
        } else {
            self.default_strategy();
            self.message = format!(
                "Race: {} lap(s), {} stop(s) per lap; a pulse-and-glide strategy for it, run the optimizer for a better one.",
                self.base.race.laps,
                self.base.race.stops_m.len()
            );
        }
        self.saw();
        Ok(())
    }

    /// Runs the lap and the braking manoeuvre again for the current settings.
    pub fn resimulate(&mut self) {
        let course = std::mem::replace(&mut self.results.course, Course::new(&self.base));
        self.results = Results::compute(&self.settings, &self.base, Some(course));
        self.trace_changed = true;
        self.compare_log();
    }

    /// A pulse-and-glide strategy for the current track and race, and its runs
    /// (on a new course: the race may have changed).
    fn default_strategy(&mut self) {
        self.settings.strategy = pulse_and_glide(&self.base, &self.settings);
        self.recompute();
    }

    fn recompute(&mut self) {
        self.results = Results::compute(&self.settings, &self.base, None);
        self.playback_s_m = self.playback_s_m.min(self.base.race_length_m());
        self.trace_changed = true;
        self.compare_log();
    }

    /// Saves the scenario (vehicle, torque function, race, strategy, limits).
    pub fn save_scenario(&mut self, path: &Path) -> Result<(), crate::model::ModelError> {
        let scenario = self.settings.scenario(&self.base);
        // The Race day tab's logger columns go with it (a map it cannot read
        // stays out, and the message says so).
        let columns = self.race.form.columns.trim();
        let logger = (!columns.is_empty()).then(|| crate::io::log_csv::ColumnMap::parse(columns));
        let r = crate::io::scenario_file::save(
            path,
            "saved from the ecolap app",
            &scenario,
            &scenario.track.name,
            Some(&self.settings.strategy),
            logger.as_ref().and_then(|m| m.as_ref().ok()),
        );
        self.message = match (&r, &logger) {
            (Ok(()), Some(Err(e))) => format!(
                "Scenario saved to {} without the logger columns ({e})",
                path.display()
            ),
            (Ok(()), _) => format!("Scenario saved to {}", path.display()),
            (Err(e), _) => format!("Not saved: {e}"),
        };
        r
    }

    /// Opens a scenario file and takes it over ([`Session::apply_scenario`]); the
    /// message says what happened.
    pub fn open_scenario(&mut self, path: &Path) {
        let mut l = match crate::io::scenario_file::load(path) {
            Ok(l) => l,
            Err(e) => {
                self.message = format!("Not opened: {e}");
                return;
            }
        };
        // A car with a powertrain of its own brakes by its own optimum.
        let own_torque =
            crate::opt::exact::own_torque_unless_given(&mut l.scenario, l.torque_given);
        if let Err(e) = self.apply_scenario(&l.scenario, l.strategy.clone()) {
            self.message = format!("{}: {e}", path.display());
            return;
        }
        self.settings.base_scenario = path.display().to_string();
        // The team's logger, as the scenario describes it, for the Race day tab.
        if let Some(map) = &l.log_columns {
            self.race.form.columns = map.spec();
        }
        self.message = format!(
            "Opened {} ({}): {}{}.",
            path.display(),
            l.name,
            describe_car(&l.scenario),
            if own_torque {
                "; braking-torque function: this car's own optimum (the file gives none)"
            } else {
                ""
            }
        );
    }

    /// Takes over a scenario whole: vehicle, powertrain, track (built in or from
    /// a file), limits, torque function, race, drivability, weather and (if it
    /// fits) its strategy, else a pulse-and-glide one. A race that does not fit
    /// the track changes nothing.
    pub fn apply_scenario(
        &mut self,
        s: &Scenario,
        strategy: Option<Vec<Action>>,
    ) -> Result<(), SessionError> {
        s.race
            .validate(s.track.length_m(), s.track.closed, &s.limits)
            .map_err(SessionError::RaceDoesNotFit)?;
        self.keep_if_legal();
        self.base = s.clone();
        // The edits so far were of another scenario.
        self.history.clear();
        self.settings.track = s.track.name.clone();
        self.settings.mass_kg = s.vehicle.mass_kg;
        self.settings.resistance_ratio = s.vehicle.resistance.ratio;
        self.settings.car = state::CarSettings::of(&s.vehicle);
        self.settings.lap_time_limit_s = s.limits.lap_time_max_s;
        self.settings.torque_nm = s.braking_torque.values_nm().to_vec();
        self.settings.laps = s.race.laps;
        self.settings.stops_text = stops_text(&s.race.stops_m);
        self.settings.stop_dwell_s = s.race.stop_dwell_s;
        self.settings.set_drivability(s.drivability);
        self.settings.wind_mps = s.weather.wind_speed_mps;
        // The slider's range: the same direction, 0–360°.
        self.settings.wind_from_deg = s.weather.wind_from_deg.rem_euclid(360.0);
        // What the file's car needs from the view and the braking tab is new.
        self.braking_optimum = None;
        self.baseline = None;
        match strategy.filter(|z| z.len() == self.base.segment_count()) {
            Some(z) => {
                self.settings.strategy = z;
                self.recompute();
                // The file's strategy is shown as it is, until the next edit.
                self.scenario_changed(true);
                self.strategy_replaced();
            }
            None => {
                self.default_strategy();
                self.scenario_changed(true);
            }
        }
        self.trace_changed = true;
        self.saw();
        Ok(())
    }

    /// Imports a track file (GPX, or a CSV of latitude/longitude or x/y; see
    /// [`crate::io::import`]) and runs the scenario on it; the message says what
    /// was found, and a file that cannot be used changes nothing.
    pub fn open_track(&mut self, path: &Path) {
        let name = path.file_stem().map_or_else(
            || "imported".to_string(),
            |s| s.to_string_lossy().to_string(),
        );
        let track = match Track::builtin(&name) {
            Some(Ok(t)) => Ok(t),
            _ => {
                let text = std::fs::read_to_string(path);
                // A track CSV in ecolap's own format loads as it is; anything else is imported.
                match text {
                    Ok(t) if t.starts_with("# ecolap track") => {
                        Track::from_csv(&path.display().to_string(), &t)
                    }
                    _ => {
                        crate::io::import::import(path, &name, &Default::default()).map(|i| i.track)
                    }
                }
            }
        };
        let track = match track {
            Ok(t) => t,
            Err(e) => {
                self.message = format!("Track not opened: {e}");
                return;
            }
        };
        let mut s = self.base.clone();
        s.track = track;
        if s.race
            .validate(s.track.length_m(), s.track.closed, &s.limits)
            .is_err()
        {
            s.race.stops_m.clear();
        }
        if let Err(e) = s
            .race
            .validate(s.track.length_m(), s.track.closed, &s.limits)
        {
            s.race = crate::model::Race::default();
            self.message = format!("Race reset to one lap ({e}). ");
        }
        let note = std::mem::take(&mut self.message);
        match self.apply_scenario(&s, None) {
            Ok(()) => {
                self.message = format!(
                    "{note}Track {} from {}: {:.0} m, {}, elevation {:.1}–{:.1} m; a pulse-and-glide plan until the optimum lands.",
                    s.track.name,
                    path.display(),
                    s.track.length_m(),
                    if s.track.closed {
                        "a closed loop"
                    } else {
                        "open"
                    },
                    s.track.elevation_range_m().0,
                    s.track.elevation_range_m().1,
                );
            }
            Err(e) => self.message = format!("Track not used: {e}"),
        }
    }

    /// The title for the window: the car and the track.
    pub fn title(&self) -> String {
        format!(
            "ecolap — {} on {}",
            self.base.vehicle.name, self.base.track.name
        )
    }
}

/// The car and track of a scenario in a line: mass, road load (and where each
/// term comes from) and powertrain.
fn describe_car(s: &Scenario) -> String {
    let r = &s.vehicle.resistance;
    format!(
        "{} at {:.1} kg on {} ({:.0} m); road load A {:.2} N{}, B {:.3} N/(m/s), C {:.4} N/(m/s)²{}; powertrain: {}",
        s.vehicle.name,
        s.vehicle.mass_kg,
        s.track.name,
        s.track.length_m(),
        r.a_n,
        if r.a_follows_mass() {
            " (Crr·m·g: follows the mass)"
        } else {
            ""
        },
        r.b_n_per_mps,
        r.c_n_per_mps2,
        if r.drag.is_some() {
            " (½·ρ·Cd·A)"
        } else {
            ""
        },
        s.powertrain_description()
    )
}

/// The best pulse-and-glide strategy for a scenario and the session's brake mode.
fn pulse_and_glide(base: &Scenario, settings: &Settings) -> Vec<Action> {
    best_pulse_and_glide(base, &Course::new(base), settings.brake_mode()).into_actions()
}

/// Stop distances as the stops field shows them.
pub fn stops_text(stops_m: &[f64]) -> String {
    stops_m
        .iter()
        .map(|d| format!("{d}"))
        .collect::<Vec<_>>()
        .join(", ")
}
