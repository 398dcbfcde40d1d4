//! The Vehicle & scenario panel: mass, resistance, lap-time limit, regen, track,
//! race (laps, stops, dwell), the view options, and the lap summary with the rules
//! the strategy breaks.

use egui::{RichText, Ui};

use super::{BRAKE, DRIVE};
use crate::session::state::{Results, Settings};
use crate::units::{j_to_kwh, mps_to_kmh};

/// Vehicle & scenario: returns true when an edit needs a re-simulation.
pub fn scenario_ui(ui: &mut Ui, s: &mut Settings, r: &Results) -> bool {
    let before = s.clone();
    ui.heading("Vehicle & scenario");
    ui.add(
        egui::Slider::new(&mut s.mass_kg, 80.0..=400.0)
            .suffix(" kg")
            .fixed_decimals(1)
            .text("vehicle mass"),
    );
    ui.add(
        egui::Slider::new(&mut s.resistance_ratio, 0.0..=2.0)
            .fixed_decimals(2)
            .text("resistance ratio"),
    );
    ui.add(
        egui::Slider::new(&mut s.lap_time_limit_s, 200.0..=500.0)
            .suffix(" s")
            .fixed_decimals(0)
            .text("lap time limit"),
    );
    ui.checkbox(&mut s.regen, "regenerative braking");
    egui::ComboBox::from_label(format!("track ({:.0} m)", r.scenario.track.length_m()))
        .selected_text(s.track.clone())
        .show_ui(ui, |ui| {
            for name in crate::model::Track::builtin_names() {
                ui.selectable_value(&mut s.track, name.to_string(), name);
            }
        });
    ui.separator();
    ui.heading("Race");
    ui.add(
        egui::Slider::new(&mut s.laps, 1..=10)
            .text("laps")
            .clamping(egui::SliderClamping::Always),
    );
    ui.horizontal(|ui| {
        // Edited in a buffer and taken over on Enter or when the field loses focus,
        // so half-typed distances are not applied.
        let id = ui.make_persistent_id("stops_buffer");
        let mut buf = ui
            .data_mut(|d| d.get_temp::<String>(id))
            .unwrap_or_else(|| s.stops_text.clone());
        let label = ui.label("stops (m)");
        let resp = ui
            .add(
                egui::TextEdit::singleline(&mut buf)
                    .desired_width(120.0)
                    .hint_text("e.g. 1200"),
            )
            .labelled_by(label.id)
            .on_hover_text("Mandatory stop lines in every lap, m from the lap line, on the 10 m grid, comma-separated; Enter applies");
        if resp.lost_focus() {
            s.stops_text = buf.clone();
        } else if !resp.has_focus() {
            buf = s.stops_text.clone();
        }
        ui.data_mut(|d| d.insert_temp(id, buf));
    });
    ui.add(
        egui::Slider::new(&mut s.stop_dwell_s, 0.0..=60.0)
            .suffix(" s")
            .fixed_decimals(0)
            .text("stop dwell"),
    );
    ui.separator();
    ui.heading(if r.scenario.race.laps > 1 {
        "Race result"
    } else {
        "Lap"
    })
    .on_hover_text(format!(
        "last re-simulation (lap + braking): {:.3} ms",
        1e3 * r.resim_s
    ));
    let lap = &r.lap;
    egui::Grid::new("lap").num_columns(2).show(ui, |ui| {
        ui.label("Net energy");
        ui.label(RichText::new(format!("{:.0} J", lap.energy_j)).strong());
        ui.end_row();
        ui.label("Efficiency");
        ui.label(format!(
            "{:.0} km/kWh",
            lap.distance_m / 1000.0 / j_to_kwh(lap.energy_j.max(1e-9))
        ));
        ui.end_row();
        ui.label("Drive / recovered");
        ui.label(format!(
            "{:.0} J / {:.0} J",
            lap.drive_energy_j, lap.recovered_energy_j
        ));
        ui.end_row();
        ui.label(if r.scenario.race.laps > 1 {
            "Race time"
        } else {
            "Lap time"
        });
        ui.label(format!(
            "{:.1} s (limit {:.0} s)",
            lap.lap_time_s,
            r.scenario.race_time_max_s()
        ));
        ui.end_row();
        if !r.scenario.race.stops_m.is_empty() {
            ui.label("Stops made");
            ui.label(format!(
                "{} of {}",
                lap.stops_made,
                r.scenario.race.laps * r.scenario.race.stops_m.len()
            ));
            ui.end_row();
        }
        ui.label("Distance");
        ui.label(format!("{:.1} m", lap.distance_m));
        ui.end_row();
        if let (Some(bs), Some(bv)) = (lap.brake_start_m, lap.brake_start_speed_mps) {
            ui.label("Braking from");
            ui.label(format!("{bs:.0} m at {:.1} km/h", mps_to_kmh(bv)));
            ui.end_row();
        }
    });
    let rules = if r.scenario.race.laps > 1 || !r.scenario.race.stops_m.is_empty() {
        "race rules"
    } else {
        "lap rules"
    };
    if r.verdict.is_legal() {
        ui.colored_label(DRIVE, format!("meets the {rules}"));
    } else {
        ui.colored_label(BRAKE, format!("violates the {rules}:"));
        for v in &r.verdict.violations {
            ui.colored_label(BRAKE, format!("• {v}"));
        }
    }
    ui.separator();
    ui.heading("3D view");
    ui.add(egui::Slider::new(&mut s.exaggeration, 1.0..=60.0).text("height ×"));
    ui.checkbox(&mut s.color_by_speed, "colour lap by speed");
    ui.checkbox(&mut s.follow_car, "follow car");
    ui.small("drag: orbit · right-drag or shift-drag: pan · scroll: zoom");
    ui.separator();
    if ui.button("Reset to defaults").clicked() {
        *s = Settings::default();
    }
    let sim = |a: &Settings| {
        (
            a.mass_kg,
            a.resistance_ratio,
            a.lap_time_limit_s,
            a.regen,
            a.torque_nm.clone(),
            a.strategy.clone(),
        )
    };
    sim(&before) != sim(s)
}
