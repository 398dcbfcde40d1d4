//! The sheet's race splits: target lap time, energy, entering and end speed, stops.

use super::*;

pub(super) fn splits_ui(ui: &mut egui::Ui, st: &mut Sheet) {
    let Some((shown, splits)) = &st.race else {
        return;
    };
    let l = &mut st.layout;
    ui.label(ink(l, "Race splits: the plan lap by lap", 24.0, INK, PAPER).strong());
    l.split_headers = SPLIT_HEADERS.iter().map(|h| h.to_string()).collect();
    egui::Grid::new("briefing-splits")
        .num_columns(SPLIT_HEADERS.len())
        .spacing(vec2(18.0, 6.0))
        .striped(false)
        .show(ui, |ui| {
            for h in SPLIT_HEADERS {
                ui.label(ink(l, h, 19.0, INK, PAPER).strong().underline());
            }
            ui.end_row();
            for sp in splits.iter().take(14) {
                let cells = vec![
                    sp.lap.to_string(),
                    format!("{:.1}", sp.time_s),
                    format!("{:.0}", sp.energy_j),
                    format!("{:.1}", sp.start_speed_kmh),
                    format!("{:.1}", sp.end_speed_kmh),
                    st.stops_per_lap.to_string(),
                ];
                for c in &cells {
                    let t = ink(l, c.clone(), 19.0, INK, PAPER).monospace();
                    ui.label(if sp.lap == *shown { t.strong() } else { t });
                }
                ui.end_row();
                l.split_rows.push(cells);
            }
        });
    if splits.len() > 14 {
        ui.label(ink(
            l,
            format!("… and {} more laps", splits.len() - 14),
            19.0,
            INK,
            PAPER,
        ));
    }
}
