//! The trade-off: the DP optimum's race energy against the lap-time limit (or
//! the mass, or the resistance ratio) around the scenario on screen, the current
//! value marked; a click on the curve sets the value.

use crate::app::colour_grid::OnBackdrop;
use egui::{Color32, Ui};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};

use crate::opt::whatif::Param;
use crate::session::Session;

/// The settings a trade-off can sweep.
const PARAMS: [Param; 3] = [Param::LapTimeS, Param::MassKg, Param::ResistanceRatio];

/// The Trade-off tab; a click on the curve sets the swept setting to the value
/// under the pointer.
pub fn trade_off_ui(ui: &mut Ui, session: &mut Session) {
    ui.horizontal(|ui| {
        ui.label("energy at the optimum against");
        for p in PARAMS {
            ui.selectable_value(&mut session.settings.trade_off_param, p, p.axis_label());
        }
    });
    let param = session.settings.trade_off_param;
    session.trade_off_shown(param);
    let Some((t, stale)) = session.trade_off() else {
        ui.label("solving the DP at nine values around the one on screen…");
        return;
    };
    let t = t.clone();
    if t.param != param || stale {
        ui.colored_label(
            Color32::from_rgb(235, 170, 40),
            "out of date: the curve is for the scenario before the last edit (it is being solved again)",
        );
    } else {
        ui.label("the DP optimum at each value (legal points filled, a broken rule hollow); click to set the value");
    }
    let current = current_value(session, param);
    let legal: Vec<[f64; 2]> = t
        .points
        .iter()
        .filter(|p| p.feasible)
        .map(|p| [p.value, p.energy_j])
        .collect();
    let broken: Vec<[f64; 2]> = t
        .points
        .iter()
        .filter(|p| !p.feasible)
        .map(|p| [p.value, p.energy_j])
        .collect();
    let energy_axis = if session.settings.energy_in_wh {
        "race energy at the optimum (Wh)"
    } else {
        "race energy at the optimum (J)"
    };
    let scale = if session.settings.energy_in_wh {
        1.0 / 3600.0
    } else {
        1.0
    };
    let scaled = |v: &[[f64; 2]]| v.iter().map(|p| [p[0], p[1] * scale]).collect::<Vec<_>>();
    let out = Plot::new("trade_off")
        .height((ui.available_height() - 10.0).max(160.0))
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label(param.axis_label())
        .y_axis_label(energy_axis)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_on_backdrop(ui, |p| {
            p.line(Line::new("optimum", PlotPoints::from(scaled(&legal))).width(2.0));
            p.points(
                Points::new("legal", PlotPoints::from(scaled(&legal)))
                    .radius(4.0)
                    .filled(true),
            );
            p.points(
                Points::new("breaks a rule", PlotPoints::from(scaled(&broken)))
                    .radius(4.0)
                    .filled(false)
                    .color(Color32::from_rgb(220, 60, 60)),
            );
            p.vline(VLine::new("on screen", current).color(Color32::from_gray(200)));
            p.pointer_coordinate()
        });
    if out.response.clicked()
        && let Some(at) = out.inner
    {
        set_value(session, param, at.x);
    }
}

fn current_value(session: &Session, param: Param) -> f64 {
    let s = &session.settings;
    match param {
        Param::LapTimeS => s.lap_time_limit_s,
        Param::MassKg => s.mass_kg,
        _ => s.resistance_ratio,
    }
}

/// Sets the swept setting (rounded as the sweep rounds it); the session takes
/// it as an edit.
pub fn set_value(session: &mut Session, param: Param, value: f64) {
    let s = &mut session.settings;
    match param {
        Param::LapTimeS => s.lap_time_limit_s = value.round().clamp(1.0, 3600.0),
        Param::MassKg => s.mass_kg = ((value * 10.0).round() / 10.0).clamp(1.0, 1000.0),
        _ => s.resistance_ratio = ((value * 100.0).round() / 100.0).clamp(0.0, 5.0),
    }
    session.settings_edited();
}
