//! The Sensitivity tab: the mass and resistance sweeps of the braking optimum as
//! bar charts and a table.

use egui::Ui;
use egui_plot::{Bar, BarChart, Plot};

use super::{COAST, DRIVE};
use crate::opt::sensitivity::Case;
use crate::session::worker::{Job, JobKind};

/// The sensitivity sweep: bar charts and the table.
pub fn sensitivity_ui(ui: &mut Ui, cases: &[Case], job: &Option<Job>) -> bool {
    let running = job
        .as_ref()
        .is_some_and(|j| !j.finished && j.kind == JobKind::Sensitivity);
    let start = ui
        .add_enabled(
            !running && job.as_ref().is_none_or(|j| j.finished),
            egui::Button::new("Run sensitivity (mass and resistance sweeps, 3 attempts each)"),
        )
        .clicked();
    if running {
        ui.label(format!(
            "running... case {} of 11",
            job.as_ref()
                .and_then(|j| j.history.last())
                .map_or(0, |h| h.0 + 1)
        ));
    }
    if cases.is_empty() {
        ui.label("No results yet.");
        return start;
    }
    let bars = |filter: &dyn Fn(&Case) -> bool, key: &dyn Fn(&Case) -> f64| -> Vec<Bar> {
        cases
            .iter()
            .filter(|c| filter(c))
            .enumerate()
            .map(|(i, c)| Bar::new(i as f64, c.recovered_energy_j).name(format!("{:.2}", key(c))))
            .collect()
    };
    ui.columns(2, |c| {
        Plot::new("mass_bars")
            .height(160.0)
            .y_axis_label("recovered energy (J)")
            .x_axis_label("mass ratio cases")
            .show(&mut c[0], |p| {
                p.bar_chart(
                    BarChart::new(
                        "mass",
                        bars(&|c| c.resistance_ratio == 1.0, &|c| c.mass_ratio),
                    )
                    .color(DRIVE),
                );
            });
        Plot::new("res_bars")
            .height(160.0)
            .x_axis_label("resistance ratio cases")
            .show(&mut c[1], |p| {
                p.bar_chart(
                    BarChart::new(
                        "resistance",
                        bars(&|c| c.mass_ratio == 1.0, &|c| c.resistance_ratio),
                    )
                    .color(COAST),
                );
            });
    });
    egui::Grid::new("sens_table").striped(true).show(ui, |ui| {
        for h in [
            "mass ratio",
            "resistance ratio",
            "mass (kg)",
            "recovered (J)",
            "efficiency (%)",
            "distance (m)",
            "generations",
        ] {
            ui.strong(h);
        }
        ui.end_row();
        for c in cases {
            ui.label(format!("{:.2}", c.mass_ratio));
            ui.label(format!("{:.2}", c.resistance_ratio));
            ui.label(format!("{:.1}", c.mass_kg));
            ui.label(format!("{:.1}", c.recovered_energy_j));
            ui.label(format!("{:.2}", 100.0 * c.recovery_efficiency));
            ui.label(format!("{:.2}", c.braking_distance_m));
            ui.label(format!("{}", c.generations));
            ui.end_row();
        }
    });
    start
}
