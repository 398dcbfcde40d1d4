//! A logged run opened in the session: drawn over the plan in the Strategy plots,
//! its car a ghost at the logged position during playback, and compared with the
//! strategy on screen lap by lap ([`crate::fit::compare`]), again after every
//! re-simulation.

use std::path::Path;

use super::Session;
use crate::fit::compare::{Comparison, compare};
use crate::fit::gps_match::place_on_track;
use crate::fit::log_laps::LogError;
use crate::io::log_csv::Log;

/// The opened log and its comparison with the strategy on screen.
pub struct LoggedRun {
    pub name: String,
    pub log: Log,
    /// The reason instead, when the log does not fit the scenario on screen
    /// (another track, say).
    pub comparison: Result<Comparison, LogError>,
}

impl LoggedRun {
    /// (race distance m, speed km/h) of every sample that has a distance.
    pub fn speed_by_distance(&self) -> Vec<[f64; 2]> {
        self.log
            .samples
            .iter()
            .filter_map(|p| p.distance_m.map(|d| [d, 3.6 * p.speed_mps]))
            .collect()
    }

    /// The logged car's race distance (as logged) at `t_s` after the log's first
    /// sample, m.
    pub fn distance_at(&self, t_s: f64) -> Option<f64> {
        let s = &self.log.samples;
        let t = s[0].t_s + t_s;
        if t <= s[0].t_s {
            return s[0].distance_m;
        }
        let i = s.partition_point(|p| p.t_s < t);
        let (a, b) = (
            s.get(i.checked_sub(1)?)?,
            s.get(i).unwrap_or(&s[s.len() - 1]),
        );
        let (da, db) = (a.distance_m?, b.distance_m?);
        let f = if b.t_s > a.t_s {
            ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        Some(da + (db - da) * f)
    }
}

impl Session {
    /// Opens a logger CSV and compares it with the strategy on screen; the outcome
    /// is said in the message.
    pub fn open_log(&mut self, path: &Path) {
        match Log::load(path) {
            Ok(mut log) => {
                // GPS positions are matched onto the track on screen when opened;
                // an odometer that reads off is corrected by the track's length.
                let track = &self.results.scenario.track;
                let comparison = place_on_track(&mut log, track).and_then(|_| {
                    crate::fit::log_laps::calibrate_odometer(
                        &mut log,
                        track,
                        self.results.scenario.limits.distance_tolerance_m,
                    );
                    self.compare_with_screen(&log)
                });
                self.message = match &comparison {
                    Ok(c) => format!(
                        "Opened log {}: {} complete lap(s); drawn over the plan",
                        path.display(),
                        c.logged.len()
                    ),
                    Err(e) => format!("Opened log {}, but {e}", path.display()),
                };
                self.logged = Some(LoggedRun {
                    name: path.display().to_string(),
                    log,
                    comparison,
                });
            }
            Err(e) => self.message = format!("Log not opened: {e}"),
        }
    }

    /// `log` against the strategy on screen.
    fn compare_with_screen(&self, log: &Log) -> Result<Comparison, LogError> {
        compare(
            &self.results.scenario,
            self.settings.brake_mode(),
            log,
            &self.settings.strategy,
        )
    }

    /// Compares the opened log (if any) with the strategy on screen again.
    pub(super) fn compare_log(&mut self) {
        if let Some(l) = self.logged.take() {
            let comparison = self.compare_with_screen(&l.log);
            self.logged = Some(LoggedRun { comparison, ..l });
        }
    }

    /// Where the logged car is at race time `t_s` (the playback clock), m.
    pub fn log_ghost_s_m(&self, t_s: Option<f64>) -> Option<f64> {
        let l = self.logged.as_ref()?;
        let t = t_s.filter(|t| t.is_finite()).or_else(|| {
            let trace = &self.results.lap_trace;
            let i = trace.partition_point(|p| p.s_m < self.playback_s_m);
            trace.get(i.min(trace.len().checked_sub(1)?)).map(|p| p.t_s)
        })?;
        l.distance_at(t)
    }
}
