//! The side panel's robustness section: the spreads a driver and the car stray
//! by, and the plan on screen as driven with them (P(on time), P(legal), the
//! energy and finish time as histograms), following every edit once it rests.

use crate::app::colour_grid::OnBackdrop;
use egui::{Color32, Ui};
use egui_plot::{Bar, BarChart, Plot, VLine};

use super::BRAKE;
use crate::session::Session;
use crate::session::robustness::{APP_RUNS, APP_SEED, Shown};
use crate::sim::robustness::Robustness;

/// Bins of each histogram.
const BINS: usize = 24;
const WORKING: Color32 = Color32::from_rgb(235, 170, 40);

pub fn robustness_ui(ui: &mut Ui, session: &mut Session) {
    ui.separator();
    let body = egui::CollapsingHeader::new("Robustness (as driven)")
        .id_salt("robustness")
        .show(ui, |ui| {
            spreads_ui(ui, session);
            let r = &session.results;
            let stale = session.panel_figures().stale;
            if stale {
                ui.colored_label(WORKING, "waiting for the optimum of the edit");
                return;
            }
            let limit_s = r.scenario.race_time_max_s();
            match session.robustness.shown(
                &r.scenario,
                &session.settings.strategy,
                session.settings.regen,
            ) {
                Shown::Refused(why) => {
                    ui.colored_label(BRAKE, why);
                }
                Shown::Working => {
                    ui.colored_label(WORKING, format!("driving the plan {APP_RUNS} times…"));
                }
                Shown::Current(x) => figures_ui(ui, x, limit_s),
            }
        });
    session.robustness.open = body.body_returned.is_some();
}

fn spreads_ui(ui: &mut Ui, session: &mut Session) {
    let sp = &mut session.robustness.spreads;
    let mut resistance_pct = 100.0 * sp.resistance_sd;
    ui.add(
        egui::Slider::new(&mut sp.switch_sd_m, 0.0..=50.0)
            .suffix(" m")
            .text("switches ±"),
    )
    .on_hover_text("Standard deviation of a switch made by the track (a marker)");
    ui.add(
        egui::Slider::new(&mut sp.speed_sd_kmh, 0.0..=5.0)
            .suffix(" km/h")
            .text("speeds ±"),
    )
    .on_hover_text("Standard deviation of a switch made by the speedometer (pulses, drive-off)");
    ui.add(
        egui::Slider::new(&mut sp.reaction_s, 0.0..=1.0)
            .suffix(" s")
            .text("reaction"),
    )
    .on_hover_text("The driver's delay at every switch by the track or the speedometer");
    ui.add(
        egui::Slider::new(&mut sp.mass_sd_kg, 0.0..=10.0)
            .suffix(" kg")
            .text("mass ±"),
    );
    if ui
        .add(
            egui::Slider::new(&mut resistance_pct, 0.0..=20.0)
                .suffix(" %")
                .text("resistance ±"),
        )
        .changed()
    {
        sp.resistance_sd = resistance_pct / 100.0;
    }
    ui.add(
        egui::Slider::new(&mut sp.wind_sd_mps, 0.0..=5.0)
            .suffix(" m/s")
            .text("wind ±"),
    )
    .on_hover_text("Standard deviation of each component (east, north) of a steady wind");
}

fn figures_ui(ui: &mut Ui, x: &Robustness, limit_s: f64) {
    ui.label(format!(
        "on time {:.0} % · legal {:.0} % of {} runs (seed {APP_SEED})",
        100.0 * x.p_on_time,
        100.0 * x.p_legal,
        x.runs
    ));
    ui.label(format!(
        "energy {:.0} J expected (5–95 %: {:.0}–{:.0}), {:.0} J as planned",
        x.energy_j.mean, x.energy_j.p5, x.energy_j.p95, x.nominal_energy_j
    ));
    ui.label(format!(
        "finish {:.1} s expected (5–95 %: {:.1}–{:.1}), limit {:.0} s",
        x.time_s.mean, x.time_s.p5, x.time_s.p95, limit_s
    ));
    for b in x.broken.iter().take(3) {
        let digits = if b.share < 0.1 { 1 } else { 0 };
        ui.colored_label(
            BRAKE,
            format!("• {} in {:.*} % of runs", b.rule, digits, 100.0 * b.share),
        );
    }
    let energies: Vec<f64> = x.driven.iter().map(|d| d.energy_j).collect();
    let times: Vec<f64> = x.driven.iter().map(|d| d.time_s).collect();
    histogram_ui(
        ui,
        "robustness_energy",
        "energy (J)",
        &energies,
        x.nominal_energy_j,
        None,
    );
    histogram_ui(
        ui,
        "robustness_time",
        "finish (s)",
        &times,
        x.nominal_time_s,
        Some(limit_s),
    );
}

/// A small histogram of `values` (share of runs, %), the plan's own value and
/// the limit, if any, marked.
fn histogram_ui(
    ui: &mut Ui,
    id: &str,
    x_label: &str,
    values: &[f64],
    planned: f64,
    limit: Option<f64>,
) {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return;
    }
    let width = ((hi - lo) / BINS as f64).max(1e-6);
    let mut counts = [0usize; BINS];
    for v in values {
        counts[(((v - lo) / width) as usize).min(BINS - 1)] += 1;
    }
    let share = 100.0 / values.len().max(1) as f64;
    let bars: Vec<Bar> = counts
        .iter()
        .enumerate()
        .map(|(i, &c)| Bar::new(lo + (i as f64 + 0.5) * width, c as f64 * share).width(width))
        .collect();
    Plot::new(id)
        .height(90.0)
        .x_axis_label(x_label)
        .y_axis_label("%")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_on_backdrop(ui, |p| {
            p.bar_chart(BarChart::new("runs", bars));
            p.vline(VLine::new("as planned", planned));
            if let Some(l) = limit {
                p.vline(VLine::new("limit", l).color(BRAKE));
            }
        });
}
