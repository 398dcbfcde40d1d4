//! The Sensitivity tab: the mass and resistance sweeps of the braking optimum and
//! of the race at the optimum, as bar charts against the ratio and a table. It
//! runs when the tab is first opened.

use crate::app::colour_grid::OnBackdrop;
use egui::Ui;
use egui_plot::{Bar, BarChart, Legend, Plot};

use super::{BRAKE, DRIVE};
use crate::opt::sensitivity::Case;
use crate::session::worker::{Job, JobKind};

/// The sensitivity sweep: bar charts of the braking recovery and of the race
/// energy at the optimum against the ratio, and the table (scrolling).
pub fn sensitivity_ui(ui: &mut Ui, cases: &[Case], job: &Option<Job>, stale: bool) -> bool {
    let running = job
        .as_ref()
        .is_some_and(|j| !j.finished && j.kind == JobKind::Sensitivity);
    let start = ui
        .add_enabled(
            !running && job.as_ref().is_none_or(|j| j.finished),
            egui::Button::new("Run sensitivity again (mass and resistance sweeps)"),
        )
        .clicked();
    if running {
        let done = job
            .as_ref()
            .and_then(|j| j.history.last())
            .map_or(0, |h| h.0);
        ui.label(format!(
            "running… braking optimum of case {} of 11, then the race at each optimum",
            (done + 1).min(11)
        ));
    }
    if cases.is_empty() {
        ui.label("No results yet.");
        return start;
    }
    if stale && !running {
        ui.colored_label(
            egui::Color32::from_rgb(235, 170, 40),
            "These cases are for an earlier scenario: run the sensitivity again.",
        );
    }
    let h = ((ui.available_height() - 60.0) * 0.45).max(120.0);
    ui.columns(2, |c| {
        ratio_bars(&mut c[0], "mass_bars", cases, true, h);
        ratio_bars(&mut c[1], "res_bars", cases, false, h);
    });
    egui::ScrollArea::vertical()
        .id_salt("sens_table_scroll")
        .show(ui, |ui| table(ui, cases));
    start
}

/// Bars against the mass (or resistance) ratio: the braking recovery, and the
/// race energy at the optimum as the difference from the reference case.
fn ratio_bars(ui: &mut Ui, id: &str, cases: &[Case], mass: bool, height: f32) {
    let of = |c: &&Case| {
        if mass {
            c.resistance_ratio == 1.0
        } else {
            c.mass_ratio == 1.0
        }
    };
    let ratio = |c: &Case| {
        if mass {
            c.mass_ratio
        } else {
            c.resistance_ratio
        }
    };
    let reference = cases
        .iter()
        .find(|c| c.mass_ratio == 1.0 && c.resistance_ratio == 1.0);
    let width = 0.035;
    let recovered: Vec<Bar> = cases
        .iter()
        .filter(of)
        .map(|c| {
            Bar::new(ratio(c) - width / 2.0, c.recovered_energy_j)
                .width(width)
                .name(format!(
                    "ratio {:.2}: {:.0} J recovered",
                    ratio(c),
                    c.recovered_energy_j
                ))
        })
        .collect();
    let race: Vec<Bar> = cases
        .iter()
        .filter(of)
        .filter_map(|c| {
            let d = c.race_energy_j? - reference?.race_energy_j?;
            Some(
                Bar::new(ratio(c) + width / 2.0, d)
                    .width(width)
                    .name(format!("ratio {:.2}: {d:+.0} J per race", ratio(c))),
            )
        })
        .collect();
    let what = if mass {
        "mass ratio"
    } else {
        "resistance ratio"
    };
    // One quantity per plot: the recovery is thousands of joules, the race's
    // difference tens to hundreds.
    let plot = |id: String, y: &str, h: f32| {
        Plot::new(id)
            .height(h)
            .legend(Legend::default())
            .x_axis_label(format!("{what} (1 = reference)"))
            .y_axis_label(y.to_string())
            .y_axis_min_width(48.0)
    };
    plot(format!("{id}_recovered"), "recovered (J)", 0.5 * height).show_on_backdrop(ui, |p| {
        p.bar_chart(BarChart::new("recovered in the braking test", recovered).color(DRIVE));
    });
    plot(
        format!("{id}_race"),
        "race energy − reference (J)",
        0.5 * height,
    )
    .show_on_backdrop(ui, |p| {
        p.bar_chart(BarChart::new("race energy at the optimum − reference", race).color(BRAKE));
    });
}

fn table(ui: &mut Ui, cases: &[Case]) {
    let reference = cases
        .iter()
        .find(|c| c.mass_ratio == 1.0 && c.resistance_ratio == 1.0)
        .and_then(|c| c.race_energy_j);
    egui::Grid::new("sens_table").striped(true).show(ui, |ui| {
        for h in [
            "mass ratio",
            "resistance ratio",
            "mass (kg)",
            "recovered (J)",
            "efficiency (%)",
            "distance (m)",
            "race energy at optimum (J)",
            "Δ race (J)",
            "race time (s)",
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
            let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("–".into(), f);
            let legal = c.race_feasible.unwrap_or(false);
            ui.label(opt(c.race_energy_j, &|e| {
                format!("{e:.0}{}", if legal { "" } else { " (breaks the rules)" })
            }));
            ui.label(opt(
                c.race_energy_j.zip(reference).map(|(e, r)| e - r),
                &|d| format!("{d:+.0}"),
            ));
            ui.label(opt(c.race_time_s, &|t| format!("{t:.1}")));
            ui.end_row();
        }
    });
}
