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

use serde::{Deserialize, Serialize};

use super::trace::TracePoint;
use crate::model::input::{parse_json, read_text};
use crate::model::{Mode, ModelError, Scenario};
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
    /// Work terms for the energy balance, J.
    pub traction_work_j: f64,
    pub resistance_work_j: f64,
    pub hydraulic_work_j: f64,
    pub potential_energy_change_j: f64,
}

impl LapSummary {
    /// Whether the run satisfies the lap rules (Eq. 20): finished within the time
    /// limit, within the distance tolerance, slow enough at the end, and no stall.
    pub fn violations(&self, scenario: &Scenario) -> Violations {
        let lim = &scenario.limits;
        let length = scenario.track.length_m();
        let v_max = scenario.vehicle.brake_handover_speed_mps();
        Violations {
            stalled: matches!(self.end, LapEnd::Stalled { .. }),
            time_over_s: (self.lap_time_s - lim.lap_time_max_s).max(0.0),
            distance_short_m: ((length - lim.distance_tolerance_m) - self.distance_m).max(0.0),
            final_speed_over_mps: (self.final_speed_mps - v_max - 1e-9).max(0.0),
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
}

impl Violations {
    pub fn feasible(&self) -> bool {
        !self.stalled
            && self.time_over_s == 0.0
            && self.distance_short_m == 0.0
            && self.final_speed_over_mps == 0.0
    }
}

/// Longest integration step of the lap run, m (the track itself is sampled at ≤ 1 m).
/// Two 1 m track samples per step: the lap runs in about half the time of 1 m steps,
/// and the lap energy moves by ~0.15 % between the two (tests/physics.rs measures it).
pub const MAX_STEP_M: f64 = 2.0;

/// Per-step track data precomputed once per track (ds, Δh, mean curvature).
#[derive(Debug, Clone, PartialEq)]
pub struct Course {
    /// Start distance of each step, m.
    pub s_m: Vec<f64>,
    pub ds_m: Vec<f64>,
    pub dh_m: Vec<f64>,
    /// Mean grade Δh/ds of the step.
    pub grade: Vec<f64>,
    pub curvature_1pm: Vec<f64>,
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
        let pts = &scenario.track.points;
        let seg = scenario.limits.segment_m;
        let mut c = Course {
            s_m: vec![],
            ds_m: vec![],
            dh_m: vec![],
            grade: vec![],
            curvature_1pm: vec![],
        };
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
        c
    }
}

/// Simulates one lap from rest with strategy `z` (values beyond its end repeat the last).
pub fn simulate_lap(
    scenario: &Scenario,
    course: &Course,
    z: &[i8],
    brake: BrakeMode,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> LapSummary {
    let veh = &scenario.vehicle;
    let pt = &scenario.powertrain;
    let lim = &scenario.limits;
    let m = veh.mass_kg;
    let r = veh.wheel_radius_m;
    let length = scenario.track.length_m();
    let zone_start_m = scenario.brake_zone_start_m();
    let v_handover = veh.brake_handover_speed_mps();
    let e_handover = 0.5 * v_handover * v_handover;
    let inv_seg = 1.0 / lim.segment_m;
    let last = z.len().saturating_sub(1);

    let inv_r = 1.0 / r;
    let inv_m = 1.0 / m;
    let hyd_n_full = m * veh.hydraulic_decel_mps2;
    let res = veh.resistance;
    // Resistance at speed v with the step's cornering coefficient.
    let resistance_n = |v: f64, corner: f64| {
        let v2 = v * v;
        res.straight_force_n(v) + corner * v2 * v2
    };
    // Forces at state e for `action`: (accel, op, trac_n, res_n, hyd_n). Divisions
    // are replaced by reciprocals: this sits on the loop's dependency chain.
    let forces = |v: f64, action: i8, corner: f64, grade_n: f64| {
        let omega = v * inv_r;
        let (op, hyd_n) = match action {
            1 => (
                pt.point(Mode::Motor, omega, pt.max_drive_torque_nm(omega)),
                0.0,
            ),
            -1 => match brake {
                BrakeMode::Regenerative => {
                    (pt.operate(omega, scenario.braking_torque.torque_nm(v)), 0.0)
                }
                BrakeMode::Hydraulic => (
                    pt.point(Mode::Coast, omega, 0.0),
                    if v > 0.0 { hyd_n_full } else { 0.0 },
                ),
            },
            _ => (pt.point(Mode::Coast, omega, 0.0), 0.0),
        };
        let trac_n = op.torque_nm * inv_r;
        let res_n = if v > 0.0 || trac_n > 0.0 {
            resistance_n(v, corner)
        } else {
            0.0
        };
        let accel = (trac_n - res_n - hyd_n - grade_n) * inv_m;
        (accel, op, trac_n, res_n, hyd_n)
    };
    // The predictor needs only the acceleration: no loss-map lookup.
    let accel_only = |v: f64, action: i8, corner: f64, grade_n: f64| {
        let omega = v * inv_r;
        let (trac_n, hyd_n) = match action {
            1 => (pt.max_drive_torque_nm(omega) * inv_r, 0.0),
            -1 => match brake {
                BrakeMode::Regenerative => (
                    scenario
                        .braking_torque
                        .torque_nm(v)
                        .max(-pt.max_brake_torque_nm(omega))
                        * inv_r,
                    0.0,
                ),
                BrakeMode::Hydraulic => (0.0, if v > 0.0 { hyd_n_full } else { 0.0 }),
            },
            _ => (0.0, 0.0),
        };
        let res_n = if v > 0.0 || trac_n > 0.0 {
            resistance_n(v, corner)
        } else {
            0.0
        };
        (trac_n - res_n - hyd_n - grade_n) * inv_m
    };

    let (mut t, mut e) = (0.0, 0.0f64);
    let mut v0 = 0.0f64;
    // The previous step's midpoint acceleration (action, accel, grade force): it
    // predicts this step's start acceleration to O(ds), which keeps the scheme second
    // order with one force evaluation per step; a fresh one is made when the action changes.
    let mut prev: Option<(i8, f64, f64)> = None;
    let (mut drive_j, mut rec_j, mut w_trac, mut w_res, mut w_hyd, mut pe) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut brake_start: Option<(f64, f64)> = None;
    let mut end = LapEnd::Finished;
    let mut s_end = length;
    let push = |trace: &mut Option<&mut Vec<TracePoint>>,
                t: f64,
                s: f64,
                v: f64,
                op: &crate::model::OperatingPoint,
                energy: f64| {
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(TracePoint {
                t_s: t,
                s_m: s,
                speed_mps: v,
                torque_nm: op.torque_nm,
                wheel_speed_rpm: radps_to_rpm(v / r),
                mech_power_w: op.mech_power_w,
                electric_power_w: op.electric_power_w,
                loss_w: op.loss_w,
                energy_j: energy,
                mode: op.mode,
            });
        }
    };
    if trace.is_some() {
        let a0 = z.first().copied().unwrap_or(0);
        let (_, op, ..) = forces(0.0, a0, 0.0, 0.0);
        push(&mut trace, 0.0, 0.0, 0.0, &op, 0.0);
    }
    for i in 0..course.s_m.len() {
        let s0 = course.s_m[i];
        let ds = course.ds_m[i];
        let seg = (((s0 + 0.5 * ds) * inv_seg) as usize).min(last);
        let action = z.get(seg).copied().unwrap_or(0);
        let in_zone = s0 + 0.5 * ds >= zone_start_m;
        let grade_n = m * GRAVITY_MPS2 * course.grade[i];
        let corner = res.cornering_coeff(course.curvature_1pm[i], m);
        let a0 = match prev {
            Some((act, a, g_n)) if act == action => a + (g_n - grade_n) * inv_m,
            _ => accel_only(v0, action, corner, grade_n),
        };
        let e_mid = e + 0.5 * ds * a0;
        let (a_mid, op, trac_n, res_n, hyd_n) =
            forces((2.0 * e_mid.max(0.0)).sqrt(), action, corner, grade_n);
        let e1 = e + ds * a_mid;
        if action == -1 && brake_start.is_none() {
            brake_start = Some((s0, v0));
        }
        // Stop inside this step? (in the zone at the hand-over speed, elsewhere at zero)
        let e_floor = if in_zone && action <= 0 {
            e_handover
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
            t += dt;
            drive_j += op.electric_power_w.max(0.0) * dt;
            rec_j += (-op.electric_power_w).max(0.0) * dt;
            w_trac += trac_n * dsp;
            w_res += res_n * dsp;
            w_hyd += hyd_n * dsp;
            pe += grade_n * dsp;
            e = e_floor;
            let s_stop = s0 + dsp;
            if e_floor > 0.0 {
                // Hydraulic brake from the hand-over speed to rest.
                let d_hyd = e_floor / veh.hydraulic_decel_mps2;
                t += v_f / veh.hydraulic_decel_mps2;
                w_hyd += m * e_floor;
                e = 0.0;
                s_end = s_stop + d_hyd;
                end = LapEnd::Stopped;
            } else {
                s_end = s_stop;
                end = LapEnd::Stalled { s_m: s_stop };
            }
            push(&mut trace, t, s_end, 0.0, &op, drive_j - rec_j);
            break;
        }
        let v1 = (2.0 * e1.max(0.0)).sqrt();
        let dt = 2.0 * ds / (v0 + v1);
        t += dt;
        // Battery energy: the midpoint operating point over the step's duration.
        if op.electric_power_w >= 0.0 {
            drive_j += op.electric_power_w * dt;
        } else {
            rec_j -= op.electric_power_w * dt;
        }
        w_trac += trac_n * ds;
        w_res += res_n * ds;
        w_hyd += hyd_n * ds;
        pe += grade_n * ds;
        e = e1.max(0.0);
        v0 = v1;
        prev = Some((action, a_mid, grade_n));
        push(&mut trace, t, s0 + ds, v1, &op, drive_j - rec_j);
    }
    let (bs, bv) = brake_start.unzip();
    LapSummary {
        energy_j: drive_j - rec_j,
        drive_energy_j: drive_j,
        recovered_energy_j: rec_j,
        lap_time_s: t,
        distance_m: s_end,
        final_speed_mps: (2.0 * e).sqrt(),
        brake_start_m: bs,
        brake_start_speed_mps: bv,
        end,
        traction_work_j: w_trac,
        resistance_work_j: w_res,
        hydraulic_work_j: w_hyd,
        potential_energy_change_j: pe,
    }
}
