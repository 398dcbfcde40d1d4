//! The app's robustness section: the plan on screen driven a few thousand times
//! as a driver drives it ([`crate::sim::robustness`]), on a thread of its own
//! once the edits pause, so the figures follow the plan and the spreads live
//! without holding up a frame. Figures for another plan or other spreads are
//! never shown as this one's: the view says they are being worked out.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

use crate::model::Scenario;
use crate::sim::robustness::{Robustness, Spreads, drive_plan};
use crate::sim::{Action, BrakeMode};

/// How long the plan and spreads must rest before they are driven.
pub const DEBOUNCE: Duration = Duration::from_millis(250);
/// Runs per evaluation in the app.
pub const APP_RUNS: usize = 2000;
/// The app's seed (the figures are reproducible: `ecolap robustness --runs 2000`).
pub const APP_SEED: u64 = 1;

/// What a result is for.
#[derive(Debug, Clone, PartialEq)]
struct Key {
    scenario: Scenario,
    z: Vec<Action>,
    spreads: Spreads,
    regen: bool,
}

/// The section's state.
pub struct RobustnessView {
    pub spreads: Spreads,
    /// Whether the section is open (nothing is driven while it is closed).
    pub open: bool,
    result: Option<(Key, Robustness)>,
    /// A computation in flight.
    pending: Option<(Key, Receiver<Option<Robustness>>)>,
    /// The key seen last and since when, for the debounce.
    seen: Option<(Key, Instant)>,
}

impl Default for RobustnessView {
    fn default() -> Self {
        Self {
            spreads: Spreads::DEFAULT,
            open: false,
            result: None,
            pending: None,
            seen: None,
        }
    }
}

/// What the section shows.
pub enum Shown<'a> {
    /// The figures of the plan and spreads on screen.
    Current(&'a Robustness),
    /// Being worked out (the last figures, for another plan, are not shown).
    Working,
    /// The spreads are refused (the message says why).
    Refused(String),
}

impl RobustnessView {
    /// Follows the plan on screen: collects a finished computation and starts
    /// one for the plan and spreads shown once they have rested [`DEBOUNCE`].
    /// Returns how soon to look again, if something is on its way.
    pub fn tick(
        &mut self,
        scenario: &Scenario,
        z: &[Action],
        regen: bool,
        now: Instant,
        wake: &Arc<dyn Fn() + Send + Sync>,
    ) -> Option<Duration> {
        if let Some((key, rx)) = &self.pending {
            match rx.try_recv() {
                Ok(r) => {
                    let key = key.clone();
                    self.pending = None;
                    if let Some(r) = r {
                        self.result = Some((key, r));
                    }
                }
                Err(TryRecvError::Empty) => return Some(Duration::from_millis(50)),
                Err(TryRecvError::Disconnected) => self.pending = None,
            }
        }
        if !self.open || self.spreads.validate().is_err() {
            return None;
        }
        let key = Key {
            scenario: scenario.clone(),
            z: z.to_vec(),
            spreads: self.spreads,
            regen,
        };
        if self.result.as_ref().is_some_and(|(k, _)| *k == key) {
            return None;
        }
        let since = match &self.seen {
            Some((k, t)) if *k == key => *t,
            _ => {
                self.seen = Some((key.clone(), now));
                now
            }
        };
        let due = since + DEBOUNCE;
        if now < due {
            return Some(due - now);
        }
        let (tx, rx) = channel();
        let job = key.clone();
        let wake = wake.clone();
        std::thread::spawn(move || {
            // One thread of its own: the optimiser pool keeps its cores, and the
            // result is the same as on any other thread count.
            let r = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .ok()
                .and_then(|pool| {
                    pool.install(|| {
                        drive_plan(
                            &job.scenario,
                            BrakeMode::with_regen(job.regen),
                            &job.z,
                            &job.spreads,
                            APP_RUNS,
                            APP_SEED,
                        )
                        .ok()
                    })
                });
            let _ = tx.send(r);
            wake();
        });
        self.pending = Some((key, rx));
        Some(Duration::from_millis(50))
    }

    /// What to show for the plan and spreads on screen.
    pub fn shown(&self, scenario: &Scenario, z: &[Action], regen: bool) -> Shown<'_> {
        if let Err(e) = self.spreads.validate() {
            return Shown::Refused(e.to_string());
        }
        match &self.result {
            Some((k, r))
                if k.scenario == *scenario
                    && k.z == z
                    && k.spreads == self.spreads
                    && k.regen == regen =>
            {
                Shown::Current(r)
            }
            _ => Shown::Working,
        }
    }
}
