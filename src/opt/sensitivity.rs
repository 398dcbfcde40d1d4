//! The paper's sensitivity analysis: the braking optimisation repeated with the
//! vehicle mass and the resistance force scaled (3 attempts per case). Mass cases
//! hold the resistance at 1; resistance cases hold the mass at 1.

use serde::Serialize;

use super::braking::optimize_braking;
use super::dp::{DpSettings, optimize_strategy_dp_observed};
use super::ga::{GaSettings, Progress};
use super::solver::Control;
use crate::model::scenario::BrakingTorque;
use crate::model::{ModelError, Powertrain, Scenario, Vehicle};
use crate::sim::rules::verdict;
use crate::sim::{BrakeMode, BrakingSetup};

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
    /// The race at the optimum of the case (the DP, with the case's optimal torque
    /// function), once [`race_energies`] has run: energy per lap and per race, J,
    /// race time, s, and whether it meets the rules.
    pub lap_energy_j: Option<f64>,
    pub race_energy_j: Option<f64>,
    pub race_time_s: Option<f64>,
    pub race_feasible: Option<bool>,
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
        // Both ratios scale the vehicle as it is (its own resistance ratio included).
        v.resistance = v
            .resistance
            .with_ratio(vehicle.resistance.ratio * resistance_ratio)?;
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
            lap_energy_j: None,
            race_energy_j: None,
            race_time_s: None,
            race_feasible: None,
        });
    }
    Ok(Some(out))
}

/// Adds to each case the race at its optimum: the scenario with the case's mass,
/// resistance and optimal torque function, solved by the DP (cases in parallel).
/// Answers "what does this cost per race", beside the braking recovery. Returns
/// `Ok(false)` if cancelled before it finished (the cases keep what they had).
pub fn race_energies(
    scenario: &Scenario,
    brake: BrakeMode,
    cases: &mut [Case],
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<bool, ModelError> {
    use rayon::prelude::*;
    let scenarios = cases
        .iter()
        .map(|c| {
            let mut s = scenario.clone();
            s.vehicle = s.vehicle.clone().with_mass(c.mass_kg)?;
            let ratio = scenario.vehicle.resistance.ratio * c.resistance_ratio;
            s.vehicle.resistance = s.vehicle.resistance.with_ratio(ratio)?;
            s.braking_torque = BrakingTorque::new(&c.torque_nm)?;
            Ok(s)
        })
        .collect::<Result<Vec<_>, ModelError>>()?;
    let never = std::sync::atomic::AtomicBool::new(false);
    let cancel = cancel.unwrap_or(&never);
    let runs: Vec<Option<(f64, f64, bool)>> = scenarios
        .par_iter()
        .map(|s| {
            let o =
                optimize_strategy_dp_observed(s, brake, &DpSettings::default(), cancel, |_| {})?;
            let legal = o.feasible && verdict(s, &o.z, &o.summary).is_legal();
            Some((o.summary.energy_j, o.summary.lap_time_s, legal))
        })
        .collect();
    if runs.iter().any(Option::is_none) {
        return Ok(false);
    }
    for ((c, r), s) in cases
        .iter_mut()
        .zip(runs.into_iter().flatten())
        .zip(&scenarios)
    {
        c.race_energy_j = Some(r.0);
        c.lap_energy_j = Some(r.0 / s.race.laps as f64);
        c.race_time_s = Some(r.1);
        c.race_feasible = Some(r.2);
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;

    /// Independent answer: mass cases at resistance 1, then resistance cases at
    /// mass 1, each in the order given.
    #[test]
    fn the_cases_vary_one_ratio_at_a_time() {
        assert_eq!(
            cases(&[0.9, 1.1], &[1.2]),
            [(0.9, 1.0), (1.1, 1.0), (1.0, 1.2)]
        );
        assert!(cases(&[], &[]).is_empty());
    }

    /// Independent answer for the ordering: at the same start speed a heavier car
    /// has more kinetic energy to recover, and more resistance takes more of it
    /// (the exact optimum, free of the GA's noise, shows both); the GA stays
    /// under the exact optimum of each case; the observer hears each case start
    /// and end, in order; a cancelled sweep returns nothing.
    #[test]
    fn the_sweep_scales_the_car_and_reports_each_case() {
        let s = Scenario::default_embedded();
        let setup = BrakingSetup::paper(&s);
        let mut settings = GaSettings::new(30, 1);
        settings.max_generations = 10;
        let pairs = [(0.8, 1.0), (1.0, 1.0), (1.2, 1.0), (1.0, 1.3)];
        let sweep = |control: &mut Control<'_>| {
            sensitivity(
                &s.vehicle,
                &s.powertrain,
                setup,
                &settings,
                1,
                &pairs,
                control,
            )
        };
        let mut heard = Vec::new();
        let mut observe = |p: &Progress| heard.push(p.generation);
        let out = sweep(&mut Control::new(None, &mut observe))
            .unwrap()
            .expect("not cancelled");
        assert_eq!(heard, [0, 1, 1, 2, 2, 3, 3, 4]);
        assert_eq!(out.len(), 4);
        for (c, &(m, r)) in out.iter().zip(&pairs) {
            assert_eq!((c.mass_ratio, c.resistance_ratio), (m, r));
            assert!((c.mass_kg - m * s.vehicle.mass_kg).abs() < 1e-9);
            assert!(c.recovered_energy_j > 0.0);
            assert!(c.recovered_energy_j <= c.exact_recovered_energy_j + 1e-6);
            assert_eq!(c.torque_nm.len(), s.braking_torque.values_nm().len());
        }
        let exact: Vec<f64> = out.iter().map(|c| c.exact_recovered_energy_j).collect();
        assert!(exact[0] < exact[1] && exact[1] < exact[2], "{exact:?}");
        assert!(exact[3] < exact[1], "{exact:?}");

        let cancel = AtomicBool::new(true);
        let mut quiet = |_: &Progress| {};
        let none = sweep(&mut Control::new(Some(&cancel), &mut quiet));
        assert!(none.unwrap().is_none());
    }
}
