//! Recalibration from a logged run: a log made by the simulator
//! from a car whose road load, drive efficiency and mass differ from the default,
//! with a logger's noise (GPS ±2 m, speed ±0.2 km/h, current ±0.5 A), gives those
//! parameters back; the vehicle file written from the fit is read by `--vehicle`.

use ecolap::fit::gps_match::place_on_track;
use ecolap::fit::lap_fit::fit_lap;
use ecolap::io::log_csv::Log;
use ecolap::model::{Action, Scenario};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

mod common;

/// A calibration run as a team drives one: full torque up to 28 km/h, then coast
/// down to 6 km/h, over and over, for the scenario's laps (the switches placed on
/// the 10 m segments by simulating the car up to each).
fn calibration_plan(s: &Scenario) -> Vec<Action> {
    let n = s.segments_per_lap() * s.race.laps;
    let course = ecolap::sim::Course::new(s);
    let mut z = vec![Action::Coast; n];
    z[0] = Action::Drive;
    let mut trace = Vec::new();
    let mut stale = true;
    for k in 1..n {
        if stale {
            trace.clear();
            ecolap::sim::simulate_lap(
                s,
                &course,
                &z,
                ecolap::sim::BrakeMode::Regenerative,
                Some(&mut trace),
            );
            stale = false;
        }
        let at = s.segment_start_m(k);
        let i = trace.partition_point(|p| p.s_m < at).min(trace.len() - 1);
        let kmh = 3.6 * trace[i].speed_mps;
        let driving = z[k - 1] == Action::Drive;
        let drive = if driving { kmh < 28.0 } else { kmh < 6.0 };
        if drive {
            z[k..].fill(Action::Coast);
            z[k] = Action::Drive;
            stale = true;
        }
    }
    z
}

/// The true car: A +12 %, B −10 %, C +25 %, a drive 6 % less efficient, 170 kg.
fn true_car() -> Scenario {
    let mut s = common::race(3, &[]);
    let r = &mut s.vehicle.resistance;
    r.a_n *= 1.12;
    r.b_n_per_mps *= 0.90;
    r.c_n_per_mps2 *= 1.25;
    s.vehicle.drive_efficiency_scale = 0.94;
    s.vehicle.mass_kg = 170.0;
    s
}

/// The true car's run as a GPS logger writes it at 5 Hz, with noise.
fn noisy_log(truth: &Scenario, seed: u64) -> String {
    let z = calibration_plan(truth);
    let proj = truth.track.geo.as_ref().unwrap().projector().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let gps = Normal::new(0.0, 2.0).unwrap();
    let speed = Normal::new(0.0, 0.2).unwrap();
    let current = Normal::new(0.0, 0.5).unwrap();
    let (csv, _) = common::log_csv(truth, &z, 5.0, |t, v, d, w| {
        let p = truth.track.sample_at(d);
        let (lat, lon) = proj
            .to_geographic(p.x_m + gps.sample(&mut rng), p.y_m + gps.sample(&mut rng))
            .unwrap();
        let kmh = (3.6 * v + speed.sample(&mut rng)).max(0.0);
        let amps = w / 48.0 + current.sample(&mut rng);
        format!("{t:.2},{kmh:.2},{lat:.8},{lon:.8},48.0,{amps:.3}\n")
    });
    let body = csv.split_once('\n').unwrap().1;
    format!("time_s,speed_kmh,latitude_deg,longitude_deg,voltage_v,current_a\n{body}")
}

/// Over four noise seeds: A and the drive's efficiency within 3 % of the truth;
/// B and C, which a lap's coasting over 6–28 km/h cannot tell apart at this noise
/// (their standard errors are about 9 % and 26 %), within 4 of their standard
/// errors; the road-load force they make together within 1 % at every speed
/// coasted; and the fitted car's lap energy on the default plan within 0.5 %.
#[test]
fn a_noisy_log_gives_back_the_cars_parameters() {
    let truth = true_car();
    let mut fit_scenario = common::race(3, &[]);
    fit_scenario.vehicle.mass_kg = 170.0;
    let r = truth.vehicle.resistance;
    let force = |a: f64, b: f64, c: f64, v: f64| a + b * v + c * v * v;
    for seed in 5..9 {
        let mut log = Log::parse("calibration.csv", &noisy_log(&truth, seed)).unwrap();
        place_on_track(&mut log, &fit_scenario.track).unwrap();
        let fit = fit_lap(&log, &fit_scenario).unwrap();
        for (what, got, se, want, within_3_pct) in [
            ("A", fit.a_n, fit.a_stderr_n, r.a_n, true),
            (
                "B",
                fit.b_n_per_mps,
                fit.b_stderr_n_per_mps,
                r.b_n_per_mps,
                false,
            ),
            (
                "C",
                fit.c_n_per_mps2,
                fit.c_stderr_n_per_mps2,
                r.c_n_per_mps2,
                false,
            ),
            (
                "drive efficiency scale",
                fit.drive_efficiency_scale,
                fit.drive_efficiency_stderr,
                0.94,
                true,
            ),
        ] {
            let err = (got - want) / want;
            println!(
                "seed {seed}: {what}: {got:.5} ± {se:.5} (true {want:.5}, {:+.2} %)",
                100.0 * err
            );
            assert!(
                !within_3_pct || err.abs() < 0.03,
                "seed {seed}: {what}: {got} vs {want} ({:+.2} %)",
                100.0 * err
            );
            // The standard error is honest: the truth within 4 of them.
            assert!(
                (got - want).abs() < 4.0 * se,
                "seed {seed}: {what}: {got} ± {se} vs {want}"
            );
        }
        assert!(
            fit.coast_speed_min_kmh < 8.0 && fit.coast_speed_max_kmh > 26.0,
            "{fit:?}"
        );
        for kmh in [8.0, 12.0, 16.0, 20.0, 24.0, 28.0] {
            let v = kmh / 3.6;
            let want = force(r.a_n, r.b_n_per_mps, r.c_n_per_mps2, v);
            let got = force(fit.a_n, fit.b_n_per_mps, fit.c_n_per_mps2, v);
            assert!(
                (got - want).abs() < 0.01 * want,
                "seed {seed}: road load at {kmh} km/h: {got:.3} N vs {want:.3} N"
            );
        }
        // The fitted car predicts the default lap's energy.
        let mut lap_truth = truth.clone();
        lap_truth.race = Scenario::default_embedded().race;
        let mut lap_fit = lap_truth.clone();
        lap_fit.vehicle = fit.vehicle(&fit_scenario.vehicle).unwrap();
        let z = common::pulse_and_glide(&lap_truth);
        let course = ecolap::sim::Course::new(&lap_truth);
        let brake = ecolap::sim::BrakeMode::Regenerative;
        let e_true = ecolap::sim::simulate_lap(&lap_truth, &course, &z, brake, None).energy_j;
        let e_fit = ecolap::sim::simulate_lap(&lap_fit, &course, &z, brake, None).energy_j;
        println!("seed {seed}: lap energy {e_fit:.1} J fitted, {e_true:.1} J true");
        assert!(
            (e_fit - e_true).abs() < 0.005 * e_true,
            "seed {seed}: {e_fit} vs {e_true}"
        );
    }
}

#[test]
fn fit_lap_writes_a_vehicle_file_the_simulator_reads() {
    let dir = common::tmp_dir("fit-lap");
    let log = dir.join("calibration.csv");
    std::fs::write(&log, noisy_log(&true_car(), 6)).unwrap();
    let out = dir.join("fitted.toml");
    let r = common::json(&[
        "fit",
        "lap",
        log.to_str().unwrap(),
        "--mass-kg",
        "170",
        "--laps",
        "3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let a = r["a_n"].as_f64().unwrap();
    assert!((a - 6.07 * 1.12).abs() < 0.03 * 6.07 * 1.12, "{r}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("fit lap") && text.contains("drive_efficiency_scale"),
        "{text}"
    );
    let sim = common::json(&[
        "simulate",
        "lap",
        "--vehicle",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(sim["energy_j"].as_f64().unwrap() > 0.0, "{sim}");
    // A log with hardly any coasting is refused, and no file is written.
    let narrow = dir.join("narrow.csv");
    std::fs::write(
        &narrow,
        "time_s,speed_kmh,distance_m,power_w\n0,20,0,0\n1,20,5.6,0\n",
    )
    .unwrap();
    let never = dir.join("never.toml");
    let e = common::fails(&[
        "fit",
        "lap",
        narrow.to_str().unwrap(),
        "--out",
        never.to_str().unwrap(),
    ]);
    assert!(e.contains("narrow.csv") && e.contains("coasting"), "{e}");
    assert!(!never.exists());
}
