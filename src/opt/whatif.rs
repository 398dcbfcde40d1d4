//! What-if cases: a baseline scenario and changed copies of it (mass, resistance,
//! lap-time limit, laps, stops, dwell, regen), each solved to its DP optimum, and
//! every case's figures beside their difference from the baseline. The engine
//! behind `ecolap whatif`; cases are solved in parallel, the order of the report
//! is the order of the cases whatever the thread count.

use rayon::prelude::*;
use serde::Serialize;

use super::dp::{DpSettings, optimize_strategy_dp};
use crate::model::{ModelError, Scenario};
use crate::sim::rules::verdict;
use crate::sim::{BrakeMode, Violation};
use crate::units::j_to_kwh;

/// A setting a what-if case may change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Param {
    MassKg,
    ResistanceRatio,
    LapTimeS,
    Laps,
    StopsM,
    StopDwellS,
    Regen,
}

impl Param {
    pub const ALL: [Param; 7] = [
        Param::MassKg,
        Param::ResistanceRatio,
        Param::LapTimeS,
        Param::Laps,
        Param::StopsM,
        Param::StopDwellS,
        Param::Regen,
    ];

    /// The name on the command line and in the JSON, e.g. `mass-kg`.
    pub fn name(self) -> &'static str {
        match self {
            Param::MassKg => "mass-kg",
            Param::ResistanceRatio => "resistance-ratio",
            Param::LapTimeS => "lap-time-s",
            Param::Laps => "laps",
            Param::StopsM => "stops-m",
            Param::StopDwellS => "stop-dwell-s",
            Param::Regen => "regen",
        }
    }

    /// The axis label of a sweep over it, with its unit.
    pub fn axis_label(self) -> &'static str {
        match self {
            Param::MassKg => "vehicle mass (kg)",
            Param::ResistanceRatio => "resistance ratio (1 = reference)",
            Param::LapTimeS => "lap-time limit (s)",
            Param::Laps => "laps",
            Param::StopsM => "stop line (m)",
            Param::StopDwellS => "stop dwell (s)",
            Param::Regen => "regen (0 off, 1 on)",
        }
    }

    fn parse(name: &str) -> Result<Self, WhatifError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| WhatifError::UnknownParam(name.to_string()))
    }
}

/// One change: a parameter and its new value (stops: the list of lines, m; regen:
/// 1 on, 0 off).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    pub param: Param,
    pub values: Vec<f64>,
}

/// A bad `--set` or `--sweep`.
#[derive(Debug, thiserror::Error)]
pub enum WhatifError {
    #[error(
        "unknown setting '{0}' (settable: mass-kg, resistance-ratio, lap-time-s, laps, stops-m, stop-dwell-s, regen)"
    )]
    UnknownParam(String),
    #[error("'{0}': expected NAME=VALUE, e.g. mass-kg=169.5")]
    NotAnAssignment(String),
    #[error("'{text}': {why}")]
    BadValue { text: String, why: String },
    #[error("case {case}: {source}")]
    Scenario { case: String, source: ModelError },
}

fn bad(text: &str, why: impl Into<String>) -> WhatifError {
    WhatifError::BadValue {
        text: text.to_string(),
        why: why.into(),
    }
}

fn number(text: &str, v: &str) -> Result<f64, WhatifError> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| bad(text, format!("expected a number, found '{v}'")))
}

/// Parses `NAME=VALUE` (`stops-m=800,1600`; `regen=on|off`).
pub fn parse_set(text: &str) -> Result<Change, WhatifError> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| WhatifError::NotAnAssignment(text.to_string()))?;
    let param = Param::parse(name.trim())?;
    let values = match param {
        Param::Regen => vec![match value.trim() {
            "on" | "1" | "true" => 1.0,
            "off" | "0" | "false" => 0.0,
            v => return Err(bad(text, format!("expected on or off, found '{v}'"))),
        }],
        Param::StopsM if value.trim().is_empty() => Vec::new(),
        Param::StopsM => value
            .split(',')
            .map(|v| number(text, v))
            .collect::<Result<_, _>>()?,
        _ => vec![number(text, value)?],
    };
    Ok(Change { param, values })
}

/// Parses `NAME=FROM:TO:STEP` into one change per value, FROM and TO included
/// (`stops-m` sweeps one stop line).
pub fn parse_sweep(text: &str) -> Result<Vec<Change>, WhatifError> {
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| WhatifError::NotAnAssignment(text.to_string()))?;
    let param = Param::parse(name.trim())?;
    if param == Param::Regen {
        return Err(bad(text, "regen is on or off: use --set regen=off"));
    }
    let parts: Vec<&str> = range.split(':').collect();
    let [from, to, step] = parts[..] else {
        return Err(bad(text, "expected FROM:TO:STEP, e.g. mass-kg=155:185:5"));
    };
    let (from, to, step) = (number(text, from)?, number(text, to)?, number(text, step)?);
    if step <= 0.0 || to < from {
        return Err(bad(text, "expected FROM ≤ TO and a positive STEP"));
    }
    let n = ((to - from) / step + 1e-9).floor() + 1.0;
    if n > 200.0 {
        return Err(bad(text, format!("{n:.0} values; at most 200")));
    }
    let n = n as usize;
    Ok((0..n)
        .map(|k| Change {
            param,
            values: vec![from + k as f64 * step],
        })
        .collect())
}

/// The scenario and brake mode with the changes applied, checked.
pub fn apply(
    base: &Scenario,
    brake: BrakeMode,
    changes: &[Change],
) -> Result<(Scenario, BrakeMode), ModelError> {
    let mut s = base.clone();
    let mut brake = brake;
    for c in changes {
        let v = c.values.first().copied().unwrap_or(0.0);
        match c.param {
            Param::MassKg => s.vehicle = s.vehicle.clone().with_mass(v)?,
            Param::ResistanceRatio => s.vehicle.resistance = s.vehicle.resistance.with_ratio(v)?,
            Param::LapTimeS => {
                if v.is_nan() || v <= 0.0 {
                    return Err(ModelError::parameter(
                        "lap-time-s",
                        format!("expected > 0 s, found {v}"),
                    ));
                }
                s.limits.lap_time_max_s = v;
                // A race-time limit would hide the change: the race is laps × this.
                s.race.time_max_s = None;
            }
            Param::Laps => {
                if v < 1.0 || v.fract() != 0.0 {
                    return Err(ModelError::parameter(
                        "laps",
                        format!("expected a whole number ≥ 1, found {v}"),
                    ));
                }
                s.race.laps = v as usize;
                // As in the app: a race-time limit holds for its own number of laps.
                if s.race.laps != base.race.laps {
                    s.race.time_max_s = None;
                }
            }
            Param::StopsM => s.race.stops_m = c.values.clone(),
            Param::StopDwellS => s.race.stop_dwell_s = v,
            Param::Regen => brake = BrakeMode::with_regen(v != 0.0),
        }
    }
    s.validate_race("what-if")?;
    Ok((s, brake))
}

/// One solved case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// The changes, by name (empty for the baseline).
    pub set: serde_json::Map<String, serde_json::Value>,
    /// Energy per lap at the optimum (the race's over its laps), J.
    pub energy_j: f64,
    /// Energy of the whole race at the optimum, J.
    pub race_energy_j: f64,
    /// Race time (the lap time for one lap), s.
    pub lap_time_s: f64,
    pub km_per_kwh: f64,
    /// Whether the optimum meets every rule.
    pub feasible: bool,
    pub violations: Vec<Violation>,
    /// Differences from the baseline: race energy, J and %; time, s.
    pub delta_j: f64,
    pub delta_pct: f64,
    pub delta_time_s: f64,
}

/// The baseline and the cases.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub baseline: CaseResult,
    pub cases: Vec<CaseResult>,
}

fn set_map(changes: &[Change]) -> serde_json::Map<String, serde_json::Value> {
    changes
        .iter()
        .map(|c| {
            let v = match (c.param, c.values.as_slice()) {
                (Param::StopsM, vs) => serde_json::json!(vs),
                (Param::Regen, [v]) => serde_json::json!(if *v != 0.0 { "on" } else { "off" }),
                (_, [v]) => serde_json::json!(v),
                (_, vs) => serde_json::json!(vs),
            };
            (c.param.name().to_string(), v)
        })
        .collect()
}

fn solve(s: &Scenario, brake: BrakeMode, dp: &DpSettings, changes: &[Change]) -> CaseResult {
    let o = optimize_strategy_dp(s, brake, dp);
    let run = &o.summary;
    let v = verdict(s, &o.z, run);
    CaseResult {
        set: set_map(changes),
        energy_j: run.energy_j / s.race.laps as f64,
        race_energy_j: run.energy_j,
        lap_time_s: run.lap_time_s,
        km_per_kwh: if run.energy_j > 0.0 {
            run.distance_m / 1000.0 / j_to_kwh(run.energy_j)
        } else {
            f64::INFINITY
        },
        feasible: o.feasible && v.is_legal(),
        violations: v.violations,
        delta_j: 0.0,
        delta_pct: 0.0,
        delta_time_s: 0.0,
    }
}

/// Solves the baseline and every case to its DP optimum; `solved` is called after
/// each (for a progress bar).
pub fn run(
    base: &Scenario,
    brake: BrakeMode,
    cases: &[Vec<Change>],
    dp: &DpSettings,
    solved: &(dyn Fn() + Sync),
) -> Result<Report, WhatifError> {
    let scenarios = cases
        .iter()
        .map(|c| {
            apply(base, brake, c).map_err(|source| WhatifError::Scenario {
                case: serde_json::Value::Object(set_map(c)).to_string(),
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    // The baseline beside the cases (each solve is parallel within, not
    // throughout).
    let (baseline, mut out) = rayon::join(
        || {
            let b = solve(base, brake, dp, &[]);
            solved();
            b
        },
        || {
            scenarios
                .par_iter()
                .zip(cases)
                .map(|((s, b), c)| {
                    let r = solve(s, *b, dp, c);
                    solved();
                    r
                })
                .collect::<Vec<CaseResult>>()
        },
    );
    for c in &mut out {
        c.delta_j = c.race_energy_j - baseline.race_energy_j;
        c.delta_pct = 100.0 * c.delta_j / baseline.race_energy_j;
        c.delta_time_s = c.lap_time_s - baseline.lap_time_s;
    }
    Ok(Report {
        baseline,
        cases: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_sweeps_are_parsed_and_bad_ones_named() {
        assert_eq!(
            parse_set("mass-kg=169.5").unwrap(),
            Change {
                param: Param::MassKg,
                values: vec![169.5]
            }
        );
        assert_eq!(
            parse_set("stops-m=800,1600").unwrap().values,
            vec![800.0, 1600.0]
        );
        assert_eq!(parse_set("regen=off").unwrap().values, vec![0.0]);
        let sweep = parse_sweep("mass-kg=155:185:5").unwrap();
        assert_eq!(sweep.len(), 7);
        assert_eq!(sweep[6].values, vec![185.0]);
        for bad in ["mass=3", "mass-kg", "mass-kg=heavy", "regen=maybe"] {
            assert!(parse_set(bad).is_err(), "{bad}");
        }
        for bad in [
            "mass-kg=185:155:5",
            "mass-kg=1:2",
            "regen=0:1:1",
            "laps=1:1000:1",
        ] {
            assert!(parse_sweep(bad).is_err(), "{bad}");
        }
        let e = parse_set("mass-kg=heavy").unwrap_err().to_string();
        assert!(e.contains("expected a number, found 'heavy'"), "{e}");
    }

    #[test]
    fn changes_apply_and_bad_ones_are_refused() {
        let base = Scenario::default_embedded();
        let (s, b) = apply(
            &base,
            BrakeMode::Regenerative,
            &[
                parse_set("mass-kg=170").unwrap(),
                parse_set("regen=off").unwrap(),
            ],
        )
        .unwrap();
        assert_eq!(s.vehicle.mass_kg, 170.0);
        assert_eq!(b, BrakeMode::with_regen(false));
        assert!(
            apply(&base, b, &[parse_set("stops-m=1205").unwrap()]).is_err(),
            "off the grid"
        );
        assert!(apply(&base, b, &[parse_set("laps=1.5").unwrap()]).is_err());
        assert!(apply(&base, b, &[parse_set("mass-kg=-3").unwrap()]).is_err());
    }
}
