//! The Strategy tab: speed and cumulative energy along the lap with the
//! drive / coast / brake band (the paper's Figures 13–14), the pinned baseline's
//! speed and energy dashed, and the briefing export.

use egui::{Color32, Ui};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints};

use super::{BRAKE, COAST, DRIVE};
use crate::model::Mode;
use crate::session::baseline::Baseline;
use crate::session::state::Results;

/// The baseline's lines.
const BASELINE: Color32 = Color32::from_rgb(120, 190, 255);
use crate::units::mps_to_kmh;

/// Speed and cumulative energy along the lap with the drive/coast/brake band
/// (the paper's Figures 13–14).
pub fn strategy_ui(ui: &mut Ui, r: &Results, baseline: Option<&Baseline>) -> bool {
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
        .legend(Legend::default())
        .x_axis_label("distance (m)")
        .y_axis_label("cumulative energy (kJ)")
        .show(ui, |p| {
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
    export
}
