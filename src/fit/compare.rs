//! Plan against reality: a logged run beside the plan, lap by lap. For each
//! complete logged lap: what was measured; what the model says of *what the driver
//! did* (the logged phases, drive / coast / brake by the electric power, replayed
//! through the simulator on the 10 m strategy grid); what the plan says; the speed
//! residual against the plan (RMS over the logged samples, by distance); and the
//! stretches where the driver's action differed from the plan's.
//!
//! Phases: a sample draws power above [`PHASE_THRESHOLD_W`] (drive), returns more
//! than it or slows faster than [`FRICTION_BRAKE_MPS2`] (brake, regenerative or
//! friction), or neither (coast); a segment takes the phase most of its
//! samples have (a segment with none keeps the one before), and an action its rule
//! does not allow becomes the nearest one it does (a brake outside a braking zone
//! is a coast, a coast in a drive-off a drive).

use serde::Serialize;

use super::log_laps::{LogError, LoggedLap, laps};
use crate::io::log_csv::Log;
use crate::model::{Action, Scenario, SegmentRule};
use crate::sim::{BrakeMode, Course, TracePoint, lap_splits, simulate_lap};

/// Electric power that separates a phase from coasting, W.
pub const PHASE_THRESHOLD_W: f64 = 20.0;
/// Deceleration above which a sample that draws or returns no power is braking
/// (with the friction brake), m/s²: coasting slows the car by a tenth of this.
pub const FRICTION_BRAKE_MPS2: f64 = 0.5;

/// A stretch where the driver's action differed from the plan's (lap distance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Deviation {
    pub from_m: f64,
    pub to_m: f64,
    pub planned: Action,
    pub actual: Action,
}

/// One lap of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LapComparison {
    pub lap: usize,
    pub measured_energy_j: f64,
    pub measured_time_s: f64,
    pub replayed_energy_j: f64,
    pub replayed_time_s: f64,
    pub planned_energy_j: f64,
    pub planned_time_s: f64,
    /// RMS of logged − planned speed (at the same distance) over the lap's moving
    /// samples, km/h.
    pub speed_rms_kmh: f64,
    pub deviations: Vec<Deviation>,
}

/// The comparison of a whole log, and what the plots need.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub laps: Vec<LapComparison>,
    /// The logged laps as cut from the log.
    pub logged: Vec<LoggedLap>,
    /// The driver's actions, one per strategy segment (replayed).
    pub actual: Vec<Action>,
    #[serde(skip)]
    pub planned_trace: Vec<TracePoint>,
}

/// The phase of every sample, from its power (or the slope of the cumulative
/// energy).
fn phases(log: &Log) -> Vec<Action> {
    let e = log.cumulative_energy_j();
    let s = &log.samples;
    (0..s.len())
        .map(|i| {
            let p = s[i].power_w.unwrap_or_else(|| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(s.len() - 1));
                let dt = s[b].t_s - s[a].t_s;
                if dt > 0.0 { (e[b] - e[a]) / dt } else { 0.0 }
            });
            let (a, b) = (i.saturating_sub(1), (i + 1).min(s.len() - 1));
            let dt = s[b].t_s - s[a].t_s;
            let decel = if dt > 0.0 {
                (s[a].speed_mps - s[b].speed_mps) / dt
            } else {
                0.0
            };
            if p > PHASE_THRESHOLD_W {
                Action::Drive
            } else if p < -PHASE_THRESHOLD_W || decel > FRICTION_BRAKE_MPS2 {
                Action::Brake
            } else {
                Action::Coast
            }
        })
        .collect()
}

/// The nearest action `rule` allows.
fn allowed(rule: SegmentRule, a: Action) -> Action {
    if rule.allows(a) {
        a
    } else {
        match rule {
            SegmentRule::Drive => Action::Drive,
            SegmentRule::Free => Action::Coast,
            SegmentRule::BrakeZone => Action::Coast,
        }
    }
}

/// Compares `log` with the plan `plan` (one action per race segment) on
/// `scenario`.
pub fn compare(
    scenario: &Scenario,
    brake: BrakeMode,
    log: &Log,
    plan: &[Action],
) -> Result<Comparison, LogError> {
    let logged = laps(log, &scenario.track, scenario.limits.distance_tolerance_m)?;
    let rules = scenario.segment_rules();
    let n = rules.len();
    if plan.len() != n {
        return Err(LogError::PlanLength {
            found: plan.len(),
            expected: n,
        });
    }
    let actual = driven_actions(scenario, log, plan, &rules);
    let length = scenario.track.length_m();
    let course = Course::new(scenario);
    let laps_n = scenario.race.laps;
    let mut replay_trace = Vec::new();
    simulate_lap(scenario, &course, &actual, brake, Some(&mut replay_trace));
    let mut planned_trace = Vec::new();
    simulate_lap(scenario, &course, plan, brake, Some(&mut planned_trace));
    let replayed = lap_splits(&replay_trace, length, laps_n);
    let planned = lap_splits(&planned_trace, length, laps_n);
    let mut out = Vec::new();
    for l in logged.iter().filter(|l| l.lap <= laps_n) {
        let k = l.lap - 1;
        let (Some(r), Some(p)) = (replayed.get(k), planned.get(k)) else {
            continue;
        };
        let speed_rms_kmh = speed_rms_kmh(log, &planned_trace, k, length);
        let deviations = deviations(scenario, k, plan, &actual);
        out.push(LapComparison {
            lap: l.lap,
            measured_energy_j: l.energy_j,
            measured_time_s: l.time_s,
            replayed_energy_j: r.energy_j,
            replayed_time_s: r.time_s,
            planned_energy_j: p.energy_j,
            planned_time_s: p.time_s,
            speed_rms_kmh,
            deviations,
        });
    }
    Ok(Comparison {
        laps: out,
        logged,
        actual,
        planned_trace,
    })
}

/// What the driver did, segment by segment: the logged phases voted per segment
/// (drive, coast, brake; a tie to the drive, an empty segment keeps the last),
/// kept to what each segment allows; the plan's beyond the log.
fn driven_actions(
    scenario: &Scenario,
    log: &Log,
    plan: &[Action],
    rules: &[SegmentRule],
) -> Vec<Action> {
    let seg = scenario.limits.segment_m;
    let n = rules.len();
    let phase = phases(log);
    // Distances as logged, along the race from the start line.
    let d0 = 0.0;
    let length = scenario.track.length_m();
    let per_lap = scenario.segments_per_lap();
    // The race segment at race distance `d` (the grid restarts at every lap line).
    let segment_at = |d: f64| {
        let lap = (d / length).floor().max(0.0) as usize;
        let within = d - lap as f64 * length;
        (lap * per_lap + ((within / seg).floor().max(0.0) as usize).min(per_lap - 1))
            .min(n.saturating_sub(1))
    };
    // Votes per segment: drive, coast, brake.
    let mut votes = vec![[0usize; 3]; n];
    for (smp, a) in log.samples.iter().zip(&phase) {
        let k = segment_at(smp.distance_m.unwrap_or(d0) - d0);
        let slot = match a {
            Action::Drive => 0,
            Action::Coast => 1,
            Action::Brake => 2,
        };
        votes[k][slot] += 1;
    }
    let covered_m = log
        .samples
        .last()
        .and_then(|p| p.distance_m)
        .map_or(0.0, |d| d - d0);
    let mut actual = plan.to_vec();
    let mut prev = Action::Drive;
    for k in 0..n {
        if scenario.segment_start_m(k) > covered_m {
            break; // beyond the log: the plan's
        }
        let v = votes[k];
        let a = if v.iter().all(|&c| c == 0) {
            prev
        } else if v[0] >= v[1] && v[0] >= v[2] {
            Action::Drive
        } else if v[2] > v[1] {
            Action::Brake
        } else {
            Action::Coast
        };
        actual[k] = allowed(rules[k], a);
        prev = a;
    }
    actual
}

/// The RMS speed residual of lap `k`, km/h: its moving samples against the plan
/// at their distance (time at rest would flatter it).
fn speed_rms_kmh(log: &Log, planned_trace: &[TracePoint], k: usize, length: f64) -> f64 {
    let d0 = 0.0;
    let (lo, hi) = (k as f64 * length, (k + 1) as f64 * length);
    let mut sq = 0.0;
    let mut count = 0usize;
    for smp in &log.samples {
        let d = smp.distance_m.unwrap_or(d0) - d0;
        // Moving samples only: time at rest would flatter the residual.
        if d < lo || d >= hi || smp.speed_mps < 0.5 / 3.6 {
            continue;
        }
        let i = planned_trace
            .partition_point(|q| q.s_m < d)
            .min(planned_trace.len().saturating_sub(1));
        let dv = 3.6 * (smp.speed_mps - planned_trace[i].speed_mps);
        sq += dv * dv;
        count += 1;
    }
    if count > 0 {
        (sq / count as f64).sqrt()
    } else {
        0.0
    }
}

/// Where lap `k`'s driving differed from the plan: stretches of segments with
/// the same planned and driven action, merged.
fn deviations(scenario: &Scenario, k: usize, plan: &[Action], actual: &[Action]) -> Vec<Deviation> {
    let (seg, length, per_lap, n) = (
        scenario.limits.segment_m,
        scenario.track.length_m(),
        scenario.segments_per_lap(),
        plan.len(),
    );
    let mut deviations: Vec<Deviation> = Vec::new();
    // Merged by segment: the last segment of the stretch so far.
    let mut last_j = usize::MAX;
    for j in 0..per_lap {
        let g = k * per_lap + j;
        if g >= n || actual[g] == plan[g] {
            continue;
        }
        let from_m = scenario.segment_start_m(j);
        let to_m = (from_m + seg).min(length);
        match deviations.last_mut() {
            Some(dv) if last_j + 1 == j && dv.planned == plan[g] && dv.actual == actual[g] => {
                dv.to_m = to_m;
            }
            _ => deviations.push(Deviation {
                from_m,
                to_m,
                planned: plan[g],
                actual: actual[g],
            }),
        }
        last_j = j;
    }
    deviations
}
