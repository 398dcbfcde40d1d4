//! The lap strategy optimiser: every reported strategy meets the rules and bounds,
//! regeneration helps, the optimiser and `simulate lap` agree, and an impossible
//! time limit is reported as infeasible.

use ecolap::sim::rules::Shortfalls;
use std::process::Command;

use ecolap::model::Scenario;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::opt::strategy::{GaGenome, StrategyProblem, optimize_strategy_ga, strategy_settings};
use ecolap::sim::{Action, BrakeMode, Course};

fn check_bounds(s: &Scenario, z: &[Action]) {
    assert_eq!(z.len(), 232);
    assert!(z[..4].iter().all(|&v| v == Action::Drive), "z_1..4 = 1");
    assert!(
        z[225..].iter().all(|&v| v != Action::Drive),
        "z_226..232 ∈ {{-1, 0}}"
    );
    assert!(
        z[4..225].iter().all(|&v| v != Action::Brake),
        "no braking mid-track"
    );
    assert_eq!(s.brake_zone_first_segment(), 225);
}

/// Independent answer: the race rules written out (≤ 342 s, 2312 m, ≤ 3 km/h at the line, the z
/// bounds) and regen saving energy.
#[test]
fn ga_strategies_meet_the_rules_and_regen_saves_energy() {
    let s = Scenario::default_embedded();
    let settings = strategy_settings(120, 25, 5, 232);
    let with = optimize_strategy_ga(&s, BrakeMode::Regenerative, &settings, None, |_| {});
    let without = optimize_strategy_ga(&s, BrakeMode::Hydraulic, &settings, None, |_| {});
    for o in [&with, &without] {
        assert!(o.feasible);
        let v = Shortfalls::of(&s, &o.summary);
        assert!(v.is_legal(), "{v:?}");
        assert!(o.summary.lap_time_s <= 342.0);
        // A stop that starts at the hand-over speed (3 km/h) at the line rolls on for
        // v²/2a behind it: the car crossed the line slowly enough.
        let v_h = s.vehicle.brake_handover_speed_mps();
        let roll_m = v_h * v_h / (2.0 * s.vehicle.hydraulic_decel_mps2);
        assert!(
            o.summary.distance_m >= 2309.0 && o.summary.distance_m <= 2312.0 + roll_m,
            "{}",
            o.summary.distance_m
        );
        assert!(o.summary.final_speed_mps <= 3.0 / 3.6 + 1e-9);
        check_bounds(&s, &o.z);
        assert!(
            o.history.windows(2).all(|w| w[1] <= w[0]),
            "elitism: the best never gets worse"
        );
    }
    assert!(
        with.summary.energy_j <= without.summary.energy_j,
        "{} vs {}",
        with.summary.energy_j,
        without.summary.energy_j
    );
    assert!(with.summary.recovered_energy_j > 0.0 && without.summary.recovered_energy_j == 0.0);
}

/// Self-consistency: the optimiser's cost of a plan against `simulate lap`'s (two paths agree).
#[test]
fn hand_made_strategy_costs_the_same_in_the_optimiser_and_in_simulate_lap() {
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    // Drive 300 m, then alternate 60 m coast / 40 m drive, brake in the last 30 m.
    let mut z: Vec<i8> = (0..232)
        .map(|i| {
            if i < 30 {
                1
            } else if (i / 5) % 2 == 0 {
                0
            } else {
                1
            }
        })
        .collect();
    z[225..229].fill(0);
    z[229..].fill(-1);
    let problem = StrategyProblem::new(&s, &course, BrakeMode::Regenerative);
    let genome: Vec<f64> = z.iter().map(|&v| v as f64).collect();
    let inside = problem.run(&genome);
    let dir = std::env::temp_dir().join(format!("ecolap-strategy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("hand.json");
    std::fs::write(&path, serde_json::json!({ "z": z }).to_string()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "simulate",
            "lap",
            "--json",
            "--strategy",
            path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["energy_j"].as_f64().unwrap(), inside.energy_j);
    assert_eq!(v["lap_time_s"].as_f64().unwrap(), inside.lap_time_s);
}

/// Independent answer: 2312 m in 150 s is beyond the car, so the CLI reports it infeasible.
#[test]
fn impossible_time_limit_is_reported_infeasible() {
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "optimize",
            "strategy",
            "--lap-time-s",
            "150",
            "--population",
            "40",
            "--generations",
            "5",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("infeasible") && err.contains("150"), "{err}");
    assert!(
        out.stdout.is_empty(),
        "no number is printed for an infeasible problem"
    );
}

/// Self-consistency: a round trip: the saved plan's energy in `simulate lap` vs the optimiser's.
#[test]
fn saved_strategy_loads_into_simulate_lap() {
    let dir = std::env::temp_dir().join(format!("ecolap-strategy-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("best.json");
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "optimize",
            "strategy",
            "--population",
            "60",
            "--generations",
            "5",
            "--json",
            "--save",
            path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let opt: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for f in [
        "energy_j",
        "drive_energy_j",
        "recovered_energy_j",
        "lap_time_s",
        "distance_m",
        "final_speed_kmh",
        "brake_start_m",
        "brake_start_speed_kmh",
        "elapsed_s",
    ] {
        assert!(opt[f].is_f64(), "{f}");
    }
    assert_eq!(opt["z"].as_array().unwrap().len(), 232);
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "simulate",
            "lap",
            "--json",
            "--strategy",
            path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let sim: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(sim["energy_j"], opt["energy_j"]);
    assert_eq!(sim["feasible"], true);
}

/// Independent answer: the z bounds, regen saving energy; self-consistency: DP ≤ GA and the re-run.
#[test]
fn dp_meets_the_rules_beats_the_ga_and_regen_helps() {
    let s = Scenario::default_embedded();
    let dp = DpSettings::default();
    let with = optimize_strategy_dp(&s, BrakeMode::Regenerative, &dp);
    let without = optimize_strategy_dp(&s, BrakeMode::Hydraulic, &dp);
    for o in [&with, &without] {
        assert!(o.feasible);
        assert!(Shortfalls::of(&s, &o.summary).is_legal(), "{:?}", o.summary);
        check_bounds(&s, &o.z);
        assert!(o.lambda_j_per_s > 0.0, "the 342 s limit binds");
    }
    assert!(with.summary.energy_j <= without.summary.energy_j);
    let ga = optimize_strategy_ga(
        &s,
        BrakeMode::Regenerative,
        &strategy_settings(120, 25, 5, 232),
        None,
        |_| {},
    );
    assert!(
        with.summary.energy_j <= ga.summary.energy_j,
        "DP {} vs GA {}",
        with.summary.energy_j,
        ga.summary.energy_j
    );
    // The DP's strategy is a real lap: re-running it through the CLI's loader gives the same energy.
    let again =
        ecolap::sim::simulate_lap(&s, &Course::new(&s), &with.z, BrakeMode::Regenerative, None);
    assert_eq!(again.energy_j, with.summary.energy_j);
}

/// Independent answer: 2312 m in 150 s is beyond the car; the DP and the CLI report it infeasible.
#[test]
fn dp_reports_an_impossible_time_limit_as_infeasible() {
    let mut s = Scenario::default_embedded();
    s.limits.lap_time_max_s = 150.0;
    let o = optimize_strategy_dp(
        &s,
        BrakeMode::Regenerative,
        &DpSettings {
            speed_step_mps: 0.05,
            ..DpSettings::default()
        },
    );
    assert!(!o.feasible);
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args([
            "optimize",
            "strategy",
            "--method",
            "dp",
            "--lap-time-s",
            "150",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("infeasible"));
}

/// Independent answer: each solver gives a plan in the z bounds, reports progress, obeys cancel.
#[test]
fn every_solver_goes_through_one_seam_with_an_observer_and_a_cancel_flag() {
    use ecolap::opt::ga::Progress;
    use ecolap::opt::solver::{Control, DpSolver, GaSolver, PulseAndGlideSolver, StrategySolver};
    use std::sync::atomic::AtomicBool;
    let s = Scenario::default_embedded();
    let brake = BrakeMode::Regenerative;
    let coarse = DpSettings {
        speed_step_mps: 0.05,
        ..DpSettings::default()
    };
    let solvers: Vec<Box<dyn StrategySolver>> = vec![
        Box::new(PulseAndGlideSolver),
        Box::new(DpSolver(coarse)),
        Box::new(GaSolver {
            genome: GaGenome::Plain,
            settings: strategy_settings(40, 5, 1, 232),
        }),
        Box::new(GaSolver::new(GaGenome::Bands, &s, 40, 5, 1)),
    ];
    for solver in &solvers {
        let mut seen = 0;
        let mut observe = |_: &Progress| seen += 1;
        let o = solver
            .solve(&s, brake, &mut Control::new(None, &mut observe))
            .expect("not cancelled");
        assert!(o.feasible, "{}", solver.name());
        assert!(
            Shortfalls::of(&s, &o.summary).is_legal(),
            "{}",
            solver.name()
        );
        check_bounds(&s, &o.z);
        assert!(seen > 0, "{} told the observer nothing", solver.name());
        let cancel = AtomicBool::new(true);
        let mut quiet = |_: &Progress| {};
        assert!(
            solver
                .solve(&s, brake, &mut Control::new(Some(&cancel), &mut quiet))
                .is_none(),
            "{} ignored the cancel flag",
            solver.name()
        );
    }
}

/// Independent answer, the drivability rule written out: with a minimum action
/// of 30 m (3 segments), a mutation moves whole runs, so every child of a
/// drivable parent has no free run shorter than 3 segments, and some differ from
/// it; on the paper's problem (no minimum) the GA's own per-gene mutation is
/// left to act, and the child is not touched.
#[test]
fn a_mutation_under_drivability_keeps_every_run_drivable() {
    use ecolap::opt::ga::Problem;
    use ecolap::sim::drivable;
    use rand::SeedableRng;
    let s = Scenario::default_embedded();
    let course = Course::new(&s);
    let problem = StrategyProblem::new(&s, &course, BrakeMode::Regenerative);
    let rules = s.segment_rules();
    let genome = |z: &[Action]| -> Vec<f64> { z.iter().map(|a| f64::from(a.z())).collect() };
    let start = ecolap::opt::heuristic::best_pulse_and_glide(&s, &course, BrakeMode::Regenerative);
    let parent = genome(start.actions());
    let mut changed = 0;
    for seed in 0..20 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut child = vec![9.0; parent.len()];
        assert!(problem.mutate(&parent, &mut child, &mut rng), "seed {seed}");
        let z: Vec<Action> = child
            .iter()
            .map(|&g| Action::from_z(g as i8).unwrap())
            .collect();
        for r in drivable::runs(&rules, &z).iter().filter(|r| r.free) {
            assert!(
                r.segments() >= 3,
                "seed {seed}: a free run of {} segments at {}",
                r.segments(),
                r.first_segment
            );
        }
        changed += usize::from(child != parent);
    }
    assert!(
        changed >= 10,
        "{changed} of 20 children differ from their parent"
    );

    let mut paper = s.clone();
    paper.drivability.min_action_m = 0.0;
    let problem = StrategyProblem::new(&paper, &course, BrakeMode::Regenerative);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut child = vec![9.0; parent.len()];
    assert!(!problem.mutate(&parent, &mut child, &mut rng));
    assert!(child.iter().all(|&g| g == 9.0));
}
