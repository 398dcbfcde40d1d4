//! The lap (or race) result: what it is (the optimum of the scenario on screen, out
//! of date while the optimum is computed, or the user's own strategy), its figures
//! with their difference from the pinned baseline, and the rules it breaks.

use egui::{Color32, RichText, Ui};

use super::{BRAKE, DRIVE};
use crate::session::Session;
use crate::session::baseline::{Difference, km_per_kwh};
use crate::session::live::LiveState;
use crate::session::worker::JobKind;
use crate::units::mps_to_kmh;

/// Amber, for "out of date".
const PENDING: Color32 = Color32::from_rgb(235, 170, 40);

/// The result panel; acts on the session (follow, pin, clear).
pub fn lap_ui(ui: &mut Ui, session: &mut Session) {
    ui.separator();
    let r = &session.results;
    let race = r.scenario.race.laps > 1;
    ui.heading(if race { "Race result" } else { "Lap" })
        .on_hover_text(format!(
            "last re-simulation (lap + braking): {:.3} ms",
            1e3 * r.resim_s
        ));
    let mut follow = session.settings.follow_optimum;
    if ui
        .checkbox(&mut follow, "follow the optimum")
        .on_hover_text("Every edit of the scenario runs the DP and shows its optimum")
        .changed()
    {
        session.set_follow(follow);
    }
    status_ui(ui, session.live_state());
    let shown = session.panel_figures();
    figures_ui(ui, session, &shown);
    let r = &session.results;
    let rules = if race || !r.scenario.race.stops_m.is_empty() {
        "race rules"
    } else {
        "lap rules"
    };
    if shown.stale {
        ui.colored_label(
            PENDING,
            format!("the last legal result: it meets the {rules}"),
        );
    } else if shown.legal {
        ui.colored_label(DRIVE, format!("meets the {rules}"));
    } else {
        ui.colored_label(BRAKE, format!("violates the {rules}:"));
        for v in &shown.violations {
            ui.colored_label(BRAKE, format!("• {v}"));
        }
    }
    drivability_ui(ui, session);
    ui.horizontal(|ui| {
        if ui
            .button("Pin as baseline")
            .on_hover_text("Keep this scenario and result; later results show their difference")
            .clicked()
        {
            session.pin_baseline();
        }
        if session.baseline.is_some() && ui.button("Clear baseline").clicked() {
            session.baseline = None;
        }
    });
    regen_ui(ui, session);
    if let Some(b) = &session.baseline {
        ui.small(format!(
            "baseline: {}{}",
            b.label,
            if b.optimal { "" } else { " (not an optimum)" }
        ));
    }
}

/// One line saying what the figures below are.
fn status_ui(ui: &mut Ui, state: &LiveState) {
    match state {
        LiveState::Off => ui.label("your strategy, re-simulated (not optimised)"),
        LiveState::Pending => ui.colored_label(
            PENDING,
            "optimising for the edit… (out of date: the last legal result, before the edit)",
        ),
        LiveState::Optimal { solve_s } => ui
            .colored_label(DRIVE, "the DP optimum of this scenario")
            .on_hover_text(format!("found in {:.0} ms", 1e3 * solve_s)),
        LiveState::Infeasible => ui.colored_label(
            BRAKE,
            "no strategy meets the rules here (raise the lap-time limit): the last strategy shown",
        ),
        LiveState::Failed(e) => ui.colored_label(BRAKE, format!("the optimiser failed: {e}")),
        LiveState::Replaced => {
            ui.label("an applied result (not the DP optimum); edit to re-optimise")
        }
    };
}

/// The figures, with the difference from the baseline beside each when pinned.
fn figures_ui(ui: &mut Ui, session: &Session, shown: &crate::session::figures::PanelFigures) {
    let diff = if shown.stale {
        None
    } else {
        session.difference()
    };
    egui::Grid::new("lap")
        .num_columns(3)
        .max_col_width(value_column_px(ui))
        .show(ui, |ui| {
            energy_rows_ui(ui, session, shown, diff.as_ref());
            time_rows_ui(ui, shown, diff.as_ref());
        });
}

/// A figure, grey while it is the last legal result rather than the edit's.
fn value(text: String, stale: bool) -> RichText {
    if stale {
        RichText::new(text).color(Color32::GRAY)
    } else {
        RichText::new(text)
    }
}

/// The difference from the pinned baseline, if any.
fn delta(ui: &mut Ui, d: Option<String>) {
    ui.label(RichText::new(d.unwrap_or_default()).color(Color32::LIGHT_BLUE));
}

/// The energy rows: race (or net) energy, per lap, efficiency, drive and recovered.
fn energy_rows_ui(
    ui: &mut Ui,
    session: &Session,
    shown: &crate::session::figures::PanelFigures,
    diff: Option<&Difference>,
) {
    let (lap, laps, stale) = (&shown.lap, shown.laps, shown.stale);
    ui.label(if laps > 1 {
        "Race energy"
    } else {
        "Net energy"
    });
    ui.label(value(session.settings.energy(lap.energy_j), stale).strong());
    delta(
        ui,
        diff.and_then(|d| {
            d.race_energy_j
                .map(|j| format!("{j:+.0} J ({:+.2} %)", d.energy_pct))
        }),
    );
    ui.end_row();
    if let Some(shapes) = diff.and_then(|d| d.shapes.clone()) {
        ui.label("Baseline");
        ui.label(RichText::new(format!("{shapes}: compared per lap")).color(Color32::LIGHT_BLUE));
        ui.end_row();
    }
    if laps > 1 || diff.is_some_and(|d| d.shapes.is_some()) {
        ui.label("Per lap");
        ui.label(value(
            session.settings.energy(lap.energy_j / laps as f64),
            stale,
        ));
        delta(
            ui,
            diff.map(|d| {
                if d.shapes.is_some() {
                    format!("{:+.0} J ({:+.2} %)", d.lap_energy_j, d.energy_pct)
                } else {
                    format!("{:+.0} J", d.lap_energy_j)
                }
            }),
        );
        ui.end_row();
    }
    ui.label("Efficiency");
    ui.label(value(
        format!("{:.0} km/kWh", km_per_kwh(lap.distance_m, lap.energy_j)),
        stale,
    ));
    delta(ui, diff.map(|d| format!("{:+.1} km/kWh", d.km_per_kwh)));
    ui.end_row();
    ui.label("Drive / recovered");
    ui.label(value(
        format!(
            "{} / {}",
            session.settings.energy(lap.drive_energy_j),
            session.settings.energy(lap.recovered_energy_j)
        ),
        stale,
    ));
    ui.end_row();
}

/// The time rows: race (or lap) time, stops, distance, where the braking starts.
fn time_rows_ui(
    ui: &mut Ui,
    shown: &crate::session::figures::PanelFigures,
    diff: Option<&Difference>,
) {
    let (lap, laps, stale) = (&shown.lap, shown.laps, shown.stale);
    ui.label(if laps > 1 { "Race time" } else { "Lap time" });
    ui.label(value(
        format!(
            "{:.1} s (limit {:.0} s)",
            lap.lap_time_s, shown.time_limit_s
        ),
        stale,
    ));
    delta(
        ui,
        diff.and_then(|d| d.time_s.map(|t| format!("{t:+.1} s"))),
    );
    ui.end_row();
    if shown.stops_per_lap > 0 {
        ui.label("Stops made");
        ui.label(value(
            format!("{} of {}", lap.stops_made, laps * shown.stops_per_lap),
            stale,
        ));
        ui.end_row();
    }
    ui.label("Distance");
    ui.label(value(format!("{:.1} m", lap.distance_m), stale));
    ui.end_row();
    if let (Some(bs), Some(bv)) = (lap.brake_start_m, lap.brake_start_speed_mps) {
        ui.label("Braking from");
        ui.label(value(
            format!("{bs:.0} m at {:.1} km/h", mps_to_kmh(bv)),
            stale,
        ));
        ui.end_row();
    }
}

/// How drivable the plan is, and what drivability costs against the unconstrained
/// optimum.
fn drivability_ui(ui: &mut Ui, session: &Session) {
    let d = &session.results.drivability;
    let pulses = d.pulses_range();
    egui::Grid::new("drivability")
        .num_columns(2)
        .max_col_width(value_column_px(ui))
        .show(ui, |ui| {
            ui.label("Time margin");
            let margin = format!(
                "{:.1} s under the limit ({:.1} s asked)",
                d.margin_s, d.required_margin_s
            );
            if d.margin_kept() {
                ui.label(margin);
            } else {
                ui.colored_label(PENDING, margin);
            }
            ui.end_row();
            ui.label("Actions");
            ui.label(format!(
                "{} · {pulses} pulses a lap · shortest {}",
                d.actions,
                d.shortest_free_run_m
                    .map_or("-".into(), |m| format!("{m:.0} m"))
            ));
            ui.end_row();
            if let Some(p) = session.price() {
                ui.label("Price of drivability");
                ui.label(format!("{:+.0} J ({:+.2} %)", p.extra_j, p.extra_percent))
                    .on_hover_text(format!(
                        "against the unconstrained DP optimum: {:.0} J in {:.1} s",
                        p.unconstrained_j, p.unconstrained_time_s
                    ));
                ui.end_row();
            }
        });
    if !d.is_drivable() {
        ui.colored_label(
            PENDING,
            format!("not drivable as asked: {}", d.faults().join("; ")),
        );
    }
}

/// Regen on/off in one click: both optimised, and the regen strategy driven with
/// friction brakes, side by side.
fn regen_ui(ui: &mut Ui, session: &mut Session) {
    let idle = session.job.as_ref().is_none_or(|j| j.finished);
    if ui
        .add_enabled(idle, egui::Button::new("Compare regen on/off"))
        .on_hover_text("Optimise with and without regenerative braking, and drive the regen optimum with friction brakes")
        .clicked()
    {
        session.start_job(JobKind::RegenComparison);
    }
    let Some(c) = session.regen_comparison() else {
        return;
    };
    let c = c.clone();
    let base = &c.regen_optimum;
    egui::Grid::new("regen").num_columns(3).show(ui, |ui| {
        for (name, row) in [
            ("regen, its optimum", &c.regen_optimum),
            ("friction, its optimum", &c.friction_optimum),
            ("regen strategy, friction", &c.regen_strategy_friction),
        ] {
            ui.label(name);
            ui.label(format!("{:.0} J", row.energy_j));
            ui.label(
                RichText::new(if std::ptr::eq(row, base) {
                    "the reference".to_string()
                } else {
                    format!(
                        "{:+.0} J ({:+.1} %)",
                        row.energy_j - base.energy_j,
                        row.pct_of(base)
                    )
                })
                .color(Color32::LIGHT_BLUE),
            );
            ui.end_row();
        }
    });
    for (name, row) in [
        ("regen, its optimum", &c.regen_optimum),
        ("friction, its optimum", &c.friction_optimum),
        ("regen strategy, friction", &c.regen_strategy_friction),
    ] {
        for b in &row.broken {
            ui.colored_label(BRAKE, format!("{name} breaks a rule: {b}"));
        }
    }
}

/// The widest a value column of the panel's grids may be before its text wraps:
/// the panel's width less its names' column, so that a longer figure (a race's
/// margin, its pulses) wraps instead of widening the panel under the pointer.
fn value_column_px(ui: &Ui) -> f32 {
    (ui.available_width() - 120.0).max(120.0)
}
