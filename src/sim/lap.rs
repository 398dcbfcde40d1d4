//! The lap run (paper Eq. 2, 4, 18–19): a strategy vector z, one value per segment
//! (1 = maximum drive torque, 0 = coast, −1 = brake), integrated along the track.
//!
//! Integration is over distance with the kinetic energy per unit mass e = ½v² as the
//! state, in steps of up to 2 m (two track samples, never across a strategy-segment
//! boundary), by the midpoint rule: the forces at the
//! step's midpoint move the state and are booked as work, so the discrete energy
//! balance ΔKE = W_trac − W_res − W_hyd − m·g·Δh closes to rounding. Time follows
//! from dt = ds / v̄ with v̄ the mean of the step's end speeds (exact for constant
//! acceleration, and finite from a standing start).
//!
//! The run ends at the finish line (s = lap length), or when the car is stopped: in
//! the braking zone, at the hand-over speed the hydraulic brake stops it at constant
//! deceleration; anywhere else, a speed of zero is a stall and the run says so.
//!
//! A race ([`crate::model::race`]) is the same run over every lap in turn, the lap
//! course repeated: the speed at a lap line carries on. At a mandatory stop the car
//! comes to rest in the stop's braking zone the same way; the stop is booked (and
//! where, against the stop box), the car stands for the dwell time and drives off
//! from where it stopped; a stop line passed without stopping is booked as missed.

use serde::{Deserialize, Serialize};

use super::trace::TracePoint;
use crate::model::input::{parse_json, read_text};
use crate::model::{Mode, ModelError, OperatingPoint, RestLine, Scenario, SegmentRule};
use crate::units::{GRAVITY_MPS2, radps_to_rpm};

/// How z = −1 brakes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum BrakeMode {
    /// Generator mode with the scenario's braking-torque function.
    Regenerative,
    /// Friction brake at the vehicle's constant deceleration, nothing recovered
    /// (the paper's reference model).
    Hydraulic,
}

impl BrakeMode {
    /// Regenerative when `regen` is on, else the hydraulic reference.
    pub fn with_regen(regen: bool) -> Self {
        if regen {
            BrakeMode::Regenerative
        } else {
            BrakeMode::Hydraulic
        }
    }
}

/// A driving strategy: one action per segment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Strategy {
    /// −1 brake, 0 coast, 1 drive; one per `segment_m` metres.
    pub z: Vec<i8>,
}

impl Strategy {
    /// Validates the values.
    pub fn new(z: Vec<i8>) -> Result<Self, ModelError> {
        if z.is_empty() {
            return Err(ModelError::parameter(
                "strategy",
                "expected at least one value",
            ));
        }
        if let Some((i, v)) = z.iter().enumerate().find(|(_, v)| !(-1..=1).contains(*v)) {
            return Err(ModelError::parameter(
                "strategy",
                format!("z[{i}] must be -1, 0 or 1, found {v}"),
            ));
        }
        Ok(Self { z })
    }

    /// Reads a strategy file: JSON with a `z` array (what `optimize strategy --save` writes).
    pub fn from_json(source_name: &str, text: &str) -> Result<Self, ModelError> {
        #[derive(Deserialize)]
        struct File {
            z: Vec<f64>,
        }
        let file: File = parse_json(source_name, text)?;
        let mut z = Vec::with_capacity(file.z.len());
        for (i, v) in file.z.iter().enumerate() {
            if *v != -1.0 && *v != 0.0 && *v != 1.0 {
                return Err(ModelError::invalid(
                    source_name,
                    format!("field z, element {i}"),
                    format!("expected -1, 0 or 1, found {v}"),
                ));
            }
            z.push(*v as i8);
        }
        Self::new(z).map_err(|e| ModelError::invalid(source_name, "field z", e.to_string()))
    }

    /// Reads a strategy file from disk.
    pub fn load(path: &std::path::Path) -> Result<Self, ModelError> {
        let text = read_text(path)?;
        Self::from_json(&path.display().to_string(), &text)
    }
}

/// How the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LapEnd {
    /// Reached the finish line.
    Finished,
    /// Brought to a stop in the braking zone (hydraulic brake below the hand-over speed).
    Stopped,
    /// Speed fell to zero outside the braking zone (e.g. coasting up a climb).
    Stalled { s_m: f64 },
}

/// What a lap run produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LapSummary {
    /// Net electric energy (Eq. 18): drive − recovered, J.
    pub energy_j: f64,
    /// Electric energy drawn while driving, J.
    pub drive_energy_j: f64,
    /// Electric energy returned while braking, J.
    pub recovered_energy_j: f64,
    pub lap_time_s: f64,
    pub distance_m: f64,
    pub final_speed_mps: f64,
    /// Where braking (z = −1) first acts, m; None if never.
    pub brake_start_m: Option<f64>,
    /// Speed there, m/s.
    pub brake_start_speed_mps: Option<f64>,
    pub end: LapEnd,
    /// Mandatory stops where the car came to rest (wherever it stopped).
    pub stops_made: u32,
    /// Mandatory stop lines the car crossed without stopping.
    pub stops_missed: u32,
    /// Sum over the stops made of the distance outside the stop box, m.
    pub stop_position_error_m: f64,
    /// Sum over the missed stops of the speed at the line, km/h.
    pub stop_missed_speed_kmh: f64,
    /// Work terms for the energy balance, J.
    pub traction_work_j: f64,
    pub resistance_work_j: f64,
    pub hydraulic_work_j: f64,
    pub potential_energy_change_j: f64,
}

impl LapSummary {
    /// Whether the run satisfies the race rules (Eq. 20, over the whole race):
    /// finished within the time limit, within the distance tolerance, slow enough
    /// at the end, no stall, and at rest in the stop box of every mandatory stop.
    pub fn violations(&self, scenario: &Scenario) -> Violations {
        let lim = &scenario.limits;
        let length = scenario.race_length_m();
        let v_max = scenario.vehicle.brake_handover_speed_mps();
        let required = (scenario.race.laps * scenario.race.stops_m.len()) as u32;
        Violations {
            stalled: matches!(self.end, LapEnd::Stalled { .. }),
            time_over_s: (self.lap_time_s - scenario.race_time_max_s()).max(0.0),
            distance_short_m: ((length - lim.distance_tolerance_m) - self.distance_m).max(0.0),
            final_speed_over_mps: (self.final_speed_mps - v_max - 1e-9).max(0.0),
            stops_missing: required.saturating_sub(self.stops_made),
            stop_error: self.stop_position_error_m + self.stop_missed_speed_kmh,
        }
    }
}

/// How far a run is from the rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Violations {
    pub stalled: bool,
    pub time_over_s: f64,
    pub distance_short_m: f64,
    pub final_speed_over_mps: f64,
    /// Mandatory stops not made (missed, or not reached).
    pub stops_missing: u32,
    /// Metres outside the stop boxes plus km/h at missed stop lines.
    pub stop_error: f64,
}

impl Violations {
    pub fn feasible(&self) -> bool {
        !self.stalled
            && self.time_over_s == 0.0
            && self.distance_short_m == 0.0
            && self.final_speed_over_mps == 0.0
            && self.stops_missing == 0
            && self.stop_error == 0.0
    }

    /// One number for "how infeasible", J-equivalent, 0 when feasible: what the
    /// optimisers add to the energy of a strategy that breaks the rules.
    pub fn penalty(&self) -> f64 {
        1e4 * (self.time_over_s
            + self.distance_short_m
            + 3.6 * self.final_speed_over_mps
            + self.stop_error
            + 100.0 * self.stops_missing as f64)
    }
}

/// Longest integration step of the lap run, m (the track itself is sampled at ≤ 1 m).
/// Two 1 m track samples per step: the lap runs in about half the time of 1 m steps,
/// and the lap energy moves by ~0.15 % between the two (tests/physics.rs measures it).
pub const MAX_STEP_M: f64 = 2.0;

/// Per-step track data precomputed once per track (ds, Δh, mean curvature).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Course {
    /// Start distance of each step, m.
    pub s_m: Vec<f64>,
    pub ds_m: Vec<f64>,
    pub dh_m: Vec<f64>,
    /// Mean grade Δh/ds of the step.
    pub grade: Vec<f64>,
    pub curvature_1pm: Vec<f64>,
    /// Strategy segment of each step (by its midpoint).
    pub segment: Vec<usize>,
    /// First step of each segment; one more entry than segments (the end).
    pub segment_first_step: Vec<usize>,
    /// Whether the step lies in a braking zone (where z ≤ 0 stops the car at the
    /// hand-over speed with the hydraulic brake).
    pub in_zone: Vec<bool>,
}

impl Course {
    /// Integration steps of the lap: consecutive track samples merged up to
    /// [`MAX_STEP_M`], never across a strategy-segment boundary (so every action
    /// switch falls on a step boundary). Curvature is the length-weighted mean of the
    /// merged intervals; Δh is exact, so the potential energy stays exact.
    pub fn new(scenario: &Scenario) -> Self {
        Self::with_max_step(scenario, MAX_STEP_M)
    }

    /// As [`Course::new`] with another step limit (for convergence checks).
    pub fn with_max_step(scenario: &Scenario, max_step_m: f64) -> Self {
        let lap = Self::lap_steps(scenario, max_step_m);
        let n_lap = scenario.segments_per_lap();
        let length = scenario.track.length_m();
        let laps = scenario.race.laps.max(1);
        let mut c = Course::default();
        for l in 0..laps {
            let offset_m = l as f64 * length;
            c.s_m.extend(lap.s_m.iter().map(|s| s + offset_m));
            c.ds_m.extend_from_slice(&lap.ds_m);
            c.dh_m.extend_from_slice(&lap.dh_m);
            c.grade.extend_from_slice(&lap.grade);
            c.curvature_1pm.extend_from_slice(&lap.curvature_1pm);
            c.segment.extend(lap.segment.iter().map(|k| k + l * n_lap));
        }
        let n_seg = laps * n_lap;
        c.segment_first_step = (0..=n_seg)
            .map(|k| c.segment.partition_point(|&g| g < k))
            .collect();
        let rules = scenario.segment_rules();
        c.in_zone = c
            .segment
            .iter()
            .map(|&k| rules[k] == SegmentRule::BrakeZone)
            .collect();
        c
    }

    /// The steps of one lap, with their segment within the lap.
    fn lap_steps(scenario: &Scenario, max_step_m: f64) -> Self {
        let pts = &scenario.track.points;
        let seg = scenario.limits.segment_m;
        let mut c = Course::default();
        let (mut start, mut kappa_ds) = (0usize, 0.0);
        for i in 1..pts.len() {
            let (a, b) = (pts[i - 1], pts[i]);
            kappa_ds += 0.5 * (a.curvature_1pm + b.curvature_1pm) * (b.s_m - a.s_m);
            let s0 = pts[start].s_m;
            let next_len = pts.get(i + 1).map(|n| n.s_m - s0);
            // Samples are not exactly on the 10 m marks: allow 5 cm of slack.
            const SLACK_M: f64 = 0.05;
            let boundary = (((s0 + SLACK_M) / seg).floor() + 1.0) * seg;
            let close = match next_len {
                None => true,
                Some(len) => len > max_step_m + SLACK_M || pts[i + 1].s_m > boundary + SLACK_M,
            };
            if close {
                let ds = b.s_m - s0;
                let dh = b.elevation_m - pts[start].elevation_m;
                c.s_m.push(s0);
                c.ds_m.push(ds);
                c.dh_m.push(dh);
                c.grade.push(dh / ds);
                c.curvature_1pm.push(kappa_ds / ds);
                start = i;
                kappa_ds = 0.0;
            }
        }
        // A mandatory stop line is a step boundary, exactly: the stop box then ends
        // at the end of the line's segment and the drive-off starts at the line.
        // The step that holds the line is cut at constant grade, so Δh stays exact.
        for &d in &scenario.race.stops_m {
            let j = c.s_m.partition_point(|&s0| s0 < d - 1e-9);
            let Some(j) = j.checked_sub(1) else { continue };
            let (s0, ds, dh) = (c.s_m[j], c.ds_m[j], c.dh_m[j]);
            let first = d - s0;
            if first > 1e-6 && ds - first > 1e-6 {
                let (g, k) = (c.grade[j], c.curvature_1pm[j]);
                c.ds_m[j] = first;
                c.dh_m[j] = g * first;
                c.s_m.insert(j + 1, d);
                c.ds_m.insert(j + 1, ds - first);
                c.dh_m.insert(j + 1, dh - g * first);
                c.grade.insert(j + 1, g);
                c.curvature_1pm.insert(j + 1, k);
            }
        }
        let n_seg = scenario.segments_per_lap();
        c.segment = c
            .s_m
            .iter()
            .zip(&c.ds_m)
            .map(|(s, ds)| (((s + 0.5 * ds) / seg) as usize).min(n_seg - 1))
            .collect();
        c
    }

    /// Race distance at the end of step `i`, m.
    #[inline]
    pub fn step_end_m(&self, i: usize) -> f64 {
        self.s_m[i] + self.ds_m[i]
    }
}

/// The state of a lap run between integration steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LapState {
    pub t_s: f64,
    pub s_m: f64,
    pub speed_mps: f64,
    /// ½v², m²/s² (the integrated state).
    e: f64,
    pub drive_j: f64,
    pub recovered_j: f64,
    w_trac: f64,
    w_res: f64,
    w_hyd: f64,
    pe: f64,
    /// The previous step's midpoint acceleration (action, accel, grade force): it
    /// predicts the next step's start acceleration to O(ds), which keeps the scheme
    /// second order with one force evaluation per step; a fresh one is made when the
    /// action changes.
    prev: Option<(i8, f64, f64)>,
    brake_start: Option<(f64, f64)>,
    /// Set when the car came to rest before the finish line.
    pub end: Option<LapEnd>,
    /// The next mandatory stop (index into the race's stops).
    pub next_stop: usize,
    pub stops_made: u32,
    pub stops_missed: u32,
    pub stop_position_error_m: f64,
    pub stop_missed_speed_kmh: f64,
    /// After a stop the car drives (z = 1) up to here, m.
    drive_until_m: f64,
}

impl LapState {
    /// At rest on the start line.
    pub fn at_rest() -> Self {
        Self::moving(0.0, 0.0)
    }

    /// Moving at `speed_mps` at distance `s_m`, with nothing spent yet.
    pub fn moving(speed_mps: f64, s_m: f64) -> Self {
        Self {
            t_s: 0.0,
            s_m,
            speed_mps,
            e: 0.5 * speed_mps * speed_mps,
            drive_j: 0.0,
            recovered_j: 0.0,
            w_trac: 0.0,
            w_res: 0.0,
            w_hyd: 0.0,
            pe: 0.0,
            prev: None,
            brake_start: None,
            end: None,
            next_stop: 0,
            stops_made: 0,
            stops_missed: 0,
            stop_position_error_m: 0.0,
            stop_missed_speed_kmh: 0.0,
            drive_until_m: 0.0,
        }
    }

    /// Violation measure of the mandatory stops so far (see [`Violations::stop_error`]).
    pub fn stop_error(&self) -> f64 {
        self.stop_position_error_m + self.stop_missed_speed_kmh
    }

    /// Net electric energy so far, J.
    pub fn energy_j(&self) -> f64 {
        self.drive_j - self.recovered_j
    }
}

/// The lap integrator for one scenario, course and brake mode: advances a
/// [`LapState`] step by step. [`simulate_lap`] runs it over a whole lap; the DP runs
/// it one segment at a time.
pub struct LapStepper<'a> {
    scenario: &'a Scenario,
    pub course: &'a Course,
    brake: BrakeMode,
    m: f64,
    inv_r: f64,
    inv_m: f64,
    hyd_n_full: f64,
    e_handover: f64,
    /// The mandatory stops of the race, in order, each with where its drive-off
    /// ends (the end of the last step of the line's segment), m.
    stops: Vec<(RestLine, f64)>,
    stop_box_m: f64,
    dwell_s: f64,
}

impl<'a> LapStepper<'a> {
    pub fn new(scenario: &'a Scenario, course: &'a Course, brake: BrakeMode) -> Self {
        let veh = &scenario.vehicle;
        let v_handover = veh.brake_handover_speed_mps();
        Self {
            scenario,
            course,
            brake,
            m: veh.mass_kg,
            inv_r: 1.0 / veh.wheel_radius_m,
            inv_m: 1.0 / veh.mass_kg,
            hyd_n_full: veh.mass_kg * veh.hydraulic_decel_mps2,
            e_handover: 0.5 * v_handover * v_handover,
            stops: scenario
                .rest_lines()
                .into_iter()
                .filter(|l| !l.finish)
                .map(|l| {
                    let last_step = course.segment_first_step[l.segment + 1].saturating_sub(1);
                    (l, course.step_end_m(last_step).max(l.s_m))
                })
                .collect(),
            stop_box_m: scenario.limits.distance_tolerance_m,
            dwell_s: scenario.race.stop_dwell_s,
        }
    }

    /// A state moving at `speed_mps` at race distance `s_m`, nothing spent yet, with
    /// the mandatory stops before `s_m` taken as made (for runs that start mid-race).
    pub fn state_at(&self, speed_mps: f64, s_m: f64) -> LapState {
        let mut st = LapState::moving(speed_mps, s_m);
        st.next_stop = self.stops.partition_point(|(l, _)| l.s_m <= s_m + 1e-9);
        st
    }

    /// Resistance at speed v with the step's cornering coefficient.
    #[inline]
    fn resistance_n(&self, v: f64, corner: f64) -> f64 {
        let v2 = v * v;
        self.scenario.vehicle.resistance.straight_force_n(v) + corner * v2 * v2
    }

    /// Forces at speed v for `action`: (accel, op, trac_n, res_n, hyd_n). Divisions
    /// are replaced by reciprocals: this sits on the loop's dependency chain.
    #[inline]
    fn forces(
        &self,
        v: f64,
        action: i8,
        corner: f64,
        grade_n: f64,
    ) -> (f64, OperatingPoint, f64, f64, f64) {
        let pt = &self.scenario.powertrain;
        let omega = v * self.inv_r;
        let (op, hyd_n) = match action {
            1 => (
                pt.point(Mode::Motor, omega, pt.max_drive_torque_nm(omega)),
                0.0,
            ),
            -1 => match self.brake {
                BrakeMode::Regenerative => (
                    pt.operate(omega, self.scenario.braking_torque.torque_nm(v)),
                    0.0,
                ),
                BrakeMode::Hydraulic => (
                    pt.point(Mode::Coast, omega, 0.0),
                    if v > 0.0 { self.hyd_n_full } else { 0.0 },
                ),
            },
            _ => (pt.point(Mode::Coast, omega, 0.0), 0.0),
        };
        let trac_n = op.torque_nm * self.inv_r;
        let res_n = if v > 0.0 || trac_n > 0.0 {
            self.resistance_n(v, corner)
        } else {
            0.0
        };
        let accel = (trac_n - res_n - hyd_n - grade_n) * self.inv_m;
        (accel, op, trac_n, res_n, hyd_n)
    }

    /// The acceleration alone (the predictor): no loss-map lookup.
    #[inline]
    fn accel_only(&self, v: f64, action: i8, corner: f64, grade_n: f64) -> f64 {
        let pt = &self.scenario.powertrain;
        let omega = v * self.inv_r;
        let (trac_n, hyd_n) = match action {
            1 => (pt.max_drive_torque_nm(omega) * self.inv_r, 0.0),
            -1 => match self.brake {
                BrakeMode::Regenerative => (
                    self.scenario
                        .braking_torque
                        .torque_nm(v)
                        .max(-pt.max_brake_torque_nm(omega))
                        * self.inv_r,
                    0.0,
                ),
                BrakeMode::Hydraulic => (0.0, if v > 0.0 { self.hyd_n_full } else { 0.0 }),
            },
            _ => (0.0, 0.0),
        };
        let res_n = if v > 0.0 || trac_n > 0.0 {
            self.resistance_n(v, corner)
        } else {
            0.0
        };
        (trac_n - res_n - hyd_n - grade_n) * self.inv_m
    }

    /// Advances over course step `i` with `action`; returns true when the car came
    /// to rest inside the step (then `st.end` says how).
    #[inline]
    pub fn step(
        &self,
        st: &mut LapState,
        i: usize,
        action: i8,
        trace: &mut Option<&mut Vec<TracePoint>>,
    ) -> bool {
        let c = self.course;
        let (m, inv_m) = (self.m, self.inv_m);
        // A run resumed after a stop starts inside the step.
        let s0 = if st.s_m > c.s_m[i] + 1e-9 {
            st.s_m
        } else {
            c.s_m[i]
        };
        let ds = c.step_end_m(i) - s0;
        let in_zone = c.in_zone[i];
        let grade_n = m * GRAVITY_MPS2 * c.grade[i];
        let corner = self
            .scenario
            .vehicle
            .resistance
            .cornering_coeff(c.curvature_1pm[i], m);
        let v0 = st.speed_mps;
        let e = st.e;
        let a0 = match st.prev {
            Some((act, a, g_n)) if act == action => a + (g_n - grade_n) * inv_m,
            _ => self.accel_only(v0, action, corner, grade_n),
        };
        let e_mid = e + 0.5 * ds * a0;
        let (a_mid, op, trac_n, res_n, hyd_n) =
            self.forces((2.0 * e_mid.max(0.0)).sqrt(), action, corner, grade_n);
        let e1 = e + ds * a_mid;
        if action == -1 && st.brake_start.is_none() {
            st.brake_start = Some((s0, v0));
        }
        // Stop inside this step? (in the zone at the hand-over speed, elsewhere at zero)
        let e_floor = if in_zone && action <= 0 {
            self.e_handover
        } else {
            0.0
        };
        if e1 <= e_floor && a_mid < 0.0 {
            let frac = if e > e_floor {
                ((e - e_floor) / (e - e1)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dsp = ds * frac;
            let v_f = (2.0 * e_floor).sqrt();
            let dt = if v0 + v_f > 0.0 {
                2.0 * dsp / (v0 + v_f)
            } else {
                0.0
            };
            st.t_s += dt;
            st.drive_j += op.electric_power_w.max(0.0) * dt;
            st.recovered_j += (-op.electric_power_w).max(0.0) * dt;
            st.w_trac += trac_n * dsp;
            st.w_res += res_n * dsp;
            st.w_hyd += hyd_n * dsp;
            st.pe += grade_n * dsp;
            let s_stop = s0 + dsp;
            if e_floor > 0.0 {
                // Hydraulic brake from the hand-over speed to rest.
                let decel = self.scenario.vehicle.hydraulic_decel_mps2;
                st.t_s += v_f / decel;
                st.w_hyd += m * e_floor;
                st.s_m = s_stop + e_floor / decel;
                st.end = Some(LapEnd::Stopped);
            } else {
                st.s_m = s_stop;
                st.end = Some(LapEnd::Stalled { s_m: s_stop });
            }
            st.e = 0.0;
            st.speed_mps = 0.0;
            push(trace, st, &op, self.inv_r);
            return true;
        }
        let v1 = (2.0 * e1.max(0.0)).sqrt();
        let dt = 2.0 * ds / (v0 + v1);
        st.t_s += dt;
        // Battery energy: the midpoint operating point over the step's duration.
        if op.electric_power_w >= 0.0 {
            st.drive_j += op.electric_power_w * dt;
        } else {
            st.recovered_j -= op.electric_power_w * dt;
        }
        st.w_trac += trac_n * ds;
        st.w_res += res_n * ds;
        st.w_hyd += hyd_n * ds;
        st.pe += grade_n * ds;
        st.e = e1.max(0.0);
        st.speed_mps = v1;
        st.s_m = s0 + ds;
        st.prev = Some((action, a_mid, grade_n));
        push(trace, st, &op, self.inv_r);
        false
    }

    /// Advances over course step `i` with `action` under the race rules: a stop in
    /// a mandatory stop's braking zone is booked (where it is against the stop box),
    /// the car stands for the dwell time and drives off (z = 1 up to the line); a
    /// stop line crossed without stopping is booked as missed. True when the run
    /// ended inside the step (at rest at the finish, or stalled).
    pub fn advance(
        &self,
        st: &mut LapState,
        i: usize,
        action: i8,
        trace: &mut Option<&mut Vec<TracePoint>>,
    ) -> bool {
        loop {
            // A stop's hydraulic roll-out may have carried the car past this step.
            if st.s_m >= self.course.step_end_m(i) - 1e-9 {
                return false;
            }
            let a = if st.s_m < st.drive_until_m - 1e-9 {
                1
            } else {
                action
            };
            if !self.step(st, i, a, trace) {
                while let Some((line, _)) = self.stops.get(st.next_stop)
                    && st.s_m >= line.s_m - 1e-9
                {
                    st.stops_missed += 1;
                    st.stop_missed_speed_kmh += 3.6 * st.speed_mps;
                    st.next_stop += 1;
                }
                return false;
            }
            let (line, drive_until_m) = match (st.end, self.stops.get(st.next_stop)) {
                (Some(LapEnd::Stopped), Some(&(line, until)))
                    if self.course.segment[i] <= line.segment =>
                {
                    (line, until)
                }
                _ => return true,
            };
            let box_start_m = line.s_m - self.stop_box_m;
            st.stop_position_error_m +=
                (box_start_m - st.s_m).max(0.0) + (st.s_m - line.s_m).max(0.0);
            st.stops_made += 1;
            st.next_stop += 1;
            st.t_s += self.dwell_s;
            st.end = None;
            st.prev = None;
            st.drive_until_m = drive_until_m;
            if self.dwell_s > 0.0 {
                let op = self.scenario.powertrain.point(Mode::Coast, 0.0, 0.0);
                push(trace, st, &op, self.inv_r);
            }
        }
    }

    /// Advances over every step of strategy segment `seg`; true when the run ended.
    pub fn segment(&self, st: &mut LapState, seg: usize, action: i8) -> bool {
        let (a, b) = (
            self.course.segment_first_step[seg],
            self.course.segment_first_step[seg + 1],
        );
        (a..b).any(|i| self.advance(st, i, action, &mut None))
    }

    /// The summary of a finished (or stopped) run.
    pub fn summary(&self, st: &LapState) -> LapSummary {
        let (bs, bv) = st.brake_start.unzip();
        LapSummary {
            energy_j: st.energy_j(),
            drive_energy_j: st.drive_j,
            recovered_energy_j: st.recovered_j,
            lap_time_s: st.t_s,
            distance_m: st.s_m,
            final_speed_mps: st.speed_mps,
            brake_start_m: bs,
            brake_start_speed_mps: bv,
            end: st.end.unwrap_or(LapEnd::Finished),
            stops_made: st.stops_made,
            stops_missed: st.stops_missed,
            stop_position_error_m: st.stop_position_error_m,
            stop_missed_speed_kmh: st.stop_missed_speed_kmh,
            traction_work_j: st.w_trac,
            resistance_work_j: st.w_res,
            hydraulic_work_j: st.w_hyd,
            potential_energy_change_j: st.pe,
        }
    }
}

#[inline]
fn push(trace: &mut Option<&mut Vec<TracePoint>>, st: &LapState, op: &OperatingPoint, inv_r: f64) {
    if let Some(tr) = trace.as_deref_mut() {
        tr.push(TracePoint {
            t_s: st.t_s,
            s_m: st.s_m,
            speed_mps: st.speed_mps,
            torque_nm: op.torque_nm,
            wheel_speed_rpm: radps_to_rpm(st.speed_mps * inv_r),
            mech_power_w: op.mech_power_w,
            electric_power_w: op.electric_power_w,
            loss_w: op.loss_w,
            energy_j: st.energy_j(),
            mode: op.mode,
        });
    }
}

/// Simulates the race (one lap unless the scenario's race says more) from rest with
/// strategy `z`, one value per race segment (values beyond its end repeat the last).
pub fn simulate_lap(
    scenario: &Scenario,
    course: &Course,
    z: &[i8],
    brake: BrakeMode,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> LapSummary {
    let stepper = LapStepper::new(scenario, course, brake);
    let mut st = LapState::at_rest();
    let last = z.len().saturating_sub(1);
    if trace.is_some() {
        let (_, op, ..) = stepper.forces(0.0, z.first().copied().unwrap_or(0), 0.0, 0.0);
        push(&mut trace, &st, &op, stepper.inv_r);
    }
    for i in 0..course.s_m.len() {
        let action = z.get(course.segment[i].min(last)).copied().unwrap_or(0);
        if stepper.advance(&mut st, i, action, &mut trace) {
            break;
        }
    }
    stepper.summary(&st)
}
