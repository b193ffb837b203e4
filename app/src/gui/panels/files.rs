//! Files: open and save the scenario as JSON (or TOML to open), export the run as CSV — the
//! same files and columns as the command line; natively through a file dialog, in the
//! browser through upload and download.

use crate::export::Format;
use crate::gui::QuadflatApp;
use crate::gui::files::{FileEvent, FileKind, FileRequest};
use eframe::egui;

/// The flight exports the panel offers, with their labels (`export::FLIGHT_FORMATS`).
fn flight_formats() -> impl Iterator<Item = (Format, &'static str)> {
    crate::export::FLIGHT_FORMATS.iter().filter_map(|(name, label)| Some((Format::flight(name)?, *label)))
}

impl QuadflatApp {
    /// Open and save the scenario as JSON (or TOML to open), export the run as CSV — the
    /// same files and columns as the command line. Natively through a file dialog, in the
    /// browser through upload and download.
    pub(super) fn files_ui(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Files").show(ui, |ui| {
            ui.horizontal(|ui| {
                if ui.button("Open…").on_hover_text("Open a scenario (.json or .toml)").clicked() {
                    self.request_open();
                }
                if ui.button("Save…").on_hover_text("Save this scenario as JSON").clicked() {
                    match self.playground.scenario().to_json() {
                        Ok(json) => {
                            let bytes = format!("{json}\n").into_bytes();
                            let suggested = format!("{}.json", self.playground.scenario().name);
                            self.files.request(FileRequest::Save { kind: FileKind::Scenario, suggested, bytes });
                        }
                        Err(e) => self.file_report = Some(e.to_string()),
                    }
                }
                if ui.button("Export CSV…").on_hover_text("The run's CSV, as `quadflat run --out` writes it").clicked()
                {
                    self.request_export_csv();
                }
            });
            ui.horizontal_wrapped(|ui| {
                ui.label("For flight:");
                for (format, label) in flight_formats() {
                    let tip = format!("The reference as `quadflat export --format {}` writes it", format.name());
                    if ui.button(label).on_hover_text(tip).clicked() {
                        self.request_flight_export(format);
                    }
                }
            });
        });
        if let Some(r) = &self.file_report {
            ui.label(r);
        }
    }

    /// Asks the file host for a scenario to open (Files › Open…).
    pub fn request_open(&mut self) {
        self.files.request(FileRequest::Open);
    }

    /// Hands the run's CSV to the file host (Files › Export CSV…).
    pub fn request_export_csv(&mut self) {
        let bytes = match self.run_csv() {
            Ok(b) => b,
            Err(e) => {
                self.file_report = Some(format!("not exported: {e}"));
                return;
            }
        };
        let suggested = format!("{}-run.csv", self.playground.scenario().name);
        self.files.request(FileRequest::Save { kind: FileKind::RunCsv, suggested, bytes });
    }

    /// Hands the reference in a flight stack's `format` to the file host (Files › For
    /// flight), with the export's report under the run summary.
    pub fn request_flight_export(&mut self, format: Format) {
        let mut bytes = Vec::new();
        let plan = self.playground.scenario().plan();
        let report = match plan {
            Ok(plan) => crate::export::write(self.playground.setup(), plan.as_ref(), format, &mut bytes),
            Err(e) => Err(anyhow::anyhow!("{e}")),
        };
        match report {
            Ok(r) => {
                let kind = if format.extension() == "bin" { FileKind::FlightBin } else { FileKind::FlightCsv };
                let suggested = format!("{}-{}.{}", self.playground.scenario().name, format.name(), format.extension());
                self.file_report = Some(format!("{}: {r}", format.name()));
                self.files.request(FileRequest::Save { kind, suggested, bytes });
            }
            Err(e) => self.file_report = Some(format!("not exported: {e}")),
        }
    }

    /// Shows `text` under the run summary (e.g. why a link's scenario was not opened).
    pub fn notify(&mut self, text: &str) {
        self.file_report = Some(text.to_string());
    }

    /// Answers from the file host: open what was picked, report what was saved.
    pub(crate) fn poll_files(&mut self) {
        while let Some(ev) = self.files.poll() {
            self.file_report = Some(match ev {
                FileEvent::Opened { name, text } => match self.open_text(&name, &text) {
                    Ok(()) => format!("opened {name}"),
                    Err(e) => e,
                },
                FileEvent::Saved { name } => format!("saved {name}"),
                FileEvent::Failed(e) => e,
            });
        }
        let rev = self.playground.revision();
        if self.notified != Some(rev) {
            self.notified = Some(rev);
            self.files.scenario_changed(self.playground.scenario());
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::gui::QuadflatApp;

    #[test]
    fn files_open_what_save_wrote_and_refuse_bad_text() {
        let mut app = QuadflatApp::with_preset("faessler-circle").unwrap();
        let json = app.playground.scenario().to_json().unwrap();
        let mut other = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        other.open_text("c.json", &json).unwrap();
        assert_eq!(other.playground.scenario(), app.playground.scenario());
        let e = other.open_text("bad.json", "{\"name\": 3}").unwrap_err();
        assert!(e.starts_with("bad.json: "), "{e}");
        assert_eq!(other.playground.scenario().name, "faessler-circle");
        // The exported CSV is the command line's.
        let csv = String::from_utf8(app.run_csv().unwrap()).unwrap();
        assert!(csv.starts_with("t,px,py,pz"));
        assert_eq!(csv.lines().count() - 1, app.playground.run().trace.len());
        app.request_export_csv();
        app.poll_files();
        assert!(app.file_report.as_deref().unwrap_or("").contains("not available"));
    }
}

#[cfg(test)]
mod flight_tests {
    use super::flight_formats;
    use crate::gui::{Edit, QuadflatApp};

    /// Files › For flight on a plan with free times: every format exports (its report under
    /// the run summary names it), none is refused.
    #[test]
    fn every_flight_export_of_a_fitted_plan_is_made() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        app.edit(Edit::Set { path: "trajectory.path.times".into(), value: r#"{"kind":"free","margin":0.9}"#.into() });
        app.apply_edits();
        assert!(app.playground.plan().is_some_and(|p| p.timing.is_some()));
        assert_eq!(flight_formats().count(), crate::export::FLIGHT_FORMATS.len(), "a flight name maps to no format");
        for (f, _) in flight_formats() {
            app.request_flight_export(f);
            let report = app.file_report.clone().unwrap_or_default();
            assert!(report.starts_with(&format!("{}: {{", f.name())), "{report}");
        }
    }
}
