//! The app's session driven directly, with no UI: every action the app offers
//! (edit and re-simulate, set the track, apply a race, save and open a scenario,
//! run an optimiser job and apply its outcome) and the refusals that leave the
//! session as it was.

use std::time::{Duration, Instant};

use ecolap::model::Action;
use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
use ecolap::session::live::LiveState;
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

/// Lets the live optimum land (the DP runs on the worker).
fn settle(s: &mut Session) {
    assert!(
        s.wait_for_optimum(Duration::from_secs(120)),
        "the optimum did not land"
    );
}

/// The DP's energy for a scenario, solved directly.
fn dp_energy_j(s: &Session) -> f64 {
    let scenario = s.settings.scenario(s.base());
    optimize_strategy_dp(&scenario, s.settings.brake_mode(), &DpSettings::default())
        .summary
        .energy_j
}

/// Independent answer: the default lap costs 30–40 kJ (its legality is ecolap's own check).
#[test]
fn the_default_session_runs_a_legal_lap() {
    let s = session();
    assert_eq!(s.settings.strategy.len(), s.base().segment_count());
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    assert!(s.results.lap.energy_j > 30_000.0 && s.results.lap.energy_j < 40_000.0);
}

/// Independent answer: a heavier car costs more on the same plan and carries more into the brake.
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

/// Independent answer: an unknown track is refused, naming the built-in ones, and nothing changes.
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

/// Independent answer: a two-lap race with a stop applies; '12o0' and a stop at 1205 m are refused.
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

/// Independent answer: a 5 s dwell adds 5 s to the lap and keeps the strategy.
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

/// Self-consistency: a round trip (opened against saved); failed opens against the state before.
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

    // A file that is not there is said, and nothing changes; nor does one that
    // is there but broken, half-way through its fields.
    other.open_scenario(&dir.join("missing.toml"));
    assert!(other.message.starts_with("Not opened"), "{}", other.message);
    assert_eq!(other.settings.mass_kg, 190.0);
    let broken = dir.join("broken.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let cut = text
        .replace("mass_kg = 190.0", "mass_kg = 150.0")
        .replace("laps = 1", "laps = \"many\"");
    std::fs::write(&broken, cut).unwrap();
    let before = (other.settings.clone(), other.results.lap.energy_j);
    other.open_scenario(&broken);
    assert!(other.message.contains("broken.toml"), "{}", other.message);
    assert_eq!(other.settings.mass_kg, before.0.mass_kg);
    assert_eq!(other.settings.strategy, before.0.strategy);
    assert_eq!(other.results.lap.energy_j, before.1);
}

/// Self-consistency: the DP job's plan against the default plan's energy and ecolap's rule check.
#[test]
fn a_dp_job_lands_a_legal_strategy_that_costs_less() {
    let mut s = session();
    let before_j = s.results.lap.energy_j;
    s.start_job(JobKind::StrategyDp);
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

/// Independent answer: a wrong-length or an infeasible outcome is not applied.
#[test]
fn a_strategy_that_no_longer_fits_is_not_applied() {
    let mut s = session();
    let z = s.settings.strategy.clone();
    s.apply_outcome(Outcome::Strategy {
        z: vec![Action::Drive; 10],
        energy_j: 1.0,
        feasible: true,
        priced: None,
    });
    assert!(s.message.contains("was not applied"), "{}", s.message);
    assert_eq!(s.settings.strategy, z);
    s.apply_outcome(Outcome::Strategy {
        z: vec![Action::Coast; z.len()],
        energy_j: 1.0,
        feasible: false,
        priced: None,
    });
    assert!(s.message.contains("No strategy meets"), "{}", s.message);
    assert_eq!(s.settings.strategy, z);
}

/// Independent answer: a new job cancels the stale one, and the new one's outcome lands.
#[test]
fn a_new_job_cancels_the_running_one() {
    let mut s = session();
    s.start_job(JobKind::StrategyGa);
    let first = s.job.as_ref().unwrap().cancel.clone();
    s.start_job(JobKind::BrakingGa);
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

/// Self-consistency: the optimum against the DP solved directly; the difference against e1 − e0.
#[test]
fn the_optimum_follows_a_mass_edit_and_shows_its_difference_from_the_baseline() {
    let mut s = session();
    assert_eq!(
        s.live_state(),
        &LiveState::Pending,
        "follow is on by default"
    );
    settle(&mut s);
    assert!(
        matches!(s.live_state(), LiveState::Optimal { .. }),
        "{:?}",
        s.live_state()
    );
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    let e0 = s.results.lap.energy_j;
    assert!((e0 - dp_energy_j(&s)).abs() < 1e-6, "the DP optimum: {e0}");
    s.pin_baseline();
    s.settings.mass_kg += 5.0;
    s.settings_edited();
    assert_eq!(
        s.live_state(),
        &LiveState::Pending,
        "out of date until the DP lands"
    );
    settle(&mut s);
    assert!(matches!(s.live_state(), LiveState::Optimal { .. }));
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    let e1 = s.results.lap.energy_j;
    assert!((e1 - dp_energy_j(&s)).abs() < 1e-6, "the new optimum: {e1}");
    // (Whether weight costs or saves depends on the model: its resistance does
    // not grow with mass, so a heavier car glides further; see assets/README.md.)
    assert!(
        (e1 - e0).abs() > 1.0,
        "5 kg change the optimum: {e1} vs {e0}"
    );
    let d = s.difference().expect("a baseline is pinned");
    assert!((d.race_energy_j.expect("the same shape") - (e1 - e0)).abs() < 1e-9);
    assert!((d.energy_pct - 100.0 * (e1 - e0) / e0).abs() < 1e-9);
}

/// Independent answer: an edit after a pause starts its optimum at the next
/// tick; an edit hard on another's heels waits the debounce (and the first's
/// run is cancelled).
#[test]
fn an_edit_after_a_pause_starts_at_once_and_a_quick_second_waits_the_debounce() {
    use ecolap::session::live::DEBOUNCE;
    let mut s = session();
    settle(&mut s);
    std::thread::sleep(DEBOUNCE);
    s.settings.lap_time_limit_s = 330.0;
    s.settings_edited();
    assert_eq!(s.tick(Instant::now()), None, "started at once");
    assert!(s.optimum_pending());
    s.settings.lap_time_limit_s = 335.0;
    s.settings_edited();
    let wait = s.tick(Instant::now()).expect("the second edit waits");
    assert!(wait > DEBOUNCE / 2 && wait <= DEBOUNCE, "{wait:?}");
    settle(&mut s);
    assert_eq!(s.results.scenario.limits.lap_time_max_s, 335.0);
    assert!((s.results.lap.energy_j - dp_energy_j(&s)).abs() < 1e-6);
}

/// Self-consistency: the landed optimum against the DP solved directly for the newer 350 s limit.
#[test]
fn an_edit_during_a_running_optimum_cancels_it_and_the_newer_one_wins() {
    let mut s = session();
    settle(&mut s);
    s.settings.lap_time_limit_s = 330.0;
    s.settings_edited();
    // Past the debounce: the DP for 330 s starts.
    s.tick(Instant::now() + Duration::from_secs(1));
    assert!(s.optimum_pending());
    s.settings.lap_time_limit_s = 350.0;
    s.settings_edited();
    settle(&mut s);
    assert!(matches!(s.live_state(), LiveState::Optimal { .. }));
    assert_eq!(s.results.scenario.limits.lap_time_max_s, 350.0);
    assert!(
        (s.results.lap.energy_j - dp_energy_j(&s)).abs() < 1e-6,
        "the 350 s optimum landed"
    );
    assert!(s.results.lap.lap_time_s > 342.0, "it uses the longer limit");
}

/// Independent answer: with follow off the plan stays, and a 300 s limit is named broken.
#[test]
fn with_follow_off_the_strategy_stays_and_a_broken_rule_is_named() {
    let mut s = session();
    s.set_follow(false);
    let z = s.settings.strategy.clone();
    s.settings.lap_time_limit_s = 300.0;
    s.settings_edited();
    s.wait_for_optimum(Duration::from_secs(60));
    assert_eq!(s.live_state(), &LiveState::Off);
    assert_eq!(s.settings.strategy, z, "the user's strategy stays");
    assert!(
        s.results.verdict.rules().contains(&"time_over"),
        "{:?}",
        s.results.verdict
    );
}

/// Self-consistency: the GA's braking optimum against the torque in use, and again once applied.
#[test]
fn a_vehicle_edit_brings_the_braking_optimum_to_use() {
    let mut s = session();
    s.set_follow(false);
    s.settings.mass_kg = 180.0;
    s.settings.torque_nm = vec![-10.0; s.settings.torque_nm.len()];
    s.settings_edited();
    assert!(
        s.braking_optimum.is_none(),
        "the old vehicle's optimum is gone"
    );
    s.wait_for_optimum(Duration::from_secs(60));
    let o = s
        .braking_optimum
        .clone()
        .expect("the braking optimum landed");
    // The GA's optimum is at least as good as the torque function in use.
    assert!(o.recovered_energy_j > s.results.braking.recovered_energy_j + 100.0);
    s.use_braking_optimum();
    assert_eq!(s.settings.torque_nm, o.torque_nm);
    let got = s.results.braking.recovered_energy_j;
    assert!(
        (got - o.recovered_energy_j).abs() < 1e-6,
        "{got} vs {}",
        o.recovered_energy_j
    );
}

/// Self-consistency: the GA against the DP's landed optimum, and undo against the DP's plan.
#[test]
#[ignore = "slow tier: .ci/run runs it with --ignored"]
fn a_ga_result_shows_its_gap_to_the_dp_and_can_be_undone() {
    let mut s = session();
    settle(&mut s);
    let dp_z = s.settings.strategy.clone();
    let dp_j = s.results.lap.energy_j;
    s.start_job(JobKind::StrategyGa);
    finish_job(&mut s);
    assert_eq!(s.last_feasible, Some(true));
    let gap = s.ga_gap().expect("the DP of the same scenario is known");
    assert_eq!(gap.dp_j, dp_j);
    // The DP is optimal on its 0.01 m/s speed grid (halving it moves the lap by
    // 60 J, 0.17 %), so the band GA may land a little under it, never far.
    assert!(gap.ga_j >= 0.998 * dp_j, "the DP is the optimum: {gap:?}");
    assert!(
        gap.ga_j <= 1.005 * dp_j,
        "the band GA reaches the DP: {gap:?}"
    );
    assert_eq!(
        s.results.lap.energy_j, gap.ga_j,
        "the GA's strategy is applied"
    );
    assert_eq!(s.live_state(), &LiveState::Replaced);
    s.undo_last_applied();
    assert_eq!(s.settings.strategy, dp_z, "the DP's strategy is back");
    assert_eq!(s.results.lap.energy_j, dp_j);
    assert!(s.undo().is_none());
}

/// Independent answer: a result for a scenario edited meanwhile is not applied.
#[test]
fn a_result_for_a_scenario_edited_meanwhile_is_not_applied() {
    let mut s = session();
    s.set_follow(false);
    s.start_job(JobKind::StrategyDp);
    s.settings.mass_kg = 190.0;
    s.settings_edited();
    let z = s.settings.strategy.clone();
    finish_job(&mut s);
    assert!(s.message.contains("was not applied"), "{}", s.message);
    assert_eq!(s.settings.strategy, z);
}

/// Independent answer: the GP course and its 750 s limit are taken; its optimum runs over 4000 m.
#[test]
fn a_scenario_for_the_gp_course_switches_to_it_with_its_long_lap_time() {
    let mut s = session();
    let mut sc = s.results.scenario.clone();
    sc.track = ecolap::model::Track::builtin("assen_gp").unwrap().unwrap();
    sc.limits.lap_time_max_s = 750.0;
    s.apply_scenario(&sc, None).unwrap();
    assert_eq!(s.results.scenario.track.name, "assen_gp");
    assert_eq!(s.settings.track, "assen_gp");
    assert_eq!(s.results.scenario.limits.lap_time_max_s, 750.0);
    assert_eq!(s.settings.strategy.len(), s.base().segment_count());
    settle(&mut s);
    assert!(s.results.verdict.is_legal(), "{:?}", s.results.verdict);
    assert!(s.results.lap.distance_m > 4000.0);
}

/// Self-consistency: a round trip: the opened strategy against the saved one, kept by the open.
#[test]
fn an_opened_scenario_keeps_its_strategy_and_session_actions_are_not_edits() {
    let dir = common::tmp_dir("session-open-follow");
    let path = dir.join("mine.toml");
    let mut s = session();
    s.set_follow(false);
    s.settings.mass_kg = 172.0;
    s.settings.strategy[120] = Action::Coast;
    s.settings_edited();
    s.save_scenario(&path).unwrap();
    let mine = s.settings.strategy.clone();

    let mut other = session();
    settle(&mut other);
    other.open_scenario(&path);
    // The app looks for edits after every frame: the open itself is none.
    other.settings_edited();
    other.wait_for_optimum(Duration::from_secs(60));
    assert_eq!(other.settings.mass_kg, 172.0);
    assert_eq!(
        other.settings.strategy, mine,
        "the file's strategy is shown as it is"
    );
    assert_eq!(other.live_state(), &LiveState::Replaced);
}

/// Independent answer: a stale torque is not applied; undo lasts until the scenario is edited.
#[test]
fn a_torque_for_a_vehicle_edited_meanwhile_is_not_applied_and_undo_is_per_scenario() {
    let mut s = session();
    s.set_follow(false);
    let torque = s.settings.torque_nm.clone();
    s.start_job(JobKind::BrakingGa);
    s.settings.mass_kg = 200.0;
    s.settings_edited();
    finish_job(&mut s);
    assert!(s.message.contains("was not applied"), "{}", s.message);
    assert_eq!(s.settings.torque_nm, torque);

    s.start_job(JobKind::StrategyDp);
    finish_job(&mut s);
    assert!(s.undo().is_some(), "the DP's strategy can be undone");
    s.settings.torque_nm[3] -= 1.0;
    s.settings_edited();
    assert!(s.undo().is_none(), "not once the scenario changed");
}

/// Self-consistency: price and optimum against the DP solved directly, the report against the new
/// settings; only the hand-made 10 m flip is placed independently.
#[test]
fn a_drivability_edit_re_optimises_keeps_the_plan_drivable_and_shows_its_price() {
    let mut s = session();
    settle(&mut s);
    assert!(
        s.results.drivability.is_drivable(),
        "{:?}",
        s.results.drivability
    );
    let p = s.price().expect("the default asks for drivability");
    let free = optimize_strategy_dp(
        &s.settings.scenario(s.base()).unconstrained(),
        s.settings.brake_mode(),
        &DpSettings::default(),
    );
    assert!((p.unconstrained_j - free.summary.energy_j).abs() < 1e-6);
    assert!((p.extra_j - (s.results.lap.energy_j - free.summary.energy_j)).abs() < 1e-6);
    assert!(p.extra_j > 0.0, "drivability costs: {p:?}");
    let e30 = s.results.lap.energy_j;
    s.settings.min_action_m = 50.0;
    s.settings.time_margin_s = 5.0;
    s.settings_edited();
    assert_eq!(s.live_state(), &LiveState::Pending);
    assert!(
        s.price().is_none(),
        "no price for a plan of another scenario"
    );
    settle(&mut s);
    let d = &s.results.drivability;
    assert!(d.is_drivable(), "{:?}", d.faults());
    assert!(d.shortest_free_run_m.unwrap() >= 50.0);
    assert!(d.margin_s >= 5.0 - 1e-3);
    assert!((s.results.lap.energy_j - dp_energy_j(&s)).abs() < 1e-6);
    assert!(s.results.lap.energy_j > e30);
    // A hand edit of the strategy (a 10 m flip inside a run) is not the priced
    // plan any more, and is named as not drivable.
    let mut z = s.settings.strategy.clone();
    let rules = s.results.scenario.segment_rules();
    let free = |k: usize| rules[k] == ecolap::model::SegmentRule::Free;
    let k = (1..z.len() - 1)
        .find(|&k| free(k - 1) && free(k) && free(k + 1) && z[k - 1] == z[k] && z[k] == z[k + 1])
        .expect("a run of three free segments");
    z[k] = if z[k] == Action::Drive {
        Action::Coast
    } else {
        Action::Drive
    };
    s.set_follow(false);
    s.settings.strategy = z;
    s.resimulate();
    assert!(s.price().is_none());
    let at_m = s.results.scenario.segment_start_m(k);
    assert!(
        s.results
            .drivability
            .short_runs
            .iter()
            .any(|r| (r.from_m - at_m).abs() < 1e-9),
        "{:?}",
        s.results.drivability.short_runs
    );
    assert!(!s.results.drivability.is_drivable());
}

/// While an edit's optimum is on its way the lap panel shows the last legal
/// result, marked out of date, never the old plan re-run on the new scenario
/// (which a much heavier car cannot finish in time); the new optimum then shows.
#[test]
fn an_edit_shows_the_last_legal_result_until_its_optimum_lands() {
    let mut s = session();
    settle(&mut s);
    let before = s.panel_figures();
    assert!(before.legal && !before.stale);
    s.settings.mass_kg = 320.0;
    s.settings_edited();
    assert!(matches!(s.live_state(), LiveState::Pending));
    assert!(
        !s.results.verdict.is_legal(),
        "the old plan on the heavier car breaks a rule (the case the panel must not show)"
    );
    let shown = s.panel_figures();
    assert!(shown.stale && shown.legal, "{shown:?}");
    assert_eq!(shown.lap, before.lap);
    settle(&mut s);
    let after = s.panel_figures();
    assert!(!after.stale && after.legal);
    assert!(after.lap.energy_j > before.lap.energy_j);
}

/// A pinned 1-lap baseline against a 7-lap race: no race percentage across the
/// shapes, the energy per lap compared, and both shapes named.
#[test]
fn a_baseline_of_another_shape_is_compared_per_lap() {
    let mut s = session();
    settle(&mut s);
    s.pin_baseline();
    let one_lap_j = s.results.lap.energy_j;
    s.settings.laps = 7;
    s.settings_edited();
    settle(&mut s);
    let d = s.difference().expect("pinned");
    assert_eq!(d.race_energy_j, None);
    assert_eq!(d.time_s, None);
    assert_eq!(d.shapes.as_deref(), Some("baseline 1 lap, now 7 laps"));
    let per_lap = s.results.lap.energy_j / 7.0;
    assert!((d.lap_energy_j - (per_lap - one_lap_j)).abs() < 1e-9);
    assert!(
        d.energy_pct.abs() < 50.0,
        "not the +600 % of a race against a lap"
    );
}

/// Undo puts the scenario back as it was before the edit (its optimum too) and
/// leaves the view alone; redo brings the edit back; a drag is one step.
#[test]
fn undo_and_redo_walk_the_scenario_edits() {
    let mut s = session();
    settle(&mut s);
    let e0 = s.results.lap.energy_j;
    assert!(!s.history().can_undo());
    s.settings.mass_kg = 180.0;
    s.settings_edited();
    // The rest of the same drag, within the coalescing window: the same step.
    s.settings.mass_kg = 185.0;
    s.settings_edited();
    settle(&mut s);
    let e1 = s.results.lap.energy_j;
    s.settings.yaw_deg += 30.0;
    s.settings_edited();
    let yaw = s.settings.yaw_deg;
    assert!(s.undo_edit());
    settle(&mut s);
    assert_eq!(s.settings.mass_kg, 164.5);
    assert_eq!(s.settings.yaw_deg, yaw, "the view stays");
    assert!((s.results.lap.energy_j - e0).abs() < 1e-6);
    assert!(!s.history().can_undo(), "the drag was one step");
    assert!(s.redo_edit());
    settle(&mut s);
    assert_eq!(s.settings.mass_kg, 185.0);
    assert!((s.results.lap.energy_j - e1).abs() < 1e-6);
    assert!(!s.redo_edit());
    assert!(s.message.starts_with("Redone"), "{}", s.message);
}

/// A race set up in two edits (a stop, then seven laps): whatever the panel
/// shows while the optimum is on its way is a legal result of its own scenario.
#[test]
fn the_last_legal_result_is_legal_for_its_own_race() {
    let mut s = session();
    settle(&mut s);
    s.settings.stops_text = "1200".into();
    s.settings_edited();
    s.settings.laps = 7;
    s.settings_edited();
    let f = s.panel_figures();
    assert!(f.legal);
    assert_eq!(f.lap.stops_made as usize, f.laps * f.stops_per_lap, "{f:?}");
    // One edit at a time, the optimum landing in between: what shows while the
    // next optimum is computed is the one before the edit (one lap with a stop),
    // not the new race's interim plan.
    let mut s = session();
    settle(&mut s);
    s.settings.stops_text = "1200".into();
    s.settings_edited();
    settle(&mut s);
    let one_lap = s.panel_figures();
    s.settings.laps = 7;
    s.settings_edited();
    let f = s.panel_figures();
    assert!(f.stale && f.legal);
    assert_eq!(f.laps, 1, "the result before the edit: {f:?}");
    assert_eq!(f.lap, one_lap.lap);
    assert_eq!(f.lap.stops_made as usize, f.laps * f.stops_per_lap, "{f:?}");
    settle(&mut s);
    let f = s.panel_figures();
    assert!(f.legal && !f.stale);
    assert_eq!(f.lap.stops_made, 7);
}

/// The Race day tab reads a logger that writes no header by its column map (as
/// `race follow --columns`): the same race, the same finish as with a header;
/// a map it cannot read is refused by name.
#[test]
fn the_race_day_tab_follows_a_headerless_logger_by_its_column_map() {
    use ecolap::session::race::RaceSource;
    let example = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/logs/example_race.csv");
    let text = std::fs::read_to_string(example).expect("the example log");
    // time_s,speed_kmh,distance_m,power_w,energy_j, rewritten without its header
    // and in another order, with a column the map ignores.
    let rows: Vec<String> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},{},7,{},{}", f[4], f[0], f[2], f[1], f[3])
        })
        .collect();
    let dir = common::tmp_dir("headerless-race");
    let headerless = dir.join("race.csv");
    std::fs::write(&headerless, rows.join("\n") + "\n").unwrap();
    let follow = |path: &str, columns: &str| {
        let mut s = Session::new(Settings {
            laps: 3,
            stops_text: "1200".into(),
            ..Settings::default()
        });
        s.race.form.columns = columns.into();
        s.follow_race(RaceSource::File {
            path: path.into(),
            replay_speed: Some(0.0),
        });
        let t0 = Instant::now();
        while s.race.finish.is_none() && s.race.active() {
            assert!(t0.elapsed() < Duration::from_secs(120), "{}", s.message);
            std::thread::sleep(Duration::from_millis(10));
            s.race.tick();
        }
        (s.race.finish, s.race.laps.len(), s.message.clone())
    };
    let (with_header, laps, msg) = follow(example, "");
    let with_header = with_header.unwrap_or_else(|| panic!("no finish: {msg}"));
    let (mapped, mapped_laps, msg) = follow(
        headerless.to_str().unwrap(),
        "energy_j=1,time=2,distance_m=3,ignore=4,speed_kmh=5,power_w=6",
    );
    let mapped = mapped.unwrap_or_else(|| panic!("no finish: {msg}"));
    assert_eq!(laps, 3);
    assert_eq!(mapped_laps, laps);
    assert_eq!(mapped, with_header);
    // Without the map its first line is taken for a header, and the race is not
    // followed to a finish.
    let (unmapped, _, _) = follow(headerless.to_str().unwrap(), "");
    assert!(unmapped.is_none());
    let (_, _, refused) = follow(headerless.to_str().unwrap(), "time=0");
    assert!(
        refused.contains("Cannot follow the race") && refused.contains("columns"),
        "{refused}"
    );
    // A scenario that describes the team's logger fills the tab's map in.
    let team = dir.join("team.toml");
    std::fs::write(
        &team,
        "schema_version = 1\n[logger]\ncolumns = \"time=2,ignore=4,distance_m=3,speed_kmh=5\"\n",
    )
    .unwrap();
    let mut s = session();
    s.open_scenario(&team);
    assert!(s.message.starts_with("Opened"), "{}", s.message);
    assert_eq!(s.race.form.columns, "time_s=2,distance_m=3,speed_kmh=5");
    // Saved again, the map goes with the scenario.
    let again = dir.join("again.toml");
    s.save_scenario(&again).unwrap();
    let mut t = session();
    t.open_scenario(&again);
    assert_eq!(t.race.form.columns, "time_s=2,distance_m=3,speed_kmh=5");
    std::fs::remove_dir_all(&dir).ok();
}

/// Self-consistency: the live DP job tells its plan first (unpriced) and then
/// its last word, the same plan priced against the unconstrained optimum it
/// searched on its own transitions: the separate solve's, to the bit. (The
/// price is searched beside the plan, so the two messages may land in one
/// poll, the last word then standing for the plan; the order of the solve's
/// own words is `the_staged_dp_tells_its_plan_unpriced_before_its_priced_outcome`.)
#[test]
fn the_dp_job_sends_its_plan_before_its_price_from_the_same_solve() {
    use ecolap::session::worker::{Job, Message};
    use ecolap::sim::BrakeMode;
    let s = ecolap::model::Scenario::default_embedded();
    let mut job = Job::start(
        JobKind::StrategyDp,
        s.clone(),
        BrakeMode::Regenerative,
        1,
        std::sync::Arc::new(|| {}),
    )
    .expect("a worker thread");
    let t0 = std::time::Instant::now();
    let (mut plan, mut last) = (None, None);
    while last.is_none() {
        assert!(t0.elapsed().as_secs() < 60, "the job never ended");
        match job.poll() {
            Some(Message::Plan(Outcome::Strategy { z, priced, .. })) => {
                assert_eq!(priced, None, "the plan comes before its price");
                plan = Some(z);
            }
            Some(Message::Done(o)) => last = Some(o),
            Some(other) => panic!("{other:?}"),
            None => std::thread::sleep(std::time::Duration::from_micros(200)),
        }
    }
    let Some(Outcome::Strategy { z, priced, .. }) = last else {
        panic!("{last:?}");
    };
    if let Some(plan) = &plan {
        assert_eq!(plan, &z, "the plan told first is the last word's");
    }
    let never = std::sync::atomic::AtomicBool::new(false);
    let separate = ecolap::opt::price::unconstrained_optimum(&s, BrakeMode::Regenerative, &never);
    assert!(separate.is_some());
    assert_eq!(priced, Some(separate));
}

/// Self-consistency: a staged DP solve tells its plan once, before it returns
/// and without its price of drivability (searched beside it), and returns the
/// same plan priced.
#[test]
fn the_staged_dp_tells_its_plan_unpriced_before_its_priced_outcome() {
    use ecolap::opt::dp::optimize_strategy_dp_staged;
    use ecolap::sim::BrakeMode;
    let s = ecolap::model::Scenario::default_embedded();
    let settings = DpSettings {
        price_of_drivability: true,
        ..DpSettings::default()
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut told = Vec::new();
    let o = optimize_strategy_dp_staged(
        &s,
        BrakeMode::Regenerative,
        &settings,
        &never,
        |_| {},
        |p| told.push((p.z.clone(), p.unconstrained)),
    )
    .expect("not cancelled");
    assert_eq!(told.len(), 1, "the plan is told once");
    let (z, unconstrained) = &told[0];
    assert_eq!(z, &o.z, "the plan told is the plan returned");
    assert_eq!(*unconstrained, None, "the plan is told before its price");
    assert!(o.unconstrained.is_some(), "the outcome is priced");
}
