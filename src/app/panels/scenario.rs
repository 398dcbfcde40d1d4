//! The Vehicle & scenario panel: mass, resistance, lap-time limit, regen, wind, track,
//! race (laps, stops, dwell), drivability (margin, minimum action, pulse cap), and
//! the 3D view's options.

use egui::Ui;

use crate::session::state::{Results, Settings};

/// Vehicle & scenario and the race; the session compares the settings before and
/// after the frame to see what changed.
pub fn scenario_ui(ui: &mut Ui, s: &mut Settings, r: &Results) {
    ui.weak("Start here: set the car and the race on the left; the lap panel below follows with the optimum of every edit.");
    ui.heading("Vehicle & scenario");
    ui.add(
        egui::Slider::new(&mut s.mass_kg, 50.0..=300.0)
            .suffix(" kg")
            .step_by(0.5)
            .drag_value_speed(0.1)
            .fixed_decimals(1)
            .text("vehicle mass"),
    )
    .on_hover_text("Drag the number for 0.1 kg steps, or type a value");
    ui.add(
        egui::Slider::new(&mut s.resistance_ratio, 0.0..=2.0)
            .fixed_decimals(2)
            .text("resistance ratio"),
    );
    car_ui(ui, s, r);
    ui.add(
        egui::Slider::new(&mut s.lap_time_limit_s, 200.0..=1200.0)
            .suffix(" s")
            .fixed_decimals(0)
            .text("lap time limit"),
    );
    ui.checkbox(&mut s.regen, "regenerative braking");
    ui.add(
        egui::Slider::new(&mut s.wind_mps, 0.0..=crate::model::weather::MAX_WIND_MPS)
            .suffix(" m/s")
            .fixed_decimals(1)
            .text("wind"),
    )
    .on_hover_text("A steady wind: it acts on the aerodynamic drag along the car's heading");
    ui.add_enabled(
        s.wind_mps > 0.0,
        egui::Slider::new(&mut s.wind_from_deg, 0.0..=360.0)
            .suffix("°")
            .fixed_decimals(0)
            .text("wind from"),
    )
    .on_hover_text("Where the wind blows from, clockwise from north: 270° is a westerly");
    egui::ComboBox::from_label(format!("track ({:.0} m)", r.scenario.track.length_m()))
        .selected_text(s.track.clone())
        .show_ui(ui, |ui| {
            for name in crate::model::Track::builtin_names() {
                ui.selectable_value(&mut s.track, name.to_string(), name);
            }
            // A track from a file stays in the list while it is the one run on.
            let current = r.scenario.track.name.clone();
            if !crate::model::Track::builtin_names().contains(&current.as_str()) {
                ui.selectable_value(&mut s.track, current.clone(), format!("{current} (file)"));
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
    drivability_ui(ui, s);
    reset_ui(ui, s);
}

/// The car's physical parameters, each road-load term in the form the vehicle
/// file gives it, with what it resolves to.
fn car_ui(ui: &mut Ui, s: &mut Settings, r: &Results) {
    let v = &r.scenario.vehicle;
    let res = &v.resistance;
    egui::CollapsingHeader::new(format!("Car: {}", v.name))
        .id_salt("car_section")
        .default_open(false)
        .show(ui, |ui| {
            let c = &mut s.car;
            if res.rolling_coefficient.is_some() {
                ui.add(
                    egui::Slider::new(&mut c.rolling_coefficient, 0.0005..=0.02)
                        .logarithmic(true)
                        .fixed_decimals(4)
                        .text("rolling coefficient Crr"),
                );
                ui.weak(format!("A = Crr·m·g = {:.2} N (follows the mass)", res.a_n));
            } else {
                ui.add(
                    egui::Slider::new(&mut c.a_n, 0.0..=40.0)
                        .suffix(" N")
                        .fixed_decimals(2)
                        .text("rolling term A"),
                );
            }
            ui.add(
                egui::Slider::new(&mut c.b_n_per_mps, 0.0..=5.0)
                    .suffix(" N/(m/s)")
                    .fixed_decimals(3)
                    .text("drivetrain term B"),
            );
            if res.drag.is_some() {
                ui.add(
                    egui::Slider::new(&mut c.drag_area_m2, 0.005..=1.5)
                        .logarithmic(true)
                        .suffix(" m²")
                        .fixed_decimals(3)
                        .text("drag area Cd·A"),
                );
                ui.weak(format!(
                    "C = ½·ρ·Cd·A = {:.4} N/(m/s)² (ρ {:.3} kg/m³)",
                    res.c_n_per_mps2, res.air_density_kg_per_m3
                ));
            } else {
                ui.add(
                    egui::Slider::new(&mut c.c_n_per_mps2, 0.0..=0.5)
                        .logarithmic(true)
                        .suffix(" N/(m/s)²")
                        .fixed_decimals(4)
                        .text("aerodynamic term C"),
                );
            }
            ui.add(
                egui::Slider::new(&mut c.wheel_radius_m, 0.15..=0.4)
                    .suffix(" m")
                    .fixed_decimals(3)
                    .text("wheel radius"),
            );
            if matches!(v.drive, Some(crate::model::motor::DriveSpec::Motor(_))) {
                ui.add(
                    egui::Slider::new(&mut c.gear_ratio, 1.0..=40.0)
                        .logarithmic(true)
                        .fixed_decimals(2)
                        .text("gear ratio"),
                );
                ui.add(
                    egui::Slider::new(&mut c.motor_resistance_ohm, 0.0..=3.0)
                        .suffix(" Ω")
                        .fixed_decimals(3)
                        .text("motor resistance R"),
                );
            }
            ui.weak(format!(
                "powertrain: {}",
                r.scenario.powertrain_description()
            ))
            .on_hover_text(
                "Measured maps come from a scenario's powertrain_dir; a vehicle file's \
                     [motor] or [powertrain] table makes them from a datasheet",
            );
        });
}

/// "Reset to defaults", asked first; the view (tab, camera, files) stays, and the
/// reset is one step of undo.
fn reset_ui(ui: &mut Ui, s: &mut Settings) {
    let id = ui.make_persistent_id("reset_asked");
    let asked = ui.data(|d| d.get_temp::<bool>(id)).unwrap_or(false);
    if !asked {
        if ui.button("Reset to defaults").clicked() {
            ui.data_mut(|d| d.insert_temp(id, true));
        }
        return;
    }
    ui.horizontal(|ui| {
        ui.label("Reset the scenario settings to the defaults?");
        if ui.button("Reset").clicked() {
            *s = Settings::default().with_view_of(s);
            ui.data_mut(|d| d.insert_temp(id, false));
        }
        if ui.button("Cancel").clicked() {
            ui.data_mut(|d| d.insert_temp(id, false));
        }
    });
}

/// What makes a plan drivable: margin, minimum action, pulse cap.
fn drivability_ui(ui: &mut Ui, s: &mut Settings) {
    ui.separator();
    ui.heading("Drivability");
    ui.add(
        egui::Slider::new(&mut s.time_margin_s, 0.0..=30.0)
            .suffix(" s")
            .fixed_decimals(1)
            .text("time margin"),
    )
    .on_hover_text("Plans finish at least this much under the time limit");
    ui.add(
        egui::Slider::new(&mut s.min_action_m, 0.0..=200.0)
            .suffix(" m")
            .step_by(10.0)
            .fixed_decimals(0)
            .text("minimum action"),
    )
    .on_hover_text(
        "Every drive or coast the driver holds lasts at least this long (the drive-off \
         and braking zones stay as the rules fix them)",
    );
    ui.horizontal(|ui| {
        let mut capped = s.max_pulses_per_lap.is_some();
        ui.checkbox(&mut capped, "cap pulses per lap");
        let mut cap = s.max_pulses_per_lap.unwrap_or(12);
        if capped {
            ui.add(
                egui::Slider::new(&mut cap, 1..=40)
                    .clamping(egui::SliderClamping::Always)
                    .text("pulses"),
            );
        }
        s.max_pulses_per_lap = capped.then_some(cap);
    });
}

/// The 3D view's options; returns whether "Frame the lap" was clicked (the 3D view
/// does it at its next frame, at its own aspect ratio).
pub fn view_ui(ui: &mut Ui, s: &mut Settings) -> bool {
    ui.separator();
    ui.heading("3D view");
    ui.add(egui::Slider::new(&mut s.exaggeration, 1.0..=60.0).text("height ×"));
    ui.checkbox(&mut s.color_by_speed, "colour lap by speed");
    ui.checkbox(&mut s.follow_car, "follow car");
    let frame = ui
        .button("Frame the lap")
        .on_hover_text("Zoom and centre the 3D view on the whole lap")
        .clicked();
    ui.small("drag: orbit · right-drag or shift-drag: pan · scroll: zoom");
    frame
}
