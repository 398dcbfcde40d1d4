//! The desktop app: a thin egui shell (eframe with the wgpu backend) over a
//! [`Session`]. It lays out the panels (one file each under `panels/`), the 3D
//! view and the playback bar, forwards the user's edits to the session and
//! repaints when the worker reports.

pub mod briefing;
pub mod colour_grid;
mod export;
pub mod painter;
pub mod panels;
mod texel_quad;
pub mod view3d;
mod viewport;

use std::sync::Arc;

use egui::RichText;

use crate::model::Scenario;
use crate::render::LapColoring;
use crate::session::Session;
use crate::session::state::{Settings, Tab};
use crate::session::worker::JobKind;
use view3d::View3d;

const STORAGE_KEY: &str = "ecolap-settings";

/// The settings saved by the last run, or the defaults: with a note to show when
/// saved settings were there but could not be read (corrupt, or from another
/// version), so the user knows why the app starts afresh.
pub fn restore_settings(storage: Option<&dyn eframe::Storage>) -> (Settings, Option<String>) {
    let Some(storage) = storage else {
        return (Settings::default(), None);
    };
    match eframe::get_value::<Settings>(storage, STORAGE_KEY) {
        Some(s) if s.mass_kg.is_finite() && s.lap_time_limit_s.is_finite() => (s, None),
        _ if storage.get_string(STORAGE_KEY).is_some() => (
            Settings::default(),
            Some(
                "The saved settings could not be read (corrupt, or from another version of \
                 ecolap): started on the defaults."
                    .into(),
            ),
        ),
        _ => (Settings::default(), None),
    }
}

/// The app: the session and what only the UI needs.
pub struct EcolapApp {
    pub session: Session,
    dragging: Option<usize>,
    /// The braking plot's last transform (plot ↔ screen), e.g. to aim a drag in tests.
    pub braking_plot: Option<panels::PlotTransform>,
    /// Whether playback runs.
    pub playing: bool,
    /// Playback's last (position m, race time s), to run it on the clock.
    playback: (f64, f64),
    /// The lap of the race the 3D view colours (0-based): the one the car is on.
    shown_lap: usize,
    has_3d: bool,
    /// Whether the session's waker (a repaint) is installed.
    waker_set: bool,
    /// The window title last sent (the car and the track).
    title: String,
    /// The track the orbit view was last framed for (None: frame it at the next
    /// frame, if the view is the default one).
    framed_track: Option<String>,
    /// "Frame the lap" was clicked.
    frame_request: bool,
    /// The aspect ratio, distance, yaw and pitch of the last framing.
    framed_view: Option<(f32, f32, f32, f32)>,
    /// The ribbon the 3D view shows (revision 0: the one it was installed with).
    ribbon: std::sync::Arc<view3d::Ribbon>,
}

impl EcolapApp {
    /// Creates the app; restores saved settings and installs the 3D view if the
    /// wgpu render state is available.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let (settings, note) = restore_settings(cc.storage);
        let mut app = Self::with_settings(settings, cc.wgpu_render_state.as_ref());
        if let Some(note) = note {
            app.session.message = note;
        }
        app
    }

    /// The app with given settings (tests and screenshots use the defaults).
    pub fn with_settings(settings: Settings, rs: Option<&egui_wgpu::RenderState>) -> Self {
        let session = Session::new(settings);
        if let Some(rs) = rs {
            let base = session.base();
            let coloring = if session.settings.color_by_speed {
                LapColoring::Speed
            } else {
                LapColoring::Mode
            };
            let course = crate::render::scene::course_for(&base.track);
            colour_grid::GridPainter::install(rs);
            View3d::install(
                rs,
                &course,
                &base.track,
                &crate::sim::lap_trace(&session.results.lap_trace, 0, base.track.length_m()),
                coloring,
                session.settings.exaggeration,
            );
        }
        Self {
            session,
            dragging: None,
            braking_plot: None,
            playing: false,
            playback: (f64::NAN, f64::NAN),
            framed_track: None,
            frame_request: false,
            framed_view: None,
            ribbon: std::sync::Arc::new(view3d::Ribbon {
                rev: 0,
                lap: crate::model::Track::default_track(),
                trace: Vec::new(),
                coloring: LapColoring::Mode,
            }),
            shown_lap: 0,
            has_3d: rs.is_some(),
            waker_set: false,
            title: String::new(),
        }
    }

    /// The top bar: the car and track, the tabs, undo/redo and the energy unit.
    fn top_bar_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("top")
            .frame(panel_frame(ui))
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label(RichText::new("ecolap").strong().size(18.0));
                    ui.label(format!(
                        "· {} on {} ·",
                        self.session.base().vehicle.name,
                        self.session.base().track.name
                    ));
                    for tab in Tab::ALL {
                        ui.selectable_value(&mut self.session.settings.tab, tab, tab.label());
                    }
                    ui.separator();
                    let h = self.session.history();
                    let (can_undo, can_redo) = (h.can_undo(), h.can_redo());
                    if ui
                        .add_enabled(can_undo, egui::Button::new("Undo"))
                        .on_hover_text("Undo the last scenario edit (Ctrl+Z)")
                        .clicked()
                    {
                        self.session.undo_edit();
                    }
                    if ui
                        .add_enabled(can_redo, egui::Button::new("Redo"))
                        .on_hover_text("Redo (Ctrl+Shift+Z)")
                        .clicked()
                    {
                        self.session.redo_edit();
                    }
                    ui.checkbox(&mut self.session.settings.energy_in_wh, "Wh")
                        .on_hover_text("Show energies in Wh instead of J");
                });
            });
    }

    /// The bottom bar: playback, export, the scenario, track and log files, and
    /// the messages.
    fn bottom_bar_ui(&mut self, ui: &mut egui::Ui) {
        self.playback_ui(ui);
        self.export_ui(ui);
        // Wrapped: on a narrow window the file fields take a second row.
        ui.horizontal_wrapped(|ui| {
            let s = &mut self.session.settings;
            let path = path_field(ui, "scenario file", &mut s.scenario_path, 260.0);
            if ui.button("Save scenario").clicked() {
                // The outcome is said in the message.
                let _ = self.session.save_scenario(&path);
            }
            if ui.button("Open scenario").clicked() {
                self.session.open_scenario(&path);
            }
            ui.separator();
            let s = &mut self.session.settings;
            let path = path_field(ui, "track file", &mut s.track_path, 160.0);
            if ui
                .button("Open track")
                .on_hover_text(
                    "A GPX walk, a CSV of latitude/longitude or x/y, or an ecolap track \
                     file: the scenario runs on it",
                )
                .clicked()
            {
                self.session.open_track(&path);
            }
            ui.separator();
            let s = &mut self.session.settings;
            let path = path_field(ui, "log file", &mut s.log_path, 200.0);
            if ui
                .button("Open log")
                .on_hover_text(
                    "A logger CSV (see the README): drawn over the plan, its car a ghost \
                     in playback",
                )
                .clicked()
            {
                self.session.open_log(&path);
            }
            if self.session.logged.is_some() && ui.button("Close log").clicked() {
                self.session.logged = None;
            }
        });
        self.session.log_message();
        messages_ui(ui, &self.session);
    }

    /// Ctrl+Z undoes the last scenario edit, Ctrl+Shift+Z (or Ctrl+Y) redoes it,
    /// unless a text field has the keyboard.
    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::{Key, KeyboardShortcut, Modifiers};
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        if ctx.input_mut(|i| i.consume_shortcut(&redo) || i.consume_shortcut(&redo_y)) {
            self.session.redo_edit();
        } else if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.session.undo_edit();
        }
    }

    /// The aspect ratio and orbit distance of the view's last framing of the lap.
    pub fn framed_view(&self) -> Option<(f32, f32)> {
        self.framed_view.map(|(a, d, _, _)| (a, d))
    }

    /// The left panel: scenario and race settings, the lap result, the view.
    fn side_panel_ui(&mut self, ui: &mut egui::Ui) {
        panels::scenario_ui(ui, &mut self.session.settings, &self.session.results);
        // Before the result is drawn, so that it never shows an edit as optimal.
        self.session.settings_edited();
        panels::lap_ui(ui, &mut self.session);
        panels::robustness_ui(ui, &mut self.session);
        let by_speed = self.session.settings.color_by_speed;
        if panels::view_ui(ui, &mut self.session.settings) {
            self.frame_request = true;
        }
        if by_speed != self.session.settings.color_by_speed {
            self.session.trace_changed = true;
        }
    }

    /// The tab below the 3D view.
    fn tab_ui(&mut self, ui: &mut egui::Ui) {
        let session = &mut self.session;
        match session.settings.tab {
            Tab::Braking => {
                let optimum = session.braking_optimum.as_ref();
                if panels::braking_ui(
                    ui,
                    &mut session.settings,
                    &session.results,
                    optimum,
                    &mut self.dragging,
                    &mut self.braking_plot,
                ) {
                    session.use_braking_optimum();
                }
            }
            Tab::Efficiency => panels::efficiency_ui(ui, &session.results),
            Tab::Strategy => {
                let cursor_s_m = session.playback_s_m;
                panels::strategy_ui(
                    ui,
                    &session.results,
                    session.baseline.as_ref(),
                    session.logged.as_ref(),
                    cursor_s_m,
                );
            }
            Tab::Optimizer => {
                if let Some(kind) = panels::optimizer_ui(ui, session) {
                    session.start_job(kind);
                }
            }
            Tab::TradeOff => panels::trade_off::trade_off_ui(ui, session),
            Tab::Race => panels::race::race_ui(ui, session),
            Tab::Sensitivity => {
                session.sensitivity_shown();
                let stale = session.sensitivity_stale();
                if panels::sensitivity_ui(ui, &session.sensitivity, &session.job, stale) {
                    session.start_job(JobKind::Sensitivity);
                }
            }
        }
    }
}

impl eframe::App for EcolapApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if !self.waker_set {
            let ctx = ui.ctx().clone();
            self.session
                .set_waker(Arc::new(move || ctx.request_repaint()));
            colour_grid::ColourGrid::set_gpu(ui.ctx(), self.has_3d);
            ui.ctx().all_styles_mut(lean_corners);
            self.waker_set = true;
        }
        self.session.poll_job();
        if let Some(wait) = self.session.tick(std::time::Instant::now()) {
            ui.ctx().request_repaint_after(wait);
        }
        let title = self.session.title();
        if title != self.title {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        self.top_bar_ui(ui);
        self.shortcuts(ui.ctx());
        egui::Panel::left("scenario")
            .frame(panel_frame(ui))
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_panel_ui(ui));
            });
        egui::Panel::bottom("playback")
            .frame(panel_frame(ui))
            .show(ui, |ui| self.bottom_bar_ui(ui));
        let central = egui::Frame::central_panel(ui.style()).fill(egui::Color32::TRANSPARENT);
        egui::CentralPanel::default().frame(central).show(ui, |ui| {
            let h = ui.available_height();
            let w = ui.available_width();
            ui.allocate_ui(egui::vec2(w, h * 0.5), |ui| self.view3d_ui(ui));
            ui.separator();
            ui.allocate_ui(egui::vec2(w, ui.available_height()), |ui| self.tab_ui(ui));
        });
        // The tabs' edits (the torque function).
        self.session.settings_edited();
        // An edit this frame schedules the optimum: wake for its debounce.
        if let Some(wait) = self.session.tick(std::time::Instant::now()) {
            ui.ctx().request_repaint_after(wait);
        }
        if let Some(wait) = self.session.race_tick() {
            ui.ctx().request_repaint_after(wait);
        }
        if let Some(wait) = self.session.robustness_tick(std::time::Instant::now()) {
            ui.ctx().request_repaint_after(wait);
        }
    }

    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        painter::background(visuals).to_normalized_gamma_f32()
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.session.settings);
    }
}

/// Corners of at most 5 px: egui draws those with 4 segments a corner instead of
/// 8 (the default 6 px widgets), about half the triangles, which a software
/// rasteriser pays for by the edge; the look barely changes.
fn lean_corners(style: &mut egui::Style) {
    let radius = egui::CornerRadius::same(LEAN_CORNER_PX);
    let w = &mut style.visuals.widgets;
    for v in [
        &mut w.noninteractive,
        &mut w.inactive,
        &mut w.hovered,
        &mut w.active,
        &mut w.open,
    ] {
        v.corner_radius = radius;
    }
    style.visuals.window_corner_radius = radius;
    style.visuals.menu_corner_radius = radius;
}

/// The corner radius of widgets, windows and menus, px.
const LEAN_CORNER_PX: u8 = 4;

/// A side or top panel's frame without a fill: the window's clear colour is
/// the panels' background ([`painter::background`]).
fn panel_frame(ui: &egui::Ui) -> egui::Frame {
    egui::Frame::side_top_panel(ui.style()).fill(egui::Color32::TRANSPARENT)
}

/// A labelled single-line path field; returns the path it holds.
fn path_field(ui: &mut egui::Ui, label: &str, text: &mut String, width: f32) -> std::path::PathBuf {
    let label = ui.label(label);
    ui.add(egui::TextEdit::singleline(text).desired_width(width))
        .labelled_by(label.id);
    std::path::PathBuf::from(text.as_str())
}

/// The status message, whole and wrapped (a refusal says all of why), and the
/// log of every message, newest first, selectable and copyable.
fn messages_ui(ui: &mut egui::Ui, session: &crate::session::Session) {
    if !session.message.is_empty() {
        ui.add(egui::Label::new(&session.message).wrap().selectable(true));
    }
    if session.messages.len() > 1 {
        egui::CollapsingHeader::new(format!("Messages ({})", session.messages.len()))
            .id_salt("message_log")
            .show(ui, |ui| {
                if ui.button("Copy all").clicked() {
                    let all: Vec<&str> = session.messages.iter().map(String::as_str).collect();
                    ui.ctx().copy_text(all.join("\n"));
                }
                egui::ScrollArea::vertical()
                    .max_height(120.0)
                    .show(ui, |ui| {
                        for m in &session.messages {
                            ui.add(egui::Label::new(m).wrap().selectable(true));
                        }
                    });
            });
    }
}

/// Opens the app in a window.
pub fn run() -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1600.0, 900.0])
            .with_title("ecolap"),
        dithering: WINDOW_RENDERER.dithering,
        ..Default::default()
    };
    eframe::run_native(
        "ecolap",
        options,
        Box::new(|cc| Ok(Box::new(EcolapApp::new(cc)))),
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "the app could not start: {e} (no display? try `ecolap screenshot` for headless use)"
        )
    })
}

/// A kittest harness around the real app at `width`×`height` logical pixels with
/// the wgpu renderer (software or real adapter).
pub fn harness(
    width: u32,
    height: u32,
    settings: Settings,
) -> egui_kittest::Harness<'static, EcolapApp> {
    harness_with(
        width,
        height,
        settings,
        egui_wgpu::RendererOptions::PREDICTABLE,
    )
    .0
}

/// [`harness`] with egui's renderer set as the desktop window sets it
/// ([`WINDOW_RENDERER`]), and its painter, which paints a
/// frame as the window does without reading it back: what a real frame costs,
/// for benchmarks. Snapshots use [`harness`]'s predictable options.
pub fn window_like_harness(
    width: u32,
    height: u32,
    settings: Settings,
) -> (egui_kittest::Harness<'static, EcolapApp>, painter::Painter) {
    harness_with(width, height, settings, WINDOW_RENDERER)
}

/// egui's renderer as the window sets it: hardware texture filtering, and no
/// dithering (nothing egui draws here is a gradient for it to smooth: the 3D
/// view comes through its own blit and the maps through their own grid, and on
/// a software rasteriser the noise costs a tenth of every frame).
pub const WINDOW_RENDERER: egui_wgpu::RendererOptions = egui_wgpu::RendererOptions {
    msaa_samples: 1,
    depth_stencil_format: None,
    dithering: false,
    predictable_texture_filtering: false,
};

fn harness_with(
    width: u32,
    height: u32,
    settings: Settings,
    options: egui_wgpu::RendererOptions,
) -> (egui_kittest::Harness<'static, EcolapApp>, painter::Painter) {
    let painter = painter::Painter::new(options);
    let harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .renderer(painter.clone())
        .build_eframe(move |cc| EcolapApp::with_settings(settings, cc.wgpu_render_state.as_ref()));
    (harness, painter)
}

/// The whole app showing `tab`, as an image: on the default scenario, or on
/// `scenario` as [`Session::apply_scenario`] takes it over, with `log` opened
/// over the plan if given. With a strategy given,
/// that strategy is shown ("follow the optimum" off); without one, the app's
/// optimum of the scenario, as a user would see it once the DP has landed.
pub fn screenshot(
    width: u32,
    height: u32,
    tab: Tab,
    scenario: Option<(&Scenario, Option<Vec<crate::model::Action>>)>,
    log: Option<&std::path::Path>,
) -> Result<(image::RgbaImage, ShownFigures), ScreenshotError> {
    // Say what to install rather than fail inside the harness.
    crate::render::Gpu::headless()?;
    let settings = Settings {
        tab,
        ..Settings::default()
    };
    let mut h = harness(width, height, settings);
    if let Some((s, z)) = scenario {
        let session = &mut h.state_mut().session;
        let given = z.is_some();
        session
            .apply_scenario(s, z)
            .map_err(ScreenshotError::Scenario)?;
        if given {
            session.set_follow(false);
        }
    }
    if !h
        .state_mut()
        .session
        .wait_for_optimum(std::time::Duration::from_secs(120))
    {
        return Err(ScreenshotError::Render(
            "the optimum did not arrive within 120 s".into(),
        ));
    }
    if let Some(path) = log {
        let session = &mut h.state_mut().session;
        session.open_log(path);
        if session.logged.is_none() {
            return Err(ScreenshotError::Log(session.message.clone()));
        }
    }
    // A new window is invisible on its first frame; let the layout settle.
    h.run_steps(4);
    if tab == Tab::TradeOff {
        // The curve is solved when the tab is first drawn: wait for it.
        let t0 = std::time::Instant::now();
        while h.state().session.trade_off().is_none_or(|(_, stale)| stale) {
            if t0.elapsed() > std::time::Duration::from_secs(120) {
                return Err(ScreenshotError::Render(
                    "the trade-off curve did not arrive within 120 s".into(),
                ));
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
            h.step();
        }
        h.run_steps(3);
    }
    let img = h.render().map_err(ScreenshotError::Render)?;
    Ok((img, ShownFigures::of(&h.state().session)))
}

/// The lap panel's figures as the frame drew them, for headless checks of what
/// the app shows (`ecolap screenshot --json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct ShownFigures {
    pub vehicle: String,
    pub track: String,
    pub mass_kg: f64,
    pub laps: usize,
    /// Net energy of the lap or race, J.
    pub energy_j: f64,
    /// Time of the lap or race, s, and its limit.
    pub lap_time_s: f64,
    pub time_limit_s: f64,
    /// Whether the plan shown meets the rules, and the rules it breaks.
    pub legal: bool,
    pub violations: Vec<String>,
    /// What the figures are: `optimum` (the DP optimum of the scenario shown),
    /// `pending` (out of date), `your_strategy`, `replaced` (a strategy set by
    /// hand or by an optimiser job, not the live optimum), `infeasible` or `failed`.
    pub state: &'static str,
    pub powertrain: String,
}

impl ShownFigures {
    pub fn of(session: &crate::session::Session) -> Self {
        use crate::session::live::LiveState;
        let r = &session.results;
        let f = session.panel_figures();
        Self {
            vehicle: r.scenario.vehicle.name.clone(),
            track: r.scenario.track.name.clone(),
            mass_kg: r.scenario.vehicle.mass_kg,
            laps: f.laps,
            energy_j: f.lap.energy_j,
            lap_time_s: f.lap.lap_time_s,
            time_limit_s: f.time_limit_s,
            legal: f.legal,
            violations: f.violations,
            state: match session.live_state() {
                LiveState::Off => "your_strategy",
                LiveState::Pending => "pending",
                LiveState::Optimal { .. } => "optimum",
                LiveState::Infeasible => "infeasible",
                LiveState::Failed(_) => "failed",
                LiveState::Replaced => "replaced",
            },
            powertrain: r.scenario.powertrain_description(),
        }
    }
}

/// Why a whole-app screenshot could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum ScreenshotError {
    #[error(transparent)]
    Gpu(#[from] crate::render::RenderError),
    #[error("the scenario cannot be shown in the app: {0}")]
    Scenario(crate::session::SessionError),
    #[error("the app could not be rendered: {0}")]
    Render(String),
    #[error("{0}")]
    Log(String),
}
