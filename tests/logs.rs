//! Logged laps: a log made by the simulator from a known strategy is
//! cut into its laps with the energy and time the simulator gave, and the driver's
//! actions replayed from it are that strategy; a plan compared with it shows where
//! the two differ.

use ecolap::fit::compare::compare;
use ecolap::fit::gps_match::place_on_track;
use ecolap::fit::log_laps::laps;
use ecolap::io::log_csv::Log;
use ecolap::model::Action;
use ecolap::sim::{BrakeMode, lap_splits};

mod common;

const BRAKE: BrakeMode = BrakeMode::Regenerative;

/// The simulator's trace of `z`, as a logger would write it at `hz`.
fn log_of(
    s: &ecolap::model::Scenario,
    z: &[Action],
    hz: f64,
) -> (Log, Vec<ecolap::sim::TracePoint>) {
    let (csv, tr) = common::log_csv(s, z, hz, |t, v, d, w| format!("{t},{v},{d},{w}\n"));
    (Log::parse("simulated.csv", &csv).unwrap(), tr)
}

#[test]
fn a_simulated_race_log_gives_back_its_laps_and_its_actions() {
    let s = common::race(2, &[1200.0]);
    let z = common::pulse_and_glide(&s);
    let (log, tr) = log_of(&s, &z, 5.0);
    let logged = laps(&log, &s.track, s.limits.distance_tolerance_m).unwrap();
    let splits = lap_splits(&tr, s.track.length_m(), 2);
    assert_eq!(logged.len(), 2);
    for (l, sp) in logged.iter().zip(&splits) {
        // 5 Hz trapezoids of a power that steps at segment ends.
        assert!(
            (l.energy_j - sp.energy_j).abs() < 0.02 * sp.energy_j,
            "lap {}: {} J logged, {} J simulated",
            l.lap,
            l.energy_j,
            sp.energy_j
        );
        assert!((l.time_s - sp.time_s).abs() < 0.5, "lap {}", l.lap);
    }
    let c = compare(&s, BRAKE, &log, &z).unwrap();
    let differ = c.actual.iter().zip(&z).filter(|(a, b)| a != b).count();
    assert!(
        differ * 50 < z.len(),
        "{differ} of {} segments replayed differently",
        z.len()
    );
    for l in &c.laps {
        assert!(
            (l.replayed_energy_j - l.planned_energy_j).abs() < 0.02 * l.planned_energy_j,
            "{l:?}"
        );
        assert!(l.speed_rms_kmh < 1.0, "{l:?}");
    }
    // Against another plan (the DP's), the differences are found and placed.
    let dp = ecolap::opt::dp::optimize_strategy_dp(&s, BRAKE, &Default::default());
    let other = compare(&s, BRAKE, &log, &dp.z).unwrap();
    for l in &other.laps {
        assert!(!l.deviations.is_empty());
        for d in &l.deviations {
            assert!(d.from_m < d.to_m && d.to_m <= s.track.length_m() + 1e-9);
            assert_ne!(d.planned, d.actual);
        }
        assert!(l.speed_rms_kmh > 0.5, "the plans differ in speed: {l:?}");
    }
}

/// A log with GPS positions only (σ 2 m in each direction, and a lateral line 1.5 m
/// right of the centreline) on the geo-referenced Assen lap: matched onto the
/// track, it gives back the same laps as the logged distance does.
#[test]
fn a_gps_only_log_is_matched_onto_the_track() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let s = common::race(2, &[1200.0]);
    let z = common::pulse_and_glide(&s);
    let proj = s
        .track
        .geo
        .as_ref()
        .expect("built-in tracks are geo-referenced")
        .projector()
        .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let noise = Normal::new(0.0, 2.0).unwrap();
    let length = s.track.length_m();
    let (csv, tr) = common::log_csv(&s, &z, 5.0, |t, v, d, w| {
        let p = s.track.sample_at(d.min(2.0 * length - 1e-6));
        // 1.5 m to the right of the direction of travel.
        let (x, y) = (
            p.x_m + 1.5 * p.heading_rad.sin() + noise.sample(&mut rng),
            p.y_m - 1.5 * p.heading_rad.cos() + noise.sample(&mut rng),
        );
        let (lat, lon) = proj.to_geographic(x, y).unwrap();
        format!("{t},{v},{lat:.8},{lon:.8},{w}\n")
    });
    let csv = csv.replacen("distance_m", "latitude_deg,longitude_deg", 1);
    let mut log = Log::parse("gps.csv", &csv).unwrap();
    let m = place_on_track(&mut log, &s.track)
        .unwrap()
        .expect("matched");
    // 1.5 m off and 2 m of noise across: √(1.5² + 2²) = 2.5 m RMS.
    assert!((m.lateral_rms_m - 2.5).abs() < 0.4, "{m:?}");
    assert!(m.along_rms_m < 3.0, "{m:?}");
    let logged = laps(&log, &s.track, s.limits.distance_tolerance_m).unwrap();
    let splits = lap_splits(&tr, length, 2);
    assert_eq!(logged.len(), 2, "{logged:?}");
    for (l, sp) in logged.iter().zip(&splits) {
        assert!(
            (l.energy_j - sp.energy_j).abs() < 0.02 * sp.energy_j,
            "{l:?} {sp:?}"
        );
        assert!((l.time_s - sp.time_s).abs() < 1.0, "{l:?} {sp:?}");
    }
    // Every matched distance within a few metres of the truth.
    for (smp, line) in log.samples.iter().zip(csv.lines().skip(1)) {
        let t: f64 = line.split(',').next().unwrap().parse().unwrap();
        let i = tr.partition_point(|p| p.t_s < t).min(tr.len() - 1);
        let err = smp.distance_m.unwrap() - tr[i].s_m;
        assert!(err.abs() < 6.0, "at {t} s: {err:.1} m off");
    }
    let c = compare(&s, BRAKE, &log, &z).unwrap();
    assert_eq!(c.laps.len(), 2);

    // A position 60 m off the road is named by its line; a track with no
    // geographic reference cannot match GPS at all.
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let k = 400;
    let f: Vec<&str> = lines[k].split(',').collect();
    let lat: f64 = f[2].parse::<f64>().unwrap() + 60.0 / 111_250.0;
    lines[k] = format!("{},{},{lat},{},{}", f[0], f[1], f[3], f[4]);
    let mut bad = Log::parse("gps.csv", &lines.join("\n")).unwrap();
    let e = place_on_track(&mut bad, &s.track).unwrap_err().to_string();
    assert!(
        e.contains("gps.csv")
            && e.contains(&format!("line {}", k + 1))
            && e.contains("off the track"),
        "{e}"
    );
    let mut local = s.track.clone();
    local.geo = None;
    let mut again = Log::parse("gps.csv", &csv).unwrap();
    let e = place_on_track(&mut again, &local).unwrap_err().to_string();
    assert!(e.contains("no geographic coordinates"), "{e}");
}

/// A 3-lap log against the default 1-lap scenario: `compare` takes every complete
/// lap of the log (the race follows it, and says so) rather than dropping laps 2
/// and 3; with `--laps 1` given, the race is the one asked for.
#[test]
fn compare_takes_every_complete_lap_of_the_log_and_says_the_race_follows_it() {
    let s = common::race(3, &[]);
    let z = common::pulse_and_glide(&s);
    let (csv, _) = common::log_csv(&s, &z, 2.0, |t, v, d, w| format!("{t},{v},{d},{w}\n"));
    let dir = common::tmp_dir("compare-laps");
    let path = dir.join("three_laps.csv");
    std::fs::write(&path, csv).unwrap();
    let p = path.to_str().unwrap();
    let j = common::json(&["compare", "--log", p, "--json"]);
    assert_eq!(j["laps"].as_array().unwrap().len(), 3, "{j}");
    assert_eq!(j["race_laps"], 3);
    assert_eq!(j["race_laps_from_log"], true);
    let text = common::ecolap(&["compare", "--log", p]);
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(
        out.contains("the race follows the log: 3 complete laps"),
        "{out}"
    );
    let one = common::json(&["compare", "--log", p, "--laps", "1", "--json"]);
    assert_eq!(one["race_laps"], 1);
    assert_eq!(one["race_laps_from_log"], false);
}

/// An odometer that reads 0.1 % long: the run seems to stop 7 m past the finish
/// line of a 3-lap race. The reading is corrected by the track's length, said so,
/// and the last lap ends where the car comes to rest, as on the true distance.
#[test]
fn an_odometer_that_reads_long_is_corrected_by_the_track_length() {
    let s = common::race(3, &[]);
    let z = common::pulse_and_glide(&s);
    let (csv, _) = common::log_csv(&s, &z, 2.0, |t, v, d, w| format!("{t},{v},{d},{w}\n"));
    let (long, _) = common::log_csv(&s, &z, 2.0, |t, v, d, w| {
        format!("{t},{v},{},{w}\n", d * 1.001)
    });
    let dir = common::tmp_dir("odometer");
    let (true_path, long_path) = (dir.join("true.csv"), dir.join("long.csv"));
    std::fs::write(&true_path, csv).unwrap();
    std::fs::write(&long_path, long).unwrap();
    let truth = common::json(&["log", "import", true_path.to_str().unwrap(), "--json"]);
    assert!(truth["odometer"].is_null(), "{}", truth["odometer"]);
    let j = common::json(&["log", "import", long_path.to_str().unwrap(), "--json"]);
    let o = &j["odometer"];
    assert!(
        (o["read_long_pct"].as_f64().unwrap() - 0.1).abs() < 0.03,
        "{o}"
    );
    assert_eq!(o["laps"], 3);
    let (a, b) = (
        j["laps"].as_array().unwrap(),
        truth["laps"].as_array().unwrap(),
    );
    assert_eq!(a.len(), 3);
    // The last lap ends at rest: at the log's last sample, as the true one does.
    assert_eq!(a[2]["end_s"], b[2]["end_s"]);
    for (x, y) in a.iter().zip(b) {
        let dt = (x["time_s"].as_f64().unwrap() - y["time_s"].as_f64().unwrap()).abs();
        assert!(dt < 0.2, "lap {}: {dt} s off", x["lap"]);
    }
    let text = common::ecolap(&["log", "import", long_path.to_str().unwrap()]);
    let said = String::from_utf8_lossy(&text.stdout).to_string();
    assert!(
        said.contains("the odometer read 0.") && said.contains("% long"),
        "{said}"
    );
}

/// A logger as a real team has it: CSV with no header, ISO-8601 timestamps,
/// 10 Hz samples with the 1 Hz GPS fix repeated, throttle in %. Read with a
/// column map (`--columns`, or the scenario's `[logger] columns`), it gives back
/// the same laps as the simulator's trace, within the GPS's resolution.
#[test]
fn a_headerless_logger_with_iso_times_and_repeated_gps_fixes_reads_with_a_column_map() {
    let s = common::race(2, &[]);
    let z = common::pulse_and_glide(&s);
    let proj = s.track.geo.as_ref().unwrap().projector().unwrap();
    let length = s.track.length_m();
    let mut fix = (0.0, 0.0);
    let mut next_fix_s = 0.0;
    let (csv, tr) = common::log_csv(&s, &z, 10.0, |t, v, d, w| {
        // The GPS gives a fix once a second; the logger repeats it between.
        if t >= next_fix_s - 1e-9 {
            let p = s.track.sample_at(d.min(2.0 * length - 1e-6));
            fix = proj.to_geographic(p.x_m, p.y_m).unwrap();
            next_fix_s += 1.0;
        }
        let ms = (t * 1000.0).round() as i64;
        let stamp = format!(
            "2026-06-12T10:{:02}:{:02}.{:03}Z",
            15 + ms / 60_000,
            (ms / 1000) % 60,
            ms % 1000
        );
        let throttle = if w > 10.0 { 100 } else { 0 };
        format!(
            "{stamp},{:.8},{:.8},{:.3},{throttle},{w:.1}\n",
            fix.0,
            fix.1,
            3.6 * v
        )
    });
    // No header: the logger writes none.
    let body: String = csv.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let dir = common::tmp_dir("team-logger");
    let path = dir.join("logger.csv");
    std::fs::write(&path, &body).unwrap();
    let map = "time=1,lat=2,lon=3,speed_kmh=4,throttle_pct=5,power_w=6";
    let j = common::json(&[
        "log",
        "import",
        path.to_str().unwrap(),
        "--columns",
        map,
        "--laps",
        "2",
        "--json",
    ]);
    let got = j["laps"].as_array().unwrap();
    assert_eq!(got.len(), 2, "{j}");
    let splits = ecolap::sim::lap_splits(&tr, length, 2);
    for (l, sp) in got.iter().zip(&splits) {
        let (t, e) = (
            l["time_s"].as_f64().unwrap(),
            l["energy_j"].as_f64().unwrap(),
        );
        assert!((t - sp.time_s).abs() < 1.5, "{l} {sp:?}");
        assert!((e - sp.energy_j).abs() < 0.02 * sp.energy_j, "{l} {sp:?}");
    }
    // One GPS fix per second, not ten.
    let fixes = j["gps"]["samples"].as_u64().unwrap() as f64;
    let duration = j["duration_s"].as_f64().unwrap();
    assert!(
        (fixes - duration).abs() < 3.0,
        "{fixes} fixes over {duration} s"
    );

    // The same map from the scenario file.
    let scenario = dir.join("team.toml");
    std::fs::write(
        &scenario,
        format!("schema_version = 1\n[race]\nlaps = 2\n[logger]\ncolumns = \"{map}\"\n"),
    )
    .unwrap();
    let k = common::json(&[
        "log",
        "import",
        path.to_str().unwrap(),
        "--scenario",
        scenario.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(k["laps"], j["laps"]);
    // `scenario save` from that scenario keeps its logger's map.
    let saved = dir.join("team_saved.toml");
    let out = common::ecolap(&[
        "scenario",
        "save",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        saved.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let k = common::json(&[
        "log",
        "import",
        path.to_str().unwrap(),
        "--scenario",
        saved.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(k["laps"], j["laps"]);
    // Without the map the first line is taken for a header, and the file refused.
    let e = common::fails(&["log", "import", path.to_str().unwrap()]);
    assert!(
        e.contains("logger.csv") && e.contains("missing column 'time_s'"),
        "{e}"
    );
    // A bad map is refused by name.
    let e = common::fails(&[
        "log",
        "import",
        path.to_str().unwrap(),
        "--columns",
        "time=1,speed=4",
    ]);
    assert!(
        e.contains("--columns") && e.contains("unknown quantity 'speed'"),
        "{e}"
    );
    std::fs::write(
        &scenario,
        "schema_version = 1\n[logger]\ncolumns = \"time=0\"\n",
    )
    .unwrap();
    let e = common::fails(&[
        "log",
        "import",
        path.to_str().unwrap(),
        "--scenario",
        scenario.to_str().unwrap(),
    ]);
    assert!(e.contains("logger.columns") && e.contains("from 1"), "{e}");
}
