//! The desktop app (eframe with the wgpu backend): the 3D view, the panels, live
//! re-simulation on every edit, optimisers on a background thread, persistence.

pub mod briefing;
pub mod panels;
pub mod state;
pub mod view3d;
pub mod worker;

use std::sync::Arc;

use egui::{Color32, RichText};

use crate::model::{Scenario, Track};
use crate::opt::heuristic::best_pulse_and_glide;
use crate::opt::sensitivity::Case;
use crate::render::{Camera, CameraMode, LapColoring, Scene};
use crate::units::mps_to_kmh;
use state::{Results, Settings, Tab};
use view3d::{View3d, View3dCallback};
use worker::{Job, JobKind, Message, Outcome};

const STORAGE_KEY: &str = "ecolap-settings";

/// The app.
pub struct EcolapApp {
    pub settings: Settings,
    base: Scenario,
    pub results: Results,
    pub job: Option<Job>,
    pub message: String,
    pub sensitivity: Vec<Case>,
    dragging: Option<usize>,
    /// The braking plot's last transform (plot ↔ screen), e.g. to aim a drag in tests.
    pub braking_plot: Option<panels::PlotTransform>,
    /// Playback position along the lap, m, and whether it runs.
    pub playback_s_m: f64,
    pub playing: bool,
    recolor: bool,
    /// The lap of the race the 3D view colours (0-based): the one the car is on.
    shown_lap: usize,
    has_3d: bool,
}

impl EcolapApp {
    /// Creates the app; restores saved settings and installs the 3D view if the
    /// wgpu render state is available.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let settings: Settings = cc
            .storage
            .and_then(|s| eframe::get_value(s, STORAGE_KEY))
            .unwrap_or_default();
        Self::with_settings(settings, cc.wgpu_render_state.as_ref())
    }

    /// The app with given settings (tests and screenshots use the defaults).
    pub fn with_settings(mut settings: Settings, rs: Option<&egui_wgpu::RenderState>) -> Self {
        let mut base = Scenario::default_embedded();
        if settings.torque_nm.len() != 13 {
            settings = Settings::default();
        }
        if let Some(Ok(t)) = Track::builtin(&settings.track) {
            base.track = t;
        }
        match settings.race(&base) {
            Ok(race) => base.race = race,
            Err(_) => {
                settings.laps = 1;
                settings.stops_text.clear();
                settings.stop_dwell_s = 0.0;
            }
        }
        if settings.strategy.len() != base.segment_count() {
            settings.strategy = best_pulse_and_glide(
                &base,
                &crate::sim::Course::new(&base),
                settings.brake_mode(),
            )
            .into_actions();
        }
        let results = Results::compute(&settings, &base, None);
        let coloring = if settings.color_by_speed {
            LapColoring::Speed
        } else {
            LapColoring::Mode
        };
        if let Some(rs) = rs {
            let course = Track::builtin("assen_gp")
                .and_then(Result::ok)
                .unwrap_or_else(|| base.track.clone());
            View3d::install(
                rs,
                &course,
                &base.track,
                &crate::sim::lap_trace(&results.lap_trace, 0, base.track.length_m()),
                coloring,
                settings.exaggeration,
            );
        }
        Self {
            settings,
            base,
            results,
            job: None,
            message: String::new(),
            sensitivity: Vec::new(),
            dragging: None,
            braking_plot: None,
            playback_s_m: 300.0,
            playing: false,
            recolor: false,
            shown_lap: 0,
            has_3d: rs.is_some(),
        }
    }

    /// Switches to another built-in track: a new default strategy for its length.
    pub fn set_track(&mut self, name: &str) {
        match Track::builtin(name) {
            Some(Ok(t)) => {
                self.base.track = t;
                self.settings.track = name.to_string();
                // Stops that fit one track may not fit another: drop them.
                let dropped = self.settings.race(&self.base).err();
                if dropped.is_some() {
                    self.settings.stops_text.clear();
                    self.base.race.stops_m.clear();
                }
                self.default_strategy();
                self.message = format!(
                    "Track {name}: a pulse-and-glide strategy for its {:.0} m; run the optimizer for a better one.{}",
                    self.base.track.length_m(),
                    dropped.map_or(String::new(), |e| format!(" Stops dropped ({e})."))
                );
            }
            _ => self.message = format!("unknown track {name}"),
        }
    }

    /// A pulse-and-glide strategy for the current track and race, and its runs.
    fn default_strategy(&mut self) {
        self.settings.strategy = best_pulse_and_glide(
            &self.base,
            &crate::sim::Course::new(&self.base),
            self.settings.brake_mode(),
        )
        .into_actions();
        self.results = Results::compute(&self.settings, &self.base, None);
        self.playback_s_m = self.playback_s_m.min(self.base.race_length_m());
        self.recolor = true;
    }

    /// Applies the race fields of the settings (laps, stops, dwell): a new default
    /// strategy for the race; an invalid race is reported and the old one kept.
    pub fn apply_race(&mut self) {
        match self.settings.race(&self.base) {
            Ok(race) if race == self.base.race => {}
            Ok(race)
                if race.laps == self.base.race.laps && race.stops_m == self.base.race.stops_m =>
            {
                // Only the dwell time changed: the strategy still fits.
                self.base.race = race;
                self.resimulate();
            }
            Ok(race) => {
                self.base.race = race;
                self.default_strategy();
                self.message = format!(
                    "Race: {} lap(s), {} stop(s) per lap; a pulse-and-glide strategy for it, run the optimizer for a better one.",
                    self.base.race.laps,
                    self.base.race.stops_m.len()
                );
            }
            Err(e) => {
                self.message = format!("Race not changed: {e}");
                // Show the race that holds.
                let r = &self.base.race;
                self.settings.laps = r.laps;
                self.settings.stops_text = stops_text(&r.stops_m);
                self.settings.stop_dwell_s = r.stop_dwell_s;
            }
        }
    }

    fn resimulate(&mut self) {
        let course = std::mem::replace(
            &mut self.results.course,
            crate::sim::Course::new(&self.base),
        );
        self.results = Results::compute(&self.settings, &self.base, Some(course));
        self.recolor = true;
    }

    fn start_job(&mut self, kind: JobKind, ctx: &egui::Context) {
        let ctx = ctx.clone();
        let wake: Arc<dyn Fn() + Send + Sync> = Arc::new(move || ctx.request_repaint());
        self.job = Some(Job::start(
            kind,
            self.results.scenario.clone(),
            self.settings.brake_mode(),
            1,
            wake,
        ));
        self.message.clear();
    }

    fn poll_job(&mut self) {
        let Some(job) = self.job.as_mut() else { return };
        match job.poll() {
            Some(Message::Done(Outcome::Torque {
                torque_nm,
                recovered_energy_j,
            })) => {
                self.settings.torque_nm = torque_nm;
                self.message = format!(
                    "Applied the optimal braking torque: {recovered_energy_j:.1} J recovered."
                );
                self.resimulate();
            }
            Some(Message::Done(Outcome::Strategy {
                z,
                energy_j,
                feasible,
            })) => {
                if z.len() != self.base.segment_count() {
                    // The track or the race changed while the optimiser ran.
                    self.message = "The track or race changed while the optimiser ran: its strategy no longer fits and was not applied.".into();
                } else if feasible {
                    self.settings.strategy = z;
                    self.message = if self.base.race.laps > 1 {
                        format!("Applied the optimal strategy: {energy_j:.0} J for the race.")
                    } else {
                        format!("Applied the optimal strategy: {energy_j:.0} J per lap.")
                    };
                    self.resimulate();
                } else {
                    self.message = "No strategy meets the lap rules with these settings (raise the lap time limit).".into();
                }
            }
            Some(Message::Done(Outcome::Sensitivity(cases))) => {
                self.message = format!("Sensitivity: {} cases.", cases.len());
                self.sensitivity = cases;
            }
            Some(Message::Cancelled) => self.message = "Cancelled.".into(),
            Some(Message::Failed(e)) => self.message = format!("The optimiser failed: {e}"),
            Some(Message::Progress { .. }) | None => {}
        }
    }

    /// Saves the scenario (vehicle, torque function, strategy, limits) to the path in
    /// the settings.
    pub fn save_scenario(&mut self) {
        let path = std::path::PathBuf::from(&self.settings.scenario_path);
        let scenario = self.settings.scenario(&self.base);
        let r = crate::io::scenario_file::save(
            &path,
            "saved from the ecolap app",
            &scenario,
            &scenario.track.name,
            Some(&self.settings.strategy),
        );
        self.message = match r {
            Ok(()) => format!("Scenario saved to {}", path.display()),
            Err(e) => format!("Not saved: {e}"),
        };
    }

    /// Opens a scenario file: mass, resistance ratio, lap-time limit, torque function
    /// and strategy are taken over (the app runs on the built-in Assen lap).
    pub fn open_scenario(&mut self) {
        let path = std::path::PathBuf::from(&self.settings.scenario_path);
        match crate::io::scenario_file::load(&path) {
            Ok(l) => {
                self.message = match self.apply_scenario(&l.scenario, l.strategy) {
                    Ok(()) => format!("Opened {} ({})", path.display(), l.name),
                    Err(e) => format!("{}: {e}", path.display()),
                };
            }
            Err(e) => self.message = format!("Not opened: {e}"),
        }
    }

    /// Takes over a scenario's vehicle mass, resistance ratio, limits, torque
    /// function, race and (if it fits) strategy, else a pulse-and-glide one. The
    /// scenario's track must be the one the app runs on (built-in tracks only), and
    /// its race must fit the app's strategy grid; otherwise nothing changes.
    pub fn apply_scenario(
        &mut self,
        s: &Scenario,
        strategy: Option<Vec<crate::model::Action>>,
    ) -> Result<(), String> {
        let track = if s.track.name == self.base.track.name {
            None
        } else {
            match Track::builtin(&s.track.name) {
                Some(Ok(t)) if t == s.track => Some(t),
                _ => {
                    return Err(format!(
                        "the app runs on built-in tracks ({}), the scenario is for '{}'; use the command line for other tracks",
                        Track::builtin_names().join(", "),
                        s.track.name
                    ));
                }
            }
        };
        // The app keeps its own strategy grid and zones: the race must fit them.
        let (b, t) = (&self.base, track.as_ref().unwrap_or(&self.base.track));
        if let Err(e) = s.race.validate(t.length_m(), t.closed, &b.limits) {
            return Err(format!("its race does not fit the app: {e}"));
        }
        if track.is_some() {
            self.set_track(&s.track.name);
        }
        self.settings.mass_kg = s.vehicle.mass_kg;
        self.settings.resistance_ratio = s.vehicle.resistance.ratio;
        self.settings.lap_time_limit_s = s.limits.lap_time_max_s;
        self.settings.torque_nm = s.braking_torque.values_nm().to_vec();
        self.settings.laps = s.race.laps;
        self.settings.stops_text = stops_text(&s.race.stops_m);
        self.settings.stop_dwell_s = s.race.stop_dwell_s;
        self.base.race = s.race.clone();
        match strategy.filter(|z| z.len() == self.base.segment_count()) {
            Some(z) => {
                self.settings.strategy = z;
                // The race may have changed: a new course, not the old one.
                self.results = Results::compute(&self.settings, &self.base, None);
                self.playback_s_m = self.playback_s_m.min(self.base.race_length_m());
                self.recolor = true;
            }
            None => self.default_strategy(),
        }
        Ok(())
    }

    /// Writes the driver briefing for the current scenario and strategy.
    pub fn export_briefing(&mut self, path: &std::path::Path) {
        let r = briefing::briefing(
            &self.results.scenario,
            &self.settings.strategy,
            self.settings.brake_mode(),
            self.shown_lap,
            2400,
            1700,
        )
        .and_then(|img| crate::io::write_png(path, &img).map_err(|e| e.to_string()));
        self.message = match r {
            Ok(()) => format!("Briefing written to {}", path.display()),
            Err(e) => format!("The briefing could not be written: {e}"),
        };
    }

    fn scene(&self) -> Scene {
        let s = &self.settings;
        let mut camera = Camera::new(CameraMode::Orbit);
        camera.yaw_rad = s.yaw_deg.to_radians();
        camera.pitch_rad = s.pitch_deg.to_radians();
        camera.distance_m = s.distance_m;
        camera.pan_m = glam::Vec3::new(s.pan_east_m, s.pan_north_m, 0.0);
        Scene {
            camera,
            car_s_m: self.playback_s_m,
            exaggeration: s.exaggeration,
            car_scale: if s.follow_car { 4.0 } else { 20.0 },
            legend: true,
        }
    }

    fn view3d_ui(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(size, egui::Sense::drag());
        let pan = resp.dragged_by(egui::PointerButton::Secondary)
            || (resp.dragged() && ui.input(|i| i.modifiers.shift));
        if pan {
            // Move the look-at point in the ground plane, scaled with the zoom.
            let d = resp.drag_delta();
            let yaw = self.settings.yaw_deg.to_radians();
            let (right, forward) = ((-yaw.sin(), yaw.cos()), (-yaw.cos(), -yaw.sin()));
            let k = self.settings.distance_m / 900.0;
            self.settings.pan_east_m -= k * (d.x * right.0 - d.y * forward.0);
            self.settings.pan_north_m -= k * (d.x * right.1 - d.y * forward.1);
        } else if resp.dragged() {
            let d = resp.drag_delta();
            self.settings.yaw_deg -= 0.3 * d.x;
            self.settings.pitch_deg = (self.settings.pitch_deg + 0.3 * d.y).clamp(5.0, 89.0);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.settings.distance_m =
                    (self.settings.distance_m * (1.0 - 0.0015 * scroll)).clamp(30.0, 5000.0);
            }
        }
        if !self.has_3d {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(40));
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "3D view needs the wgpu renderer",
                egui::FontId::proportional(16.0),
                Color32::WHITE,
            );
            return;
        }
        let mut scene = self.scene();
        scene.camera.follow_car = self.settings.follow_car;
        let ppp = ui.ctx().pixels_per_point();
        let coloring = if self.settings.color_by_speed {
            LapColoring::Speed
        } else {
            LapColoring::Mode
        };
        let length = self.results.scenario.track.length_m();
        let lap = ((self.playback_s_m / length).floor().max(0.0) as usize)
            .min(self.results.scenario.race.laps - 1);
        if lap != self.shown_lap {
            self.shown_lap = lap;
            self.recolor = true;
        }
        let recolor = std::mem::take(&mut self.recolor).then(|| {
            (
                self.results.scenario.track.clone(),
                crate::sim::lap_trace(&self.results.lap_trace, lap, length),
                coloring,
            )
        });
        let cb = View3dCallback {
            scene,
            size_px: ((rect.width() * ppp) as u32, (rect.height() * ppp) as u32),
            recolor,
        };
        ui.painter()
            .add(egui_wgpu::Callback::new_paint_callback(rect, cb));
        // HUD.
        let p = sample_trace(&self.results, self.playback_s_m);
        let laps = self.results.scenario.race.laps;
        let hud = format!(
            "{}{:.0} m · {:.1} km/h · {} · {:.1} Nm · {:.0} J so far",
            if laps > 1 {
                format!("lap {} of {laps} · ", self.shown_lap + 1)
            } else {
                String::new()
            },
            self.playback_s_m - self.shown_lap as f64 * self.results.scenario.track.length_m(),
            mps_to_kmh(p.speed_mps),
            match p.mode {
                crate::model::Mode::Motor => "DRIVE",
                crate::model::Mode::Coast => "COAST",
                crate::model::Mode::Generator => "BRAKE",
            },
            p.torque_nm,
            p.energy_j
        );
        let pos = rect.left_top() + egui::vec2(10.0, 10.0);
        let galley =
            ui.painter()
                .layout_no_wrap(hud, egui::FontId::monospace(14.0), Color32::WHITE);
        ui.painter().rect_filled(
            egui::Rect::from_min_size(
                pos - egui::vec2(6.0, 4.0),
                galley.size() + egui::vec2(12.0, 8.0),
            ),
            4.0,
            Color32::from_black_alpha(170),
        );
        ui.painter().galley(pos, galley, Color32::WHITE);
    }

    fn playback_ui(&mut self, ui: &mut egui::Ui) {
        let length = self.results.scenario.race_length_m();
        ui.horizontal(|ui| {
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .clicked()
            {
                self.playing = !self.playing;
            }
            ui.add(
                egui::Slider::new(&mut self.settings.playback_speed, 1.0..=60.0)
                    .text("× real time"),
            );
            ui.add(
                egui::Slider::new(&mut self.playback_s_m, 0.0..=length)
                    .text("m")
                    .fixed_decimals(0),
            );
        });
        if self.playing {
            let dt = ui.input(|i| i.stable_dt).min(0.1) as f64;
            let v = sample_trace(&self.results, self.playback_s_m)
                .speed_mps
                .max(1.0);
            self.playback_s_m =
                (self.playback_s_m + v * dt * self.settings.playback_speed as f64) % length;
            ui.ctx().request_repaint();
        }
    }
}

/// Stop distances as the stops field shows them.
fn stops_text(stops_m: &[f64]) -> String {
    stops_m
        .iter()
        .map(|d| format!("{d}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn sample_trace(r: &Results, s_m: f64) -> crate::sim::TracePoint {
    let i = r
        .lap_trace
        .partition_point(|p| p.s_m < s_m)
        .min(r.lap_trace.len().saturating_sub(1));
    r.lap_trace[i]
}

impl eframe::App for EcolapApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.poll_job();
        let mut changed = false;
        egui::Panel::top("top").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(RichText::new("ecolap").strong().size(18.0));
                ui.label("· SZEmission at TT Circuit Assen ·");
                for tab in Tab::ALL {
                    ui.selectable_value(&mut self.settings.tab, tab, tab.label());
                }
            });
        });
        egui::Panel::left("scenario")
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let before = (self.settings.color_by_speed, self.settings.exaggeration);
                    let track_before = self.settings.track.clone();
                    let race_before = (
                        self.settings.laps,
                        self.settings.stops_text.clone(),
                        self.settings.stop_dwell_s,
                    );
                    changed |= panels::scenario_ui(ui, &mut self.settings, &self.results);
                    if (
                        self.settings.laps,
                        self.settings.stops_text.clone(),
                        self.settings.stop_dwell_s,
                    ) != race_before
                    {
                        self.apply_race();
                    }
                    if self.settings.track != track_before {
                        let name = self.settings.track.clone();
                        self.set_track(&name);
                        changed = false;
                    }
                    if before.0 != self.settings.color_by_speed {
                        self.recolor = true;
                    }
                });
            });
        egui::Panel::bottom("playback").show(ui, |ui| {
            self.playback_ui(ui);
            ui.horizontal(|ui| {
                let label = ui.label("scenario file");
                ui.add(
                    egui::TextEdit::singleline(&mut self.settings.scenario_path)
                        .desired_width(260.0),
                )
                .labelled_by(label.id);
                if ui.button("Save scenario").clicked() {
                    self.save_scenario();
                }
                if ui.button("Open scenario").clicked() {
                    self.open_scenario();
                }
                if !self.message.is_empty() {
                    ui.label(&self.message);
                }
            });
        });
        egui::CentralPanel::default().show(ui, |ui| {
            let h = ui.available_height();
            let w = ui.available_width();
            ui.allocate_ui(egui::vec2(w, h * 0.5), |ui| self.view3d_ui(ui));
            ui.separator();
            ui.allocate_ui(egui::vec2(w, ui.available_height()), |ui| {
                match self.settings.tab {
                    Tab::Braking => {
                        changed |= panels::braking_ui(
                            ui,
                            &mut self.settings,
                            &self.results,
                            &mut self.dragging,
                            &mut self.braking_plot,
                        )
                    }
                    Tab::Efficiency => panels::efficiency_ui(ui, &self.results),
                    Tab::Strategy => {
                        if panels::strategy_ui(ui, &self.results) {
                            self.export_briefing(std::path::Path::new("ecolap-briefing.png"));
                        }
                    }
                    Tab::Optimizer => {
                        if let Some(kind) = panels::optimizer_ui(ui, &mut self.job, &self.message) {
                            self.start_job(kind, ui.ctx());
                        }
                    }
                    Tab::Sensitivity => {
                        if panels::sensitivity_ui(ui, &self.sensitivity, &self.job) {
                            self.start_job(JobKind::Sensitivity, ui.ctx());
                        }
                    }
                }
            });
        });
        if changed {
            self.resimulate();
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.settings);
    }
}

/// Opens the app in a window.
pub fn run() -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1600.0, 900.0])
            .with_title("ecolap"),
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
    egui_kittest::Harness::builder()
        .with_size(egui::vec2(width as f32, height as f32))
        .wgpu()
        .build_eframe(move |cc| EcolapApp::with_settings(settings, cc.wgpu_render_state.as_ref()))
}

/// The whole app showing `tab`, as an image: on the default scenario, or on
/// `scenario` (and its strategy) as [`EcolapApp::apply_scenario`] takes it over.
pub fn screenshot(
    width: u32,
    height: u32,
    tab: Tab,
    scenario: Option<(&Scenario, Option<Vec<crate::model::Action>>)>,
) -> Result<image::RgbaImage, String> {
    // Say what to install rather than fail inside the harness.
    crate::render::Gpu::headless().map_err(|e| e.to_string())?;
    let settings = Settings {
        tab,
        ..Settings::default()
    };
    let mut h = harness(width, height, settings);
    if let Some((s, z)) = scenario {
        h.state_mut().apply_scenario(s, z)?;
    }
    // A new window is invisible on its first frame; let the layout settle.
    h.run_steps(4);
    h.render()
}
