//! The panels, one file each: every `*_ui` function draws one part of the app from
//! the session's settings and results, and reports whether the user changed
//! something that needs a re-simulation (or asked for a job). Colours come from the
//! shared [`palette`].

mod braking;
mod efficiency;
mod lap;
mod optimizer;
pub mod race;
pub mod robustness;
mod scenario;
mod sensitivity;
mod strategy;
pub mod trade_off;

pub use braking::braking_ui;
pub use efficiency::efficiency_ui;
pub use lap::lap_ui;
pub use optimizer::optimizer_ui;
pub use robustness::robustness_ui;
pub use scenario::{scenario_ui, view_ui};
pub use sensitivity::sensitivity_ui;
pub use strategy::strategy_ui;

use crate::palette;
use egui::Color32;

pub use egui_plot::PlotTransform;

use crate::model::Mode;

pub(super) const DRIVE: Color32 = color(palette::DRIVE_SRGB);
pub(super) const COAST: Color32 = color(palette::COAST_SRGB);
pub(super) const BRAKE: Color32 = color(palette::BRAKE_SRGB);

/// A palette colour as egui's.
pub const fn color(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}

pub(super) fn mode_color(m: Mode) -> Color32 {
    match m {
        Mode::Motor => DRIVE,
        Mode::Coast => COAST,
        Mode::Generator => BRAKE,
    }
}
