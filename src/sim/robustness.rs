//! A plan as a driver drives it: Monte Carlo of execution error and an uncertain
//! car. The driver follows the briefing's instructions, not the 10 m array: the
//! switches a driver makes by the track (the start and end of a pulse stretch, a
//! long coast, a single drive) are missed by a distance drawn N(0, `switch_sd_m`);
//! the switches a driver makes by the speedometer (inside a pulse stretch, and
//! where a drive-off ends) happen when the car's own speed, in this run, reaches
//! the planned speed off by a draw N(0, `speed_sd_kmh`) (the driver watches for
//! it over the stretch where the plan's speed approaches it); every such switch
//! comes `reaction_s` late (the distance the car covers meanwhile). In a braking
//! zone the brake acts by the torque function as in every plan; the driver starts
//! it by the distance left to the line, scaled by the car's braking distances
//! from the speed it has and the speed planned, and takes the friction brake
//! where the car would otherwise run past the line (a driver's stop at a line).
//! The car's mass, its resistance ratio and a steady wind (each
//! component, from east and from north, drawn) change per run.
//!
//! Run `k` draws from its own stream of seed `seed` (ChaCha8, stream `k`), so a
//! result does not depend on the thread count, and two plans see the same draws
//! run by run (common random numbers).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use super::course::Course;
use super::drivable::{Run, runs};
use super::instructions::LONG_COAST_M;
use super::lap::{LapSummary, simulate_lap};
use super::rules::verdict;
use super::stepper::{LapState, LapStepper};
use super::strategy::{Action, BrakeMode};
use crate::model::{Scenario, SegmentRule};

/// How much longer than planned a braking distance in a braking zone may grow
/// before the driver uses the friction brake, m.
const HOLD_TOLERANCE_M: f64 = 1e-6;
/// The room a driver keeps between where the car would come to rest and the
/// line before reaching for the friction brake, m.
const BRAKING_RESERVE_M: f64 = 1.5;
/// The most runs per chunk of work (one copy of the scenario and course each).
const MAX_CHUNK: usize = 250;
/// A moved switch keeps at least this much of the runs beside it, m.
const MIN_RUN_M: f64 = 2.0;

/// How far the driver and the car stray from the plan's model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spreads {
    /// Standard deviation of a switch made by the track, m.
    pub switch_sd_m: f64,
    /// Standard deviation of a switch made by the speedometer, km/h.
    pub speed_sd_kmh: f64,
    /// The driver's delay at every switch, s.
    pub reaction_s: f64,
    /// Standard deviation of the car's mass (driver, ballast), kg.
    pub mass_sd_kg: f64,
    /// Relative standard deviation of the resistance ratio (tyres, temperature).
    pub resistance_sd: f64,
    /// Standard deviation of each component of a steady wind, m/s.
    pub wind_sd_mps: f64,
}

impl Spreads {
    /// The defaults (docs/robustness.md gives their sources): switches within
    /// 10–20 m and speeds within 1–2 km/h as drivers report them, a quarter-second
    /// reaction, a kilogram of mass, 3 % of resistance, 1 m/s of wind.
    pub const DEFAULT: Spreads = Spreads {
        switch_sd_m: 15.0,
        speed_sd_kmh: 1.5,
        reaction_s: 0.25,
        mass_sd_kg: 1.0,
        resistance_sd: 0.03,
        wind_sd_mps: 1.0,
    };

    /// No spread at all: every run is the nominal plan.
    pub const ZERO: Spreads = Spreads {
        switch_sd_m: 0.0,
        speed_sd_kmh: 0.0,
        reaction_s: 0.0,
        mass_sd_kg: 0.0,
        resistance_sd: 0.0,
        wind_sd_mps: 0.0,
    };

    /// Each spread with the command-line option that sets it.
    fn named(&self) -> [(&'static str, f64); 6] {
        [
            ("--switch-sd-m", self.switch_sd_m),
            ("--speed-sd-kmh", self.speed_sd_kmh),
            ("--reaction-s", self.reaction_s),
            ("--mass-sd-kg", self.mass_sd_kg),
            ("--resistance-sd", self.resistance_sd),
            ("--wind-sd-mps", self.wind_sd_mps),
        ]
    }

    /// Refuses a negative or non-finite spread, naming its option.
    pub fn validate(&self) -> Result<(), RobustnessError> {
        for (option, value) in self.named() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(RobustnessError::Spread { option, value });
            }
        }
        if self.resistance_sd > 0.5 {
            return Err(RobustnessError::Spread {
                option: "--resistance-sd",
                value: self.resistance_sd,
            });
        }
        Ok(())
    }
}

/// Input the Monte Carlo refuses.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    #[error("{option}: expected a finite spread ≥ 0 (at most 0.5 for a ratio), found {value}")]
    Spread { option: &'static str, value: f64 },
    #[error("--runs: expected at least 1 run")]
    NoRuns,
    #[error("the plan has {found} values but the scenario's race needs {expected}")]
    PlanLength { found: usize, expected: usize },
}

/// How a driver knows where a switch is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cue {
    /// Driven as planned (braking zones, stops, the zone rules).
    Fixed,
    /// By the track (a marker, a corner).
    Place,
    /// By the speedometer.
    Speed,
    /// The brake at a line (a stop, the finish): by the distance left to it.
    Line,
}

/// A switch between two runs of the plan, as the nominal run meets it.
#[derive(Debug, Clone, Copy)]
struct Switch {
    /// Race distance, m (a step boundary).
    at_m: f64,
    cue: Cue,
    /// Nominal speed there, m/s.
    speed_mps: f64,
    /// For a speed cue: whether the speed rises to it (the run before drives),
    /// and the step where the driver starts watching for it: the start of the
    /// stretch before it over which the plan's speed is still short of it.
    rising: bool,
    watch_from_step: usize,
    /// The latest the switch may come: [`MIN_RUN_M`] before the next one, m.
    latest_m: f64,
    /// For a brake at a line: where its braking zone starts (the earliest the
    /// brake may act) and the line, m.
    zone_from_m: f64,
    line_m: f64,
}

/// The statistics of one quantity over the runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    pub mean: f64,
    pub sd: f64,
    pub p5: f64,
    pub p50: f64,
    pub p95: f64,
}

impl Stats {
    /// Of `values` (sorted here); percentiles interpolated between order statistics.
    pub fn of(values: &[f64]) -> Stats {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        let pct = |p: f64| {
            if v.is_empty() {
                return f64::NAN;
            }
            let r = p * (v.len() - 1) as f64;
            let (i, f) = (r.floor() as usize, r - r.floor());
            let j = (i + 1).min(v.len() - 1);
            v[i] + (v[j] - v[i]) * f
        };
        Stats {
            mean,
            sd,
            p5: pct(0.05),
            p50: pct(0.5),
            p95: pct(0.95),
        }
    }
}

/// One run as the driver drove it.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenRun {
    pub energy_j: f64,
    pub time_s: f64,
    pub legal: bool,
    pub on_time: bool,
    /// The rules it broke, by name.
    pub broken: Vec<&'static str>,
}

/// How often a rule was broken.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Broken {
    pub rule: &'static str,
    pub runs: usize,
    pub share: f64,
}

/// The Monte Carlo's answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robustness {
    pub runs: usize,
    pub seed: u64,
    pub spreads: Spreads,
    /// The plan as planned.
    pub nominal_energy_j: f64,
    pub nominal_time_s: f64,
    pub energy_j: Stats,
    pub time_s: Stats,
    /// Share of runs that finish within the race-time limit (and finish).
    pub p_on_time: f64,
    /// Share of runs that meet every rule.
    pub p_legal: f64,
    pub broken: Vec<Broken>,
    /// Every run's energy and time, in run order (for histograms).
    #[serde(skip)]
    pub driven: Vec<DrivenRun>,
}

/// The plan `z` of `scenario`, driven `runs` times under `spreads`.
pub fn drive_plan(
    scenario: &Scenario,
    brake: BrakeMode,
    z: &[Action],
    spreads: &Spreads,
    runs: usize,
    seed: u64,
) -> Result<Robustness, RobustnessError> {
    Trials::new(scenario, brake, *spreads, runs, seed)?.drive(z)
}

/// One Monte Carlo set-up (scenario, spreads, runs, seed) for driving plans: the
/// course is built once, and every plan driven meets the same draws run by run.
pub struct Trials<'a> {
    scenario: &'a Scenario,
    course: Course,
    brake: BrakeMode,
    spreads: Spreads,
    runs: usize,
    seed: u64,
}

impl<'a> Trials<'a> {
    /// Checks the spreads and the run count.
    pub fn new(
        scenario: &'a Scenario,
        brake: BrakeMode,
        spreads: Spreads,
        runs: usize,
        seed: u64,
    ) -> Result<Self, RobustnessError> {
        spreads.validate()?;
        if runs == 0 {
            return Err(RobustnessError::NoRuns);
        }
        Ok(Self {
            scenario,
            course: Course::new(scenario),
            brake,
            spreads,
            runs,
            seed,
        })
    }

    /// The plan `z` driven every run.
    pub fn drive(&self, z: &[Action]) -> Result<Robustness, RobustnessError> {
        let (scenario, course, brake, runs) = (self.scenario, &self.course, self.brake, self.runs);
        let expected = scenario.segment_count();
        if z.len() != expected {
            return Err(RobustnessError::PlanLength {
                found: z.len(),
                expected,
            });
        }
        let nominal = simulate_lap(scenario, course, z, brake, None);
        let driver = Driver::new(
            scenario,
            course,
            z,
            &step_speeds(scenario, course, z, brake),
        );
        // Chunks only share out the work: every run draws from its own stream.
        let chunk = runs
            .div_ceil(4 * rayon::current_num_threads())
            .clamp(8, MAX_CHUNK);
        let driven: Vec<DrivenRun> = (0..runs.div_ceil(chunk))
            .into_par_iter()
            .map(|c| {
                let mut car = scenario.clone();
                let mut road = course.clone();
                (c * chunk..((c + 1) * chunk).min(runs))
                    .map(|k| {
                        driver.drive(
                            scenario,
                            course,
                            &mut car,
                            &mut road,
                            brake,
                            &self.spreads,
                            self.seed,
                            k,
                        )
                    })
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
            .into_iter()
            .flatten()
            .collect();
        Ok(summarise(&nominal, driven, &self.spreads, self.seed))
    }
}

/// The aggregate of the runs.
fn summarise(
    nominal: &LapSummary,
    driven: Vec<DrivenRun>,
    spreads: &Spreads,
    seed: u64,
) -> Robustness {
    let n = driven.len();
    let energies: Vec<f64> = driven.iter().map(|r| r.energy_j).collect();
    let times: Vec<f64> = driven.iter().map(|r| r.time_s).collect();
    let share = |count: usize| count as f64 / n as f64;
    let mut broken: Vec<Broken> = Vec::new();
    for rule in driven.iter().flat_map(|r| r.broken.iter()) {
        match broken.iter_mut().find(|b| b.rule == *rule) {
            Some(b) => b.runs += 1,
            None => broken.push(Broken {
                rule,
                runs: 1,
                share: 0.0,
            }),
        }
    }
    for b in &mut broken {
        b.share = share(b.runs);
    }
    broken.sort_by(|a, b| b.runs.cmp(&a.runs).then(a.rule.cmp(b.rule)));
    Robustness {
        runs: n,
        seed,
        spreads: *spreads,
        nominal_energy_j: nominal.energy_j,
        nominal_time_s: nominal.lap_time_s,
        energy_j: Stats::of(&energies),
        time_s: Stats::of(&times),
        p_on_time: share(driven.iter().filter(|r| r.on_time).count()),
        p_legal: share(driven.iter().filter(|r| r.legal).count()),
        broken,
        driven,
    }
}

/// The plan's speed at the start of every course step, m/s (as
/// [`simulate_lap`] runs it; NaN after the run ends).
fn step_speeds(scenario: &Scenario, course: &Course, z: &[Action], brake: BrakeMode) -> Vec<f64> {
    let stepper = LapStepper::new(scenario, course, brake);
    let mut st = LapState::at_rest();
    let mut out = vec![f64::NAN; course.s_m.len()];
    for (i, v) in out.iter_mut().enumerate() {
        *v = st.speed_mps;
        if stepper.advance(&mut st, i, z[course.segment[i].min(z.len() - 1)], &mut None) {
            break;
        }
    }
    out
}

/// The plan as the driver reads it: its runs, the switches between them and how
/// each is cued, and the steps' headings for the drawn wind.
struct Driver {
    /// The plan, one action per segment, and its runs.
    z: Vec<Action>,
    runs: Vec<Run>,
    switches: Vec<Switch>,
    /// Each step's (cos, sin) of the heading at its midpoint.
    headings: Vec<(f64, f64)>,
    braking: BrakingDistances,
    /// The plan's speed at the start of every step, m/s (NaN after it ends).
    planned_speed: Vec<f64>,
    /// For every step in a braking zone, the zone's line, m (NaN elsewhere).
    zone_line_m: Vec<f64>,
}

impl Driver {
    fn new(scenario: &Scenario, course: &Course, z: &[Action], speed: &[f64]) -> Self {
        let rules = scenario.segment_rules();
        let plan_runs = runs(&rules, z);
        let braking = BrakingDistances::new(scenario);
        let step_of = |k: usize| course.segment_first_step[k].min(course.s_m.len() - 1);
        let seg_end_m = |k: usize| {
            let i = course.segment_first_step[k + 1];
            course
                .s_m
                .get(i)
                .copied()
                .unwrap_or_else(|| course.step_end_m(course.s_m.len() - 1))
        };
        let mut switches: Vec<Switch> = (1..plan_runs.len())
            .map(|r| {
                let at = step_of(plan_runs[r].first_segment);
                let before = &plan_runs[r - 1];
                let v = speed[at];
                let rising = before.action == Action::Drive;
                let cue = cue(&plan_runs, r, &rules, scenario.limits.segment_m);
                let (zone_first, zone_end) = zone_around(&rules, plan_runs[r].first_segment);
                let (zone_from, line_m) = (step_of(zone_first), seg_end_m(zone_end));
                let watch_from_step = match cue {
                    Cue::Line => {
                        let left_m = line_m - course.s_m[at];
                        let mut from = at;
                        while from > zone_from
                            && !braking.brakes_now(
                                line_m - course.s_m[from - 1],
                                speed[from - 1],
                                left_m,
                                v,
                            )
                        {
                            from -= 1;
                        }
                        from
                    }
                    _ => watch_from(speed, at, v, rising, step_of(before.first_segment)),
                };
                Switch {
                    at_m: course.s_m[at],
                    cue,
                    speed_mps: v,
                    rising,
                    watch_from_step,
                    latest_m: f64::INFINITY,
                    zone_from_m: course.s_m[zone_from],
                    line_m,
                }
            })
            .collect();
        for j in 1..switches.len() {
            switches[j - 1].latest_m = switches[j].at_m - MIN_RUN_M;
        }
        let length = scenario.track.length_m();
        let headings = course
            .s_m
            .iter()
            .zip(&course.ds_m)
            .map(|(s, ds)| {
                let lap_s = (s + 0.5 * ds) - ((s + 0.5 * ds) / length).floor() * length;
                let h = scenario.track.sample_at(lap_s).heading_rad;
                (h.cos(), h.sin())
            })
            .collect();
        Self {
            z: z.to_vec(),
            runs: plan_runs,
            switches,
            headings,
            braking,
            planned_speed: speed.to_vec(),
            zone_line_m: (0..course.s_m.len())
                .map(|i| {
                    if course.in_zone[i] {
                        seg_end_m(zone_around(&rules, course.segment[i]).1)
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
        }
    }

    /// Run `k`: the car and the switches drawn, the race driven step by step.
    #[allow(clippy::too_many_arguments)]
    fn drive(
        &self,
        scenario: &Scenario,
        course: &Course,
        car: &mut Scenario,
        road: &mut Course,
        brake: BrakeMode,
        spreads: &Spreads,
        seed: u64,
        k: usize,
    ) -> DrivenRun {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(k as u64);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let (dm, dr, we, wn) = (normal(), normal(), normal(), normal());
        car.vehicle = scenario.vehicle.clone();
        if spreads.mass_sd_kg > 0.0 || spreads.resistance_sd > 0.0 {
            car.vehicle.mass_kg = (scenario.vehicle.mass_kg + spreads.mass_sd_kg * dm).max(1.0);
            car.vehicle.resistance.ratio =
                scenario.vehicle.resistance.ratio * (1.0 + spreads.resistance_sd * dr).max(0.1);
            car.refresh_road_load();
        }
        if spreads.wind_sd_mps > 0.0 {
            let (e, n) = (spreads.wind_sd_mps * we, spreads.wind_sd_mps * wn);
            for ((w, base), (c, s)) in road
                .headwind_mps
                .iter_mut()
                .zip(&course.headwind_mps)
                .zip(&self.headings)
            {
                *w = base + e * c + n * s;
            }
        }
        let draws: Vec<f64> = (0..self.switches.len()).map(|_| normal()).collect();
        let stepper = LapStepper::new(car, road, brake);
        let friction = LapStepper::new(car, road, BrakeMode::Hydraulic);
        let mut st = LapState::at_rest();
        let mut stops = Vec::new();
        let mut at = DriverState::default();
        for i in 0..road.s_m.len() {
            let action = self.action_at(&mut at, road, i, st.speed_mps, spreads, &draws);
            let ended = if self.holds_to_plan(road, i, action, st.speed_mps) {
                friction.advance(&mut st, i, Action::Brake, &mut None)
            } else {
                stepper.advance(&mut st, i, action, &mut None)
            };
            stops.extend(st.last_stop.take());
            if ended {
                break;
            }
        }
        let mut run = stepper.summary(&st);
        run.stops = stops;
        let v = verdict(car, &self.z, &run);
        let finished = !matches!(run.end, super::lap::LapEnd::Stalled { .. });
        DrivenRun {
            energy_j: run.energy_j,
            time_s: run.lap_time_s,
            on_time: finished && run.lap_time_s <= car.race_time_max_s(),
            legal: v.is_legal(),
            broken: v.rules(),
        }
    }

    /// Whether the driver uses the friction brake over step `i` of a braking
    /// zone: where the car, not driving, would brake past the zone's line by more
    /// than the plan would from there (its braking distance against the distance
    /// left, as the driver knows the car) plus [`HOLD_TOLERANCE_M`], as a driver
    /// stopping at a line does. (Never at zero spread: the car is then exactly as
    /// planned.)
    fn holds_to_plan(&self, course: &Course, i: usize, action: Action, speed_mps: f64) -> bool {
        let line_m = self.zone_line_m[i];
        if !(course.in_zone[i] && action != Action::Drive && line_m.is_finite()) {
            return false;
        }
        // Past where the plan came to rest, it asks for rest.
        let planned = if self.planned_speed[i].is_finite() {
            self.planned_speed[i]
        } else {
            0.0
        };
        let left_m = line_m - course.s_m[i];
        let over = |v: f64| self.braking.at(v) - left_m;
        let over_m = over(speed_mps);
        over_m > over(planned) + HOLD_TOLERANCE_M && over_m > -BRAKING_RESERVE_M
    }

    /// The action the driver takes over step `i`, starting it at `speed_mps`:
    /// every switch due by the step's midpoint is made first. A switch by the
    /// track is due at its drawn place; one by the speedometer once the speed has
    /// reached its drawn threshold (watched for from its `watch_from_m`), the
    /// reaction's distance later; neither before [`MIN_RUN_M`] of the run it ends,
    /// nor after its `latest_m`; a fixed one at its place.
    fn action_at(
        &self,
        at: &mut DriverState,
        course: &Course,
        i: usize,
        speed_mps: f64,
        spreads: &Spreads,
        draws: &[f64],
    ) -> Action {
        let s_m = course.s_m[i];
        let mid_m = s_m + 0.5 * course.ds_m[i];
        while let Some(sw) = self.switches.get(at.run) {
            let earliest_m = at.last_switch_m + MIN_RUN_M;
            let draw = draws[at.run];
            let due_m = match sw.cue {
                Cue::Fixed => sw.at_m,
                Cue::Place => {
                    let shift_m = spreads.switch_sd_m * draw + spreads.reaction_s * sw.speed_mps;
                    if shift_m == 0.0 {
                        sw.at_m
                    } else {
                        (sw.at_m + shift_m).min(sw.latest_m).max(earliest_m)
                    }
                }
                Cue::Speed => {
                    if at.pending_m.is_none() && i >= sw.watch_from_step && s_m >= earliest_m {
                        let threshold = sw.speed_mps + spreads.speed_sd_kmh / 3.6 * draw;
                        let reached = if sw.rising {
                            speed_mps >= threshold
                        } else {
                            speed_mps <= threshold
                        };
                        if reached {
                            at.pending_m = Some(s_m + spreads.reaction_s * speed_mps);
                        }
                    }
                    at.pending_m.unwrap_or(f64::INFINITY).min(sw.latest_m)
                }
                Cue::Line => {
                    if at.pending_m.is_none()
                        && i >= sw.watch_from_step
                        && self.braking.brakes_now(
                            sw.line_m - s_m,
                            speed_mps,
                            sw.line_m - sw.at_m,
                            sw.speed_mps,
                        )
                    {
                        at.pending_m = Some(s_m);
                    }
                    at.pending_m
                        .unwrap_or(f64::INFINITY)
                        .min(sw.latest_m)
                        .max(sw.zone_from_m)
                }
            };
            if due_m >= mid_m {
                break;
            }
            at.run += 1;
            at.last_switch_m = s_m;
            at.pending_m = None;
        }
        self.runs[at.run.min(self.runs.len() - 1)].action
    }
}

/// Where the driver is in the plan during one run.
#[derive(Debug, Default)]
struct DriverState {
    /// The run being driven.
    run: usize,
    /// Where the last switch was made, m.
    last_switch_m: f64,
    /// Where a triggered speed cue's switch will be made (after the reaction), m.
    pending_m: Option<f64>,
}

/// The step where a driver starts watching for the speed `v_mps` that the plan
/// reaches at step `at` (rising to it, or falling): the start of the stretch
/// before it, within the run that starts at step `run_from`, over which the
/// plan's speed is short of it. At zero spread the cue is then met exactly at `at`.
fn watch_from(speed: &[f64], at: usize, v_mps: f64, rising: bool, run_from: usize) -> usize {
    let short = |v: f64| if rising { v < v_mps } else { v > v_mps };
    let mut from = at;
    while from > run_from && short(speed[from - 1]) {
        from -= 1;
    }
    from
}

/// The braking distance of the car (as planned) by the torque function on the
/// flat, from a speed down to the hydraulic hand-over, tabulated: what a trained
/// driver knows of the car.
struct BrakingDistances {
    step_mps: f64,
    distance_m: Vec<f64>,
}

impl BrakingDistances {
    const STEP_MPS: f64 = 0.25;

    fn new(scenario: &Scenario) -> Self {
        let end = scenario.vehicle.brake_handover_speed_mps();
        let top = scenario.top_speed_flat_mps() + 5.0;
        let distance_m = (0..=(top / Self::STEP_MPS).ceil() as usize)
            .map(|k| {
                let v = k as f64 * Self::STEP_MPS;
                if v <= end {
                    return 0.0;
                }
                let setup = super::braking::BrakingSetup {
                    start_speed_mps: v,
                    end_speed_mps: end,
                };
                super::braking::simulate_braking(scenario, setup, None).braking_distance_m
            })
            .collect();
        Self {
            step_mps: Self::STEP_MPS,
            distance_m,
        }
    }

    /// The distance from `v_mps`, m (linear between the table's speeds).
    fn at(&self, v_mps: f64) -> f64 {
        let t = (v_mps / self.step_mps).max(0.0);
        let i = (t as usize).min(self.distance_m.len() - 2);
        let f = (t - i as f64).min(1.0);
        self.distance_m[i] + (self.distance_m[i + 1] - self.distance_m[i]) * f
    }

    /// Whether a driver brakes now for a line `left_m` ahead at `speed_mps`, where
    /// the plan brakes `planned_left_m` before it at `planned_mps`: once the
    /// distance left is no more than the plan's, scaled by the braking distances
    /// from the two speeds.
    fn brakes_now(
        &self,
        left_m: f64,
        speed_mps: f64,
        planned_left_m: f64,
        planned_mps: f64,
    ) -> bool {
        let planned = self.at(planned_mps);
        let ratio = if planned > 0.0 {
            self.at(speed_mps) / planned
        } else {
            1.0
        };
        left_m <= planned_left_m * ratio
    }
}

/// The braking zone around segment `k`: its first and last segment (`k` alone
/// where `k` is in none).
fn zone_around(rules: &[SegmentRule], k: usize) -> (usize, usize) {
    let zone = |j: usize| rules.get(j) == Some(&SegmentRule::BrakeZone);
    let (mut a, mut b) = (k, k);
    while a > 0 && zone(a - 1) {
        a -= 1;
    }
    while zone(b + 1) {
        b += 1;
    }
    (a, b)
}

/// How the switch into run `r` is cued: the brake at a line by the distance left
/// to it; fixed where either run is otherwise not the driver's (a zone, a stop,
/// the drive-off segments) unless it ends a drive-off;
/// by the speedometer inside a pulse stretch (drives with coasts shorter than
/// [`LONG_COAST_M`] between them) and at the end of a drive-off; by the track
/// otherwise.
fn cue(plan: &[Run], r: usize, rules: &[SegmentRule], segment_m: f64) -> Cue {
    let (before, after) = (&plan[r - 1], &plan[r]);
    let short_coast = |run: &Run| {
        run.action == Action::Coast && (run.segments() as f64) * segment_m < LONG_COAST_M
    };
    let drive_off = before.action == Action::Drive
        && rules.get(before.first_segment) == Some(&SegmentRule::Drive);
    if drive_off && after.free {
        return Cue::Speed;
    }
    let brake_at_line = after.action == Action::Brake
        && rules.get(after.first_segment) == Some(&SegmentRule::BrakeZone)
        && before.action != Action::Brake;
    if brake_at_line {
        return Cue::Line;
    }
    if !before.free || !after.free {
        return Cue::Fixed;
    }
    let glide_between = |coast: &Run, i: usize| {
        short_coast(coast)
            && i >= 1
            && plan.get(i + 1).is_some()
            && plan[i - 1].action == Action::Drive
            && plan[i + 1].action == Action::Drive
    };
    match (before.action, after.action) {
        (Action::Drive, Action::Coast) if glide_between(after, r) => Cue::Speed,
        (Action::Coast, Action::Drive) if glide_between(before, r - 1) => Cue::Speed,
        _ => Cue::Place,
    }
}
