//! The exact optimum of the braking problem. Written over speed instead of time
//! (dt = m·dv / (F_brake + F_res) on a flat road), the recovered energy is
//! ∫ m·(F_brake·v − P_loss(v, M)) / (F_brake + F_res(v)) dv: no term couples
//! different speeds, so the best torque can be chosen at each speed on its own.
//!
//! The integral is taken on the same Simpson nodes as the braking simulation, with
//! the pointwise best torque at each node; Simpson's weights are positive, so this
//! bounds every torque function the simulation can evaluate: no 13-node function
//! recovers more.

use serde::Serialize;

use crate::model::{Powertrain, Vehicle};
use crate::sim::{BrakingSetup, integrate_braking};

/// Torque resolution of the pointwise search before refinement, Nm.
const SCAN_STEP_NM: f64 = 0.05;

/// The exact reference.
#[derive(Debug, Clone, Serialize)]
pub struct ExactBraking {
    pub recovered_energy_j: f64,
    pub recovery_efficiency: f64,
    pub braking_distance_m: f64,
    pub braking_time_s: f64,
    /// The optimal torque at a few speeds for plots: (speed m/s, torque Nm).
    pub curve: Vec<(f64, f64)>,
}

/// The pointwise best braking torque at `speed_mps` (Nm, ≤ 0).
pub fn best_torque_nm(vehicle: &Vehicle, pt: &Powertrain, speed_mps: f64) -> f64 {
    let r = vehicle.wheel_radius_m;
    let omega = speed_mps / r;
    let res_n = vehicle.resistance.straight_force_n(speed_mps);
    let m_max = pt.max_brake_torque_nm(omega);
    // Recovered energy per unit speed drop, up to the factor m.
    let gain = |m_abs: f64| {
        let op = pt.operate(omega, -m_abs);
        let decel_n = -op.torque_nm / r + res_n;
        if decel_n <= 1e-12 {
            f64::NEG_INFINITY
        } else {
            -op.electric_power_w / decel_n
        }
    };
    let steps = (m_max / SCAN_STEP_NM).ceil().max(1.0) as usize;
    let (mut best_m, mut best_g) = (0.0, gain(0.0));
    for k in 1..=steps {
        let m = (m_max * k as f64 / steps as f64).min(m_max);
        let g = gain(m);
        if g > best_g {
            best_g = g;
            best_m = m;
        }
    }
    // Golden-section refinement around the best scan point.
    let h = m_max / steps as f64;
    let (mut a, mut b) = ((best_m - h).max(0.0), (best_m + h).min(m_max));
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let c = b - phi * (b - a);
        let d = a + phi * (b - a);
        if gain(c) >= gain(d) { b = d } else { a = c }
    }
    let m = 0.5 * (a + b);
    if gain(m) > best_g { -m } else { -best_m }
}

/// The pointwise best torque at the 13 nodes of the braking-torque function: the
/// function a car starts from when its powertrain is its own (a datasheet or
/// measured maps) and no function is given, since the embedded one was optimised
/// for the SZEmission's machine.
pub fn node_optimum(vehicle: &Vehicle, pt: &Powertrain) -> crate::model::scenario::BrakingTorque {
    let torques: Vec<f64> = crate::model::scenario::brake_node_speeds_kmh()
        .iter()
        .map(|&kmh| best_torque_nm(vehicle, pt, crate::units::kmh_to_mps(kmh)).min(0.0))
        .collect();
    match crate::model::scenario::BrakingTorque::new(&torques) {
        Ok(t) => t,
        // best_torque_nm returns finite torques ≤ 0; reaching this is a defect.
        Err(e) => panic!("the pointwise optimum is not a torque function: {e}"),
    }
}

/// Gives `s` the pointwise optimum of its own powertrain as its braking-torque
/// function when its powertrain is not the embedded surrogate and `torque_given`
/// is false; says whether it did.
pub fn own_torque_unless_given(s: &mut crate::model::Scenario, torque_given: bool) -> bool {
    use crate::model::scenario::PowertrainOrigin;
    if torque_given || s.powertrain_origin == PowertrainOrigin::Surrogate {
        return false;
    }
    s.braking_torque = node_optimum(&s.vehicle, &s.powertrain);
    true
}

/// The exact optimum over the braking run.
pub fn exact_braking(vehicle: &Vehicle, pt: &Powertrain, setup: BrakingSetup) -> ExactBraking {
    let s = integrate_braking(vehicle, pt, setup, |v| best_torque_nm(vehicle, pt, v), None);
    let curve = (0..=24)
        .map(|k| {
            let v = setup.end_speed_mps
                + (setup.start_speed_mps - setup.end_speed_mps) * k as f64 / 24.0;
            (v, best_torque_nm(vehicle, pt, v))
        })
        .collect();
    ExactBraking {
        recovered_energy_j: s.recovered_energy_j,
        recovery_efficiency: s.recovery_efficiency,
        braking_distance_m: s.braking_distance_m,
        braking_time_s: s.braking_time_s,
        curve,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Scenario;

    /// Independent answer, by brute force: the recovered energy per unit speed drop,
    /// −P_elec / (F_brake + F_res), scanned every 0.5 mNm (a hundred times finer
    /// than the search's own scan). Where its best lies inside the torque range,
    /// the search finds it to a few mNm; nowhere does it recover less.
    #[test]
    fn the_pointwise_torque_is_the_argmax_of_a_fine_scan() {
        let s = Scenario::default_embedded();
        let (v, pt) = (&s.vehicle, &s.powertrain);
        let mut interior = 0;
        for k in 1..=12 {
            let speed_mps = 1.0 + 0.75 * f64::from(k);
            let omega = speed_mps / v.wheel_radius_m;
            let res_n = v.resistance.straight_force_n(speed_mps);
            let gain = |m_abs: f64| {
                let op = pt.operate(omega, -m_abs);
                -op.electric_power_w / (m_abs / v.wheel_radius_m + res_n)
            };
            let m_max = pt.max_brake_torque_nm(omega);
            let n = (m_max / 5e-4).ceil() as usize;
            let (best_m, best_g) = (0..=n)
                .map(|i| m_max * i as f64 / n as f64)
                .map(|m| (m, gain(m)))
                .fold(
                    (0.0, f64::NEG_INFINITY),
                    |a, b| if b.1 > a.1 { b } else { a },
                );
            let found_nm = -best_torque_nm(v, pt, speed_mps);
            assert!(
                gain(found_nm) >= best_g - 1e-9 * best_g.abs(),
                "{speed_mps} m/s: {found_nm} Nm"
            );
            if best_m > 0.01 && best_m < m_max - 0.01 {
                interior += 1;
                assert!(
                    (found_nm - best_m).abs() < 2e-3,
                    "{speed_mps} m/s: {found_nm} Nm against {best_m} Nm"
                );
            }
        }
        assert!(
            interior >= 4,
            "only {interior} speeds have an interior optimum"
        );
    }
}
