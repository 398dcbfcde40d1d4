//! The plan as a driver drives it (`ecolap robustness`): exact at zero spread, the
//! driver's switches where the model puts them, the same for any thread count, and
//! bad input refused before anything is written.

mod common;

use ecolap::model::{Action, Scenario};
use ecolap::sim::robustness::{Spreads, drive_plan};
use ecolap::sim::{BrakeMode, Course, simulate_lap};

/// A pulse-and-glide race of 2 laps with a stop: speed cues, track cues, a stop
/// and the finish all in one plan.
fn race_plan() -> (Scenario, Vec<Action>) {
    let s = common::race(2, &[1200.0]);
    let z = common::pulse_and_glide(&s);
    (s, z)
}

#[test]
fn with_every_spread_at_zero_every_run_is_the_plan_to_the_bit() {
    for (s, z) in [race_plan(), {
        let s = Scenario::default_embedded();
        let z = common::pulse_and_glide(&s);
        (s, z)
    }] {
        let nominal = simulate_lap(&s, &Course::new(&s), &z, BrakeMode::Regenerative, None);
        let r = drive_plan(&s, BrakeMode::Regenerative, &z, &Spreads::ZERO, 40, 7).unwrap();
        assert_eq!(r.runs, 40);
        for d in &r.driven {
            assert_eq!(d.energy_j, nominal.energy_j);
            assert_eq!(d.time_s, nominal.lap_time_s);
        }
        assert!(r.energy_j.sd < 1e-6 && r.time_s.sd < 1e-9);
        assert_eq!(r.p_on_time, 1.0);
    }
}

/// On a flat straight a drive-off ended by the speedometer `reaction_s` late runs
/// on for the distance covered meanwhile: a reaction that covers exactly one 10 m
/// segment at the cue's speed drives as the plan with the drive one segment
/// longer, to the bit.
#[test]
fn a_late_switch_on_a_flat_straight_is_the_plan_shifted_by_the_distance_covered() {
    use ecolap::model::SegmentRule;
    let mut s = Scenario::default_embedded();
    s.track = common::straight_track(1500, 0.0);
    s.drivability = ecolap::model::Drivability::NONE;
    s.limits.lap_time_max_s = 400.0;
    let rules = s.segment_rules();
    // Drive off and on for 300 m, coast to the braking zone, brake there.
    let z: Vec<Action> = rules
        .iter()
        .enumerate()
        .map(|(k, r)| match r {
            SegmentRule::BrakeZone => Action::Brake,
            _ if k < 30 => Action::Drive,
            _ => Action::Coast,
        })
        .collect();
    assert_eq!(rules[30], SegmentRule::Free);
    let course = Course::new(&s);
    let mut trace = Vec::new();
    simulate_lap(&s, &course, &z, BrakeMode::Regenerative, Some(&mut trace));
    let switch_m = course.s_m[course.segment_first_step[30]];
    let v = trace
        .iter()
        .find(|p| (p.s_m - switch_m).abs() < 1e-6)
        .unwrap()
        .speed_mps;
    let spreads = Spreads {
        reaction_s: 10.0 / v,
        ..Spreads::ZERO
    };
    let r = drive_plan(&s, BrakeMode::Regenerative, &z, &spreads, 3, 1).unwrap();
    let mut longer = z.clone();
    longer[30] = Action::Drive;
    let by_hand = simulate_lap(&s, &course, &longer, BrakeMode::Regenerative, None);
    let planned = simulate_lap(&s, &course, &z, BrakeMode::Regenerative, None);
    assert!(by_hand.energy_j > planned.energy_j + 10.0);
    for d in &r.driven {
        assert_eq!(d.energy_j, by_hand.energy_j);
        assert_eq!(d.time_s, by_hand.lap_time_s);
    }
}

#[test]
fn the_result_is_the_same_for_any_thread_count() {
    let (s, z) = race_plan();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                drive_plan(&s, BrakeMode::Regenerative, &z, &Spreads::DEFAULT, 600, 3).unwrap()
            })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    assert!(one.energy_j.sd > 0.0, "the default spreads spread the runs");
    let other_seed =
        drive_plan(&s, BrakeMode::Regenerative, &z, &Spreads::DEFAULT, 600, 4).unwrap();
    assert_ne!(one.energy_j.mean, other_seed.energy_j.mean);
}

#[test]
fn the_command_reports_its_distributions_and_writes_its_histograms() {
    let dir = common::tmp_dir("robustness");
    let plot = dir.join("hist.png");
    let j = common::json(&[
        "robustness",
        "--runs",
        "500",
        "--plot",
        plot.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(j["runs"], 500);
    for key in ["energy_j", "time_s"] {
        for stat in ["mean", "sd", "p5", "p50", "p95"] {
            assert!(j[key][stat].as_f64().unwrap().is_finite(), "{key}.{stat}");
        }
        assert!(j[key]["p5"].as_f64() <= j[key]["p95"].as_f64());
    }
    for key in ["p_on_time", "p_legal", "elapsed_s", "nominal_energy_j"] {
        assert!(j[key].as_f64().is_some(), "{key}");
    }
    assert!(j["broken"].is_array());
    // Two histograms, one above the other, each with its line drawn.
    let img = image::open(&plot).unwrap().to_rgb8();
    let half = img.height() / 2;
    let line = |rows: std::ops::Range<u32>| {
        rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == [200, 90, 0])
            .count()
    };
    assert!(line(0..half) > 100 && line(half..img.height()) > 100);
}

#[test]
fn bad_spreads_runs_and_plans_are_refused_by_name_and_nothing_is_written() {
    let dir = common::tmp_dir("robustness-bad");
    let plot = dir.join("never.png");
    let p = plot.to_str().unwrap();
    for (args, option) in [
        (vec!["--switch-sd-m", "-1"], "--switch-sd-m"),
        (vec!["--reaction-s=-0.5"], "--reaction-s"),
        (vec!["--speed-sd-kmh", "NaN"], "--speed-sd-kmh"),
        (vec!["--wind-sd-mps", "inf"], "--wind-sd-mps"),
        (vec!["--resistance-sd", "2"], "--resistance-sd"),
        (vec!["--runs", "0"], "--runs"),
    ] {
        let mut all = vec!["robustness", "--plot", p];
        all.extend(args);
        let err = common::fails(&all);
        assert!(err.contains(option), "{all:?}: {err}");
        assert!(!plot.exists(), "{all:?} wrote the plot");
    }
    // A plan for another track (a different number of segments).
    let short = common::strategy_file(&dir, "short.json", &[Action::Drive; 12]);
    let err = common::fails(&[
        "robustness",
        "--strategy",
        short.to_str().unwrap(),
        "--plot",
        p,
    ]);
    assert!(
        err.contains("--strategy") && err.contains("12 values"),
        "{err}"
    );
    assert!(!plot.exists());
}

#[test]
fn a_margin_chosen_by_risk_reaches_the_probability_on_its_seed_and_says_its_cost() {
    let j = common::json(&[
        "optimize",
        "strategy",
        "--on-time-probability",
        "0.8",
        "--risk-runs",
        "300",
        "--json",
    ]);
    let p = j["p_on_time_choosing"].as_f64().unwrap();
    assert!(
        p >= 0.8,
        "the chosen margin reaches P on the seed it was chosen on: {p}"
    );
    assert_eq!(
        j["report_seed"].as_u64(),
        Some(j["choose_seed"].as_u64().unwrap() + 1)
    );
    let margin = j["margin_s"].as_f64().unwrap();
    let tried = j["tried"].as_array().unwrap();
    // Every margin tried below the chosen one fell short of P.
    for t in tried {
        if t["margin_s"].as_f64().unwrap() < margin {
            assert!(t["p_on_time"].as_f64().unwrap() < 0.8, "{t}");
        }
    }
    let cost = j["cost_j"].as_f64().unwrap();
    assert!(
        cost >= 0.0,
        "a margin never makes the optimum cheaper: {cost}"
    );
    assert!(
        (j["energy_j"].as_f64().unwrap() - j["nominal_optimum_j"].as_f64().unwrap() - cost).abs()
            < 1e-6
    );
    let err = common::fails(&["optimize", "strategy", "--on-time-probability", "1.5"]);
    assert!(err.contains("--on-time-probability"), "{err}");
}
