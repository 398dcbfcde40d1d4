//! The sheet's speed profile: the planned speed by lap distance over the action
//! bands, with the instruction numbers above the curve.

use super::*;

/// The speed plot's action bands: (from, to, action) per run of the lap's plan,
/// up to where the trace ends (`end_m`).
pub(super) fn action_bands(
    lap_z: &[Action],
    segment_m: f64,
    end_m: f64,
) -> Vec<(f64, f64, Action)> {
    let mut bands: Vec<(f64, f64, Action)> = Vec::new();
    for (k, &a) in lap_z.iter().enumerate() {
        let s0 = k as f64 * segment_m;
        if s0 >= end_m {
            continue;
        }
        let s1 = (s0 + segment_m).min(end_m);
        match bands.last_mut() {
            Some(b) if b.2 == a => b.1 = s1,
            _ => bands.push((s0, s1, a)),
        }
    }
    bands
}

pub(super) fn speed_ui(ui: &mut egui::Ui, st: &mut Sheet, height: f32) {
    let speed: Vec<[f64; 2]> = st
        .trace
        .iter()
        .map(|p| [p.s_m, mps_to_kmh(p.speed_mps)])
        .collect();
    let text = ui.visuals().text_color();
    st.layout.texts.push((text, PAPER));
    let l = &mut st.layout;
    let x_label = ink(l, "distance from the lap line (m)", 20.0, text, PAPER);
    let y_label = ink(l, "speed (km/h)", 20.0, text, PAPER);
    // The instruction numbers sit in rows above the fastest point of the curve,
    // never on it.
    let top_kmh = speed.iter().map(|p| p[1]).fold(30.0, f64::max);
    let row_kmh = 0.09 * top_kmh;
    let number_y = move |row: usize| top_kmh + 0.6 * row_kmh + row_kmh * row as f64;
    Plot::new("briefing-speed")
        .height(height)
        .x_axis_label(x_label)
        .y_axis_label(y_label)
        .include_y(0.0)
        .include_y(number_y(2) + 0.6 * row_kmh)
        .show_grid(true)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |p| {
            for &(a, b, action) in &st.bands {
                let band = PlotPoints::from(vec![[a, 1.0], [b, 1.0]]);
                p.line(
                    Line::new(action.verb(), band)
                        .color(action_color(action))
                        .width(12.0),
                );
            }
            // Numbers closer than this along the axis step down a row, m.
            let crowded_m = 0.025 * st.trace.last().map_or(1.0, |t| t.s_m);
            let mut last: Option<(f64, usize)> = None;
            for (k, ins) in st.instructions.iter().enumerate() {
                p.vline(
                    VLine::new("instruction", ins.from_m)
                        .color(Color32::from_gray(120))
                        .width(1.0),
                );
                let row = match last {
                    Some((x, r)) if ins.from_m - x < crowded_m => (r + 1) % 3,
                    _ => 0,
                };
                last = Some((ins.from_m, row));
                p.text(Text::new(
                    "number",
                    PlotPoint::new(ins.from_m + 12.0, number_y(row)),
                    RichText::new((k + 1).to_string()).size(18.0).color(INK),
                ));
            }
            p.line(
                Line::new("speed", PlotPoints::from(speed))
                    .color(INK)
                    .width(3.0),
            );
        });
    l.texts.push((INK, PAPER));
}
