//! The season tools on the command line: scenario files, track import and the
//! coast-down fit, with their bad-input discipline.

mod common;
use common::{ecolap, tmp_dir as dir};

#[test]
fn scenario_files_round_trip_and_drive_every_command() {
    let d = dir("scenario");
    let file = d.join("heavy.toml");
    let out = ecolap(&[
        "scenario",
        "save",
        "--mass-kg",
        "200",
        "--out",
        file.to_str().unwrap(),
        "--name",
        "heavy car",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains("schema_version = 1") && text.contains("mass_kg = 200.0"),
        "{text}"
    );
    let heavy = common::json(&[
        "simulate",
        "braking",
        "--json",
        "--scenario",
        file.to_str().unwrap(),
    ]);
    assert_eq!(heavy["mass_kg"], 200.0);
    let base = common::json(&["simulate", "lap", "--json"]);
    let lap = common::json(&[
        "simulate",
        "lap",
        "--json",
        "--scenario",
        file.to_str().unwrap(),
    ]);
    assert!(lap["energy_j"].as_f64().unwrap() > base["energy_j"].as_f64().unwrap());
    // Options still override the file.
    let light = common::json(&[
        "simulate",
        "braking",
        "--json",
        "--scenario",
        file.to_str().unwrap(),
        "--mass-kg",
        "150",
    ]);
    assert_eq!(light["mass_kg"], 150.0);

    std::fs::write(&file, "schema_version = 7\n").unwrap();
    let e = String::from_utf8_lossy(
        &ecolap(&["simulate", "lap", "--scenario", file.to_str().unwrap()]).stderr,
    )
    .to_string();
    assert!(
        e.contains("heavy.toml") && e.contains("schema version"),
        "{e}"
    );
    std::fs::write(&file, "schema_version = 1\ncolour = \"red\"\n").unwrap();
    let out = ecolap(&["simulate", "lap", "--scenario", file.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown field `colour`"));
}

#[test]
fn track_import_writes_a_loadable_track_and_refuses_bad_ones() {
    let d = dir("import");
    let mut csv = String::from("x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    for k in 0..120 {
        let a = std::f64::consts::TAU * k as f64 / 120.0;
        csv.push_str(&format!(
            "{:.3},{:.3},5,5\n",
            150.0 * a.cos(),
            90.0 * a.sin()
        ));
    }
    let input = d.join("oval.csv");
    std::fs::write(&input, csv).unwrap();
    let out_track = d.join("oval_track.csv");
    let r = common::json(&[
        "track",
        "import",
        input.to_str().unwrap(),
        "--out",
        out_track.to_str().unwrap(),
        "--closed",
        "--json",
    ]);
    assert_eq!(r["closed"], true);
    assert_eq!(r["format"], "centreline_csv");
    let info = common::json(&[
        "track",
        "info",
        "--track",
        out_track.to_str().unwrap(),
        "--json",
    ]);
    assert!((info["length_m"].as_f64().unwrap() - r["length_m"].as_f64().unwrap()).abs() < 1e-6);
    // An open polyline cannot be closed.
    std::fs::write(&input, "x_m,y_m\n0,0\n30,0\n60,0\n90,0\n").unwrap();
    let out = ecolap(&[
        "track",
        "import",
        input.to_str().unwrap(),
        "--out",
        d.join("x.csv").to_str().unwrap(),
        "--closed",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("from the first"));
    assert!(
        !d.join("x.csv").exists(),
        "nothing is written for a refused track"
    );
}

#[test]
fn coastdown_fit_recovers_a_synthetic_run() {
    let d = dir("fit");
    // Coasting from 30 km/h with A = 7 N, B = 0.5 N/(m/s), C = 0.03 N/(m/s)², 164.5 kg.
    let (a, b, c, m) = (7.0, 0.5, 0.03, 164.5);
    let (mut t, mut v) = (0.0f64, 30.0f64 / 3.6);
    let mut csv = String::from("time_s,speed_kmh\n");
    let mut next = 0.0;
    while v > 1.5 {
        if t >= next - 1e-9 {
            csv.push_str(&format!("{t:.2},{:.4}\n", v * 3.6));
            next += 0.1;
        }
        v -= (a + b * v + c * v * v) / m * 0.001;
        t += 0.001;
    }
    let log = d.join("coast.csv");
    std::fs::write(&log, csv).unwrap();
    let res = d.join("res.csv");
    let fit = common::json(&[
        "fit",
        "coastdown",
        log.to_str().unwrap(),
        "--json",
        "--residuals-csv",
        res.to_str().unwrap(),
    ]);
    assert!((fit["a_n"].as_f64().unwrap() - a).abs() < 0.1, "{fit}");
    assert!(
        (fit["b_n_per_mps"].as_f64().unwrap() - b).abs() < 0.05,
        "{fit}"
    );
    assert!(
        (fit["c_n_per_mps2"].as_f64().unwrap() - c).abs() < 0.005,
        "{fit}"
    );
    assert!(fit["r_squared"].as_f64().unwrap() > 0.99);
    assert!(
        std::fs::read_to_string(&res)
            .unwrap()
            .starts_with("time_s,speed_mps,force_n,fitted_force_n,residual_n")
    );
    std::fs::write(&log, "time_s,speed_mps\n0,8\n1,x\n").unwrap();
    let out = ecolap(&["fit", "coastdown", log.to_str().unwrap()]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("coast.csv") && e.contains("line 3") && e.contains("speed_mps"),
        "{e}"
    );
}

#[test]
fn powertrain_fit_writes_maps_that_load() {
    let d = dir("bench");
    let mut csv = String::from("speed_rpm,torque_nm,electric_power_w\n");
    for i in 1..=30 {
        for j in -9..=9 {
            if j == 0 {
                continue;
            }
            let (rpm, m) = (i as f64 * 10.0 + 3.0, j as f64 * 4.7);
            let omega = rpm * std::f64::consts::PI / 30.0;
            let loss = 8.0 + 0.1 * m.abs() * m.abs() + 0.01 * omega * omega;
            csv.push_str(&format!("{rpm},{m},{}\n", m * omega + loss));
        }
    }
    let bench = d.join("bench.csv");
    std::fs::write(&bench, csv).unwrap();
    let out = d.join("maps");
    let r = common::json(&[
        "fit",
        "powertrain",
        bench.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(r["motor"]["rms_error_w"].as_f64().unwrap() < 0.5, "{r}");
    assert!(r["generator"]["empty_cells"].as_u64().unwrap() > 0);
    let sim = common::json(&[
        "simulate",
        "braking",
        "--json",
        "--powertrain-dir",
        out.to_str().unwrap(),
    ]);
    assert!(sim["recovered_energy_j"].as_f64().unwrap() > 0.0);
    std::fs::write(&bench, "speed_rpm,torque_nm,efficiency\n100,5,0\n").unwrap();
    let o = ecolap(&[
        "fit",
        "powertrain",
        bench.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("(0, 1]"));
}
