//! The optimiser jobs the user starts (braking GA, strategy GA or DP, the
//! sensitivity sweep): starting one, taking its messages, applying its outcome
//! (only to the scenario it solved), the GA's gap to the DP, and undoing the last
//! applied result.

use super::Session;
use super::state::Settings;
use super::worker::{Job, JobKind, Message, Outcome};

/// What applying a result replaced, to put it back.
#[derive(Debug, Clone)]
pub struct Undo {
    /// "the strategy" or "the braking torque".
    pub what: &'static str,
    strategy: Vec<crate::model::Action>,
    torque_nm: Vec<f64>,
}

impl Undo {
    fn of(s: &Settings, what: &'static str) -> Self {
        Self {
            what,
            strategy: s.strategy.clone(),
            torque_nm: s.torque_nm.clone(),
        }
    }
}

/// A GA strategy against the DP optimum of the same scenario, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaGap {
    pub ga_j: f64,
    pub dp_j: f64,
}

impl GaGap {
    /// How much more the GA's strategy costs, %.
    pub fn pct(&self) -> f64 {
        100.0 * (self.ga_j - self.dp_j) / self.dp_j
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
            Some(Message::Progress { .. }) | None => false,
        }
    }

    /// Applies an optimiser's result: the torque function, a strategy (if it still
    /// fits the track and race and meets the rules) or the sensitivity cases.
    pub fn apply_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Torque {
                torque_nm,
                recovered_energy_j,
            } => {
                let before = self.settings.clone();
                self.undo = Some(Undo::of(&self.settings, "the braking torque"));
                self.settings.torque_nm = torque_nm;
                self.message = format!(
                    "Applied the optimal braking torque: {recovered_energy_j:.1} J recovered."
                );
                self.settings_edited(&before);
            }
            Outcome::Strategy {
                z,
                energy_j,
                feasible,
            } => {
                self.last_feasible = Some(feasible);
                if feasible && self.job_kind == Some(JobKind::StrategyDp) {
                    self.dp_energy = Some((self.job_rev, energy_j));
                }
                self.ga_gap = match (self.job_kind, self.dp_energy) {
                    (Some(JobKind::StrategyGa), Some((rev, dp_j)))
                        if feasible && rev == self.job_rev =>
                    {
                        Some(GaGap {
                            ga_j: energy_j,
                            dp_j,
                        })
                    }
                    _ => None,
                };
                if z.len() != self.base.segment_count() || self.job_rev != self.live.rev {
                    self.message = "The scenario changed while the optimiser ran: its strategy is for the old one and was not applied.".into();
                } else if feasible {
                    self.undo = Some(Undo::of(&self.settings, "the strategy"));
                    self.settings.strategy = z;
                    let per = if self.base.race.laps > 1 {
                        "for the race"
                    } else {
                        "per lap"
                    };
                    self.message = format!("Applied the optimal strategy: {energy_j:.0} J {per}.");
                    self.resimulate();
                    self.strategy_replaced();
                } else {
                    self.message = "No strategy meets the lap rules with these settings (raise the lap time limit).".into();
                }
            }
            Outcome::Regen(c) => {
                self.message = "Regen on/off compared.".into();
                self.regen = Some((self.job_rev, c));
            }
            Outcome::Sensitivity(cases) => {
                self.message = format!("Sensitivity: {} cases.", cases.len());
                self.sensitivity = cases;
            }
        }
    }

    /// Puts back what the last applied result replaced.
    pub fn undo_last_applied(&mut self) {
        let Some(u) = self.undo.take() else { return };
        let before = self.settings.clone();
        self.settings.strategy = u.strategy;
        self.settings.torque_nm = u.torque_nm;
        self.settings_edited(&before);
        if before.strategy != self.settings.strategy && before.torque_nm == self.settings.torque_nm
        {
            self.strategy_replaced();
        }
        self.message = format!("Undone: {} is back as it was.", u.what);
    }
}
