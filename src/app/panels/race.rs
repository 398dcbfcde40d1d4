//! The Race tab, the pit wall: a race followed from the car's telemetry (a log
//! file, replayed or as it grows, or an MQTT topic): where the car is, time ahead
//! of or behind the plan, energy against it, the projected finish with an alert
//! when it is at risk, the last re-plan's radio call and instructions, the laps
//! done. The car on the 3D view follows the telemetry.

use egui::{Color32, RichText, Ui};

use crate::session::Session;
use crate::session::race::RaceSource;

const AHEAD: Color32 = Color32::from_rgb(110, 210, 120);
const BEHIND: Color32 = Color32::from_rgb(240, 90, 80);
const CAUTION: Color32 = Color32::from_rgb(235, 170, 40);

/// The Race tab.
pub fn race_ui(ui: &mut Ui, session: &mut Session) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        source_ui(ui, session);
        ui.separator();
        standing_ui(ui, session);
        replan_ui(ui, session);
        laps_ui(ui, session);
        notices_ui(ui, session);
    });
}

/// Where the telemetry comes from, and start / stop / re-plan.
fn source_ui(ui: &mut Ui, session: &mut Session) {
    let race = session.results.scenario.race.laps;
    ui.label(format!(
        "Follow the race on screen ({race} lap(s), limit {:.0} s) from the logger's CSV (distance_m or GPS), \
         re-planned at every lap line.",
        session.results.scenario.race_time_max_s()
    ));
    let mut start = None;
    ui.horizontal(|ui| {
        let f = &mut session.race.form;
        let label = ui.label("telemetry log");
        ui.add(
            egui::TextEdit::singleline(&mut f.path)
                .desired_width(260.0)
                .hint_text("path to the logger's CSV"),
        )
        .labelled_by(label.id);
        ui.checkbox(&mut f.as_it_grows, "as it grows")
            .on_hover_text(
                "wait at the end of the file for more (a logger writing it now); off: replay it",
            );
        if !f.as_it_grows {
            ui.add(
                egui::DragValue::new(&mut f.replay_speed)
                    .range(0.0..=1000.0)
                    .speed(0.5)
                    .prefix("× ")
                    .suffix(" real time (0: at once)"),
            );
        }
        if ui.button("Follow file").clicked() {
            start = Some(RaceSource::File {
                path: f.path.trim().to_string(),
                replay_speed: (!f.as_it_grows).then_some(f.replay_speed),
            });
        }
    });
    ui.horizontal(|ui| {
        let f = &mut session.race.form;
        let label = ui.label("logger columns");
        ui.add(
            egui::TextEdit::singleline(&mut f.columns)
                .desired_width(360.0)
                .hint_text("time=1,distance_m=2,… (empty: a header line first)"),
        )
        .labelled_by(label.id)
        .on_hover_text(
            "for a logger that writes no header: which column holds what, as `--columns` \
             (quantities: time, distance_m, speed_kmh, speed_mps, lat, lon, power_w, voltage_v, \
             current_a, energy_j, throttle_pct, ignore)",
        );
    });
    ui.horizontal(|ui| {
        let f = &mut session.race.form;
        let label = ui.label("MQTT broker");
        ui.add(egui::TextEdit::singleline(&mut f.broker).desired_width(140.0))
            .labelled_by(label.id);
        let label = ui.label("topic");
        ui.add(egui::TextEdit::singleline(&mut f.topic).desired_width(120.0))
            .labelled_by(label.id);
        if ui.button("Connect").clicked() {
            start = Some(RaceSource::Mqtt {
                broker: f.broker.trim().to_string(),
                topic: f.topic.trim().to_string(),
            });
        }
    });
    ui.horizontal(|ui| {
        let active = session.race.active();
        if ui.add_enabled(active, egui::Button::new("Stop")).clicked() {
            session.race.stop();
        }
        if ui
            .add_enabled(
                active && session.race.position.is_some(),
                egui::Button::new("Re-plan now"),
            )
            .on_hover_text("plan the rest of the race from the last sample")
            .clicked()
        {
            session.race.replan_now();
        }
        match (&session.race.following, active) {
            (Some(name), true) => ui.label(format!("following {name}")),
            (Some(name), false) => ui.label(format!("{name}: no longer followed")),
            (None, _) => ui.label("not following a race"),
        };
    });
    if let Some(s) = start {
        session.follow_race(s);
    }
}

/// Where the car stands against the plan.
fn standing_ui(ui: &mut Ui, session: &Session) {
    let r = &session.race;
    if let Some(f) = &r.finish {
        let (text, colour) = if f.on_time {
            (
                format!(
                    "FINISH at {:.1} s, on time ({:.0} s limit)",
                    f.race_s, r.limit_s
                ),
                AHEAD,
            )
        } else {
            (
                format!(
                    "FINISH at {:.1} s, OVER THE {:.0} s LIMIT",
                    f.race_s, r.limit_s
                ),
                BEHIND,
            )
        };
        ui.label(RichText::new(text).size(20.0).color(colour));
        ui.label(format!("{:.0} J over {:.1} m", f.energy_j, f.race_m));
        return;
    }
    let Some(p) = &r.position else {
        ui.label("no telemetry yet");
        return;
    };
    ui.label(
        RichText::new(format!(
            "lap {} of {} · {:.0} m · {:.1} km/h · {:.1} s",
            p.lap, r.laps_in_race, p.lap_m, p.speed_kmh, p.race_s
        ))
        .size(18.0),
    );
    let (pace, colour) = if p.ahead_s.abs() < 0.5 {
        ("on the plan".to_string(), AHEAD)
    } else if p.ahead_s > 0.0 {
        (format!("{:.1} s ahead of the plan", p.ahead_s), AHEAD)
    } else {
        (format!("{:.1} s behind the plan", -p.ahead_s), BEHIND)
    };
    ui.label(RichText::new(pace).size(20.0).color(colour));
    ui.label(format!(
        "energy {:.0} J, {:+.0} J against the plan · projected {:.0} J",
        p.energy_j, p.energy_over_plan_j, p.projected_energy_j
    ));
    if p.finish_at_risk {
        ui.label(
            RichText::new(format!(
                "FINISH AT RISK: projected {:.1} s, limit {:.0} s",
                p.projected_finish_s, r.limit_s
            ))
            .size(20.0)
            .color(BEHIND),
        );
    } else {
        ui.label(format!(
            "projected finish {:.1} s, {:.1} s to spare",
            p.projected_finish_s,
            r.limit_s - p.projected_finish_s
        ));
    }
}

/// The last re-plan: the radio call and the lap's instructions.
fn replan_ui(ui: &mut Ui, session: &Session) {
    let Some(r) = &session.race.replan else {
        return;
    };
    ui.separator();
    let colour = if r.feasible && r.legal {
        Color32::WHITE
    } else {
        CAUTION
    };
    ui.label(RichText::new(format!("RADIO  {}", r.radio)).color(colour));
    ui.label(format!(
        "re-planned from lap {} at {:.1} s in {:.2} s: finish {:.1} s, {:.0} J (the plan before: {:.0} J)",
        r.lap, r.race_s, r.solve_s, r.projected_race_time_s, r.projected_energy_j, r.previous_projection_j
    ));
    for (k, line) in r.instructions.iter().enumerate() {
        ui.label(format!("{}. {line}", k + 1));
    }
}

/// The laps done so far.
fn laps_ui(ui: &mut Ui, session: &Session) {
    let laps = &session.race.laps;
    if laps.is_empty() {
        return;
    }
    ui.separator();
    egui::Grid::new("race_laps").striped(true).show(ui, |ui| {
        for h in ["lap", "time s", "energy J", "at the line km/h"] {
            ui.strong(h);
        }
        ui.end_row();
        for l in laps {
            ui.label(l.lap.to_string());
            ui.label(format!("{:.1}", l.time_s));
            ui.label(format!("{:.0}", l.energy_j));
            ui.label(format!("{:.1}", l.end_speed_kmh));
            ui.end_row();
        }
    });
}

/// Connection news and skipped lines.
fn notices_ui(ui: &mut Ui, session: &Session) {
    let n = &session.race.notices;
    if n.is_empty() {
        return;
    }
    ui.separator();
    ui.collapsing(format!("telemetry notices ({})", n.len()), |ui| {
        for line in n {
            ui.label(line);
        }
    });
}
