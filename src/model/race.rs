//! Race rules beyond one lap: the number of laps, mandatory stops within a lap and
//! the race-time limit, and the per-segment action rules they imply.
//!
//! The strategy has one decision per `segment_m` metres of every lap, counted from
//! the lap line (232 per Assen lap): segment `k` of the race is segment `k % n` of
//! lap `k / n`. The speed at the end of one lap starts the next; only the race
//! starts from rest. The rules of the paper (Eq. 25) are applied to every line
//! where the car must come to rest, the finish of the last lap and each mandatory
//! stop:
//! - in the `brake_zone_m` before the line the car may brake or coast (z ∈ {−1, 0}),
//!   and it must come to rest in the `distance_tolerance_m` before the line;
//! - after the race start and after each stop it drives for `start_drive_segments`;
//! - elsewhere, intermediate lap lines included, it drives or coasts (z ∈ {0, 1}).
//!
//! Stop lines lie on the strategy grid (a multiple of `segment_m` from the lap line),
//! so the stop box falls inside one segment and the action switch at the line falls
//! on a segment boundary; they must leave room for a braking zone and a drive-off
//! between each other, the start and the finish.

use serde::{Deserialize, Serialize};

use super::action::Action;
use super::limits::Limits;

/// The race: laps, mandatory stops, time limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Race {
    /// Number of laps (1 = the paper's single lap).
    pub laps: usize,
    /// Mandatory stop lines within each lap, m from the lap line (ascending).
    pub stops_m: Vec<f64>,
    /// Time standing still at each mandatory stop, s (counts against the time limit).
    pub stop_dwell_s: f64,
    /// Race-time limit, s; None: laps × `limits.lap_time_max_s`.
    pub time_max_s: Option<f64>,
}

impl Default for Race {
    fn default() -> Self {
        Self {
            laps: 1,
            stops_m: Vec::new(),
            stop_dwell_s: 0.0,
            time_max_s: None,
        }
    }
}

/// The most laps a race may have (the DP's memory grows with the laps: about
/// 0.5 GB at 30 laps of Assen).
pub const MAX_LAPS: usize = 30;

/// A race that does not fit its track or rules: the field (e.g. `stops_m[0]`)
/// and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct RaceError {
    pub field: String,
    pub message: String,
}

impl RaceError {
    fn new(field: impl Into<String>, message: String) -> Self {
        Self {
            field: field.into(),
            message,
        }
    }
}

/// What a strategy segment allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentRule {
    /// z = 1 only (after the start and after each stop).
    Drive,
    /// z ∈ {0, 1}.
    Free,
    /// z ∈ {−1, 0}, before a line where the car must come to rest.
    BrakeZone,
}

impl SegmentRule {
    /// The actions allowed.
    pub fn actions(self) -> &'static [Action] {
        match self {
            SegmentRule::Drive => &[Action::Drive],
            SegmentRule::Free => &[Action::Coast, Action::Drive],
            SegmentRule::BrakeZone => &[Action::Brake, Action::Coast],
        }
    }

    /// Whether `action` is allowed.
    pub fn allows(self, action: Action) -> bool {
        self.actions().contains(&action)
    }
}

/// A line where the car must come to rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RestLine {
    /// Race distance of the line, m.
    pub s_m: f64,
    /// The race segment whose end is the line (the last one of its braking zone).
    pub segment: usize,
    /// True for the finish of the race, false for a mandatory stop.
    pub finish: bool,
}

impl Race {
    /// The shortest distance between two rest lines (or a line and the start), m:
    /// a braking zone, the drive-off after a stop and two segments of free driving.
    pub fn min_gap_m(limits: &Limits) -> f64 {
        limits.brake_zone_m + (limits.start_drive_segments + 2) as f64 * limits.segment_m
    }

    /// Checks the race against the lap (its length, whether it is a closed loop)
    /// and the lap rules; an error names the field at fault.
    pub fn validate(
        &self,
        lap_length_m: f64,
        closed: bool,
        limits: &Limits,
    ) -> Result<(), RaceError> {
        if self.laps == 0 || self.laps > MAX_LAPS {
            return Err(RaceError::new(
                "laps",
                format!("expected 1 to {MAX_LAPS}, found {}", self.laps),
            ));
        }
        if self.laps > 1 && !closed {
            return Err(RaceError::new(
                "laps",
                format!(
                    "a race of {} laps needs a closed track (the lap's end must meet its start)",
                    self.laps
                ),
            ));
        }
        if !(self.stop_dwell_s.is_finite() && self.stop_dwell_s >= 0.0) {
            return Err(RaceError::new(
                "stop_dwell_s",
                format!("expected a time ≥ 0 s, found {}", self.stop_dwell_s),
            ));
        }
        if let Some(t) = self.time_max_s
            && !(t.is_finite() && t > 0.0)
        {
            return Err(RaceError::new(
                "time_max_s",
                format!("expected a positive time in s, found {t}"),
            ));
        }
        if self.stops_m.is_empty() {
            return Ok(());
        }
        let seg = limits.segment_m;
        if limits.distance_tolerance_m >= seg {
            return Err(RaceError::new(
                "stops_m",
                format!(
                    "a stop box of {} m (limits.distance_tolerance_m) must be shorter than a strategy segment ({seg} m)",
                    limits.distance_tolerance_m
                ),
            ));
        }
        let gap = Self::min_gap_m(limits);
        let mut prev = 0.0;
        for (i, &d) in self.stops_m.iter().enumerate() {
            if !d.is_finite() || d <= 0.0 || d >= lap_length_m {
                return Err(RaceError::new(
                    format!("stops_m[{i}]"),
                    format!(
                        "expected a distance inside the lap (0 to {lap_length_m:.1} m), found {d}"
                    ),
                ));
            }
            let k = d / seg;
            if (k - k.round()).abs() > 1e-6 {
                return Err(RaceError::new(
                    format!("stops_m[{i}]"),
                    format!(
                        "a stop line must lie on the {seg} m strategy grid, found {d} (nearest: {} or {})",
                        k.floor() * seg,
                        k.ceil() * seg
                    ),
                ));
            }
            if d - prev < gap {
                return Err(RaceError::new(
                    format!("stops_m[{i}]"),
                    format!(
                        "{d} m is {:.0} m after the {}; expected at least {gap:.0} m (braking zone, drive-off and 2 segments)",
                        d - prev,
                        if i == 0 {
                            "lap line".to_string()
                        } else {
                            format!("previous stop at {prev} m")
                        }
                    ),
                ));
            }
            prev = d;
        }
        if lap_length_m - prev < gap {
            return Err(RaceError::new(
                format!("stops_m[{}]", self.stops_m.len() - 1),
                format!(
                    "{prev} m is {:.0} m before the lap line; expected at least {gap:.0} m",
                    lap_length_m - prev
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_tracks_take_one_lap_only() {
        let lim = Limits::default();
        let two = Race {
            laps: 2,
            ..Race::default()
        };
        let e = two.validate(2312.0, false, &lim).unwrap_err();
        assert!(
            e.field == "laps" && e.message.contains("closed track"),
            "{e}"
        );
        assert!(two.validate(2312.0, true, &lim).is_ok());
        assert!(Race::default().validate(500.0, false, &lim).is_ok());
    }

    #[test]
    fn a_race_has_one_to_max_laps_laps() {
        let lim = Limits::default();
        let of = |laps: usize| Race {
            laps,
            ..Race::default()
        };
        for laps in [1, 2, MAX_LAPS] {
            assert!(of(laps).validate(2312.0, true, &lim).is_ok(), "{laps} laps");
        }
        for laps in [0, MAX_LAPS + 1, 1000] {
            let e = of(laps).validate(2312.0, true, &lim).unwrap_err();
            assert!(
                e.field == "laps" && e.message.contains(&format!("found {laps}")),
                "{e}"
            );
        }
    }

    #[test]
    fn stops_need_room_and_the_grid() {
        let lim = Limits::default();
        let at = |stops: &[f64]| Race {
            stops_m: stops.to_vec(),
            ..Race::default()
        };
        assert!(at(&[800.0, 1600.0]).validate(2312.0, true, &lim).is_ok());
        // 130 m is the least room: a braking zone, the drive-off and two segments.
        assert_eq!(Race::min_gap_m(&lim), 130.0);
        assert!(at(&[130.0]).validate(2312.0, true, &lim).is_ok());
        assert!(at(&[120.0]).validate(2312.0, true, &lim).is_err());
        assert!(at(&[1600.0, 800.0]).validate(2312.0, true, &lim).is_err());
        let mut wide_box = lim;
        wide_box.distance_tolerance_m = 12.0;
        let e = at(&[800.0]).validate(2312.0, true, &wide_box).unwrap_err();
        assert!(e.message.contains("shorter than a strategy segment"), "{e}");
    }
}
