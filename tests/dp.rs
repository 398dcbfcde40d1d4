//! The fast DP and braking GA: the DP's energy is no worse than the
//! reference figures of the exhaustive 30-step bisection on the whole grid, its
//! answer is legal, a re-run of its strategy, and the same with any thread count;
//! so is the braking GA's.

use ecolap::model::Scenario;
use ecolap::opt::braking::optimize_braking;
use ecolap::opt::dp::{DpOutcome, DpSettings, Refine, optimize_strategy_dp};
use ecolap::opt::ga::GaSettings;
use ecolap::sim::rules::verdict;
use ecolap::sim::{BrakeMode, BrakingSetup, Course, simulate_lap};

/// The reference DP (full grid, integrated transitions, 30 bisections), J: the figure the fast DP must not exceed.
const ONE_LAP_REFERENCE_J: f64 = 35_420.71;
const SEVEN_LAPS_REFERENCE_J: f64 = 246_656.8;

mod common;

/// The reference figures are of the paper's problem: no drivability constraint.
fn seven_laps() -> Scenario {
    common::race(7, &[1200.0]).unconstrained()
}

fn check(s: &Scenario, o: &DpOutcome, reference_j: f64) {
    assert!(o.feasible);
    let v = verdict(s, &o.z, &o.summary);
    assert!(v.is_legal(), "{:?}", v.violations);
    assert!(
        o.summary.energy_j <= reference_j * 1.001,
        "DP {} J vs reference {reference_j} J",
        o.summary.energy_j
    );
    let again = simulate_lap(s, &Course::new(s), &o.z, BrakeMode::Regenerative, None);
    assert_eq!(
        again, o.summary,
        "the reported run is the strategy's re-run"
    );
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// Self-consistency: against the reference DP's own figure, its re-run, and 1 thread against 2.
#[test]
fn one_lap_dp_is_legal_and_no_worse_than_the_reference_with_any_thread_count() {
    let s = Scenario::default_embedded().unconstrained();
    let solve = || optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    let one = in_pool(1, solve);
    let two = in_pool(2, solve);
    check(&s, &one, ONE_LAP_REFERENCE_J);
    assert_eq!(one.z, two.z);
    assert_eq!(one.summary, two.summary);
    assert_eq!(one.lambda_j_per_s, two.lambda_j_per_s);
    assert!(one.resolution_j.is_none(), "the check is opt-in");
}

/// Self-consistency: against the reference DP's own figure and its re-run (the 7 stops aside).
#[test]
fn seven_lap_race_dp_is_legal_and_no_worse_than_the_reference() {
    let s = seven_laps();
    let o = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    check(&s, &o, SEVEN_LAPS_REFERENCE_J);
    assert_eq!(o.summary.stops_made, 7);
}

/// Self-consistency: the resolution-checked DP against the plain DP and its own half-step re-solve.
#[test]
fn the_resolution_check_measures_half_the_step() {
    let s = Scenario::default_embedded();
    let o = optimize_strategy_dp(
        &s,
        BrakeMode::Regenerative,
        &DpSettings {
            resolution_check: true,
            ..DpSettings::default()
        },
    );
    let plain = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    assert_eq!(o.z, plain.z, "the check does not change the answer");
    let d = o.resolution_j.expect("both feasible");
    assert!(d.abs() < 0.01 * o.summary.energy_j, "{d} J");
}

/// Self-consistency: 1 thread against 2, and the optimum against the reference run's 4151.5 J.
#[test]
fn braking_ga_is_the_same_with_any_thread_count_and_keeps_its_optimum() {
    let s = Scenario::default_embedded();
    let setup = BrakingSetup::paper(&s);
    let run = || {
        let mut seen = Vec::new();
        let o = optimize_braking(
            &s.vehicle,
            &s.powertrain,
            setup,
            &GaSettings::new(260, 1),
            10,
            None,
            |k, p| seen.push((k, p.generation)),
        );
        (o, seen)
    };
    let (one, seen_one) = in_pool(1, run);
    let (two, seen_two) = in_pool(2, run);
    assert_eq!(one.torque_nm, two.torque_nm);
    assert_eq!(
        seen_one, seen_two,
        "the observer hears the attempts in order"
    );
    assert!(seen_one.windows(2).all(|w| w[0].0 <= w[1].0));
    // The reference run: 4151.5 J recovered, 83.84 %.
    let e = one.summary.recovered_energy_j;
    assert!((e - 4151.532).abs() <= 1e-4 * 4151.532, "{e} J");
    assert!((one.summary.recovery_efficiency - 0.83838).abs() <= 1e-4);
}

/// The price of drivability searched on the drivable DP's own transitions is the
/// separate solve of the unconstrained scenario, to the bit; and it is below the
/// drivable plan (it has more plans to choose from). Without constraints there
/// is no price to report.
#[test]
fn the_price_of_drivability_from_the_same_transitions_is_the_separate_solve() {
    let s = Scenario::default_embedded();
    let settings = DpSettings {
        price_of_drivability: true,
        ..DpSettings::default()
    };
    let o = optimize_strategy_dp(&s, BrakeMode::Regenerative, &settings);
    let never = std::sync::atomic::AtomicBool::new(false);
    let separate = ecolap::opt::price::unconstrained_optimum(&s, BrakeMode::Regenerative, &never);
    assert!(separate.is_some());
    assert_eq!(o.unconstrained, separate);
    let (free_j, _) = separate.unwrap();
    assert!(
        free_j < o.summary.energy_j,
        "{free_j} J vs {} J",
        o.summary.energy_j
    );
    let plain = optimize_strategy_dp(&s, BrakeMode::Regenerative, &DpSettings::default());
    assert_eq!((plain.z, plain.unconstrained), (o.z, None));
    let free = optimize_strategy_dp(&s.unconstrained(), BrakeMode::Regenerative, &settings);
    assert_eq!(free.unconstrained, None);
}

/// Self-consistency: the refinement on a finer tube about the plan saves on the
/// unconstrained lap (the speed grid's interpolation: 34 J measured) and
/// reports what it saved; on a drivable lap `auto` leaves it off, and `on`
/// never makes the plan worse.
#[test]
fn the_refinement_on_a_finer_tube_saves_where_the_actions_are_free_and_never_costs() {
    let solve = |s: &Scenario, refine: Refine| {
        let settings = DpSettings {
            refine,
            ..DpSettings::default()
        };
        optimize_strategy_dp(s, BrakeMode::Regenerative, &settings)
    };
    let free = Scenario::default_embedded().unconstrained();
    let (grid, refined) = (solve(&free, Refine::Off), solve(&free, Refine::Auto));
    check(&free, &refined, ONE_LAP_REFERENCE_J);
    assert_eq!(grid.refined_j, None);
    let saved = refined.refined_j.expect("auto refines the free lap");
    assert!(
        (grid.summary.energy_j - refined.summary.energy_j - saved).abs() < 1e-6,
        "{saved} J reported, {} J to {} J",
        grid.summary.energy_j,
        refined.summary.energy_j
    );
    assert!(saved > 10.0, "{saved} J saved");
    let drivable = Scenario::default_embedded();
    let (off, auto, on) = (
        solve(&drivable, Refine::Off),
        solve(&drivable, Refine::Auto),
        solve(&drivable, Refine::On),
    );
    assert_eq!((auto.refined_j, auto.z), (None, off.z));
    check(&drivable, &on, f64::INFINITY);
    assert!(on.summary.energy_j <= off.summary.energy_j);
    assert!(on.refined_j.is_some_and(|j| j >= 0.0));
}

/// Independent answers: no solver in ecolap finds a legal plan more than 0.02 %
/// below the DP's, on the lap and the 7-lap race with a stop per lap, drivable
/// and unconstrained: the band GA from three seeds with the paper's budget
/// (on the lap; on the race it stays about 0.5 % above) and the GAs' local
/// search of the actions in the exact simulator, started from the DP's plan.
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn no_solver_in_ecolap_beats_the_dp_by_more_than_two_hundredths_of_a_percent() {
    use ecolap::opt::polish::ActionSearch;
    use ecolap::opt::strategy::GaGenome;
    use ecolap::sim::rules::Shortfalls;
    let brake = BrakeMode::Regenerative;
    let lap = Scenario::default_embedded();
    let race = common::race(7, &[1200.0]);
    let (lap_seeds, race_seeds): (&[u64], &[u64]) = (&[1, 2, 3], &[]);
    for (name, s, ga_seeds) in [
        ("lap", lap.clone(), lap_seeds),
        ("free lap", lap.unconstrained(), lap_seeds),
        ("race", race.clone(), race_seeds),
        ("free race", race.unconstrained(), race_seeds),
    ] {
        let dp = optimize_strategy_dp(&s, brake, &DpSettings::default());
        check(&s, &dp, f64::INFINITY);
        let course = Course::new(&s);
        let (z, _, _) = ActionSearch::new(&s, &course, brake).polish(dp.z.clone(), 12_000, None);
        let polished = simulate_lap(&s, &course, &z, brake, None);
        assert!(Shortfalls::of(&s.planning(), &polished).is_legal());
        let mut others = vec![("local search", polished.energy_j)];
        for &seed in ga_seeds {
            let settings = GaGenome::Bands.settings(&s, 580, 100, seed);
            let ga = GaGenome::Bands.optimize(&s, brake, &settings, None, |_| {});
            assert!(ga.feasible);
            others.push(("band GA", ga.summary.energy_j));
        }
        for (solver, energy_j) in others {
            eprintln!(
                "{name}: DP {:.1} J, {solver} {energy_j:.1} J",
                dp.summary.energy_j
            );
            assert!(
                dp.summary.energy_j <= energy_j * 1.0002,
                "{name}: {solver} {energy_j:.1} J, DP {:.1} J",
                dp.summary.energy_j
            );
        }
    }
}
