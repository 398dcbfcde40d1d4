//! The 3D view of the track with the car, its heads-up display and the playback
//! bar: orbit, pan and zoom with the mouse; the lap the car is on is coloured.

use egui::Color32;

use super::EcolapApp;
use super::view3d::{Ribbon, View3dCallback};
use crate::render::{Camera, CameraMode, LapColoring, Scene};
use crate::session::state::{Results, Settings};
use crate::units::mps_to_kmh;

impl EcolapApp {
    pub(super) fn scene(&self) -> Scene {
        let s = &self.session.settings;
        let mut camera = Camera::new(CameraMode::Orbit);
        camera.yaw_rad = s.yaw_deg.to_radians();
        camera.pitch_rad = s.pitch_deg.to_radians();
        camera.distance_m = s.distance_m;
        camera.pan_m = glam::Vec3::new(s.pan_east_m, s.pan_north_m, 0.0);
        Scene {
            camera,
            car_s_m: self.session.playback_s_m,
            exaggeration: s.exaggeration,
            car_scale: if s.follow_car { 4.0 } else { 20.0 },
            legend: true,
            // The logged car, if a log is open; else the baseline's.
            ghost_s_m: {
                let t = self.playing.then_some(self.playback.1);
                self.session
                    .log_ghost_s_m(t)
                    .or_else(|| self.session.ghost_s_m(t))
            },
        }
    }

    /// Frames the whole lap in the orbit view of `aspect`: looking across its long
    /// axis, at the distance where it fills the view.
    pub fn frame_lap(&mut self, aspect: f32) {
        let track = &self.session.results.scenario.track;
        let (lo, hi) = track.points.iter().fold(
            (
                glam::Vec2::splat(f32::INFINITY),
                glam::Vec2::splat(f32::NEG_INFINITY),
            ),
            |(lo, hi), p| {
                let v = glam::Vec2::new(p.x_m as f32, p.y_m as f32);
                (lo.min(v), hi.max(v))
            },
        );
        let c = 0.5 * (lo + hi);
        let points: Vec<glam::Vec3> = track
            .points
            .iter()
            .step_by(5)
            .map(|p| glam::Vec3::new(p.x_m as f32 - c.x, p.y_m as f32 - c.y, 0.0))
            .collect();
        // Look across the lap's long axis (its principal axis), from the side
        // nearer the default view, so a long lap spans the wide view.
        let (mut sxx, mut syy, mut sxy) = (0.0f32, 0.0f32, 0.0f32);
        for p in &points {
            sxx += p.x * p.x;
            syy += p.y * p.y;
            sxy += p.x * p.y;
        }
        let axis_deg = (0.5 * (2.0 * sxy).atan2(sxx - syy)).to_degrees();
        let default_yaw = Settings::default().yaw_deg;
        let yaw = [
            axis_deg - 90.0,
            axis_deg + 90.0,
            axis_deg - 270.0,
            axis_deg + 270.0,
        ]
        .into_iter()
        .min_by(|a, b| (a - default_yaw).abs().total_cmp(&(b - default_yaw).abs()))
        .unwrap_or(default_yaw);
        let s = &mut self.session.settings;
        s.pan_east_m = 0.0;
        s.pan_north_m = 0.0;
        s.follow_car = false;
        s.yaw_deg = yaw;
        s.pitch_deg = 42.0;
        let mut camera = Camera::new(CameraMode::Orbit);
        camera.yaw_rad = s.yaw_deg.to_radians();
        camera.pitch_rad = s.pitch_deg.to_radians();
        s.distance_m = camera.fit_orbit_distance(&points, aspect, 0.86);
        self.framed_track = Some(track.name.clone());
        self.framed_view = Some((aspect, s.distance_m, s.yaw_deg, s.pitch_deg));
    }

    pub(super) fn view3d_ui(&mut self, ui: &mut egui::Ui) {
        let size = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(size, egui::Sense::drag());
        self.frame_if_wanted(rect);
        self.camera_input(ui, &resp);
        if !self.has_3d {
            ui.painter().rect_filled(rect, 0.0, Color32::from_gray(40));
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "3D view needs the wgpu renderer",
                egui::FontId::proportional(16.0),
                Color32::WHITE,
            );
            self.wind_ui(ui, rect);
            return;
        }
        let mut scene = self.scene();
        scene.camera.follow_car = self.session.settings.follow_car;
        let ppp = ui.ctx().pixels_per_point();
        let coloring = if self.session.settings.color_by_speed {
            LapColoring::Speed
        } else {
            LapColoring::Mode
        };
        let length = self.session.results.scenario.track.length_m();
        let lap = ((self.session.playback_s_m / length).floor().max(0.0) as usize)
            .min(self.session.results.scenario.race.laps - 1);
        if lap != self.shown_lap {
            self.shown_lap = lap;
            self.session.trace_changed = true;
        }
        if std::mem::take(&mut self.session.trace_changed) {
            self.ribbon = std::sync::Arc::new(Ribbon {
                rev: self.ribbon.rev + 1,
                lap: self.session.results.scenario.track.clone(),
                trace: crate::sim::lap_trace(&self.session.results.lap_trace, lap, length),
                coloring,
            });
        }
        let cb = View3dCallback {
            scene,
            size_px: ((rect.width() * ppp) as u32, (rect.height() * ppp) as u32),
            ribbon: self.ribbon.clone(),
        };
        ui.painter()
            .add(egui_wgpu::Callback::new_paint_callback(rect, cb));
        self.hud_ui(ui, rect);
        self.wind_ui(ui, rect);
    }

    /// Frames the whole lap where it is wanted: the first view (unless the saved
    /// view is not the default one), the first after a change of track (unless the
    /// view follows the car), "Frame the lap", and a framed view nobody has moved
    /// since, when the view's size changes.
    fn frame_if_wanted(&mut self, rect: egui::Rect) {
        let track = &self.session.results.scenario.track.name;
        let s = &self.session.settings;
        let aspect = rect.width() / rect.height().max(1.0);
        // A framed view nobody has moved since follows the view's size.
        let resized = self.framed_view.is_some_and(|(a, d, yaw, pitch)| {
            (a - aspect).abs() > 0.01 * aspect
                && (s.distance_m, s.yaw_deg, s.pitch_deg) == (d, yaw, pitch)
                && s.pan_east_m == 0.0
                && s.pan_north_m == 0.0
                && !s.follow_car
        });
        let want = self.frame_request
            || resized
            || match &self.framed_track {
                None => {
                    let d = Settings::default();
                    s.pan_east_m == 0.0
                        && s.pan_north_m == 0.0
                        && !s.follow_car
                        && (s.distance_m, s.yaw_deg, s.pitch_deg)
                            == (d.distance_m, d.yaw_deg, d.pitch_deg)
                }
                Some(t) => t != track && !s.follow_car,
            };
        if rect.height() > 1.0 {
            if want {
                self.frame_request = false;
                self.frame_lap(aspect);
            } else if self.framed_track.is_none() {
                self.framed_track = Some(track.clone());
            }
        }
    }

    /// Orbit by dragging, pan by right-drag or shift-drag, zoom by scrolling.
    fn camera_input(&mut self, ui: &egui::Ui, resp: &egui::Response) {
        let pan = resp.dragged_by(egui::PointerButton::Secondary)
            || (resp.dragged() && ui.input(|i| i.modifiers.shift));
        if pan {
            // Move the look-at point in the ground plane, scaled with the zoom.
            let d = resp.drag_delta();
            let yaw = self.session.settings.yaw_deg.to_radians();
            let (right, forward) = ((-yaw.sin(), yaw.cos()), (-yaw.cos(), -yaw.sin()));
            let k = self.session.settings.distance_m / 900.0;
            self.session.settings.pan_east_m -= k * (d.x * right.0 - d.y * forward.0);
            self.session.settings.pan_north_m -= k * (d.x * right.1 - d.y * forward.1);
        } else if resp.dragged() {
            let d = resp.drag_delta();
            self.session.settings.yaw_deg -= 0.3 * d.x;
            self.session.settings.pitch_deg =
                (self.session.settings.pitch_deg + 0.3 * d.y).clamp(5.0, 89.0);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.session.settings.distance_m = (self.session.settings.distance_m
                    * (1.0 - 0.0015 * scroll))
                    .clamp(30.0, 5000.0);
            }
        }
    }

    /// The readout top left of the 3D view: lap, distance, speed, mode, torque, energy.
    fn hud_ui(&self, ui: &egui::Ui, rect: egui::Rect) {
        let p = sample_trace(&self.session.results, self.session.playback_s_m);
        let laps = self.session.results.scenario.race.laps;
        let hud = format!(
            "{}{:.0} m · {:.1} km/h · {} · {:.1} Nm · {:.0} J so far",
            if laps > 1 {
                format!("lap {} of {laps} · ", self.shown_lap + 1)
            } else {
                String::new()
            },
            self.session.playback_s_m
                - self.shown_lap as f64 * self.session.results.scenario.track.length_m(),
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

    /// The wind, top right of the 3D view: an arrow the way it blows as seen by
    /// the camera, its speed and where it comes from.
    fn wind_ui(&self, ui: &mut egui::Ui, rect: egui::Rect) {
        let s = &self.session.settings;
        let w = self.session.results.scenario.weather;
        if w.wind_speed_mps <= 0.0 {
            return;
        }
        // Towards where it blows, (east, north); the camera's right and forward on
        // the ground, as the pan uses them; forward foreshortened by the pitch.
        let theta = w.wind_from_deg.to_radians() as f32;
        let to = (-theta.sin(), -theta.cos());
        let yaw = s.yaw_deg.to_radians();
        let (right, forward) = ((-yaw.sin(), yaw.cos()), (-yaw.cos(), -yaw.sin()));
        let sx = to.0 * right.0 + to.1 * right.1;
        let sy = (to.0 * forward.0 + to.1 * forward.1) * s.pitch_deg.to_radians().sin();
        let dir = egui::vec2(sx, -sy);
        let dir = if dir.length() > 1e-3 {
            dir.normalized()
        } else {
            egui::vec2(0.0, 1.0)
        };
        let centre = rect.right_top() + egui::vec2(-46.0, 46.0);
        let p = ui.painter();
        p.circle_filled(centre, 34.0, Color32::from_black_alpha(150));
        let (a, b) = (centre - dir * 22.0, centre + dir * 22.0);
        let stroke = egui::Stroke::new(3.0, Color32::WHITE);
        p.line_segment([a, b], stroke);
        let side = egui::vec2(-dir.y, dir.x);
        p.line_segment([b, b - dir * 9.0 + side * 6.0], stroke);
        p.line_segment([b, b - dir * 9.0 - side * 6.0], stroke);
        p.text(
            egui::pos2(rect.right() - 8.0, centre.y + 40.0),
            egui::Align2::RIGHT_TOP,
            format!(
                "wind {:.1} m/s from {:.0}°",
                w.wind_speed_mps, w.wind_from_deg
            ),
            egui::FontId::proportional(13.0),
            Color32::WHITE,
        );
    }

    pub(super) fn playback_ui(&mut self, ui: &mut egui::Ui) {
        let length = self.session.results.scenario.race_length_m();
        ui.horizontal(|ui| {
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .clicked()
            {
                self.playing = !self.playing;
            }
            ui.add(
                egui::Slider::new(&mut self.session.settings.playback_speed, 1.0..=60.0)
                    .text("× real time"),
            );
            ui.add(
                egui::Slider::new(&mut self.session.playback_s_m, 0.0..=length)
                    .text("m")
                    .fixed_decimals(0),
            );
        });
        if self.playing {
            // Time-based: race time advances at the chosen rate and the car is
            // where the trace is at that time (standing still through a stop's
            // dwell). A scrub of the distance slider moves the clock with it.
            let trace = &self.session.results.lap_trace;
            let (s_m, t_s) = self.playback;
            if s_m != self.session.playback_s_m || t_s.is_nan() {
                self.playback.1 =
                    sample_trace(&self.session.results, self.session.playback_s_m).t_s;
            }
            let dt = ui.input(|i| i.stable_dt).min(0.1) as f64;
            let end_s = trace.last().map_or(0.0, |p| p.t_s);
            let mut t = self.playback.1 + dt * self.session.settings.playback_speed as f64;
            if t > end_s {
                t = 0.0;
            }
            let i = trace
                .partition_point(|p| p.t_s < t)
                .min(trace.len().saturating_sub(1));
            self.session.playback_s_m = trace.get(i).map_or(0.0, |p| p.s_m.min(length));
            self.playback = (self.session.playback_s_m, t);
            ui.ctx().request_repaint();
        }
    }
}

/// The trace point at `s_m` along the race (a run always has its start point).
pub(super) fn sample_trace(r: &Results, s_m: f64) -> crate::sim::TracePoint {
    let i = r
        .lap_trace
        .partition_point(|p| p.s_m < s_m)
        .min(r.lap_trace.len().saturating_sub(1));
    r.lap_trace[i]
}
