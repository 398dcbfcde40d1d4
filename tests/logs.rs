//! Logged laps (issue 14): a log made by the simulator from a known strategy is
//! cut into its laps with the energy and time the simulator gave, and the driver's
//! actions replayed from it are that strategy; a plan compared with it shows where
//! the two differ.

use ecolap::fit::compare::compare;
use ecolap::fit::log_laps::laps;
use ecolap::io::log_csv::Log;
use ecolap::model::Action;
use ecolap::sim::{BrakeMode, Course, lap_splits, simulate_lap};

mod common;

const BRAKE: BrakeMode = BrakeMode::Regenerative;

/// The simulator's trace of `z`, as a logger would write it at `hz`.
fn log_of(
    s: &ecolap::model::Scenario,
    z: &[Action],
    hz: f64,
) -> (Log, Vec<ecolap::sim::TracePoint>) {
    let mut tr = Vec::new();
    simulate_lap(s, &Course::new(s), z, BRAKE, Some(&mut tr));
    let mut csv = String::from("time_s,speed_mps,distance_m,power_w\n");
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
        csv.push_str(&format!(
            "{t},{},{},{}\n",
            mix(a.speed_mps, b.speed_mps),
            mix(a.s_m, b.s_m),
            b.electric_power_w
        ));
        t += 1.0 / hz;
    }
    let p = tr.last().unwrap();
    csv.push_str(&format!("{end},{},{},0\n", p.speed_mps, p.s_m));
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
