//! A team's own car on its own circuit, end to end: a vehicle from the template
//! (a motor datasheet, Crr and Cd·A), a circuit from a GPX walk, a scenario that
//! names both; the CLI's DP optimum and the app's (headless, through kittest) are
//! the same number, and every number is for that car.

mod common;
use common::{ecolap, fails, json, tmp_dir};
use std::path::{Path, PathBuf};

/// A 1.76 km stadium-shaped loop with a 6 m rise, as a GPX walk (800 points) and
/// as a CSV of Distance, Latitude, Longitude, Elevation.
fn write_walks(dir: &Path) -> (PathBuf, PathBuf) {
    let (lat0, lon0, earth_m) = (43.77_f64, -0.03_f64, 6_371_000.0_f64);
    let (straight_m, radius_m) = (500.0, 120.0);
    let pi = std::f64::consts::PI;
    let perimeter = 2.0 * straight_m + 2.0 * pi * radius_m;
    let mut gpx = String::from(
        "<?xml version=\"1.0\"?>\n<gpx version=\"1.1\" creator=\"test\" \
         xmlns=\"http://www.topografix.com/GPX/1/1\"><trk><trkseg>\n",
    );
    let mut csv = String::from("Distance,Latitude,Longitude,Elevation\n");
    for i in 0..800 {
        let s = perimeter * i as f64 / 800.0;
        let (x, y) = if s < straight_m {
            (s - straight_m / 2.0, -radius_m)
        } else if s < straight_m + pi * radius_m {
            let a = (s - straight_m) / radius_m;
            (straight_m / 2.0 + radius_m * a.sin(), -radius_m * a.cos())
        } else if s < 2.0 * straight_m + pi * radius_m {
            (
                straight_m / 2.0 - (s - straight_m - pi * radius_m),
                radius_m,
            )
        } else {
            let a = (s - 2.0 * straight_m - pi * radius_m) / radius_m;
            (-straight_m / 2.0 - radius_m * a.sin(), radius_m * a.cos())
        };
        let ele = 100.0 + 3.0 * (2.0 * pi * s / perimeter).sin();
        let lat = lat0 + (y / earth_m).to_degrees();
        let lon = lon0 + (x / (earth_m * lat0.to_radians().cos())).to_degrees();
        gpx.push_str(&format!(
            "<trkpt lat=\"{lat:.7}\" lon=\"{lon:.7}\"><ele>{ele:.2}</ele></trkpt>\n"
        ));
        csv.push_str(&format!("{s:.1},{lat:.7},{lon:.7},{ele:.2}\n"));
    }
    gpx.push_str("</trkseg></trk></gpx>\n");
    let (g, c) = (dir.join("walk.gpx"), dir.join("walk.csv"));
    std::fs::write(&g, gpx).unwrap();
    std::fs::write(&c, csv).unwrap();
    (g, c)
}

/// The team's folder: the template car, the imported circuit, a scenario.
fn team(name: &str) -> PathBuf {
    let dir = tmp_dir(name);
    let (gpx, _) = write_walks(&dir);
    let track = dir.join("tracks/oval.csv");
    let v = json(&[
        "track",
        "import",
        gpx.to_str().unwrap(),
        "--out",
        track.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        v["closed"], true,
        "a walk that ends where it began is a loop"
    );
    let len = v["length_m"].as_f64().unwrap();
    assert!((len - 1754.0).abs() < 10.0, "{len}");
    let car = dir.join("cars/my_car.toml");
    let out = ecolap(&["vehicle", "new", "--out", car.to_str().unwrap()]);
    assert!(out.status.success());
    std::fs::write(
        dir.join("scenario.toml"),
        "schema_version = 1\nname = \"Prototype at the oval\"\nvehicle = \"cars/my_car.toml\"\n\
         track = \"tracks/oval.csv\"\n[limits]\nlap_time_max_s = 260.0\n",
    )
    .unwrap();
    dir
}

#[test]
fn the_template_loads_as_it_is_and_check_reports_the_resolved_car() {
    let dir = team("own-check");
    let car = dir.join("cars/my_car.toml");
    let v = json(&["vehicle", "check", car.to_str().unwrap(), "--json"]);
    assert_eq!(v["name"], "My Prototype");
    // A = Crr·m·g, C = ½·ρ·Cd·A at 20 °C, 101 325 Pa.
    let a = v["a_n"].as_f64().unwrap();
    assert!((a - 0.0022 * 95.0 * 9.81).abs() < 1e-9, "{a}");
    let rho = 101_325.0 / (287.05 * 293.15);
    let c = v["c_n_per_mps2"].as_f64().unwrap();
    assert!((c - 0.5 * rho * 0.15 * 0.32).abs() < 1e-9, "{c}");
    // Full torque Kt·(I_max − I₀)·G·η_g at low speed.
    let t = v["envelope"][0]["max_drive_torque_nm"].as_f64().unwrap();
    assert!(
        (t - 0.0542 * (15.0 - 0.2) * 10.0 * 0.97).abs() < 1e-9,
        "{t}"
    );
    assert!(v["powertrain"].as_str().unwrap().contains("datasheet"));
    let eta = v["peak_drive_efficiency"].as_f64().unwrap();
    assert!((0.6..0.95).contains(&eta), "{eta}");
    // The Urban Concept template loads too.
    let uc = dir.join("uc.toml");
    assert!(
        ecolap(&[
            "vehicle",
            "new",
            "--class",
            "urban-concept",
            "--out",
            uc.to_str().unwrap()
        ])
        .status
        .success()
    );
    let u = json(&["vehicle", "check", uc.to_str().unwrap(), "--json"]);
    assert!(u["mass_kg"].as_f64().unwrap() > 150.0);
    // An existing file is not overwritten without --force.
    let e = fails(&["vehicle", "new", "--out", uc.to_str().unwrap()]);
    assert!(e.contains("--force"), "{e}");
}

#[test]
fn a_vehicle_file_with_many_problems_names_them_all() {
    let dir = tmp_dir("own-bad");
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "name = \"x\"\n[resistance]\na_n = 2.0\nrolling_coefficient = 0.002\ndrag_coefficient = 0.1\n[motor]\nsupply_voltage_v = 36.0\n",
    )
    .unwrap();
    let e = fails(&["vehicle", "check", f.to_str().unwrap()]);
    for field in [
        "bad.toml",
        "mass_kg",
        "wheel_radius_m",
        "gear_ratio",
        "resistance.a_n and resistance.rolling_coefficient",
        "resistance.frontal_area_m2",
        "motor.torque_constant_nm_per_a",
        "motor.controller_efficiency",
    ] {
        assert!(e.contains(field), "{field} not in: {e}");
    }
}

/// Cd·A acts: a draggier car needs more energy for the same plan, and the air's
/// density (the scenario's weather) reaches the aerodynamic term.
#[test]
fn drag_and_air_density_reach_the_energy() {
    let dir = team("own-drag");
    let car = std::fs::read_to_string(dir.join("cars/my_car.toml")).unwrap();
    let draggy = dir.join("cars/draggy.toml");
    std::fs::write(
        &draggy,
        car.replace("drag_coefficient = 0.15", "drag_coefficient = 0.5"),
    )
    .unwrap();
    let lap = |vehicle: &Path, extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "lap",
            "--json",
            "--vehicle",
            vehicle.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        json(&args)
    };
    let base = lap(&dir.join("cars/my_car.toml"), &[]);
    let more = lap(&draggy, &[]);
    let (e0, e1) = (
        base["energy_j"].as_f64().unwrap(),
        more["energy_j"].as_f64().unwrap(),
    );
    assert!(e1 > e0 * 1.05, "Cd 0.15 → 0.5: {e0} → {e1}");
    let c0 = base["road_load"]["c_n_per_mps2"].as_f64().unwrap();
    let c1 = more["road_load"]["c_n_per_mps2"].as_f64().unwrap();
    assert!((c1 / c0 - 0.5 / 0.15).abs() < 1e-9);
    // Hot, thin air: ρ = 95 000 / (287.05 · 308.15).
    let hot = dir.join("hot.toml");
    std::fs::write(
        &hot,
        "schema_version = 1\nvehicle = \"cars/my_car.toml\"\n[weather]\nair_temperature_c = 35.0\nair_pressure_pa = 95000.0\n",
    )
    .unwrap();
    let h = json(&[
        "simulate",
        "lap",
        "--json",
        "--scenario",
        hot.to_str().unwrap(),
    ]);
    let rho = h["road_load"]["air_density_kg_per_m3"].as_f64().unwrap();
    assert!((rho - 95_000.0 / (287.05 * 308.15)).abs() < 1e-12);
    let ch = h["road_load"]["c_n_per_mps2"].as_f64().unwrap();
    assert!((ch - 0.5 * rho * 0.15 * 0.32).abs() < 1e-12);
    // A = Crr·m·g follows --mass-kg.
    let heavy = lap(&dir.join("cars/my_car.toml"), &["--mass-kg", "190"]);
    let (a0, a1) = (
        base["road_load"]["a_n"].as_f64().unwrap(),
        heavy["road_load"]["a_n"].as_f64().unwrap(),
    );
    assert!((a1 - 2.0 * a0).abs() < 1e-9, "{a0} → {a1}");
}

#[test]
fn a_latitude_longitude_csv_imports_like_the_gpx_and_bad_layouts_are_named() {
    let dir = tmp_dir("own-csv");
    let (gpx, csv) = write_walks(&dir);
    let from = |input: &Path, out: &str, extra: &[&str]| {
        let o = dir.join(out);
        let mut args = vec![
            "track",
            "import",
            input.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&args)
    };
    let g = from(&gpx, "new/a.csv", &[]);
    let c = from(&csv, "b.csv", &[]);
    assert_eq!(c["format"], "lat_lon_csv");
    assert_eq!(c["closed"], true);
    let (lg, lc) = (
        g["length_m"].as_f64().unwrap(),
        c["length_m"].as_f64().unwrap(),
    );
    assert!((lg - lc).abs() < 0.5, "{lg} vs {lc}");
    let open = from(&csv, "c.csv", &["--open"]);
    assert_eq!(open["closed"], false);
    let junk = dir.join("junk.csv");
    std::fs::write(&junk, "when,where\n1,2\n").unwrap();
    let e = fails(&[
        "track",
        "import",
        junk.to_str().unwrap(),
        "--out",
        dir.join("j.csv").to_str().unwrap(),
    ]);
    assert!(
        e.contains("'when', 'where'") && e.contains("Latitude") && e.contains("x_m"),
        "{e}"
    );
    assert!(!dir.join("j.csv").exists(), "nothing written");
}

/// The scenario's optimum as the CLI prints it and as the app shows it (the
/// headless app through kittest: the lap panel's figures), for the team's car.
#[cfg(feature = "gui")]
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn the_app_shows_the_cli_optimum_for_the_teams_car_and_circuit() {
    let dir = team("own-app");
    let scenario = dir.join("scenario.toml");
    let dp = json(&[
        "optimize",
        "strategy",
        "--method",
        "dp",
        "--scenario",
        scenario.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(dp["feasible"], true);
    assert_eq!(dp["vehicle"], "My Prototype");
    assert_eq!(dp["track"], "oval");
    let shot = dir.join("app.png");
    let shown = json(&[
        "screenshot",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        shot.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(shown["state"], "optimum");
    assert_eq!(shown["legal"], true);
    assert_eq!(shown["vehicle"], "My Prototype");
    assert_eq!(shown["track"], "oval");
    let (cli_j, app_j) = (
        dp["energy_j"].as_f64().unwrap(),
        shown["energy_j"].as_f64().unwrap(),
    );
    assert!(
        (cli_j - app_j).abs() < 1e-6 * cli_j,
        "CLI {cli_j} J, app {app_j} J"
    );
    let img = image::open(&shot).unwrap();
    assert_eq!((img.width(), img.height()), (1600, 900));
    // The briefing of the same plan renders.
    let sheet = dir.join("briefing.png");
    assert!(
        ecolap(&[
            "briefing",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            sheet.to_str().unwrap()
        ])
        .status
        .success()
    );
    assert!(image::open(&sheet).unwrap().width() > 1000);

    // The app opened on the file: everything it shows is for the team's car.
    let mut h = ecolap::app::harness(1400, 860, ecolap::session::state::Settings::default());
    h.run_steps(2);
    h.state_mut().session.open_scenario(&scenario);
    assert!(
        h.state()
            .session
            .message
            .contains("My Prototype at 95.0 kg on oval"),
        "{}",
        h.state().session.message
    );
    assert!(
        h.state_mut()
            .session
            .wait_for_optimum(std::time::Duration::from_secs(120))
    );
    h.run_steps(3);
    let s = &h.state().session;
    assert_eq!(s.title(), "ecolap — My Prototype on oval");
    let r = &s.results;
    assert!((r.lap.energy_j - cli_j).abs() < 1e-6 * cli_j);
    // The braking tab's function is this car's own optimum, inside its envelope.
    let max_brake = r.scenario.powertrain.max_brake_torque_nm(10.0);
    assert!(
        r.scenario
            .braking_torque
            .values_nm()
            .iter()
            .all(|t| -t <= max_brake + 1e-9)
    );
    // The Car section: twice the rolling coefficient doubles A, and the optimum
    // follows (more energy); a higher motor resistance costs energy too.
    let (a0, e0) = (r.scenario.vehicle.resistance.a_n, r.lap.energy_j);
    h.state_mut().session.settings.car.rolling_coefficient *= 2.0;
    h.state_mut().session.settings_edited();
    assert!(
        h.state_mut()
            .session
            .wait_for_optimum(std::time::Duration::from_secs(120))
    );
    let r = &h.state().session.results;
    assert!((r.scenario.vehicle.resistance.a_n - 2.0 * a0).abs() < 1e-9);
    assert!(r.lap.energy_j > e0 + 100.0, "{} vs {e0}", r.lap.energy_j);
    assert!(r.verdict.is_legal());
    let e1 = r.lap.energy_j;
    h.state_mut().session.settings.car.motor_resistance_ohm *= 2.0;
    h.state_mut().session.settings_edited();
    assert!(
        h.state_mut()
            .session
            .wait_for_optimum(std::time::Duration::from_secs(120))
    );
    assert!(h.state().session.results.lap.energy_j > e1);
}
