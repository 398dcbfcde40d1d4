//! The braking-torque editor: the torque function's nodes over the generator's
//! efficiency map, dragged with the mouse or typed, with the braking run's points.

use egui::{Color32, RichText, Ui};
use egui_plot::{Legend, Line, Plot, PlotPoints, Points};

use super::BRAKE;
use super::efficiency::{COLOUR_BAR_W, MapRange, colour_bar, loss_lines, map_heatmap};
use crate::model::Machine;
use crate::model::scenario::{BRAKE_NODE_STEP_KMH, BRAKE_NODES, brake_node_speeds_kmh};
use crate::session::live::BrakingOptimum;
use crate::session::state::{Results, Settings};
use crate::units::{kmh_to_mps, mps_to_kmh};

/// The braking-torque editor over the generator map, with the vehicle's braking
/// optimum as a ghost curve: returns true when "use the optimum" was clicked.
pub fn braking_ui(
    ui: &mut Ui,
    s: &mut Settings,
    r: &Results,
    optimum: Option<&BrakingOptimum>,
    dragging: &mut Option<usize>,
    transform: &mut Option<egui_plot::PlotTransform>,
) -> bool {
    let (use_optimum, ghost) = summary_ui(ui, r, optimum);
    plot_ui(ui, s, r, ghost, dragging, transform);
    values_ui(ui, s);
    use_optimum
}

/// The braking run's figures and the optimum's line; returns whether "use the
/// optimum" was clicked and the optimum worth drawing (more than 1 J better).
fn summary_ui<'o>(
    ui: &mut Ui,
    r: &Results,
    optimum: Option<&'o BrakingOptimum>,
) -> (bool, Option<&'o BrakingOptimum>) {
    let mut use_optimum = false;
    let computed = optimum.is_some();
    let b = &r.braking;
    ui.horizontal(|ui| {
        ui.label(RichText::new(format!("Recovered {:.0} J", b.recovered_energy_j)).strong());
        ui.label(format!(
            "· efficiency {:.1} %",
            100.0 * b.recovery_efficiency
        ));
        ui.label(format!("· distance {:.2} m", b.braking_distance_m));
        ui.label(format!("· time {:.2} s", b.braking_time_s));
        ui.label("(30 to 3 km/h; drag the points or type values)");
    });
    // An optimum within a joule of the function in use is not worth a ghost.
    let optimum = optimum.filter(|o| o.recovered_energy_j > b.recovered_energy_j + 1.0);
    let is_optimal = optimum.is_none();
    ui.horizontal(|ui| match optimum {
        Some(o) => {
            let gain_j = o.recovered_energy_j - b.recovered_energy_j;
            ui.label(format!(
                "Optimum for this vehicle (dashed): {:.0} J ({gain_j:+.0} J)",
                o.recovered_energy_j
            ));
            use_optimum = ui.button("Use the optimum").clicked();
        }
        None if is_optimal && computed => {
            ui.label("The torque function is the optimum for this vehicle (within 1 J).");
        }
        None => {
            ui.label("Optimising the torque function for this vehicle…");
        }
    });
    (use_optimum, optimum)
}

/// The plot: efficiency map, loss contours, envelope, the braking run, the
/// torque function (dragged by its nodes) and the ghost optimum.
fn plot_ui(
    ui: &mut Ui,
    s: &mut Settings,
    r: &Results,
    optimum: Option<&BrakingOptimum>,
    dragging: &mut Option<usize>,
    transform: &mut Option<egui_plot::PlotTransform>,
) {
    let sc = &r.scenario;
    let rw = sc.vehicle.wheel_radius_m;
    let envelope: Vec<[f64; 2]> = (0..=64)
        .map(|k| {
            let v = k as f64 * 0.5;
            [v, -sc.powertrain.max_brake_torque_nm(kmh_to_mps(v) / rw)]
        })
        .collect();
    let nodes: Vec<[f64; 2]> = brake_node_speeds_kmh()
        .iter()
        .zip(&s.torque_nm)
        .map(|(v, t)| [*v, *t])
        .collect();
    let clamped = clamped_nodes(ui, r, &nodes);
    let ops: Vec<[f64; 2]> = r
        .braking_trace
        .iter()
        .map(|p| [mps_to_kmh(p.speed_mps), p.torque_nm])
        .collect();
    // The torque function's speeds, and the generator's torques over them.
    let range = MapRange::over(r, 32.0);
    let plot_h = (ui.available_height() - 70.0).max(160.0);
    let plot = Plot::new("braking_plot")
        .height(plot_h)
        // No background and no grid: the generator map covers them (each layer
        // of pixels costs on a software rasteriser).
        .show_background(false)
        .show_grid(false)
        // Bottom left: slow and hard braking, where the torque function never is.
        .legend(Legend::default().position(egui_plot::Corner::LeftBottom))
        .x_axis_label("speed (km/h)")
        .y_axis_label("braking torque (Nm)")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .include_x(0.0)
        .include_x(range.speed_max_kmh)
        .include_y(0.0)
        .include_y(-range.torque_max_nm);
    let row = ui.horizontal(|ui| {
        let w = (ui.available_width() - COLOUR_BAR_W).max(200.0);
        let out = ui
            .allocate_ui(egui::vec2(w, plot_h), |ui| {
                plot.show(ui, |p| {
                    braking_items(p, sc, range, &envelope, &ops, &nodes, &clamped, optimum);
                    let resp = p.response().clone();
                    let pointer = p.pointer_coordinate();
                    (resp, pointer)
                })
            })
            .inner;
        colour_bar(ui, "braking_bar", plot_h);
        out
    });
    let out = row.inner;
    *transform = Some(out.transform);
    let (resp, pointer) = out.inner;
    drag_nodes(&resp, pointer, &nodes, s, dragging);
}

/// What the braking plot draws: the generator map with its loss lines and
/// envelope, the braking run's operating points, the torque function (and the
/// optimum's, dashed), and the nodes clamped to the envelope.
#[allow(clippy::too_many_arguments)]
fn braking_items(
    p: &mut egui_plot::PlotUi,
    sc: &crate::model::Scenario,
    range: MapRange,
    envelope: &[[f64; 2]],
    ops: &[[f64; 2]],
    nodes: &[[f64; 2]],
    clamped: &[[f64; 2]],
    optimum: Option<&BrakingOptimum>,
) {
    let rw = sc.vehicle.wheel_radius_m;
    let name = "generator efficiency (0-1)";
    p.add(map_heatmap(
        &sc.powertrain,
        Machine::Generator,
        rw,
        name,
        range,
    ));
    let levels_w = [25.0, 50.0, 100.0, 200.0];
    for line in loss_lines(&sc.powertrain, Machine::Generator, &levels_w, rw, range) {
        p.line(line);
    }
    p.line(
        Line::new("envelope", PlotPoints::from(envelope.to_vec()))
            .color(Color32::BLACK)
            .width(2.0),
    );
    p.points(
        Points::new("braking run", PlotPoints::from(ops.to_vec()))
            .color(Color32::from_rgb(255, 200, 40))
            .radius(2.0),
    );
    p.line(
        Line::new("torque function", PlotPoints::from(nodes.to_vec()))
            .color(BRAKE)
            .width(2.0),
    );
    if let Some(o) = optimum {
        let ghost: Vec<[f64; 2]> = brake_node_speeds_kmh()
            .iter()
            .zip(&o.torque_nm)
            .map(|(v, t)| [*v, *t])
            .collect();
        p.line(
            Line::new("optimum", PlotPoints::from(ghost))
                .color(Color32::from_gray(250))
                .style(egui_plot::LineStyle::dashed_loose())
                .width(2.0),
        );
    }
    p.points(
        Points::new("torque function", PlotPoints::from(nodes.to_vec()))
            .color(BRAKE)
            .radius(5.0),
    );
    if !clamped.is_empty() {
        p.points(
            Points::new(
                "clamped to the envelope",
                PlotPoints::from(clamped.to_vec()),
            )
            .color(BRAKE)
            .filled(false)
            .radius(6.0),
        );
    }
}

/// The 13 node torques as typed values, one column per node.
fn values_ui(ui: &mut Ui, s: &mut Settings) {
    // One column per node: speed above, torque below (never wraps).
    egui::Grid::new("torque_values")
        .spacing(egui::vec2(4.0, 2.0))
        .show(ui, |ui| {
            ui.label("km/h");
            let speeds: Vec<egui::Id> = (0..BRAKE_NODES)
                .map(|i| {
                    ui.label(format!("{:.1}", i as f64 * BRAKE_NODE_STEP_KMH))
                        .id
                })
                .collect();
            ui.end_row();
            ui.label("Nm");
            for (i, id) in speeds.into_iter().enumerate() {
                ui.add(
                    egui::DragValue::new(&mut s.torque_nm[i])
                        .range(-45.0..=0.0)
                        .speed(0.1)
                        .fixed_decimals(1),
                )
                .labelled_by(id);
            }
            ui.end_row();
        });
}

/// Where the nodes outside the envelope act (clamped to it), said in a note.
fn clamped_nodes(ui: &mut Ui, r: &Results, nodes: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let sc = &r.scenario;
    let rw = sc.vehicle.wheel_radius_m;
    let clamped: Vec<[f64; 2]> = nodes
        .iter()
        .filter_map(|&[v, t]| {
            let limit = -sc.powertrain.max_brake_torque_nm(kmh_to_mps(v) / rw);
            (t < limit - 1e-9).then_some([v, limit])
        })
        .collect();
    if !clamped.is_empty() {
        let at: Vec<String> = clamped
            .iter()
            .map(|[v, t]| format!("{v:.1} km/h acts at {t:.1} Nm"))
            .collect();
        ui.colored_label(
            Color32::from_rgb(235, 170, 40),
            format!("Beyond the envelope, clamped (hollow): {}", at.join(", ")),
        );
    }
    clamped
}

/// Drag a node: the nearest within reach when the drag starts, then follow the
/// pointer (within 0…−45 Nm).
fn drag_nodes(
    resp: &egui::Response,
    pointer: Option<egui_plot::PlotPoint>,
    nodes: &[[f64; 2]],
    s: &mut Settings,
    dragging: &mut Option<usize>,
) {
    if resp.drag_started()
        && let Some(pt) = pointer
    {
        *dragging = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (i, ((n[0] - pt.x) / 32.0).hypot((n[1] - pt.y) / 45.0)))
            .filter(|(_, d)| *d < 0.06)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
    }
    if resp.dragged()
        && let (Some(i), Some(pt)) = (*dragging, pointer)
    {
        s.torque_nm[i] = pt.y.clamp(-45.0, 0.0);
    }
    if resp.drag_stopped() {
        *dragging = None;
    }
}
