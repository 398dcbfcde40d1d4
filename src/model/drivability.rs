//! What makes a plan drivable: a time margin under the limit, a minimum length for
//! every action a driver has to hold, and optionally a cap on drive pulses per lap.
//! These are planning choices of the team, not race rules: a plan that breaks them
//! is still legal, it is only harder to drive. Both optimisers keep them exactly
//! (the DP in its state, the GA through its operators); [`crate::sim::drivable`]
//! checks a plan against them.
//!
//! A *run* is a maximal stretch of segments with one action. The minimum length
//! applies to every run that lies wholly in free segments (where the car may drive
//! or coast): a run that begins or ends in a zone of the paper's rules (the
//! drive-off after a start or stop, the braking zone before a line) continues the
//! zone's action, which the rules fix anyway, so those zones stay exact. A *pulse*
//! is a drive run that begins in a free segment; it counts towards the lap it
//! begins in.

use serde::{Deserialize, Serialize};

use super::error::ModelError;

/// The team's drivability choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Drivability {
    /// The plan finishes at least this much under the time limit, s.
    pub time_margin_s: f64,
    /// Every run wholly in free segments is at least this long, m (rounded up to
    /// whole strategy segments).
    pub min_action_m: f64,
    /// At most this many drive pulses per lap (None: no cap).
    pub max_pulses_per_lap: Option<usize>,
}

/// The largest time margin accepted, s.
pub const MAX_TIME_MARGIN_S: f64 = 600.0;
/// The longest minimum action accepted, m.
pub const MAX_MIN_ACTION_M: f64 = 500.0;
/// The largest pulse cap accepted (above any lap's need).
pub const MAX_PULSES_PER_LAP: usize = 100;

impl Default for Drivability {
    fn default() -> Self {
        Self {
            time_margin_s: 3.0,
            min_action_m: 30.0,
            max_pulses_per_lap: None,
        }
    }
}

impl Drivability {
    /// No constraint at all: the paper's problem.
    pub const NONE: Drivability = Drivability {
        time_margin_s: 0.0,
        min_action_m: 0.0,
        max_pulses_per_lap: None,
    };

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ModelError> {
        let field = |name: &str, message: String| Err(ModelError::parameter(name, message));
        if !(0.0..=MAX_TIME_MARGIN_S).contains(&self.time_margin_s) {
            return field(
                "time_margin_s",
                format!(
                    "must be between 0 and {MAX_TIME_MARGIN_S} s, found {}",
                    self.time_margin_s
                ),
            );
        }
        if !(0.0..=MAX_MIN_ACTION_M).contains(&self.min_action_m) {
            return field(
                "min_action_m",
                format!(
                    "must be between 0 and {MAX_MIN_ACTION_M} m, found {}",
                    self.min_action_m
                ),
            );
        }
        if let Some(p) = self.max_pulses_per_lap
            && !(1..=MAX_PULSES_PER_LAP).contains(&p)
        {
            return field(
                "max_pulses_per_lap",
                format!("must be between 1 and {MAX_PULSES_PER_LAP}, found {p}"),
            );
        }
        Ok(())
    }

    /// The minimum run in whole segments of `segment_m` (at least 1).
    pub fn min_run_segments(&self, segment_m: f64) -> usize {
        ((self.min_action_m / segment_m) - 1e-9).ceil().max(1.0) as usize
    }

    /// Whether anything is asked beyond the paper's problem (a margin, or a
    /// constraint on the actions): only then is there a price to pay.
    pub fn constrains(&self, segment_m: f64) -> bool {
        self.time_margin_s > 0.0 || self.constrains_actions(segment_m)
    }

    /// Whether the strategy's actions are constrained beyond the paper's rules.
    pub fn constrains_actions(&self, segment_m: f64) -> bool {
        self.min_run_segments(segment_m) > 1 || self.max_pulses_per_lap.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_round_up_to_segments() {
        let d = |m| Drivability {
            min_action_m: m,
            ..Drivability::NONE
        };
        assert_eq!(d(0.0).min_run_segments(10.0), 1);
        assert_eq!(d(10.0).min_run_segments(10.0), 1);
        assert_eq!(d(30.0).min_run_segments(10.0), 3);
        assert_eq!(d(31.0).min_run_segments(10.0), 4);
        assert!(!Drivability::NONE.constrains_actions(10.0));
        assert!(Drivability::default().constrains_actions(10.0));
    }

    #[test]
    fn ranges_are_checked() {
        assert!(Drivability::default().validate().is_ok());
        let bad = [
            Drivability {
                time_margin_s: -1.0,
                ..Drivability::NONE
            },
            Drivability {
                min_action_m: f64::NAN,
                ..Drivability::NONE
            },
            Drivability {
                max_pulses_per_lap: Some(0),
                ..Drivability::NONE
            },
        ];
        for d in bad {
            assert!(d.validate().is_err(), "{d:?}");
        }
    }
}
