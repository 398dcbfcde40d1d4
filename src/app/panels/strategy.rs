//! The Strategy tab: speed and cumulative energy along the lap with the
//! drive / coast / brake band (the paper's Figures 13–14), the pinned baseline's
//! speed and energy dashed, lap and stop lines, the playback cursor, a readout
//! under the pointer, and where the energy goes: a stacked
//! bar per lap of the energy ledger ([`crate::sim::ledger`]), the pinned
//! baseline's beside it.

use crate::app::colour_grid::{Cells, ColourGrid, OnBackdrop};
use egui::{Color32, Ui};
use egui_plot::{
    Bar, BarChart, HoverPosition, Legend, Line, LineStyle, Plot, PlotPoint, PlotPoints, Points,
    VLine,
};

use super::{BRAKE, COAST, DRIVE, mode_color};
use crate::model::Mode;
use crate::session::baseline::Baseline;
use crate::session::logged::LoggedRun;
use crate::session::state::Results;

/// The baseline's lines.
const BASELINE: Color32 = Color32::from_rgb(120, 190, 255);
/// The logged run's line.
const LOGGED: Color32 = Color32::from_rgb(255, 170, 60);
use crate::units::mps_to_kmh;

/// Speed and cumulative energy along the lap with the drive/coast/brake band
/// (the paper's Figures 13–14).
pub fn strategy_ui(
    ui: &mut Ui,
    r: &Results,
    baseline: Option<&Baseline>,
    logged: Option<&LoggedRun>,
    cursor_s_m: f64,
) {
    if let Some(l) = logged {
        logged_lines_ui(ui, l);
    }
    let laps = r.scenario.race.laps;
    let splits_h = if laps > 1 {
        24.0 + 18.0 * laps as f32
    } else {
        0.0
    };
    let rows = laps.max(1) * if baseline.is_some() { 2 } else { 1 };
    let ledger_h = (40.0 + 18.0 * rows as f32).min(200.0);
    let h = ((ui.available_height() - 50.0 - splits_h - ledger_h) / 2.0).max(110.0);
    // Room past the end of the run, where the legends sit clear of the data.
    let end_m = r.lap_trace.last().map_or(1.0, |p| p.s_m);
    let legend_room_m = end_m * 1.2;
    speed_plot_ui(ui, r, baseline, logged, cursor_s_m, h, legend_room_m);
    energy_plot_ui(ui, r, baseline, cursor_s_m, h, legend_room_m);
    ledger_ui(ui, r, baseline, ledger_h);
    if laps > 1 {
        splits_ui(ui, r);
    }
}

/// One line per compared lap of the logged run (or why it could not be compared).
fn logged_lines_ui(ui: &mut Ui, l: &LoggedRun) {
    match &l.comparison {
        Ok(c) => {
            for lap in &c.laps {
                ui.colored_label(
                    LOGGED,
                    format!(
                        "log lap {}: measured {:.0} J in {:.1} s · as driven, in the model {:.0} J · \
                         plan {:.0} J in {:.1} s · speed RMS {:.1} km/h · {} stretch(es) off the plan",
                        lap.lap,
                        lap.measured_energy_j,
                        lap.measured_time_s,
                        lap.replayed_energy_j,
                        lap.planned_energy_j,
                        lap.planned_time_s,
                        lap.speed_rms_kmh,
                        lap.deviations.len()
                    ),
                );
            }
        }
        Err(e) => {
            ui.colored_label(LOGGED, format!("log {}: {e}", l.name));
        }
    }
}

/// Speed along the lap with the drive/coast/brake band, the baseline's and the
/// logged run's speed.
fn speed_plot_ui(
    ui: &mut Ui,
    r: &Results,
    baseline: Option<&Baseline>,
    logged: Option<&LoggedRun>,
    cursor_s_m: f64,
    h: f32,
    legend_room_m: f64,
) {
    let speed: Vec<[f64; 2]> = r
        .lap_trace
        .iter()
        .map(|p| [p.s_m, mps_to_kmh(p.speed_mps)])
        .collect();
    Plot::new("speed_plot")
        .height(h)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .include_x(0.0)
        .include_x(legend_room_m)
        .label_formatter(|pos| Some(readout(r, hover_x(pos))))
        .y_axis_label("speed (km/h)")
        .include_y(-2.0)
        .include_y(32.0)
        .show_on_backdrop(ui, |p| {
            p.line(
                Line::new("speed", PlotPoints::from(speed))
                    .color(Color32::from_gray(235))
                    .width(2.0),
            );
            if let Some(b) = baseline {
                let pts: Vec<[f64; 2]> = b
                    .lap_trace
                    .iter()
                    .map(|p| [p.s_m, mps_to_kmh(p.speed_mps)])
                    .collect();
                p.line(
                    Line::new("baseline speed", PlotPoints::from(pts))
                        .color(BASELINE)
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                );
            }
            if let Some(l) = logged {
                p.line(
                    Line::new("logged speed", PlotPoints::from(l.speed_by_distance()))
                        .color(LOGGED)
                        .width(1.5),
                );
            }
            marks(p, r, cursor_s_m);
            // The strip's colour key in the legend: a point a mode, under the
            // strip (which is opaque).
            for (c, name) in [(DRIVE, "drive"), (COAST, "coast"), (BRAKE, "brake")] {
                p.points(Points::new(name, vec![[0.0, -1.2]]).color(c).radius(1.0));
            }
            if let Some(strip) = mode_strip(r) {
                p.add(strip);
            }
        });
}

/// The most cells the drive/coast/brake strip has (a texture's width the GPU
/// surely takes); at least one a metre up to that.
const STRIP_CELLS_MAX: usize = 4096;

/// The drive/coast/brake strip under the speed curve, km/h from −2 to −0.4: one
/// cell per metre (or per the run's length / [`STRIP_CELLS_MAX`]), each the
/// colour of the mode at its middle; one texture, where three 8 px lines with
/// gaps were thousands of triangles. `None` for an empty run.
fn mode_strip(r: &Results) -> Option<ColourGrid> {
    let trace = &r.lap_trace;
    let end_m = trace.last()?.s_m;
    if end_m <= 0.0 {
        return None;
    }
    let cells = (end_m.ceil() as usize).clamp(1, STRIP_CELLS_MAX);
    let cell_m = end_m / cells as f64;
    let mut k = 0;
    let colours = (0..cells)
        .map(|i| {
            let mid_m = (i as f64 + 0.5) * cell_m;
            while k + 1 < trace.len() && trace[k + 1].s_m <= mid_m {
                k += 1;
            }
            mode_color(trace[k].mode)
        })
        .collect();
    Some(ColourGrid::new(
        "",
        Cells::new(colours, cells),
        PlotPoint::new(0.0, -2.0),
        PlotPoint::new(end_m, -0.4),
    ))
}

/// Cumulative net electric energy along the lap, the baseline's dashed.
fn energy_plot_ui(
    ui: &mut Ui,
    r: &Results,
    baseline: Option<&Baseline>,
    cursor_s_m: f64,
    h: f32,
    legend_room_m: f64,
) {
    let energy: Vec<[f64; 2]> = r
        .lap_trace
        .iter()
        .map(|p| [p.s_m, p.energy_j / 1000.0])
        .collect();
    Plot::new("energy_plot")
        .height(h)
        .legend(Legend::default().position(egui_plot::Corner::RightBottom))
        .include_x(0.0)
        .include_x(legend_room_m)
        .x_axis_label("distance (m)")
        .y_axis_label("cumulative energy (kJ)")
        .label_formatter(|pos| Some(readout(r, hover_x(pos))))
        .show_on_backdrop(ui, |p| {
            marks(p, r, cursor_s_m);
            p.line(
                Line::new("net electric energy", PlotPoints::from(energy))
                    .color(Color32::from_rgb(200, 90, 0))
                    .width(2.0),
            );
            if let Some(b) = baseline {
                let pts: Vec<[f64; 2]> = b
                    .lap_trace
                    .iter()
                    .map(|p| [p.s_m, p.energy_j / 1000.0])
                    .collect();
                p.line(
                    Line::new("baseline energy", PlotPoints::from(pts))
                        .color(BASELINE)
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                );
            }
        });
}

/// The ledger's colours, one per loss term, in [`crate::sim::ledger::Ledger::terms`] order.
const LEDGER_COLOURS: [Color32; 8] = [
    Color32::from_rgb(120, 200, 255),
    Color32::from_rgb(150, 150, 150),
    Color32::from_rgb(190, 140, 255),
    Color32::from_rgb(140, 110, 70),
    Color32::from_rgb(255, 140, 40),
    Color32::from_rgb(255, 210, 60),
    Color32::from_rgb(235, 31, 36),
    Color32::from_rgb(90, 220, 160),
];

/// A horizontal stacked bar per lap: what its net energy was spent on (kJ), with
/// the pinned baseline's lap beside it, paler.
fn ledger_ui(ui: &mut Ui, r: &Results, baseline: Option<&Baseline>, h: f32) {
    use crate::sim::ledger::lap_ledgers;
    let mine = lap_ledgers(&r.scenario, &r.lap_trace);
    let theirs = baseline.map(|b| lap_ledgers(&b.scenario, &b.lap_trace));
    let laps = mine.len();
    // Rows from the top: lap 1 (and its baseline), lap 2, …
    let row = |lap: usize, base: bool| -> f64 {
        let per = if theirs.is_some() { 2.0 } else { 1.0 };
        -((lap as f64) * per + if base { 1.0 } else { 0.0 })
    };
    let mut charts: Vec<BarChart> = Vec::new();
    for (t, colour) in LEDGER_COLOURS.iter().enumerate() {
        let mut bars = Vec::new();
        for (k, l) in mine.iter().enumerate() {
            let (name, j) = l.terms()[t];
            bars.push(
                Bar::new(row(k, false), j.max(0.0) / 1000.0)
                    .name(format!("lap {}: {name} {j:.0} J", k + 1))
                    .fill(*colour),
            );
        }
        for (k, l) in theirs.iter().flatten().enumerate().take(laps) {
            let (name, j) = l.terms()[t];
            bars.push(
                Bar::new(row(k, true), j.max(0.0) / 1000.0)
                    .name(format!("baseline lap {}: {name} {j:.0} J", k + 1))
                    .fill(colour.gamma_multiply(0.45)),
            );
        }
        let name = mine.first().map_or("", |l| l.terms()[t].0).to_string();
        let mut chart = BarChart::new(name, bars)
            .color(*colour)
            .width(0.8)
            .horizontal();
        let below: Vec<&BarChart> = charts.iter().collect();
        chart = chart.stack_on(&below);
        charts.push(chart);
    }
    let has_base = theirs.is_some();
    // The key in one row above the bars (a legend inside would cover them).
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 10.0;
        for (t, colour) in LEDGER_COLOURS.iter().enumerate() {
            let (name, _) = crate::sim::ledger::Ledger::default().terms()[t];
            let (rect, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
            ui.painter().rect_filled(rect, 2.0, *colour);
            ui.label(name);
        }
        if has_base {
            ui.weak("(paler: the baseline)");
        }
    });
    Plot::new("ledger_plot")
        .height(h)
        .x_axis_label("where the net energy goes (kJ per lap)")
        .show_axes([true, true])
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .y_axis_formatter(move |mark, _| {
            let per = if has_base { 2.0 } else { 1.0 };
            let v = -mark.value;
            if v < -0.25 || (v - v.round()).abs() > 0.01 {
                return String::new();
            }
            let i = v.round();
            let lap = (i / per).floor() as usize + 1;
            if has_base && (i as usize) % 2 == 1 {
                format!("base {lap}")
            } else {
                format!("lap {lap}")
            }
        })
        .show_on_backdrop(ui, |p| {
            for c in charts {
                p.bar_chart(c);
            }
        });
}

/// Per-lap splits of a race: time, energy and the speeds at its lines.
fn splits_ui(ui: &mut Ui, r: &Results) {
    let sc = &r.scenario;
    let splits = crate::sim::lap_splits(&r.lap_trace, sc.track.length_m(), sc.race.laps);
    egui::Grid::new("splits").striped(true).show(ui, |ui| {
        for h in [
            "lap",
            "time (s)",
            "energy (J)",
            "start (km/h)",
            "end (km/h)",
        ] {
            ui.strong(h);
        }
        ui.end_row();
        for sp in &splits {
            ui.label(format!("lap {}", sp.lap));
            ui.label(format!("{:.1}", sp.time_s));
            ui.label(format!("{:.0}", sp.energy_j));
            ui.label(format!("{:.1}", sp.start_speed_kmh));
            ui.label(format!("{:.1}", sp.end_speed_kmh));
            ui.end_row();
        }
    });
}

/// The distance under the pointer.
fn hover_x(pos: &HoverPosition<'_>) -> f64 {
    match pos {
        HoverPosition::NearDataPoint { position, .. } | HoverPosition::Elsewhere { position } => {
            position.x
        }
    }
}

/// What the run does at a distance: "1234 m · 25.3 km/h · 12.3 kJ · coast".
fn readout(r: &Results, s_m: f64) -> String {
    let t = &r.lap_trace;
    let Some(p) = t.get(
        t.partition_point(|p| p.s_m < s_m)
            .min(t.len().saturating_sub(1)),
    ) else {
        return String::new();
    };
    let action = match p.mode {
        Mode::Motor => "drive",
        Mode::Coast => "coast",
        Mode::Generator => "brake",
    };
    format!(
        "{:.0} m · {:.1} km/h · {:.2} kJ · {action} · {:.1} s",
        p.s_m,
        mps_to_kmh(p.speed_mps),
        p.energy_j / 1000.0,
        p.t_s
    )
}

/// Lap lines (grey), stop lines (amber) and the playback cursor (white).
fn marks(p: &mut egui_plot::PlotUi<'_>, r: &Results, cursor_s_m: f64) {
    let sc = &r.scenario;
    let length = sc.track.length_m();
    for lap in 0..sc.race.laps {
        let start = lap as f64 * length;
        if lap > 0 {
            p.vline(
                VLine::new("lap line", start)
                    .color(Color32::from_gray(150))
                    .width(1.0),
            );
        }
        for &stop in &sc.race.stops_m {
            p.vline(
                VLine::new("stop line", start + stop)
                    .color(Color32::from_rgb(235, 170, 40))
                    .width(1.0),
            );
        }
    }
    p.vline(
        VLine::new("playback", cursor_s_m)
            .color(Color32::WHITE)
            .width(1.0),
    );
}
