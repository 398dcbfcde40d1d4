//! The strategy GA over speed bands (`--ga bands`): its decode, its legality and
//! drivability, its determinism, its memetic step, and its answer against the
//! DP's global optimum with the paper's budget.

use ecolap::model::Scenario;
use ecolap::opt::bands::{BandProblem, band_settings, optimize_strategy_bands};
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::ga::Problem;
use ecolap::opt::heuristic::{best_band_kmh, best_pulse_and_glide, pulse_and_glide};
use ecolap::opt::polish::ActionSearch;
use ecolap::opt::strategy::StrategyOutcome;
use ecolap::sim::rules::{Shortfalls, cost_j};
use ecolap::sim::{Action, BrakeMode, Course, drivable, simulate_lap};

const REGEN: BrakeMode = BrakeMode::Regenerative;

/// Self-consistency: a genome with one band everywhere decodes to exactly the
/// pulse and glide of that band (the band decode generalises the heuristic).
#[test]
fn a_uniform_genome_decodes_to_the_pulse_and_glide_of_its_band() {
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    let problem = BandProblem::new(&s, &course, REGEN);
    for (low, high) in [(18.0, 26.0), (21.0, 24.0), (23.0, 23.5)] {
        let z = problem.actions(&problem.uniform(low, high));
        let expected = pulse_and_glide(&s, &course, low, high, REGEN).into_actions();
        assert_eq!(z, expected, "band {low}–{high} km/h");
    }
    // Independent answer, the drivability rule: a band this narrow wants every
    // switch at once, so its shortest free run is the minimum action, 30 m.
    let z = problem.actions(&problem.uniform(23.0, 23.5));
    let rules = s.segment_rules();
    let shortest = drivable::runs(&rules, &z)
        .iter()
        .filter(|r| r.free && r.last_segment + 1 < rules.len())
        .map(|r| r.segments())
        .min();
    assert_eq!(shortest, Some(3));
    // A lap has one offset and 24 sections of 100 m; a 3-lap race shares them
    // and adds its opening (3) and its final glide (5).
    assert_eq!(problem.genes().len(), 1 + 2 * 24);
    let mut race = s.clone();
    race.race.laps = 3;
    let race_course = Course::new(&race);
    let race_problem = BandProblem::new(&race, &race_course, REGEN);
    assert_eq!(race_problem.genes().len(), 3 + 2 * (24 + 3 + 5));
}

/// Independent answer: the rules and the drivability written out: legal, under
/// the plan's time limit (342 s less the 3 s margin), every free run at least 30
/// m, no braking outside the zone, drive in the first four segments.
#[test]
fn band_ga_plans_are_legal_and_drivable() {
    let s = Scenario::default_embedded();
    let mut seen = Vec::new();
    let o = optimize_strategy_bands(&s, REGEN, &band_settings(60, 8, 3), None, |p| {
        seen.push(p.clone())
    });
    assert!(o.feasible);
    // The observer's last word is the memetic step's result: the plan's cost (a
    // legal plan costs its energy) and every evaluation spent.
    let last = seen.last().expect("the observer was told");
    assert_eq!(last.best_cost, o.summary.energy_j);
    assert_eq!(last.evaluations, o.evaluations);
    assert_eq!(o.history.last(), Some(&o.summary.energy_j));
    assert!(
        o.evaluations > 60 * 9,
        "the GA's 60 × (8 + 1) and the local search"
    );
    assert!(Shortfalls::of(&s, &o.summary).is_legal());
    assert!(
        o.summary.lap_time_s <= 342.0 - 3.0,
        "{}",
        o.summary.lap_time_s
    );
    let report = drivable::check(&s, &o.z, &o.summary);
    assert!(report.short_runs.is_empty(), "{:?}", report.short_runs);
    assert!(o.z[..4].iter().all(|&a| a == Action::Drive));
    let zone = s.brake_zone_first_segment();
    assert!(o.z[4..zone].iter().all(|&a| a != Action::Brake));
    assert!(o.z[zone..].iter().all(|&a| a != Action::Drive));
    // The reported summary is the plan's own run.
    let again = simulate_lap(&s, &Course::new(&s), &o.z, REGEN, None);
    assert_eq!(again, o.summary);
}

/// Self-consistency: the same seed gives the same plan on one thread and on two
/// (the GA and the memetic step both); another seed explores differently.
#[test]
fn same_seed_same_plan_with_one_and_two_threads() {
    let s = Scenario::default_embedded();
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            optimize_strategy_bands(&s, REGEN, &band_settings(40, 6, seed), None, |_| {})
        })
    };
    let (one, two) = (run(1, 9), run(2, 9));
    assert_eq!(one.z, two.z);
    assert_eq!(one.history, two.history);
    assert_eq!(one.evaluations, two.evaluations);
    assert_ne!(run(2, 10).history, one.history);
}

/// Self-consistency: the memetic step never raises the penalised cost, keeps
/// the plan legal, and finds savings in a plain pulse and glide at equal legality.
#[test]
fn the_memetic_step_never_raises_the_cost_and_improves_a_pulse_and_glide() {
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    let planning = s.planning();
    let start = best_pulse_and_glide(&planning, &course, REGEN).into_actions();
    let before = simulate_lap(&s, &course, &start, REGEN, None);
    let search = ActionSearch::new(&s, &course, REGEN);
    let (z, cost, evaluations) = search.polish(start, 1500, None);
    assert!(evaluations <= 1500);
    let after = simulate_lap(&s, &course, &z, REGEN, None);
    assert_eq!(cost, cost_j(&planning, &after));
    assert!(Shortfalls::of(&planning, &after).is_legal());
    assert!(
        after.energy_j < before.energy_j - 50.0,
        "{} J from {} J",
        after.energy_j,
        before.energy_j
    );
}

/// The band GA with the paper's budget (population 580, 100 generations, and
/// seed 1) on `s`, and how far its energy lies above the DP's optimum (a
/// fraction); both must be legal.
fn band_ga_above_the_dp(s: &Scenario) -> (StrategyOutcome, f64) {
    let dp = optimize_strategy_dp(s, REGEN, &DpSettings::default());
    let ga = optimize_strategy_bands(s, REGEN, &band_settings(580, 100, 1), None, |_| {});
    assert!(ga.feasible && dp.feasible);
    let above = ga.summary.energy_j / dp.summary.energy_j - 1.0;
    eprintln!(
        "band GA {:.1} J, DP {:.1} J: {:+.2} %",
        ga.summary.energy_j,
        dp.summary.energy_j,
        100.0 * above
    );
    (ga, above)
}

/// Independent answer: the DP's global optimum on the same rules. With the
/// paper's budget (population 580, 100 generations) the band GA's lap is within
/// 0.5 % of it, where the paper's genome stays about 2 % above.
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn band_ga_with_the_papers_budget_is_within_half_a_percent_of_the_dp_on_the_lap() {
    let s = Scenario::default_embedded();
    let (ga, above) = band_ga_above_the_dp(&s);
    assert!(above <= 0.005, "{:+.2} % above the DP", 100.0 * above);
    // And it is a real search: well below its seed, the best single band.
    let course = Course::new(&s);
    let (low, high) = best_band_kmh(&s.planning(), &course, REGEN).expect("a feasible band");
    let seed = simulate_lap(
        &s,
        &course,
        pulse_and_glide(&s.planning(), &course, low, high, REGEN).actions(),
        REGEN,
        None,
    );
    assert!(ga.summary.energy_j < 0.98 * seed.energy_j);
}

/// Independent answer: the DP's optimum of the 7-lap race with a stop at 1200 m
/// in every lap: the band GA is within 1 % of it with the paper's budget.
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn band_ga_with_the_papers_budget_is_within_one_percent_of_the_dp_on_the_race() {
    let mut s = Scenario::default_embedded();
    s.race.laps = 7;
    s.race.stops_m = vec![1200.0];
    let (_, above) = band_ga_above_the_dp(&s);
    assert!(above <= 0.01, "{:+.2} % above the DP", 100.0 * above);
}
