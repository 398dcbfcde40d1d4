//! Follows a race sample by sample: where the car is, time ahead of or behind the
//! plan, energy against it, the projected finish; at each lap line the laps left
//! are re-planned from the measured state ([`crate::opt::replan`]) and the plan
//! followed from then on is the new one.
//!
//! The race distance is the logged `distance_m`, or GPS fixes placed on the track
//! as they come ([`LivePlacer`]). The race clock starts where that distance
//! crosses the start line (samples before it are the grid). Lap lines are placed by the track's length on the
//! logged race distance, the time, speed and energy there interpolated between
//! samples, as the post-race comparison cuts laps ([`crate::fit::log_laps`]). The
//! race is over when the car comes to rest within the rules' distance tolerance of
//! the finish line, or past it.

use serde::Serialize;

use crate::fit::gps_match::LivePlacer;
use crate::io::log_csv::{LogSample, PowerColumn};
use crate::model::{ModelError, Scenario};
use crate::opt::dp::DpSettings;
use crate::opt::replan::{RaceState, Replanner};
use crate::sim::{BrakeMode, Course, TracePoint, simulate_lap};

/// Instructions said in a radio call (the rest are in the event's list).
const RADIO_INSTRUCTIONS: usize = 4;

/// Below this speed the car is at rest, m/s (0.5 km/h, as the lap cutter).
const AT_REST_MPS: f64 = 0.5 / 3.6;

/// The plan being followed: its trace by race distance (race clock, energy from
/// the race start).
#[derive(Debug, Clone)]
struct Reference {
    trace: Vec<TracePoint>,
}

impl Reference {
    /// The plan's race clock and energy at race distance `race_m` (interpolated).
    fn at(&self, race_m: f64) -> (f64, f64) {
        let t = &self.trace;
        let i = t.partition_point(|p| p.s_m < race_m);
        if i == 0 {
            return (t[0].t_s, t[0].energy_j);
        }
        if i >= t.len() {
            let p = t[t.len() - 1];
            return (p.t_s, p.energy_j);
        }
        let (a, b) = (t[i - 1], t[i]);
        let f = if b.s_m > a.s_m {
            (race_m - a.s_m) / (b.s_m - a.s_m)
        } else {
            1.0
        };
        (
            a.t_s + f * (b.t_s - a.t_s),
            a.energy_j + f * (b.energy_j - a.energy_j),
        )
    }

    /// The plan's finish: race clock and energy.
    fn end(&self) -> (f64, f64) {
        let p = self.trace[self.trace.len() - 1];
        (p.t_s, p.energy_j)
    }
}

/// Where the car is against the plan, at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Position {
    /// The log's line.
    pub line: u64,
    /// Race clock, s.
    pub race_s: f64,
    /// 1-based.
    pub lap: usize,
    pub lap_m: f64,
    pub race_m: f64,
    pub speed_kmh: f64,
    /// Net energy since the start, J.
    pub energy_j: f64,
    /// Time ahead of the plan at this distance, s (negative: behind).
    pub ahead_s: f64,
    /// Energy spent beyond the plan's at this distance, J (negative: less).
    pub energy_over_plan_j: f64,
    /// The finish if the rest goes as the plan: race clock, s, and energy, J.
    pub projected_finish_s: f64,
    pub projected_energy_j: f64,
    /// Whether the projected finish is over the race-time limit.
    pub finish_at_risk: bool,
}

/// A re-plan of the laps left, made at a lap line (or on request).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Replanned {
    /// The lap it is for (1-based): the one the car is on.
    pub lap: usize,
    pub race_s: f64,
    pub speed_kmh: f64,
    /// How far ahead of the plan followed until now the car was at the line, s.
    pub ahead_s: f64,
    pub solve_s: f64,
    pub feasible: bool,
    pub legal: bool,
    pub broken: Vec<&'static str>,
    pub projected_race_time_s: f64,
    pub projected_energy_j: f64,
    /// The laps left as planned before, from the same state, J: what driving the
    /// old plan would cost from here were it still on time.
    pub previous_projection_j: f64,
    /// The lap's instructions, as on the briefing.
    pub instructions: Vec<String>,
    /// The call to the driver.
    pub radio: String,
}

/// A lap completed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LapDone {
    pub lap: usize,
    pub time_s: f64,
    pub energy_j: f64,
    pub end_speed_kmh: f64,
}

/// The race over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Finished {
    pub race_s: f64,
    pub energy_j: f64,
    pub race_m: f64,
    /// Within the race-time limit and the finish's distance tolerance.
    pub on_time: bool,
}

/// What a sample tells.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    Position(Position),
    Lap(LapDone),
    Replan(Replanned),
    Finish(Finished),
}

/// The race's follower.
pub struct Follower {
    scenario: Scenario,
    brake: BrakeMode,
    /// The race's transitions, built once for every re-plan.
    replanner: Replanner,
    reference: Reference,
    /// The time limit's multiplier of the plan followed (re-plans start near it).
    lambda_j_per_s: f64,
    power: PowerColumn,
    /// The previous sample on the race (after the start line): its race clock,
    /// distance, speed and energy.
    last: Option<Mark>,
    /// The previous sample as logged (for the energy integral and the start line),
    /// and its race distance.
    prev: Option<LogSample>,
    prev_d: Option<f64>,
    /// Energy since the log began, J (power integrated, or the counter's).
    log_energy_j: f64,
    /// The energy counter's first value, J (where the log has one).
    first_counter_j: Option<f64>,
    /// Places GPS-only samples on the track as they come.
    placer: Option<LivePlacer>,
    /// Log time and energy at the start line.
    start: Option<(f64, f64)>,
    /// Laps whose line has been crossed; the start of the current lap.
    laps_done: usize,
    lap_start: Mark,
    finished: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Mark {
    race_s: f64,
    race_m: f64,
    speed_mps: f64,
    energy_j: f64,
}

impl Follower {
    /// Follows the race of `scenario` against its DP plan from rest.
    pub fn new(
        scenario: &Scenario,
        brake: BrakeMode,
        settings: DpSettings,
        power: PowerColumn,
    ) -> Self {
        let replanner = Replanner::new(scenario, brake, &settings);
        let o = replanner.plan_race();
        let course = Course::new(scenario);
        let mut trace = Vec::new();
        simulate_lap(scenario, &course, &o.z, brake, Some(&mut trace));
        Self {
            scenario: scenario.clone(),
            brake,
            replanner,
            reference: Reference { trace },
            lambda_j_per_s: o.lambda_j_per_s,
            power,
            last: None,
            prev: None,
            prev_d: None,
            log_energy_j: 0.0,
            first_counter_j: None,
            placer: None,
            start: None,
            laps_done: 0,
            lap_start: Mark {
                race_s: 0.0,
                race_m: 0.0,
                speed_mps: 0.0,
                energy_j: 0.0,
            },
            finished: false,
        }
    }

    /// Whether the race is over (later samples are ignored).
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The next sample; the events it brings, in order. A sample with neither a
    /// logged distance nor a GPS fix to place (before the first fix) is refused.
    pub fn feed(&mut self, sample: &LogSample) -> Result<Vec<Event>, ModelError> {
        let mut events = Vec::new();
        if self.finished {
            return Ok(events);
        }
        let d = match sample.distance_m {
            Some(d) => d,
            None => self.place_by_gps(sample)?,
        };
        self.add_energy(sample);
        let prev = self.prev.replace(*sample);
        let prev_d = self.prev_d.replace(d);
        // The start line: the first crossing of distance 0 (interpolated).
        if self.start.is_none() {
            if d < 0.0 {
                return Ok(events);
            }
            let (t0, e0) = match (prev, prev_d) {
                (Some(p), Some(pd)) if pd < 0.0 => {
                    let f = -pd / (d - pd);
                    (
                        p.t_s + f * (sample.t_s - p.t_s),
                        self.energy_before(&p, sample, f),
                    )
                }
                _ => (sample.t_s, self.log_energy_j),
            };
            self.start = Some((t0, e0));
        }
        let (t0, e0) = self.start.unwrap_or((sample.t_s, 0.0));
        let here = Mark {
            race_s: sample.t_s - t0,
            race_m: d,
            speed_mps: sample.speed_mps,
            energy_j: self.log_energy_j - e0,
        };
        let before = self.last.replace(here).unwrap_or(here);
        self.lap_lines(&before, &here, &mut events);
        if self.is_finish(&here) {
            self.finish(&here, &mut events);
        } else {
            events.push(Event::Position(self.position(sample.line, &here)));
        }
        Ok(events)
    }

    /// The race distance of a sample with GPS positions only, placed as it comes.
    fn place_by_gps(&mut self, sample: &LogSample) -> Result<f64, ModelError> {
        let here = format!("line {}", sample.line);
        if self.placer.is_none() {
            if sample.lat_lon_deg.is_none() {
                return Err(ModelError::invalid(
                    "telemetry",
                    here,
                    "following a race needs the race distance (distance_m) or GPS \
                     (latitude_deg, longitude_deg) in every sample",
                ));
            }
            let placer = LivePlacer::new(&self.scenario.track, "telemetry")
                .map_err(|e| ModelError::invalid("telemetry", here.clone(), e.to_string()))?;
            self.placer = Some(placer);
        }
        let track = &self.scenario.track;
        match self.placer.as_mut() {
            // (The error names the line and the fix.)
            Some(p) => p
                .place(track, "telemetry", sample)
                .map_err(|e| ModelError::invalid("telemetry", "GPS", e.to_string())),
            None => Err(ModelError::invalid("telemetry", here, "no GPS placer")),
        }
    }

    /// The energy a counter or the power integral gives up to this sample.
    fn add_energy(&mut self, s: &LogSample) {
        match (self.power, self.prev) {
            (PowerColumn::Energy, _) => {
                if let Some(e) = s.energy_j {
                    // The counter from its first value.
                    let first = *self.first_counter_j.get_or_insert(e);
                    self.log_energy_j = e - first;
                }
            }
            (_, Some(p)) => {
                let (a, b) = (p.power_w.unwrap_or(0.0), s.power_w.unwrap_or(0.0));
                self.log_energy_j += 0.5 * (a + b) * (s.t_s - p.t_s);
            }
            (_, None) => {}
        }
    }

    /// The log energy a fraction `f` of the way from `p` to `s` (the energy of
    /// `s` is already booked).
    fn energy_before(&self, p: &LogSample, s: &LogSample, f: f64) -> f64 {
        let step_j = match self.power {
            PowerColumn::Energy => s.energy_j.unwrap_or(0.0) - p.energy_j.unwrap_or(0.0),
            _ => 0.5 * (p.power_w.unwrap_or(0.0) + s.power_w.unwrap_or(0.0)) * (s.t_s - p.t_s),
        };
        self.log_energy_j - step_j * (1.0 - f)
    }

    fn length_m(&self) -> f64 {
        self.scenario.track.length_m()
    }

    /// Every lap line crossed between `a` and `b` (but the finish): the lap done,
    /// and a re-plan of the laps left.
    fn lap_lines(&mut self, a: &Mark, b: &Mark, events: &mut Vec<Event>) {
        let laps = self.scenario.race.laps;
        while self.laps_done + 1 < laps {
            let line_m = (self.laps_done + 1) as f64 * self.length_m();
            if b.race_m < line_m {
                break;
            }
            let f = if b.race_m > a.race_m {
                ((line_m - a.race_m) / (b.race_m - a.race_m)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let mix = |x: f64, y: f64| x + f * (y - x);
            let at_line = Mark {
                race_s: mix(a.race_s, b.race_s),
                race_m: line_m,
                speed_mps: mix(a.speed_mps, b.speed_mps),
                energy_j: mix(a.energy_j, b.energy_j),
            };
            events.push(Event::Lap(self.lap_done(&at_line)));
            self.laps_done += 1;
            self.lap_start = at_line;
            if let Some(r) = self.replan_at(&at_line) {
                events.push(Event::Replan(r));
            }
        }
    }

    fn lap_done(&self, end: &Mark) -> LapDone {
        LapDone {
            lap: self.laps_done + 1,
            time_s: end.race_s - self.lap_start.race_s,
            energy_j: end.energy_j - self.lap_start.energy_j,
            end_speed_kmh: 3.6 * end.speed_mps,
        }
    }

    /// Re-plans the rest of the race from the last sample (on request, mid-lap);
    /// `None` before the start, after the finish, or from a state outside what
    /// can be planned.
    pub fn replan_now(&mut self) -> Option<Replanned> {
        if self.finished {
            return None;
        }
        let m = self.last?;
        self.replan_at(&m)
    }

    /// Re-plans the rest of the race from the state at `m` (a lap line, or any
    /// sample); `None` when the state is outside what can be planned (e.g. a
    /// speed the car cannot have).
    fn replan_at(&mut self, m: &Mark) -> Option<Replanned> {
        let length_m = self.length_m();
        let lap = ((m.race_m / length_m + 1e-9).floor() as usize + 1).min(self.scenario.race.laps);
        let state = RaceState {
            lap,
            lap_m: (m.race_m - (lap - 1) as f64 * length_m).max(0.0),
            speed_mps: m.speed_mps,
            elapsed_s: m.race_s,
            energy_j: m.energy_j,
        };
        let (plan_t, plan_e) = self.reference.at(m.race_m);
        let (_, end_e) = self.reference.end();
        let r = self
            .replanner
            .replan(&state, Some(self.lambda_j_per_s))
            .ok()?;
        self.lambda_j_per_s = r.lambda_j_per_s;
        let instructions: Vec<String> = r
            .lap_instructions(&self.scenario, self.brake, lap)
            .iter()
            .map(|i| i.text())
            .collect();
        let ahead_s = plan_t - m.race_s;
        let limit_s = self.scenario.race_time_max_s();
        let radio = radio_call(
            lap,
            self.scenario.race.laps,
            ahead_s,
            &r,
            limit_s,
            &instructions,
        );
        let mut trace = r.trace(&self.scenario, self.brake);
        for p in &mut trace {
            p.energy_j += m.energy_j;
        }
        if trace.len() >= 2 {
            self.reference = Reference { trace };
        }
        Some(Replanned {
            lap,
            race_s: m.race_s,
            speed_kmh: 3.6 * m.speed_mps,
            ahead_s,
            solve_s: r.solve_s,
            feasible: r.feasible,
            legal: r.legal,
            broken: r.broken.clone(),
            projected_race_time_s: r.projected_race_time_s,
            projected_energy_j: r.projected_energy_j,
            previous_projection_j: m.energy_j + (end_e - plan_e),
            instructions,
            radio,
        })
    }

    /// At rest within the finish's tolerance of the last line, or past it.
    fn is_finish(&self, m: &Mark) -> bool {
        let end_m = self.scenario.race_length_m();
        m.race_m >= end_m
            || (m.speed_mps < AT_REST_MPS
                && m.race_m >= end_m - self.scenario.limits.distance_tolerance_m)
    }

    fn finish(&mut self, m: &Mark, events: &mut Vec<Event>) {
        self.finished = true;
        events.push(Event::Lap(self.lap_done(m)));
        self.laps_done += 1;
        events.push(Event::Finish(Finished {
            race_s: m.race_s,
            energy_j: m.energy_j,
            race_m: m.race_m,
            on_time: m.race_s <= self.scenario.race_time_max_s(),
        }));
    }

    fn position(&self, line: u64, m: &Mark) -> Position {
        let (plan_t, plan_e) = self.reference.at(m.race_m);
        let (end_t, end_e) = self.reference.end();
        let lap = ((m.race_m / self.length_m()).floor() as usize).min(self.scenario.race.laps - 1);
        let projected_finish_s = m.race_s + (end_t - plan_t);
        Position {
            line,
            race_s: m.race_s,
            lap: lap + 1,
            lap_m: m.race_m - lap as f64 * self.length_m(),
            race_m: m.race_m,
            speed_kmh: 3.6 * m.speed_mps,
            energy_j: m.energy_j,
            ahead_s: plan_t - m.race_s,
            energy_over_plan_j: m.energy_j - plan_e,
            projected_finish_s,
            projected_energy_j: m.energy_j + (end_e - plan_e),
            finish_at_risk: projected_finish_s > self.scenario.race_time_max_s(),
        }
    }
}

/// The call to the driver at the start of lap `lap`: how they stand, what the lap
/// holds, and the finish it leads to.
fn radio_call(
    lap: usize,
    laps: usize,
    ahead_s: f64,
    r: &crate::opt::replan::Replan,
    limit_s: f64,
    instructions: &[String],
) -> String {
    let stand = if ahead_s.abs() < 0.5 {
        "on the plan".to_string()
    } else if ahead_s > 0.0 {
        format!("{ahead_s:.0} s ahead")
    } else {
        format!("{:.0} s behind", -ahead_s)
    };
    let finish = if r.feasible && r.legal {
        format!("finish {:.0} s to spare", limit_s - r.projected_race_time_s)
    } else {
        format!(
            "FINISH AT RISK ({}): drive the fastest you can",
            if r.broken.is_empty() {
                "no time to spare".to_string()
            } else {
                r.broken.join(", ")
            }
        )
    };
    // What a driver can take in at the line: the first few instructions.
    let said = instructions.len().min(RADIO_INSTRUCTIONS);
    let more = if instructions.len() > said {
        format!(", then {} more", instructions.len() - said)
    } else {
        String::new()
    };
    format!(
        "Lap {lap} of {laps}, {stand}. {}{more}. {finish}.",
        instructions[..said].join(", ")
    )
}
