//! A pinned baseline: the scenario and its result kept aside, so that every later
//! result is shown with its difference from it (J, %, km/kWh, time; per lap and per
//! race) and its speed and energy can be drawn beside the current ones.

use crate::model::{Action, Scenario};
use crate::sim::{LapSummary, TracePoint};
use crate::units::j_to_kwh;

/// What "Pin as baseline" keeps.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// A short description for the panel, e.g. "164.5 kg · ratio 1.00 · regen on".
    pub label: String,
    pub scenario: Scenario,
    pub strategy: Vec<Action>,
    pub lap: LapSummary,
    pub lap_trace: Vec<TracePoint>,
    /// Whether the result was the optimum of its scenario when pinned.
    pub optimal: bool,
}

/// The figures a result is compared on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// Net electric energy of the whole race, J.
    pub race_energy_j: f64,
    /// Per lap (the race's energy over its laps), J.
    pub lap_energy_j: f64,
    pub km_per_kwh: f64,
    /// Race time (the lap time for one lap), s.
    pub time_s: f64,
    /// The race's shape: laps and mandatory stops per lap.
    pub laps: usize,
    pub stops_per_lap: usize,
}

impl Figures {
    pub fn of(scenario: &Scenario, lap: &LapSummary) -> Self {
        Self {
            race_energy_j: lap.energy_j,
            lap_energy_j: lap.energy_j / scenario.race.laps as f64,
            km_per_kwh: km_per_kwh(lap.distance_m, lap.energy_j),
            time_s: lap.lap_time_s,
            laps: scenario.race.laps,
            stops_per_lap: scenario.race.stops_m.len(),
        }
    }

    /// "1 lap" or "7 laps, 1 stop a lap".
    pub fn shape(&self) -> String {
        let laps = if self.laps == 1 {
            "1 lap".to_string()
        } else {
            format!("{} laps", self.laps)
        };
        match self.stops_per_lap {
            0 => laps,
            1 => format!("{laps}, 1 stop a lap"),
            n => format!("{laps}, {n} stops a lap"),
        }
    }
}

/// Distance per energy, km/kWh (infinite for a run that costs nothing).
pub fn km_per_kwh(distance_m: f64, energy_j: f64) -> f64 {
    if energy_j <= 0.0 {
        f64::INFINITY
    } else {
        distance_m / 1000.0 / j_to_kwh(energy_j)
    }
}

/// A result against the baseline: current − baseline. Races of another shape
/// (laps, stops) are compared per lap only: their race energy and time are
/// `None`, and `shapes` says what each was.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub race_energy_j: Option<f64>,
    pub lap_energy_j: f64,
    /// Relative to the baseline's race energy (its energy per lap when the shapes
    /// differ), %.
    pub energy_pct: f64,
    pub km_per_kwh: f64,
    pub time_s: Option<f64>,
    /// "baseline 1 lap, now 7 laps" when the shapes differ.
    pub shapes: Option<String>,
}

impl Difference {
    pub fn between(now: &Figures, base: &Figures) -> Self {
        let same = (now.laps, now.stops_per_lap) == (base.laps, base.stops_per_lap);
        let pct = |a: f64, b: f64| {
            if b > 0.0 {
                100.0 * (a - b) / b
            } else {
                f64::NAN
            }
        };
        Self {
            race_energy_j: same.then_some(now.race_energy_j - base.race_energy_j),
            lap_energy_j: now.lap_energy_j - base.lap_energy_j,
            energy_pct: if same {
                pct(now.race_energy_j, base.race_energy_j)
            } else {
                pct(now.lap_energy_j, base.lap_energy_j)
            },
            km_per_kwh: now.km_per_kwh - base.km_per_kwh,
            time_s: same.then_some(now.time_s - base.time_s),
            shapes: (!same).then(|| format!("baseline {}, now {}", base.shape(), now.shape())),
        }
    }
}

impl Baseline {
    pub fn figures(&self) -> Figures {
        Figures::of(&self.scenario, &self.lap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_now_minus_baseline() {
        let base = Figures {
            race_energy_j: 70_000.0,
            lap_energy_j: 35_000.0,
            km_per_kwh: 240.0,
            time_s: 680.0,
            laps: 2,
            stops_per_lap: 0,
        };
        let now = Figures {
            race_energy_j: 71_400.0,
            lap_energy_j: 35_700.0,
            km_per_kwh: 235.0,
            time_s: 679.0,
            ..base
        };
        let d = Difference::between(&now, &base);
        assert_eq!(d.race_energy_j, Some(1400.0));
        assert_eq!(d.lap_energy_j, 700.0);
        assert!((d.energy_pct - 2.0).abs() < 1e-12);
        assert_eq!(d.km_per_kwh, -5.0);
        assert_eq!(d.time_s, Some(-1.0));
        assert_eq!(d.shapes, None);
    }

    /// A 1-lap baseline against a 7-lap race: per lap only, and both shapes said.
    #[test]
    fn races_of_another_shape_compare_per_lap() {
        let base = Figures {
            race_energy_j: 35_000.0,
            lap_energy_j: 35_000.0,
            km_per_kwh: 240.0,
            time_s: 340.0,
            laps: 1,
            stops_per_lap: 0,
        };
        let now = Figures {
            race_energy_j: 7.0 * 36_050.0,
            lap_energy_j: 36_050.0,
            km_per_kwh: 233.0,
            time_s: 2380.0,
            laps: 7,
            stops_per_lap: 1,
        };
        let d = Difference::between(&now, &base);
        assert_eq!(d.race_energy_j, None);
        assert_eq!(d.time_s, None);
        assert!((d.energy_pct - 3.0).abs() < 1e-9, "{}", d.energy_pct);
        assert_eq!(
            d.shapes.as_deref(),
            Some("baseline 1 lap, now 7 laps, 1 stop a lap")
        );
    }

    #[test]
    fn km_per_kwh_of_a_lap() {
        // 2312 m on 36 000 J = 0.01 kWh: 231.2 km/kWh.
        assert!((km_per_kwh(2312.0, 36_000.0) - 231.2).abs() < 1e-9);
        assert!(km_per_kwh(2312.0, 0.0).is_infinite());
    }
}
