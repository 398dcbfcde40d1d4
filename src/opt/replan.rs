//! Plans from a mid-race state: the DP of the rest of the race from any lap,
//! position, speed and race clock, honouring the stops still to make, the finish
//! and the race time ([`replan`]).
//!
//! The plan's decisions are per strategy segment: from a position inside one, the
//! car is taken to coast to the segment's end (at most a segment length; the
//! energy and time of it are the plan's), where the plan starts.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;

use super::dp::{DpOutcome, DpSettings, Prepared, optimize_from};
use crate::model::{ModelError, Scenario};
use crate::sim::instructions::{Instruction, instructions};
use crate::sim::lap::simulate_from;
use crate::sim::rules::Shortfalls;
use crate::sim::{
    Action, BrakeMode, Course, LapState, LapStepper, LapSummary, TracePoint, lap_trace,
};

/// Where the car is in the race, as measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RaceState {
    /// The lap it is on, 1-based.
    pub lap: usize,
    /// Distance into that lap, m.
    pub lap_m: f64,
    pub speed_mps: f64,
    /// The race clock, s.
    pub elapsed_s: f64,
    /// Net electric energy spent so far, J (added to the projection).
    pub energy_j: f64,
}

/// A plan for the rest of the race and what it projects.
#[derive(Debug, Clone, Serialize)]
pub struct Replan {
    pub from: RaceState,
    /// The race segment the plan starts at, and its race distance, m.
    pub from_segment: usize,
    pub from_race_m: f64,
    /// One action per race segment; the entries before `from_segment` are not part
    /// of the plan (coasts).
    #[serde(skip)]
    pub z: Vec<Action>,
    /// The rest of the race as simulated from the state: its time is the race
    /// clock at the finish, its energies those spent from the state on.
    #[serde(skip)]
    pub summary: LapSummary,
    /// The state the plan starts from (at the start of `from_segment`).
    #[serde(skip)]
    pub start: LapState,
    /// Whether the plan meets the race time (less the drivability margin).
    pub feasible: bool,
    /// Whether the rest of the race as simulated breaks no rule.
    pub legal: bool,
    /// The rules it breaks, if any.
    pub broken: Vec<&'static str>,
    pub projected_race_time_s: f64,
    /// Energy so far plus the rest's.
    pub projected_energy_j: f64,
    /// The rest's energy alone, J.
    pub rest_energy_j: f64,
    pub lambda_j_per_s: f64,
    /// Wall time of the solve, s.
    pub solve_s: f64,
}

impl RaceState {
    /// Refuses a state outside the race: a lap beyond its laps, a position beyond
    /// the lap, a negative or non-finite speed, clock or energy.
    pub fn validate(&self, scenario: &Scenario) -> Result<(), ModelError> {
        let laps = scenario.race.laps;
        let length_m = scenario.track.length_m();
        if self.lap == 0 || self.lap > laps {
            return Err(ModelError::parameter(
                "from_lap",
                format!("expected a lap from 1 to {laps}, found {}", self.lap),
            ));
        }
        if !(self.lap_m.is_finite() && (0.0..length_m).contains(&self.lap_m)) {
            return Err(ModelError::parameter(
                "from_m",
                format!(
                    "expected a distance into the lap from 0 to {length_m:.1} m, found {}",
                    self.lap_m
                ),
            ));
        }
        for (field, v) in [
            ("from_speed", self.speed_mps),
            ("elapsed_s", self.elapsed_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::parameter(
                    field,
                    format!("expected a number ≥ 0, found {v}"),
                ));
            }
        }
        if !self.energy_j.is_finite() {
            return Err(ModelError::parameter(
                "energy_j",
                format!("expected a number, found {}", self.energy_j),
            ));
        }
        let top_mps = scenario.top_speed_flat_mps() + super::dp::TOP_SPEED_HEADROOM_MPS;
        if self.speed_mps > top_mps {
            return Err(ModelError::parameter(
                "from_speed",
                format!(
                    "{:.1} km/h is beyond what the car reaches ({:.1} km/h)",
                    3.6 * self.speed_mps,
                    3.6 * top_mps
                ),
            ));
        }
        Ok(())
    }

    /// Race distance, m.
    pub fn race_m(&self, scenario: &Scenario) -> f64 {
        (self.lap - 1) as f64 * scenario.track.length_m() + self.lap_m
    }
}

/// The state the plan starts from, and its segment: where the position is a
/// segment's start, the state there; inside a segment, the car coasts to the
/// segment's end (at most one segment length), where the plan starts. The stops
/// before the position count as made.
fn start_state(
    course: &Course,
    stepper: &LapStepper,
    state: &RaceState,
    race_m: f64,
) -> (usize, LapState) {
    let steps = course.s_m.len();
    let step = course
        .s_m
        .partition_point(|&s| s <= race_m + 1e-9)
        .saturating_sub(1)
        .min(steps - 1);
    let segment = course.segment[step];
    let mut st = stepper.state_at(state.speed_mps, race_m);
    st.t_s = state.elapsed_s;
    st.stops_made = st.next_stop as u32;
    let segment_start_m = course.s_m[course.segment_first_step[segment]];
    let at_segment_start = |mut st: LapState| {
        st.s_m = segment_start_m;
        (segment, st)
    };
    let last_segment = course.segment[steps - 1];
    // At a segment's start; or where a coast would not carry the car to its end
    // (at rest, in the last segment): the plan starts at this segment's start.
    if race_m - segment_start_m < 1e-6 || segment == last_segment || state.speed_mps < 0.5 {
        return at_segment_start(st);
    }
    let mut coasted = st;
    for i in step..course.segment_first_step[segment + 1] {
        if stepper.advance(&mut coasted, i, Action::Coast, &mut None) {
            return at_segment_start(st);
        }
    }
    coasted.stops_made = coasted.next_stop as u32;
    (segment + 1, coasted)
}

/// The DP of the rest of the race from `state` (checked first).
pub fn replan(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
    state: &RaceState,
) -> Result<Replan, ModelError> {
    replan_near(scenario, brake, settings, state, None)
}

/// As [`replan`], the search for the time limit's multiplier started around
/// `hint_lambda` (the plan being followed's [`Replan::lambda_j_per_s`] or
/// [`crate::opt::dp::DpOutcome::lambda_j_per_s`]): a re-plan of a race that goes
/// about as planned needs fewer solves. Builds the DP's transitions of the laps
/// left first; a race re-planned again and again keeps them in a [`Replanner`].
pub fn replan_near(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
    state: &RaceState,
    hint_lambda: Option<f64>,
) -> Result<Replan, ModelError> {
    state.validate(scenario)?;
    let started = Instant::now();
    let course = Course::new(scenario);
    let (segment, start) = start_of(scenario, &course, brake, state);
    let never = AtomicBool::new(false);
    let o = optimize_from(
        scenario,
        &course,
        brake,
        settings,
        segment,
        start,
        hint_lambda,
        &never,
    )
    .expect("a run that is never cancelled finishes");
    Ok(assemble(
        scenario, &course, state, segment, start, o, started,
    ))
}

/// Re-plans of one race: the DP's transitions of the whole race are built once
/// (about as long as a solve's table), so that each re-plan from a measured state
/// is only the search for its multiplier ([`Replanner::replan`]). `race follow`
/// and the app's Race day tab keep one per race.
pub struct Replanner {
    scenario: Scenario,
    course: Course,
    brake: BrakeMode,
    prepared: Prepared,
}

impl Replanner {
    /// The re-planner of `scenario`'s race with `settings`' grid.
    pub fn new(scenario: &Scenario, brake: BrakeMode, settings: &DpSettings) -> Self {
        let course = Course::new(scenario);
        let never = AtomicBool::new(false);
        let prepared = Prepared::new(scenario, &course, brake, settings, &never)
            .expect("a build that is never cancelled finishes");
        Self {
            scenario: scenario.clone(),
            course,
            brake,
            prepared,
        }
    }

    /// The scenario it plans for.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The DP plan of the whole race from rest on the start line, on the
    /// transitions built once: the same as
    /// [`crate::opt::dp::optimize_strategy_dp`] with these settings.
    pub fn plan_race(&self) -> DpOutcome {
        let never = AtomicBool::new(false);
        (self.prepared)
            .optimize_from(
                &self.scenario,
                &self.course,
                self.brake,
                0,
                LapState::at_rest(),
                None,
                &never,
            )
            .expect("a run that is never cancelled finishes")
    }

    /// As [`replan_near`], on the transitions built once: the same plan, without
    /// building them again.
    pub fn replan(
        &self,
        state: &RaceState,
        hint_lambda: Option<f64>,
    ) -> Result<Replan, ModelError> {
        let scenario = &self.scenario;
        state.validate(scenario)?;
        let started = Instant::now();
        let (segment, start) = start_of(scenario, &self.course, self.brake, state);
        let never = AtomicBool::new(false);
        let o = (self.prepared)
            .optimize_from(
                scenario,
                &self.course,
                self.brake,
                segment,
                start,
                hint_lambda,
                &never,
            )
            .expect("a run that is never cancelled finishes");
        Ok(assemble(
            scenario,
            &self.course,
            state,
            segment,
            start,
            o,
            started,
        ))
    }
}

/// The race segment the plan from `state` starts at and the state there.
fn start_of(
    scenario: &Scenario,
    course: &Course,
    brake: BrakeMode,
    state: &RaceState,
) -> (usize, LapState) {
    let stepper = LapStepper::new(scenario, course, brake);
    start_state(course, &stepper, state, state.race_m(scenario))
}

/// The re-plan from the DP's answer `o` from `start` at `segment`.
fn assemble(
    scenario: &Scenario,
    course: &Course,
    state: &RaceState,
    segment: usize,
    start: LapState,
    o: DpOutcome,
    started: Instant,
) -> Replan {
    let shortfalls = Shortfalls::of(scenario, &o.summary);
    Replan {
        from: *state,
        from_segment: segment,
        from_race_m: course.s_m[course.segment_first_step[segment]],
        feasible: o.feasible,
        legal: shortfalls.is_legal(),
        broken: broken_rules(&shortfalls),
        projected_race_time_s: o.summary.lap_time_s,
        projected_energy_j: state.energy_j + o.summary.energy_j,
        rest_energy_j: o.summary.energy_j,
        lambda_j_per_s: o.lambda_j_per_s,
        solve_s: started.elapsed().as_secs_f64(),
        z: o.z,
        summary: o.summary,
        start,
    }
}

impl Replan {
    /// The plan's trace from its start to the finish (race distances; energy from
    /// the start on).
    pub fn trace(&self, scenario: &Scenario, brake: BrakeMode) -> Vec<TracePoint> {
        let course = Course::new(scenario);
        let mut trace = Vec::new();
        simulate_from(
            scenario,
            &course,
            &self.z,
            brake,
            self.start,
            self.from_segment,
            Some(&mut trace),
        );
        trace
    }

    /// The instructions of race lap `lap` (1-based) of the plan, as on the briefing,
    /// from where the plan starts in it.
    pub fn lap_instructions(
        &self,
        scenario: &Scenario,
        brake: BrakeMode,
        lap: usize,
    ) -> Vec<Instruction> {
        let length_m = scenario.track.length_m();
        let per_lap = scenario.segments_per_lap();
        let rules = scenario.segment_rules();
        let (a, b) = ((lap - 1) * per_lap, (lap * per_lap).min(self.z.len()));
        if lap == 0 || a >= b {
            return Vec::new();
        }
        let trace = lap_trace(&self.trace(scenario, brake), lap - 1, length_m);
        let from_lap_m = self.from_race_m - (lap - 1) as f64 * length_m;
        instructions(
            &self.z[a..b],
            &rules[a..b],
            &trace,
            scenario.limits.segment_m,
            &scenario.race.stops_m,
        )
        .into_iter()
        .filter(|i| i.to_m > from_lap_m + 1e-9)
        .filter_map(|mut i| {
            // What began before the plan's start begins there (or is gone).
            if i.from_m < from_lap_m {
                i.from_m = from_lap_m;
                if i.to_m - i.from_m < 0.5 * scenario.limits.segment_m {
                    return None;
                }
            }
            Some(i)
        })
        .collect()
    }
}

/// The names of the rules a run's shortfalls break.
fn broken_rules(f: &Shortfalls) -> Vec<&'static str> {
    [
        (f.stalled, "stalled"),
        (f.time_over_s > 0.0, "race time"),
        (f.distance_short_m > 0.0, "short of the finish"),
        (f.distance_past_m > 0.0, "past the finish"),
        (f.final_speed_over_kmh > 0.0, "finish speed"),
        (f.stops_missing > 0, "stop missed"),
        (f.stop_outside_m > 0.0, "stop outside its box"),
        (f.stop_missed_speed_kmh > 0.0, "stop line crossed"),
    ]
    .into_iter()
    .filter_map(|(broken, name)| broken.then_some(name))
    .collect()
}
