//! The driver briefing: one landscape sheet a driver reads at a glance. The
//! top-down map (drawn by the wgpu renderer) carries numbered instruction markers,
//! the turns, the start/finish and stop lines, a direction arrow, a scale bar and
//! a north arrow, all placed so that no label covers another ([`layout`]). Beside
//! it, the plan as a driver says it ([`crate::sim::instructions`]), with the
//! landmark of each instruction; above, the time margin in large type (and a
//! warning under [`MARGIN_WARNING_S`]); below, the speed profile and, for a race,
//! the per-lap splits. Every text reads with at least WCAG AA contrast. Lettered
//! with egui and rendered offscreen through egui_kittest's wgpu harness.

pub mod layout;

use egui::{Align2, Color32, FontId, Pos2, Rect, RichText, Stroke, pos2, vec2};
use egui_plot::{Line, Plot, PlotPoint, PlotPoints, Text, VLine};
use glam::Vec3;

use crate::headless::{FrameSetup, Headless, scene};
use crate::model::landmarks::{self, Turn};
use crate::model::{Action, Scenario};
use crate::palette;
use crate::render::camera::project;
use crate::render::{CameraMode, LapColoring};
use crate::sim::drivable;
use crate::sim::instructions::{Instruction, Kind, instructions};
use crate::sim::{
    BrakeMode, Course, LapSplit, LapSummary, TracePoint, lap_splits, lap_trace, simulate_lap,
};
use crate::units::{j_to_kwh, mps_to_kmh};
use layout::{LabelKind, Placed, Wanted, contrast, map_bounds, place, readable_on};

/// A margin under this is shown with a warning, s.
pub const MARGIN_WARNING_S: f64 = 2.0;

/// The instruction table's column headers.
pub const INSTRUCTION_HEADERS: [&str; 4] = ["#", "from (m)", "instruction", "where"];
/// The race splits' column headers.
pub const SPLIT_HEADERS: [&str; 6] = [
    "lap",
    "target time (s)",
    "energy (J)",
    "speed entering the lap (km/h)",
    "speed at its end (km/h)",
    "stops",
];

const PAPER: Color32 = Color32::WHITE;
const INK: Color32 = Color32::BLACK;
/// Background of the margin warning.
const WARNING_BG: Color32 = Color32::from_rgb(170, 20, 25);
/// Width kept for the margin box, px.
const MARGIN_BOX_PX: f32 = 420.0;
/// Instruction marker radius, px.
const MARKER_R: f32 = 21.0;

/// The layout of a drawn sheet, for tests and for users' own checks.
#[derive(Debug, Clone, Default)]
pub struct SheetLayout {
    /// Every label on the map, where it was drawn (map pixels).
    pub labels: Vec<Placed>,
    /// The instruction table: its headers, and the cells of each row.
    pub instruction_headers: Vec<String>,
    pub instruction_rows: Vec<Vec<String>>,
    /// The race splits (empty for a single lap).
    pub split_headers: Vec<String>,
    pub split_rows: Vec<Vec<String>>,
    /// Every text colour drawn and the background it was drawn on.
    pub texts: Vec<(Color32, Color32)>,
    /// The time margin shown, s, and whether it carries the warning.
    pub margin_s: f64,
    pub margin_warning: bool,
}

fn kind_color(k: Kind) -> Color32 {
    let c = match k {
        Kind::DriveOff | Kind::Pulse | Kind::Drive => palette::action_srgb(Action::Drive),
        Kind::Coast => palette::action_srgb(Action::Coast),
        Kind::Brake => palette::action_srgb(Action::Brake),
        Kind::Stop => palette::STOP_SRGB,
    };
    Color32::from_rgb(c[0], c[1], c[2])
}

fn action_color(a: Action) -> Color32 {
    let c = palette::action_srgb(a);
    Color32::from_rgb(c[0], c[1], c[2])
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

/// Everything the sheet shows, worked out before drawing.
struct Sheet {
    map: egui::ColorImage,
    texture: Option<egui::TextureHandle>,
    /// Map decorations in map pixels: the direction arrow (tail, tip), the scale
    /// bar (length px, metres), north (unit vector on screen).
    arrow: Option<(Pos2, Pos2)>,
    scale: (f32, f64),
    north: egui::Vec2,
    /// Stop lines and the start line on the map: (point, across-track unit vector).
    lines: Vec<(Pos2, egui::Vec2)>,
    instructions: Vec<Instruction>,
    places: Vec<String>,
    trace: Vec<TracePoint>,
    /// Lap distance of each action band of the speed plot: (from, to, action).
    bands: Vec<(f64, f64, Action)>,
    summary: LapSummary,
    limit_s: f64,
    title: String,
    /// For a race: the lap shown (1-based) and every lap's split.
    race: Option<(usize, Vec<LapSplit>)>,
    stops_per_lap: usize,
    /// The plan's drivability ([`crate::sim::drivable::check`]).
    drivability: drivable::Report,
    /// How the plan holds up as driven ([`crate::sim::robustness`], the
    /// default spreads), in words.
    tolerance: String,
    layout: SheetLayout,
}

/// Renders the briefing sheet for a strategy at `width`×`height` pixels: the map,
/// instructions and speed profile of lap `lap` (0-based) of the race, and the
/// race's figures.
pub fn briefing(
    scenario: &Scenario,
    z: &[Action],
    brake: BrakeMode,
    lap: usize,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage, BriefingError> {
    briefing_sheet(scenario, z, brake, lap, width, height).map(|(img, _)| img)
}

/// As [`briefing`], with the sheet's layout.
pub fn briefing_sheet(
    scenario: &Scenario,
    z: &[Action],
    brake: BrakeMode,
    lap: usize,
    width: u32,
    height: u32,
) -> Result<(image::RgbaImage, SheetLayout), BriefingError> {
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
    let map_px = (height as f32 * 0.62) as u32;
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
    let world = &h.renderer.world;
    let proj = |p: Vec3| project(vp, p, map_px, map_px).map(|(x, y)| pos2(x, y));
    let at = |s_m: f64| proj(world.car_pose(s_m).0);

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
    let rules = scenario.segment_rules();
    let lap_z = &z[lap * n..(lap + 1) * n];
    let plan = instructions(
        lap_z,
        &rules[lap * n..(lap + 1) * n],
        &trace,
        scenario.limits.segment_m,
        &scenario.race.stops_m,
    );
    let turns = landmarks::turns(&scenario.track);
    let places = plan
        .iter()
        .map(|i| landmarks::place(&turns, i.from_m))
        .collect();

    // Map decorations.
    let origin = world.car_pose(0.0).0;
    let px_per_m = proj(origin)
        .zip(proj(origin + Vec3::X * 100.0))
        .map_or(1.0, |(a, b)| a.distance(b) / 100.0);
    let bar_m = [50.0, 100.0, 200.0, 250.0, 500.0, 1000.0]
        .into_iter()
        .find(|m| *m as f32 * px_per_m >= 0.16 * map_px as f32)
        .unwrap_or(1000.0);
    let north = proj(origin)
        .zip(proj(origin + Vec3::Y * 100.0))
        .map_or(vec2(0.0, -1.0), |(a, b)| (b - a).normalized());
    let arrow = at(60.0).zip(at(140.0));
    let across = |s_m: f64| {
        at(s_m)
            .zip(at(s_m + 5.0))
            .map(|(a, b)| (a, (b - a).normalized().rot90()))
    };
    let mut lines: Vec<(Pos2, egui::Vec2)> = across(0.0).into_iter().collect();
    lines.extend(scenario.race.stops_m.iter().filter_map(|&d| across(d)));

    let wanted = map_labels(scenario, &plan, &turns, &at);
    let side = map_px as f32;
    let keep_clear = [
        // The scale bar (bottom right) and the north arrow (top right).
        Rect::from_min_max(
            pos2(side - bar_m as f32 * px_per_m - 40.0, side - 80.0),
            pos2(side, side),
        ),
        Rect::from_min_size(pos2(side - 90.0, 0.0), vec2(90.0, 120.0)),
    ];
    let labels = place(wanted, map_bounds(side), &keep_clear);

    let bands = action_bands(
        lap_z,
        scenario.limits.segment_m,
        trace.last().map_or(0.0, |p| p.s_m),
    );
    let race = (laps > 1).then(|| (lap + 1, lap_splits(&race_trace, length, laps)));
    let drivability = drivable::check(scenario, z, &summary);
    let tolerance = tolerance_line(scenario, brake, z);
    let map = egui::ColorImage::from_rgba_unmultiplied(
        [img.width() as usize, img.height() as usize],
        img.as_raw(),
    );
    let title = sheet_title(scenario, lap);
    let state = Sheet {
        map,
        texture: None,
        arrow,
        scale: (bar_m as f32 * px_per_m, bar_m),
        north,
        lines,
        instructions: plan,
        places,
        trace,
        bands,
        summary,
        limit_s: scenario.race_time_max_s(),
        title,
        race,
        stops_per_lap: scenario.race.stops_m.len(),
        drivability,
        tolerance,
        layout: SheetLayout {
            labels,
            ..SheetLayout::default()
        },
    };
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .wgpu()
        .build_ui_state(sheet_ui, state);
    harness.run_steps(3);
    let img = harness.render().map_err(BriefingError::Compose)?;
    Ok((img, harness.state().layout.clone()))
}

/// The map's labels, most important first: the instruction numbers, then the
/// start and stop lines, then the turns; `at` places a lap distance on the map.
fn map_labels(
    scenario: &Scenario,
    plan: &[Instruction],
    turns: &[Turn],
    at: &impl Fn(f64) -> Option<Pos2>,
) -> Vec<Wanted> {
    let mut wanted: Vec<Wanted> = plan
        .iter()
        .enumerate()
        .filter_map(|(k, i)| {
            at(i.from_m).map(|anchor| Wanted {
                kind: LabelKind::Instruction(k + 1),
                text: (k + 1).to_string(),
                size: vec2(2.0 * MARKER_R, 2.0 * MARKER_R),
                anchor,
            })
        })
        .collect();
    if let Some(a) = at(0.0) {
        wanted.push(Wanted {
            kind: LabelKind::Start,
            text: if scenario.track.closed {
                "START / FINISH".into()
            } else {
                "START".into()
            },
            size: vec2(190.0, 30.0),
            anchor: a,
        });
    }
    for &d in &scenario.race.stops_m {
        if let Some(a) = at(d) {
            wanted.push(Wanted {
                kind: LabelKind::Stop,
                text: format!("STOP {d:.0} m"),
                size: vec2(150.0, 30.0),
                anchor: a,
            });
        }
    }
    for t in turns {
        if let Some(a) = at(t.apex_m) {
            wanted.push(Wanted {
                kind: LabelKind::Turn(t.number),
                text: format!("T{}", t.number),
                size: vec2(50.0, 30.0),
                anchor: turn_label_anchor(a, t, at),
            });
        }
    }
    wanted
}

/// The speed plot's action bands: (from, to, action) per run of the lap's plan,
/// up to where the trace ends (`end_m`).
fn action_bands(lap_z: &[Action], segment_m: f64, end_m: f64) -> Vec<(f64, f64, Action)> {
    let mut bands: Vec<(f64, f64, Action)> = Vec::new();
    for (k, &a) in lap_z.iter().enumerate() {
        let s0 = k as f64 * segment_m;
        if s0 >= end_m {
            continue;
        }
        let s1 = (s0 + segment_m).min(end_m);
        match bands.last_mut() {
            Some(b) if b.2 == a => b.1 = s1,
            _ => bands.push((s0, s1, a)),
        }
    }
    bands
}

/// The sheet's title: the car, the track, and for a race the lap.
fn sheet_title(scenario: &Scenario, lap: usize) -> String {
    let (laps, length) = (scenario.race.laps, scenario.track.length_m());
    if laps > 1 {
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
    }
}

/// A turn's label goes on the outside of the bend: away from the centre of the
/// circle through the points 40 m either side of the apex.
fn turn_label_anchor(apex: Pos2, t: &Turn, at: &impl Fn(f64) -> Option<Pos2>) -> Pos2 {
    let (Some(a), Some(b)) = (at(t.apex_m - 40.0), at(t.apex_m + 40.0)) else {
        return apex;
    };
    let chord_mid = pos2(0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
    let out = apex - chord_mid;
    if out.length() < 1e-3 {
        apex
    } else {
        apex + out.normalized() * 34.0
    }
}

/// Text in `colour` on `background`, recorded in the layout.
fn ink(
    st: &mut SheetLayout,
    text: impl Into<String>,
    size: f32,
    colour: Color32,
    background: Color32,
) -> RichText {
    st.texts.push((colour, background));
    RichText::new(text.into()).size(size).color(colour)
}

/// Text painted on the map: a paper box with a dark outline and ink.
fn map_text(painter: &egui::Painter, st: &mut SheetLayout, rect: Rect, text: &str, size: f32) {
    painter.rect(
        rect,
        4.0,
        PAPER,
        Stroke::new(2.0, INK),
        egui::StrokeKind::Inside,
    );
    painter.text(
        rect.center(),
        Align2::CENTER_CENTER,
        text,
        FontId::proportional(size),
        INK,
    );
    st.texts.push((INK, PAPER));
}

fn sheet_ui(ui: &mut egui::Ui, st: &mut Sheet) {
    st.layout.texts.clear();
    st.layout.instruction_rows.clear();
    st.layout.split_rows.clear();
    let tex = st
        .texture
        .get_or_insert_with(|| {
            ui.ctx()
                .load_texture("briefing-map", st.map.clone(), egui::TextureOptions::LINEAR)
        })
        .clone();
    ui.ctx().set_visuals(egui::Visuals::light());
    egui::Frame::new()
        .fill(PAPER)
        .inner_margin(24.0)
        .show(ui, |ui| {
            let full = ui.available_size();
            header_ui(ui, st);
            ui.add_space(8.0);
            let map_side = st.map.size[1] as f32;
            ui.horizontal_top(|ui| {
                let (rect, _) =
                    ui.allocate_exact_size(egui::vec2(map_side, map_side), egui::Sense::hover());
                map_ui(ui, st, &tex, rect);
                ui.add_space(28.0);
                ui.vertical(|ui| instructions_ui(ui, st, rect.bottom()));
            });
            ui.add_space(10.0);
            ui.horizontal_top(|ui| {
                let plot_w = if st.race.is_some() {
                    full.x * 0.58
                } else {
                    full.x
                };
                let plot_h = (full.y - map_side - 150.0).max(140.0);
                ui.allocate_ui(vec2(plot_w, plot_h), |ui| speed_ui(ui, st, plot_h));
                if st.race.is_some() {
                    ui.add_space(24.0);
                    ui.vertical(|ui| splits_ui(ui, st));
                }
            });
        });
}

/// Runs of the sheet's robustness line.
const TOLERANCE_RUNS: usize = 2000;

/// The plan's tolerance in a driver's words: how often it finishes on time and
/// legal when driven with the default spreads (`ecolap robustness`, seed 1).
fn tolerance_line(scenario: &Scenario, brake: BrakeMode, z: &[Action]) -> String {
    use crate::sim::robustness::{Spreads, drive_plan};
    let sp = Spreads::DEFAULT;
    match drive_plan(scenario, brake, z, &sp, TOLERANCE_RUNS, 1) {
        Ok(r) => format!(
            "As driven, switches within ±{:.0} m and speeds ±{:.1} km/h: on time {:.0} %, legal {:.0} % of {} runs",
            sp.switch_sd_m,
            sp.speed_sd_kmh,
            100.0 * r.p_on_time,
            100.0 * r.p_legal,
            r.runs
        ),
        Err(e) => format!("As driven: not worked out ({e})"),
    }
}

/// Title on the left; the time margin in large type on the right.
fn header_ui(ui: &mut egui::Ui, st: &mut Sheet) {
    let s = &st.summary;
    let margin_s = st.limit_s - s.lap_time_s;
    st.layout.margin_s = margin_s;
    st.layout.margin_warning = margin_s < MARGIN_WARNING_S;
    let l = &mut st.layout;
    ui.horizontal(|ui| {
        ui.label(ink(l, "DRIVER BRIEFING", 40.0, INK, PAPER).strong());
        ui.add_space(24.0);
        ui.label(ink(l, st.title.clone(), 26.0, INK, PAPER));
        // The margin box at the right edge, as wide as its text.
        ui.add_space((ui.available_width() - MARGIN_BOX_PX).max(0.0));
        {
            let (fill, text) = if l.margin_warning {
                (WARNING_BG, Color32::WHITE)
            } else {
                (PAPER, INK)
            };
            egui::Frame::new()
                .fill(fill)
                .stroke(Stroke::new(3.0, INK))
                .inner_margin(egui::Margin::symmetric(18, 6))
                .show(ui, |ui| {
                    ui.vertical(|ui| {
                        ui.label(
                            ink(l, format!("MARGIN {margin_s:.1} s"), 52.0, text, fill).strong(),
                        );
                        let under = if l.margin_warning {
                            format!("WARNING: under {MARGIN_WARNING_S:.0} s to spare")
                        } else {
                            format!("to spare under the {:.0} s limit", st.limit_s)
                        };
                        ui.label(ink(l, under, 20.0, text, fill));
                    });
                });
        }
    });
}

fn map_ui(ui: &mut egui::Ui, st: &mut Sheet, tex: &egui::TextureHandle, rect: Rect) {
    let painter = ui.painter_at(rect);
    painter.image(
        tex.id(),
        rect,
        Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
        Color32::WHITE,
    );
    let o = rect.min.to_vec2();
    // Start and stop lines across the track.
    for (p, across) in &st.lines {
        let p = *p + o;
        painter.line_segment(
            [p - *across * 16.0, p + *across * 16.0],
            Stroke::new(5.0, INK),
        );
    }
    // Direction of travel.
    if let Some((tail, tip)) = st.arrow {
        painter.arrow(tail + o, tip - tail, Stroke::new(6.0, INK));
    }
    let l = &mut st.layout;
    for p in &l.labels.clone() {
        let r = p.rect.translate(o);
        let anchor = p.anchor + o;
        if p.offset() {
            // From the label's centre: the label, drawn after, covers its part.
            painter.line_segment([r.center(), anchor], Stroke::new(2.0, INK));
            painter.circle_filled(anchor, 4.0, INK);
        }
        match p.kind {
            LabelKind::Instruction(k) => {
                let kind = st.instructions[k - 1].kind;
                painter.circle(
                    r.center(),
                    MARKER_R,
                    PAPER,
                    Stroke::new(5.0, readable_on(kind_color(kind), PAPER)),
                );
                painter.text(
                    r.center(),
                    Align2::CENTER_CENTER,
                    &p.text,
                    FontId::proportional(22.0),
                    INK,
                );
                l.texts.push((INK, PAPER));
            }
            _ => map_text(&painter, l, r, &p.text, 20.0),
        }
    }
    // Scale bar, bottom right.
    let (bar_px, bar_m) = st.scale;
    let y = rect.bottom() - 30.0;
    let x0 = rect.right() - 20.0 - bar_px;
    painter.rect_filled(
        Rect::from_min_size(pos2(x0 - 8.0, y - 38.0), vec2(bar_px + 16.0, 58.0)),
        4.0,
        PAPER,
    );
    painter.line_segment([pos2(x0, y), pos2(x0 + bar_px, y)], Stroke::new(6.0, INK));
    for x in [x0, x0 + bar_px] {
        painter.line_segment(
            [pos2(x, y - 10.0), pos2(x, y + 10.0)],
            Stroke::new(3.0, INK),
        );
    }
    painter.text(
        pos2(x0 + 0.5 * bar_px, y - 14.0),
        Align2::CENTER_BOTTOM,
        format!("{bar_m:.0} m"),
        FontId::proportional(20.0),
        INK,
    );
    l.texts.push((INK, PAPER));
    // North arrow, top right.
    let c = pos2(rect.right() - 45.0, rect.top() + 75.0);
    painter.circle_filled(c, 36.0, PAPER);
    painter.arrow(c - st.north * 26.0, st.north * 52.0, Stroke::new(5.0, INK));
    painter.text(
        c + st.north * 50.0,
        Align2::CENTER_CENTER,
        "N",
        FontId::proportional(22.0),
        INK,
    );
    l.texts.push((INK, PAPER));
}

fn instructions_ui(ui: &mut egui::Ui, st: &mut Sheet, bottom: f32) {
    let s = st.summary.clone();
    let what = if st.race.is_some() { "Race" } else { "Lap" };
    let l = &mut st.layout;
    let km_per_kwh = s.distance_m / 1000.0 / j_to_kwh(s.energy_j.max(1e-9));
    ui.label(
        ink(
            l,
            format!("{what} energy {:.0} J · {km_per_kwh:.0} km/kWh", s.energy_j),
            30.0,
            INK,
            PAPER,
        )
        .strong(),
    );
    ui.label(ink(
        l,
        format!(
            "{what} time {:.1} s of {:.0} s · recovered {:.0} J by regenerative braking",
            s.lap_time_s, st.limit_s, s.recovered_energy_j
        ),
        22.0,
        INK,
        PAPER,
    ));
    if let Some((k, splits)) = &st.race
        && let Some(split) = splits.get(*k - 1)
    {
        ui.label(
            ink(
                l,
                format!(
                    "This sheet: lap {k}: {:.1} s, {:.0} J, entering it at {:.1} km/h, leaving it at {:.1} km/h{}",
                    split.time_s,
                    split.energy_j,
                    split.start_speed_kmh,
                    split.end_speed_kmh,
                    if *k == splits.len() { " (the finish)" } else { "" }
                ),
                22.0,
                INK,
                PAPER,
            )
            .strong(),
        );
    }
    let d = &st.drivability;
    if d.is_drivable() {
        let cap = d
            .max_pulses_per_lap
            .map_or(String::new(), |p| format!(", at most {p} pulses a lap"));
        ui.label(ink(
            l,
            format!(
                "Drivable plan: at least {:.0} s to spare, every action at least {:.0} m{cap}",
                d.required_margin_s, d.min_action_m
            ),
            22.0,
            INK,
            PAPER,
        ));
    } else {
        ui.label(
            ink(
                l,
                format!("NOT DRIVABLE as asked: {}", d.faults().join("; ")),
                22.0,
                WARNING_BG,
                PAPER,
            )
            .strong(),
        );
    }
    ui.label(ink(l, st.tolerance.clone(), 22.0, INK, PAPER));
    ui.add_space(12.0);
    l.instruction_headers = INSTRUCTION_HEADERS.iter().map(|h| h.to_string()).collect();
    let row_h = 34.0;
    let room = ((bottom - ui.cursor().top() - 2.0 * row_h) / row_h)
        .floor()
        .max(1.0) as usize;
    let shown = st.instructions.len().min(room);
    egui::Grid::new("briefing-instructions")
        .num_columns(INSTRUCTION_HEADERS.len())
        .spacing(vec2(22.0, 8.0))
        .min_row_height(row_h - 8.0)
        .show(ui, |ui| {
            for h in INSTRUCTION_HEADERS {
                ui.label(ink(l, h, 22.0, INK, PAPER).strong().underline());
            }
            ui.end_row();
            for (k, ins) in st.instructions.iter().enumerate().take(shown) {
                let number = (k + 1).to_string();
                let (rect, _) = ui.allocate_exact_size(vec2(40.0, 28.0), egui::Sense::hover());
                ui.painter().circle(
                    rect.center(),
                    13.0,
                    PAPER,
                    Stroke::new(4.0, readable_on(kind_color(ins.kind), PAPER)),
                );
                ui.painter().text(
                    rect.center(),
                    Align2::CENTER_CENTER,
                    &number,
                    FontId::proportional(17.0),
                    INK,
                );
                l.texts.push((INK, PAPER));
                let from = format!("{:.0}", ins.from_m);
                let text = ins.text();
                let colour = readable_on(kind_color(ins.kind), PAPER);
                ui.label(ink(l, from.clone(), 22.0, INK, PAPER).monospace());
                ui.label(ink(l, text.clone(), 22.0, colour, PAPER).strong());
                ui.label(ink(l, st.places[k].clone(), 22.0, INK, PAPER));
                ui.end_row();
                l.instruction_rows
                    .push(vec![number, from, text, st.places[k].clone()]);
            }
        });
    if st.instructions.len() > shown {
        ui.label(ink(
            l,
            format!(
                "… and {} more: a larger sheet (--width, --height) shows them all",
                st.instructions.len() - shown
            ),
            20.0,
            INK,
            PAPER,
        ));
    }
    ui.add_space(8.0);
    ui.label(ink(
        l,
        "Map: green drive, blue coast, red brake; numbered circles start each instruction; \
         the arrow shows the direction of travel.",
        18.0,
        INK,
        PAPER,
    ));
}

fn speed_ui(ui: &mut egui::Ui, st: &mut Sheet, height: f32) {
    let speed: Vec<[f64; 2]> = st
        .trace
        .iter()
        .map(|p| [p.s_m, mps_to_kmh(p.speed_mps)])
        .collect();
    let text = ui.visuals().text_color();
    st.layout.texts.push((text, PAPER));
    let l = &mut st.layout;
    let x_label = ink(l, "distance from the lap line (m)", 20.0, text, PAPER);
    let y_label = ink(l, "speed (km/h)", 20.0, text, PAPER);
    // The instruction numbers sit in rows above the fastest point of the curve,
    // never on it.
    let top_kmh = speed.iter().map(|p| p[1]).fold(30.0, f64::max);
    let row_kmh = 0.09 * top_kmh;
    let number_y = move |row: usize| top_kmh + 0.6 * row_kmh + row_kmh * row as f64;
    Plot::new("briefing-speed")
        .height(height)
        .x_axis_label(x_label)
        .y_axis_label(y_label)
        .include_y(0.0)
        .include_y(number_y(2) + 0.6 * row_kmh)
        .show_grid(true)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |p| {
            for &(a, b, action) in &st.bands {
                let band = PlotPoints::from(vec![[a, 1.0], [b, 1.0]]);
                p.line(
                    Line::new(action.verb(), band)
                        .color(action_color(action))
                        .width(12.0),
                );
            }
            // Numbers closer than this along the axis step down a row, m.
            let crowded_m = 0.025 * st.trace.last().map_or(1.0, |t| t.s_m);
            let mut last: Option<(f64, usize)> = None;
            for (k, ins) in st.instructions.iter().enumerate() {
                p.vline(
                    VLine::new("instruction", ins.from_m)
                        .color(Color32::from_gray(120))
                        .width(1.0),
                );
                let row = match last {
                    Some((x, r)) if ins.from_m - x < crowded_m => (r + 1) % 3,
                    _ => 0,
                };
                last = Some((ins.from_m, row));
                p.text(Text::new(
                    "number",
                    PlotPoint::new(ins.from_m + 12.0, number_y(row)),
                    RichText::new((k + 1).to_string()).size(18.0).color(INK),
                ));
            }
            p.line(
                Line::new("speed", PlotPoints::from(speed))
                    .color(INK)
                    .width(3.0),
            );
        });
    l.texts.push((INK, PAPER));
}

fn splits_ui(ui: &mut egui::Ui, st: &mut Sheet) {
    let Some((shown, splits)) = &st.race else {
        return;
    };
    let l = &mut st.layout;
    ui.label(ink(l, "Race splits: the plan lap by lap", 24.0, INK, PAPER).strong());
    l.split_headers = SPLIT_HEADERS.iter().map(|h| h.to_string()).collect();
    egui::Grid::new("briefing-splits")
        .num_columns(SPLIT_HEADERS.len())
        .spacing(vec2(18.0, 6.0))
        .striped(false)
        .show(ui, |ui| {
            for h in SPLIT_HEADERS {
                ui.label(ink(l, h, 19.0, INK, PAPER).strong().underline());
            }
            ui.end_row();
            for sp in splits.iter().take(14) {
                let cells = vec![
                    sp.lap.to_string(),
                    format!("{:.1}", sp.time_s),
                    format!("{:.0}", sp.energy_j),
                    format!("{:.1}", sp.start_speed_kmh),
                    format!("{:.1}", sp.end_speed_kmh),
                    st.stops_per_lap.to_string(),
                ];
                for c in &cells {
                    let t = ink(l, c.clone(), 19.0, INK, PAPER).monospace();
                    ui.label(if sp.lap == *shown { t.strong() } else { t });
                }
                ui.end_row();
                l.split_rows.push(cells);
            }
        });
    if splits.len() > 14 {
        ui.label(ink(
            l,
            format!("… and {} more laps", splits.len() - 14),
            19.0,
            INK,
            PAPER,
        ));
    }
}

/// Whether every text of `layout` reads with WCAG AA contrast.
pub fn texts_readable(layout: &SheetLayout) -> bool {
    layout
        .texts
        .iter()
        .all(|(t, b)| contrast(*t, *b) >= layout::MIN_CONTRAST)
}
