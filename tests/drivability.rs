//! Drivable plans: the DP keeps the time margin, the minimum action and
//! the pulse cap exactly (checked against brute force on a short track), the GA
//! keeps them through its repair, and every plan either returns is legal and
//! drivable by the one check ([`ecolap::sim::drivable`]).

use ecolap::model::{Action, Drivability, Scenario, SegmentRule};
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::strategy::{optimize_strategy_ga, strategy_settings};
use ecolap::sim::drivable::{self, runs};
use ecolap::sim::rules::verdict;
use ecolap::sim::{BrakeMode, Course, LapSummary, simulate_lap};

mod common;

const BRAKE: BrakeMode = BrakeMode::Regenerative;

/// The first `length_m` of the Assen lap as an open track of one lap.
fn short_track(length_m: f64) -> Scenario {
    let mut s = Scenario::default_embedded();
    s.track.points.retain(|p| p.s_m <= length_m + 1e-9);
    s.track.closed = false;
    s.track.name = format!("first {length_m} m of Assen");
    s
}

/// Legal, drivable, and the reported run is the plan's re-run.
fn legal_and_drivable(s: &Scenario, z: &[Action], run: &LapSummary, who: &str) {
    let v = verdict(s, z, run);
    assert!(v.is_legal(), "{who}: {:?}", v.violations);
    let d = drivable::check(s, z, run);
    assert!(d.is_drivable(), "{who}: {:?}", d.faults());
    assert_eq!(
        *run,
        simulate_lap(s, &Course::new(s), z, BRAKE, None),
        "{who}: the reported run is the plan's re-run"
    );
}

/// Every plan the segment rules and the drivability choices allow, by brute force:
/// free segments enumerated with the minimum run (and pulse cap) kept as they are
/// built, the braking zone's coast/brake sequences all tried.
fn all_drivable_plans(s: &Scenario) -> Vec<Vec<Action>> {
    let rules = s.segment_rules();
    let mut out = Vec::new();
    let mut z = Vec::with_capacity(rules.len());
    fn walk(s: &Scenario, rules: &[SegmentRule], z: &mut Vec<Action>, out: &mut Vec<Vec<Action>>) {
        if z.len() == rules.len() {
            let min = s.drivability.min_run_segments(s.limits.segment_m);
            let cap = s.drivability.max_pulses_per_lap.unwrap_or(usize::MAX);
            let long = runs(rules, z)
                .iter()
                .all(|r| !r.free || r.segments() >= min);
            if long
                && drivable::pulses_per_lap(s, rules, z)
                    .iter()
                    .all(|&n| n <= cap)
            {
                out.push(z.clone());
            }
            return;
        }
        for &a in rules[z.len()].actions() {
            z.push(a);
            // Prune: a free run that already ended short can never be mended.
            let ended_short = runs(rules, z).iter().rev().skip(1).take(1).any(|r| {
                r.free && r.segments() < s.drivability.min_run_segments(s.limits.segment_m)
            });
            if !ended_short {
                walk(s, rules, z, out);
            }
            z.pop();
        }
    }
    walk(s, &rules, &mut z, &mut out);
    out
}

/// Independent answer: the brute-force optimum over every drivable plan of a 240 m track.
#[test]
fn dp_matches_brute_force_on_a_short_track() {
    let mut s = short_track(240.0);
    let course = Course::new(&s);
    // A limit that binds: between the all-drive time and a lazy plan's.
    s.limits.lap_time_max_s = 48.0;
    s.drivability = Drivability {
        time_margin_s: 3.0,
        min_action_m: 30.0,
        max_pulses_per_lap: Some(2),
    };
    let plans = all_drivable_plans(&s);
    assert!(plans.len() > 100, "{} plans", plans.len());
    let mut best: Option<(f64, Vec<Action>)> = None;
    let mut fastest_s = f64::INFINITY;
    for z in &plans {
        let run = simulate_lap(&s, &course, z, BRAKE, None);
        fastest_s = fastest_s.min(run.lap_time_s);
        let ok = verdict(&s, z, &run).is_legal() && drivable::check(&s, z, &run).is_drivable();
        if ok && best.as_ref().is_none_or(|(e, _)| run.energy_j < *e) {
            best = Some((run.energy_j, z.clone()));
        }
    }
    let (brute_j, _) = best.expect("some plan is legal and drivable");
    assert!(fastest_s < s.plan_time_max_s(), "the limit can be met");
    let dp = optimize_strategy_dp(&s, BRAKE, &DpSettings::default());
    assert!(dp.feasible);
    legal_and_drivable(&s, &dp.z, &dp.summary, "DP");
    // The DP's plan is one of the brute force's, so never below its optimum …
    assert!(
        dp.summary.energy_j >= brute_j - 1e-6,
        "DP {} J below brute force {brute_j} J: a constraint leaked",
        dp.summary.energy_j
    );
    // … and within the speed grid's resolution of it.
    assert!(
        dp.summary.energy_j <= brute_j * 1.005,
        "DP {} J vs brute force {brute_j} J",
        dp.summary.energy_j
    );
    // The constraints bind: without them the optimum is cheaper.
    let free = optimize_strategy_dp(&s.unconstrained(), BRAKE, &DpSettings::default());
    assert!(
        free.summary.energy_j < brute_j - 1.0,
        "{}",
        free.summary.energy_j
    );
}

/// Self-consistency: both plans against ecolap's own rule and drivability checks and their re-runs.
#[test]
fn default_plans_of_both_optimisers_are_legal_and_drivable() {
    let s = Scenario::default_embedded();
    assert_eq!(s.drivability, Drivability::default());
    let dp = optimize_strategy_dp(&s, BRAKE, &DpSettings::default());
    legal_and_drivable(&s, &dp.z, &dp.summary, "DP");
    let ga = optimize_strategy_ga(
        &s,
        BRAKE,
        &strategy_settings(120, 20, 7, s.segment_count()),
        None,
        |_| {},
    );
    assert!(ga.feasible);
    legal_and_drivable(&s, &ga.z, &ga.summary, "GA");
    // No free run of either is shorter than 30 m; both keep the 3 s margin.
    for z in [&dp.z, &ga.z] {
        let rules = s.segment_rules();
        assert!(runs(&rules, z).iter().all(|r| !r.free || r.segments() >= 3));
    }
    assert!(dp.summary.lap_time_s <= s.race_time_max_s() - 3.0 + 1e-9);
}

/// Self-consistency: constrained optima against the free one, the cap against ecolap's pulse count.
#[test]
fn drivability_costs_energy_and_the_cap_is_kept() {
    let base = Scenario::default_embedded();
    let solve = |d: Drivability| {
        let mut s = base.clone();
        s.drivability = d;
        let o = optimize_strategy_dp(&s, BRAKE, &DpSettings::default());
        legal_and_drivable(&s, &o.z, &o.summary, &format!("{d:?}"));
        (s, o)
    };
    let (_, free) = solve(Drivability::NONE);
    let (_, default) = solve(Drivability::default());
    let capped = Drivability {
        max_pulses_per_lap: Some(6),
        ..Drivability::default()
    };
    let (s, six) = solve(capped);
    let pulses = drivable::pulses_per_lap(&s, &s.segment_rules(), &six.z);
    assert!(pulses[0] <= 6, "{pulses:?}");
    // The unconstrained plan pulses far more often than that.
    let free_pulses = drivable::pulses_per_lap(&s, &s.segment_rules(), &free.z);
    assert!(free_pulses[0] > 6, "{free_pulses:?}");
    assert!(default.summary.energy_j > free.summary.energy_j);
    assert!(six.summary.energy_j > free.summary.energy_j);
}

/// Self-consistency: ecolap's own rule and drivability checks and the re-run (the 2 stops aside).
#[test]
fn a_race_plan_keeps_the_margin_and_every_stop() {
    let s = common::race(2, &[1200.0]);
    let dp = optimize_strategy_dp(&s, BRAKE, &DpSettings::default());
    legal_and_drivable(&s, &dp.z, &dp.summary, "DP race");
    assert_eq!(dp.summary.stops_made, 2);
}

/// Self-consistency: the DP's plan against ecolap's own per-lap pulse count and checks.
#[test]
fn the_pulse_cap_counts_each_lap_afresh() {
    let mut s = common::race(2, &[1200.0]);
    s.drivability.max_pulses_per_lap = Some(4);
    let dp = optimize_strategy_dp(&s, BRAKE, &DpSettings::default());
    assert!(!dp.drivability_relaxed);
    legal_and_drivable(&s, &dp.z, &dp.summary, "DP, 4 pulses a lap");
    let pulses = drivable::pulses_per_lap(&s, &s.segment_rules(), &dp.z);
    assert!(pulses.iter().all(|&n| n <= 4), "{pulses:?}");
    // Had the count not restarted at the lap line, the race would have 4 in all.
    assert!(pulses.iter().sum::<usize>() > 4, "{pulses:?}");
}

/// Independent answer: the price of drivability's reference is the DP optimum of
/// the scenario without its drivability choices, and there is none to price
/// against when the scenario asks for no drivability.
#[test]
fn the_unconstrained_optimum_is_the_dp_of_the_scenario_without_drivability() {
    use ecolap::opt::price::unconstrained_optimum;
    use std::sync::atomic::AtomicBool;
    let s = Scenario::default_embedded();
    let never = AtomicBool::new(false);
    let brake = BrakeMode::Regenerative;
    let (energy_j, time_s) = unconstrained_optimum(&s, brake, &never).expect("a reference");
    let free = optimize_strategy_dp(&s.unconstrained(), brake, &DpSettings::default());
    assert_eq!(
        (energy_j, time_s),
        (free.summary.energy_j, free.summary.lap_time_s)
    );
    let drivable = optimize_strategy_dp(&s, brake, &DpSettings::default());
    assert!(
        energy_j < drivable.summary.energy_j,
        "drivability costs energy"
    );
    let mut none = s.clone();
    none.drivability = Drivability::NONE;
    assert_eq!(unconstrained_optimum(&none, brake, &never), None);
}
