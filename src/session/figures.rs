//! The lap panel's figures: the result on screen, or, while the optimum of an
//! edit is on its way, the last legal result marked out of date, so the panel
//! never shows an interim plan that breaks the rules as if it were a result.

use super::Session;
use super::live::LiveState;
use crate::sim::LapSummary;

/// What the lap panel shows.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelFigures {
    pub lap: LapSummary,
    /// The race-time limit these figures were judged against, s.
    pub time_limit_s: f64,
    pub laps: usize,
    pub stops_per_lap: usize,
    /// Whether the plan meets the rules, and the rules it breaks.
    pub legal: bool,
    pub violations: Vec<String>,
    /// True while the optimum of an edit is on its way: the figures are the last
    /// legal result's, for the scenario before the edit.
    pub stale: bool,
}

impl PanelFigures {
    fn of(r: &super::state::Results, stale: bool) -> Self {
        Self {
            lap: r.lap.clone(),
            time_limit_s: r.scenario.race_time_max_s(),
            laps: r.scenario.race.laps,
            stops_per_lap: r.scenario.race.stops_m.len(),
            legal: r.verdict.is_legal(),
            violations: r.verdict.violations.iter().map(|v| v.to_string()).collect(),
            stale,
        }
    }
}

impl Session {
    /// The figures the lap panel shows now.
    pub fn panel_figures(&self) -> PanelFigures {
        let pending = matches!(self.live_state(), LiveState::Pending);
        match (&self.last_legal, pending) {
            (Some(f), true) => PanelFigures {
                stale: true,
                ..f.clone()
            },
            _ => PanelFigures::of(&self.results, pending),
        }
    }

    /// At the start of an edit (the entry points call it once, before any step
    /// re-runs the lap): keeps what is on screen as the last legal result if it
    /// is one (an interim plan while an optimum is pending is not kept).
    pub(super) fn keep_if_legal(&mut self) {
        let pending = matches!(self.live_state(), LiveState::Pending);
        if !pending && self.results.verdict.is_legal() {
            self.last_legal = Some(PanelFigures::of(&self.results, false));
        }
    }
}
