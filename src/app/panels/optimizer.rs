//! The Optimizer tab: the optimisers' settings; start the braking GA, the strategy
//! GA or the DP, follow its progress, cancel it, undo what it applied; the GA's
//! gap to the DP.

use crate::app::colour_grid::OnBackdrop;
use egui::Ui;
use egui_plot::{Line, Plot, PlotPoints, Points};

use crate::opt::defaults;
use crate::opt::dp::DpSettings;
use crate::session::Session;
use crate::session::worker::{Job, JobKind};
use crate::units::mps_to_kmh;

/// The optimiser: its settings, start, progress, cancel, the GA's gap to the DP,
/// and undo of the last applied result. Returns the job to start, if any.
pub fn optimizer_ui(ui: &mut Ui, session: &mut Session) -> Option<JobKind> {
    let mut start = None;
    let mut undo = false;
    ui.horizontal(|ui| {
        let job = &session.job;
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
        if let Some(u) = session.undo()
            && ui
                .button(format!("Undo: restore {}", u.what()))
                .on_hover_text("Put back what the last applied result replaced")
                .clicked()
        {
            undo = true;
        }
    });
    if undo {
        session.undo_last_applied();
    }
    let dp = DpSettings::default();
    ui.small(format!(
        "Braking GA: population {}, {} attempts · strategy GA (speed bands, then a local \
            search): population {}, {} generations · seed {} · DP: speed grid {} m/s up to \
            {:.0} km/h",
        defaults::BRAKING_POPULATION,
        defaults::BRAKING_ATTEMPTS,
        defaults::STRATEGY_POPULATION,
        defaults::STRATEGY_GENERATIONS,
        defaults::SEED,
        dp.speed_step_mps,
        mps_to_kmh(dp.speed_max_mps)
    ));
    if let Some(g) = session.ga_gap() {
        ui.label(format!(
            "GA strategy {:.0} J against the DP optimum {:.0} J of the same scenario: {:+.0} J ({:+.2} %){}",
            g.ga_j,
            g.dp_j,
            g.ga_j - g.dp_j,
            g.pct(),
            if g.ga_j < g.dp_j {
                " (below it: the DP is optimal on its speed grid, which a finer grid moves by about 0.2 %)"
            } else {
                ""
            }
        ));
    }
    match session.job.as_ref() {
        Some(j) => progress_ui(ui, j, session.last_feasible),
        None => {
            ui.label(
                "Runs on a background thread; the results are applied to the scenario when done.",
            );
        }
    }
    if !session.message.is_empty() {
        ui.label(&session.message);
    }
    start
}

/// The job's state line and its plot: the GA's best cost per generation, or the
/// DP's search for the multiplier of the time limit.
fn progress_ui(ui: &mut Ui, j: &Job, feasible: Option<bool>) {
    // Jobs without generations say what they were and where their result is.
    let what = match j.kind {
        JobKind::RegenComparison => Some(
            "both brake modes optimised by the DP, and the regen plan driven on friction brakes: the table is in the Lap panel",
        ),
        JobKind::Sensitivity => Some("the mass and resistance sweeps: see the Sensitivity tab"),
        JobKind::Unconstrained => Some(
            "the unconstrained DP optimum, which prices the drivable plan (the Lap panel's price of drivability)",
        ),
        _ => None,
    };
    if let Some(what) = what {
        ui.label(format!(
            "last job: {} ({}) · {what}",
            j.kind.label(),
            if j.finished { "finished" } else { "running" }
        ));
        return;
    }
    let last = j.history.last().copied();
    let dp = j.kind == JobKind::StrategyDp;
    let best = match (feasible, last) {
        (Some(false), _) => "no legal strategy".to_string(),
        (_, Some((_, b))) if b.is_finite() && !dp => format!("best {b:.1}"),
        _ => String::new(),
    };
    ui.label(format!(
        "{}: {} · {} {} · {best} · {} evaluations",
        j.kind.label(),
        if j.finished { "finished" } else { "running" },
        if dp { "multiplier step" } else { "generation" },
        last.map_or(0, |l| l.0),
        j.evaluations
    ));
    if dp {
        multiplier_plot(ui, j);
        return;
    }
    let pts: Vec<[f64; 2]> = j
        .history
        .iter()
        .filter(|h| h.1.is_finite())
        .map(|h| [h.0 as f64, h.1])
        .collect();
    Plot::new("convergence")
        .height((ui.available_height() - 40.0).max(120.0))
        .x_axis_label(if dp { "multiplier step" } else { "generation" })
        .y_axis_label(match j.kind {
            JobKind::BrakingGa => "recovered energy (J)",
            JobKind::StrategyDp => "energy of the step's strategy (J)",
            _ => "lap cost (J)",
        })
        .show_on_backdrop(ui, |p| {
            p.line(Line::new("best", PlotPoints::from(pts)).width(2.0));
        });
}

/// The DP's search for the multiplier of the time limit: λ of each roll-out, in
/// the order tried (a larger λ buys time with energy).
fn multiplier_plot(ui: &mut Ui, j: &Job) {
    if let Some(&(_, l, e)) = j.multipliers.last() {
        ui.label(format!(
            "last roll-out: λ = {l:.2} J/s, {e:.0} J · the legal roll-out with the least energy is kept"
        ));
    }
    let pts: Vec<[f64; 2]> = j
        .multipliers
        .iter()
        .map(|&(k, l, _)| [k as f64, l])
        .collect();
    Plot::new("multiplier")
        .height((ui.available_height() - 40.0).max(120.0))
        .x_axis_label("roll-out")
        .y_axis_label("multiplier λ of the time limit (J/s)")
        .show_on_backdrop(ui, |p| {
            p.points(Points::new("λ tried", PlotPoints::from(pts.clone())).radius(4.0));
            p.line(Line::new("search", PlotPoints::from(pts)).width(1.0));
        });
}
