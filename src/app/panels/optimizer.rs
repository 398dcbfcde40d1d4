//! The Optimizer tab: start the braking GA, the strategy GA or the DP, follow its
//! progress, cancel it.

use egui::Ui;
use egui_plot::{Line, Plot, PlotPoints};

use crate::session::worker::{Job, JobKind};

/// The optimiser: start, progress, cancel, apply.
pub fn optimizer_ui(ui: &mut Ui, job: &mut Option<Job>, message: &str) -> Option<JobKind> {
    let mut start = None;
    ui.horizontal(|ui| {
        let running = job.as_ref().is_some_and(|j| !j.finished);
        for kind in [JobKind::BrakingGa, JobKind::StrategyGa, JobKind::StrategyDp] {
            if ui
                .add_enabled(!running, egui::Button::new(format!("Run {}", kind.label())))
                .clicked()
            {
                start = Some(kind);
            }
        }
        if running
            && ui.button("Cancel").clicked()
            && let Some(j) = job.as_ref()
        {
            j.cancel();
        }
    });
    if let Some(j) = job.as_ref() {
        let last = j.history.last().copied();
        ui.label(format!(
            "{}: {} · generation {} · best {} · {} evaluations",
            j.kind.label(),
            if j.finished { "finished" } else { "running" },
            last.map_or(0, |l| l.0),
            last.map_or("-".into(), |l| if l.1.is_finite() {
                format!("{:.1}", l.1)
            } else {
                "-".into()
            }),
            j.evaluations
        ));
        let pts: Vec<[f64; 2]> = j
            .history
            .iter()
            .filter(|h| h.1.is_finite())
            .map(|h| [h.0 as f64, h.1])
            .collect();
        Plot::new("convergence")
            .height((ui.available_height() - 40.0).max(120.0))
            .x_axis_label("generation")
            .y_axis_label(if j.kind == JobKind::BrakingGa {
                "recovered energy (J)"
            } else {
                "lap cost (J)"
            })
            .show(ui, |p| {
                p.line(Line::new("best", PlotPoints::from(pts)).width(2.0));
            });
    } else {
        ui.label("Runs on a background thread; the results are applied to the scenario when done.");
    }
    if !message.is_empty() {
        ui.label(message);
    }
    start
}
