//! One definition of a legal strategy: hand-made strategies that each break a rule
//! are judged the same way by `simulate lap --json` (its `violations`) and by the
//! app's state, and each names the rule it broke with its numbers.

use std::process::Command;

use ecolap::model::{Race, Scenario};
use ecolap::sim::{Action, BrakeMode, Course, Verdict, simulate_lap, verdict};

mod common;

/// The stop line used by the race cases, m, and the segments of its braking zone.
const STOP_M: f64 = 1200.0;
const STOP_ZONE: std::ops::RangeInclusive<usize> = 113..=119;

/// The best pulse-and-glide strategy without the race-time limit of the case.
fn pulse_and_glide(s: &Scenario) -> Vec<Action> {
    let mut usual = s.clone();
    usual.race.time_max_s = None;
    common::pulse_and_glide(&usual)
}

/// A hand-made case: the scenario's race options on the command line, and the
/// strategy.
struct Case {
    name: &'static str,
    args: Vec<String>,
    scenario: Scenario,
    z: Vec<Action>,
}

/// A race-time limit loose enough that the cases below break only the rule they
/// are made to break (braking mid-lap or stopping early also costs time), s.
const LOOSE_LIMIT_S: f64 = 420.0;

fn lap() -> Scenario {
    let mut s = Scenario::default_embedded();
    s.race.time_max_s = Some(LOOSE_LIMIT_S);
    s
}

fn with_stop() -> Scenario {
    let mut s = Scenario::default_embedded();
    s.race = Race {
        stops_m: vec![STOP_M],
        time_max_s: Some(LOOSE_LIMIT_S),
        ..Race::default()
    };
    s
}

/// The command-line options of [`lap`] and [`with_stop`].
fn loose() -> Vec<String> {
    vec!["--race-time-s".into(), LOOSE_LIMIT_S.to_string()]
}

fn run_verdict(s: &Scenario, z: &[Action]) -> Verdict {
    let r = simulate_lap(s, &Course::new(s), z, BrakeMode::Regenerative, None);
    verdict(s, z, &r)
}

/// The pulse-and-glide race strategy with the stop's zone and the approach to it
/// changed, searched until the stop breaks `rule` (the zone's 2⁷ coast/brake
/// sequences, after driving or coasting the last 0–40 segments before it).
fn stop_case(rule: &str) -> Vec<Action> {
    let s = with_stop();
    let base = pulse_and_glide(&s);
    let zone = STOP_ZONE.count();
    for approach in 0..40 {
        for drive in [true, false] {
            for mask in 0..1u32 << zone {
                let mut z = base.clone();
                let first = *STOP_ZONE.start();
                let a = if drive { Action::Drive } else { Action::Coast };
                z[first - approach..first].fill(a);
                for (j, k) in STOP_ZONE.enumerate() {
                    z[k] = if (mask >> j) & 1 == 1 {
                        Action::Brake
                    } else {
                        Action::Coast
                    };
                }
                if run_verdict(&s, &z).rules() == [rule] {
                    return z;
                }
            }
        }
    }
    panic!("no strategy found that breaks only {rule}");
}

fn cases() -> Vec<Case> {
    let stop_args = || [loose(), vec!["--stops-m".to_string(), STOP_M.to_string()]].concat();
    let mut out = Vec::new();

    let mut z = pulse_and_glide(&lap());
    z[100] = Action::Brake;
    out.push(Case {
        name: "mid-lap brake",
        args: loose(),
        scenario: lap(),
        z,
    });

    let mut z = pulse_and_glide(&lap());
    z[1] = Action::Coast;
    out.push(Case {
        name: "coasting in the start drive-off",
        args: loose(),
        scenario: lap(),
        z,
    });

    let mut z = pulse_and_glide(&lap());
    z[225..].fill(Action::Coast);
    z[200..225].fill(Action::Drive);
    out.push(Case {
        name: "too fast at the finish line",
        args: loose(),
        scenario: lap(),
        z,
    });

    let mut z = pulse_and_glide(&lap());
    z[225..].fill(Action::Brake);
    out.push(Case {
        name: "at rest short of the finish",
        args: loose(),
        scenario: lap(),
        z,
    });

    let mut slow = lap();
    slow.race.time_max_s = Some(300.0);
    out.push(Case {
        name: "too slow",
        args: vec!["--race-time-s".into(), "300".into()],
        z: pulse_and_glide(&lap()),
        scenario: slow,
    });

    for (name, rule) in [
        ("stop missed", "stop_missed"),
        ("short of the stop box", "stop_short_of_box"),
        ("rolling past the stop line", "stop_past_line"),
    ] {
        out.push(Case {
            name,
            args: stop_args(),
            scenario: with_stop(),
            z: stop_case(rule),
        });
    }
    out
}

/// The rule names and the verdict that `simulate lap --json` gives for a case.
fn cli_verdict(case: &Case, dir: &std::path::Path, i: usize) -> (bool, Vec<String>) {
    let path = common::strategy_file(dir, &format!("case{i}.json"), &case.z);
    let out = Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args(["simulate", "lap", "--json", "--strategy"])
        .arg(&path)
        .args(&case.args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        case.name,
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rules = v["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["rule"].as_str().unwrap().to_string())
        .collect();
    (v["feasible"].as_bool().unwrap(), rules)
}

#[test]
fn each_hand_made_strategy_names_its_broken_rule_in_the_cli() {
    let dir = std::env::temp_dir().join(format!("ecolap-rules-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let expected = [
        "segment_action",
        "segment_action",
        "too_fast_at_finish",
        "short_of_finish",
        "time_over",
        "stop_missed",
        "stop_short_of_box",
        "stop_past_line",
    ];
    for (i, (case, want)) in cases().iter().zip(expected).enumerate() {
        let lib = run_verdict(&case.scenario, &case.z);
        assert_eq!(lib.rules(), [want], "{}: {:?}", case.name, lib.violations);
        let (feasible, rules) = cli_verdict(case, &dir, i);
        assert!(!feasible, "{}", case.name);
        assert_eq!(rules, [want], "{}", case.name);
    }
    // The unchanged pulse-and-glide strategies are legal: no violations at all.
    for s in [lap(), with_stop()] {
        let z = pulse_and_glide(&s);
        assert!(run_verdict(&s, &z).is_legal());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn violations_carry_their_numbers_in_their_own_units() {
    let s = lap();
    let mut z = pulse_and_glide(&s);
    z[225..].fill(Action::Coast);
    z[200..225].fill(Action::Drive);
    let v = run_verdict(&s, &z);
    let json = serde_json::to_value(&v).unwrap();
    let fast = &json[0];
    assert_eq!(fast["rule"], "too_fast_at_finish");
    assert!(fast["speed_kmh"].as_f64().unwrap() > fast["limit_kmh"].as_f64().unwrap());
    assert_eq!(fast["limit_kmh"], s.vehicle.brake_handover_speed_kmh);
    let text = v.violations[0].to_string();
    assert!(text.contains("km/h against"), "{text}");

    // At rest short of the finish: the distance the rules require is the race's
    // length less the tolerance window, and the shortfall is what is left of it.
    let mut z = pulse_and_glide(&s);
    z[225..].fill(Action::Brake);
    let short = serde_json::to_value(run_verdict(&s, &z)).unwrap();
    let short = &short[0];
    assert_eq!(short["rule"], "short_of_finish");
    let required_m = s.race_length_m() - s.limits.distance_tolerance_m;
    assert_eq!(short["required_m"], required_m);
    let (driven_m, short_m) = (
        short["distance_m"].as_f64().unwrap(),
        short["short_m"].as_f64().unwrap(),
    );
    assert!(
        short_m > 0.0 && (driven_m + short_m - required_m).abs() < 1e-9,
        "{short}"
    );

    // Reaching the line at 1.8 km/h, under the hand-over speed, is past the
    // finish by the friction brake's v²/2a, and only that; at rest 0.3 m past the
    // line is past it by 0.3 m.
    let z = pulse_and_glide(&s);
    let legal = simulate_lap(&s, &Course::new(&s), &z, BrakeMode::Regenerative, None);
    let line_m = s.race_length_m();
    let a = s.vehicle.hydraulic_decel_mps2;
    for (end, distance_m, speed_mps, past_m) in [
        (ecolap::sim::LapEnd::Finished, line_m, 0.5, 0.25 / (2.0 * a)),
        (ecolap::sim::LapEnd::Stopped, line_m + 0.3, 0.0, 0.3),
    ] {
        let mut run = legal.clone();
        (run.end, run.distance_m, run.final_speed_mps) = (end, distance_m, speed_mps);
        let v = serde_json::to_value(verdict(&s, &z, &run)).unwrap();
        assert_eq!(v.as_array().unwrap().len(), 1, "{v}");
        assert_eq!(v[0]["rule"], "past_finish", "{v}");
        assert_eq!(v[0]["line_m"], line_m);
        assert!(
            (v[0]["past_m"].as_f64().unwrap() - past_m).abs() < 1e-9,
            "{v}"
        );
        assert!(
            (v[0]["distance_m"].as_f64().unwrap() - (line_m + past_m)).abs() < 1e-9,
            "{v}"
        );
    }

    let missed = run_verdict(&with_stop(), &stop_case("stop_missed"));
    let j = serde_json::to_value(&missed).unwrap();
    assert_eq!(j[0]["stop"], 1);
    assert_eq!(j[0]["lap"], 1);
    assert_eq!(j[0]["line_m"], STOP_M);
    assert!(
        missed.violations[0]
            .to_string()
            .starts_with("stop 1 (lap 1, 1200 m) missed")
    );
}

#[cfg(feature = "gui")]
#[test]
fn the_app_state_gives_the_same_verdict_as_the_cli() {
    use ecolap::session::state::{Results, Settings};
    let dir = std::env::temp_dir().join(format!("ecolap-rules-app-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (i, case) in cases().iter().enumerate() {
        let settings = Settings {
            strategy: case.z.clone(),
            ..Settings::default()
        };
        let results = Results::compute(&settings, &case.scenario, None);
        let (feasible, rules) = cli_verdict(case, &dir, i);
        assert_eq!(results.verdict.is_legal(), feasible, "{}", case.name);
        let app_rules: Vec<String> = results
            .verdict
            .rules()
            .iter()
            .map(|r| r.to_string())
            .collect();
        assert_eq!(app_rules, rules, "{}", case.name);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The finish as the paper states it: the distance driven lies within
/// the 3 m *short of* the race length, never past it. A stop that rolls past the
/// line breaks the rule by the metres past it, and so does reaching the line still
/// moving (it rolls on by v²/2a on the friction brake); every optimiser's plan,
/// with regen and without, ends inside the window.
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn no_run_may_come_to_rest_past_the_finish_line() {
    use ecolap::sim::LapEnd;
    use ecolap::sim::rules::past_finish_m;
    let s = lap();
    let line = s.race_length_m();
    let a = s.vehicle.hydraulic_decel_mps2;
    assert_eq!(past_finish_m(&s, LapEnd::Stopped, line - 1.0, 0.0), 0.0);
    assert_eq!(past_finish_m(&s, LapEnd::Stopped, line, 0.0), 0.0);
    assert!((past_finish_m(&s, LapEnd::Stopped, line + 0.3, 0.0) - 0.3).abs() < 1e-12);
    let v = 0.8;
    assert!((past_finish_m(&s, LapEnd::Finished, line, v) - v * v / (2.0 * a)).abs() < 1e-12);
    assert_eq!(past_finish_m(&s, LapEnd::Finished, line, 0.0), 0.0);
    for method in ["ga", "dp"] {
        for regen in ["on", "off"] {
            let r = common::json(&[
                "optimize", "strategy", "--method", method, "--regen", regen, "--json",
            ]);
            let d = r["distance_m"].as_f64().unwrap();
            assert!(
                d <= line + 1e-9 && d >= line - s.limits.distance_tolerance_m,
                "{method}, regen {regen}: ends at {d} m"
            );
            assert!(r["violations"].as_array().unwrap().is_empty(), "{r}");
        }
    }
}

/// Independent answer: the penalty is the rules' weights times each shortfall in
/// its own unit, and the weights add (written out from `sim/rules.rs`'s
/// constants: 10⁴ J per s over, per m short or past, per km/h too fast; 10⁶ J
/// per missed stop).
#[test]
fn the_penalty_weighs_each_shortfall_by_its_rate() {
    use ecolap::sim::rules::Shortfalls;
    let none = Shortfalls::default();
    assert_eq!(none.penalty_j(), 0.0);
    let late = Shortfalls {
        time_over_s: 2.5,
        ..none
    };
    assert_eq!(late.penalty_j(), 2.5e4);
    let short = Shortfalls {
        distance_short_m: 3.0,
        final_speed_over_kmh: 1.5,
        ..none
    };
    assert_eq!(short.penalty_j(), 3.0e4 + 1.5e4);
    let off_the_lines = Shortfalls {
        distance_short_m: 1.0,
        distance_past_m: 2.0,
        stop_outside_m: 4.0,
        stop_missed_speed_kmh: 0.5,
        ..none
    };
    assert_eq!(off_the_lines.penalty_j(), 7.0e4 + 0.5e4);
    let missed = Shortfalls {
        stops_missing: 2,
        time_over_s: 1.0,
        ..none
    };
    assert_eq!(missed.penalty_j(), 2.0e6 + 1.0e4);
}

#[test]
fn a_finish_faster_than_the_hand_over_speed_costs_its_rate_per_kmh_over() {
    use ecolap::sim::LapState;
    use ecolap::sim::rules::{PENALTY_J_PER_KMH, PENALTY_J_PER_M, finish_penalty_j, past_finish_m};
    let s = lap();
    let handover_kmh = s.vehicle.brake_handover_speed_kmh;
    for over_kmh in [0.0, 0.5, 4.0, 12.0] {
        let speed_mps = (handover_kmh + over_kmh) / 3.6;
        let st = LapState::moving(speed_mps, s.race_length_m());
        let past_m = past_finish_m(
            &s,
            ecolap::sim::LapEnd::Finished,
            s.race_length_m(),
            speed_mps,
        );
        let want_j = PENALTY_J_PER_M * past_m + PENALTY_J_PER_KMH * over_kmh;
        let got_j = finish_penalty_j(&s, &st, false);
        assert!(
            (got_j - want_j).abs() < 1e-6 * want_j.max(1.0),
            "{over_kmh} km/h over: {got_j} J, want {want_j} J"
        );
    }
}
