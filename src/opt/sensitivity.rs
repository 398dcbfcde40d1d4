//! The paper's sensitivity analysis: the braking optimisation repeated with the
//! vehicle mass and the resistance force scaled (3 attempts per case). Mass cases
//! hold the resistance at 1; resistance cases hold the mass at 1.

use serde::Serialize;

use super::braking::optimize_braking;
use super::ga::{GaSettings, Progress};
use super::solver::Control;
use crate::model::{ModelError, Powertrain, Vehicle};
use crate::sim::BrakingSetup;

/// One case of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    pub mass_ratio: f64,
    pub resistance_ratio: f64,
    pub mass_kg: f64,
    pub torque_nm: Vec<f64>,
    pub recovered_energy_j: f64,
    pub recovery_efficiency: f64,
    pub braking_distance_m: f64,
    pub generations: usize,
    pub evaluations: usize,
    pub exact_recovered_energy_j: f64,
}

/// The (mass ratio, resistance ratio) pairs of a sweep.
pub fn cases(mass_ratios: &[f64], resistance_ratios: &[f64]) -> Vec<(f64, f64)> {
    mass_ratios
        .iter()
        .map(|&m| (m, 1.0))
        .chain(resistance_ratios.iter().map(|&r| (1.0, r)))
        .collect()
}

/// Runs the sweep under the same [`Control`] as every solver: the observer is told
/// as each case starts (`generation` = its index) and ends (`best_cost` = the
/// recovered energy, J); `Ok(None)` when cancelled.
pub fn sensitivity(
    vehicle: &Vehicle,
    powertrain: &Powertrain,
    setup: BrakingSetup,
    settings: &GaSettings,
    attempts: usize,
    pairs: &[(f64, f64)],
    control: &mut Control<'_>,
) -> Result<Option<Vec<Case>>, ModelError> {
    let mut out = Vec::with_capacity(pairs.len());
    let mut evaluations = 0;
    for (k, &(mass_ratio, resistance_ratio)) in pairs.iter().enumerate() {
        if control.cancelled() {
            return Ok(None);
        }
        control.observe(&Progress {
            generation: k,
            best_cost: f64::NAN,
            mean_cost: f64::NAN,
            evaluations,
        });
        let mut v = vehicle.clone().with_mass(vehicle.mass_kg * mass_ratio)?;
        v.resistance = v.resistance.with_ratio(resistance_ratio)?;
        let cancel = control.cancel_flag();
        let best = optimize_braking(&v, powertrain, setup, settings, attempts, cancel, |_, _| {});
        if best.cancelled {
            return Ok(None);
        }
        evaluations += best.evaluations;
        control.observe(&Progress {
            generation: k + 1,
            best_cost: best.summary.recovered_energy_j,
            mean_cost: f64::NAN,
            evaluations,
        });
        out.push(Case {
            mass_ratio,
            resistance_ratio,
            mass_kg: v.mass_kg,
            torque_nm: best.torque_nm,
            recovered_energy_j: best.summary.recovered_energy_j,
            recovery_efficiency: best.summary.recovery_efficiency,
            braking_distance_m: best.summary.braking_distance_m,
            generations: best.generations,
            evaluations: best.evaluations,
            exact_recovered_energy_j: best.exact.recovered_energy_j,
        });
    }
    Ok(Some(out))
}
