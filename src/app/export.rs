//! Export of what the app shows: the plan (a strategy file `--strategy` reads),
//! its trace and segment ledger (CSV), the log comparison (JSON) and the driver
//! briefing (PNG), into a folder the user names; a file that is there already is
//! replaced only when the user says so.

use std::path::PathBuf;

use serde::Serialize;

use super::EcolapApp;

/// What can be exported, and the file each goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Export {
    Plan,
    Trace,
    Ledger,
    LogComparison,
    Briefing,
}

impl Export {
    pub const ALL: [Export; 5] = [
        Export::Plan,
        Export::Trace,
        Export::Ledger,
        Export::LogComparison,
        Export::Briefing,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Export::Plan => "plan JSON",
            Export::Trace => "trace CSV",
            Export::Ledger => "ledger CSV",
            Export::LogComparison => "log comparison JSON",
            Export::Briefing => "briefing PNG",
        }
    }

    pub fn file_name(self) -> &'static str {
        match self {
            Export::Plan => "ecolap-plan.json",
            Export::Trace => "ecolap-trace.csv",
            Export::Ledger => "ecolap-ledger.csv",
            Export::LogComparison => "ecolap-log-comparison.json",
            Export::Briefing => "ecolap-briefing.png",
        }
    }
}

/// The plan file: the strategy and what it does (read back by `--strategy`).
#[derive(Serialize)]
struct PlanFile<'a> {
    z: Vec<i8>,
    vehicle: &'a str,
    track: &'a str,
    laps: usize,
    energy_j: f64,
    time_s: f64,
    legal: bool,
}

impl EcolapApp {
    /// Where an export goes.
    pub fn export_path(&self, what: Export) -> PathBuf {
        PathBuf::from(&self.session.settings.export_folder).join(what.file_name())
    }

    /// Writes an export (replacing a file that is there: the caller asks first);
    /// the message says what happened.
    pub fn export(&mut self, what: Export) {
        let path = self.export_path(what);
        let r = self.export_bytes(what).and_then(|bytes| {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)?;
            }
            Ok(crate::io::write_atomic(&path, &bytes)?)
        });
        self.session.message = match r {
            Ok(()) => format!("{} written to {}", what.label(), path.display()),
            Err(e) => format!("The {} could not be written: {e}", what.label()),
        };
    }

    fn export_bytes(&self, what: Export) -> anyhow::Result<Vec<u8>> {
        let s = &self.session;
        let r = &s.results;
        Ok(match what {
            Export::Plan => serde_json::to_vec_pretty(&PlanFile {
                z: s.settings.strategy.iter().map(|a| a.z()).collect(),
                vehicle: &r.scenario.vehicle.name,
                track: &r.scenario.track.name,
                laps: r.scenario.race.laps,
                energy_j: r.lap.energy_j,
                time_s: r.lap.lap_time_s,
                legal: r.verdict.is_legal(),
            })?,
            Export::Trace => {
                let mut buf = Vec::new();
                crate::sim::trace::write_csv(&r.lap_trace, &mut buf)?;
                buf
            }
            Export::Ledger => {
                let rows = crate::sim::ledger::segment_ledgers(
                    &r.scenario,
                    &s.settings.strategy,
                    &r.lap_trace,
                );
                crate::sim::ledger::segment_csv(&rows).into_bytes()
            }
            Export::LogComparison => match s.logged.as_ref().map(|l| &l.comparison) {
                Some(Ok(c)) => serde_json::to_vec_pretty(c)?,
                Some(Err(e)) => anyhow::bail!("the log does not fit the scenario: {e}"),
                None => anyhow::bail!("no log is open (Open log in the bottom bar)"),
            },
            Export::Briefing => {
                let img = super::briefing::briefing(
                    &r.scenario,
                    &s.settings.strategy,
                    s.settings.brake_mode(),
                    self.shown_lap,
                    2400,
                    1700,
                )?;
                let mut png = std::io::Cursor::new(Vec::new());
                img.write_to(&mut png, image::ImageFormat::Png)?;
                png.into_inner()
            }
        })
    }

    /// The export row: the folder, a button per export, and the question before a
    /// file is replaced.
    pub(super) fn export_ui(&mut self, ui: &mut egui::Ui) {
        let id = ui.make_persistent_id("export_replace");
        ui.horizontal_wrapped(|ui| {
            super::path_field(
                ui,
                "export to folder",
                &mut self.session.settings.export_folder,
                160.0,
            );
            for what in Export::ALL {
                if what == Export::LogComparison && self.session.logged.is_none() {
                    continue;
                }
                if ui
                    .button(what.label())
                    .on_hover_text(format!("Write {}", self.export_path(what).display()))
                    .clicked()
                {
                    if self.export_path(what).exists() {
                        ui.data_mut(|d| d.insert_temp(id, Some(what)));
                    } else {
                        self.export(what);
                    }
                }
            }
        });
        if let Some(what) = ui.data(|d| d.get_temp::<Option<Export>>(id)).flatten() {
            ui.horizontal(|ui| {
                ui.colored_label(
                    egui::Color32::from_rgb(235, 170, 40),
                    format!("{} exists. Replace it?", self.export_path(what).display()),
                );
                if ui.button("Replace").clicked() {
                    self.export(what);
                    ui.data_mut(|d| d.insert_temp::<Option<Export>>(id, None));
                }
                if ui.button("Cancel").clicked() {
                    ui.data_mut(|d| d.insert_temp::<Option<Export>>(id, None));
                }
            });
        }
    }
}
