//! The desktop app driven like a person, through egui_kittest on the software
//! adapter: drag a torque point, change the mass, run and cancel a GA, switch tabs,
//! and compare the main tabs with reference images.
#![cfg(feature = "gui")]

use std::time::{Duration, Instant};

use ecolap::app::{EcolapApp, harness};
use ecolap::session::state::{Settings, Tab};
use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// The app on the default scenario once its first optimum has landed.
fn app() -> Harness<'static, EcolapApp> {
    let mut h = harness(1400, 860, Settings::default());
    h.run_steps(3);
    settle(&mut h);
    h
}

/// Runs frames until the user's job ends, failing with `what` after `secs` s.
fn finish_job(h: &mut Harness<'static, EcolapApp>, secs: u64, what: &str) {
    let t0 = Instant::now();
    while !h.state().session.job.as_ref().is_some_and(|j| j.finished) {
        assert!(t0.elapsed() < Duration::from_secs(secs), "{what}");
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
}

/// Runs frames until the live optimum (DP and braking GA) has landed.
fn settle(h: &mut Harness<'static, EcolapApp>) {
    let t0 = Instant::now();
    h.step();
    while h.state().session.optimum_pending() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the optimum did not land"
        );
        std::thread::sleep(Duration::from_millis(10));
        h.step();
    }
    h.run_steps(2);
}

#[test]
fn dragging_a_torque_point_changes_the_recovered_energy() {
    let mut h = app();
    // The drag alone: no optimum scheduled by its steps (their repaints would
    // come as the jobs do).
    h.state_mut().session.set_follow(false);
    h.run();
    let before_e = h.state().session.results.braking.recovered_energy_j;
    let before_t = h.state().session.settings.torque_nm[6];
    let t = h.state().braking_plot.expect("the braking plot was drawn");
    let start = t.position_from_point(&egui_plot::PlotPoint::new(15.0, before_t));
    h.hover_at(start);
    h.run();
    h.drag_at(start);
    h.run();
    for k in 1..=6 {
        h.hover_at(start + egui::vec2(0.0, 12.0 * k as f32));
        h.run();
    }
    h.drop_at(start + egui::vec2(0.0, 72.0));
    h.run();
    let after_t = h.state().session.settings.torque_nm[6];
    let after_e = h.state().session.results.braking.recovered_energy_j;
    assert!(
        after_t < before_t - 2.0,
        "the 15 km/h node moved down: {before_t} → {after_t}"
    );
    assert!(
        (after_e - before_e).abs() > 1.0,
        "recovered energy {before_e} → {after_e}"
    );
    // The readout shows the new number.
    assert!(
        h.query_by_label_contains(&format!("Recovered {:.0} J", after_e))
            .is_some()
    );
}

#[test]
fn a_mass_edit_lands_its_legal_optimum_beside_the_pinned_baseline() {
    let mut h = app();
    assert!(
        h.query_by_label_contains("the DP optimum of this scenario")
            .is_some()
    );
    h.get_by_label("Pin as baseline").click();
    h.run();
    let base_j = h.state().session.results.lap.energy_j;
    let slider = h
        .get_all_by_role(Role::Slider)
        .next()
        .expect("the mass slider");
    slider.focus();
    h.run();
    for _ in 0..10 {
        h.key_press(egui::Key::ArrowRight);
        h.step();
    }
    assert!(
        h.query_by_label_contains("optimising for the edit")
            .is_some(),
        "the result is marked out of date while the DP runs"
    );
    settle(&mut h);
    let app = &h.state().session;
    let mass = app.settings.mass_kg;
    assert!(mass > 164.5, "mass {mass}");
    assert_eq!(app.results.scenario.vehicle.mass_kg, mass);
    assert!(app.results.verdict.is_legal(), "{:?}", app.results.verdict);
    let d = app.difference().expect("baseline pinned");
    let now_j = app.results.lap.energy_j;
    let race_j = d.race_energy_j.expect("the same race shape");
    assert!((race_j - (now_j - base_j)).abs() < 1e-9);
    let shown = format!("{race_j:+.0} J ({:+.2} %)", d.energy_pct);
    assert!(
        h.query_by_label_contains("the DP optimum of this scenario")
            .is_some()
    );
    assert!(
        h.query_by_label(&shown).is_some(),
        "the difference {shown} is shown"
    );
    // The Strategy tab's ledger: the key of its terms, and the baseline's bars
    // beside the lap's, each closing on its own energy.
    h.get_by_label("Strategy").click();
    h.run();
    for term in [
        "rolling resistance (A, B)",
        "motor losses",
        "(paler: the baseline)",
    ] {
        assert!(h.query_by_label(term).is_some(), "{term}");
    }
    let app = &h.state().session;
    let base = app.baseline.as_ref().unwrap();
    let mine = ecolap::sim::ledger::ledger(&app.results.scenario, &app.results.lap_trace);
    let theirs = ecolap::sim::ledger::ledger(&base.scenario, &base.lap_trace);
    assert!((mine.net_j() - now_j).abs() < 1e-3 * now_j);
    assert!((theirs.net_j() - base_j).abs() < 1e-3 * base_j);
    assert!(
        mine.rolling_j > theirs.rolling_j,
        "heavier: more rolling resistance"
    );
}

#[test]
fn with_follow_off_an_edit_keeps_the_strategy() {
    let mut h = app();
    h.get_by_label("follow the optimum").click();
    h.run();
    assert!(!h.state().session.settings.follow_optimum);
    let z = h.state().session.settings.strategy.clone();
    let lap_time = h
        .get_all_by_role(Role::Slider)
        .nth(2)
        .expect("the lap time slider");
    lap_time.focus();
    h.run();
    for _ in 0..3 {
        h.key_press(egui::Key::ArrowLeft);
        h.step();
    }
    settle(&mut h);
    let app = &h.state().session;
    assert!(app.settings.lap_time_limit_s < 342.0);
    assert_eq!(app.settings.strategy, z, "the user's strategy stays");
    assert!(
        h.query_by_label_contains("your strategy, re-simulated")
            .is_some()
    );
    assert!(
        h.query_by_label_contains("s limit by").is_some(),
        "the broken rule is named"
    );
}

#[test]
fn a_ga_runs_in_the_background_shows_progress_and_cancels() {
    let mut h = app();
    h.get_by_label("Optimizer").click();
    h.run();
    assert_eq!(h.state().session.settings.tab, Tab::Optimizer);
    let strategy_before = h.state().session.settings.strategy.clone();
    h.get_by_label("Run Strategy GA").click();
    h.run();
    let t0 = Instant::now();
    while h
        .state()
        .session
        .job
        .as_ref()
        .is_none_or(|j| j.history.len() < 3)
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no progress from the worker"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    assert!(
        h.query_by_label_contains("running").is_some(),
        "progress is shown"
    );
    h.get_by_label("Cancel").click();
    h.run();
    finish_job(&mut h, 30, "the GA did not stop");
    h.run();
    assert_eq!(h.state().session.message, "Cancelled.");
    assert_eq!(
        h.state().session.settings.strategy,
        strategy_before,
        "a cancelled run applies nothing"
    );
}

#[test]
fn tabs_switch_and_match_their_reference_images() {
    let mut h = app();
    for (label, tab, name) in [
        ("Braking torque", Tab::Braking, "app_braking"),
        ("Efficiency map", Tab::Efficiency, "app_efficiency"),
        ("Strategy", Tab::Strategy, "app_strategy"),
        ("Optimizer", Tab::Optimizer, "app_optimizer"),
    ] {
        h.get_by_label(label).click();
        h.run();
        assert_eq!(h.state().session.settings.tab, tab);
        h.snapshot(name);
    }
}

/// The DP plan of a scenario (drivable by default).
fn dp_plan(s: &ecolap::model::Scenario) -> Vec<ecolap::model::Action> {
    use ecolap::opt::dp::{DpSettings, optimize_strategy_dp};
    let o = optimize_strategy_dp(
        s,
        ecolap::sim::BrakeMode::Regenerative,
        &DpSettings::default(),
    );
    assert!(o.feasible);
    o.z
}

/// What every briefing must be: labels inside the map and on top of none other,
/// no leader line through another label (START/FINISH and STOP across the
/// numbered markers, say), one marker per instruction, every table column
/// headed, every text readable.
fn check_sheet(layout: &ecolap::app::briefing::SheetLayout, map_px: f32) {
    use ecolap::app::briefing::layout::{LabelKind, crossed_leaders, overlaps};
    use ecolap::app::briefing::texts_readable;
    assert!(
        crossed_leaders(&layout.labels).is_empty(),
        "leaders through labels: {:?}",
        crossed_leaders(&layout.labels)
            .iter()
            .map(|&(i, j)| (&layout.labels[i].text, &layout.labels[j].text))
            .collect::<Vec<_>>()
    );
    assert!(
        overlaps(&layout.labels).is_empty(),
        "overlapping labels: {:?}",
        overlaps(&layout.labels)
            .iter()
            .map(|&(i, j)| (&layout.labels[i].text, &layout.labels[j].text))
            .collect::<Vec<_>>()
    );
    let bounds = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(map_px, map_px));
    assert!(layout.labels.iter().all(|l| bounds.contains_rect(l.rect)));
    let markers = layout
        .labels
        .iter()
        .filter(|l| matches!(l.kind, LabelKind::Instruction(_)))
        .count();
    assert_eq!(
        markers,
        layout.instruction_rows.len(),
        "one marker per instruction"
    );
    assert!(layout.labels.iter().any(|l| l.kind == LabelKind::Start));
    assert!(
        layout
            .labels
            .iter()
            .any(|l| matches!(l.kind, LabelKind::Turn(1)))
    );
    for (headers, rows) in [
        (&layout.instruction_headers, &layout.instruction_rows),
        (&layout.split_headers, &layout.split_rows),
    ] {
        assert!(headers.iter().all(|h| !h.trim().is_empty()));
        for r in rows.iter() {
            assert_eq!(r.len(), headers.len(), "every column headed: {r:?}");
        }
    }
    assert!(!layout.texts.is_empty());
    assert!(texts_readable(layout), "a text under 4.5:1 contrast");
}

#[test]
fn the_briefing_reads_at_a_glance() {
    use ecolap::app::briefing::{briefing, briefing_sheet};
    use ecolap::model::Scenario;
    use ecolap::sim::instructions::{Kind, instructions};
    use ecolap::sim::{BrakeMode, Course, simulate_lap};
    let s = Scenario::default_embedded();
    let z = dp_plan(&s);
    let (img, layout) = briefing_sheet(&s, &z, BrakeMode::Regenerative, 0, 2400, 1700).unwrap();
    assert_eq!(img.dimensions(), (2400, 1700));
    check_sheet(&layout, (1700.0f32 * 0.62).floor());
    // The plan as the driver says it: grouped, far fewer rows than action changes.
    let mut trace = Vec::new();
    let run = simulate_lap(
        &s,
        &Course::new(&s),
        &z,
        BrakeMode::Regenerative,
        Some(&mut trace),
    );
    let plan = instructions(&z, &s.segment_rules(), &trace, 10.0, &[]);
    assert_eq!(layout.instruction_rows.len(), plan.len());
    let changes = 1 + z.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(
        plan.len() * 2 < changes,
        "{} rows for {changes} changes",
        plan.len()
    );
    assert!(plan.iter().any(|i| i.kind == Kind::Pulse));
    assert_eq!(plan.last().map(|i| i.kind), Some(Kind::Brake));
    assert!(layout.instruction_rows[0][2].starts_with("drive off to"));
    // The margin in large type, no warning with the default 3 s margin.
    assert!((layout.margin_s - (s.race_time_max_s() - run.lap_time_s)).abs() < 1e-9);
    assert!(layout.margin_s >= 3.0 - 1e-3 && !layout.margin_warning);
    // The sheet is mostly paper-white, with the map's ribbon colours on it.
    let white = img
        .pixels()
        .filter(|p| p.0[0] > 240 && p.0[1] > 240 && p.0[2] > 240)
        .count();
    assert!(
        white > (2400 * 1700) / 4,
        "white share {}",
        white as f64 / (2400.0 * 1700.0)
    );
    let coast_blue = img
        .pixels()
        .filter(|p| p.0[2] > 180 && p.0[0] < 120 && p.0[1] > 100)
        .count();
    assert!(coast_blue > 5000);
    assert!(briefing(&s, &z, BrakeMode::Regenerative, 0, 600, 400).is_err());
    assert!(
        briefing(&s, &z, BrakeMode::Regenerative, 1, 2400, 1700).is_err(),
        "a one-lap race has no lap 2"
    );
}

#[test]
fn a_race_briefing_has_its_splits_stops_and_a_thin_margin_warning() {
    use ecolap::app::briefing::briefing_sheet;
    use ecolap::app::briefing::layout::LabelKind;
    use ecolap::model::{Drivability, Scenario};
    use ecolap::sim::BrakeMode;
    let mut s = Scenario::default_embedded();
    s.race.laps = 3;
    s.race.stops_m = vec![1200.0];
    // No margin asked: the plan spends nearly all the time there is.
    s.drivability = Drivability {
        time_margin_s: 0.0,
        ..Drivability::default()
    };
    let z = dp_plan(&s);
    let (_, layout) = briefing_sheet(&s, &z, BrakeMode::Regenerative, 1, 2400, 1700).unwrap();
    check_sheet(&layout, (1700.0f32 * 0.62).floor());
    assert_eq!(layout.split_rows.len(), 3);
    assert_eq!(layout.split_rows[1][0], "2");
    assert!(layout.labels.iter().any(|l| l.kind == LabelKind::Stop));
    assert!(
        layout.margin_s < 2.0 && layout.margin_warning,
        "margin {} s",
        layout.margin_s
    );
    assert!(
        layout
            .instruction_rows
            .iter()
            .any(|r| r[2] == "stop at the 1200 m line")
    );
}

#[test]
fn a_scenario_saved_from_the_app_opens_again() {
    let mut h = app();
    let path = std::env::temp_dir().join(format!("ecolap-app-{}.toml", std::process::id()));
    h.state_mut().session.settings.scenario_path = path.display().to_string();
    h.state_mut().session.settings.mass_kg = 190.0;
    settle(&mut h);
    h.get_by_label("Save scenario").click();
    h.run();
    assert!(path.exists(), "{}", h.state().session.message);
    h.state_mut().session.settings.mass_kg = 150.0;
    settle(&mut h);
    h.get_by_label("Open scenario").click();
    settle(&mut h);
    assert_eq!(
        h.state().session.settings.mass_kg,
        190.0,
        "{}",
        h.state().session.message
    );
    assert_eq!(h.state().session.results.scenario.vehicle.mass_kg, 190.0);
}

#[test]
fn choosing_the_gp_course_reruns_the_lap_on_it() {
    let mut h = app();
    h.get_by_label_contains("track (2312 m)").click();
    h.run();
    h.get_by_label("assen_gp").click();
    h.run();
    let s = &h.state().session.results.scenario;
    assert_eq!(s.track.name, "assen_gp");
    assert_eq!(h.state().session.settings.strategy.len(), s.segment_count());
    assert!(
        h.state().session.results.lap.distance_m > 4000.0
            || !h.state().session.results.verdict.is_legal()
    );
    h.run();
}

#[test]
fn a_race_with_a_stop_is_set_up_in_the_panel() {
    let mut h = app();
    // Where the side panel ends (the playback bar starts beside it).
    let panel_edge = |h: &Harness<'static, EcolapApp>| h.get_by_label("Play").rect().left();
    let lap_edge = panel_edge(&h);
    // Two laps, with the keyboard on the laps slider.
    let laps = h.get_by_role_and_label(Role::Slider, "laps");
    laps.focus();
    h.run();
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().session.settings.laps, 2);
    // A stop at 1200 m, typed into the stops field.
    h.get_by_label("stops (m)").focus();
    h.run();
    h.get_by_label("stops (m)").type_text("1200");
    h.run();
    assert!(
        h.state().session.results.scenario.race.stops_m.is_empty(),
        "not yet: Enter applies"
    );
    h.key_press(egui::Key::Enter);
    h.run();
    h.run();
    let app = &h.state().session;
    let s = &app.results.scenario;
    assert_eq!(s.race.laps, 2, "{}", app.message);
    assert_eq!(s.race.stops_m, vec![1200.0], "{}", app.message);
    assert_eq!(app.settings.strategy.len(), 2 * 232);
    let lap = &app.results.lap;
    assert_eq!(lap.stops_made, 2);
    assert!(app.results.verdict.is_legal(), "{:?}", app.results.verdict);
    assert!(lap.distance_m > 2.0 * 2312.0 - 3.0);
    // The panel shows the race's result once its optimum has landed (until
    // then, the last legal result before the edit).
    settle(&mut h);
    assert!(h.query_by_label_contains("Stops made").is_some());
    // The race's longer figures wrap: the panel keeps its width (nothing moves
    // under the pointer).
    assert_eq!(panel_edge(&h), lap_edge);
    // A stop off the 10 m grid is refused with the reason, and the race stays.
    h.get_by_label("stops (m)").focus();
    h.run();
    for _ in 0..4 {
        h.key_press(egui::Key::Backspace);
        h.run();
    }
    h.get_by_label("stops (m)").type_text("1205");
    h.run();
    assert_eq!(
        h.get_by_label("stops (m)").value().as_deref(),
        Some("1205"),
        "typed into the field"
    );
    assert_eq!(
        h.state().session.results.scenario.race.stops_m,
        vec![1200.0]
    );
    h.key_press(egui::Key::Enter);
    h.run();
    assert!(
        h.state().session.message.contains("10 m strategy grid"),
        "{}",
        h.state().session.message
    );
    assert_eq!(
        h.state().session.results.scenario.race.stops_m,
        vec![1200.0]
    );
    assert_eq!(
        h.state().session.settings.stops_text,
        "1200",
        "the field shows the race that holds"
    );
    h.run();
    assert_eq!(
        h.get_by_label("stops (m)").value().as_deref(),
        Some("1200"),
        "the refused value leaves the field"
    );
    // The whole reason is on screen, not cut at the window's edge.
    let message = h.state().session.message.clone();
    assert!(
        h.query_by_label(&message).is_some(),
        "the message is shown whole: {message}"
    );
}

#[test]
fn ctrl_z_undoes_an_edit_and_a_baseline_of_another_shape_says_so() {
    let mut h = app();
    let e0 = h.state().session.results.lap.energy_j;
    h.get_by_label("Pin as baseline").click();
    h.run();
    let laps = h.get_by_role_and_label(Role::Slider, "laps");
    laps.focus();
    h.run();
    h.key_press(egui::Key::ArrowRight);
    h.run();
    settle(&mut h);
    assert_eq!(h.state().session.settings.laps, 2);
    assert!(
        h.query_by_label_contains("baseline 1 lap, now 2 laps")
            .is_some(),
        "both shapes are named"
    );
    // Ctrl+Z, with no text field focused.
    h.get_by_label("Strategy").click();
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    settle(&mut h);
    assert_eq!(h.state().session.settings.laps, 1);
    assert_eq!(
        h.state().session.settings.tab,
        Tab::Strategy,
        "the view stays"
    );
    assert!((h.state().session.results.lap.energy_j - e0).abs() < 1e-6);
    h.get_by_label("Redo").click();
    h.run();
    settle(&mut h);
    assert_eq!(h.state().session.settings.laps, 2);
}

#[test]
fn the_sensitivity_sweep_runs_in_the_background_and_fills_the_table() {
    let mut h = app();
    h.get_by_label("Sensitivity").click();
    h.run();
    assert_eq!(h.state().session.settings.tab, Tab::Sensitivity);
    // It runs on first sight.
    assert!(h.query_by_label_contains("running…").is_some());
    finish_job(&mut h, 120, "the sweep did not finish");
    h.run();
    h.run();
    let cases = &h.state().session.sensitivity;
    assert_eq!(cases.len(), 11, "{}", h.state().session.message);
    // Heavier cars carry more kinetic energy into the braking run, so more is recovered;
    // more resistance leaves less to recover.
    let at = |m: f64, r: f64| {
        cases
            .iter()
            .find(|c| c.mass_ratio == m && c.resistance_ratio == r)
            .map(|c| c.recovered_energy_j)
            .unwrap_or_else(|| panic!("case {m}/{r}"))
    };
    assert!(at(2.0, 1.0) > at(1.0, 1.0) && at(1.0, 1.0) > at(0.9, 1.0));
    assert!(at(1.0, 0.0) > at(1.0, 1.0) && at(1.0, 1.0) > at(1.0, 2.0));
    assert!(h.query_by_label("No results yet.").is_none());
    let row = format!("{:.1}", at(1.0, 1.0));
    // (The reference case appears in both sweeps.)
    assert_eq!(
        h.query_all_by_label(&row).count(),
        2,
        "the table shows {row} J twice"
    );
    // Each case also says what it costs per race at its optimum: double the mass
    // costs energy, no resistance saves it.
    let race = |m: f64, r: f64| {
        let c = cases
            .iter()
            .find(|c| c.mass_ratio == m && c.resistance_ratio == r)
            .unwrap();
        assert_eq!(c.race_feasible, Some(true), "{m}/{r}");
        c.race_energy_j.unwrap()
    };
    assert!(race(2.0, 1.0) > race(1.0, 1.0));
    assert!(race(1.0, 0.5) < race(1.0, 1.0));
    assert!(
        h.query_by_label("race energy at optimum (J)").is_some(),
        "the table column"
    );
}

#[test]
fn regen_on_and_off_are_compared_in_one_click() {
    let mut h = app();
    h.get_by_label("Compare regen on/off").click();
    h.run();
    finish_job(&mut h, 60, "no comparison");
    h.run_steps(3);
    let c = h
        .state()
        .session
        .regen_comparison()
        .expect("the comparison landed")
        .clone();
    assert!(c.regen_optimum.energy_j < c.friction_optimum.energy_j);
    for row in [
        "regen, its optimum",
        "friction, its optimum",
        "regen strategy, friction",
    ] {
        assert!(h.query_by_label(row).is_some(), "{row}");
    }
    let saved = format!(
        "{:+.0} J ({:+.1} %)",
        c.friction_optimum.energy_j - c.regen_optimum.energy_j,
        c.friction_optimum.pct_of(&c.regen_optimum)
    );
    assert!(h.query_by_label(&saved).is_some(), "{saved}");
}

#[test]
fn an_edit_while_the_optimum_runs_cancels_it_and_the_newer_one_lands() {
    let mut h = app();
    let lap_time = h
        .get_all_by_role(Role::Slider)
        .nth(2)
        .expect("the lap time slider");
    lap_time.focus();
    h.run();
    h.key_press(egui::Key::ArrowLeft);
    // An edit after a pause: its DP starts at once, and the second edit comes
    // the next frame, while it runs (a solve is tens of ms; waiting out the
    // debounce here let it finish first).
    h.step();
    assert!(h.state().session.optimum_pending());
    h.key_press(egui::Key::ArrowLeft);
    h.step();
    settle(&mut h);
    let app = &h.state().session;
    let limit = app.settings.lap_time_limit_s;
    assert!(limit < 341.0, "two steps down: {limit}");
    assert_eq!(app.results.scenario.limits.lap_time_max_s, limit);
    assert!(matches!(
        app.live_state(),
        ecolap::session::live::LiveState::Optimal { .. }
    ));
    let scenario = app.settings.scenario(app.base());
    let dp = ecolap::opt::dp::optimize_strategy_dp(
        &scenario,
        app.settings.brake_mode(),
        &ecolap::opt::dp::DpSettings::default(),
    );
    assert_eq!(
        app.settings.strategy, dp.z,
        "the optimum of the newest edit"
    );
    assert!(app.results.lap.lap_time_s <= limit);
}

#[test]
fn the_strategy_tab_gives_the_splits_of_a_race() {
    let mut settings = Settings {
        laps: 2,
        stops_text: "1200".into(),
        ..Settings::default()
    };
    settings.tab = Tab::Strategy;
    let mut h = harness(1400, 860, settings);
    h.run_steps(3);
    settle(&mut h);
    let app = &h.state().session;
    assert_eq!(app.results.scenario.race.laps, 2);
    let splits = ecolap::sim::lap_splits(&app.results.lap_trace, 2312.0, 2);
    assert_eq!(splits.len(), 2);
    for row in ["lap 1", "lap 2", "energy (J)", "end (km/h)"] {
        assert!(h.query_by_label(row).is_some(), "{row}");
    }
    let lap2 = format!("{:.0}", splits[1].energy_j);
    assert!(h.query_by_label(&lap2).is_some(), "lap 2's energy {lap2}");
}

#[test]
fn the_drivability_controls_reoptimise_and_the_view_frames_the_lap() {
    let mut h = app();
    // The first view framed the whole lap: every lap point lies in the view.
    {
        let app = h.state();
        let s = &app.session.settings;
        let (aspect, distance_m) = app.framed_view().expect("the first view was framed");
        assert_eq!(s.distance_m, distance_m);
        let mut cam = ecolap::render::Camera::new(ecolap::render::CameraMode::Orbit);
        cam.yaw_rad = s.yaw_deg.to_radians();
        cam.pitch_rad = s.pitch_deg.to_radians();
        cam.distance_m = distance_m;
        let pts: Vec<glam::Vec3> = app
            .session
            .results
            .scenario
            .track
            .points
            .iter()
            .map(|p| glam::Vec3::new(p.x_m as f32, p.y_m as f32, 0.0))
            .collect();
        let (lo, hi) = pts
            .iter()
            .fold((pts[0], pts[0]), |(a, b), p| (a.min(*p), b.max(*p)));
        let (vp, _) = cam.view_proj(
            aspect,
            glam::Vec3::ZERO,
            (1.0, 1.0),
            (glam::Vec3::ZERO, 0.0),
        );
        for p in &pts {
            let q = vp * (*p - 0.5 * (lo + hi)).extend(1.0);
            assert!(
                (q.x / q.w).abs() < 0.9 && (q.y / q.w).abs() < 0.9,
                "{p} outside the view"
            );
        }
    }
    // The minimum action: 50 m, through its slider's keyboard steps (10 m each).
    h.get_by_role_and_label(Role::Slider, "minimum action")
        .focus();
    h.run();
    for _ in 0..2 {
        h.key_press(egui::Key::ArrowRight);
        h.step();
    }
    settle(&mut h);
    let session = &h.state().session;
    assert_eq!(session.settings.min_action_m, 50.0);
    let d = &session.results.drivability;
    assert!(d.is_drivable(), "{:?}", d.faults());
    assert!(d.shortest_free_run_m.unwrap() >= 50.0);
    assert!(h.query_by_label_contains("Price of drivability").is_some());
    // A pulse cap.
    h.get_by_label("cap pulses per lap").click();
    settle(&mut h);
    let session = &h.state().session;
    let cap = session.settings.max_pulses_per_lap.expect("capped");
    assert!(session.results.drivability.pulses_per_lap[0] <= cap);
    assert!(matches!(
        session.live_state(),
        ecolap::session::live::LiveState::Optimal { .. }
    ));
}

#[test]
fn a_log_opens_over_the_plan_with_its_ghost_and_comparison() {
    let mut h = app();
    h.state_mut().session.settings.log_path = "assets/logs/example_lap.csv".into();
    h.get_by_label("Open log").click();
    h.run();
    let session = &h.state().session;
    let logged = session.logged.as_ref().expect("the log opened");
    let c = logged.comparison.as_ref().expect("it fits the scenario");
    // The example log is the default plan driven exactly, which is on screen.
    assert_eq!(c.laps.len(), 1);
    assert!(
        c.laps[0].deviations.is_empty(),
        "{:?}",
        c.laps[0].deviations
    );
    // Its ghost runs with the race clock: where the log was 100 s in.
    let at_100 = session.log_ghost_s_m(Some(100.0)).unwrap();
    let plan_at_100 = {
        let tr = &session.results.lap_trace;
        tr[tr.partition_point(|p| p.t_s < 100.0)].s_m
    };
    assert!(
        (at_100 - plan_at_100).abs() < 2.0,
        "{at_100} m vs {plan_at_100} m"
    );
    let measured = format!("log lap 1: measured {:.0} J", c.laps[0].measured_energy_j);
    h.get_by_label("Strategy").click();
    h.run();
    assert!(h.query_by_label_contains(&measured).is_some(), "{measured}");
    assert!(h.query_by_label("Close log").is_some());
    h.get_by_label("Close log").click();
    h.run();
    assert!(h.state().session.logged.is_none());
    // A bad file is named, and nothing is opened.
    h.state_mut().session.settings.log_path = "no-such-log.csv".into();
    h.get_by_label("Open log").click();
    h.run();
    assert!(h.state().session.logged.is_none());
    assert!(
        h.state().session.message.contains("no-such-log.csv"),
        "{}",
        h.state().session.message
    );
}

/// The wind control: a westerly set on the slider lands in the
/// scenario on screen, and its DP optimum costs more than calm air's.
#[test]
fn the_wind_control_changes_the_scenario_and_its_optimum() {
    let mut h = app();
    let calm_j = h.state().session.results.lap.energy_j;
    let wind = h
        .get_all_by_role(Role::Slider)
        .nth(3)
        .expect("the wind slider");
    wind.focus();
    h.run();
    for _ in 0..30 {
        h.key_press(egui::Key::ArrowRight);
        h.step();
    }
    settle(&mut h);
    let app = &h.state().session;
    let w = app.results.scenario.weather;
    assert!(w.wind_speed_mps > 0.5, "{w:?}");
    assert_eq!(w.wind_from_deg, 270.0);
    assert!(app.results.verdict.is_legal());
    assert!(
        app.results.lap.energy_j > calm_j,
        "{} J in the wind against {calm_j} J calm",
        app.results.lap.energy_j
    );
}

/// Saved settings that cannot be read (corrupt, or from another version) start
/// the app on the defaults with a note saying so; readable ones are restored;
/// none at all starts quietly on the defaults.
#[test]
fn unreadable_saved_settings_start_on_defaults_with_a_note() {
    use std::collections::HashMap;
    struct Fake(HashMap<String, String>);
    impl eframe::Storage for Fake {
        fn get_string(&self, key: &str) -> Option<String> {
            self.0.get(key).cloned()
        }
        fn set_string(&mut self, key: &str, value: String) {
            self.0.insert(key.into(), value);
        }
        fn remove_string(&mut self, key: &str) {
            self.0.remove(key);
        }
        fn flush(&mut self) {}
    }
    let mut good = Fake(HashMap::new());
    let heavy = Settings {
        mass_kg: 190.0,
        ..Settings::default()
    };
    eframe::set_value(&mut good, "ecolap-settings", &heavy);
    let (s, note) = ecolap::app::restore_settings(Some(&good));
    assert_eq!(s.mass_kg, 190.0);
    assert!(note.is_none());
    for garbage in [
        "(mass_kg: \"heavy\")",
        "\u{0}\u{1}not ron",
        "(mass_kg: NaN)",
    ] {
        let mut bad = Fake(HashMap::new());
        eframe::Storage::set_string(&mut bad, "ecolap-settings", garbage.into());
        let (s, note) = ecolap::app::restore_settings(Some(&bad));
        assert_eq!(s.mass_kg, Settings::default().mass_kg, "{garbage}");
        assert!(note.is_some_and(|n| n.contains("defaults")), "{garbage}");
    }
    let (s, note) = ecolap::app::restore_settings(None);
    assert!(note.is_none() && s.mass_kg == Settings::default().mass_kg);
}

/// Export writes the plan, the trace, the ledger and the briefing into the
/// folder named; a file that is there is replaced only when the user says so.
#[test]
fn exports_land_in_the_folder_and_ask_before_replacing() {
    let mut h = app();
    let dir = std::env::temp_dir().join(format!("ecolap-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    h.state_mut().session.settings.export_folder = dir.display().to_string();
    h.run();
    for label in ["plan JSON", "trace CSV", "ledger CSV"] {
        h.get_by_label(label).click();
        h.run();
    }
    let plan = ecolap::sim::Strategy::load(&dir.join("ecolap-plan.json")).expect("a strategy file");
    assert_eq!(plan.actions(), &h.state().session.settings.strategy[..]);
    let trace = std::fs::read_to_string(dir.join("ecolap-trace.csv")).unwrap();
    assert!(trace.lines().count() > 100);
    let ledger = std::fs::read_to_string(dir.join("ecolap-ledger.csv")).unwrap();
    assert!(ledger.lines().count() > 200, "a row per segment");
    // Again: the app asks; Cancel leaves the file as it was.
    std::fs::write(dir.join("ecolap-plan.json"), "keep me").unwrap();
    h.get_by_label("plan JSON").click();
    h.run();
    assert!(h.query_by_label_contains("Replace it?").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    assert_eq!(
        std::fs::read_to_string(dir.join("ecolap-plan.json")).unwrap(),
        "keep me"
    );
    h.get_by_label("plan JSON").click();
    h.run();
    h.get_by_label("Replace").click();
    h.run();
    assert!(ecolap::sim::Strategy::load(&dir.join("ecolap-plan.json")).is_ok());
    assert!(
        h.state().session.message.contains("plan JSON written"),
        "{}",
        h.state().session.message
    );
}

/// The Trade-off tab: the optimum at nine lap-time limits around the one on
/// screen, less energy for more time; setting a value from the curve is an
/// edit whose optimum lands, and the curve follows it.
#[test]
fn the_trade_off_curve_follows_the_scenario_and_sets_the_limit() {
    let mut h = app();
    h.get_by_label("Trade-off").click();
    h.run();
    let wait_curve = |h: &mut Harness<'static, EcolapApp>| {
        let t0 = Instant::now();
        while h.state().session.trade_off().is_none_or(|(_, stale)| stale) {
            assert!(t0.elapsed() < Duration::from_secs(120), "no curve");
            std::thread::sleep(Duration::from_millis(20));
            h.step();
        }
    };
    wait_curve(&mut h);
    let (t, _) = h.state().session.trade_off().unwrap();
    let t = t.clone();
    assert_eq!(t.current, 342.0);
    assert_eq!(t.points.len(), 9);
    let legal: Vec<_> = t.points.iter().filter(|p| p.feasible).collect();
    assert!(legal.len() >= 7, "{:?}", t.points);
    for w in legal.windows(2) {
        assert!(
            w[1].energy_j < w[0].energy_j,
            "more time, less energy: {w:?}"
        );
    }
    let at_342 = legal
        .iter()
        .find(|p| p.value == 342.0)
        .expect("the value on screen");
    let shown = h.state().session.results.lap.energy_j;
    assert!(
        (at_342.energy_j - shown).abs() < 1e-6,
        "the curve passes through the optimum on screen"
    );
    // A value taken from the curve.
    ecolap::app::panels::trade_off::set_value(
        &mut h.state_mut().session,
        ecolap::opt::whatif::Param::LapTimeS,
        legal[6].value,
    );
    settle(&mut h);
    assert_eq!(h.state().session.settings.lap_time_limit_s, legal[6].value);
    assert!((h.state().session.results.lap.energy_j - legal[6].energy_j).abs() < 1e-6);
    h.run();
    wait_curve(&mut h);
    assert_eq!(
        h.state().session.trade_off().unwrap().0.current,
        legal[6].value
    );
}

/// Runs frames until a label containing `text` shows, failing after `secs` s.
fn wait_for_label(h: &mut Harness<'static, EcolapApp>, text: &str, secs: u64) {
    let t0 = Instant::now();
    while h.query_by_label_contains(text).is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "no label with {text:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
}

#[test]
fn the_robustness_section_drives_the_plan_on_screen_and_follows_the_spreads() {
    use ecolap::session::robustness::{APP_RUNS, APP_SEED};
    use ecolap::sim::robustness::{Spreads, drive_plan};
    let mut h = harness(1400, 1700, Settings::default());
    h.run_steps(3);
    settle(&mut h);
    h.get_by_label("Robustness (as driven)").click();
    h.run_steps(2);
    wait_for_label(&mut h, "of 2000 runs", 60);
    // The figures are the command line's for the plan on screen.
    let session = &h.state().session;
    let expect = drive_plan(
        &session.results.scenario,
        ecolap::sim::BrakeMode::with_regen(session.settings.regen),
        &session.settings.strategy,
        &Spreads::DEFAULT,
        APP_RUNS,
        APP_SEED,
    )
    .unwrap();
    let line = format!(
        "on time {:.0} % · legal {:.0} % of {APP_RUNS} runs",
        100.0 * expect.p_on_time,
        100.0 * expect.p_legal
    );
    assert!(h.query_by_label_contains(&line).is_some(), "{line}");
    // No spread at all: every run is the plan, on time and legal.
    h.state_mut().session.robustness.spreads = Spreads::ZERO;
    h.step();
    assert!(
        h.query_by_label_contains("driving the plan").is_some(),
        "figures for other spreads are not shown as these"
    );
    wait_for_label(&mut h, "on time 100 % · legal 100 %", 60);
}

/// The Race tab follows a logged race as the pit wall would: a 3-lap race with a
/// stop per lap whose driver lost about 10 s on lap 2. The tab shows the car
/// behind the plan, the re-plan's radio call, the laps and the finish over the
/// limit; the 3D view's car goes where the telemetry puts it. A file that is not
/// there is refused in the message.
#[test]
fn the_race_tab_follows_a_logged_race_and_replans_at_the_lap_lines() {
    let settings = Settings {
        laps: 3,
        stops_text: "1200".into(),
        ..Settings::default()
    };
    let mut h = harness(1400, 900, settings);
    h.run_steps(3);
    settle(&mut h);
    assert_eq!(h.state().session.results.scenario.race.laps, 3);
    h.get_by_label("Race day").click();
    h.run();
    assert_eq!(h.state().session.settings.tab, Tab::Race);
    // A file that is not there.
    h.get_by_role_and_label(Role::TextInput, "telemetry log")
        .focus();
    h.run();
    h.get_by_role_and_label(Role::TextInput, "telemetry log")
        .type_text("no/such/log.csv");
    h.run();
    assert_eq!(h.state().session.race.form.path, "no/such/log.csv");
    h.get_by_label("Follow file").click();
    h.run();
    let msg = h.state().session.message.clone();
    assert!(
        msg.contains("Cannot follow the race") && msg.contains("no/such/log.csv"),
        "{msg}"
    );
    // The example race, replayed at once.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/logs/example_race.csv");
    h.get_by_role_and_label(Role::TextInput, "telemetry log")
        .focus();
    h.run();
    for _ in 0.."no/such/log.csv".len() {
        h.key_press(egui::Key::Backspace);
    }
    h.get_by_role_and_label(Role::TextInput, "telemetry log")
        .type_text(path);
    h.run();
    assert_eq!(h.state().session.race.form.path, path);
    h.get_by_label("as it grows").click();
    h.run();
    h.get_by_label("Follow file").click();
    let t0 = Instant::now();
    while h.state().session.race.finish.is_none() {
        let r = &h.state().session.race;
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the race did not finish: {:?} {:?} {:?} {} path '{}' {:?}",
            r.position,
            r.laps,
            r.notices,
            r.active(),
            r.form.path,
            r.following
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.run_steps(2);
    let race = &h.state().session.race;
    assert_eq!(race.laps.len(), 3);
    let replan = race.replan.as_ref().expect("re-planned");
    assert_eq!(replan.lap, 3);
    assert!(replan.feasible && replan.legal);
    assert!(
        h.query_by_label_contains("RADIO  Lap 3 of 3, 11 s behind")
            .is_some()
    );
    assert!(h.query_by_label_contains("OVER THE 1026 s LIMIT").is_some());
    let end_m = h.state().session.results.scenario.race_length_m();
    assert!(h.state().session.playback_s_m > end_m - 10.0);
}

/// The maps' colour grids go through the app's own GPU pipeline: each cell in
/// its place (rows from the plot's bottom), in its own colour, on the software
/// adapter as in the window.
#[test]
fn a_colour_grid_is_drawn_by_the_gpu_cell_for_cell_rows_from_the_bottom() {
    use ecolap::app::colour_grid::{Cells, ColourGrid, GridPainter};
    use egui::Color32;
    use egui_plot::{Plot, PlotPoint, PlotTransform};
    use std::{cell::Cell, rc::Rc};

    let rs = egui_kittest::wgpu::create_render_state(
        egui_kittest::wgpu::default_wgpu_setup(),
        egui_wgpu::RendererOptions::PREDICTABLE,
    );
    GridPainter::install(&rs);
    let (bottom_left, bottom_right) = (
        Color32::from_rgb(200, 30, 30),
        Color32::from_rgb(30, 200, 30),
    );
    let (top_left, top_right) = (
        Color32::from_rgb(30, 30, 200),
        Color32::from_rgb(240, 240, 240),
    );
    let transform: Rc<Cell<Option<PlotTransform>>> = Rc::default();
    let t = transform.clone();
    let mut h = Harness::builder()
        .with_size(egui::vec2(400.0, 300.0))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui(move |ui| {
            ColourGrid::set_gpu(ui.ctx(), true);
            let shown = Plot::new("grid")
                .show_background(false)
                .show_grid(false)
                .include_x(-0.5)
                .include_x(2.5)
                .include_y(-0.5)
                .include_y(2.5)
                .show(ui, |p| {
                    p.add(ColourGrid::new(
                        "grid",
                        Cells::new(vec![bottom_left, bottom_right, top_left, top_right], 2),
                        PlotPoint::new(0.0, 0.0),
                        PlotPoint::new(2.0, 2.0),
                    ))
                });
            t.set(Some(shown.transform));
        });
    h.run();
    let image = h.render().expect("rendered");
    let callbacks = h
        .output()
        .shapes
        .iter()
        .filter(|s| matches!(s.shape, egui::Shape::Callback(_)))
        .count();
    assert_eq!(callbacks, 1, "one paint callback for the whole grid");
    let t = transform.get().expect("the plot was shown");
    for (x, y, want) in [
        (0.5, 0.5, bottom_left),
        (1.5, 0.5, bottom_right),
        (0.5, 1.5, top_left),
        (1.5, 1.5, top_right),
    ] {
        let p = t.position_from_point(&PlotPoint::new(x, y));
        let got = image.get_pixel(p.x as u32, p.y as u32).0;
        assert_eq!(got, want.to_array(), "cell at ({x}, {y}), pixel {p:?}");
    }
}
