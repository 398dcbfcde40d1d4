//! The optimiser jobs the user starts (braking GA, strategy GA or DP, the
//! sensitivity sweep): starting one, taking its messages, applying its outcome
//! (only to the scenario it solved), the GA's gap to the DP, and undoing the last
//! applied result.

use super::Session;
use super::worker::{Job, JobKind, Message, Outcome};
use crate::opt::price::Price;
use crate::sim::Action;

/// What applying a result replaced, to put it back: only that, and only while
/// the scenario is the one it was applied to.
#[derive(Debug, Clone)]
pub struct Undo {
    replaced: Replaced,
    /// The scenario revision right after the result was applied.
    rev: u64,
}

#[derive(Debug, Clone)]
enum Replaced {
    Strategy(Vec<crate::model::Action>),
    Torque(Vec<f64>),
}

impl Undo {
    /// "the strategy" or "the braking torque".
    pub fn what(&self) -> &'static str {
        match self.replaced {
            Replaced::Strategy(_) => "the strategy",
            Replaced::Torque(_) => "the braking torque",
        }
    }
}

/// A GA strategy against the DP optimum of the same scenario, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaGap {
    pub ga_j: f64,
    pub dp_j: f64,
    /// The scenario revision both solved.
    rev: u64,
}

impl GaGap {
    /// How much more the GA's strategy costs, % (NaN if the DP's energy is not
    /// positive).
    pub fn pct(&self) -> f64 {
        if self.dp_j > 0.0 {
            100.0 * (self.ga_j - self.dp_j) / self.dp_j
        } else {
            f64::NAN
        }
    }
}

impl Session {
    /// Starts an optimiser job on the scenario on screen (the session's waker is
    /// called whenever a message is waiting).
    pub fn start_job(&mut self, kind: JobKind) {
        if let Some(old) = &self.job {
            old.cancel();
        }
        let job = Job::start(
            kind,
            self.results.scenario.clone(),
            self.settings.brake_mode(),
            crate::opt::defaults::SEED,
            self.wake.clone(),
        );
        match job {
            Ok(job) => {
                self.job = Some(job);
                self.job_kind = Some(kind);
                self.job_rev = self.live.rev;
                self.job_scenario = Some(self.results.scenario.clone());
                self.job_started = std::time::Instant::now();
                self.last_feasible = None;
                self.message.clear();
            }
            Err(e) => self.message = format!("The optimiser could not start: {e}"),
        }
    }

    /// Takes the job's messages; a finished job's outcome is applied. Returns true
    /// when the job ended in this call.
    pub fn poll_job(&mut self) -> bool {
        let Some(job) = self.job.as_mut() else {
            return false;
        };
        match job.poll() {
            Some(Message::Done(outcome)) => {
                self.apply_outcome(outcome);
                true
            }
            Some(Message::Cancelled) => {
                self.message = "Cancelled.".into();
                true
            }
            Some(Message::Failed(e)) => {
                self.message = format!("The optimiser failed: {e}");
                true
            }
            // (An optimiser-tab job's plan is applied with its last word.)
            Some(Message::Progress { .. } | Message::Plan(_)) | None => false,
        }
    }

    /// Applies an optimiser's result: the torque function, a strategy (if it still
    /// fits the track and race and meets the rules) or the sensitivity cases.
    pub fn apply_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Torque {
                torque_nm,
                recovered_energy_j,
            } if self.job_rev != self.live.rev => {
                let _ = (torque_nm, recovered_energy_j);
                self.message =
                    "The scenario changed while the optimiser ran: its torque function is \
                    for the old one and was not applied."
                        .into();
            }
            Outcome::Torque {
                torque_nm,
                recovered_energy_j,
            } => {
                let before = self.settings.clone();
                let old = Replaced::Torque(self.settings.torque_nm.clone());
                self.settings.torque_nm = torque_nm;
                self.message = format!(
                    "Applied the optimal braking torque: {recovered_energy_j:.1} J recovered."
                );
                self.edited_from(&before);
                self.undo = Some(Undo {
                    replaced: old,
                    rev: self.live.rev,
                });
            }
            Outcome::Strategy {
                z,
                energy_j,
                feasible,
                priced,
            } => self.apply_strategy(z, energy_j, feasible, priced),
            // Only the live price job brings these.
            Outcome::Unconstrained(_) => {}
            Outcome::Regen(c) => {
                self.message = "Regen on/off compared.".into();
                self.regen = Some((self.job_rev, c));
            }
            Outcome::TradeOff(t) => {
                self.message = format!(
                    "Trade-off: the optimum at {} values of the {}.",
                    t.points.len(),
                    t.param.axis_label()
                );
                self.trade_off = self.job_scenario.clone().map(|s| (s, t));
            }
            Outcome::Sensitivity(cases) => {
                self.message = format!("Sensitivity: {} cases.", cases.len());
                self.sensitivity = cases;
                self.sensitivity_for = self.job_scenario.clone();
            }
        }
        self.saw();
    }

    /// A strategy job's outcome: its gap to the DP noted, applied when it is legal
    /// and for the scenario on screen (else said why not).
    fn apply_strategy(
        &mut self,
        z: Vec<Action>,
        energy_j: f64,
        feasible: bool,
        priced: Option<Option<(f64, f64)>>,
    ) {
        self.last_feasible = Some(feasible);
        if feasible && self.job_kind == Some(JobKind::StrategyDp) {
            self.dp_energy = Some((self.job_rev, energy_j));
        }
        self.ga_gap = match (self.job_kind, self.dp_energy) {
            (Some(JobKind::StrategyGa), Some((rev, dp_j))) if feasible && rev == self.job_rev => {
                Some(GaGap {
                    ga_j: energy_j,
                    dp_j,
                    rev,
                })
            }
            _ => None,
        };
        if z.len() != self.base.segment_count() || self.job_rev != self.live.rev {
            self.message = "The scenario changed while the optimiser ran: its strategy is for the \
                old one and was not applied."
                .into();
        } else if feasible {
            let old = Replaced::Strategy(self.settings.strategy.clone());
            self.settings.strategy = z;
            let per = if self.base.race.laps > 1 {
                "for the race"
            } else {
                "per lap"
            };
            self.message = format!("Applied the optimal strategy: {energy_j:.0} J {per}.");
            self.resimulate();
            self.price_plan(priced);
            if self.job_kind == Some(JobKind::StrategyDp) {
                // The same DP as the live one: the optimum of this scenario.
                self.strategy_is_optimal(self.job_started.elapsed().as_secs_f64());
            } else {
                self.strategy_replaced();
            }
            self.undo = Some(Undo {
                replaced: old,
                rev: self.live.rev,
            });
        } else {
            self.message =
                "No strategy meets the lap rules with these settings (raise the lap time limit)."
                    .into();
        }
    }

    /// The last applied result that can be undone (the scenario is still the one
    /// it was applied to).
    pub fn undo(&self) -> Option<&Undo> {
        self.undo.as_ref().filter(|u| u.rev == self.live.rev)
    }

    /// The price of drivability of the strategy on screen, when an optimiser made
    /// it for the scenario on screen and the scenario asks for drivability.
    pub fn price(&self) -> Option<Price> {
        self.price
            .as_ref()
            .filter(|(rev, z, _)| *rev == self.live.rev && *z == self.settings.strategy)
            .map(|(_, _, p)| *p)
    }

    /// The GA's gap to the DP, if both solved the scenario on screen.
    pub fn ga_gap(&self) -> Option<GaGap> {
        self.ga_gap.filter(|g| g.rev == self.live.rev)
    }

    /// The Trade-off tab was shown: its sweep of `param` runs when there is none
    /// for the scenario on screen (after the live optimum has landed, and when no
    /// other job runs), so it follows every edit.
    pub fn trade_off_shown(&mut self, param: crate::opt::whatif::Param) {
        let idle = self.job.as_ref().is_none_or(|j| j.finished);
        let fresh = self
            .trade_off
            .as_ref()
            .is_some_and(|(s, t)| *s == self.results.scenario && t.param == param);
        if idle && !fresh && !self.optimum_pending() {
            self.start_job(JobKind::TradeOff(param));
        }
    }

    /// The last trade-off curve, and whether the scenario changed after it.
    pub fn trade_off(&self) -> Option<(&super::worker::TradeOff, bool)> {
        self.trade_off
            .as_ref()
            .map(|(s, t)| (t, *s != self.results.scenario))
    }

    /// Whether the sensitivity cases are for an earlier scenario.
    pub fn sensitivity_stale(&self) -> bool {
        // Stale only when the scenario changed after the sweep (not on a new
        // revision that changed nothing the sweep depends on).
        !self.sensitivity.is_empty()
            && self.sensitivity_for.as_ref() != Some(&self.results.scenario)
    }

    /// Puts back what the last applied result replaced.
    pub fn undo_last_applied(&mut self) {
        let Some(u) = self.undo().cloned() else {
            return;
        };
        self.undo = None;
        let before = self.settings.clone();
        let what = u.what();
        match u.replaced {
            Replaced::Strategy(z) => {
                self.settings.strategy = z;
                self.edited_from(&before);
                self.strategy_replaced();
            }
            Replaced::Torque(t) => {
                self.settings.torque_nm = t;
                self.edited_from(&before);
            }
        }
        self.message = format!("Undone: {what} is back as it was.");
    }
}
