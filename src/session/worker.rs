//! Optimisations on a background thread: owned progress messages over a bounded
//! channel, a waker to repaint the UI, a cancellation flag. The UI never waits on
//! the worker; a failure (even a panic) arrives as a message.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};

use crate::model::{ModelError, Scenario};
use crate::opt::braking::optimize_braking;
use crate::opt::defaults;
use crate::opt::dp::{DpOutcome, DpSettings, optimize_strategy_dp_staged};
use crate::opt::ga::{GaSettings, Progress};
use crate::opt::price::unconstrained_optimum;
use crate::opt::regen::{RegenComparison, regen_comparison};
use crate::opt::sensitivity::{Case, cases, race_energies, sensitivity};
use crate::opt::solver::{Control, GaSolver, StrategySolver};
use crate::opt::strategy::GaGenome;
use crate::sim::{BrakeMode, BrakingSetup};

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    BrakingGa,
    StrategyGa,
    StrategyDp,
    Sensitivity,
    RegenComparison,
    /// The unconstrained DP optimum, to price a drivable plan.
    Unconstrained,
    /// The DP optimum across a sweep of one setting (the trade-off curve).
    TradeOff(crate::opt::whatif::Param),
}

impl JobKind {
    pub fn label(self) -> &'static str {
        match self {
            JobKind::BrakingGa => "Braking GA",
            JobKind::StrategyGa => "Strategy GA",
            JobKind::StrategyDp => "Strategy DP",
            JobKind::Sensitivity => "Sensitivity",
            JobKind::RegenComparison => "Regen on/off",
            JobKind::Unconstrained => "Unconstrained DP",
            JobKind::TradeOff(_) => "Trade-off",
        }
    }
}

/// A finished job's result.
#[derive(Debug, Clone)]
pub enum Outcome {
    Torque {
        torque_nm: Vec<f64>,
        recovered_energy_j: f64,
    },
    Strategy {
        z: Vec<crate::model::Action>,
        energy_j: f64,
        feasible: bool,
        /// Whether the solve priced its plan itself, and what against: the DP
        /// searches the unconstrained optimum (energy J, time s; `None` when the
        /// scenario asks for no drivability or that optimum misses the time) on
        /// its own transitions. `None` for the GA, whose plan a job prices.
        priced: Option<Option<(f64, f64)>>,
    },
    /// The unconstrained optimum (energy J, time s), if feasible.
    Unconstrained(Option<(f64, f64)>),
    Sensitivity(Vec<Case>),
    Regen(RegenComparison),
    TradeOff(TradeOff),
}

/// The DP optimum at each value of a swept setting.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeOff {
    pub param: crate::opt::whatif::Param,
    /// The setting's value on screen when the sweep ran.
    pub current: f64,
    /// (value, race energy J, race time s, legal) at each point, in value order.
    pub points: Vec<TradePoint>,
}

/// One point of a trade-off curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradePoint {
    pub value: f64,
    pub energy_j: f64,
    pub time_s: f64,
    pub feasible: bool,
}

/// The values a trade-off sweeps around `current`: nine, ±15 % for the lap-time
/// limit and the resistance ratio, ±25 % for the mass.
pub fn trade_off_values(param: crate::opt::whatif::Param, current: f64) -> Vec<f64> {
    use crate::opt::whatif::Param;
    let (span, decimals) = match param {
        Param::LapTimeS => (0.15, 0),
        Param::MassKg => (0.25, 1),
        _ => (0.15, 2),
    };
    let k = 10f64.powi(decimals);
    let mut v: Vec<f64> = (0..9)
        .map(|i| (current * (1.0 - span + 2.0 * span * i as f64 / 8.0) * k).round() / k)
        .collect();
    v.dedup();
    v
}

/// Messages from the worker (owned snapshots).
#[derive(Debug, Clone)]
pub enum Message {
    Progress {
        generation: usize,
        best: f64,
        evaluations: usize,
        /// The DP's multiplier of the time limit at this roll-out, J/s.
        lambda_j_per_s: Option<f64>,
    },
    /// The plan of a job that goes on (the DP's, while it prices it): an
    /// [`Outcome::Strategy`], not yet priced. The job's last word follows.
    Plan(Outcome),
    Done(Outcome),
    Cancelled,
    Failed(String),
}

/// A running job.
pub struct Job {
    pub kind: JobKind,
    pub rx: Receiver<Message>,
    pub cancel: Arc<AtomicBool>,
    /// (generation, best cost) so far, for the convergence plot.
    pub history: Vec<(usize, f64)>,
    /// The DP's search: (roll-out, multiplier J/s, the roll-out's energy J).
    pub multipliers: Vec<(usize, f64, f64)>,
    pub evaluations: usize,
    pub finished: bool,
}

/// The least time between two repaints asked for by progress messages: each
/// repaint costs the UI a whole frame (a tenth of a second with software
/// rendering), which the optimiser would otherwise pay for in every generation.
pub const PROGRESS_REPAINT: std::time::Duration = std::time::Duration::from_millis(100);

thread_local! {
    /// When this job thread last woke the UI for progress.
    static LAST_PROGRESS_WAKE: std::cell::Cell<Option<std::time::Instant>> =
        const { std::cell::Cell::new(None) };
}

fn send(tx: &SyncSender<Message>, msg: Message, wake: &(dyn Fn() + Send + Sync)) {
    // Progress may be dropped when the UI lags behind (the channel is bounded),
    // and wakes the UI at most every PROGRESS_REPAINT; the final message is
    // always delivered and wakes it at once.
    match msg {
        Message::Progress { .. } => {
            if let Err(TrySendError::Disconnected(_)) = tx.try_send(msg) {
                return;
            }
            let now = std::time::Instant::now();
            let due = LAST_PROGRESS_WAKE
                .with(|t| t.get().is_none_or(|last| now - last >= PROGRESS_REPAINT));
            if !due {
                return;
            }
            LAST_PROGRESS_WAKE.with(|t| t.set(Some(now)));
        }
        _ => {
            let _ = tx.send(msg);
        }
    }
    wake();
}

/// The optimisers' threads: one per core, each below the UI's scheduling
/// priority ([`OPTIMISER_NICE_STEP`]), so that a frame drawn while a job runs
/// gets the cores first. Every job runs inside it; results do not depend on the
/// thread count. (A core left to the UI bought no frame time once the
/// optimisers ran below its priority, `ui/frame_while_optimising` 32.7 against
/// 33.1 ms on 2 cores, and cost the live optimum a third: 158 against 110 ms.)
pub fn optimiser_pool() -> &'static rayon::ThreadPool {
    static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        rayon::ThreadPoolBuilder::new()
            .num_threads(optimiser_threads(cores))
            .thread_name(|i| format!("ecolap optimiser {i}"))
            .start_handler(|_| yield_to_the_ui())
            .build()
            .unwrap_or_else(|_| {
                // No thread for a pool: run on the caller's (the job's own thread).
                rayon::ThreadPoolBuilder::new()
                    .use_current_thread()
                    .num_threads(1)
                    .build()
                    .expect("a pool on the current thread needs no new thread")
            })
    })
}

/// How much nicer the optimiser threads are than the thread that made them
/// (Linux): below the UI thread and the software rasteriser, so that a frame
/// drawn while a job runs gets the cores first; a job loses only the time the
/// frames take.
pub const OPTIMISER_NICE_STEP: i32 = 10;

/// The nice value a thread at `nice` gives its optimiser threads (at most 19,
/// the least priority there is).
pub fn optimiser_nice(nice: i32) -> i32 {
    (nice + OPTIMISER_NICE_STEP).min(19)
}

/// Lowers the calling thread's scheduling priority by [`OPTIMISER_NICE_STEP`]
/// (Linux only; elsewhere, and where the system refuses, it stays as it is:
/// the frames are then only slower while a job runs).
fn yield_to_the_ui() {
    #[cfg(target_os = "linux")]
    // SAFETY: on Linux, get/setpriority(PRIO_PROCESS, 0, …) read and set the
    // nice value of the calling thread alone; they take no pointers.
    unsafe {
        let nice = libc::getpriority(libc::PRIO_PROCESS, 0);
        libc::setpriority(libc::PRIO_PROCESS, 0, optimiser_nice(nice));
    }
}

/// How many optimiser threads `cores` cores get: one each, at least 1.
pub fn optimiser_threads(cores: usize) -> usize {
    cores.max(1)
}

impl Job {
    /// Starts a job on its own thread (an error only if the system refuses a thread).
    /// (See [`guarded`] for how a job's end becomes a message.)
    pub fn start(
        kind: JobKind,
        scenario: Scenario,
        brake: BrakeMode,
        seed: u64,
        wake: Arc<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let (tx, rx) = sync_channel(256);
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        std::thread::Builder::new()
            .name(format!("ecolap {}", kind.label()))
            .spawn(move || {
                let tx2 = tx.clone();
                let wake2 = wake.clone();
                let msg = optimiser_pool().install(|| {
                    guarded(|| run(kind, &scenario, brake, seed, &flag, &tx2, &*wake2))
                });
                send(&tx, msg, &*wake);
            })?;
        Ok(Self {
            kind,
            rx,
            cancel,
            history: Vec::new(),
            multipliers: Vec::new(),
            evaluations: 0,
            finished: false,
        })
    }

    /// Asks the job to stop (within one generation).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Takes the messages that arrived; returns the final one if the job ended.
    pub fn poll(&mut self) -> Option<Message> {
        let mut last = None;
        while let Ok(m) = self.rx.try_recv() {
            match m {
                Message::Progress {
                    generation,
                    best,
                    evaluations,
                    lambda_j_per_s,
                } => {
                    self.history.push((generation, best));
                    if let Some(l) = lambda_j_per_s {
                        self.multipliers.push((generation, l, best));
                    }
                    self.evaluations = evaluations;
                }
                // The plan ahead of the job's end: the latest word so far.
                plan @ Message::Plan(_) => {
                    if last.is_none() {
                        last = Some(plan);
                    }
                }
                other => {
                    self.finished = true;
                    last = Some(other);
                }
            }
        }
        last
    }
}

fn run(
    kind: JobKind,
    s: &Scenario,
    brake: BrakeMode,
    seed: u64,
    cancel: &AtomicBool,
    tx: &SyncSender<Message>,
    wake: &(dyn Fn() + Send + Sync),
) -> Result<Option<Outcome>, ModelError> {
    let progress = |generation: usize, best: f64, evaluations: usize| {
        send(
            tx,
            Message::Progress {
                generation,
                best,
                evaluations,
                lambda_j_per_s: None,
            },
            wake,
        )
    };
    match kind {
        JobKind::BrakingGa => Ok(braking_job(s, seed, cancel, &progress)),
        JobKind::StrategyGa | JobKind::StrategyDp => {
            Ok(strategy_job(kind, s, brake, seed, cancel, tx, wake))
        }
        JobKind::Unconstrained => {
            let found = unconstrained_optimum(s, brake, cancel);
            Ok((!cancel.load(Ordering::Relaxed)).then_some(Outcome::Unconstrained(found)))
        }
        JobKind::RegenComparison => {
            progress(0, f64::NAN, 0);
            Ok(Some(Outcome::Regen(regen_comparison(
                s,
                &DpSettings::default(),
            ))))
        }
        JobKind::TradeOff(param) => trade_off(s, brake, param, cancel, &progress),
        JobKind::Sensitivity => sensitivity_job(s, brake, seed, cancel, &progress),
    }
}

/// The braking GA's attempts, their generations counted across the attempts
/// for one convergence plot.
fn braking_job(
    s: &Scenario,
    seed: u64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64, usize) + Sync),
) -> Option<Outcome> {
    let settings = GaSettings::new(defaults::BRAKING_POPULATION, seed);
    // Generations counted across the attempts, for one convergence plot.
    let (mut step, mut done_evals, mut last) = (0usize, 0usize, (0usize, 0usize));
    let best = optimize_braking(
        &s.vehicle,
        &s.powertrain,
        BrakingSetup::paper(s),
        &settings,
        defaults::BRAKING_ATTEMPTS,
        Some(cancel),
        |k, p| {
            if k != last.0 {
                done_evals += last.1;
            }
            last = (k, p.evaluations);
            step += 1;
            progress(step, -p.best_cost, done_evals + p.evaluations);
        },
    );
    (!best.cancelled).then(|| Outcome::Torque {
        torque_nm: best.torque_nm.clone(),
        recovered_energy_j: best.summary.recovered_energy_j,
    })
}

/// The strategy GA or the DP (which tells its multiplier λ in `mean_cost`).
fn strategy_job(
    kind: JobKind,
    s: &Scenario,
    brake: BrakeMode,
    seed: u64,
    cancel: &AtomicBool,
    tx: &SyncSender<Message>,
    wake: &(dyn Fn() + Send + Sync),
) -> Option<Outcome> {
    // The DP tells its multiplier (λ) in `mean_cost`.
    let dp = kind == JobKind::StrategyDp;
    let observe = |p: &Progress| {
        let msg = Message::Progress {
            generation: p.generation,
            best: p.best_cost,
            evaluations: p.evaluations,
            lambda_j_per_s: dp.then_some(p.mean_cost),
        };
        send(tx, msg, wake)
    };
    if dp {
        // The plan goes on screen at once; its price of drivability follows,
        // from the same transitions.
        let settings = DpSettings {
            price_of_drivability: true,
            ..DpSettings::default()
        };
        let plan = |o: &DpOutcome, priced| Outcome::Strategy {
            energy_j: o.summary.energy_j,
            feasible: o.feasible,
            z: o.z.clone(),
            priced,
        };
        let planned = |o: &DpOutcome| send(tx, Message::Plan(plan(o, None)), wake);
        let o = optimize_strategy_dp_staged(s, brake, &settings, cancel, observe, planned)?;
        return Some(plan(&o, Some(o.unconstrained)));
    }
    let solver = GaSolver::new(
        GaGenome::default(),
        s,
        defaults::STRATEGY_POPULATION,
        defaults::STRATEGY_GENERATIONS,
        seed,
    );
    let mut observe = observe;
    let mut control = Control::new(Some(cancel), &mut observe);
    solver
        .solve(s, brake, &mut control)
        .map(|o| Outcome::Strategy {
            energy_j: o.summary.energy_j,
            feasible: o.feasible,
            z: o.z,
            priced: None,
        })
}

/// The mass and resistance sweeps, each case's race energy at its optimum.
fn sensitivity_job(
    s: &Scenario,
    brake: BrakeMode,
    seed: u64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64, usize) + Sync),
) -> Result<Option<Outcome>, ModelError> {
    let pairs = cases(
        &defaults::SWEEP_MASS_RATIOS,
        &defaults::SWEEP_RESISTANCE_RATIOS,
    );
    let mut observe = |p: &Progress| progress(p.generation, f64::NAN, p.evaluations);
    let mut control = Control::new(Some(cancel), &mut observe);
    let out = sensitivity(
        &s.vehicle,
        &s.powertrain,
        BrakingSetup::paper(s),
        &GaSettings::new(defaults::BRAKING_POPULATION, seed),
        defaults::SWEEP_ATTEMPTS,
        &pairs,
        &mut control,
    )?;
    let Some(mut cases) = out else {
        return Ok(None);
    };
    // What each case costs per race, at its optimum.
    if !race_energies(s, brake, &mut cases, Some(cancel))? {
        return Ok(None);
    }
    Ok(Some(Outcome::Sensitivity(cases)))
}

/// The DP optimum at each of [`trade_off_values`] of `param` around the
/// scenario's own value.
fn trade_off(
    s: &Scenario,
    brake: BrakeMode,
    param: crate::opt::whatif::Param,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64, usize) + Sync),
) -> Result<Option<Outcome>, ModelError> {
    use crate::opt::whatif::{Change, Param};
    let current = match param {
        Param::LapTimeS => s.limits.lap_time_max_s,
        Param::MassKg => s.vehicle.mass_kg,
        _ => s.vehicle.resistance.ratio,
    };
    let values = trade_off_values(param, current);
    let cases: Vec<Vec<Change>> = values
        .iter()
        .map(|&v| {
            vec![Change {
                param,
                values: vec![v],
            }]
        })
        .collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let solved = || {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress(n, f64::NAN, n);
    };
    let report = crate::opt::whatif::run(s, brake, &cases, &DpSettings::default(), &solved)
        .map_err(|e| ModelError::parameter("trade-off", e.to_string()))?;
    if cancel.load(Ordering::Relaxed) {
        return Ok(None);
    }
    let points = values
        .iter()
        .zip(&report.cases)
        .map(|(&value, c)| TradePoint {
            value,
            energy_j: c.race_energy_j,
            time_s: c.lap_time_s,
            feasible: c.feasible,
        })
        .collect();
    Ok(Some(Outcome::TradeOff(TradeOff {
        param,
        current,
        points,
    })))
}

/// A job's end as the message the session shows: its outcome, a cancellation, its
/// error, or, should it panic (a defect, not an error channel), the panic's text
/// as a failure: the app goes on.
pub fn guarded<E: std::fmt::Display>(job: impl FnOnce() -> Result<Option<Outcome>, E>) -> Message {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(job)) {
        Ok(Ok(Some(outcome))) => Message::Done(outcome),
        Ok(Ok(None)) => Message::Cancelled,
        Ok(Err(e)) => Message::Failed(e.to_string()),
        Err(panic) => Message::Failed(format!(
            "the optimiser stopped on a defect: {}",
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "no message".into())
        )),
    }
}

#[cfg(test)]
mod guard_tests {
    use super::*;

    /// A job that panics ends as a failure with the panic's text, not a crash;
    /// errors and cancellations keep their messages.
    #[test]
    fn a_panicking_job_ends_as_a_shown_failure() {
        type R = Result<Option<Outcome>, crate::model::ModelError>;
        let m = guarded(|| -> R { panic!("index 7 out of range") });
        assert!(
            matches!(&m, Message::Failed(t) if t.contains("index 7 out of range")),
            "{m:?}"
        );
        let m = guarded(|| -> R { Err(crate::model::ModelError::parameter("plan", "none")) });
        assert!(
            matches!(&m, Message::Failed(t) if t == "plan: none"),
            "{m:?}"
        );
        let m = guarded(|| -> R { Ok(None) });
        assert!(matches!(m, Message::Cancelled));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_optimisers_take_every_core_and_at_least_one_thread() {
        assert_eq!(optimiser_threads(0), 1);
        assert_eq!(optimiser_threads(1), 1);
        assert_eq!(optimiser_threads(2), 2);
        assert_eq!(optimiser_threads(16), 16);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn the_optimiser_threads_run_below_the_ui_threads_priority() {
        // SAFETY: getpriority(PRIO_PROCESS, 0) reads the calling thread's nice value.
        let nice = || unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) };
        let ui = nice();
        let optimiser = optimiser_pool().install(nice);
        assert_eq!(optimiser, optimiser_nice(ui), "ui thread at {ui}");
        assert!(optimiser > ui || ui == 19);
    }
}
