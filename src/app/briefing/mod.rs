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
mod map;
mod plan;
mod profile;
mod splits;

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
use map::{map_labels, map_ui};
use plan::{instructions_ui, tolerance_line};
use profile::{action_bands, speed_ui};
use splits::splits_ui;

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
    check_request(scenario, z, lap, width, height)?;
    let (laps, n) = (scenario.race.laps, scenario.segments_per_lap());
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

    let LapPlan {
        race_trace,
        summary,
        trace,
        plan,
        turns,
        places,
    } = lap_plan(scenario, z, brake, lap);
    let length = scenario.track.length_m();
    let lap_z = &z[lap * n..(lap + 1) * n];

    let MapDecor {
        px_per_m,
        bar_m,
        north,
        arrow,
        lines,
    } = map_decor(scenario, map_px, world.car_pose(0.0).0, &proj, &at);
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
    let map = egui::ColorImage::from_rgba_unmultiplied(
        [img.width() as usize, img.height() as usize],
        img.as_raw(),
    );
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
        title: sheet_title(scenario, lap),
        race,
        stops_per_lap: scenario.race.stops_m.len(),
        drivability,
        tolerance: tolerance_line(scenario, brake, z),
        layout: SheetLayout {
            labels,
            ..SheetLayout::default()
        },
    };
    compose(state, width, height)
}

/// The sheet lettered and laid out by egui at `width`×`height`, and its layout.
fn compose(
    state: Sheet,
    width: u32,
    height: u32,
) -> Result<(image::RgbaImage, SheetLayout), BriefingError> {
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .wgpu()
        .build_ui_state(sheet_ui, state);
    harness.run_steps(3);
    let img = harness.render().map_err(BriefingError::Compose)?;
    Ok((img, harness.state().layout.clone()))
}

/// A lap the race has, a plan of the race's length, and room for the sheet.
fn check_request(
    scenario: &Scenario,
    z: &[Action],
    lap: usize,
    width: u32,
    height: u32,
) -> Result<(), BriefingError> {
    let laps = scenario.race.laps;
    if lap >= laps {
        return Err(BriefingError::NoSuchLap { lap: lap + 1, laps });
    }
    if z.len() != scenario.segment_count() {
        return Err(BriefingError::StrategyLength {
            found: z.len(),
            expected: scenario.segment_count(),
        });
    }
    if width < 1200 || height < 800 {
        return Err(BriefingError::TooSmall { width, height });
    }
    Ok(())
}

/// The map's decorations, in map pixels: the scale (px per m, and the bar's
/// metres), north (a unit vector on screen), the direction arrow (tail, tip),
/// and the start and stop lines (point, across-track unit vector).
struct MapDecor {
    px_per_m: f32,
    bar_m: f64,
    north: egui::Vec2,
    arrow: Option<(Pos2, Pos2)>,
    lines: Vec<(Pos2, egui::Vec2)>,
}

fn map_decor(
    scenario: &Scenario,
    map_px: u32,
    origin: Vec3,
    proj: &impl Fn(Vec3) -> Option<Pos2>,
    at: &impl Fn(f64) -> Option<Pos2>,
) -> MapDecor {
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

    MapDecor {
        px_per_m,
        bar_m,
        north,
        arrow,
        lines,
    }
}

/// The lap the sheet briefs: the race run and its trace, the lap's own trace and
/// instructions, the turns and where each instruction starts.
struct LapPlan {
    race_trace: Vec<TracePoint>,
    summary: crate::sim::LapSummary,
    trace: Vec<TracePoint>,
    plan: Vec<Instruction>,
    turns: Vec<Turn>,
    places: Vec<String>,
}

fn lap_plan(scenario: &Scenario, z: &[Action], brake: BrakeMode, lap: usize) -> LapPlan {
    let n = scenario.segments_per_lap();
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

    LapPlan {
        race_trace,
        summary,
        trace,
        plan,
        turns,
        places,
    }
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

/// Whether every text of `layout` reads with WCAG AA contrast.
pub fn texts_readable(layout: &SheetLayout) -> bool {
    layout
        .texts
        .iter()
        .all(|(t, b)| contrast(*t, *b) >= layout::MIN_CONTRAST)
}
