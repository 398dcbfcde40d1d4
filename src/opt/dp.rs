//! The dynamic-programming optimum of the lap strategy over the same control set as
//! the GA: stages are the 10 m strategy segments, the state is the speed at a
//! segment's start on a uniform grid, and the lap-time limit enters through a
//! Lagrange multiplier λ (minimise E + λ·T), searched for as the smallest λ whose
//! strategy meets the limit ([`search`]).
//!
//! Transitions are the lap simulator's own segment runs ([`LapStepper`]) from each
//! grid speed; they do not depend on λ, so they are computed once ([`table`]):
//! integrated exactly on a coarse sample grid and in braking zones, interpolated
//! (cubic) in between where the run is smooth ([`samples`]). The table is a struct
//! of arrays with every transition resolved to its cell of the next stage
//! ([`grid`]), so a backward pass is a tight loop. The value function is linear in
//! speed between grid nodes. The strategy is then rolled out from rest on the
//! *true* state ([`rollout`]), so the reported lap is a real simulation, not a grid
//! estimate. With [`DpSettings::resolution_check`], the search is repeated at half
//! the speed step (on the same samples) to measure the grid's resolution error.
//!
//! A race is solved whole: the stages run over every segment of every lap (the
//! speed carries across lap lines), and the limit is on the race time. A braking
//! zone is one stage of the roll-out, so the stop at its line (a mandatory stop or
//! the finish) is exact. A broken stop rule mid-race is a penalty on top of the cost
//! to go, so that failing early never looks cheaper than finishing.
//!
//! Everything that runs in parallel (the samples' and the table's stages, the
//! guarded roll-outs) is collected in a fixed order: the answer is the same with
//! any thread count.

mod grid;
mod rollout;
mod runs;
mod samples;
mod search;
mod table;
mod transition;

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::ga::Progress;
use crate::model::{RestLine, Scenario, SegmentRule};
use crate::sim::{Action, BrakeMode, Course, LapStepper, LapSummary};
use grid::Grid;
use runs::Runs;
use samples::Samples;
use search::{Candidate, Found, Near, Search};
use table::{Pool, Table};

/// The most memory one policy's value function may take, bytes (a few are in
/// flight at once); drivability constraints whose state space would not fit are
/// relaxed ([`DpOutcome::drivability_relaxed`]).
const MAX_POLICY_BYTES: usize = 512 << 20;

/// How many action states fit in [`MAX_POLICY_BYTES`] with a value function of
/// `row_bytes` per state; at least one.
fn max_action_states(row_bytes: usize) -> usize {
    (MAX_POLICY_BYTES / row_bytes.max(1)).max(1)
}

/// How far the speed grid reaches above the car's top speed on the flat, m/s
/// (descents carry a car past it; the SZEmission's 8.3 m/s stays under the
/// default 9 m/s top).
pub const TOP_SPEED_HEADROOM_MPS: f64 = 0.6;

/// DP settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DpSettings {
    /// Speed grid step, m/s.
    pub speed_step_mps: f64,
    /// Top of the speed grid, m/s; raised to the car's top speed on the flat plus
    /// [`TOP_SPEED_HEADROOM_MPS`] for a faster car.
    pub speed_max_mps: f64,
    /// Most rounds of the λ search's trisection (it usually stops earlier, at
    /// `lambda_tolerance`).
    pub bisection_iterations: usize,
    /// Relative width of the λ bracket at which the search stops.
    pub lambda_tolerance: f64,
    /// Also solve at half the speed step (on the same samples, the λ search
    /// started around this answer's) and report the energy that moves
    /// ([`DpOutcome::resolution_j`]); about doubles the run time.
    pub resolution_check: bool,
    /// Also search the scenario without its drivability constraints on the same
    /// transitions (they do not depend on them) and report that optimum
    /// ([`DpOutcome::unconstrained`]): the price of drivability for a search more,
    /// without building the transitions again.
    pub price_of_drivability: bool,
    /// Whether to solve again on a tube about the plan found ([`Refine`]).
    pub refine: Refine,
}

/// The refinement of a plan on a tube about it ([`Grid::tube`]: a grid
/// [`TUBE_REFINEMENT`] times finer, [`TUBE_HALF_WIDTH_MPS`] either side of the
/// plan's speeds), its λ search started around the grid's answer, the better
/// legal plan kept ([`DpOutcome::refined_j`]). Where every segment may take its
/// own action, the grid's interpolation costs the plan about a tenth of a percent
/// (the Assen lap: 35 019 J on the grid, 34 984 J refined, 34 982 J on a uniform
/// grid of the tube's step); where the drivability choices make the runs last
/// several segments, those choices and not the grid bound the plan (the refined
/// plan was no better on the lap or the 7-lap race), and the tube costs about
/// half a solve more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Refine {
    /// Where the actions are free (no minimum run beyond one segment, no pulse
    /// cap): the paper's problem, the unconstrained optimum.
    #[default]
    Auto,
    On,
    Off,
}

impl Refine {
    /// Whether the plan of `scenario` is refined.
    pub fn applies(self, scenario: &Scenario) -> bool {
        match self {
            Refine::Auto => !scenario
                .drivability
                .constrains_actions(scenario.limits.segment_m),
            Refine::On => true,
            Refine::Off => false,
        }
    }
}

/// How many times finer a tube's speed step is than the grid's.
pub const TUBE_REFINEMENT: f64 = 4.0;
/// A tube's reach either side of the plan's speed, m/s.
pub const TUBE_HALF_WIDTH_MPS: f64 = 0.6;

impl Default for DpSettings {
    fn default() -> Self {
        Self {
            speed_step_mps: 0.01,
            speed_max_mps: 9.0,
            bisection_iterations: 30,
            lambda_tolerance: 1e-2,
            resolution_check: false,
            price_of_drivability: false,
            refine: Refine::Auto,
        }
    }
}

/// The DP's answer.
#[derive(Debug, Clone, Serialize)]
pub struct DpOutcome {
    pub z: Vec<Action>,
    pub summary: LapSummary,
    pub feasible: bool,
    /// The multiplier of the lap-time limit (the smallest λ whose policy meets it), J/s.
    pub lambda_j_per_s: f64,
    pub speed_nodes: usize,
    /// Segment simulations run (integrated transitions plus roll-outs).
    pub evaluations: usize,
    /// With [`DpSettings::resolution_check`]: the energy this answer spends above
    /// the answer at half the speed step, J (when both are feasible).
    pub resolution_j: Option<f64>,
    /// Whether the drivability constraints were too many states for memory and
    /// were relaxed (the pulse cap dropped, the minimum run shortened): the plan
    /// is then only checked ([`crate::sim::drivable::check`]), not guaranteed.
    pub drivability_relaxed: bool,
    /// With [`DpSettings::price_of_drivability`]: the optimum without the
    /// drivability constraints (energy J, race time s), when the scenario has
    /// any and that optimum meets the time (as
    /// [`crate::opt::price::unconstrained_optimum`], to the bit).
    pub unconstrained: Option<(f64, f64)>,
    /// Where [`DpSettings::refine`] applies: the energy the tube's plan saves on
    /// the grid's, J (0 when the grid's plan stays; `None` when not refined).
    pub refined_j: Option<f64>,
}

/// What every part of the DP reads: the scenario, its course and integrator, the
/// segment rules and rest lines.
pub(super) struct Ctx<'a> {
    pub scenario: &'a Scenario,
    pub course: &'a Course,
    pub stepper: LapStepper<'a>,
    pub brake: BrakeMode,
    pub rules: Vec<SegmentRule>,
    pub lines: Vec<RestLine>,
    /// The action states that keep the drivability choices.
    pub runs: Runs,
    /// Segments (stages) of the race.
    pub n: usize,
    /// The time a plan may take (the limit less the drivability margin), s.
    pub t_max_s: f64,
    /// Where the roll-out begins: from rest on the start line, or mid-race.
    pub start: Start,
    /// For each stage, the stage whose transitions it shares: the laps of a race
    /// repeat, so a stage's runs are those of the same segment of the first lap
    /// solved with the same rule (and the race's last stage is its own).
    pub twin: Vec<usize>,
}

/// Each stage's twin ([`Ctx::twin`]): the first stage from `first` at the same
/// segment of the lap with the same rule; the last stage of the race stands alone.
pub(super) fn twins(rules: &[SegmentRule], per_lap: usize, first: usize) -> Vec<usize> {
    let n = rules.len();
    let mut seen = std::collections::HashMap::new();
    (0..n)
        .map(|k| {
            if k < first {
                return k;
            }
            *seen
                .entry((k % per_lap.max(1), rules[k], k + 1 == n))
                .or_insert(k)
        })
        .collect()
}

/// Where a plan begins: the state at the start of race segment `stage` (the
/// race clock in `state.t_s`); stages before it are not solved.
#[derive(Debug, Clone, Copy)]
pub(super) struct Start {
    pub stage: usize,
    pub state: crate::sim::LapState,
}

impl Ctx<'_> {
    /// Race distance where segment `k` starts, m.
    pub fn segment_start_m(&self, k: usize) -> f64 {
        self.course.s_m[self.course.segment_first_step[k]]
    }
}

/// The DP optimum for the scenario's limits (the whole race: every lap, every stop).
pub fn optimize_strategy_dp(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
) -> DpOutcome {
    let never = AtomicBool::new(false);
    optimize_strategy_dp_observed(scenario, brake, settings, &never, |_| {})
        .expect("a run that is never cancelled finishes")
}

/// As [`optimize_strategy_dp`], telling `observe` of every multiplier tried (the
/// roll-out's number in `generation`, λ in `mean_cost`, its energy in `best_cost`,
/// the level's transitions in `evaluations`) and stopping with `None` once
/// `cancel` is set.
pub fn optimize_strategy_dp_observed(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
    cancel: &AtomicBool,
    observe: impl FnMut(&Progress) + Send,
) -> Option<DpOutcome> {
    optimize_strategy_dp_staged(scenario, brake, settings, cancel, observe, |_| {})
}

/// As [`optimize_strategy_dp_observed`], telling `planned` of the plan as soon
/// as it is found (what the app puts on screen while the rest runs): the outcome
/// so far, without the price of drivability (searched beside the plan, on the
/// other core) and the resolution check (after it). `observe` and `planned`
/// may be called from a thread of rayon's pool.
pub fn optimize_strategy_dp_staged(
    scenario: &Scenario,
    brake: BrakeMode,
    settings: &DpSettings,
    cancel: &AtomicBool,
    observe: impl FnMut(&Progress) + Send,
    mut planned: impl FnMut(&DpOutcome) + Send,
) -> Option<DpOutcome> {
    let course = Course::new(scenario);
    let start = Start {
        stage: 0,
        state: crate::sim::LapState::at_rest(),
    };
    let watch = Watch {
        observe,
        planned: &mut planned,
    };
    solve_from(
        scenario, &course, brake, settings, start, None, cancel, watch,
    )
}

/// Who hears of a solve: every multiplier tried, and the plan once found.
struct Watch<'p, O> {
    observe: O,
    planned: &'p mut (dyn FnMut(&DpOutcome) + Send),
}

/// The DP of the rest of the race from `state`, a state at the start of race
/// segment `stage` (its clock the race's) on `course` (the scenario's); the plan's
/// actions before `stage` are coasts that are not run, its summary the rest's.
/// `hint_lambda` (the multiplier of the plan being re-planned) starts the search
/// around it.
#[allow(clippy::too_many_arguments)]
pub fn optimize_from(
    scenario: &Scenario,
    course: &Course,
    brake: BrakeMode,
    settings: &DpSettings,
    stage: usize,
    state: crate::sim::LapState,
    hint_lambda: Option<f64>,
    cancel: &AtomicBool,
) -> Option<DpOutcome> {
    let start = Start { stage, state };
    let watch = Watch {
        observe: |_: &Progress| {},
        planned: &mut |_: &DpOutcome| {},
    };
    solve_from(
        scenario,
        course,
        brake,
        settings,
        start,
        hint_lambda,
        cancel,
        watch,
    )
}

/// `settings` with the grid reaching what the car can: at least the setting, and
/// its top speed on the flat with room for a descent.
fn widened(scenario: &Scenario, settings: &DpSettings) -> DpSettings {
    DpSettings {
        speed_max_mps: settings
            .speed_max_mps
            .max(scenario.top_speed_flat_mps() + TOP_SPEED_HEADROOM_MPS),
        ..*settings
    }
}

/// What the DP of `scenario` from `start` reads (`settings` widened).
fn context<'a>(
    scenario: &'a Scenario,
    course: &'a Course,
    brake: BrakeMode,
    settings: &DpSettings,
    start: Start,
) -> Ctx<'a> {
    let rules = scenario.segment_rules();
    // The value functions in flight (a guard and the roll-outs beside it) must fit
    // in memory: at most MAX_POLICY_BYTES each on the finest grid solved.
    let finest_mps = if settings.resolution_check {
        0.5 * settings.speed_step_mps
    } else {
        settings.speed_step_mps
    };
    let row_bytes = scenario.segment_count() * Grid::nodes(finest_mps, settings.speed_max_mps) * 8;
    let max_states = max_action_states(row_bytes);
    Ctx {
        scenario,
        course,
        stepper: LapStepper::new(scenario, course, brake),
        brake,
        runs: Runs::new(scenario, &rules, max_states),
        twin: twins(&rules, scenario.segments_per_lap(), start.stage),
        rules,
        lines: scenario.rest_lines(),
        n: scenario.segment_count(),
        t_max_s: scenario.plan_time_max_s(),
        start,
    }
}

/// One λ search over `table` on `grid` (whose first stage is the context's
/// start), its value functions in `pool`'s buffers.
#[allow(clippy::too_many_arguments)]
fn search(
    ctx: &Ctx,
    table: &Table,
    grid: &Grid,
    settings: &DpSettings,
    hint: Option<Near>,
    pool: &Pool,
    step: &mut usize,
    cancel: &AtomicBool,
    observe: &mut dyn FnMut(&Progress),
) -> Option<Found> {
    Search {
        ctx,
        table,
        grid,
        tolerance: settings.lambda_tolerance,
        hint,
        max_iterations: settings.bisection_iterations,
        cancel,
        pool,
        kept: Default::default(),
    }
    .run(step, observe)
}

/// The DP's answer from what a search found.
fn outcome(ctx: &Ctx, grid: &Grid, found: Found, evaluations: usize) -> DpOutcome {
    let feasible = found.best.is_some();
    let answer: Candidate = found.best.unwrap_or(found.fallback);
    DpOutcome {
        z: answer.rolled.z,
        summary: answer.rolled.summary,
        feasible,
        lambda_j_per_s: answer.lambda,
        speed_nodes: grid.nodes,
        evaluations: evaluations + found.evaluations,
        resolution_j: None,
        drivability_relaxed: ctx.runs.relaxed,
        unconstrained: None,
        refined_j: None,
    }
}

/// The DP of the race from `start` on `course` (the scenario's), the λ search
/// started around `hint` if given.
#[allow(clippy::too_many_arguments)]
fn solve_from(
    scenario: &Scenario,
    course: &Course,
    brake: BrakeMode,
    settings: &DpSettings,
    start: Start,
    hint: Option<f64>,
    cancel: &AtomicBool,
    watch: Watch<impl FnMut(&Progress) + Send>,
) -> Option<DpOutcome> {
    let Watch {
        mut observe,
        planned,
    } = watch;
    let settings = &widened(scenario, settings);
    let ctx = context(scenario, course, brake, settings, start);
    let samples = Samples::new(&ctx, settings.speed_max_mps, cancel)?;
    let mut step = 0;
    let grid = Grid::new(
        settings.speed_step_mps,
        settings.speed_max_mps,
        start.stage,
        ctx.n,
    );
    let table = Table::build(&ctx, &grid, &samples, cancel)?;
    let built = samples.runs() + table.runs();
    let pool = Pool::default();
    let level = Level {
        settings,
        samples: &samples,
        grid: &grid,
        table: &table,
        pool: &pool,
        cancel,
    };
    let price =
        settings.price_of_drivability && scenario.drivability.constrains(scenario.limits.segment_m);
    // The plan, and beside it its price of drivability: the unconstrained optimum
    // on the same table. The two searches share the cores, each filling the
    // other's serial stretches (its roll-outs, its guard pass); the observer
    // hears the plan's search alone.
    let (plan, unconstrained) = rayon::join(
        || {
            let near = hint.map(Near::Replan);
            let (found, refined_j) = level.refined_search(&ctx, near, &mut step, &mut observe)?;
            let mut o = outcome(&ctx, &grid, found, built);
            o.refined_j = refined_j;
            planned(&o);
            Some(o)
        },
        || {
            if !price {
                return Some(None);
            }
            let free = scenario.unconstrained();
            let fctx = context(&free, course, brake, settings, start);
            let (found, _) = level.refined_search(&fctx, None, &mut 0, &mut |_| {})?;
            Some(Some(found))
        },
    );
    // `None` from either: cancelled.
    let mut o = plan?;
    if let Some(f) = unconstrained? {
        o.evaluations += f.evaluations;
        o.unconstrained = f
            .best
            .map(|b| (b.rolled.summary.energy_j, b.rolled.summary.lap_time_s));
    }
    drop(table);
    if settings.resolution_check {
        let fine = Grid::new(
            0.5 * settings.speed_step_mps,
            settings.speed_max_mps,
            start.stage,
            ctx.n,
        );
        let table = Table::build(&ctx, &fine, &samples, cancel)?;
        o.evaluations += table.runs();
        let hint = o.feasible.then_some(Near::OtherGrid(o.lambda_j_per_s));
        let found = search(
            &ctx,
            &table,
            &fine,
            settings,
            hint,
            &pool,
            &mut step,
            cancel,
            &mut observe,
        )?;
        o.evaluations += found.evaluations;
        o.resolution_j = found
            .best
            .filter(|_| o.feasible)
            .map(|f| o.summary.energy_j - f.rolled.summary.energy_j);
    }
    Some(o)
}

/// What the λ searches of one solve share: the transitions on the grid, the
/// exact runs they were read off (for a refinement's tube) and the value
/// functions' buffers.
struct Level<'a> {
    settings: &'a DpSettings,
    samples: &'a Samples,
    grid: &'a Grid,
    table: &'a Table,
    pool: &'a Pool,
    cancel: &'a AtomicBool,
}

impl Level<'_> {
    /// The λ search of `ctx` (started near `near`), refined where the settings'
    /// refinement applies ([`refined`]), its roll-outs counted on from `step`
    /// and told to `observe`.
    fn refined_search(
        &self,
        ctx: &Ctx,
        near: Option<Near>,
        step: &mut usize,
        observe: &mut dyn FnMut(&Progress),
    ) -> Option<(Found, Option<f64>)> {
        let s = self.settings;
        let mut run = |ctx: &Ctx, table: &Table, grid: &Grid, near: Option<Near>| {
            search(
                ctx,
                table,
                grid,
                s,
                near,
                self.pool,
                step,
                self.cancel,
                observe,
            )
        };
        let found = run(ctx, self.table, self.grid, near)?;
        let (samples, grid) = (self.samples, self.grid);
        refined(ctx, s.refine, samples, grid, found, self.cancel, &mut run)
    }
}

/// `found` refined where `refine` applies to the context's scenario
/// ([`DpSettings::refine`]): the λ search again on a tube about its plan
/// (`grid`'s step over [`TUBE_REFINEMENT`]), the better legal plan kept; with
/// the energy the tube saved, J (`None` where it does not apply). `None` when
/// cancelled.
#[allow(clippy::too_many_arguments)]
fn refined(
    ctx: &Ctx,
    refine: Refine,
    samples: &Samples,
    grid: &Grid,
    found: Found,
    cancel: &AtomicBool,
    run: &mut impl FnMut(&Ctx, &Table, &Grid, Option<Near>) -> Option<Found>,
) -> Option<(Found, Option<f64>)> {
    if !refine.applies(ctx.scenario) {
        return Some((found, None));
    }
    let Some(best) = &found.best else {
        return Some((found, Some(0.0)));
    };
    let speeds = plan_speeds(ctx, &best.rolled.z);
    let tube = Grid::tube(
        grid.dv_mps / TUBE_REFINEMENT,
        &speeds,
        TUBE_HALF_WIDTH_MPS,
        grid.first,
        &ctx.twin,
    );
    let table = Table::build(ctx, &tube, samples, cancel)?;
    let fine = run(ctx, &table, &tube, Some(Near::OtherGrid(best.lambda)))?;
    let evaluations = found.evaluations + table.runs() + fine.evaluations;
    let energy = |c: &Candidate| c.rolled.summary.energy_j;
    let saved_j = fine
        .best
        .as_ref()
        .map_or(0.0, |f| (energy(best) - energy(f)).max(0.0));
    let best = match fine.best {
        Some(f) if saved_j > 0.0 => Some(f),
        _ => found.best,
    };
    Some((
        Found {
            best,
            fallback: found.fallback,
            evaluations,
        },
        Some(saved_j),
    ))
}

/// The speed of plan `z` at the start of every stage (0 before the context's
/// start; after the race's end, its last), m/s.
fn plan_speeds(ctx: &Ctx, z: &[Action]) -> Vec<f64> {
    let mut speeds = vec![0.0; ctx.n];
    let mut st = ctx.start.state;
    let mut ended = false;
    for k in ctx.start.stage..ctx.n {
        speeds[k] = st.speed_mps;
        if !ended {
            ended = ctx.stepper.segment(&mut st, k, z[k]);
        }
    }
    speeds
}

/// The DP's transitions of a whole race on its grid, built once and searched from
/// any start (a re-plan mid-race, [`crate::opt::replan::Replanner`]): the samples
/// and the table do not depend on where the plan starts, nor on λ.
pub struct Prepared {
    settings: DpSettings,
    grid: Grid,
    table: Table,
    /// The exact runs its table was read off, for a refinement's tube.
    samples: Samples,
    /// The buffers of the re-plans' value functions (from after the start),
    /// kept from one to the next.
    pool: Pool,
}

impl Prepared {
    /// The transitions of every stage of `scenario`'s race (`settings`' grid; no
    /// resolution check); `None` when cancelled.
    pub fn new(
        scenario: &Scenario,
        course: &Course,
        brake: BrakeMode,
        settings: &DpSettings,
        cancel: &AtomicBool,
    ) -> Option<Self> {
        let settings = DpSettings {
            resolution_check: false,
            ..widened(scenario, settings)
        };
        let start = Start {
            stage: 0,
            state: crate::sim::LapState::at_rest(),
        };
        let ctx = context(scenario, course, brake, &settings, start);
        let samples = Samples::new(&ctx, settings.speed_max_mps, cancel)?;
        let grid = Grid::new(settings.speed_step_mps, settings.speed_max_mps, 0, ctx.n);
        let table = Table::build(&ctx, &grid, &samples, cancel)?;
        Some(Self {
            samples,
            settings,
            grid,
            table,
            pool: Pool::default(),
        })
    }

    /// As [`optimize_from`] on these transitions (`scenario`, `course` and `brake`
    /// those it was built for): only the λ search is run (and, where
    /// [`DpSettings::refine`] applies, the refinement on its tube).
    #[allow(clippy::too_many_arguments)]
    pub fn optimize_from(
        &self,
        scenario: &Scenario,
        course: &Course,
        brake: BrakeMode,
        stage: usize,
        state: crate::sim::LapState,
        hint_lambda: Option<f64>,
        cancel: &AtomicBool,
    ) -> Option<DpOutcome> {
        let ctx = context(
            scenario,
            course,
            brake,
            &self.settings,
            Start { stage, state },
        );
        let mut step = 0;
        // The rows of the stages from the start on.
        let grid = Grid {
            first: stage,
            ..self.grid.clone()
        };
        // A plan of the whole race is made once, before the start; its buffers,
        // larger than any re-plan's, are not kept.
        let whole = Pool::default();
        let pool = if stage == 0 { &whole } else { &self.pool };
        let mut run = |ctx: &Ctx, table: &Table, grid: &Grid, near: Option<Near>| {
            search(
                ctx,
                table,
                grid,
                &self.settings,
                near,
                pool,
                &mut step,
                cancel,
                &mut |_| {},
            )
        };
        let found = run(&ctx, &self.table, &grid, hint_lambda.map(Near::Replan))?;
        let refine = self.settings.refine;
        let (found, refined_j) =
            refined(&ctx, refine, &self.samples, &grid, found, cancel, &mut run)?;
        let mut o = outcome(&ctx, &grid, found, 0);
        o.refined_j = refined_j;
        Some(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent answer: a stage shares the first stage at its place in the lap
    /// with its rule; another rule there, the race's last stage and the stages
    /// before the start stand alone.
    #[test]
    fn the_laps_share_a_stage_only_at_the_same_place_with_the_same_rule() {
        use SegmentRule::{BrakeZone, Drive, Free};
        let rules = [
            Drive, Free, Free, Free, Free, BrakeZone, Free, Free, BrakeZone,
        ];
        assert_eq!(twins(&rules, 3, 0), [0, 1, 2, 3, 1, 5, 3, 1, 8]);
        assert_eq!(twins(&rules, 3, 4), [0, 1, 2, 3, 4, 5, 6, 4, 8]);
    }

    /// Independent answer: 512 MiB holds 512 value functions of 1 MiB, 170 of
    /// 3 MiB, and always at least one.
    #[test]
    fn the_action_states_fit_the_memory_bound() {
        assert_eq!(max_action_states(1 << 20), 512);
        assert_eq!(max_action_states(3 << 20), 170);
        assert_eq!(max_action_states(MAX_POLICY_BYTES + 1), 1);
        assert_eq!(max_action_states(0), MAX_POLICY_BYTES);
    }
}
