//! The braking run (paper Eq. 4–11): from v_start to v_end on a flat straight with a
//! braking-torque function of speed.
//!
//! On a flat road the speed falls monotonically, so the run is integrated over
//! speed rather than time: dt = m·dv / D(v), ds = v·dt, with the decelerating force
//! D = F_brake + F_res. Every quantity is then a plain integral over v, computed with
//! composite Simpson on a fixed speed grid (`STEPS` intervals), so a run costs a few
//! hundred map lookups and no step-size control. Simpson integrates m·v exactly, so
//! the energy balance ½m(v₀²−v₁²) = W_brake + W_res closes to rounding.

use serde::Serialize;

use super::trace::TracePoint;
use crate::model::scenario::BrakingTorque;
use crate::model::{Powertrain, Scenario, Vehicle};
use crate::units::{kmh_to_mps, radps_to_rpm};

/// Speed intervals of the quadrature (0.5 km/h each for 30 → 3 km/h).
pub const STEPS: usize = 54;

/// Start and end of the braking manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakingSetup {
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
}

impl BrakingSetup {
    /// The paper's manoeuvre: 30 km/h down to the hydraulic hand-over speed.
    pub fn paper(scenario: &Scenario) -> Self {
        Self {
            start_speed_mps: kmh_to_mps(30.0),
            end_speed_mps: scenario.vehicle.brake_handover_speed_mps(),
        }
    }
}

/// What a braking run produced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakingSummary {
    /// Electric energy returned to the battery (Eq. 11), J, positive when recovered.
    pub recovered_energy_j: f64,
    /// Mechanical work done by the braking torque, J (≥ 0).
    pub braking_work_j: f64,
    /// Work done against the driving resistance, J.
    pub resistance_work_j: f64,
    /// Kinetic energy given up, J.
    pub kinetic_energy_j: f64,
    /// recovered / braking work (0..1 for a sensible function).
    pub recovery_efficiency: f64,
    pub braking_distance_m: f64,
    pub braking_time_s: f64,
    /// False when the car would never reach the end speed (no decelerating force at
    /// some speed); the other fields are then meaningless.
    pub stops: bool,
}

/// Integrand values at one speed: derivatives with respect to speed.
struct Rates {
    dt: f64,
    ds: f64,
    de_rec: f64,
    dw_brake: f64,
    dw_res: f64,
}

/// Runs the braking manoeuvre with the scenario's vehicle, powertrain and torque
/// function. With `trace`, one point per speed node is recorded.
pub fn simulate_braking(
    scenario: &Scenario,
    setup: BrakingSetup,
    trace: Option<&mut Vec<TracePoint>>,
) -> BrakingSummary {
    let torque = &scenario.braking_torque;
    integrate_braking(
        &scenario.vehicle,
        &scenario.powertrain,
        setup,
        |v| torque.torque_nm(v),
        trace,
    )
}

/// The braking run for a torque function given apart from a scenario.
pub fn simulate_braking_with(
    vehicle: &Vehicle,
    powertrain: &Powertrain,
    torque: &BrakingTorque,
    setup: BrakingSetup,
) -> BrakingSummary {
    integrate_braking(vehicle, powertrain, setup, |v| torque.torque_nm(v), None)
}

/// The quadrature behind every braking run: `torque_at(speed_mps)` gives the torque
/// reference (Nm, ≤ 0), evaluated at the Simpson nodes v₀ − k·h/2 only.
pub fn integrate_braking(
    vehicle: &Vehicle,
    pt: &Powertrain,
    setup: BrakingSetup,
    torque_at: impl Fn(f64) -> f64,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> BrakingSummary {
    let mass_kg = vehicle.mass_kg;
    let r = vehicle.wheel_radius_m;
    let (v0, v1) = (setup.start_speed_mps, setup.end_speed_mps);
    let mut stops = v0 > v1;
    let point = |v: f64| {
        let omega = v / r;
        pt.operate(omega, torque_at(v))
    };
    let mut rates = |v: f64| -> Rates {
        let op = point(v);
        let brake_n = (-op.torque_nm / r).max(0.0);
        let res_n = vehicle.resistance.straight_force_n(v);
        let decel_n = brake_n + res_n;
        if decel_n <= 1e-9 {
            stops = false;
            return Rates {
                dt: 0.0,
                ds: 0.0,
                de_rec: 0.0,
                dw_brake: 0.0,
                dw_res: 0.0,
            };
        }
        let k = mass_kg / decel_n; // dt/dv
        Rates {
            dt: k,
            ds: k * v,
            de_rec: -k * op.electric_power_w,
            dw_brake: k * brake_n * v,
            dw_res: k * res_n * v,
        }
    };
    let h = (v0 - v1) / STEPS as f64; // speed decrement per interval
    let (mut t, mut s, mut e_rec, mut w_b, mut w_r) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut prev = rates(v0);
    let record = |trace: &mut Option<&mut Vec<TracePoint>>, v: f64, t: f64, s: f64, e_rec: f64| {
        if let Some(tr) = trace.as_deref_mut() {
            let op = point(v);
            tr.push(TracePoint {
                t_s: t,
                s_m: s,
                speed_mps: v,
                torque_nm: op.torque_nm,
                wheel_speed_rpm: radps_to_rpm(v / r),
                mech_power_w: op.mech_power_w,
                electric_power_w: op.electric_power_w,
                loss_w: op.loss_w,
                energy_j: -e_rec,
                mode: op.mode,
            });
        }
    };
    record(&mut trace, v0, 0.0, 0.0, 0.0);
    for k in 0..STEPS {
        let va = v0 - h * k as f64;
        let vb = v0 - h * (k + 1) as f64;
        let mid = rates(0.5 * (va + vb));
        let end = rates(vb);
        let w = h / 6.0;
        t += w * (prev.dt + 4.0 * mid.dt + end.dt);
        s += w * (prev.ds + 4.0 * mid.ds + end.ds);
        e_rec += w * (prev.de_rec + 4.0 * mid.de_rec + end.de_rec);
        w_b += w * (prev.dw_brake + 4.0 * mid.dw_brake + end.dw_brake);
        w_r += w * (prev.dw_res + 4.0 * mid.dw_res + end.dw_res);
        prev = end;
        record(&mut trace, vb, t, s, e_rec);
    }
    let kinetic = 0.5 * mass_kg * (v0 * v0 - v1 * v1);
    BrakingSummary {
        recovered_energy_j: e_rec,
        braking_work_j: w_b,
        resistance_work_j: w_r,
        kinetic_energy_j: kinetic,
        recovery_efficiency: if w_b > 0.0 { e_rec / w_b } else { 0.0 },
        braking_distance_m: s,
        braking_time_s: t,
        stops,
    }
}
