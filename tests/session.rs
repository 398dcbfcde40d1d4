//! The app's session driven directly, with no UI: every action the app offers
//! (edit and re-simulate, set the track, apply a race, save and open a scenario,
//! run an optimiser job and apply its outcome) and the refusals that leave the
//! session as it was.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ecolap::model::Action;
use ecolap::session::state::Settings;
use ecolap::session::worker::{JobKind, Outcome};
use ecolap::session::{Session, SessionError};

mod common;

fn session() -> Session {
    Session::new(Settings::default())
}

/// Polls the session's job until it ends (the job runs on its own thread).
fn finish_job(s: &mut Session) {
    let t0 = Instant::now();
    while !s.poll_job() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the job did not end"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn no_wake() -> Arc<dyn Fn() + Send + Sync> {
    Arc::new(|| {})
}

#[test]
fn the_default_session_runs_a_legal_lap() {
    let s = session();
    assert_eq!(s.settings.strategy.len(), s.base().segment_count());
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    assert!(s.results.lap.energy_j > 30_000.0 && s.results.lap.energy_j < 40_000.0);
}

#[test]
fn a_mass_edit_reruns_the_lap_and_the_braking_run() {
    let mut s = session();
    let (lap_j, braking_j) = (s.results.lap.energy_j, s.results.braking.recovered_energy_j);
    s.settings.mass_kg += 20.0;
    s.resimulate();
    assert_eq!(s.results.scenario.vehicle.mass_kg, s.settings.mass_kg);
    assert!(s.results.lap.energy_j > lap_j, "heavier costs more");
    assert!(
        s.results.braking.recovered_energy_j > braking_j,
        "and carries more into the brake"
    );
    assert!(s.trace_changed);
}

#[test]
fn a_new_track_gets_a_strategy_of_its_length_and_an_unknown_one_is_refused() {
    let mut s = session();
    s.set_track("assen_gp").unwrap();
    assert_eq!(s.results.scenario.track.name, "assen_gp");
    assert_eq!(s.settings.strategy.len(), s.base().segment_count());
    assert!(s.message.contains("assen_gp"), "{}", s.message);
    let before = s.settings.strategy.clone();
    let e = s.set_track("monza").unwrap_err();
    assert!(matches!(e, SessionError::UnknownTrack { .. }), "{e}");
    assert!(
        e.to_string().contains("assen_gp"),
        "names the built-in tracks: {e}"
    );
    assert_eq!(s.settings.strategy, before, "nothing changed");
}

#[test]
fn a_race_is_applied_and_a_bad_one_is_refused_with_its_reason() {
    let mut s = session();
    s.settings.laps = 2;
    s.settings.stops_text = "1200".into();
    s.apply_race().unwrap();
    assert_eq!(s.results.scenario.race.laps, 2);
    assert_eq!(s.settings.strategy.len(), 2 * s.base().segments_per_lap());
    assert_eq!(s.results.lap.stops_made, 2);
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);

    s.settings.stops_text = "12o0".into();
    let e = s.apply_race().unwrap_err();
    assert!(
        matches!(e, SessionError::StopNotANumber { index: 1, .. }),
        "{e}"
    );
    assert!(s.message.contains("'12o0'"), "{}", s.message);
    assert_eq!(
        s.settings.stops_text, "1200",
        "the field shows the race that holds"
    );

    s.settings.stops_text = "1205".into();
    let e = s.apply_race().unwrap_err();
    assert!(matches!(e, SessionError::Race(_)), "{e}");
    assert_eq!(s.results.scenario.race.stops_m, vec![1200.0]);
}

#[test]
fn only_a_new_dwell_keeps_the_strategy() {
    let mut s = session();
    s.settings.stops_text = "1200".into();
    s.apply_race().unwrap();
    let z = s.settings.strategy.clone();
    let time_s = s.results.lap.lap_time_s;
    s.settings.stop_dwell_s = 5.0;
    s.apply_race().unwrap();
    assert_eq!(s.settings.strategy, z);
    assert!((s.results.lap.lap_time_s - time_s - 5.0).abs() < 0.5);
}

#[test]
fn a_saved_scenario_opens_again_with_its_strategy() {
    let dir = common::tmp_dir("session-save");
    let path = dir.join("heavy.toml");
    let mut s = session();
    s.settings.mass_kg = 190.0;
    s.settings.strategy[100] = Action::Coast;
    s.resimulate();
    s.save_scenario(&path).unwrap();
    let saved = s.settings.strategy.clone();

    let mut other = session();
    other.open_scenario(&path);
    assert!(other.message.starts_with("Opened"), "{}", other.message);
    assert_eq!(other.settings.mass_kg, 190.0);
    assert_eq!(other.results.scenario.vehicle.mass_kg, 190.0);
    assert_eq!(other.settings.strategy, saved);

    // A file that is not there is said, and nothing changes.
    other.open_scenario(&dir.join("missing.toml"));
    assert!(other.message.starts_with("Not opened"), "{}", other.message);
    assert_eq!(other.settings.mass_kg, 190.0);
}

#[test]
fn a_scenario_on_an_unknown_track_is_refused() {
    let mut s = session();
    let mut sc = s.results.scenario.clone();
    sc.track.name = "elsewhere".into();
    let e = s.apply_scenario(&sc, None).unwrap_err();
    assert!(matches!(e, SessionError::NotBuiltinTrack { .. }), "{e}");
    assert_eq!(s.results.scenario.track.name, "assen_eco");
}

#[test]
fn a_dp_job_lands_a_legal_strategy_that_costs_less() {
    let mut s = session();
    let before_j = s.results.lap.energy_j;
    s.start_job(JobKind::StrategyDp, no_wake());
    finish_job(&mut s);
    assert!(
        s.message.starts_with("Applied the optimal strategy"),
        "{}",
        s.message
    );
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    assert!(
        s.results.lap.energy_j < before_j,
        "{} ≥ {before_j}",
        s.results.lap.energy_j
    );
}

#[test]
fn a_strategy_that_no_longer_fits_is_not_applied() {
    let mut s = session();
    let z = s.settings.strategy.clone();
    s.apply_outcome(Outcome::Strategy {
        z: vec![Action::Drive; 10],
        energy_j: 1.0,
        feasible: true,
    });
    assert!(s.message.contains("no longer fits"), "{}", s.message);
    assert_eq!(s.settings.strategy, z);
    s.apply_outcome(Outcome::Strategy {
        z: vec![Action::Coast; z.len()],
        energy_j: 1.0,
        feasible: false,
    });
    assert!(s.message.contains("No strategy meets"), "{}", s.message);
    assert_eq!(s.settings.strategy, z);
}

#[test]
fn a_new_job_cancels_the_running_one() {
    let mut s = session();
    s.start_job(JobKind::StrategyGa, no_wake());
    let first = s.job.as_ref().unwrap().cancel.clone();
    s.start_job(JobKind::BrakingGa, no_wake());
    assert!(
        first.load(std::sync::atomic::Ordering::Relaxed),
        "the stale job was told to stop"
    );
    finish_job(&mut s);
    assert!(
        s.message.starts_with("Applied the optimal braking torque"),
        "{}",
        s.message
    );
}
