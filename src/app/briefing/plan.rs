//! The sheet's plan: the lap's energy and time, the drivability and robustness lines,
//! and the numbered instructions as a driver says them.

use super::*;

/// Runs of the sheet's robustness line.
pub(super) const TOLERANCE_RUNS: usize = 2000;

/// The plan's tolerance in a driver's words: how often it finishes on time and
/// legal when driven with the default spreads (`ecolap robustness`, seed 1).
pub(super) fn tolerance_line(scenario: &Scenario, brake: BrakeMode, z: &[Action]) -> String {
    use crate::sim::robustness::{Spreads, drive_plan};
    let sp = Spreads::DEFAULT;
    match drive_plan(scenario, brake, z, &sp, TOLERANCE_RUNS, 1) {
        Ok(r) => format!(
            "As driven, switches within ±{:.0} m and speeds ±{:.1} km/h: on time {:.0} %, legal {:.0} % of {} runs",
            sp.switch_sd_m,
            sp.speed_sd_kmh,
            100.0 * r.p_on_time,
            100.0 * r.p_legal,
            r.runs
        ),
        Err(e) => format!("As driven: not worked out ({e})"),
    }
}

pub(super) fn instructions_ui(ui: &mut egui::Ui, st: &mut Sheet, bottom: f32) {
    let s = st.summary.clone();
    let what = if st.race.is_some() { "Race" } else { "Lap" };
    let l = &mut st.layout;
    let km_per_kwh = s.distance_m / 1000.0 / j_to_kwh(s.energy_j.max(1e-9));
    ui.label(
        ink(
            l,
            format!("{what} energy {:.0} J · {km_per_kwh:.0} km/kWh", s.energy_j),
            30.0,
            INK,
            PAPER,
        )
        .strong(),
    );
    ui.label(ink(
        l,
        format!(
            "{what} time {:.1} s of {:.0} s · recovered {:.0} J by regenerative braking",
            s.lap_time_s, st.limit_s, s.recovered_energy_j
        ),
        22.0,
        INK,
        PAPER,
    ));
    if let Some((k, splits)) = &st.race
        && let Some(split) = splits.get(*k - 1)
    {
        ui.label(
            ink(
                l,
                format!(
                    "This sheet: lap {k}: {:.1} s, {:.0} J, entering it at {:.1} km/h, leaving it at {:.1} km/h{}",
                    split.time_s,
                    split.energy_j,
                    split.start_speed_kmh,
                    split.end_speed_kmh,
                    if *k == splits.len() { " (the finish)" } else { "" }
                ),
                22.0,
                INK,
                PAPER,
            )
            .strong(),
        );
    }
    let d = &st.drivability;
    if d.is_drivable() {
        let cap = d
            .max_pulses_per_lap
            .map_or(String::new(), |p| format!(", at most {p} pulses a lap"));
        ui.label(ink(
            l,
            format!(
                "Drivable plan: at least {:.0} s to spare, every action at least {:.0} m{cap}",
                d.required_margin_s, d.min_action_m
            ),
            22.0,
            INK,
            PAPER,
        ));
    } else {
        ui.label(
            ink(
                l,
                format!("NOT DRIVABLE as asked: {}", d.faults().join("; ")),
                22.0,
                WARNING_BG,
                PAPER,
            )
            .strong(),
        );
    }
    ui.label(ink(l, st.tolerance.clone(), 22.0, INK, PAPER));
    ui.add_space(12.0);
    instruction_table_ui(ui, st, bottom);
    let l = &mut st.layout;
    ui.add_space(8.0);
    ui.label(ink(
        l,
        "Map: green drive, blue coast, red brake; numbered circles start each instruction; \
         the arrow shows the direction of travel.",
        18.0,
        INK,
        PAPER,
    ));
}

/// The numbered instructions, as many rows as fit above `bottom` (and a line
/// saying how many more there are).
fn instruction_table_ui(ui: &mut egui::Ui, st: &mut Sheet, bottom: f32) {
    let l = &mut st.layout;
    l.instruction_headers = INSTRUCTION_HEADERS.iter().map(|h| h.to_string()).collect();
    let row_h = 34.0;
    let room = ((bottom - ui.cursor().top() - 2.0 * row_h) / row_h)
        .floor()
        .max(1.0) as usize;
    let shown = st.instructions.len().min(room);
    egui::Grid::new("briefing-instructions")
        .num_columns(INSTRUCTION_HEADERS.len())
        .spacing(vec2(22.0, 8.0))
        .min_row_height(row_h - 8.0)
        .show(ui, |ui| {
            for h in INSTRUCTION_HEADERS {
                ui.label(ink(l, h, 22.0, INK, PAPER).strong().underline());
            }
            ui.end_row();
            for (k, ins) in st.instructions.iter().enumerate().take(shown) {
                let number = (k + 1).to_string();
                let (rect, _) = ui.allocate_exact_size(vec2(40.0, 28.0), egui::Sense::hover());
                ui.painter().circle(
                    rect.center(),
                    13.0,
                    PAPER,
                    Stroke::new(4.0, readable_on(kind_color(ins.kind), PAPER)),
                );
                ui.painter().text(
                    rect.center(),
                    Align2::CENTER_CENTER,
                    &number,
                    FontId::proportional(17.0),
                    INK,
                );
                l.texts.push((INK, PAPER));
                let from = format!("{:.0}", ins.from_m);
                let text = ins.text();
                let colour = readable_on(kind_color(ins.kind), PAPER);
                ui.label(ink(l, from.clone(), 22.0, INK, PAPER).monospace());
                ui.label(ink(l, text.clone(), 22.0, colour, PAPER).strong());
                ui.label(ink(l, st.places[k].clone(), 22.0, INK, PAPER));
                ui.end_row();
                l.instruction_rows
                    .push(vec![number, from, text, st.places[k].clone()]);
            }
        });
    if st.instructions.len() > shown {
        ui.label(ink(
            l,
            format!(
                "… and {} more: a larger sheet (--width, --height) shows them all",
                st.instructions.len() - shown
            ),
            20.0,
            INK,
            PAPER,
        ));
    }
}
