//! The lap integrator (paper Eq. 2, 4, 18–19): a [`LapStepper`] advances a
//! [`LapState`] over the [`Course`]'s steps with one [`Action`] per step.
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
//! At a mandatory stop the car comes to rest in the stop's braking zone the same
//! way; the stop is booked (and where, against the stop box), the car stands for the
//! dwell time and drives off from where it stopped; a stop line passed without
//! stopping is booked as missed.

use super::course::Course;
use super::strategy::{Action, BrakeMode};
use super::summary::{LapEnd, LapSummary, StopOutcome, StopRecord};
use super::trace::TracePoint;
use crate::model::{Mode, OperatingPoint, RestLine, Scenario};
use crate::units::{GRAVITY_MPS2, radps_to_rpm};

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
    /// Powertrain losses booked so far, J: motoring and generating.
    loss_motor_j: f64,
    loss_generator_j: f64,
    pe: f64,
    /// The previous step's midpoint acceleration (action, accel, grade force): it
    /// predicts the next step's start acceleration to O(ds), which keeps the scheme
    /// second order with one force evaluation per step; a fresh one is made when the
    /// action changes.
    prev: Option<(Action, f64, f64)>,
    brake_start: Option<(f64, f64)>,
    /// Set when the car came to rest before the finish line.
    pub end: Option<LapEnd>,
    /// The next mandatory stop (index into the race's stops).
    pub next_stop: usize,
    pub stops_made: u32,
    pub stops_missed: u32,
    /// Metres outside the stop boxes, summed over the stops made.
    pub stop_position_error_m: f64,
    /// Speed at the stop lines crossed without stopping, summed, km/h.
    pub stop_missed_speed_kmh: f64,
    /// The stop booked by the last step, if any (the run collects them).
    pub last_stop: Option<StopRecord>,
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
            loss_motor_j: 0.0,
            loss_generator_j: 0.0,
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
            last_stop: None,
        }
    }

    /// Net electric energy so far, J.
    pub fn energy_j(&self) -> f64 {
        self.drive_j - self.recovered_j
    }
}

/// A step begun and cut short: where and how fast it began (m, m/s), ½v² at its
/// start and as integrated to its end, its length, the energy floor at which the
/// car stops, and the grade force, N.
#[derive(Debug, Clone, Copy)]
struct Partial {
    s0: f64,
    v0: f64,
    e: f64,
    e1: f64,
    ds: f64,
    e_floor: f64,
    grade_n: f64,
}

/// The forces on the car at one speed and action.
#[derive(Debug, Clone, Copy)]
pub(super) struct Forces {
    pub accel_mps2: f64,
    /// The machine's operating point.
    pub op: OperatingPoint,
    /// Traction at the wheel (negative: regenerative braking), road load and
    /// friction brake, N.
    pub trac_n: f64,
    pub res_n: f64,
    pub hyd_n: f64,
}

/// The lap integrator for one scenario, course and brake mode: advances a
/// [`LapState`] step by step. [`simulate_lap`] runs it over a whole lap; the DP runs
/// it one segment at a time.
pub struct LapStepper<'a> {
    scenario: &'a Scenario,
    pub course: &'a Course,
    brake: BrakeMode,
    m: f64,
    pub(super) inv_r: f64,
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

    /// Resistance at speed v with the step's cornering coefficient and headwind
    /// (the aerodynamic term on the air speed v + headwind).
    #[inline]
    fn resistance_n(&self, v: f64, corner: f64, headwind_mps: f64) -> f64 {
        let v2 = v * v;
        let r = &self.scenario.vehicle.resistance;
        let calm = r.straight_force_n(v) + corner * v2 * v2;
        if headwind_mps == 0.0 {
            calm
        } else {
            let air = v + headwind_mps;
            calm + r.ratio * r.c_n_per_mps2 * (air * air.abs() - v2)
        }
    }

    /// What `action` does at speed `v` (wheel speed `omega`): the machine's mode,
    /// its wheel torque (clamped to the envelope), Nm, and the friction brake's
    /// force, N. The one law of action → force: the step's forces and the
    /// predictor both take it.
    #[inline]
    fn actuation(&self, v: f64, omega: f64, action: Action) -> (Mode, f64, f64) {
        let pt = &self.scenario.powertrain;
        match action {
            Action::Drive => (Mode::Motor, pt.max_drive_torque_nm(omega), 0.0),
            Action::Brake => match self.brake {
                BrakeMode::Regenerative => {
                    let t = self.scenario.braking_torque.torque_nm(v);
                    if t < 0.0 {
                        (Mode::Generator, t.max(-pt.max_brake_torque_nm(omega)), 0.0)
                    } else {
                        (Mode::Coast, 0.0, 0.0)
                    }
                }
                BrakeMode::Hydraulic => (
                    Mode::Coast,
                    0.0,
                    if v > 0.0 { self.hyd_n_full } else { 0.0 },
                ),
            },
            Action::Coast => (Mode::Coast, 0.0, 0.0),
        }
    }

    /// The acceleration and the road load at speed `v` under traction `trac_n`
    /// and friction brake `hyd_n` (no road load at rest without traction).
    #[inline]
    fn accel_under(
        &self,
        v: f64,
        trac_n: f64,
        hyd_n: f64,
        corner: f64,
        grade_n: f64,
        headwind_mps: f64,
    ) -> (f64, f64) {
        let res_n = if v > 0.0 || trac_n > 0.0 {
            self.resistance_n(v, corner, headwind_mps)
        } else {
            0.0
        };
        ((trac_n - res_n - hyd_n - grade_n) * self.inv_m, res_n)
    }

    /// Forces at speed v for `action`. Divisions are replaced by reciprocals:
    /// this sits on the loop's dependency chain.
    #[inline]
    pub(super) fn forces(
        &self,
        v: f64,
        action: Action,
        corner: f64,
        grade_n: f64,
        headwind_mps: f64,
    ) -> Forces {
        let omega = v * self.inv_r;
        let (mode, torque_nm, hyd_n) = self.actuation(v, omega, action);
        let mut op = self.scenario.powertrain.point(mode, omega, torque_nm);
        if action == Action::Drive {
            op = op.with_drive_efficiency_scale(self.scenario.vehicle.drive_efficiency_scale);
        }
        let trac_n = op.torque_nm * self.inv_r;
        let (accel_mps2, res_n) = self.accel_under(v, trac_n, hyd_n, corner, grade_n, headwind_mps);
        Forces {
            accel_mps2,
            op,
            trac_n,
            res_n,
            hyd_n,
        }
    }

    /// The acceleration alone (the predictor): no loss-map lookup.
    #[inline]
    fn accel_only(
        &self,
        v: f64,
        action: Action,
        corner: f64,
        grade_n: f64,
        headwind_mps: f64,
    ) -> f64 {
        let (_, torque_nm, hyd_n) = self.actuation(v, v * self.inv_r, action);
        self.accel_under(
            v,
            torque_nm * self.inv_r,
            hyd_n,
            corner,
            grade_n,
            headwind_mps,
        )
        .0
    }

    /// Advances over course step `i` with `action`; returns true when the car came
    /// to rest inside the step (then `st.end` says how).
    #[inline]
    pub fn step(
        &self,
        st: &mut LapState,
        i: usize,
        action: Action,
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
        let hw = c.headwind_mps[i];
        let v0 = st.speed_mps;
        let e = st.e;
        let a0 = match st.prev {
            Some((act, a, g_n)) if act == action => a + (g_n - grade_n) * inv_m,
            _ => self.accel_only(v0, action, corner, grade_n, hw),
        };
        let e_mid = e + 0.5 * ds * a0;
        let f = self.forces((2.0 * e_mid.max(0.0)).sqrt(), action, corner, grade_n, hw);
        let Forces {
            accel_mps2: a_mid,
            op,
            trac_n,
            res_n,
            hyd_n,
        } = f;
        let e1 = e + ds * a_mid;
        if action == Action::Brake && st.brake_start.is_none() {
            st.brake_start = Some((s0, v0));
        }
        // Stop inside this step? (in the zone at the hand-over speed, elsewhere at zero)
        let e_floor = if in_zone && action != Action::Drive {
            self.e_handover
        } else {
            0.0
        };
        if e1 <= e_floor && a_mid < 0.0 {
            let part = Partial {
                s0,
                v0,
                e,
                e1,
                ds,
                e_floor,
                grade_n,
            };
            self.stop_within(st, &f, part, trace);
            return true;
        }
        let v1 = (2.0 * e1.max(0.0)).sqrt();
        let dt = 2.0 * ds / (v0 + v1);
        st.t_s += dt;
        let e_j = electric_j(&op, trac_n, ds, dt);
        book_loss(st, &op, dt);
        if e_j >= 0.0 {
            st.drive_j += e_j;
        } else {
            st.recovered_j -= e_j;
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

    /// The car comes to rest inside the step begun as `part` says: in a braking
    /// zone at the hand-over speed, then the hydraulic brake to rest; elsewhere
    /// it stalls. Books the part of the step driven and where the car stopped.
    #[inline]
    fn stop_within(
        &self,
        st: &mut LapState,
        f: &Forces,
        part: Partial,
        trace: &mut Option<&mut Vec<TracePoint>>,
    ) {
        let Partial {
            s0,
            v0,
            e,
            e1,
            ds,
            e_floor,
            grade_n,
        } = part;
        let Forces {
            op,
            trac_n,
            res_n,
            hyd_n,
            ..
        } = *f;
        let m = self.m;
        let frac = if e > e_floor {
            ((e - e_floor) / (e - e1)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dsp = ds * frac;
        // The hydraulic brake takes over at the hand-over speed, or at once
        // from the speed the car has if it came into the zone slower.
        let e_stop = e_floor.min(e.max(0.0));
        let v_f = (2.0 * e_stop).sqrt();
        let dt = if v0 + v_f > 0.0 {
            2.0 * dsp / (v0 + v_f)
        } else {
            0.0
        };
        st.t_s += dt;
        let e_j = electric_j(&op, trac_n, dsp, dt);
        book_loss(st, &op, dt);
        st.drive_j += e_j.max(0.0);
        st.recovered_j += (-e_j).max(0.0);
        st.w_trac += trac_n * dsp;
        st.w_res += res_n * dsp;
        st.w_hyd += hyd_n * dsp;
        st.pe += grade_n * dsp;
        let s_stop = s0 + dsp;
        if e_floor > 0.0 {
            // Hydraulic brake from there to rest.
            let decel = self.scenario.vehicle.hydraulic_decel_mps2;
            st.t_s += v_f / decel;
            st.w_hyd += m * e_stop;
            st.s_m = s_stop + e_stop / decel;
            st.end = Some(LapEnd::Stopped);
        } else {
            st.s_m = s_stop;
            st.end = Some(LapEnd::Stalled { s_m: s_stop });
        }
        st.e = 0.0;
        st.speed_mps = 0.0;
        push(trace, st, &op, self.inv_r);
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
        action: Action,
        trace: &mut Option<&mut Vec<TracePoint>>,
    ) -> bool {
        loop {
            // A stop's hydraulic roll-out may have carried the car past this step.
            if st.s_m >= self.course.step_end_m(i) - 1e-9 {
                return false;
            }
            let a = if st.s_m < st.drive_until_m - 1e-9 {
                Action::Drive
            } else {
                action
            };
            if !self.step(st, i, a, trace) {
                while let Some((line, _)) = self.stops.get(st.next_stop)
                    && st.s_m >= line.s_m - 1e-9
                {
                    st.last_stop = Some(StopRecord {
                        index: st.next_stop,
                        outcome: StopOutcome::Missed {
                            speed_mps: st.speed_mps,
                        },
                    });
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
            st.last_stop = Some(StopRecord {
                index: st.next_stop,
                outcome: StopOutcome::Made { at_m: st.s_m },
            });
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
    pub fn segment(&self, st: &mut LapState, seg: usize, action: Action) -> bool {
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
            stops: Vec::new(),
            traction_work_j: st.w_trac,
            resistance_work_j: st.w_res,
            hydraulic_work_j: st.w_hyd,
            potential_energy_change_j: st.pe,
        }
    }
}

/// The battery energy of a step, J: the traction force's work over the step's
/// distance (exact for the constant torque of the step; the midpoint power times
/// the step's time would overstate it where the speed changes fast, by 40 % in
/// the first 2 m from rest) plus the powertrain loss at the midpoint over the
/// step's time.
#[inline]
fn electric_j(op: &OperatingPoint, trac_n: f64, ds: f64, dt: f64) -> f64 {
    if op.mode == Mode::Coast {
        return 0.0;
    }
    // (With a drive-efficiency scale the loss includes the scaled share.)
    trac_n * ds + op.loss_w * dt
}

/// Books the step's powertrain loss by mode.
#[inline]
fn book_loss(st: &mut LapState, op: &OperatingPoint, dt: f64) {
    match op.mode {
        Mode::Motor => st.loss_motor_j += op.loss_w * dt,
        Mode::Generator => st.loss_generator_j += op.loss_w * dt,
        Mode::Coast => {}
    }
}

#[inline]
pub(super) fn push(
    trace: &mut Option<&mut Vec<TracePoint>>,
    st: &LapState,
    op: &OperatingPoint,
    inv_r: f64,
) {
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
            friction_brake_j: st.w_hyd,
            motor_loss_j: st.loss_motor_j,
            generator_loss_j: st.loss_generator_j,
            mode: op.mode,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;

    /// Pulse and glide by hand: the drive-off, then 3 segments driven and 7
    /// coasted up to the braking zone, braked through it.
    fn plan(s: &Scenario) -> Vec<Action> {
        let zone = s.brake_zone_first_segment();
        (0..s.segment_count())
            .map(|k| match k {
                k if k >= zone => Action::Brake,
                k if k < 4 || k % 10 < 3 => Action::Drive,
                _ => Action::Coast,
            })
            .collect()
    }

    /// Self-consistency: the electric energy is booked twice, as the net of what
    /// was drawn and recovered and as the traction's work plus the powertrain's
    /// losses; the two agree to rounding over a lap that regenerates into the
    /// hand-over speed inside a step and stops there.
    #[test]
    fn the_electric_energy_is_the_traction_work_plus_the_losses() {
        let s = Scenario::default_embedded();
        let course = Course::new(&s);
        let stepper = LapStepper::new(&s, &course, BrakeMode::Regenerative);
        let mut st = LapState::at_rest();
        for (k, &a) in plan(&s).iter().enumerate() {
            if stepper.segment(&mut st, k, a) {
                break;
            }
        }
        assert_eq!(
            st.end,
            Some(LapEnd::Stopped),
            "{} m/s at {} m",
            st.speed_mps,
            st.s_m
        );
        assert!(st.recovered_j > 100.0, "{} J recovered", st.recovered_j);
        let net_j = st.drive_j - st.recovered_j;
        let booked_j = st.w_trac + st.loss_motor_j + st.loss_generator_j;
        assert!(
            (net_j - booked_j).abs() < 1e-9 * st.drive_j,
            "{net_j} J against {booked_j} J"
        );
    }

    /// Self-consistency with the scheme's own rule: a step carries the previous
    /// step's acceleration over only for the same action; after a switch it
    /// starts afresh, exactly as from a state with no history.
    #[test]
    fn a_switch_of_action_starts_the_predictor_afresh() {
        let s = Scenario::default_embedded();
        let course = Course::new(&s);
        let stepper = LapStepper::new(&s, &course, BrakeMode::Regenerative);
        let mut st = LapState::at_rest();
        for k in 0..10 {
            stepper.segment(&mut st, k, Action::Drive);
        }
        assert!(matches!(st.prev, Some((Action::Drive, _, _))));
        let mut fresh = st;
        fresh.prev = None;
        let k = 10;
        let i = course.segment_first_step[k];
        let (mut a, mut b) = (st, fresh);
        stepper.step(&mut a, i, Action::Coast, &mut None);
        stepper.step(&mut b, i, Action::Coast, &mut None);
        assert_eq!((a.speed_mps, a.t_s, a.e), (b.speed_mps, b.t_s, b.e));
        // With the same action the carried acceleration is used, and differs.
        let (mut a, mut b) = (st, fresh);
        stepper.step(&mut a, i, Action::Drive, &mut None);
        stepper.step(&mut b, i, Action::Drive, &mut None);
        assert_ne!(a.e, b.e);
    }
}
