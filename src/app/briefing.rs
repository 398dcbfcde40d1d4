//! The driver briefing: a one-page landscape sheet with the top-down map (drawn by
//! the wgpu renderer), numbered markers at every change of action, the list of
//! those changes, the speed profile and a summary, laid out and lettered with egui
//! and rendered offscreen through egui_kittest's wgpu harness.

use egui::{Align2, Color32, FontId, RichText, Stroke};
use egui_plot::{Line, Plot, PlotPoints};

use crate::headless::{FrameSetup, Headless, scene};
use crate::model::{Action, Scenario};
use crate::palette;
use crate::render::camera::project;
use crate::render::{CameraMode, LapColoring};
use crate::sim::{
    BrakeMode, Course, LapSplit, LapSummary, TracePoint, lap_splits, lap_trace, simulate_lap,
};
use crate::units::{j_to_kwh, mps_to_kmh};

/// What a row of the briefing tells the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Start this action here.
    Act(Action),
    /// A mandatory stop (at rest at the line).
    Stop,
}

/// One change of action along the lap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    pub s_m: f64,
    pub action: Mark,
    /// Speed when the action starts, km/h.
    pub speed_kmh: f64,
}

/// The changes of action of a strategy, from its lap run (the first one at 0 m).
pub fn changes(z: &[Action], trace: &[TracePoint], segment_m: f64) -> Vec<Change> {
    let mut out: Vec<Change> = Vec::new();
    for (i, &a) in z.iter().enumerate() {
        let a = Mark::Act(a);
        if out.last().is_some_and(|c| c.action == a) {
            continue;
        }
        let s = i as f64 * segment_m;
        if trace.last().is_some_and(|p| s > p.s_m) {
            break; // the car already stopped
        }
        let v = trace
            .iter()
            .take_while(|p| p.s_m <= s + 1e-9)
            .last()
            .map_or(0.0, |p| p.speed_mps);
        out.push(Change {
            s_m: s,
            action: a,
            speed_kmh: mps_to_kmh(v),
        });
    }
    out
}

/// The changes of action with a STOP row at each mandatory stop line, in order.
pub fn with_stops(mut changes: Vec<Change>, stops_m: &[f64]) -> Vec<Change> {
    for &d in stops_m {
        let i = changes.partition_point(|c| c.s_m < d);
        changes.insert(
            i,
            Change {
                s_m: d,
                action: Mark::Stop,
                speed_kmh: 0.0,
            },
        );
    }
    changes
}

fn action_name(a: Mark) -> &'static str {
    match a {
        Mark::Act(Action::Drive) => "DRIVE",
        Mark::Act(Action::Brake) => "BRAKE",
        Mark::Act(Action::Coast) => "COAST",
        Mark::Stop => "STOP",
    }
}

fn action_color(a: Mark) -> Color32 {
    let c = match a {
        Mark::Act(action) => palette::action_srgb(action),
        Mark::Stop => palette::STOP_SRGB,
    };
    Color32::from_rgb(c[0], c[1], c[2])
}

struct Sheet {
    map: egui::ColorImage,
    texture: Option<egui::TextureHandle>,
    markers: Vec<(egui::Pos2, usize)>,
    changes: Vec<Change>,
    trace: Vec<TracePoint>,
    summary: LapSummary,
    limit_s: f64,
    title: String,
    /// For a race: (lap shown, 1-based; laps; that lap's split).
    race: Option<(usize, usize, LapSplit)>,
    has_stops: bool,
}

/// Why a briefing sheet could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum BriefingError {
    #[error("there is no lap {lap} in a race of {laps}")]
    NoSuchLap { lap: usize, laps: usize },
    #[error("the strategy has {found} values, the race needs {expected}")]
    StrategyLength { found: usize, expected: usize },
    #[error("a briefing sheet needs at least 1200×800 pixels, found {width}×{height}")]
    TooSmall { width: u32, height: u32 },
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    #[error("the sheet could not be composed: {0}")]
    Compose(String),
}

/// Renders the briefing sheet for a strategy at `width`×`height` pixels: the map,
/// markers and speed profile of lap `lap` (0-based) of the race, and a summary of
/// the whole race.
pub fn briefing(
    scenario: &Scenario,
    z: &[Action],
    brake: BrakeMode,
    lap: usize,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, BriefingError> {
    let laps = scenario.race.laps;
    if lap >= laps {
        return Err(BriefingError::NoSuchLap { lap: lap + 1, laps });
    }
    let n = scenario.segments_per_lap();
    if z.len() != scenario.segment_count() {
        return Err(BriefingError::StrategyLength {
            found: z.len(),
            expected: scenario.segment_count(),
        });
    }
    if width < 1200 || height < 800 {
        return Err(BriefingError::TooSmall { width, height });
    }
    let map_px = (height as f32 * 0.68) as u32;
    let mut h = Headless::new(
        scenario,
        z,
        brake,
        &FrameSetup {
            width: map_px,
            height: map_px,
            exaggeration: 1.0,
            coloring: LapColoring::Mode,
            msaa: true,
            lap,
        },
    )?;
    let mut sc = scene(CameraMode::Top, 0.0, 1.0);
    sc.car_scale = 0.0;
    sc.legend = false;
    let img = h.frame(&sc)?;
    let vp = h.renderer.view_proj(&sc).0;
    let mut race_trace = Vec::new();
    let summary = simulate_lap(
        scenario,
        &Course::new(scenario),
        z,
        brake,
        Some(&mut race_trace),
    );
    let length = scenario.track.length_m();
    let trace = lap_trace(&race_trace, lap, length);
    let changes = with_stops(
        changes(
            &z[lap * n..(lap + 1) * n],
            &trace,
            scenario.limits.segment_m,
        ),
        &scenario.race.stops_m,
    );
    let race = (laps > 1).then(|| (lap + 1, laps, lap_splits(&race_trace, length, laps)[lap]));
    let markers = changes
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let (p, _) = h.renderer.world.car_pose(c.s_m);
            project(vp, p, map_px, map_px).map(|(x, y)| (egui::pos2(x, y), k + 1))
        })
        .collect();
    let map = egui::ColorImage::from_rgba_unmultiplied(
        [img.width() as usize, img.height() as usize],
        img.as_raw(),
    );
    let state = Sheet {
        map,
        texture: None,
        markers,
        changes,
        trace,
        summary,
        limit_s: scenario.race_time_max_s(),
        title: if laps > 1 {
            format!(
                "{} · {} · lap {} of {} ({:.0} m each)",
                scenario.vehicle.name,
                scenario.track.name,
                lap + 1,
                laps,
                length
            )
        } else {
            format!(
                "{} · {} · {:.0} m lap",
                scenario.vehicle.name, scenario.track.name, length
            )
        },
        race,
        has_stops: !scenario.race.stops_m.is_empty(),
    };
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .wgpu()
        .build_ui_state(sheet_ui, state);
    harness.run_steps(3);
    harness.render().map_err(BriefingError::Compose)
}

fn sheet_ui(ui: &mut egui::Ui, st: &mut Sheet) {
    let tex = st
        .texture
        .get_or_insert_with(|| {
            ui.ctx()
                .load_texture("briefing-map", st.map.clone(), egui::TextureOptions::LINEAR)
        })
        .clone();
    ui.ctx().set_visuals(egui::Visuals::light());
    egui::Frame::new().fill(Color32::WHITE).inner_margin(24.0).show(ui, |ui| {
        let full = ui.available_size();
        ui.horizontal(|ui| {
            ui.label(RichText::new("DRIVER BRIEFING").size(40.0).strong().color(Color32::BLACK));
            ui.add_space(24.0);
            ui.label(RichText::new(&st.title).size(28.0));
        });
        ui.add_space(8.0);
        let map_side = st.map.size[1] as f32;
        ui.horizontal_top(|ui| {
            let (rect, _) = ui.allocate_exact_size(egui::vec2(map_side, map_side), egui::Sense::hover());
            ui.painter().image(tex.id(), rect, egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)), Color32::WHITE);
            for (p, k) in &st.markers {
                let c = rect.min + p.to_vec2();
                let a = st.changes[*k - 1].action;
                ui.painter().circle(c, 17.0, Color32::WHITE, Stroke::new(4.0, action_color(a)));
                ui.painter().text(c, Align2::CENTER_CENTER, k.to_string(), FontId::proportional(18.0), Color32::BLACK);
            }
            ui.add_space(24.0);
            ui.vertical(|ui| {
                let s = &st.summary;
                let big = |t: String| RichText::new(t).size(30.0).strong().color(Color32::BLACK);
                let what = if st.race.is_some() { "Race" } else { "Lap" };
                ui.label(big(format!("{what} energy {:.0} J", s.energy_j)));
                let km_per_kwh = s.distance_m / 1000.0 / j_to_kwh(s.energy_j.max(1e-9));
                ui.label(big(format!("{km_per_kwh:.0} km/kWh")));
                let margin_s = st.limit_s - s.lap_time_s;
                let time = format!(
                    "{what} time {:.1} s (limit {:.0} s, margin {margin_s:.1} s)",
                    s.lap_time_s, st.limit_s
                );
                ui.label(RichText::new(time).size(24.0));
                if let Some((k, laps, split)) = &st.race {
                    let this = format!(
                        "This sheet: lap {k} of {laps}: {:.0} J, {:.1} s, from {:.1} km/h at the line",
                        split.energy_j, split.time_s, split.start_speed_kmh
                    );
                    ui.label(RichText::new(this).size(24.0).strong());
                }
                let recovered = format!("Recovered {:.0} J by regenerative braking", s.recovered_energy_j);
                ui.label(RichText::new(recovered).size(24.0));
                ui.add_space(12.0);
                ui.label(RichText::new(" #   from (m)  action   speed (km/h)").size(20.0).monospace().strong().color(Color32::BLACK));
                ui.label(RichText::new(if st.has_stops {
                    "Colours on the map: green drive, blue coast, red brake; markers at \
                        each change of action; STOP: come to rest before the line."
                } else {
                    "Colours on the map: green drive, blue coast, red brake; markers at each change of action."
                }).size(18.0));
                // The list fills the height beside the map, in up to four columns.
                let rows = ((rect.bottom() - ui.cursor().top() - 34.0) / 27.0).floor().max(1.0) as usize;
                let columns = st.changes.len().div_ceil(rows).clamp(1, 4);
                ui.horizontal_top(|ui| {
                    for chunk in st.changes.chunks(rows).enumerate().take(columns) {
                        ui.vertical(|ui| {
                            for (i, c) in chunk.1.iter().enumerate() {
                                let k = chunk.0 * rows + i + 1;
                                let row = format!(
                                    "{k:>2}  {:>7.0}   {:<6}  {:>6.1}",
                                    c.s_m,
                                    action_name(c.action),
                                    c.speed_kmh
                                );
                                let colour = action_color(c.action).gamma_multiply(0.8);
                                ui.label(RichText::new(row).size(20.0).monospace().color(colour));
                            }
                        });
                        ui.add_space(16.0);
                    }
                });
                let shown = rows * columns;
                if st.changes.len() > shown {
                    ui.label(RichText::new(format!("… and {} more changes: see `simulate lap --trace-csv` for the full \
                        list", st.changes.len() - shown)).size(20.0).strong());
                }
            });
        });
        ui.add_space(8.0);
        let speed: Vec<[f64; 2]> = st.trace.iter().map(|p| [p.s_m, mps_to_kmh(p.speed_mps)]).collect();
        let marks: Vec<(f64, Mark)> = st.changes.iter().map(|c| (c.s_m, c.action)).collect();
        Plot::new("briefing-speed")
            .height((full.y - map_side - 110.0).max(120.0))
            .x_axis_label(RichText::new("distance from the start line (m)").size(20.0))
            .y_axis_label(RichText::new("speed (km/h)").size(20.0))
            .include_y(0.0)
            .include_y(32.0)
            .show_grid(true)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .show(ui, |p| {
                let last = *marks.last().unwrap_or(&(0.0, Mark::Act(Action::Coast)));
                let end = (st.trace.last().map_or(0.0, |t| t.s_m), Mark::Act(Action::Coast));
                let tail = [last, end];
                for w in marks.windows(2).chain(std::iter::once(&tail[..])) {
                    let (a, b) = (w[0], w[1]);
                    let band = PlotPoints::from(vec![[a.0, 0.5], [b.0, 0.5]]);
                    p.line(Line::new(action_name(a.1), band).color(action_color(a.1)).width(10.0));
                }
                p.line(Line::new("speed", PlotPoints::from(speed)).color(Color32::BLACK).width(3.0));
            });
    });
}
