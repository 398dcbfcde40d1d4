//! The optimum that follows the scenario on screen: every edit of the scenario
//! (mass, resistance, torque function, lap-time limit, regen, track, race) starts
//! the DP on the worker (at once after a pause, after a short debounce while edits
//! follow each other), cancelling the run it makes stale;
//! an edit of the vehicle also re-runs the braking optimum. Each run carries the
//! revision of the scenario it solved, and only the newest revision's result lands.

use std::time::{Duration, Instant};

use super::Session;
use super::worker::{Job, JobKind, Message, Outcome};
use crate::opt::price::Price;

/// How long an edit that follows another within this time waits for the next
/// one before the DP starts (a slider drag sends an edit every frame); an edit
/// after a pause at least this long starts it at once (a click, a typed value,
/// the first step of a drag, which the next step cancels).
pub const DEBOUNCE: Duration = Duration::from_millis(120);

/// What the lap result on screen is.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveState {
    /// "Follow the optimum" is off: the user's strategy, re-simulated on each edit.
    Off,
    /// The scenario changed and its optimum is being computed; the result shown is
    /// the previous strategy re-simulated on the new scenario (out of date).
    Pending,
    /// The strategy shown is the DP optimum of the scenario on screen.
    Optimal {
        /// Wall time from the DP's start to its result, s.
        solve_s: f64,
    },
    /// No strategy meets the rules in this scenario (e.g. the lap-time limit is too
    /// short); the previous strategy is shown re-simulated.
    Infeasible,
    /// The DP stopped with an error (shown).
    Failed(String),
    /// Another result was applied on purpose (a GA run, a scenario file's strategy).
    Replaced,
}

/// The braking optimum of the vehicle on screen, drawn as a ghost in the editor.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakingOptimum {
    pub torque_nm: Vec<f64>,
    pub recovered_energy_j: f64,
}

/// The live runs and their bookkeeping.
pub(super) struct Live {
    /// Revision of the scenario on screen: bumped by every edit of it.
    pub rev: u64,
    /// When the DP for the current revision is due to start.
    pub due: Option<Instant>,
    /// When the scenario was last edited (for the debounce).
    pub last_edit: Option<Instant>,
    /// Whether the braking optimum must be re-run too (the vehicle changed).
    pub braking_due: bool,
    /// The running DP: the revision it solves, the job, its start.
    pub dp: Option<(u64, Job, Instant)>,
    /// The running braking GA and the revision it solves.
    pub braking: Option<(u64, Job)>,
    /// The running price of a plan: the revision, the job (the unconstrained
    /// optimum), the plan and its energy, J.
    pub price: Option<(u64, Job, Vec<crate::model::Action>, f64)>,
    pub state: LiveState,
}

impl Live {
    pub fn new(follow: bool) -> Self {
        Self {
            rev: 0,
            due: follow.then(Instant::now),
            last_edit: None,
            braking_due: true,
            dp: None,
            braking: None,
            price: None,
            state: if follow {
                LiveState::Pending
            } else {
                LiveState::Off
            },
        }
    }

    fn cancel_dp(&mut self) {
        if let Some((_, job, _)) = self.dp.take() {
            job.cancel();
        }
    }
}

impl Session {
    /// What the lap result on screen is (optimum, out of date, the user's own …).
    pub fn live_state(&self) -> &LiveState {
        &self.live.state
    }

    /// Whether an optimum for the scenario on screen is still to come.
    pub fn optimum_pending(&self) -> bool {
        self.live.due.is_some()
            || self.live.dp.is_some()
            || self.live.braking.is_some()
            || self.live.braking_due
            || self.live.price.is_some()
    }

    /// Turns "follow the optimum" on (the DP runs for the scenario on screen) or
    /// off (the strategy on screen stays and is re-simulated on each edit).
    pub fn set_follow(&mut self, on: bool) {
        self.settings.follow_optimum = on;
        if on {
            self.live.due = Some(Instant::now());
            self.live.state = LiveState::Pending;
        } else {
            self.live.due = None;
            self.live.cancel_dp();
            self.live.state = LiveState::Off;
        }
    }

    /// The scenario on screen changed (its results are already re-simulated): a
    /// new revision, and with "follow" on, its DP (and, if the vehicle changed, its
    /// braking optimum): at the next tick after a pause, else after the debounce.
    pub(super) fn scenario_changed(&mut self, vehicle: bool) {
        self.live.rev += 1;
        let now = Instant::now();
        let after_pause = self
            .live
            .last_edit
            .is_none_or(|t| now.duration_since(t) >= DEBOUNCE);
        self.live.last_edit = Some(now);
        // A price for the old scenario is of no use any more.
        if let Some((_, job, _, _)) = self.live.price.take() {
            job.cancel();
        }
        self.live.braking_due |= vehicle;
        if vehicle {
            self.braking_optimum = None;
        }
        if self.settings.follow_optimum {
            self.live.cancel_dp();
            self.live.due = Some(if after_pause { now } else { now + DEBOUNCE });
            self.live.state = LiveState::Pending;
        }
    }

    /// A DP result of the scenario on screen was applied: it is the optimum.
    pub(super) fn strategy_is_optimal(&mut self, solve_s: f64) {
        self.live.due = None;
        self.live.cancel_dp();
        self.live.state = if self.settings.follow_optimum {
            LiveState::Optimal { solve_s }
        } else {
            LiveState::Off
        };
    }

    /// A result was applied on purpose: it replaces the optimum on screen.
    pub(super) fn strategy_replaced(&mut self) {
        self.live.due = None;
        self.live.cancel_dp();
        self.live.state = if self.settings.follow_optimum {
            LiveState::Replaced
        } else {
            LiveState::Off
        };
    }

    /// Starts what is due and takes what has finished; call it every frame.
    /// Returns how long until something is due (to schedule the next call), if any.
    pub fn tick(&mut self, now: Instant) -> Option<Duration> {
        self.poll_live();
        // The braking optimum follows the vehicle whether or not the strategy does.
        if self.live.braking_due && self.live.braking.is_none() {
            self.live.braking_due = false;
            self.start_live(JobKind::BrakingGa);
        }
        if !self.settings.follow_optimum {
            return None;
        }
        match self.live.due {
            Some(due) if due <= now => {
                self.live.due = None;
                self.start_live(JobKind::StrategyDp);
                None
            }
            Some(due) => Some(due - now),
            None => None,
        }
    }

    fn start_live(&mut self, kind: JobKind) {
        let scenario = self.settings.scenario(&self.base);
        let job = Job::start(
            kind,
            scenario,
            self.settings.brake_mode(),
            crate::opt::defaults::SEED,
            self.wake.clone(),
        );
        let rev = self.live.rev;
        match (job, kind) {
            (Ok(job), JobKind::BrakingGa) => self.live.braking = Some((rev, job)),
            (Ok(job), _) => self.live.dp = Some((rev, job, Instant::now())),
            (Err(e), JobKind::BrakingGa) => {
                self.message = format!("The braking optimum could not start: {e}");
            }
            (Err(e), _) => self.live.state = LiveState::Failed(e.to_string()),
        }
    }

    /// Prices the strategy on screen (an optimiser's plan for the scenario on
    /// screen) against the unconstrained optimum of the same scenario: the one
    /// its solve found (`priced`: the DP's, from its own transitions), or else
    /// one solved on the worker after the plan itself is on screen. Nothing to
    /// price when the scenario asks for no drivability.
    pub(super) fn price_plan(&mut self, priced: Option<Option<(f64, f64)>>) {
        if let Some((_, job, _, _)) = self.live.price.take() {
            job.cancel();
        }
        let scenario = self.settings.scenario(&self.base);
        if !scenario.drivability.constrains(scenario.limits.segment_m) {
            return;
        }
        if let Some(found) = priced {
            let (rev, plan, energy_j) = (
                self.live.rev,
                self.settings.strategy.clone(),
                self.results.lap.energy_j,
            );
            self.price = found.map(|(e, t)| (rev, plan, Price::of(energy_j, e, t)));
            return;
        }
        match Job::start(
            JobKind::Unconstrained,
            scenario,
            self.settings.brake_mode(),
            crate::opt::defaults::SEED,
            self.wake.clone(),
        ) {
            Ok(job) => {
                let plan = self.settings.strategy.clone();
                self.live.price = Some((self.live.rev, job, plan, self.results.lap.energy_j));
            }
            Err(e) => self.message = format!("The price of drivability could not start: {e}"),
        }
    }

    fn poll_live(&mut self) {
        if let Some((rev, job, plan, energy_j)) = self.live.price.as_mut()
            && let Some(msg) = job.poll()
        {
            let (rev, plan, energy_j) = (*rev, std::mem::take(plan), *energy_j);
            self.live.price = None;
            if let Message::Done(Outcome::Unconstrained(Some((e, t)))) = msg {
                self.price = Some((rev, plan, Price::of(energy_j, e, t)));
            }
        }
        if let Some((rev, job, started)) = self.live.dp.as_mut() {
            let (rev, solve_s) = (*rev, started.elapsed().as_secs_f64());
            if let Some(msg) = job.poll() {
                // A plan ahead of its price: the job goes on.
                if !matches!(msg, Message::Plan(_)) {
                    self.live.dp = None;
                }
                if rev == self.live.rev {
                    self.land_optimum(msg, solve_s);
                }
            }
        }
        if let Some((rev, job)) = self.live.braking.as_mut() {
            let rev = *rev;
            if let Some(msg) = job.poll() {
                self.live.braking = None;
                if let (
                    true,
                    Message::Done(Outcome::Torque {
                        torque_nm,
                        recovered_energy_j,
                    }),
                ) = (rev == self.live.rev || !self.live.braking_due, msg)
                {
                    self.braking_optimum = Some(BrakingOptimum {
                        torque_nm,
                        recovered_energy_j,
                    });
                }
            }
        }
    }

    /// Lands the live DP's word: its plan (ahead of its price, or with it),
    /// or why there is none.
    fn land_optimum(&mut self, msg: Message, solve_s: f64) {
        let (outcome, last) = match msg {
            Message::Plan(o) => (o, false),
            Message::Done(o) => (o, true),
            Message::Failed(e) => {
                self.live.state = LiveState::Failed(e);
                return;
            }
            // Cancelled runs are stale; a newer one is due or running.
            Message::Cancelled | Message::Progress { .. } => return,
        };
        match outcome {
            Outcome::Strategy {
                z,
                feasible,
                priced,
                ..
            } if feasible && z.len() == self.base.segment_count() => {
                // The last word after the plan brings only its price.
                let landed = matches!(self.live.state, LiveState::Optimal { .. })
                    && self.settings.strategy == z;
                if !landed {
                    self.settings.strategy = z;
                    self.resimulate();
                    self.dp_energy = Some((self.live.rev, self.results.lap.energy_j));
                    self.saw();
                    self.live.state = LiveState::Optimal { solve_s };
                }
                if last {
                    self.price_plan(priced);
                }
            }
            _ if !last => {}
            _ => self.live.state = LiveState::Infeasible,
        }
    }

    /// Takes the braking optimum as the torque function.
    pub fn use_braking_optimum(&mut self) {
        if let Some(b) = self.braking_optimum.clone() {
            let before = self.settings.clone();
            self.settings.torque_nm = b.torque_nm;
            self.message = format!(
                "Applied the optimal braking torque: {:.1} J recovered.",
                b.recovered_energy_j
            );
            self.edited_from(&before);
            // The optimum is still the optimum of this vehicle.
            self.braking_optimum = Some(BrakingOptimum {
                torque_nm: self.settings.torque_nm.clone(),
                recovered_energy_j: b.recovered_energy_j,
            });
        }
    }

    /// Runs [`Session::tick`] until no optimum is pending (or `timeout` passes);
    /// for headless screenshots and tests. Returns whether it settled.
    pub fn wait_for_optimum(&mut self, timeout: Duration) -> bool {
        let t0 = Instant::now();
        loop {
            self.tick(Instant::now());
            if !self.optimum_pending() {
                return true;
            }
            if t0.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}
