//! The panels: each `*_ui` function draws one part of the app and reports whether
//! the user changed something that needs a re-simulation.

use crate::palette;
use egui::{Color32, RichText, Ui};
use egui_plot::{Bar, BarChart, Heatmap, Legend, Line, Plot, PlotPoint, PlotPoints, Points};

pub use egui_plot::PlotTransform;

use super::state::{Results, Settings};
use super::worker::{Job, JobKind};
use crate::model::scenario::{BRAKE_NODE_STEP_KMH, BRAKE_NODES, brake_node_speeds_kmh};
use crate::model::{Mode, Powertrain, Scenario};
use crate::opt::sensitivity::Case;
use crate::units::{j_to_kwh, kmh_to_mps, mps_to_kmh, radps_to_rpm};

const DRIVE: Color32 = color(palette::DRIVE_SRGB);
const COAST: Color32 = color(palette::COAST_SRGB);
const BRAKE: Color32 = color(palette::BRAKE_SRGB);

/// A palette colour as egui's.
pub const fn color(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

fn mode_color(m: Mode) -> Color32 {
    match m {
        Mode::Motor => DRIVE,
        Mode::Coast => COAST,
        Mode::Generator => BRAKE,
    }
}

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

/// Contours of equal loss in a map: for each level, the torque where the loss
/// reaches it at each speed (loss grows with torque).
fn loss_contour(
    pt: &Powertrain,
    generator: bool,
    level_w: f64,
    speeds_kmh: &[f64],
    r_m: f64,
) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for &v in speeds_kmh {
        let omega = kmh_to_mps(v) / r_m;
        let loss = |m: f64| {
            if generator {
                pt.generator.loss_w(omega, m)
            } else {
                pt.motor.loss_w(omega, m)
            }
        };
        let (mut lo, mut hi) = (0.0, 45.0);
        if loss(lo) > level_w || loss(hi) < level_w {
            continue;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if loss(mid) < level_w {
                lo = mid
            } else {
                hi = mid
            }
        }
        out.push([v, if generator { -lo } else { lo }]);
    }
    out
}

/// Efficiency of a map on a speed × torque grid, row by row from the bottom of
/// the plot (egui_plot's order): the smallest drive torque first (motor), the
/// largest braking torque first (generator, plotted with negative torques).
fn efficiency_grid(
    pt: &Powertrain,
    generator: bool,
    r_m: f64,
    cols: usize,
    rows: usize,
) -> Vec<f64> {
    let mut v = Vec::with_capacity(cols * rows);
    for row in 0..rows {
        let j = if generator { rows - 1 - row } else { row };
        let m = 45.0 * (j as f64 + 0.5) / rows as f64;
        for i in 0..cols {
            let kmh = 32.0 * (i as f64 + 0.5) / cols as f64;
            let omega = kmh_to_mps(kmh) / r_m;
            let mech = m * omega;
            let eff = if generator {
                (mech - pt.generator.loss_w(omega, m)) / mech
            } else {
                mech / (mech + pt.motor.loss_w(omega, m))
            };
            v.push(eff.clamp(0.0, 1.0));
        }
    }
    v
}

/// The braking-torque editor over the generator map: returns true on an edit.
pub fn braking_ui(
    ui: &mut Ui,
    s: &mut Settings,
    r: &Results,
    dragging: &mut Option<usize>,
    transform: &mut Option<egui_plot::PlotTransform>,
) -> bool {
    let before = s.torque_nm.clone();
    let sc = &r.scenario;
    let rw = sc.vehicle.wheel_radius_m;
    let b = &r.braking;
    ui.horizontal(|ui| {
        ui.label(RichText::new(format!("Recovered {:.0} J", b.recovered_energy_j)).strong());
        ui.label(format!(
            "· efficiency {:.1} %",
            100.0 * b.recovery_efficiency
        ));
        ui.label(format!("· distance {:.2} m", b.braking_distance_m));
        ui.label(format!("· time {:.2} s", b.braking_time_s));
        ui.label("(30 to 3 km/h; drag the points or type values)");
    });
    let speeds: Vec<f64> = (0..=64).map(|k| k as f64 * 0.5).collect();
    let envelope: Vec<[f64; 2]> = speeds
        .iter()
        .map(|&v| [v, -sc.powertrain.max_brake_torque_nm(kmh_to_mps(v) / rw)])
        .collect();
    let (cols, rows) = (64, 45);
    let heat = efficiency_grid(&sc.powertrain, true, rw, cols, rows);
    let nodes: Vec<[f64; 2]> = brake_node_speeds_kmh()
        .iter()
        .zip(&s.torque_nm)
        .map(|(v, t)| [*v, *t])
        .collect();
    let ops: Vec<[f64; 2]> = r
        .braking_trace
        .iter()
        .map(|p| [mps_to_kmh(p.speed_mps), p.torque_nm])
        .collect();
    let plot = Plot::new("braking_plot")
        .height((ui.available_height() - 70.0).max(160.0))
        .legend(Legend::default())
        .x_axis_label("speed (km/h)")
        .y_axis_label("braking torque (Nm)")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_x(0.0)
        .include_x(32.0)
        .include_y(0.0)
        .include_y(-45.0);
    let out = plot.show(ui, |p| {
        p.heatmap(
            Heatmap::new(heat, cols)
                .at(PlotPoint::new(0.0, -45.0))
                .size(32.0, 45.0)
                .show_labels(false)
                .name("generator efficiency (0-1)"),
        );
        for level in [25.0, 50.0, 100.0, 200.0] {
            let c = loss_contour(&sc.powertrain, true, level, &speeds, rw);
            p.line(
                Line::new(format!("loss {level:.0} W"), PlotPoints::from(c))
                    .color(Color32::from_gray(230))
                    .width(1.0),
            );
        }
        p.line(
            Line::new("envelope", PlotPoints::from(envelope))
                .color(Color32::BLACK)
                .width(2.0),
        );
        p.points(
            Points::new("braking run", PlotPoints::from(ops))
                .color(Color32::from_rgb(255, 200, 40))
                .radius(2.0),
        );
        p.line(
            Line::new("torque function", PlotPoints::from(nodes.clone()))
                .color(BRAKE)
                .width(2.0),
        );
        p.points(
            Points::new("nodes", PlotPoints::from(nodes.clone()))
                .color(BRAKE)
                .radius(5.0),
        );
        let resp = p.response().clone();
        let pointer = p.pointer_coordinate();
        (resp, pointer)
    });
    *transform = Some(out.transform);
    let (resp, pointer) = out.inner;
    if resp.drag_started()
        && let Some(pt) = pointer
    {
        *dragging = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (i, ((n[0] - pt.x) / 32.0).hypot((n[1] - pt.y) / 45.0)))
            .filter(|(_, d)| *d < 0.06)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
    }
    if resp.dragged()
        && let (Some(i), Some(pt)) = (*dragging, pointer)
    {
        s.torque_nm[i] = pt.y.clamp(-45.0, 0.0);
    }
    if resp.drag_stopped() {
        *dragging = None;
    }
    ui.horizontal_wrapped(|ui| {
        for i in 0..BRAKE_NODES {
            ui.label(format!("{:.1}", i as f64 * BRAKE_NODE_STEP_KMH));
            ui.add(
                egui::DragValue::new(&mut s.torque_nm[i])
                    .range(-45.0..=0.0)
                    .speed(0.1)
                    .fixed_decimals(1)
                    .suffix(" Nm"),
            );
        }
    });
    before != s.torque_nm
}

fn map_plot(ui: &mut Ui, id: &str, sc: &Scenario, r: &Results, generator: bool, height: f32) {
    let rw = sc.vehicle.wheel_radius_m;
    let (cols, rows) = (64, 45);
    let heat = efficiency_grid(&sc.powertrain, generator, rw, cols, rows);
    let sign = if generator { -1.0 } else { 1.0 };
    let speeds: Vec<f64> = (0..=64).map(|k| k as f64 * 0.5).collect();
    let env: Vec<[f64; 2]> = speeds
        .iter()
        .map(|&v| {
            let w = kmh_to_mps(v) / rw;
            [
                v,
                sign * if generator {
                    sc.powertrain.max_brake_torque_nm(w)
                } else {
                    sc.powertrain.max_drive_torque_nm(w)
                },
            ]
        })
        .collect();
    let want = if generator {
        Mode::Generator
    } else {
        Mode::Motor
    };
    let ops: Vec<[f64; 2]> = r
        .lap_trace
        .iter()
        .filter(|p| p.mode == want)
        .map(|p| [mps_to_kmh(p.speed_mps), p.torque_nm])
        .collect();
    Plot::new(id)
        .height(height)
        .legend(Legend::default())
        .x_axis_label(format!(
            "speed (km/h); wheel rpm = km/h × {:.2}",
            radps_to_rpm(kmh_to_mps(1.0) / rw)
        ))
        .y_axis_label(if generator {
            "braking torque (Nm)"
        } else {
            "drive torque (Nm)"
        })
        .include_x(0.0)
        .include_x(32.0)
        .include_y(0.0)
        .include_y(sign * 45.0)
        .show(ui, |p| {
            let at = if generator {
                PlotPoint::new(0.0, -45.0)
            } else {
                PlotPoint::new(0.0, 0.0)
            };
            p.heatmap(
                Heatmap::new(heat, cols)
                    .at(at)
                    .size(32.0, 45.0)
                    .show_labels(false)
                    .name(if generator {
                        "generator efficiency"
                    } else {
                        "motor efficiency"
                    }),
            );
            for level in [50.0, 100.0, 200.0] {
                let c = loss_contour(&sc.powertrain, generator, level, &speeds, rw);
                p.line(
                    Line::new(format!("loss {level:.0} W"), PlotPoints::from(c))
                        .color(Color32::from_gray(230))
                        .width(1.0),
                );
            }
            p.line(
                Line::new("envelope", PlotPoints::from(env))
                    .color(Color32::BLACK)
                    .width(2.0),
            );
            p.points(
                Points::new("lap operating points", PlotPoints::from(ops))
                    .color(mode_color(want))
                    .radius(2.0),
            );
        });
}

/// Motor and generator maps with the lap's operating points.
pub fn efficiency_ui(ui: &mut Ui, r: &Results) {
    let h = (ui.available_height() - 30.0).max(200.0);
    ui.label(format!("Colour: efficiency from 0 (dark violet) to 1 (dark red). Operating points of the lap: {} in motor mode, {} in generator mode", r.lap_trace.iter().filter(|p| p.mode == Mode::Motor).count(), r.lap_trace.iter().filter(|p| p.mode == Mode::Generator).count()));
    ui.columns(2, |c| {
        map_plot(&mut c[0], "motor_map", &r.scenario, r, false, h);
        map_plot(&mut c[1], "generator_map", &r.scenario, r, true, h);
    });
}

/// Speed and cumulative energy along the lap with the drive/coast/brake band
/// (the paper's Figures 13–14).
pub fn strategy_ui(ui: &mut Ui, r: &Results) -> bool {
    let export = ui
        .button("Export driver briefing (ecolap-briefing.png)")
        .clicked();
    let h = ((ui.available_height() - 20.0) / 2.0).max(120.0);
    let band = |m: Mode| -> Vec<[f64; 2]> {
        r.lap_trace
            .iter()
            .map(|p| [p.s_m, if p.mode == m { -1.0 } else { f64::NAN }])
            .collect()
    };
    let speed: Vec<[f64; 2]> = r
        .lap_trace
        .iter()
        .map(|p| [p.s_m, mps_to_kmh(p.speed_mps)])
        .collect();
    Plot::new("speed_plot")
        .height(h)
        .legend(Legend::default())
        .y_axis_label("speed (km/h)")
        .include_y(-2.0)
        .include_y(32.0)
        .show(ui, |p| {
            p.line(
                Line::new("speed", PlotPoints::from(speed))
                    .color(Color32::from_gray(235))
                    .width(2.0),
            );
            for (m, c, name) in [
                (Mode::Motor, DRIVE, "drive"),
                (Mode::Coast, COAST, "coast"),
                (Mode::Generator, BRAKE, "brake"),
            ] {
                p.line(
                    Line::new(name, PlotPoints::from(band(m)))
                        .color(c)
                        .width(8.0),
                );
            }
        });
    let energy: Vec<[f64; 2]> = r
        .lap_trace
        .iter()
        .map(|p| [p.s_m, p.energy_j / 1000.0])
        .collect();
    Plot::new("energy_plot")
        .height(h)
        .x_axis_label("distance (m)")
        .y_axis_label("cumulative energy (kJ)")
        .show(ui, |p| {
            p.line(
                Line::new("net electric energy", PlotPoints::from(energy))
                    .color(Color32::from_rgb(200, 90, 0))
                    .width(2.0),
            );
        });
    export
}

/// The optimiser: start, progress, cancel, apply.
pub fn optimizer_ui(ui: &mut Ui, job: &mut Option<Job>, message: &str) -> Option<JobKind> {
    let mut start = None;
    ui.horizontal(|ui| {
        let running = job.as_ref().is_some_and(|j| !j.finished);
        for kind in [JobKind::BrakingGa, JobKind::StrategyGa, JobKind::StrategyDp] {
            if ui
                .add_enabled(!running, egui::Button::new(format!("Run {}", kind.label())))
                .clicked()
            {
                start = Some(kind);
            }
        }
        if running
            && ui.button("Cancel").clicked()
            && let Some(j) = job.as_ref()
        {
            j.cancel();
        }
    });
    if let Some(j) = job.as_ref() {
        let last = j.history.last().copied();
        ui.label(format!(
            "{}: {} · generation {} · best {} · {} evaluations",
            j.kind.label(),
            if j.finished { "finished" } else { "running" },
            last.map_or(0, |l| l.0),
            last.map_or("-".into(), |l| if l.1.is_finite() {
                format!("{:.1}", l.1)
            } else {
                "-".into()
            }),
            j.evaluations
        ));
        let pts: Vec<[f64; 2]> = j
            .history
            .iter()
            .filter(|h| h.1.is_finite())
            .map(|h| [h.0 as f64, h.1])
            .collect();
        Plot::new("convergence")
            .height((ui.available_height() - 40.0).max(120.0))
            .x_axis_label("generation")
            .y_axis_label(if j.kind == JobKind::BrakingGa {
                "recovered energy (J)"
            } else {
                "lap cost (J)"
            })
            .show(ui, |p| {
                p.line(Line::new("best", PlotPoints::from(pts)).width(2.0));
            });
    } else {
        ui.label("Runs on a background thread; the results are applied to the scenario when done.");
    }
    if !message.is_empty() {
        ui.label(message);
    }
    start
}

/// The sensitivity sweep: bar charts and the table.
pub fn sensitivity_ui(ui: &mut Ui, cases: &[Case], job: &Option<Job>) -> bool {
    let running = job
        .as_ref()
        .is_some_and(|j| !j.finished && j.kind == JobKind::Sensitivity);
    let start = ui
        .add_enabled(
            !running && job.as_ref().is_none_or(|j| j.finished),
            egui::Button::new("Run sensitivity (mass and resistance sweeps, 3 attempts each)"),
        )
        .clicked();
    if running {
        ui.label(format!(
            "running... case {} of 11",
            job.as_ref()
                .and_then(|j| j.history.last())
                .map_or(0, |h| h.0 + 1)
        ));
    }
    if cases.is_empty() {
        ui.label("No results yet.");
        return start;
    }
    let bars = |filter: &dyn Fn(&Case) -> bool, key: &dyn Fn(&Case) -> f64| -> Vec<Bar> {
        cases
            .iter()
            .filter(|c| filter(c))
            .enumerate()
            .map(|(i, c)| Bar::new(i as f64, c.recovered_energy_j).name(format!("{:.2}", key(c))))
            .collect()
    };
    ui.columns(2, |c| {
        Plot::new("mass_bars")
            .height(160.0)
            .y_axis_label("recovered energy (J)")
            .x_axis_label("mass ratio cases")
            .show(&mut c[0], |p| {
                p.bar_chart(
                    BarChart::new(
                        "mass",
                        bars(&|c| c.resistance_ratio == 1.0, &|c| c.mass_ratio),
                    )
                    .color(DRIVE),
                );
            });
        Plot::new("res_bars")
            .height(160.0)
            .x_axis_label("resistance ratio cases")
            .show(&mut c[1], |p| {
                p.bar_chart(
                    BarChart::new(
                        "resistance",
                        bars(&|c| c.mass_ratio == 1.0, &|c| c.resistance_ratio),
                    )
                    .color(COAST),
                );
            });
    });
    egui::Grid::new("sens_table").striped(true).show(ui, |ui| {
        for h in [
            "mass ratio",
            "resistance ratio",
            "mass (kg)",
            "recovered (J)",
            "efficiency (%)",
            "distance (m)",
            "generations",
        ] {
            ui.strong(h);
        }
        ui.end_row();
        for c in cases {
            ui.label(format!("{:.2}", c.mass_ratio));
            ui.label(format!("{:.2}", c.resistance_ratio));
            ui.label(format!("{:.1}", c.mass_kg));
            ui.label(format!("{:.1}", c.recovered_energy_j));
            ui.label(format!("{:.2}", 100.0 * c.recovery_efficiency));
            ui.label(format!("{:.2}", c.braking_distance_m));
            ui.label(format!("{}", c.generations));
            ui.end_row();
        }
    });
    start
}
