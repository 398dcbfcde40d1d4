//! The paper's sensitivity analysis: the braking optimisation repeated with the
//! vehicle mass and the resistance force scaled (3 attempts per case). Mass cases
//! hold the resistance at 1; resistance cases hold the mass at 1.

use serde::Serialize;

use super::braking::optimize_braking;
use super::ga::GaSettings;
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

/// Runs the sweep; `on_case` is told when each case starts (index, total).
pub fn sensitivity(
    vehicle: &Vehicle,
    powertrain: &Powertrain,
    setup: BrakingSetup,
    settings: &GaSettings,
    attempts: usize,
    pairs: &[(f64, f64)],
    mut on_case: impl FnMut(usize, usize),
) -> Result<Vec<Case>, ModelError> {
    let mut out = Vec::with_capacity(pairs.len());
    for (k, &(mass_ratio, resistance_ratio)) in pairs.iter().enumerate() {
        on_case(k, pairs.len());
        let mut v = vehicle.clone().with_mass(vehicle.mass_kg * mass_ratio)?;
        v.resistance = v.resistance.with_ratio(resistance_ratio)?;
        let best = optimize_braking(&v, powertrain, setup, settings, attempts, None, |_, _| {});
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
    Ok(out)
}
