//! The efficiency maps: motor and generator efficiency over speed and torque, loss
//! contours and the envelope, with the lap's operating points on top.

use egui::{Color32, Ui};
use egui_plot::{Legend, Line, Plot, PlotPoint, PlotPoints, Points};

use super::mode_color;
use crate::app::colour_grid::{Cells, ColourGrid};
use crate::model::{Machine, Mode, Powertrain};
use crate::session::state::Results;
use crate::units::{kmh_to_mps, mps_to_kmh, radps_to_rpm};

/// The plotted speed range, km/h, and torque range, Nm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct MapRange {
    pub speed_max_kmh: f64,
    pub torque_max_nm: f64,
}

/// The least speed range plotted, km/h (the braking-torque function's 0–30 km/h
/// with a margin).
const SPEED_MIN_RANGE_KMH: f64 = 32.0;

impl MapRange {
    /// The lap's speeds (at least 0–32 km/h) and the envelope's largest torque
    /// over them: for the SZEmission 0–32 km/h × 0–45 Nm.
    pub fn of(r: &Results) -> Self {
        let top_kmh = r
            .lap_trace
            .iter()
            .map(|p| mps_to_kmh(p.speed_mps))
            .fold(0.0, f64::max);
        Self::over(r, SPEED_MIN_RANGE_KMH.max((1.06 * top_kmh).ceil()))
    }

    /// Speeds 0…`speed_max_kmh` and the envelope's largest torque over them.
    pub fn over(r: &Results, speed_max_kmh: f64) -> Self {
        let sc = &r.scenario;
        let torque_max_nm = (0..=64)
            .map(|k| {
                let w = kmh_to_mps(speed_max_kmh * k as f64 / 64.0) / sc.vehicle.wheel_radius_m;
                sc.powertrain
                    .max_drive_torque_nm(w)
                    .max(sc.powertrain.max_brake_torque_nm(w))
            })
            .fold(0.0, f64::max)
            .max(1.0);
        Self {
            speed_max_kmh,
            torque_max_nm,
        }
    }
}

/// An efficiency (0–1) as the maps and colour bars colour it.
pub(super) fn efficiency_colour(efficiency: f64) -> Color32 {
    super::color(crate::palette::efficiency_srgb(efficiency))
}

/// A machine's efficiency as a colour grid over the range (drawn with negative
/// torques for the generator), named `name` in the legend; coloured on the bar's
/// fixed 0–1 scale.
pub(super) fn map_heatmap(
    pt: &Powertrain,
    machine: Machine,
    wheel_radius_m: f64,
    name: &str,
    range: MapRange,
) -> ColourGrid {
    let MapRange {
        speed_max_kmh,
        torque_max_nm,
    } = range;
    let (cols, rows) = (64, 45);
    let speeds_radps: Vec<f64> = (0..cols)
        .map(|i| kmh_to_mps(speed_max_kmh * (i as f64 + 0.5) / cols as f64) / wheel_radius_m)
        .collect();
    // The grid's rows run from the bottom of the plot: the smallest drive torque
    // first, the largest braking torque (the most negative) first.
    let mut torques_nm: Vec<f64> = (0..rows)
        .map(|j| torque_max_nm * (j as f64 + 0.5) / rows as f64)
        .collect();
    let generator = machine == Machine::Generator;
    if generator {
        torques_nm.reverse();
    }
    let grid = pt.efficiency_grid(machine, &speeds_radps, &torques_nm);
    let (bottom, top) = if generator {
        (-torque_max_nm, 0.0)
    } else {
        (0.0, torque_max_nm)
    };
    ColourGrid::new(
        name,
        Cells::new(grid.into_iter().map(efficiency_colour).collect(), cols),
        PlotPoint::new(0.0, bottom),
        PlotPoint::new(speed_max_kmh, top),
    )
}

/// Lines of equal loss at `levels_w`, in km/h and signed Nm.
pub(super) fn loss_lines(
    pt: &Powertrain,
    machine: Machine,
    levels_w: &[f64],
    wheel_radius_m: f64,
    range: MapRange,
) -> Vec<Line<'static>> {
    let sign = if machine == Machine::Generator {
        -1.0
    } else {
        1.0
    };
    let speeds_radps: Vec<f64> = (0..=64)
        .map(|k| kmh_to_mps(range.speed_max_kmh * k as f64 / 64.0) / wheel_radius_m)
        .collect();
    // One legend entry for all levels (egui_plot groups items by name).
    let name = match levels_w {
        [] => String::new(),
        [one] => format!("loss {one:.0} W"),
        [first, .., last] => format!("loss {first:.0}–{last:.0} W"),
    };
    levels_w
        .iter()
        .map(|&level| {
            let c: Vec<[f64; 2]> = pt
                .loss_contour(machine, level, &speeds_radps, range.torque_max_nm)
                .into_iter()
                .map(|(w, m)| [mps_to_kmh(w * wheel_radius_m), sign * m])
                .collect();
            Line::new(name.clone(), PlotPoints::from(c))
                .color(Color32::from_gray(230))
                .width(1.0)
        })
        .collect()
}

/// One machine's map with its envelope and the lap's operating points.
fn map_plot(ui: &mut Ui, id: &str, r: &Results, machine: Machine, height: f32) {
    let sc = &r.scenario;
    let rw = sc.vehicle.wheel_radius_m;
    let generator = machine == Machine::Generator;
    let sign = if generator { -1.0 } else { 1.0 };
    let range = MapRange::of(r);
    let env: Vec<[f64; 2]> = (0..=64)
        .map(|k| {
            let v = range.speed_max_kmh * k as f64 / 64.0;
            let w = kmh_to_mps(v) / rw;
            let max_nm = if generator {
                sc.powertrain.max_brake_torque_nm(w)
            } else {
                sc.powertrain.max_drive_torque_nm(w)
            };
            [v, sign * max_nm]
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
    // No background and no grid: the map covers them (a software rasteriser
    // pays for each layer of pixels).
    Plot::new(id)
        .height(height)
        .show_background(false)
        .show_grid(false)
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
        .include_x(range.speed_max_kmh)
        .include_y(0.0)
        .include_y(sign * range.torque_max_nm)
        .show(ui, |p| {
            let name = if generator {
                "generator efficiency"
            } else {
                "motor efficiency"
            };
            p.add(map_heatmap(&sc.powertrain, machine, rw, name, range));
            for line in loss_lines(&sc.powertrain, machine, &[50.0, 100.0, 200.0], rw, range) {
                p.line(line);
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
    let count = |m: Mode| r.lap_trace.iter().filter(|p| p.mode == m).count();
    ui.label(format!(
        "Colour: efficiency (the bar beside each map). Operating points of the lap: {} in motor mode, {} in generator mode",
        count(Mode::Motor),
        count(Mode::Generator)
    ));
    ui.columns(2, |c| {
        for (ui, (id, machine)) in c.iter_mut().zip([
            ("motor_map", Machine::Motor),
            ("generator_map", Machine::Generator),
        ]) {
            ui.horizontal(|ui| {
                let w = (ui.available_width() - COLOUR_BAR_W).max(100.0);
                ui.allocate_ui(egui::vec2(w, h), |ui| map_plot(ui, id, r, machine, h));
                colour_bar(ui, &format!("{id}_bar"), h);
            });
        }
    });
}

/// Width of a colour bar with its numbers, px.
pub(super) const COLOUR_BAR_W: f32 = 78.0;

/// The efficiency colour scale, 0 to 1, numbered: the maps' own colours (a
/// one-column grid of the values themselves).
pub(super) fn colour_bar(ui: &mut Ui, id: &str, height: f32) {
    let rows = 50;
    let colours: Vec<Color32> = (0..rows)
        .map(|j| efficiency_colour((j as f64 + 0.5) / rows as f64))
        .collect();
    Plot::new(id)
        .width(COLOUR_BAR_W - 8.0)
        .height(height)
        .show_background(false)
        .show_grid(false)
        .show_x(false)
        .show_y(false)
        .x_axis_formatter(|_, _| String::new())
        .y_axis_label("efficiency")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_y(0.0)
        .include_y(1.0)
        .show(ui, |p| {
            p.add(ColourGrid::new(
                "efficiency",
                Cells::new(colours, 1),
                PlotPoint::new(0.0, 0.0),
                PlotPoint::new(1.0, 1.0),
            ));
        });
}
