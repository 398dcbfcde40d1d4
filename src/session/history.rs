//! Undo and redo of scenario edits: the settings before each edit, with the
//! view (tab, camera, file fields) left as it is when an edit is undone. Edits
//! within [`COALESCE`] of each other (a slider being dragged) are one step.

use std::time::{Duration, Instant};

use super::Session;
use super::state::Settings;

/// Edits closer together than this are undone as one.
pub const COALESCE: Duration = Duration::from_millis(600);
/// Steps kept.
pub const DEPTH: usize = 100;

/// The undo and redo stacks.
#[derive(Debug, Default)]
pub struct History {
    undo: Vec<Settings>,
    redo: Vec<Settings>,
    last_push: Option<Instant>,
}

impl History {
    /// Whether there is an edit to undo, or one to redo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Forgets every step (the scenario under the settings changed).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Records the settings before an edit.
    pub(super) fn record(&mut self, before: Settings, now: Instant) {
        self.redo.clear();
        let coalesce = self
            .last_push
            .is_some_and(|t| now.duration_since(t) < COALESCE);
        self.last_push = Some(now);
        if coalesce && !self.undo.is_empty() {
            return;
        }
        self.undo.push(before);
        if self.undo.len() > DEPTH {
            self.undo.remove(0);
        }
    }
}

impl Settings {
    /// These settings with `view`'s view fields (tab, camera, playback, the file
    /// fields): what undo restores is the scenario, not where the user looks.
    pub fn with_view_of(&self, view: &Settings) -> Settings {
        Settings {
            tab: view.tab,
            exaggeration: view.exaggeration,
            color_by_speed: view.color_by_speed,
            follow_car: view.follow_car,
            yaw_deg: view.yaw_deg,
            pitch_deg: view.pitch_deg,
            distance_m: view.distance_m,
            pan_east_m: view.pan_east_m,
            pan_north_m: view.pan_north_m,
            playback_speed: view.playback_speed,
            scenario_path: view.scenario_path.clone(),
            log_path: view.log_path.clone(),
            track_path: view.track_path.clone(),
            base_scenario: view.base_scenario.clone(),
            energy_in_wh: view.energy_in_wh,
            export_folder: view.export_folder.clone(),
            trade_off_param: view.trade_off_param,
            ..self.clone()
        }
    }

    /// Whether two settings describe the same scenario (view fields aside).
    pub fn same_scenario(&self, other: &Settings) -> bool {
        self.with_view_of(other) == *other
    }
}

impl Session {
    /// Undoes the last scenario edit (Ctrl+Z); false if there is none.
    pub fn undo_edit(&mut self) -> bool {
        let Some(prev) = self.history.undo.pop() else {
            return false;
        };
        let now = self.settings.clone();
        self.history.redo.push(now.clone());
        self.restore(prev.with_view_of(&now), "Undone");
        true
    }

    /// Redoes the last undone edit (Ctrl+Shift+Z); false if there is none.
    pub fn redo_edit(&mut self) -> bool {
        let Some(next) = self.history.redo.pop() else {
            return false;
        };
        let now = self.settings.clone();
        self.history.undo.push(now.clone());
        self.restore(next.with_view_of(&now), "Redone");
        true
    }

    /// The undo and redo stacks.
    pub fn history(&self) -> &History {
        &self.history
    }

    fn restore(&mut self, settings: Settings, what: &str) {
        self.settings = settings;
        self.restoring = true;
        self.settings_edited();
        self.restoring = false;
        self.message = format!("{what}: {}", self.settings_summary());
    }

    /// A short description of the scenario the settings describe.
    fn settings_summary(&self) -> String {
        let s = &self.settings;
        format!(
            "{:.1} kg, resistance {:.2}, lap ≤ {:.0} s, {} lap(s), regen {}",
            s.mass_kg,
            s.resistance_ratio,
            s.lap_time_limit_s,
            s.laps,
            if s.regen { "on" } else { "off" }
        )
    }
}
