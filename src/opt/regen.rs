//! Regeneration on and off in one comparison: each optimised by the DP, and the
//! regen optimum driven with friction brakes only, so a strategist sees what
//! regeneration saves and how much of that is the strategy.

use serde::Serialize;

use super::dp::{DpSettings, optimize_strategy_dp};
use crate::model::Scenario;
use crate::sim::BrakeMode;
use crate::sim::rules::verdict;

/// One row of the regeneration comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegenRow {
    /// Race energy, J.
    pub energy_j: f64,
    pub time_s: f64,
    pub legal: bool,
    /// The rules the row's run breaks, each with its numbers (empty when legal).
    pub broken: Vec<String>,
}

impl RegenRow {
    /// The row's energy against `base`'s, %.
    pub fn pct_of(&self, base: &RegenRow) -> f64 {
        100.0 * (self.energy_j - base.energy_j) / base.energy_j
    }
}

/// Regen on and off, each at its own optimum, and the regen optimum driven with
/// friction brakes only: what regeneration saves, and how much of that is the
/// strategy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegenComparison {
    pub regen_optimum: RegenRow,
    pub friction_optimum: RegenRow,
    /// The regen optimum's strategy with friction brakes.
    pub regen_strategy_friction: RegenRow,
}

/// Solves the scenario with and without regeneration (in parallel).
pub fn regen_comparison(s: &Scenario, dp: &DpSettings) -> RegenComparison {
    let (on, off) = (BrakeMode::with_regen(true), BrakeMode::with_regen(false));
    let (regen, friction) = rayon::join(
        || optimize_strategy_dp(s, on, dp),
        || optimize_strategy_dp(s, off, dp),
    );
    let row = |z: &[crate::model::Action], run: &crate::sim::LapSummary, ok: bool| {
        let v = verdict(s, z, run);
        let mut broken: Vec<String> = v.violations.iter().map(|x| x.to_string()).collect();
        if !ok && broken.is_empty() {
            broken.push("no plan met the rules".into());
        }
        RegenRow {
            energy_j: run.energy_j,
            time_s: run.lap_time_s,
            legal: ok && v.is_legal(),
            broken,
        }
    };
    let course = crate::sim::Course::new(s);
    let mixed = crate::sim::simulate_lap(s, &course, &regen.z, off, None);
    RegenComparison {
        regen_optimum: row(&regen.z, &regen.summary, regen.feasible),
        friction_optimum: row(&friction.z, &friction.summary, friction.feasible),
        regen_strategy_friction: row(&regen.z, &mixed, true),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regeneration_saves_and_each_optimum_beats_the_other_strategy() {
        let s = Scenario::default_embedded();
        let c = regen_comparison(&s, &DpSettings::default());
        assert!(c.regen_optimum.legal && c.friction_optimum.legal);
        assert!(c.regen_optimum.energy_j < c.friction_optimum.energy_j);
        // With friction brakes the friction optimum is at least as good as the
        // regen strategy (both legal), up to the DP's grid.
        assert!(
            c.friction_optimum.energy_j <= c.regen_strategy_friction.energy_j + 5.0,
            "{c:?}"
        );
        assert!(c.regen_strategy_friction.energy_j > c.regen_optimum.energy_j);
    }
}
