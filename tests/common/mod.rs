//! Helpers shared by the integration tests: run the `ecolap` binary, read its JSON,
//! expect a clean failure, make a scratch directory, build a race scenario.
//! Each test file includes this with `mod common;` and uses what it needs.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

use ecolap::model::{Action, Race, Scenario};
use ecolap::opt::heuristic::best_pulse_and_glide;
use ecolap::sim::{BrakeMode, Course};

/// Runs the binary with `args`.
pub fn ecolap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ecolap"))
        .args(args)
        .output()
        .expect("run ecolap")
}

/// Runs a command that must succeed and print JSON; returns it.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = ecolap(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Runs a command that must fail without a panic; returns its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = ecolap(args);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err
}

/// A fresh scratch directory for one test (unique per process and name).
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ecolap-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a strategy file `{"z": [...]}` and returns its path.
pub fn strategy_file(dir: &std::path::Path, name: &str, z: &[Action]) -> PathBuf {
    let path = dir.join(name);
    let z: Vec<i8> = z.iter().map(|a| a.z()).collect();
    std::fs::write(&path, serde_json::json!({ "z": z }).to_string()).unwrap();
    path
}

/// The embedded scenario with a race of `laps` laps and stop lines at `stops_m`.
pub fn race(laps: usize, stops_m: &[f64]) -> Scenario {
    let mut s = Scenario::default_embedded();
    s.race = Race {
        laps,
        stops_m: stops_m.to_vec(),
        ..Race::default()
    };
    s.race
        .validate(s.track.length_m(), s.track.closed, &s.limits)
        .expect("valid race");
    s
}

/// The best pulse-and-glide strategy for a scenario, with regeneration.
pub fn pulse_and_glide(s: &Scenario) -> Vec<Action> {
    best_pulse_and_glide(s, &Course::new(s), BrakeMode::Regenerative).into_actions()
}

/// The simulator's trace as CSV rows written by `row(time, speed, distance, power)`
/// at `hz` (and at the finish), with its header.
pub fn log_csv(
    s: &Scenario,
    z: &[Action],
    hz: f64,
    mut row: impl FnMut(f64, f64, f64, f64) -> String,
) -> (String, Vec<ecolap::sim::TracePoint>) {
    let mut tr = Vec::new();
    ecolap::sim::simulate_lap(
        s,
        &Course::new(s),
        z,
        BrakeMode::Regenerative,
        Some(&mut tr),
    );
    let mut csv = String::new();
    let end = tr.last().unwrap().t_s;
    let mut t = 0.0;
    while t < end {
        let i = tr.partition_point(|p| p.t_s < t).min(tr.len() - 1);
        let (a, b) = (tr[i.saturating_sub(1)], tr[i]);
        let f = if b.t_s > a.t_s {
            (t - a.t_s) / (b.t_s - a.t_s)
        } else {
            0.0
        };
        let mix = |x: f64, y: f64| x + (y - x) * f;
        csv.push_str(&row(
            t,
            mix(a.speed_mps, b.speed_mps),
            mix(a.s_m, b.s_m),
            b.electric_power_w,
        ));
        t += 1.0 / hz;
    }
    let p = tr.last().unwrap();
    csv.push_str(&row(end, p.speed_mps, p.s_m, 0.0));
    let header = "time_s,speed_mps,distance_m,power_w\n";
    (format!("{header}{csv}"), tr)
}

/// A straight of `length_m` metres at constant `grade` (dh/ds), sampled every
/// metre, heading east, 10 m wide (for physics checks on a known road).
pub fn straight_track(length_m: usize, grade: f64) -> ecolap::model::Track {
    let points = (0..=length_m)
        .map(|i| ecolap::model::track::TrackPoint {
            s_m: i as f64,
            x_m: i as f64,
            y_m: 0.0,
            elevation_m: grade * i as f64,
            heading_rad: 0.0,
            curvature_1pm: 0.0,
            grade,
            width_m: 10.0,
        })
        .collect();
    ecolap::model::Track {
        name: "straight".into(),
        closed: false,
        source: "test".into(),
        points,
        geo: None,
    }
}
