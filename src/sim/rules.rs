//! The one definition of a legal strategy, and the one penalty every optimiser
//! uses. Nothing else in ecolap decides whether a run meets the rules.
//!
//! The rules (paper Eq. 20–25, extended to races by [`crate::model::race`]):
//! - each strategy value is one the segment allows ([`SegmentRule`]: the drive-off
//!   after the start and each stop, the braking zone before each rest line, free
//!   driving or coasting elsewhere);
//! - the car never stalls (comes to rest outside a braking zone);
//! - the race ends within its time limit;
//! - it comes to rest within the distance tolerance *before* the finish line (never
//!   past it), no faster than the
//!   hand-over speed;
//! - the car comes to rest in the stop box (the `distance_tolerance_m` before the
//!   line) of every mandatory stop.
//!
//! A broken rule is a [`Violation`] that carries its numbers in their own units
//! (s, m, km/h); [`verdict`] lists them all. The optimisers need a fast, allocation
//! free measure instead: [`Shortfalls`] holds how far a run is from each rule and
//! [`Shortfalls::penalty_j`] weighs them into one J-equivalent number, each unit
//! with its own weight (nothing adds metres to km/h).

use serde::Serialize;

use super::lap::{LapEnd, LapSummary, StopOutcome};
use super::stepper::LapState;
use crate::model::Action;
use crate::model::{Scenario, SegmentRule};
use crate::units::mps_to_kmh;

/// Penalty weight of a second over the time limit, J/s.
pub const PENALTY_J_PER_S: f64 = 1e4;
/// Penalty weight of a metre of distance outside a window (finish or stop box), J/m.
pub const PENALTY_J_PER_M: f64 = 1e4;
/// Penalty weight of a km/h too fast (at the finish, or at a missed stop line), J per km/h.
pub const PENALTY_J_PER_KMH: f64 = 1e4;
/// Penalty of a mandatory stop not made, J.
pub const PENALTY_J_PER_MISSED_STOP: f64 = 1e6;
/// Penalty of a stall, J, plus [`PENALTY_J_PER_M_SHORT_AFTER_STALL`] per metre left.
pub const PENALTY_J_STALL: f64 = 1e6;
pub const PENALTY_J_PER_M_SHORT_AFTER_STALL: f64 = 1e3;
/// Base cost of any strategy that breaks a rule, J-equivalent (far above any race
/// energy): every illegal strategy ranks below every legal one.
pub const INFEASIBLE_COST_J: f64 = 1e7;

/// A rule a run broke, with its numbers. Stops are numbered from 1 in race order;
/// laps from 1; `line_m` is the stop line's distance within its lap.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum Violation {
    /// Strategy values the segment rules do not allow, one entry per run of them.
    SegmentAction {
        first_segment: usize,
        last_segment: usize,
        from_m: f64,
        to_m: f64,
        action: Action,
        allowed: SegmentRule,
    },
    /// The car came to rest outside a braking zone.
    Stalled { at_m: f64 },
    /// The race took longer than its limit.
    TimeOver { time_s: f64, limit_s: f64 },
    /// The run ended short of the finish window.
    ShortOfFinish {
        distance_m: f64,
        required_m: f64,
        short_m: f64,
    },
    /// The car came to rest past the finish line (or crossed it still moving).
    PastFinish {
        distance_m: f64,
        line_m: f64,
        past_m: f64,
    },
    /// The car crossed the finish line faster than the hand-over speed.
    TooFastAtFinish { speed_kmh: f64, limit_kmh: f64 },
    /// A stop line crossed without stopping.
    StopMissed {
        stop: usize,
        lap: usize,
        line_m: f64,
        speed_kmh: f64,
    },
    /// Stopped before the stop box.
    StopShortOfBox {
        stop: usize,
        lap: usize,
        line_m: f64,
        short_m: f64,
    },
    /// Stopped past the stop line.
    StopPastLine {
        stop: usize,
        lap: usize,
        line_m: f64,
        past_m: f64,
    },
    /// A stop line the run never reached.
    StopNotReached {
        stop: usize,
        lap: usize,
        line_m: f64,
    },
}

impl Violation {
    /// The rule's name, as in the JSON (`rule` field).
    pub fn rule(&self) -> &'static str {
        match self {
            Violation::SegmentAction { .. } => "segment_action",
            Violation::Stalled { .. } => "stalled",
            Violation::TimeOver { .. } => "time_over",
            Violation::ShortOfFinish { .. } => "short_of_finish",
            Violation::PastFinish { .. } => "past_finish",
            Violation::TooFastAtFinish { .. } => "too_fast_at_finish",
            Violation::StopMissed { .. } => "stop_missed",
            Violation::StopShortOfBox { .. } => "stop_short_of_box",
            Violation::StopPastLine { .. } => "stop_past_line",
            Violation::StopNotReached { .. } => "stop_not_reached",
        }
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::SegmentAction {
                first_segment,
                last_segment,
                from_m,
                to_m,
                action,
                allowed,
            } => {
                let what = match allowed {
                    SegmentRule::Drive => "drive-off: only drive allowed",
                    SegmentRule::Free => "open road: drive or coast, no braking",
                    SegmentRule::BrakeZone => "braking zone: brake or coast only",
                };
                let segs = if first_segment == last_segment {
                    format!("z[{first_segment}]")
                } else {
                    format!("z[{first_segment}..={last_segment}]")
                };
                write!(
                    f,
                    "{} from {from_m:.0} to {to_m:.0} m ({segs}) where the {what}",
                    action.verb()
                )
            }
            Violation::Stalled { at_m } => write!(f, "stalled at {at_m:.1} m"),
            Violation::TimeOver { time_s, limit_s } => write!(
                f,
                "time {time_s:.1} s over the {limit_s:.0} s limit by {:.1} s",
                time_s - limit_s
            ),
            Violation::ShortOfFinish {
                distance_m,
                required_m,
                short_m,
            } => write!(
                f,
                "ended at {distance_m:.1} m, {short_m:.1} m short of the finish window (≥ {required_m:.1} m)"
            ),
            Violation::PastFinish {
                distance_m,
                line_m,
                past_m,
            } => write!(
                f,
                "comes to rest at {distance_m:.2} m, {past_m:.2} m past the finish line at \
                 {line_m:.1} m (a run ends short of the line, never past it)"
            ),
            Violation::TooFastAtFinish {
                speed_kmh,
                limit_kmh,
            } => write!(
                f,
                "final speed {speed_kmh:.2} km/h against {limit_kmh:.2} km/h"
            ),
            Violation::StopMissed {
                stop,
                lap,
                line_m,
                speed_kmh,
            } => write!(
                f,
                "stop {stop} (lap {lap}, {line_m:.0} m) missed: crossed at {speed_kmh:.1} km/h"
            ),
            Violation::StopShortOfBox {
                stop,
                lap,
                line_m,
                short_m,
            } => write!(
                f,
                "stop {stop} (lap {lap}, {line_m:.0} m): {short_m:.1} m short of the stop box"
            ),
            Violation::StopPastLine {
                stop,
                lap,
                line_m,
                past_m,
            } => write!(
                f,
                "stop {stop} (lap {lap}, {line_m:.0} m): {past_m:.1} m past the line"
            ),
            Violation::StopNotReached { stop, lap, line_m } => {
                write!(f, "stop {stop} (lap {lap}, {line_m:.0} m) not reached")
            }
        }
    }
}

/// Every rule a strategy and its run broke (empty when legal).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(transparent)]
pub struct Verdict {
    pub violations: Vec<Violation>,
}

impl Verdict {
    pub fn is_legal(&self) -> bool {
        self.violations.is_empty()
    }

    /// The names of the broken rules, in order, without repeats.
    pub fn rules(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = Vec::new();
        for v in &self.violations {
            if !names.contains(&v.rule()) {
                names.push(v.rule());
            }
        }
        names
    }
}

/// How far a run is from each rule of its run (the segment rules aside, which the
/// optimisers keep through their bounds): zero everywhere when legal.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Shortfalls {
    pub stalled: bool,
    /// Race distance left when the car stalled, m.
    pub stall_short_m: f64,
    pub time_over_s: f64,
    pub distance_short_m: f64,
    /// Where the car comes to rest past the finish line, m.
    pub distance_past_m: f64,
    pub final_speed_over_kmh: f64,
    /// Mandatory stops not made (missed, or not reached).
    pub stops_missing: u32,
    /// Metres outside the stop boxes, over the stops made.
    pub stop_outside_m: f64,
    /// Speed at the stop lines crossed without stopping, summed, km/h.
    pub stop_missed_speed_kmh: f64,
}

impl Shortfalls {
    /// The run's distances from the rules.
    pub fn of(scenario: &Scenario, run: &LapSummary) -> Self {
        let length = scenario.race_length_m();
        let v_max = scenario.vehicle.brake_handover_speed_mps();
        let required = (scenario.race.laps * scenario.race.stops_m.len()) as u32;
        let stalled = matches!(run.end, LapEnd::Stalled { .. });
        Self {
            stalled,
            stall_short_m: if stalled {
                length - run.distance_m
            } else {
                0.0
            },
            time_over_s: (run.lap_time_s - scenario.race_time_max_s()).max(0.0),
            distance_short_m: ((length - scenario.limits.distance_tolerance_m) - run.distance_m)
                .max(0.0),
            distance_past_m: past_finish_m(scenario, run.end, run.distance_m, run.final_speed_mps),
            final_speed_over_kmh: 3.6 * (run.final_speed_mps - v_max - 1e-9).max(0.0),
            stops_missing: required.saturating_sub(run.stops_made),
            stop_outside_m: run.stop_position_error_m,
            stop_missed_speed_kmh: run.stop_missed_speed_kmh,
        }
    }

    pub fn is_legal(&self) -> bool {
        *self == Self::default()
    }

    /// The J-equivalent penalty of the shortfalls (0 when legal), each unit with its
    /// own weight.
    pub fn penalty_j(&self) -> f64 {
        let stall = if self.stalled {
            PENALTY_J_STALL + PENALTY_J_PER_M_SHORT_AFTER_STALL * self.stall_short_m
        } else {
            0.0
        };
        stall
            + PENALTY_J_PER_S * self.time_over_s
            + PENALTY_J_PER_M * (self.distance_short_m + self.distance_past_m + self.stop_outside_m)
            + PENALTY_J_PER_KMH * (self.final_speed_over_kmh + self.stop_missed_speed_kmh)
            + PENALTY_J_PER_MISSED_STOP * self.stops_missing as f64
    }
}

/// The cost every optimiser ranks whole runs by: the net energy of a legal run;
/// [`INFEASIBLE_COST_J`] plus the penalty plus the energy of an illegal one.
pub fn cost_j(scenario: &Scenario, run: &LapSummary) -> f64 {
    let s = Shortfalls::of(scenario, run);
    if s.is_legal() {
        run.energy_j
    } else {
        INFEASIBLE_COST_J + s.penalty_j() + run.energy_j
    }
}

/// The penalty of the stop faults a partial run added between two states (metres
/// outside the stop box, km/h at missed lines, missed stops), J: what the DP adds
/// to a transition that breaks a stop rule.
pub fn stop_fault_penalty_j(before: &LapState, after: &LapState) -> f64 {
    PENALTY_J_PER_M * (after.stop_position_error_m - before.stop_position_error_m)
        + PENALTY_J_PER_KMH * (after.stop_missed_speed_kmh - before.stop_missed_speed_kmh)
        + PENALTY_J_PER_MISSED_STOP * (after.stops_missed - before.stops_missed) as f64
}

/// The strategy values the segment rules do not allow, one violation per run of
/// equal values under the same rule.
pub fn segment_violations(scenario: &Scenario, z: &[Action]) -> Vec<Violation> {
    let rules = scenario.segment_rules();
    let mut out: Vec<Violation> = Vec::new();
    for (k, (&a, &r)) in z.iter().zip(&rules).enumerate() {
        if r.allows(a) {
            continue;
        }
        let to_m = scenario.segment_start_m(k) + scenario.limits.segment_m;
        if let Some(Violation::SegmentAction {
            last_segment,
            to_m: end,
            action,
            allowed,
            ..
        }) = out.last_mut()
            && *last_segment + 1 == k
            && *action == a
            && *allowed == r
        {
            *last_segment = k;
            *end = to_m;
            continue;
        }
        out.push(Violation::SegmentAction {
            first_segment: k,
            last_segment: k,
            from_m: scenario.segment_start_m(k),
            to_m,
            action: a,
            allowed: r,
        });
    }
    out
}

/// Every rule strategy `z` and its run `run` broke.
pub fn verdict(scenario: &Scenario, z: &[Action], run: &LapSummary) -> Verdict {
    let mut violations = segment_violations(scenario, z);
    let s = Shortfalls::of(scenario, run);
    if let LapEnd::Stalled { s_m } = run.end {
        violations.push(Violation::Stalled { at_m: s_m });
    }
    if s.time_over_s > 0.0 {
        violations.push(Violation::TimeOver {
            time_s: run.lap_time_s,
            limit_s: scenario.race_time_max_s(),
        });
    }
    if s.distance_short_m > 0.0 && !s.stalled {
        violations.push(Violation::ShortOfFinish {
            distance_m: run.distance_m,
            required_m: scenario.race_length_m() - scenario.limits.distance_tolerance_m,
            short_m: s.distance_short_m,
        });
    }
    if s.distance_past_m > 0.0 && s.final_speed_over_kmh == 0.0 {
        violations.push(Violation::PastFinish {
            distance_m: scenario.race_length_m() + s.distance_past_m,
            line_m: scenario.race_length_m(),
            past_m: s.distance_past_m,
        });
    }
    if s.final_speed_over_kmh > 0.0 {
        violations.push(Violation::TooFastAtFinish {
            speed_kmh: mps_to_kmh(run.final_speed_mps),
            limit_kmh: scenario.vehicle.brake_handover_speed_kmh,
        });
    }
    violations.extend(stop_violations(scenario, run));
    Verdict { violations }
}

/// The mandatory stops' violations, in race order.
fn stop_violations(scenario: &Scenario, run: &LapSummary) -> Vec<Violation> {
    let per_lap = scenario.race.stops_m.len();
    let box_m = scenario.limits.distance_tolerance_m;
    let lap_len = scenario.track.length_m();
    let lines: Vec<f64> = scenario
        .rest_lines()
        .iter()
        .filter(|l| !l.finish)
        .map(|l| l.s_m)
        .collect();
    let mut out = Vec::new();
    for (i, &line) in lines.iter().enumerate() {
        let (stop, lap) = (i + 1, i / per_lap.max(1) + 1);
        let line_m = line - (lap - 1) as f64 * lap_len;
        match run.stops.get(i).map(|r| r.outcome) {
            None => out.push(Violation::StopNotReached { stop, lap, line_m }),
            Some(StopOutcome::Missed { speed_mps }) => out.push(Violation::StopMissed {
                stop,
                lap,
                line_m,
                speed_kmh: mps_to_kmh(speed_mps),
            }),
            Some(StopOutcome::Made { at_m }) => {
                let short_m = (line - box_m) - at_m;
                let past_m = at_m - line;
                if short_m > 0.0 {
                    out.push(Violation::StopShortOfBox {
                        stop,
                        lap,
                        line_m,
                        short_m,
                    });
                } else if past_m > 0.0 {
                    out.push(Violation::StopPastLine {
                        stop,
                        lap,
                        line_m,
                        past_m,
                    });
                }
            }
        }
    }
    out
}

/// The penalty of how a partial run ends at the finish, J (0 when legal): `ended`
/// when it came to rest (at rest short of the window, or stalled), else it is at
/// the finish line with `st.speed_mps`. What the DP and the pulse-and-glide
/// heuristic score the last braking zone by.
pub fn finish_penalty_j(scenario: &Scenario, st: &LapState, ended: bool) -> f64 {
    let length = scenario.race_length_m();
    if ended {
        return match st.end {
            // At rest: within the window before the line, never past it.
            Some(LapEnd::Stopped) => {
                let short_m = (length - scenario.limits.distance_tolerance_m) - st.s_m;
                PENALTY_J_PER_M
                    * (short_m.max(0.0)
                        + past_finish_m(scenario, LapEnd::Stopped, st.s_m, st.speed_mps))
            }
            // Stalled: the metres left, and 10 m more so it never looks cheap.
            _ => PENALTY_J_PER_M * (10.0 + length - st.s_m),
        };
    }
    // At the line, still moving: it rolls past.
    let past_j = PENALTY_J_PER_M * past_finish_m(scenario, LapEnd::Finished, length, st.speed_mps);
    let over_kmh = 3.6 * (st.speed_mps - scenario.vehicle.brake_handover_speed_mps());
    past_j
        + if over_kmh <= 1e-9 {
            0.0
        } else {
            PENALTY_J_PER_KMH * over_kmh
        }
}

/// How far past the finish line a run that ended with `end` at `distance_m` with
/// `speed_mps` comes to rest, m (0 when it rests before or on the line). The paper:
/// the distance driven lies within the tolerance *short of* the race length, never
/// past it. A run that reaches the line still moving rolls on, on the friction
/// brake, by v²/(2·a) (faster than the hand-over speed it also breaks
/// [`Violation::TooFastAtFinish`], which the verdict then names alone).
pub fn past_finish_m(scenario: &Scenario, end: LapEnd, distance_m: f64, speed_mps: f64) -> f64 {
    let line_m = scenario.race_length_m();
    let roll_m = match end {
        LapEnd::Finished if speed_mps > 1e-9 => {
            speed_mps * speed_mps / (2.0 * scenario.vehicle.hydraulic_decel_mps2)
        }
        _ => 0.0,
    };
    match end {
        LapEnd::Stalled { .. } => 0.0,
        _ => (distance_m - line_m).max(0.0) + roll_m,
    }
}
