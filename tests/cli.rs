//! The command line: JSON outputs carry their fields, and every kind of bad input
//! gets a clear message naming the file or field, and a non-zero exit.

mod common;
use common::{ecolap, fails, json, tmp_dir};

fn copy_powertrain(dir: &std::path::Path) {
    for f in ["motor_map.csv", "generator_map.csv", "envelope.csv"] {
        std::fs::copy(format!("assets/powertrain/{f}"), dir.join(f)).unwrap();
    }
}

#[test]
fn simulate_braking_json_fields() {
    let v = json(&["simulate", "braking", "--json"]);
    for f in [
        "recovered_energy_j",
        "braking_work_j",
        "recovery_efficiency",
        "braking_distance_m",
        "braking_time_s",
    ] {
        assert!(v[f].is_f64(), "{f}");
    }
    assert!(v["recovered_energy_j"].as_f64().unwrap() > 0.0);
    let eff = v["recovery_efficiency"].as_f64().unwrap();
    assert!(eff > 0.0 && eff < 1.0);
    assert_eq!(v["torque_nm"].as_array().unwrap().len(), 13);
    assert_eq!(v["speeds_kmh"].as_array().unwrap().len(), 13);
    let heavy = json(&[
        "simulate",
        "braking",
        "--json",
        "--mass-kg",
        "200",
        "--torque-nm",
        "-20,-20,-20,-20,-20,-20,-20,-20,-20,-20,-20,-20,-20",
    ]);
    assert!(heavy["braking_distance_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn simulate_lap_json_fields_and_strategy_file() {
    let v = json(&["simulate", "lap", "--json"]);
    for f in [
        "energy_j",
        "drive_energy_j",
        "recovered_energy_j",
        "lap_time_s",
        "distance_m",
        "final_speed_kmh",
    ] {
        assert!(v[f].is_f64(), "{f}");
    }
    assert_eq!(v["feasible"], true);
    // A strategy file: drive the first 400 m, coast the rest.
    let d = tmp_dir("lap");
    let mut z = vec![0; 232];
    z[..40].fill(1);
    let path = d.join("s.json");
    std::fs::write(&path, serde_json::json!({ "z": z }).to_string()).unwrap();
    let out = ecolap(&[
        "simulate",
        "lap",
        "--strategy",
        path.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        v["end"]["kind"], "stalled",
        "coasting 1.9 km from 30 km/h cannot finish"
    );
    assert_eq!(v["feasible"], false);
}

#[test]
fn track_info_json_fields() {
    let v = json(&["track", "info", "--json"]);
    assert_eq!(v["name"], "assen_eco");
    assert!((v["length_m"].as_f64().unwrap() - 2312.0).abs() <= 1.0);
    assert!(v["elevation_min_m"].as_f64().unwrap() < v["elevation_max_m"].as_f64().unwrap());
    assert!(v["points"].as_u64().unwrap() > 2312);
    assert_eq!(v["closed"], true);
    let gp = json(&["track", "info", "--track", "assen_gp", "--json"]);
    assert!(gp["length_m"].as_f64().unwrap() > 4500.0);
}

#[test]
fn bad_parameters_are_refused() {
    assert!(fails(&["simulate", "braking", "--mass-kg", "0"]).contains("mass"));
    assert!(fails(&["simulate", "braking", "--mass-kg", "-5"]).contains("mass"));
    assert!(fails(&["simulate", "braking", "--resistance-ratio", "-1"]).contains("resistance"));
    assert!(
        fails(&["simulate", "braking", "--torque-nm", "-1,-2,-3"]).contains("expected 13 values")
    );
    assert!(
        fails(&[
            "simulate",
            "braking",
            "--torque-nm",
            "-1,-1,-1,-1,-1,-1,5,-1,-1,-1,-1,-1,-1"
        ])
        .contains("≤ 0")
    );
    assert!(
        fails(&["simulate", "lap", "--track", "nowhere_ring"])
            .contains("unknown track 'nowhere_ring'")
    );
    assert!(
        fails(&[
            "simulate",
            "braking",
            "--resistance-ratio",
            "0",
            "--torque-nm",
            "0,0,0,0,0,0,0,0,0,0,0,0,0"
        ])
        .contains("never slows")
    );
}

#[test]
fn bad_track_files_name_file_line_and_expectation() {
    let d = tmp_dir("tracks");
    let good = std::fs::read_to_string("tracks/assen_eco.csv").unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let header_end = lines.iter().position(|l| l.starts_with("s_m")).unwrap();
    let write = |name: &str, text: String| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let head = lines[..=header_end].join("\n");
    let body = |range: std::ops::Range<usize>| lines[header_end + 1..][range].join("\n");

    let missing = d.join("missing.csv");
    let e = fails(&["track", "info", "--track", missing.to_str().unwrap()]);
    assert!(e.contains("unknown track"), "{e}");

    let p = write(
        "nan.csv",
        format!(
            "{head}\n{}\n0.5,1,NaN,13,0,0,0,12,52.96,6.52\n{}",
            body(0..1),
            body(2..20)
        ),
    );
    let e = fails(&["track", "info", "--track", &p]);
    assert!(
        e.contains("nan.csv") && e.contains("line") && e.contains("finite"),
        "{e}"
    );

    let p = write(
        "order.csv",
        format!("{head}\n{}\n{}\n{}", body(0..5), body(3..4), body(6..20)),
    );
    let e = fails(&["track", "info", "--track", &p]);
    assert!(
        e.contains("order.csv") && e.contains("distance must increase"),
        "{e}"
    );

    let p = write("few.csv", format!("{head}\n{}", body(0..3)));
    let e = fails(&["track", "info", "--track", &p]);
    assert!(
        e.contains("few.csv") && e.contains("at least 10 samples"),
        "{e}"
    );

    let p = write(
        "column.csv",
        head.replace(",grade", ",slope") + "\n" + &body(0..20),
    );
    let e = fails(&["track", "info", "--track", &p]);
    assert!(
        e.contains("column.csv") && e.contains("missing column 'grade'"),
        "{e}"
    );

    let p = write(
        "malformed.csv",
        format!("{head}\n{}\n1.0,2.0\n", body(0..3)),
    );
    let e = fails(&["track", "info", "--track", &p]);
    assert!(e.contains("malformed.csv") && e.contains("line"), "{e}");
}

#[test]
fn bad_powertrain_and_vehicle_files_are_refused() {
    let d = tmp_dir("powertrain");
    copy_powertrain(&d);
    let map = d.join("generator_map.csv");
    let text = std::fs::read_to_string(&map).unwrap();
    // Efficiency outside (0, 1]: the first row with a value.
    let bad: String = text
        .lines()
        .map(|l| {
            if l.starts_with("100.0,-10.00,") {
                let mut f: Vec<&str> = l.split(',').collect();
                f[3] = "1.7";
                f.join(",")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&map, bad).unwrap();
    let e = fails(&[
        "simulate",
        "braking",
        "--powertrain-dir",
        d.to_str().unwrap(),
    ]);
    assert!(
        e.contains("generator_map.csv") && e.contains("efficiency") && e.contains("(0, 1]"),
        "{e}"
    );

    std::fs::write(
        &map,
        text.lines()
            .filter(|l| !l.starts_with("100.0,-10.00,"))
            .collect::<Vec<_>>()
            .join("\n"),
    )
    .unwrap();
    let e = fails(&[
        "simulate",
        "braking",
        "--powertrain-dir",
        d.to_str().unwrap(),
    ]);
    assert!(e.contains("complete grid"), "{e}");

    std::fs::remove_file(&map).unwrap();
    let e = fails(&[
        "simulate",
        "braking",
        "--powertrain-dir",
        d.to_str().unwrap(),
    ]);
    assert!(
        e.contains("generator_map.csv") && e.contains("cannot read"),
        "{e}"
    );

    let veh = std::fs::read_to_string("assets/vehicles/szemission.toml").unwrap();
    let p = d.join("v.toml");
    std::fs::write(&p, veh.replace("mass_kg = 164.5", "mass_kg = -3")).unwrap();
    let e = fails(&["simulate", "braking", "--vehicle", p.to_str().unwrap()]);
    assert!(
        e.contains("v.toml") && e.contains("mass_kg") && e.contains("positive"),
        "{e}"
    );
    std::fs::write(&p, veh.replace("mass_kg = 164.5", "mass_kg = \"heavy\"")).unwrap();
    let e = fails(&["simulate", "braking", "--vehicle", p.to_str().unwrap()]);
    assert!(e.contains("v.toml") && e.contains("line"), "{e}");
    std::fs::write(&p, veh.replace("gear_ratio", "gear_ration")).unwrap();
    let e = fails(&["simulate", "braking", "--vehicle", p.to_str().unwrap()]);
    assert!(e.contains("unknown field"), "{e}");
}

#[test]
fn bad_strategy_and_torque_files_are_refused() {
    let d = tmp_dir("files");
    let p = d.join("z.json");
    std::fs::write(&p, r#"{"z": [1, 1, 2]}"#).unwrap();
    let e = fails(&["simulate", "lap", "--strategy", p.to_str().unwrap()]);
    assert!(e.contains("z.json") && e.contains("element 2"), "{e}");
    std::fs::write(&p, r#"{"z": [1, 1, 0]}"#).unwrap();
    let e = fails(&["simulate", "lap", "--strategy", p.to_str().unwrap()]);
    assert!(e.contains("need 232"), "{e}");
    std::fs::write(&p, "{ not json").unwrap();
    let e = fails(&["simulate", "lap", "--strategy", p.to_str().unwrap()]);
    assert!(e.contains("z.json") && e.contains("line 1"), "{e}");
    let t = d.join("t.json");
    std::fs::write(&t, r#"{"torque_nm": [-1, -2]}"#).unwrap();
    let e = fails(&["simulate", "braking", "--torque-file", t.to_str().unwrap()]);
    assert!(e.contains("t.json") && e.contains("13"), "{e}");
}

#[test]
fn optimize_braking_json_and_saved_torque_round_trip() {
    let d = tmp_dir("opt");
    let save = d.join("torque.json");
    let v = json(&[
        "optimize",
        "braking",
        "--attempts",
        "2",
        "--json",
        "--save",
        save.to_str().unwrap(),
    ]);
    for f in [
        "recovered_energy_j",
        "recovery_efficiency",
        "braking_distance_m",
        "braking_time_s",
        "exact_recovered_energy_j",
        "elapsed_s",
    ] {
        assert!(v[f].is_f64(), "{f}");
    }
    assert_eq!(v["attempts"].as_array().unwrap().len(), 2);
    assert!(v["generations"].as_u64().unwrap() > 0 && v["evaluations"].as_u64().unwrap() > 0);
    // Every attempt's runs are among its evaluations, and the total is theirs;
    // a converging population repeats genomes, which are not run again.
    let attempts = v["attempts"].as_array().unwrap();
    let field = |a: &serde_json::Value, f: &str| a[f].as_u64().unwrap();
    let runs: u64 = attempts.iter().map(|a| field(a, "cost_runs")).sum();
    let evaluations: u64 = attempts.iter().map(|a| field(a, "evaluations")).sum();
    assert_eq!(v["cost_runs"].as_u64(), Some(runs));
    assert!(
        attempts
            .iter()
            .all(|a| field(a, "cost_runs") < field(a, "evaluations")),
        "{attempts:?}"
    );
    assert!(runs > evaluations / 4, "{runs} of {evaluations}");
    let sim = json(&[
        "simulate",
        "braking",
        "--json",
        "--torque-file",
        save.to_str().unwrap(),
    ]);
    let (a, b) = (
        sim["recovered_energy_j"].as_f64().unwrap(),
        v["recovered_energy_j"].as_f64().unwrap(),
    );
    assert!(
        (a - b).abs() < 1e-6,
        "saved torque reproduces the optimum: {a} vs {b}"
    );
}

#[test]
fn sensitivity_json_cases() {
    let v = json(&[
        "sensitivity",
        "--mass-ratios",
        "1,2",
        "--resistance-ratios",
        "0.5",
        "--attempts",
        "1",
        "--population",
        "60",
        "--json",
    ]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    let e = |i: usize| cases[i]["recovered_energy_j"].as_f64().unwrap();
    assert_eq!(cases[1]["mass_kg"].as_f64().unwrap(), 329.0);
    assert!(e(1) > e(0), "twice the mass carries more energy to recover");
    assert!(e(2) > e(0), "less resistance leaves more to recover");
    for c in cases {
        for f in [
            "mass_ratio",
            "resistance_ratio",
            "recovery_efficiency",
            "braking_distance_m",
        ] {
            assert!(c[f].is_f64(), "{f}");
        }
        assert!(c["generations"].as_u64().is_some() && c["evaluations"].as_u64().is_some());
    }
}

#[test]
fn race_options_run_a_race_and_report_its_laps_and_stops() {
    let v = json(&[
        "simulate",
        "lap",
        "--laps",
        "2",
        "--stops-m",
        "1200",
        "--stop-dwell-s",
        "5",
        "--json",
    ]);
    assert_eq!(v["laps"], 2);
    assert_eq!(v["stops_required"], 2);
    assert_eq!(v["stops_made"], 2);
    assert_eq!(v["feasible"], true, "{v}");
    assert_eq!(v["lap_time_limit_s"], 684.0);
    let splits = v["splits"].as_array().unwrap();
    assert_eq!(splits.len(), 2);
    for l in splits {
        let t = l["time_s"].as_f64().unwrap();
        assert!(
            (250.0..400.0).contains(&t),
            "a lap of Assen with a stop: {t} s"
        );
    }
    assert!(splits[1]["start_speed_kmh"].as_f64().unwrap() > 10.0);
    assert_eq!(v["violations"], serde_json::json!([]));

    // A strategy that brakes mid-lap breaks a segment rule, and the report says so.
    let d = tmp_dir("rules");
    let p = d.join("z.json");
    let mut z = vec!["1"; 232];
    z[225..].fill("0");
    z[5] = "-1";
    std::fs::write(&p, format!(r#"{{"z": [{}]}}"#, z.join(","))).unwrap();
    let r = json(&[
        "simulate",
        "lap",
        "--strategy",
        p.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(r["feasible"], false);
    let broken = r["violations"].as_array().unwrap();
    assert_eq!(broken[0]["rule"], "segment_action", "{r}");
    assert_eq!(broken[0]["first_segment"], 5);
    assert_eq!(broken[0]["from_m"], 50.0);
    assert_eq!(broken[0]["action"], -1);

    let o = json(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--laps",
        "2",
        "--stops-m",
        "1200",
        "--dp-speed-step-mps",
        "0.05",
        "--json",
    ]);
    assert_eq!(o["feasible"], true);
    assert_eq!(o["stops_made"], 2);
    assert_eq!(o["z"].as_array().unwrap().len(), 464);
    assert!(o["lap_time_s"].as_f64().unwrap() <= 684.0);
}

#[test]
fn bad_race_options_are_refused() {
    let e = fails(&["simulate", "lap", "--laps", "0"]);
    assert!(e.contains("--laps") && e.contains("1 to 30"), "{e}");
    let e = fails(&["simulate", "lap", "--stops-m", "1205"]);
    assert!(
        e.contains("stops_m[0]") && e.contains("1200 or 1210"),
        "{e}"
    );
    let e = fails(&["simulate", "lap", "--stops-m", "1200,1220"]);
    assert!(e.contains("stops_m[1]") && e.contains("at least"), "{e}");
    let e = fails(&["simulate", "lap", "--stops-m", "-10"]);
    assert!(e.contains("inside the lap"), "{e}");
    let e = fails(&["simulate", "lap", "--stop-dwell-s", "-1"]);
    assert!(e.contains("stop_dwell_s"), "{e}");
    let e = fails(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--laps",
        "2",
        "--race-time-s",
        "400",
    ]);
    assert!(e.contains("infeasible") && e.contains("2 laps"), "{e}");
    // A one-lap strategy does not fit a race of two.
    let d = tmp_dir("race");
    let p = d.join("z.json");
    let z = vec!["1"; 232].join(",");
    std::fs::write(&p, format!(r#"{{"z": [{z}]}}"#)).unwrap();
    let e = fails(&[
        "simulate",
        "lap",
        "--laps",
        "2",
        "--strategy",
        p.to_str().unwrap(),
    ]);
    assert!(e.contains("2 lap(s)") && e.contains("need 464"), "{e}");
}

#[test]
fn whatif_reports_each_case_against_the_baseline_and_plots_a_sweep() {
    let d = tmp_dir("whatif");
    let plot = d.join("mass.png");
    let v = json(&[
        "whatif",
        "--sweep",
        "mass-kg=160:170:10",
        "--set",
        "regen=off",
        "--plot",
        plot.to_str().unwrap(),
        "--json",
    ]);
    let base = v["baseline"]["race_energy_j"].as_f64().unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for (c, mass) in cases.iter().zip([160.0, 170.0]) {
        assert_eq!(c["set"]["mass-kg"].as_f64(), Some(mass));
        assert_eq!(c["set"]["regen"].as_str(), Some("off"));
        let e = c["race_energy_j"].as_f64().unwrap();
        assert!((c["delta_j"].as_f64().unwrap() - (e - base)).abs() < 1e-6);
        assert!((c["delta_pct"].as_f64().unwrap() - 100.0 * (e - base) / base).abs() < 1e-9);
        assert_eq!(c["feasible"].as_bool(), Some(true), "{c}");
        assert!(c["violations"].as_array().unwrap().is_empty());
    }
    assert!(v["elapsed_s"].as_f64().unwrap() > 0.0);
    let img = image::open(&plot).expect("a PNG plot").to_rgb8();
    assert_eq!(img.dimensions(), (1000, 640));

    for (args, says) in [
        (vec!["whatif"], "nothing to compare"),
        (vec!["whatif", "--set", "mass=3"], "unknown setting 'mass'"),
        (vec!["whatif", "--sweep", "mass-kg=180:150:5"], "FROM ≤ TO"),
        (vec!["whatif", "--set", "stops-m=1205"], "10 m"),
        (
            vec!["whatif", "--set", "laps=2", "--plot", "x.png"],
            "--sweep",
        ),
    ] {
        let err = fails(&args);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn a_logged_lap_is_read_and_bad_logs_are_refused_with_reasons() {
    // The example log is the default drivable DP plan, sampled at 1 Hz.
    let r = common::json(&["log", "import", "assets/logs/example_lap.csv", "--json"]);
    let laps = r["laps"].as_array().unwrap();
    assert_eq!(laps.len(), 1);
    let s = ecolap::model::Scenario::default_embedded();
    let dp = ecolap::opt::dp::optimize_strategy_dp(
        &s,
        ecolap::sim::BrakeMode::Regenerative,
        &ecolap::opt::dp::DpSettings::default(),
    );
    let e = laps[0]["energy_j"].as_f64().unwrap();
    assert!(
        (e - dp.summary.energy_j).abs() < 0.5,
        "{e} J vs {}",
        dp.summary.energy_j
    );
    let t = laps[0]["time_s"].as_f64().unwrap();
    assert!((t - dp.summary.lap_time_s).abs() < 0.2, "{t} s");
    assert_eq!(r["power_from"], "energy");
    let dir = common::tmp_dir("logs");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let half = write(
        "half.csv",
        "time_s,speed_mps,distance_m,power_w\n0,0,0,0\n1,5,5,900\n2,5,10,0\n",
    );
    let err = common::fails(&["log", "import", &half]);
    assert!(
        err.contains("no complete lap") && err.contains("half.csv"),
        "{err}"
    );
    let gps = write(
        "gps.csv",
        "time_s,speed_mps,latitude_deg,longitude_deg,power_w\n0,0,52.96,6.52,0\n1,5,52.96,6.5201,900\n",
    );
    let err = common::fails(&["log", "import", &gps]);
    assert!(
        err.contains("gps.csv") && err.contains("line 2") && err.contains("off the track"),
        "{err}"
    );
    // The GPS example (the same lap, positions as latitude/longitude with 2 m of
    // noise) is matched onto the track and gives the same lap.
    let g = common::json(&["log", "import", "assets/logs/example_lap_gps.csv", "--json"]);
    let lap = &g["laps"][0];
    assert!((lap["energy_j"].as_f64().unwrap() - e).abs() < 0.5, "{lap}");
    assert!((lap["time_s"].as_f64().unwrap() - t).abs() < 0.2, "{lap}");
    let rms = g["gps"]["lateral_rms_m"].as_f64().unwrap();
    assert!((1.0..3.0).contains(&rms), "{rms}");
    assert!(r["gps"].is_null());
    let back = write(
        "back.csv",
        "time_s,speed_mps,distance_m,power_w\n0,0,0,0\n2,5,5,900\n1,5,10,0\n",
    );
    let err = common::fails(&["log", "import", &back]);
    assert!(err.contains("line 4, column time_s"), "{err}");
    let odo = write(
        "odo.csv",
        "time_s,speed_mps,distance_m,power_w\n0,0,0,0\n1,5,5,900\n2,5,3,0\n",
    );
    let err = common::fails(&["log", "import", &odo]);
    assert!(err.contains("line 4, column distance_m"), "{err}");
}

#[test]
fn compare_reports_each_lap_and_writes_its_plot() {
    let dir = common::tmp_dir("compare");
    let png = dir.join("compare.png");
    let r = common::json(&[
        "compare",
        "--log",
        "assets/logs/example_lap.csv",
        "--out",
        png.to_str().unwrap(),
        "--json",
    ]);
    let lap = &r["laps"][0];
    // The example log is the default plan, driven exactly: nothing differs.
    let (m, p) = (
        lap["measured_energy_j"].as_f64().unwrap(),
        lap["planned_energy_j"].as_f64().unwrap(),
    );
    assert!((m - p).abs() < 0.5, "{m} vs {p}");
    assert!(lap["deviations"].as_array().unwrap().is_empty());
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (1400, 600));
}

/// `optimize strategy --compare` reports both regen comparisons: the
/// regen optimum against itself on the friction brake, and best against best;
/// each is the figure it names, recomputed here from its parts.
#[test]
fn compare_reports_both_regen_savings() {
    let r = common::json(&[
        "optimize",
        "strategy",
        "--compare",
        "--generations",
        "5",
        "--population",
        "40",
        "--json",
    ]);
    let cases = r["cases"].as_array().unwrap();
    let e = |i: usize| cases[i]["energy_j"].as_f64().unwrap();
    for (name, regen_case, plain_case) in [("ga", 0, 1), ("dp", 2, 3)] {
        let same = &r["regen_saving_same_strategy"][name];
        let friction = same["friction_energy_j"].as_f64().unwrap();
        assert_eq!(same["regen_energy_j"].as_f64().unwrap(), e(regen_case));
        assert!(friction > e(regen_case), "{same}");
        let pct = same["percent"].as_f64().unwrap();
        assert!((pct - 100.0 * (friction - e(regen_case)) / friction).abs() < 1e-9);
        // Marked when the friction replay breaks the rules, with the reason.
        assert_eq!(
            same["friction_legal"].as_bool().unwrap(),
            same["friction_violations"].as_array().unwrap().is_empty()
        );
        let re = r["regen_saving_reoptimised"][name].as_f64().unwrap();
        let want = 100.0 * (e(plain_case) - e(regen_case)) / e(plain_case);
        assert!((re - want).abs() < 1e-9, "{re} vs {want}");
    }
    // The DP's: the same driving with recovery saves more than re-optimising
    // without it, which gets back part of what friction braking loses.
    let dp_same = r["regen_saving_same_strategy"]["dp"]["percent"]
        .as_f64()
        .unwrap();
    let dp_re = r["regen_saving_reoptimised"]["dp"].as_f64().unwrap();
    assert!(dp_same > dp_re && dp_re > 0.0, "{dp_same} {dp_re}");
}

/// The wind travels through a scenario file (`[weather]`) and the options, and a
/// bad one is refused by name.
#[test]
fn wind_is_saved_in_the_scenario_and_refused_when_bad() {
    let dir = common::tmp_dir("wind");
    let f = dir.join("windy.toml");
    let f = f.to_str().unwrap();
    common::ecolap(&[
        "scenario",
        "save",
        "--wind-mps",
        "3",
        "--wind-from-deg",
        "200",
        "--out",
        f,
    ]);
    let text = std::fs::read_to_string(f).unwrap();
    assert!(
        text.contains("[weather]") && text.contains("wind_speed_mps = 3"),
        "{text}"
    );
    let from_file = common::json(&["simulate", "lap", "--scenario", f, "--json"]);
    let from_flags = common::json(&[
        "simulate",
        "lap",
        "--wind-mps",
        "3",
        "--wind-from-deg",
        "200",
        "--json",
    ]);
    let calm = common::json(&["simulate", "lap", "--json"]);
    assert_eq!(from_file["energy_j"], from_flags["energy_j"]);
    assert_ne!(from_file["energy_j"], calm["energy_j"]);
    let e = common::fails(&["simulate", "lap", "--wind-mps", "-2"]);
    assert!(e.contains("wind") && e.contains("-2"), "{e}");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        text.replace("wind_speed_mps = 3.0", "wind_speed_mps = 99.0"),
    )
    .unwrap();
    let e = common::fails(&["simulate", "lap", "--scenario", bad.to_str().unwrap()]);
    assert!(
        e.contains("bad.toml") && e.contains("weather.wind_speed_mps"),
        "{e}"
    );
}

/// Saves survive a kill: a writer killed at any moment leaves the file
/// it was replacing either as it was or as the complete new file, never a mix,
/// because every file goes through one atomic write (a temporary file, synced,
/// then renamed).
#[test]
fn a_writer_killed_mid_write_leaves_the_old_file_or_the_new_one() {
    use rand::{Rng, SeedableRng};
    let dir = common::tmp_dir("kill");
    let target = dir.join("trace.csv");
    let t = target.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", "lap", "--laps", "7", "--trace-csv", t];
        args.extend_from_slice(extra);
        assert!(common::ecolap(&args).status.success());
        std::fs::read(&target).unwrap()
    };
    let new = run(&[]);
    let old = run(&["--regen", "off"]);
    assert_ne!(old, new);
    assert!(
        new.len() > 100_000,
        "a big enough file to be caught mid-write"
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
    let (mut as_old, mut as_new) = (0, 0);
    for _ in 0..30 {
        std::fs::write(&target, &old).unwrap();
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_ecolap"))
            .args(["simulate", "lap", "--laps", "7", "--trace-csv", t])
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(rng.random_range(0..120)));
        let _ = child.kill();
        let _ = child.wait();
        let now = std::fs::read(&target).unwrap();
        if now == old {
            as_old += 1;
        } else if now == new {
            as_new += 1;
        } else {
            panic!("a mixed file of {} bytes", now.len());
        }
    }
    println!("killed 30 writers: {as_old} left the old file, {as_new} the new one");
    assert_eq!(as_old + as_new, 30);
}

/// Bad files through the binary: every subcommand that reads a file,
/// given each file of a corpus of bad ones, exits non-zero with a message on
/// stderr that names the file, never "panicked", and leaves no output file.
#[test]
fn every_reading_subcommand_refuses_bad_files_cleanly() {
    let dir = common::tmp_dir("bad-corpus");
    let valid_log = std::fs::read_to_string("assets/logs/example_lap.csv").unwrap();
    let corpus: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        (
            "garbage",
            (0..2000u32).map(|i| (i * 7919 % 251) as u8).collect(),
        ),
        (
            "truncated",
            valid_log.as_bytes()[..valid_log.len() / 3].to_vec(),
        ),
        (
            "utf16",
            valid_log
                .encode_utf16()
                .flat_map(|u| u.to_le_bytes())
                .collect(),
        ),
        ("nan", valid_log.replacen("0.94", "NaN", 1).into_bytes()),
        ("json-ish", b"{\"z\": [1, 1, \"x\"]}".to_vec()),
    ];
    let mut tried = 0;
    for (kind, bytes) in &corpus {
        let f = dir.join(format!("bad-{kind}.dat"));
        std::fs::write(&f, bytes).unwrap();
        let f = f.to_str().unwrap().to_string();
        let out = dir.join(format!("out-{kind}"));
        let o = out.to_str().unwrap().to_string();
        let commands: Vec<Vec<&str>> = vec![
            vec!["simulate", "lap", "--strategy", &f],
            vec!["simulate", "lap", "--scenario", &f],
            vec!["simulate", "lap", "--vehicle", &f],
            vec!["simulate", "lap", "--torque-file", &f],
            vec!["simulate", "lap", "--track", &f],
            vec!["simulate", "lap", "--strategy", &f, "--trace-csv", &o],
            vec!["track", "import", &f, "--out", &o],
            vec!["log", "import", &f],
            vec!["compare", "--log", &f, "--out", &o],
            vec!["fit", "coastdown", &f, "--residuals-csv", &o],
            vec!["fit", "powertrain", &f, "--out-dir", &o],
            vec!["fit", "lap", &f, "--out", &o],
            vec!["vehicle", "check", &f],
        ];
        // The renderer's command, in the builds that have it (the physics-only
        // build has no `render`).
        #[cfg(feature = "render")]
        let commands = {
            let mut c = commands;
            c.push(vec!["render", "--strategy", &f, "--out", &o]);
            c
        };
        for args in commands {
            // "nan" and "truncated" are a log with a damaged line: some readers
            // of other formats may take the header as theirs and refuse later.
            let e = common::fails(&args);
            assert!(e.contains(&format!("bad-{kind}.dat")), "{args:?}: {e}");
            assert!(!out.exists(), "{args:?} left {o}");
            tried += 1;
        }
    }
    println!("{tried} bad runs through the binary");
}

/// `simulate lap --ledger-csv` writes one row per strategy segment whose loss
/// terms add up, over the lap, to the net energy the simulator reports.
#[test]
fn the_ledger_csv_has_a_row_per_segment_that_sums_to_the_lap() {
    let dir = common::tmp_dir("ledger");
    let f = dir.join("ledger.csv");
    let r = common::json(&[
        "simulate",
        "lap",
        "--ledger-csv",
        f.to_str().unwrap(),
        "--json",
    ]);
    let text = std::fs::read_to_string(&f).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let header = rows.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let terms: Vec<usize> = [
        "aerodynamic_j",
        "rolling_j",
        "cornering_j",
        "grade_j",
        "motor_loss_j",
        "generator_loss_j",
        "friction_brake_j",
        "kinetic_j",
    ]
    .iter()
    .map(|t| col(t))
    .collect();
    let (mut n, mut sum, mut drawn) = (0, 0.0, 0.0);
    for row in rows.records() {
        let row = row.unwrap();
        let num = |i: usize| row[i].parse::<f64>().unwrap();
        sum += terms.iter().map(|&i| num(i)).sum::<f64>();
        drawn += num(col("net_electric_j"));
        n += 1;
    }
    let net = r["energy_j"].as_f64().unwrap();
    assert_eq!(
        n,
        ecolap::model::Scenario::default_embedded().segment_count()
    );
    assert!((drawn - net).abs() < 0.01, "{drawn} vs {net}");
    assert!((sum - net).abs() < 1e-3 * net, "{sum} vs {net}");
    let ledger = &r["ledger"];
    assert!(ledger["rolling_j"].as_f64().unwrap() > ledger["aerodynamic_j"].as_f64().unwrap());
}

/// Numbers that cannot go wrong silently: NaN or infinite values on
/// every numeric option are refused at the boundary, naming the option, before
/// anything is integrated.
#[test]
fn non_finite_options_are_refused_at_the_boundary() {
    let torque = format!("NaN{}", ",-1".repeat(12));
    for (flag, value) in [
        ("--mass-kg", "NaN"),
        ("--resistance-ratio", "NaN"),
        ("--lap-time-s", "inf"),
        ("--time-margin-s", "NaN"),
        ("--min-action-m", "NaN"),
        ("--wind-mps", "NaN"),
        ("--wind-from-deg", "inf"),
        ("--stop-dwell-s", "NaN"),
        ("--race-time-s", "NaN"),
        ("--stops-m", "NaN"),
        ("--torque-nm", torque.as_str()),
    ] {
        let e = common::fails(&["optimize", "strategy", "--method", "dp", flag, value]);
        let name = flag.trim_start_matches("--");
        assert!(
            e.contains(flag) || e.contains(&name.replace('-', "_")) || e.contains(name),
            "{flag} {value}: {e}"
        );
    }
}

/// The DP command's resolution check is opt-in (`--resolution-check`), and its
/// price of drivability is the library's separate unconstrained solve.
#[test]
fn the_dp_command_checks_its_resolution_on_request_and_prices_drivability() {
    let plain = common::json(&["optimize", "strategy", "--method", "dp", "--json"]);
    assert!(
        plain["dp_resolution_j"].is_null(),
        "{}",
        plain["dp_resolution_j"]
    );
    let s = ecolap::model::Scenario::default_embedded();
    let never = std::sync::atomic::AtomicBool::new(false);
    let (free_j, _) =
        ecolap::opt::price::unconstrained_optimum(&s, ecolap::sim::BrakeMode::Regenerative, &never)
            .unwrap();
    let price = &plain["price_of_drivability"];
    assert_eq!(price["unconstrained_j"].as_f64(), Some(free_j));
    let checked = common::json(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--resolution-check",
        "--json",
    ]);
    assert!(
        checked["dp_resolution_j"]
            .as_f64()
            .is_some_and(f64::is_finite)
    );
    assert_eq!(checked["energy_j"], plain["energy_j"]);
}
